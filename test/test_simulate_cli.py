# Copyright 2026 monowheel_sim developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""The offline simulation command line (no ROS)."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from monowheel_sim.model import MonowheelModel, MonowheelParams, simulate
from monowheel_sim.tools.simulate import COLUMNS, main, parse_segments

ROOT = Path(__file__).resolve().parents[1]
#: The columns before the tyre's contact model, in their order.
OLD_COLUMNS = ('time', 'theta1', 'theta2', 'theta1_dot', 'theta2_dot', 'x', 'speed',
               'engine_torque', 'brake_torque', 'engine_speed', 'fx', 'fy', 'rolling_couple',
               'slip_margin', 'energy', 'work')


def test_help_explains_the_options(capsys):
    with pytest.raises(SystemExit) as info:
        main(['--help'])
    assert info.value.code == 0
    text = capsys.readouterr().out
    for option in ('--params', '--variant', '--duration', '--dt', '--segments', '--out',
                   '--initial', '--ideal-rolling'):
        assert option in text


def test_writes_the_trajectory_of_the_core(tmp_path, capsys):
    out = tmp_path / 'run.csv'
    code = main(['--params', str(ROOT / 'config' / 'monowheel.yaml'), '--duration', '2',
                 '--segments', '0:2:0, 1:0:50', '--every', '1', '--out', str(out)])
    assert code == 0
    assert 'wrote' in capsys.readouterr().out
    with out.open() as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == COLUMNS
    assert COLUMNS[:16] == OLD_COLUMNS  # the earlier columns keep their positions
    assert len(rows) == 2001
    model = MonowheelModel(MonowheelParams())
    ref = simulate(model, 2.0, engine_torque=lambda t: 2.0 if t < 1.0 else 0.0,
                   brake_torque=lambda t: 0.0 if t < 1.0 else 50.0)
    got = np.array([[float(r[c]) for c in ('theta1', 'theta2', 'theta1_dot', 'theta2_dot')]
                    for r in rows])
    assert np.array_equal(got, ref.state[:, :4])  # repr() round-trips exactly
    assert float(rows[-1]['x']) == pytest.approx(0.75 * ref.state[-1, 1])
    # The default vehicle rolls throughout this run: no slip, no clearance.
    assert {r['contact'] for r in rows} == {'rolling'}
    assert all(float(r['slip_speed']) == 0.0 == float(r['clearance']) for r in rows)
    assert all(float(r['x']) == 0.75 * float(r['theta2']) for r in rows)
    assert all(float(r['speed']) == 0.75 * float(r['theta2_dot']) for r in rows)
    assert float(rows[1500]['brake_torque']) == 50.0
    # engine_speed [rad/s]: ne * (theta2_dot - theta1_dot), the engine relative to the frame.
    speeds = [float(r['engine_speed']) for r in rows]
    assert speeds == [model.engine_speed(x) for x in ref.state]
    assert max(speeds) > 100.0


def test_the_couples_in_the_csv_are_the_ones_that_act(tmp_path):
    """A request beyond the envelope: the CSV shows the limited couple, at each sample."""
    out = tmp_path / 'run.csv'
    assert main(['--duration', '3', '--segments', '0:1:0, 1:9:900', '--every', '1',
                 '--initial', '0', '0', '0', '12', '--out', str(out)]) == 0
    with out.open() as f:
        rows = list(csv.DictReader(f))
    model = MonowheelModel(MonowheelParams())
    for r in rows[1000::97]:
        x = tuple(float(r[c]) for c in ('theta1', 'theta2', 'theta1_dot', 'theta2_dot'))
        ce, cb = model.applied_couples(x, 9.0, 900.0)
        assert (float(r['engine_torque']), float(r['brake_torque'])) == (ce, cb)
        assert ce < 9.0 and cb == 600.0


def test_default_run_stops_at_the_end(tmp_path, capsys):
    out = tmp_path / 'run.csv'
    assert main(['--out', str(out)]) == 0
    summary = capsys.readouterr().out
    assert 'top_speed' in summary and 'peak_frame_angle' in summary
    assert 'the tyre rolled throughout' in summary
    with out.open() as f:
        last = list(csv.DictReader(f))[-1]
    assert float(last['speed']) == 0.0


@pytest.mark.parametrize(('argv', 'message'), [
    (['--segments', '0:1'], 'expected START:CE:CB'),
    (['--segments', '0:a:0'], 'must be numbers'),
    (['--segments', '0:1:-5'], 'CB >= 0'),
    (['--duration', 'nan'], 'duration: must be'),
    (['--dt', '0'], 'dt: must be'),
])
def test_bad_arguments_exit_2_with_a_message(argv, message, capsys):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_bad_parameter_file_exits_2_naming_the_parameter(tmp_path, capsys):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('sim_node:\n  ros__parameters:\n    body_mass: -1.0\n', encoding='utf-8')
    assert main(['--params', str(bad)]) == 2
    err = capsys.readouterr().err
    assert 'body_mass: must be >= 0.1 kg' in err and 'bad.yaml' in err


def test_parse_segments_sorts():
    assert parse_segments('5:0:10, 0:1:0') == [(0.0, 1.0, 0.0), (5.0, 0.0, 10.0)]


@pytest.mark.parametrize('dt', ['10', '0.02', '0', '-0.001', '1e-7', 'inf'])
def test_the_step_is_bounded_with_a_reason(dt, capsys):
    # --dt 10 printed garbage with exit status 0.
    assert main([f'--dt={dt}', '--duration', '1']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1
    assert '--dt: must be in [1e-06, 0.01] s' in err and 'error grows past 1e-6 rad' in err


def test_the_largest_step_is_accepted(tmp_path):
    assert main(['--dt', '0.01', '--duration', '1', '--out', str(tmp_path / 'r.csv')]) == 0


def test_streamed_rows_are_the_trajectory_kept_in_memory(tmp_path):
    out = tmp_path / 'run.csv'
    assert main(['--duration', '3', '--every', '7', '--segments', '0:3:0, 2:0:200',
                 '--out', str(out)]) == 0
    with out.open() as f:
        rows = list(csv.DictReader(f))
    ref = simulate(MonowheelModel(MonowheelParams()), 3.0,
                   engine_torque=lambda t: 3.0 if t < 2.0 else 0.0,
                   brake_torque=lambda t: 0.0 if t < 2.0 else 200.0)
    steps = [*range(0, 3001, 7), 3000]
    assert len(rows) == len(steps)
    got = np.array([[float(r[c]) for c in ('theta1', 'theta2', 'theta1_dot', 'theta2_dot')]
                    for r in rows])
    assert np.array_equal(got, ref.state[steps, :4])
    tyre = np.array([[float(r[c]) for c in ('slip_speed', 'clearance')] for r in rows])
    assert np.array_equal(tyre, ref.state[steps][:, [5, 6]])


def test_a_long_run_streams_in_constant_memory(tmp_path):
    """--duration 1e12 ended in a MemoryError traceback; now it streams to the CSV."""
    import subprocess
    import sys
    import time

    out = tmp_path / 'long.csv'
    proc = subprocess.Popen([sys.executable, '-m', 'monowheel_sim.tools.simulate',
                             '--duration', '1e12', '--every', '1000', '--out', str(out)],
                            cwd=ROOT, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and (not out.exists() or out.stat().st_size < 20_000):
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ''
            time.sleep(0.1)
        rss_kb = int(next(line.split()[1] for line in
                          Path(f'/proc/{proc.pid}/status').read_text().splitlines()
                          if line.startswith('VmRSS:')))
    finally:
        proc.kill()
        proc.wait(30)
    assert out.stat().st_size >= 20_000  # rows were written as they were computed
    assert rss_kb < 400_000  # the interpreter and its libraries; no array of 1e15 samples


def test_an_unwritable_output_is_one_line(tmp_path, capsys):
    assert main(['--duration', '0.1', '--out', '/proc/no/such/run.csv']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'cannot write /proc/no/such/run.csv' in err
    target = tmp_path / 'dir.csv'
    target.mkdir()
    assert main(['--duration', '0.1', '--out', str(target)]) == 2
    assert 'Is a directory' in capsys.readouterr().err


def test_a_full_disk_is_one_line_and_keeps_what_was_written(capsys):
    assert main(['--duration', '5', '--every', '1', '--out', '/dev/full']) == 1
    err = capsys.readouterr().err
    assert err.count('\n') == 1
    assert 'writing /dev/full failed: No space left on device' in err


# ---------------------------------------------------------------- the tyre's contact modes


def read_rows(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope='module')
def gerbil(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[dict[str, str]], str, Any]:
    """Run a 6 N m engine step for 3 s: the frame loops, the tyre spins, lifts off, lands.

    Returns the CSV rows (every step), the printed summary and the core's trajectory.
    """
    import contextlib
    import io

    out = tmp_path_factory.mktemp('gerbil') / 'run.csv'
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        assert main(['--duration', '3', '--segments', '0:6:0', '--every', '1',
                     '--out', str(out)]) == 0
    ref = simulate(MonowheelModel(MonowheelParams()), 3.0, engine_torque=6.0)
    return read_rows(out), text.getvalue(), ref


def test_the_csv_follows_the_tyre_through_sliding_and_flight(gerbil) -> None:
    rows, _, ref = gerbil
    p = MonowheelParams()
    R, mu_s, mu_k = p.wheel_radius, p.friction_coefficient, p.kinetic_friction_coefficient
    modes = [r['contact'] for r in rows]
    assert set(modes) == {'rolling', 'sliding', 'flight'}
    state = ref.state
    for k, r in enumerate(rows):
        x = state[k]
        # x is the wheel centre along the road, speed its rate; both differ from R*theta2 once
        # the tyre has slid.
        assert float(r['x']) == R * x[1] + x[4]
        assert float(r['speed']) == R * x[3] + x[5]
        assert float(r['slip_speed']) == x[5] and float(r['clearance']) == x[6]
        fx, fy, margin = float(r['fx']), float(r['fy']), float(r['slip_margin'])
        if r['contact'] == 'rolling':
            assert x[5] == 0.0 and x[6] == 0.0
            assert fy > 0.0 and margin == abs(fx) / (mu_s * fy) and margin <= 1.0 + 1e-9
        elif r['contact'] == 'sliding':
            assert x[6] == 0.0 and fy >= 0.0 and math.isnan(margin)
            if x[5] != 0.0:
                assert fx == pytest.approx(-mu_k * fy * math.copysign(1.0, x[5]), rel=1e-12)
        else:
            assert fx == 0.0 and fy == 0.0 and math.isnan(margin)
    # The slip and the clearance show in the state: the centre has slid, the tyre flew.
    assert float(rows[-1]['x']) != R * float(rows[-1]['theta2'])
    assert max(float(r['clearance']) for r in rows) > 0.1


def test_the_summary_says_when_the_tyre_left_rolling(gerbil) -> None:
    rows, text, ref = gerbil
    first = {mode: next(float(r['time']) for r in rows if r['contact'] == mode)
             for mode in ('sliding', 'flight')}
    assert 0.5 < first['sliding'] < first['flight'] < 3.0
    lines = {line.split()[0]: line for line in text.splitlines() if line.startswith('  ')}
    assert float(lines['left_rolling'].split()[1]) == pytest.approx(first['sliding'])
    assert float(lines['first_sliding'].split()[1]) == pytest.approx(first['sliding'])
    assert float(lines['first_flight'].split()[1]) == pytest.approx(first['flight'])
    assert 'the tyre left rolling' in lines['contact']
    assert lines['contact'].endswith(f'at the end: {rows[-1]["contact"]}')
    # The rolling model's slip margin is reported over the rolling samples only.
    assert 'while rolling only' in lines['peak_slip_margin']
    rolling = [float(r['slip_margin']) for r in rows if r['contact'] == 'rolling']
    assert float(lines['peak_slip_margin'].split()[1]) == pytest.approx(max(rolling), abs=1e-4)
    assert float(lines['peak_clearance'].split()[1]) == pytest.approx(ref.state[:, 6].max(),
                                                                       abs=1e-4)
    assert float(lines['slid'].split()[1]) == pytest.approx(ref.state[-1, 4], abs=1e-4)
    assert float(lines['distance'].split()[1]) == pytest.approx(float(rows[-1]['x']), abs=1e-4)


@pytest.mark.parametrize('argv', [['--ideal-rolling'], ['--variant', 'paper']])
def test_an_ideal_rolling_run_says_from_when_it_is_outside_its_validity(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    out = tmp_path / 'run.csv'
    # A hard launch: the held-rolling tyre would need more friction than it has, or lift.
    assert main([*argv, '--duration', '2', '--segments', '0:6:0', '--every', '1',
                 '--out', str(out)]) == 0
    text = capsys.readouterr().out
    rows = read_rows(out)
    assert {r['contact'] for r in rows} == {'rolling'}
    assert all(float(r['slip_speed']) == 0.0 == float(r['clearance']) for r in rows)
    assert 'ideal rolling' in text and 'the tyre rolls whatever the forces' in text
    mu = MonowheelParams().friction_coefficient
    lift = [float(r['time']) for r in rows if float(r['fy']) <= 0.0]
    slide = [float(r['time']) for r in rows
             if 0.0 < mu * float(r['fy']) < abs(float(r['fx']))]
    beyond = sorted(lift[:1] + slide[:1])
    if argv == ['--ideal-rolling']:
        assert beyond, 'the run should leave the rolling model\'s validity'
        line = next(x for x in text.splitlines() if x.split()[:1] == ['valid_until'])
        assert float(line.split()[1]) == pytest.approx(beyond[0])
        assert "outside the model's validity" in line
        assert f'slide from t = {slide[0]:.4f} s' in line
        assert f'lift off from t = {lift[0]:.4f} s' in line
    else:  # the paper's normal force is the constant M g: its tyre holds here
        assert not beyond
        assert 'valid             throughout' in text


def test_initial_starts_rolling_and_the_mode_is_decided_at_t0(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]
                                                             ) -> None:
    """A full brake at 5 m/s on a wet road: the tyre skids from the first step on."""
    wet = tmp_path / 'wet.yaml'
    wet.write_text('sim_node:\n  ros__parameters:\n    friction_coefficient: 0.3\n'
                   '    kinetic_friction_coefficient: 0.25\n', encoding='utf-8')
    out = tmp_path / 'run.csv'
    w2 = 5.0 / 0.75
    assert main(['--params', str(wet), '--duration', '1', '--segments', '0:0:600',
                 '--initial', '0', '0', '0', repr(w2), '--every', '1', '--out', str(out)]) == 0
    text = capsys.readouterr().out
    rows = read_rows(out)
    first = rows[0]
    # x0 = R*theta2_0, dx/dt = R*theta2_dot_0, slip speed and clearance 0 ...
    assert (float(first['x']), float(first['speed'])) == (0.0, 0.75 * w2)
    assert float(first['slip_speed']) == 0.0 == float(first['clearance'])
    # ... and the mode that starts there is a skid at mu_k (a braking skid: slip speed > 0).
    assert first['contact'] == 'sliding'
    assert float(first['fx']) == pytest.approx(-0.25 * float(first['fy']), rel=1e-12)
    assert float(rows[1]['slip_speed']) > 0.0
    assert rows[-1]['contact'] == 'rolling'  # the skid ends: rolling again
    line = next(x for x in text.splitlines() if x.split()[:1] == ['first_sliding'])
    assert float(line.split()[1]) == 0.0
    assert 'first_flight' in text and 'never' in text
