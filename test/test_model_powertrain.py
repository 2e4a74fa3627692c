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
"""The powertrain: envelope, rev limiter, engine braking, drivetrain losses, drag height.

The rev limiter and the kinks of the envelope are events like stick and slip: located inside
the step, so RK4 keeps its fourth order through them, and the held engine speed is exact.
"""

from __future__ import annotations

from collections import Counter
import dataclasses
import math

import numpy as np
import pytest

from monowheel_sim.model import (
    MonowheelModel,
    MonowheelParams,
    ParameterError,
    cruise,
    limit_couples,
    simulate,
)
from monowheel_sim.model.integrator import advance_vehicle
from monowheel_sim.model.powertrain import CUT, HOLD, curve_value, drive_bound

P = MonowheelParams()
#: A torque-speed table that bites: flat, then falling in three segments.
CURVE = {'engine_curve_speed_1': 0.0, 'engine_curve_speed_2': 230.0,
         'engine_curve_speed_3': 300.0, 'engine_curve_speed_4': 400.0,
         'engine_curve_speed_5': 600.0, 'engine_curve_fraction_1': 1.0,
         'engine_curve_fraction_2': 1.0, 'engine_curve_fraction_3': 0.55,
         'engine_curve_fraction_4': 0.4, 'engine_curve_fraction_5': 0.2}


def _orders(final, ref_dt=6.25e-5, dts=(4e-3, 2e-3, 1e-3)):
    ref = final(ref_dt)
    errors = [float(np.max(np.abs(final(dt) - ref))) for dt in dts]
    return errors, [math.log2(errors[i] / errors[i + 1]) for i in range(len(dts) - 1)]


# ---------------------------------------------------------------------- the envelope


def test_envelope_at_one_speed_drive_braking_and_the_rev_limiter():
    p = dataclasses.replace(P, max_engine_braking_torque=4.0, max_engine_braking_power=1500.0)
    wmax = p.max_engine_speed
    # Drive: torque, then power; at the limit the bound just below it; above, nothing.
    assert limit_couples(p, 20.0, 0.0, 100.0)[0] == 10.0
    assert limit_couples(p, 20.0, 0.0, 800.0)[0] == pytest.approx(6000.0 / 800.0)
    assert limit_couples(p, 20.0, 0.0, wmax)[0] == pytest.approx(6000.0 / wmax)
    assert limit_couples(p, 20.0, 0.0, wmax * (1 + 1e-9))[0] == 0.0
    assert limit_couples(p, -20.0, 0.0, -wmax * (1 + 1e-9))[0] == 0.0  # both directions
    # Engine braking (the couple against the rotation) has its own limits, at any speed.
    assert limit_couples(p, -20.0, 0.0, 100.0)[0] == -4.0
    assert limit_couples(p, -20.0, 0.0, 600.0)[0] == pytest.approx(-1500.0 / 600.0)
    assert limit_couples(p, 20.0, 0.0, -2.0 * wmax)[0] == pytest.approx(1500.0 / (2 * wmax))
    # At zero speed either sign is drive.
    assert limit_couples(p, -20.0, 0.0, 0.0)[0] == -10.0


def test_torque_speed_table_is_linear_between_points_and_flat_beyond():
    p = dataclasses.replace(P, max_engine_power=1e6, **CURVE)
    e = p.envelope
    assert e.curve
    assert curve_value(e, 0.0) == 10.0 and curve_value(e, 230.0) == 10.0
    assert curve_value(e, 265.0) == pytest.approx(10.0 * (1.0 + 0.55) / 2)
    assert curve_value(e, 500.0) == pytest.approx(10.0 * (0.4 + 0.2) / 2)
    assert curve_value(e, 5000.0) == pytest.approx(2.0)
    # Over the torque and power limits: the smallest of the three.
    q = dataclasses.replace(p, max_engine_power=2000.0)
    for w in (50.0, 150.0, 210.0, 280.0, 350.0, 550.0, 900.0):
        want = min(10.0, 2000.0 / w, curve_value(q.envelope, w))
        assert drive_bound(q.envelope, w) == pytest.approx(want, rel=1e-15)
        assert limit_couples(q, 99.0, 0.0, w)[0] == pytest.approx(want, rel=1e-15)
    # The default table limits nothing: every fraction is 1.
    assert not P.envelope.curve


@pytest.mark.parametrize(('fields', 'match'), [
    ({'engine_curve_speed_3': 100.0}, r'^engine_curve_speed_3: must be > engine_curve_speed_2'),
    ({'engine_curve_fraction_2': 1.5}, r'^engine_curve_fraction_2: must be <= 1'),
    ({'drivetrain_efficiency': 0.4}, r'^drivetrain_efficiency: must be in \[0.5, 1.0\]'),
    ({'drivetrain_efficiency': 1.01}, r'^drivetrain_efficiency: must be <= 1'),
    ({'max_engine_speed': 0.0}, r'^max_engine_speed: must be > 0 rad/s'),
    ({'drag_height': -0.1}, r'^drag_height: must be >= 0 m'),
])
def test_powertrain_parameters_are_checked(fields, match):
    with pytest.raises(ParameterError, match=match):
        MonowheelParams(**fields)


def test_a_very_large_max_engine_speed_is_no_limit():
    p = dataclasses.replace(P, max_engine_speed=1e9)
    assert MonowheelParams(max_engine_speed=1e5).max_engine_speed == 1e5
    assert limit_couples(p, 5.0, 0.0, 5e4)[0] == pytest.approx(6000.0 / 5e4)
    run = simulate(MonowheelModel(p), 2.0, engine_torque=10.0,
                   initial_state=(0.0, 0.0, 0.0, 3000.0 / p.engine_ratio))
    assert {MonowheelModel(p).evaluate(x, 10.0).engine_limit for x in run.state} == {'power'}


# ---------------------------------------------------------------------- the rev limiter

#: A vehicle that reaches its rev limiter from 90 % of it within 0.2 s at 3 N m (no power
#: limit, some damping of the frame's swing).
REV = dataclasses.replace(P, max_engine_power=1e6, max_engine_speed=500.0, bearing_damping=3.0)


@pytest.mark.parametrize('sign', [1.0, -1.0])
def test_rev_limiter_holds_the_engine_speed_exactly_in_both_directions(sign):
    model = MonowheelModel(REV)
    w0 = sign * 0.9 * REV.max_engine_speed / REV.engine_ratio
    run = simulate(model, 1.5, engine_torque=sign * 3.0, initial_state=(-0.05 * sign, 0.0, 0.0,
                                                                          w0))
    evals = [model.evaluate(x, sign * 3.0) for x in run.state]
    modes = [e.mode[2] for e in evals]
    first = modes.index(HOLD)
    assert 0.1 < run.time[first] < 0.3
    # Held from then on: one mode, no chatter, the speed exactly at the limit.
    assert set(modes[first:]) == {HOLD}
    speed = np.array([model.engine_speed(x) for x in run.state[first:]])
    assert np.all(speed == sign * REV.max_engine_speed)
    # The couple that holds it is a reaction below the request, of the request's sign.
    held = np.array([e.engine_torque for e in evals[first:]])
    assert np.all(sign * held > 0.0) and np.all(sign * held < 3.0)
    assert {e.engine_limit for e in evals[first:]} == {'speed'}


@pytest.mark.parametrize('sign', [1.0, -1.0])
def test_rk4_error_falls_as_dt_to_the_fourth_through_the_rev_limiter(sign):
    model = MonowheelModel(REV)
    x0 = (-0.05 * sign, 0.0, 0.0, sign * 0.9 * REV.max_engine_speed / REV.engine_ratio)

    def final(dt):
        return simulate(model, 1.5, dt=dt, engine_torque=sign * 3.0,
                        initial_state=x0).state[-1]

    errors, orders = _orders(final)
    assert all(3.8 < o < 4.2 for o in orders), (errors, orders)


def test_rev_limiter_only_takes_drive_away():
    """The frame's swing carries the engine beyond the limit: no drive then, and no braking."""
    p = dataclasses.replace(P, max_engine_speed=300.0)
    model = MonowheelModel(p)
    run = simulate(model, 4.0, engine_torque=3.0,
                   initial_state=(0.0, 0.0, 0.0, 0.95 * 300.0 / p.engine_ratio))
    evals = [model.evaluate(x, 3.0) for x in run.state]
    above = [e for e in evals if e.engine_speed > 300.0 * (1 + 1e-12)]
    assert above, 'the swing carries the engine speed beyond the limit'
    assert all(e.mode[2] == CUT and e.engine_torque == 0.0 for e in above)
    assert min(e.engine_torque for e in evals) >= 0.0
    assert any(e.mode[2] == HOLD for e in evals)


def test_envelope_kinks_are_located_so_rk4_keeps_its_order():
    """Torque limit, power limit and three segments of the table, in one acceleration.

    Clamping the request at each step's start to the envelope there (what the integrator did
    before, and what a caller that pre-clamps does) is first order where the bound falls.
    """
    p = dataclasses.replace(P, max_engine_power=2000.0, bearing_damping=3.0, **CURVE)
    model = MonowheelModel(p)
    x0 = (-0.1, 0.0, 0.0, 150.0 / p.engine_ratio)
    run = simulate(model, 2.0, engine_torque=10.0, initial_state=x0)
    limits = Counter(model.evaluate(x, 10.0).engine_limit for x in run.state)
    assert set(limits) == {'torque', 'power', 'curve'}

    def in_step(dt):
        return simulate(model, 2.0, dt=dt, engine_torque=10.0, initial_state=x0).state[-1]

    def clamped_at_start(dt):
        x = model.check_state(x0)
        for _ in range(round(2.0 / dt)):
            ce, cb = limit_couples(p, 10.0, 0.0, model.engine_speed(x))
            x = advance_vehicle(model.free, x, ce, cb, dt, True)
        return np.array(x)

    errors, orders = _orders(in_step)
    assert all(3.8 < o < 4.2 for o in orders), (errors, orders)
    assert errors[-1] < 1e-10
    errors, orders = _orders(clamped_at_start)
    assert all(0.9 < o < 1.1 for o in orders), (errors, orders)
    assert errors[-1] > 1e-4


def test_engine_braking_is_limited_by_its_own_bounds():
    p = dataclasses.replace(P, max_engine_braking_torque=4.0, max_engine_braking_power=1500.0)
    model = MonowheelModel(p)
    w = 600.0 / p.engine_ratio
    e = model.evaluate((0.0, 0.0, 0.0, w), -10.0)
    assert e.engine_limit == 'braking power'
    assert e.engine_torque == pytest.approx(-1500.0 / 600.0)
    e = model.evaluate((0.0, 0.0, 0.0, 0.5 * w), -10.0)
    assert e.engine_limit == 'braking torque' and e.engine_torque == -4.0
    # While braking, the engine absorbs power (and the wheel gives it, and the loss, up).
    assert e.engine_power < 0.0 and e.drive_couple < e.engine_torque * p.engine_ratio


# ---------------------------------------------------------------------- drivetrain losses


def test_drivetrain_friction_sticks_the_frame_within_its_window():
    """With the wheel held by rolling resistance, the lossy gears hold the frame still.

    Turning forward relative to the frame the wheel gets eta * ne * Ce, turning back ne * Ce /
    eta: the frame comes to rest exactly, at a tilt whose gravity couple lies between them.
    """
    p = dataclasses.replace(P, drivetrain_efficiency=0.7)
    run = simulate(MonowheelModel(p), 10.0, engine_torque=0.05)
    assert np.all(run.state[:, 3] == 0.0)  # the wheel never moves
    stopped = np.flatnonzero(run.state[:, 2] == 0.0)
    assert stopped[1] > 100  # it swung first
    assert np.all(run.state[stopped[1]:, 2] == 0.0)  # and then stays stuck, no creep
    gravity = p.pendulum_moment * math.sin(-run.state[-1, 0])
    assert 0.7 * p.engine_ratio * 0.05 < gravity < p.engine_ratio * 0.05 / 0.7
    # Lossless, the same frame swings on (damped by the bearing only).
    lossless = simulate(MonowheelModel(dataclasses.replace(p, drivetrain_efficiency=1.0)),
                        10.0, engine_torque=0.05)
    assert np.count_nonzero(lossless.state[1:, 2] == 0.0) < 5


def test_efficiency_scales_the_drive_exactly_in_forward_drive():
    """Forward drive throughout: eta * Ce through a lossy drivetrain is Ce through an ideal."""
    x0 = (0.0, 0.0, 0.0, 4.0)
    lossy = simulate(MonowheelModel(dataclasses.replace(P, drivetrain_efficiency=0.8)), 3.0,
                     engine_torque=2.0, initial_state=x0)
    ideal = simulate(MonowheelModel(dataclasses.replace(P, drivetrain_efficiency=1.0)), 3.0,
                     engine_torque=2.0 * 0.8, initial_state=x0)
    assert np.all(lossy.state[:, 3] > lossy.state[:, 2])
    assert np.array_equal(lossy.state, ideal.state)


# ---------------------------------------------------------------------- drag height


def test_drag_height_defaults_to_the_wheel_centre_of_each_vehicle():
    assert P.drag_height == 0.0 and P.effective_drag_height == P.wheel_radius
    bigger = dataclasses.replace(P, wheel_radius=0.9)
    assert bigger.effective_drag_height == 0.9
    assert dataclasses.replace(P, drag_height=1.2).effective_drag_height == 1.2
    assert MonowheelModel(bigger).c.drag_arm == 0.0


@pytest.mark.parametrize(('height', 'degrees'), [(0.5, -12.8), (0.0, -18.2), (1.0, -23.8)])
def test_drag_height_moves_the_cruise_tilt_not_the_cruise_couple(height, degrees):
    p = dataclasses.replace(P, drag_height=height)
    c = cruise(p, 20.0)
    assert math.degrees(c.theta1) == pytest.approx(degrees, abs=0.05)
    assert c.engine_torque == cruise(P, 20.0).engine_torque
    h = p.effective_drag_height
    want = -math.asin((c.external_couple - p.wheel_radius * 140.0 + h * 140.0)
                      / p.pendulum_moment)
    assert c.theta1 == pytest.approx(want, rel=1e-12)
    # The simulation holds it (no limits: 20 m/s is beyond the default rev limiter).
    model = MonowheelModel(p)
    w = 20.0 / p.wheel_radius
    run = simulate(model, 5.0, engine_torque=c.engine_torque, apply_limits=False,
                   initial_state=(c.theta1, 0.0, 0.0, w))
    assert np.max(np.abs(run.state[:, 0] - c.theta1)) < 1e-8
    assert np.max(np.abs(run.state[:, 3] - w)) < 1e-8 * w


# ---------------------------------------------------------------------- the printed variant


def test_printed_equations_conserve_no_energy():
    """Eqs. (20)-(21) as printed gain energy in a free swing; the Lagrangian ones keep it."""
    lossless = dataclasses.replace(P, rolling_resistance_length=0.0, air_drag_coefficient=0.0,
                                   bearing_damping=0.0)
    drift = {}
    for variant in ('paper', 'printed'):
        model = MonowheelModel(lossless, variant)
        run = simulate(model, 10.0, initial_state=(1.0, 0.0, 0.0, 10.0))
        e0, e1 = model.energy(run.state[0]), model.energy(run.state[-1])
        drift[variant] = (e1 - e0) / e0
    assert abs(drift['paper']) < 1e-9
    assert drift['printed'] > 0.02
