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
"""Limits found by simulation, friction limits, and the analyze report."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from monowheel_sim.model import MonowheelModel, MonowheelParams, overturn_limit, simulate
from monowheel_sim.model.analysis import (
    brake_overturn_speed,
    frame_angle_limit,
    friction_limits,
    manoeuvre_map,
    ramp_overturn_rate,
    ramp_response,
    saddle_node_ramp,
    step_overturn_limit,
)
from monowheel_sim.tools.analyze import main

P = MonowheelParams()


@pytest.mark.parametrize('criterion', ['past horizontal', 'over the top'])
def test_step_limit_is_below_the_saddle_node_and_is_a_real_threshold(criterion):
    step = step_overturn_limit(P, criterion=criterion, rounds=2)
    assert 0.0 < step < overturn_limit(P).engine_torque
    resolution = P.max_engine_torque / 11**2
    model = MonowheelModel(P)
    duration = 3.0 if criterion == 'past horizontal' else 6.0
    over = simulate(model, duration, dt=2e-3, engine_torque=step)
    under = simulate(model, duration, dt=2e-3, engine_torque=step - resolution)
    bound = -frame_angle_limit(criterion)
    assert np.min(over.state[:, 0]) < bound
    assert np.min(under.state[:, 0]) > bound


def test_over_the_top_needs_more_than_past_horizontal():
    horizontal = step_overturn_limit(P, rounds=2)
    top = step_overturn_limit(P, criterion='over the top', rounds=2)
    assert horizontal < top
    # Between them the frame swings past horizontal and falls back.
    run = simulate(MonowheelModel(P), 6.0, dt=2e-3, engine_torque=0.5 * (horizontal + top))
    assert -math.pi < np.min(run.state[:, 0]) < -math.pi / 2
    assert run.state[-1, 0] > -math.pi / 2
    with pytest.raises(ValueError, match='criterion: must be one of past horizontal'):
        frame_angle_limit('loops')  # type: ignore[arg-type]


@pytest.mark.parametrize('criterion', ['past horizontal', 'over the top'])
def test_full_brake_overturns_the_frame_above_the_found_speed_only(criterion):
    v = brake_overturn_speed(P, criterion=criterion, rounds=2)
    resolution = 30.0 / 11**2
    model = MonowheelModel(P)
    w = 1.0 / P.wheel_radius
    over = simulate(model, 4.0, dt=2e-3, brake_torque=P.max_brake_torque,
                    initial_state=(0.0, 0.0, 0.0, v * w))
    under = simulate(model, 4.0, dt=2e-3, brake_torque=P.max_brake_torque,
                     initial_state=(0.0, 0.0, 0.0, (v - resolution) * w))
    bound = frame_angle_limit(criterion)
    assert np.max(over.state[:, 0]) > bound
    assert np.max(under.state[:, 0]) < bound


def test_a_slow_ramp_is_capped_by_the_envelope_and_a_fast_one_overturns():
    """Without a rev limiter and lossless, as in the issue: 0.5 N m/s is capped at 5.57 N m."""
    p = dataclasses.replace(P, max_engine_speed=1e9, drivetrain_efficiency=1.0)
    slow = ramp_response(p, 0.5)
    assert slow.peak_couple == pytest.approx(5.57, abs=0.005)
    assert math.degrees(slow.peak_tilt) == pytest.approx(52.4, abs=0.1)
    rate = ramp_overturn_rate(P, rounds=2)
    assert 0.5 < rate < 5.0
    assert ramp_response(P, 0.9 * rate).peak_tilt < math.pi / 2
    assert ramp_response(P, 1.1 * rate).peak_tilt > math.pi / 2
    assert ramp_overturn_rate(P, criterion='over the top', rounds=2) > rate


def test_the_saddle_node_limit_is_reached_only_far_beyond_the_envelope():
    node = saddle_node_ramp(P)
    lossless = dataclasses.replace(P, rolling_resistance_length=0.0, air_drag_coefficient=0.0,
                                   bearing_damping=0.0, drivetrain_efficiency=1.0)
    assert node.engine_torque == pytest.approx(overturn_limit(lossless).engine_torque, rel=0.01)
    assert node.speed > 40 * P.wheel_radius * P.max_engine_speed / P.engine_ratio
    assert node.engine_power > 40 * P.max_engine_power


def test_friction_limit_holds_in_a_quasi_static_drive():
    f = friction_limits(P)
    # At a tenth of the friction limit, accelerating with the frame settled (and no losses,
    # which the quasi-static formula leaves out), the slip margin |Fx| / (mu Fy) is a tenth.
    model = MonowheelModel(dataclasses.replace(P, rolling_resistance_length=0.0,
                                               air_drag_coefficient=0.0, bearing_damping=0.0))
    tau = 0.1 * f.wheel_couple
    frame = -math.asin(tau * (1 + (model.c.m12c - model.c.m12s) / model.c.m22)
                       / P.pendulum_moment)
    e = model.evaluate((frame, 0.0, 0.0, 1.0), tau / P.engine_ratio, 0.0)
    assert abs(e.fx) / (P.friction_coefficient * e.fy) == pytest.approx(0.1, rel=0.05)
    assert f.lift_off_rate == pytest.approx(math.sqrt(165 * 9.81 / (130 * 0.3)))


def test_manoeuvre_map_peaks_are_the_scalar_trajectories_extremes():
    xs, ys = [0.2, 0.3, 0.45], [4.0, 6.0]
    # A negative CoG distance is an invalid vehicle: NaN on the map, the rest still computed.
    got = manoeuvre_map(P, 'body_cog_distance', [-0.1, *xs], 'gear_ratio', ys, duration=3.0,
                        launch=2.0, dt=2e-3)
    assert got.forward.shape == (2, 4) and np.isnan(got.forward[:, 0]).all()
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            model = MonowheelModel(dataclasses.replace(P, body_cog_distance=x, gear_ratio=y))
            ref = simulate(model, 3.0, dt=2e-3, engine_torque=lambda t: 3.0 if t < 2.0 else 0.0,
                           brake_torque=lambda t: 0.0 if t < 2.0 else 40.0)
            assert got.forward[i, j + 1] == -ref.state[:, 0].min()
            assert got.backward[i, j + 1] == ref.state[:, 0].max()
    # The map does distinguish designs: the frame tilts further with a heavier gear.
    assert got.forward[1, 2] > got.forward[0, 2]


def test_analyze_writes_a_report_with_figures(tmp_path, capsys):
    out = tmp_path / 'report'
    assert main(['--out', str(out), '--rounds', '1', '--grid', '6']) == 0
    text = (out / 'report.md').read_text()
    for needle in ('eq. (24)', 'Top speed', 'rev limiter', 'past horizontal', 'over the top',
                   'Held at constant speed', 'Saddle-node limit', 'engine couple step',
                   'full brake', 'ramp', 'tyre slides', 'lifts off', '6 x 6 grid',
                   'peak backward swing', '## Gradeability', '## Hill start',
                   '## Braking with friction', '## A hard brake over road friction and speed',
                   'Climbing at 1.4 m/s: **17.66 deg (31.8 %)**, set by the pendulum moment',
                   'Standing still: **19.06 deg (34.5 %)**', '| 0.20 | S |',
                   'full brake, past horizontal: at ', 'its tyre rolled throughout'):
        assert needle in text, needle
    assert 'loops the rider from' not in text and 'quasi-statically' not in text
    # The checks by simulation agree with the closed forms on both sides of each limit.
    assert text.count('on 0.99 x the limit it holds its speed') == 3
    assert text.count('on 1.01 x it loses speed') == 3
    assert 'on 0.99 x the limit it moved 0 m (stands); on 1.01 x' in text
    for png in ('cruise.png', 'envelope.png', 'overturn_map.png', 'manoeuvre_map.png',
                'brake_map.png'):
        assert (out / png).stat().st_size > 10_000


def test_analyze_rejects_bad_friction_and_speeds(tmp_path, capsys):
    assert main(['--out', str(tmp_path), '--mu', '0.5', '0']) == 2
    assert '--mu: each must be in (0, 5]' in capsys.readouterr().err
    assert main(['--out', str(tmp_path), '--climb-speed', '50']) == 2
    assert "--climb-speed: must be between 0 and the rev limiter's speed" in (
        capsys.readouterr().err)
    with pytest.raises(SystemExit):
        main(['--out', str(tmp_path), '--brake-map', '1'])


def test_analyze_rejects_a_bad_sweep_parameter(tmp_path, capsys):
    assert main(['--out', str(tmp_path), '--sweep', 'wheel_radius', 'nonsense']) == 2
    assert 'nonsense: unknown vehicle parameter' in capsys.readouterr().err


def test_duplicate_sweep_axes_are_refused(tmp_path, capsys):
    assert main(['--out', str(tmp_path), '--sweep', 'wheel_radius', 'wheel_radius']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1
    assert '--sweep wheel_radius wheel_radius: the map needs two different parameters' in err


def test_an_unwritable_output_folder_is_one_line(tmp_path, capsys):
    blocker = tmp_path / 'file'
    blocker.write_text('x', encoding='utf-8')
    assert main(['--out', str(blocker / 'report')]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and f'--out {blocker / "report"}: cannot write there' in err
