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
from pathlib import Path

import numpy as np
import pytest

from monowheel_sim.model import MonowheelModel, MonowheelParams, simulate
from monowheel_sim.tools.simulate import COLUMNS, main, parse_segments

ROOT = Path(__file__).resolve().parents[1]


def test_help_explains_the_options(capsys):
    with pytest.raises(SystemExit) as info:
        main(['--help'])
    assert info.value.code == 0
    text = capsys.readouterr().out
    for option in ('--params', '--variant', '--duration', '--dt', '--segments', '--out'):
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
    assert len(rows) == 2001
    model = MonowheelModel(MonowheelParams())
    ref = simulate(model, 2.0, engine_torque=lambda t: 2.0 if t < 1.0 else 0.0,
                   brake_torque=lambda t: 0.0 if t < 1.0 else 50.0)
    got = np.array([[float(r[c]) for c in ('theta1', 'theta2', 'theta1_dot', 'theta2_dot')]
                    for r in rows])
    assert np.array_equal(got, ref.state)  # repr() round-trips exactly
    assert float(rows[-1]['x']) == pytest.approx(0.75 * ref.state[-1, 1])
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
    assert np.array_equal(got, ref.state[steps])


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
