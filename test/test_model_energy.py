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
"""Energy: conservation without losses and inputs, and the energy balance with them.

The balance includes the drivetrain's losses (efficiency below 1, in drive and in overrun),
the drag's work through its moment on the frame, and runs through the rev limiter.
"""

from __future__ import annotations

import dataclasses

from model_helpers import energy_balance
import numpy as np
import pytest

from monowheel_sim.model import MonowheelModel, MonowheelParams, simulate
from monowheel_sim.model.powertrain import CUT, HOLD

LOSSLESS = dataclasses.replace(MonowheelParams(), rolling_resistance_length=0.0,
                               air_drag_coefficient=0.0, bearing_damping=0.0,
                               drivetrain_efficiency=1.0)
KEYS = ('engine_power', 'drivetrain_power', 'brake_power', 'damping_power', 'rolling_power',
        'drag_power')


@pytest.mark.parametrize('variant', ['full', 'paper'])
@pytest.mark.parametrize('x0', [(0.8, 0.0, 1.5, 3.0), (2.5, 1.0, -4.0, 6.0), (0.0, 0.0, 0.0, 8.0)])
def test_energy_is_conserved_without_dissipation_or_input(variant, x0):
    # (The default drivetrain loses nothing here: no engine couple, no loss.)
    model = MonowheelModel(LOSSLESS, variant)
    result = simulate(model, 10.0, dt=1e-3, initial_state=x0)
    energies = np.array([model.energy(x) for x in result.state])
    e0 = energies[0]
    assert e0 > 0.0
    assert np.max(np.abs(energies - e0)) / e0 < 1e-9


def test_energy_is_zero_at_rest_with_cog_lowest_and_grows_with_tilt():
    model = MonowheelModel()
    assert model.energy((0.0, 5.0, 0.0, 0.0)) == 0.0
    p = model.params
    assert model.energy((0.5, 0.0, 0.0, 0.0)) == pytest.approx(
        p.pendulum_moment * (1.0 - np.cos(0.5)), rel=1e-12)





@pytest.mark.parametrize('variant', ['full', 'paper'])
def test_energy_balance_with_every_input_and_loss(variant):
    """Drive, overrun (engine braking through the lossy drivetrain), brake, every loss."""
    model = MonowheelModel(MonowheelParams(drag_height=1.1, drivetrain_efficiency=0.85),
                           variant)

    def engine(t: float) -> float:
        return 2.0 if t < 3.0 else (-1.5 if t < 5.0 else 1.0)

    def brake(t: float) -> float:
        return 0.0 if t < 5.0 else 40.0

    result = simulate(model, 8.0, dt=2e-4, engine_torque=engine, brake_torque=brake,
                      initial_state=(0.0, 0.0, 0.0, 4.0))
    assert np.all(result.state[:, 3] > 0.0)  # keeps rolling: smooth, no stick events
    assert np.all(result.state[:, 3] > result.state[:, 2])  # no relative stop either
    assert np.max(np.abs(result.state[:, 0])) < 1.0  # and the frame never loops
    delta, work = energy_balance(model, result, KEYS)
    total = sum(work.values())
    scale = sum(abs(w) for w in work.values())
    assert work['engine_power'] != 0.0
    assert work['rolling_power'] < 0.0
    assert work['drag_power'] < 0.0
    assert work['brake_power'] < 0.0
    if variant == 'full':
        assert work['damping_power'] < 0.0
        assert work['drivetrain_power'] < -0.01 * abs(work['engine_power'])
    else:
        assert work['drivetrain_power'] == 0.0  # the paper's drivetrain is ideal
    assert abs(delta - total) < 1e-6 * scale


def test_drivetrain_loss_is_the_efficiency_law():
    """Drive: the wheel gets eta * ne * Ce; overrun: the wheel gives ne * |Ce| / eta."""
    p = MonowheelParams(drivetrain_efficiency=0.8)
    model = MonowheelModel(p)
    x = (0.1, 0.0, 0.3, 5.0)
    rel = x[3] - x[2]
    for ce, factor in ((3.0, 0.8), (-3.0, 1.0 / 0.8)):
        e = model.evaluate(x, ce, 0.0)
        assert e.engine_torque == ce and e.engine_limit == 'none'
        assert e.drive_couple == pytest.approx(factor * p.engine_ratio * ce, rel=1e-15)
        assert e.engine_power == pytest.approx(ce * p.engine_ratio * rel, rel=1e-15)
        assert e.drivetrain_power == pytest.approx((factor - 1.0) * p.engine_ratio * ce * rel,
                                                   rel=1e-12)
        assert e.drivetrain_power < 0.0


def test_energy_balance_across_a_stop_and_a_brake_lock():
    """Stick events keep the balance: the locked brake and the stopped wheel do no work."""
    model = MonowheelModel()
    result = simulate(model, 6.0, dt=2e-4, brake_torque=lambda t: 0.0 if t < 0.5 else 120.0,
                      initial_state=(0.0, 0.0, 0.0, 2.0))
    assert result.state[-1, 3] == 0.0  # stopped for good
    delta, work = energy_balance(model, result, KEYS)
    scale = sum(abs(w) for w in work.values())
    assert abs(delta - sum(work.values())) < 1e-4 * scale


def test_energy_balance_through_the_rev_limiter():
    """Held at max_engine_speed, cut above it: the held couple's work is in the balance."""
    p = MonowheelParams(max_engine_speed=300.0, bearing_damping=3.0)
    model = MonowheelModel(p)
    w0 = 0.95 * p.max_engine_speed / p.engine_ratio
    result = simulate(model, 6.0, dt=2e-4, engine_torque=3.0, initial_state=(0.0, 0.0, 0.0, w0))
    modes = {model.evaluate(x, 3.0, 0.0).mode[2] for x in result.state[::50]}
    assert HOLD in modes and CUT in modes  # held, and carried beyond by the frame's swing
    delta, work = energy_balance(model, result, KEYS)
    scale = sum(abs(w) for w in work.values())
    # As across stops: where the speed comes back to the limit the held couple starts at once,
    # and the trapezoid over that step is off by up to half a step of the jump in power.
    assert abs(delta - sum(work.values())) < 1e-4 * scale


def test_energy_balance_while_the_drivetrain_friction_sticks_and_slips():
    """A sub-breakaway couple: the frame rocks, the lossy gears stick it and let it go."""
    model = MonowheelModel(MonowheelParams(drivetrain_efficiency=0.7))
    result = simulate(model, 8.0, dt=2e-4, engine_torque=0.05)
    assert np.all(result.state[:, 3] == 0.0)  # the wheel never moves
    stuck = result.state[:, 2] == 0.0
    assert stuck[1:].any() and (~stuck[1:]).any()
    delta, work = energy_balance(model, result, KEYS)
    assert work['drivetrain_power'] < 0.0
    scale = sum(abs(w) for w in work.values())
    assert abs(delta - sum(work.values())) < 1e-4 * scale
