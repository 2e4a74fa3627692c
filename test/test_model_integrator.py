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
"""RK4 accuracy, stick/slip without chatter or creep, actuator limits and bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from monowheel_sim.model import (
    InputError,
    MonowheelModel,
    MonowheelParams,
    limit_couples,
    simulate,
)

P = MonowheelParams()


def _final(model, dt, duration=2.0, **kw):
    return simulate(model, duration, dt=dt, apply_limits=False, **kw).state[-1]


@pytest.mark.parametrize('variant', ['full', 'paper'])
def test_rk4_error_falls_as_dt_to_the_fourth(variant):
    model = MonowheelModel(P, variant)
    kw = {'engine_torque': 2.0, 'initial_state': (0.3, 0.0, -0.5, 4.0)}
    ref = _final(model, 6.25e-5, **kw)
    errors = [np.max(np.abs(_final(model, dt, **kw) - ref)) for dt in (4e-3, 2e-3, 1e-3)]
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    assert all(3.8 < o < 4.2 for o in orders), (errors, orders)


def test_sub_threshold_torque_leaves_the_wheel_exactly_at_rest():
    # ne * Ce = 3.5 N m, and with the frame's swing the needed reaction stays below s * Fy.
    model = MonowheelModel(P)
    result = simulate(model, 10.0, engine_torque=0.05)
    assert np.all(result.state[:, 1] == 0.0)
    assert np.all(result.state[:, 3] == 0.0)
    assert np.min(result.state[:, 0]) < -0.005  # the frame did react and swing


def test_torque_above_threshold_moves_the_wheel():
    result = simulate(MonowheelModel(P), 3.0, engine_torque=1.0)
    assert result.state[-1, 3] > 0.1


def test_coasting_stops_without_reversing_or_creeping():
    model = MonowheelModel(P)
    result = simulate(model, 30.0, initial_state=(0.0, 0.0, 0.0, 2.0))
    w2 = result.state[:, 3]
    assert np.all(w2 >= 0.0)
    stopped = np.flatnonzero(w2 == 0.0)
    assert stopped.size > 0
    first = stopped[0]
    assert np.all(w2[first:] == 0.0)  # once stopped, it stays stopped
    assert np.all(result.state[first:, 1] == result.state[first, 1])  # no creep


def test_stop_is_located_inside_the_step():
    """The stopping instant does not depend on the step size beyond the step's resolution."""
    model = MonowheelModel(P)
    x0 = (0.0, 0.0, 0.0, 1.0)
    a = simulate(model, 20.0, dt=1e-3, initial_state=x0).state[-1, 1]
    b = simulate(model, 20.0, dt=1e-4, initial_state=x0).state[-1, 1]
    assert a == pytest.approx(b, abs=1e-9)


def test_locked_brake_turns_frame_and_wheel_together():
    model = MonowheelModel(P)
    result = simulate(model, 2.0, brake_torque=600.0, initial_state=(0.0, 0.0, 0.0, 4.0))
    rel = result.state[:, 3] - result.state[:, 2]
    locked = np.flatnonzero(rel == 0.0)
    assert locked.size > 0
    assert np.all(rel[locked[0]:] == 0.0)  # exactly locked, no chatter


def test_hard_brake_loops_the_rider_and_gentle_brake_does_not():
    """The paper's conclusion 3: under extreme braking the wheel carries the frame over."""
    model = MonowheelModel(P)
    hard = simulate(model, 3.0, brake_torque=600.0, initial_state=(0.0, 0.0, 0.0, 8.0))
    gentle = simulate(model, 10.0, brake_torque=60.0, initial_state=(0.0, 0.0, 0.0, 8.0))
    assert np.max(hard.state[:, 0]) > math.pi / 2
    assert np.max(gentle.state[:, 0]) < math.pi / 2


def test_wheel_with_brake_and_rolling_stuck_holds_on_a_tilted_frame():
    model = MonowheelModel(P)
    result = simulate(model, 2.0, brake_torque=600.0, initial_state=(0.3, 0.0, 0.0, 0.0))
    # Gravity on the tilted frame (about 112 N m) is held by the brake, but the wheel gets
    # that couple and rolls: the pair rocks back, nothing sticks for ever.
    assert np.any(result.state[:, 3] != 0.0)
    hold = simulate(model, 2.0, brake_torque=600.0, initial_state=(0.01, 0.0, 0.0, 0.0))
    assert np.all(hold.state[:, 3] == 0.0) and np.all(hold.state[:, 2] == 0.0)


def test_steps_are_deterministic():
    model = MonowheelModel(P)
    a = simulate(model, 3.0, engine_torque=5.0, brake_torque=lambda t: 20.0 * (t > 2.0))
    b = simulate(model, 3.0, engine_torque=5.0, brake_torque=lambda t: 20.0 * (t > 2.0))
    assert np.array_equal(a.state, b.state)


def test_limits_torque_power_and_brake():
    assert limit_couples(P, 50.0, 0.0, 0.0) == (10.0, 0.0)
    assert limit_couples(P, -50.0, 0.0, 0.0) == (-10.0, 0.0)
    ce, _ = limit_couples(P, 10.0, 0.0, 800.0)
    assert ce == pytest.approx(6000.0 / 800.0)
    ce, _ = limit_couples(P, -10.0, 0.0, -800.0)
    assert ce == pytest.approx(-6000.0 / 800.0)
    assert limit_couples(P, 1.0, 1000.0, 0.0) == (1.0, 600.0)
    assert limit_couples(P, 1.0, -3.0, 0.0) == (1.0, 0.0)
    with pytest.raises(InputError, match=r'^engine_torque: must be finite'):
        limit_couples(P, math.nan, 0.0, 0.0)
    with pytest.raises(InputError, match=r'^engine_speed: must be finite'):
        limit_couples(P, 1.0, 0.0, math.inf)


def test_simulate_applies_the_limits_by_default():
    model = MonowheelModel(P)
    result = simulate(model, 1.0, engine_torque=100.0, brake_torque=1e4)
    assert np.all(result.engine_torque == 100.0)  # the request, held over each step
    for x in result.state[::50]:
        ce, cb = model.applied_couples(x, 100.0, 1e4)
        assert abs(ce) <= P.max_engine_torque and cb == P.max_brake_torque
    free = simulate(model, 1.0, engine_torque=100.0, brake_torque=1e4, apply_limits=False)
    assert not np.array_equal(free.state, result.state)


@pytest.mark.parametrize(('call', 'match'), [
    (lambda m: m.step((0.0, 0.0, math.nan, 0.0), 0.0, 0.0, 1e-3), '^state: must be finite'),
    (lambda m: m.step((0.0, 0.0, 0.0), 0.0, 0.0, 1e-3), r'^state: must be 4 numbers'),
    (lambda m: m.step((0.0, 0.0, 0.0, 0.0), math.inf, 0.0, 1e-3),
     '^engine_torque: must be finite'),
    (lambda m: m.step((0.0, 0.0, 0.0, 0.0), 0.0, -1.0, 1e-3), '^brake_torque: must be >= 0'),
    (lambda m: m.step((0.0, 0.0, 0.0, 0.0), '1', 0.0, 1e-3),
     '^engine_torque: must be a real number'),
    (lambda m: m.step((0.0, 0.0, 0.0, 0.0), 0.0, 0.0, 0.0), r'^dt: must be a finite number > 0'),
    (lambda m: m.accelerations(('a', 0, 0, 0), 0.0), r'^state: must be 4 numbers'),
    (lambda m: m.energy((math.inf, 0, 0, 0)), '^state: must be finite'),
    (lambda m: simulate(m, -1.0), '^duration: must be'),
    (lambda m: simulate(m, 1.0, engine_torque='x'), '^engine_torque: must be a number'),
])
def test_bad_inputs_raise_value_errors(call, match):
    with pytest.raises(InputError, match=match):
        call(MonowheelModel(P))
    assert issubclass(InputError, ValueError)


def test_unknown_variant_is_rejected():
    with pytest.raises(ValueError, match=r'^variant: must be one of full, paper, printed'):
        MonowheelModel(P, 'exact')


def test_paper_and_full_agree_when_the_paper_assumptions_hold():
    """Check that both variants agree where the paper's assumptions hold.

    No drivetrain inertia, no losses and no engine: free rolling with the CoG hanging.
    """
    p = dataclasses.replace(P, pinion_inertia=0.0, engine_inertia=0.0, bearing_damping=0.0,
                            rolling_resistance_length=0.0, air_drag_coefficient=0.0)
    x0 = (0.0, 0.0, 0.0, 3.0)
    full = simulate(MonowheelModel(p, 'full'), 1.0, initial_state=x0).state[-1]
    paper = simulate(MonowheelModel(p, 'paper'), 1.0, initial_state=x0).state[-1]
    # Free rolling with the CoG hanging: both keep rolling at the same speed, frame at rest.
    assert full == pytest.approx(paper, abs=1e-12)


def test_paper_variant_reports_rolling_and_brake_couples_apart():
    model = MonowheelModel(P, 'paper')
    e = model.evaluate((0.0, 0.0, 0.0, 2.0), 0.0, 30.0)
    assert e.rolling_couple == pytest.approx(P.rolling_resistance_length * P.total_mass
                                             * P.gravity)
    assert e.brake_couple == 30.0
    assert e.damping_power == 0.0
    assert e.brake_power == pytest.approx(-30.0 * 2.0)
