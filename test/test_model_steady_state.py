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
"""Closed-form steady states reproduced by simulation, and the paper's eq. (24)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from monowheel_sim.model import (
    MonowheelModel,
    MonowheelParams,
    constant_speed_limit,
    cruise,
    overturn_limit,
    paper_min_cruise_torque,
    simulate,
    top_speed,
)
from monowheel_sim.model.powertrain import HOLD

P = MonowheelParams()
NO_DRAG = dataclasses.replace(P, air_drag_coefficient=0.0)


def test_paper_eq24_value():
    # Ce = s M g r / (ie3 Ri) for the default vehicle.
    assert paper_min_cruise_torque(P) == pytest.approx(0.009 * 165 * 9.81 * 0.05 / (5 * 0.7))


def test_paper_eq24_is_the_breakaway_torque_of_the_paper_variant():
    model = MonowheelModel(NO_DRAG, 'paper')
    ce = paper_min_cruise_torque(NO_DRAG)
    below = simulate(model, 3.0, engine_torque=0.999 * ce)
    assert below.state[-1, 1] == 0.0 and below.state[-1, 3] == 0.0
    above = simulate(model, 3.0, engine_torque=1.01 * ce)
    assert above.state[-1, 3] > 0.0


def test_paper_eq24_holds_a_constant_speed_with_the_cog_below_the_centre():
    model = MonowheelModel(NO_DRAG, 'paper')
    ce = paper_min_cruise_torque(NO_DRAG)
    w = 2.0 / NO_DRAG.wheel_radius
    result = simulate(model, 10.0, engine_torque=ce, initial_state=(0.0, 0.0, 0.0, w))
    assert result.state[-1, 3] == pytest.approx(w, rel=1e-9)
    assert max(abs(result.state[:, 0])) < 1e-9  # eq. (23): cos(phi) = 0 throughout


@pytest.mark.parametrize('speed', [2.0, 8.0, 15.0])
def test_paper_variant_cruise_with_drag_keeps_the_cog_below(speed):
    c = cruise(P, speed, 'paper')
    model = MonowheelModel(P, 'paper')
    w = speed / P.wheel_radius
    result = simulate(model, 5.0, engine_torque=c.engine_torque, apply_limits=False,
                      initial_state=(0.0, 0.0, 0.0, w))
    assert c.theta1 == 0.0
    assert result.state[-1, 3] == pytest.approx(w, rel=1e-9)
    assert max(abs(result.state[:, 0])) < 1e-9


@pytest.mark.parametrize('speed', [0.5, 5.0, 12.0, 20.0])
def test_full_model_cruise_tilts_the_frame_forward_as_predicted(speed):
    c = cruise(P, speed)
    c_ext = P.rolling_resistance_length * P.total_mass * P.gravity + (
        P.wheel_radius * P.air_drag_coefficient * speed**2)
    assert c.external_couple == pytest.approx(c_ext)
    assert c.theta1 == pytest.approx(-math.asin(c_ext / P.pendulum_moment), rel=1e-12)
    assert c.theta1 < 0.0  # forward: the CoG moves ahead of the centre
    w = speed / P.wheel_radius
    model = MonowheelModel(P)
    result = simulate(model, 10.0, engine_torque=c.engine_torque, apply_limits=False,
                      initial_state=(c.theta1, 0.0, 0.0, w))
    assert max(abs(result.state[:, 0] - c.theta1)) < 1e-8
    assert max(abs(result.state[:, 3] - w)) < 1e-8 * w


def test_bearing_damping_costs_engine_couple_but_not_tilt():
    stiff = dataclasses.replace(P, bearing_damping=5.0)
    a, b = cruise(P, 10.0), cruise(stiff, 10.0)
    assert b.theta1 == a.theta1
    assert b.engine_torque - a.engine_torque == pytest.approx(
        4.5 * (10.0 / P.wheel_radius) / (P.engine_ratio * P.drivetrain_efficiency))


def test_cruise_couple_carries_the_drivetrain_loss_and_not_the_tilt():
    ideal = dataclasses.replace(P, drivetrain_efficiency=1.0)
    for v in (0.0, 5.0, 12.0):
        lossy, lossless = cruise(P, v), cruise(ideal, v)
        assert lossy.engine_torque * P.drivetrain_efficiency == pytest.approx(
            lossless.engine_torque, rel=1e-15)
        assert lossy.theta1 == lossless.theta1
    # The paper variants have an ideal drivetrain.
    assert cruise(P, 5.0, 'paper') == cruise(ideal, 5.0, 'paper')
    assert cruise(P, 5.0, 'printed') == cruise(P, 5.0, 'paper')


def test_full_model_settles_to_the_tilt_from_a_hanging_start():
    """Check that the frame settles to the predicted tilt.

    Started hanging at cruise speed, it swings about the tilt and the bearing damps it there.
    """
    damped = dataclasses.replace(P, bearing_damping=30.0)
    c = cruise(damped, 6.0)
    model = MonowheelModel(damped)
    w = 6.0 / damped.wheel_radius
    result = simulate(model, 60.0, dt=2e-3, engine_torque=c.engine_torque, apply_limits=False,
                      initial_state=(0.0, 0.0, 0.0, w))
    assert result.state[-1, 0] == pytest.approx(c.theta1, abs=2e-4)


def test_no_cruise_beyond_the_pendulum_moment():
    heavy_drag = dataclasses.replace(P, air_drag_coefficient=5.0)
    with pytest.raises(ValueError, match='pendulum moment'):
        cruise(heavy_drag, 20.0)


def test_top_speed_is_rev_limited_for_the_default_vehicle():
    v = top_speed(P)
    assert v == P.max_engine_speed * P.wheel_radius / P.engine_ratio
    c = cruise(P, v)
    assert c.engine_speed == pytest.approx(P.max_engine_speed, rel=1e-15)
    assert c.engine_power < P.max_engine_power and c.engine_torque < P.max_engine_torque
    # Driven on from 9 m/s, the vehicle settles there, the engine held at its limit (with the
    # frame's swing damped a little more than by default, so that it settles within 30 s).
    damped = dataclasses.replace(P, bearing_damping=5.0)
    assert top_speed(damped) == v
    model = MonowheelModel(damped)
    c = cruise(damped, 9.0)
    run = simulate(model, 30.0, dt=2e-3, engine_torque=5.0,
                   initial_state=(c.theta1, 0.0, 0.0, 9.0 / P.wheel_radius))
    assert run.state[-1, 3] * P.wheel_radius == pytest.approx(v, rel=2e-3)
    assert model.evaluate(run.state[-1], 5.0).mode[2] == HOLD


def test_top_speed_is_power_limited_without_a_rev_limiter():
    p = dataclasses.replace(P, max_engine_speed=1e9)
    v = top_speed(p)
    c = cruise(p, v)
    assert c.engine_power == pytest.approx(P.max_engine_power, rel=1e-9)
    assert c.engine_torque < P.max_engine_torque
    assert 20.0 < v < 30.0
    assert top_speed(dataclasses.replace(p, drivetrain_efficiency=1.0)) > v


def test_constant_speed_limit_is_the_frame_level_with_the_axle():
    """At constant speed the frame reacts at most M1 g rho1 (plus the damping's share).

    Checked against the cruise of a vehicle whose rolling resistance makes the frame balance
    just that: the cruise couple there is the limit, and a little more resistance has none.
    """
    p = dataclasses.replace(P, drag_height=1.1)
    assert constant_speed_limit(p).engine_torque == pytest.approx(
        p.pendulum_moment / (p.engine_ratio * p.drivetrain_efficiency), rel=1e-15)
    assert constant_speed_limit(dataclasses.replace(P, drivetrain_efficiency=1.0)
                                ).engine_torque == pytest.approx(5.4656, abs=1e-4)
    v = 5.0
    drag = p.air_drag_coefficient * v * v
    s_star = (p.pendulum_moment - p.effective_drag_height * drag) / (p.total_mass * p.gravity)
    limit = constant_speed_limit(p, v)
    at = cruise(dataclasses.replace(p, rolling_resistance_length=s_star * (1 - 1e-12)), v)
    assert at.engine_torque == pytest.approx(limit.engine_torque, rel=1e-9)
    assert at.theta1 == pytest.approx(-math.pi / 2, abs=1e-4)
    with pytest.raises(ValueError, match='pendulum moment'):
        cruise(dataclasses.replace(p, rolling_resistance_length=s_star * (1 + 1e-9)), v)
    # Below it, the constant speed is held with the frame steeply tilted.
    q = dataclasses.replace(p, rolling_resistance_length=0.97 * s_star)
    c = cruise(q, v)
    run = simulate(MonowheelModel(q), 10.0, engine_torque=c.engine_torque, apply_limits=False,
                   initial_state=(c.theta1, 0.0, 0.0, v / q.wheel_radius))
    assert np.max(np.abs(run.state[:, 0] - c.theta1)) < 1e-7
    assert c.engine_torque < limit.engine_torque


def test_overturn_limit_closed_form_matches_a_slow_ramp():
    """Check the saddle-node limit by ramping the engine couple slowly, without limits.

    At 0.02 N m/s in the lossless full model the frame reaches the critical tilt within 1 %.
    """
    limit = overturn_limit(P)
    lossless = dataclasses.replace(P, air_drag_coefficient=0.0, bearing_damping=0.0,
                                   rolling_resistance_length=0.0)
    rate = 0.02
    run = simulate(MonowheelModel(lossless), 1.2 * limit.engine_torque / rate, dt=2e-3,
                   engine_torque=lambda t: rate * t, apply_limits=False)
    past = np.flatnonzero(-run.state[:, 0] > limit.tilt)
    assert past.size > 0  # it does go over
    assert run.engine_torque[past[0]] == pytest.approx(limit.engine_torque, rel=0.01)
    # Beyond the critical tilt the equilibrium is lost: the frame swings over the top.
    assert np.min(run.state[:, 0]) < -math.pi / 2


def test_drivetrain_inertia_moves_the_overturn_limit_by_more_than_10_percent():
    limit = overturn_limit(P)
    assert limit.wheel_couple / limit.textbook_couple > 1.10
    massless = dataclasses.replace(P, pinion_inertia=0.0, engine_inertia=0.0)
    bare = overturn_limit(massless)
    assert bare.wheel_couple == pytest.approx(bare.textbook_couple, rel=1e-12)
