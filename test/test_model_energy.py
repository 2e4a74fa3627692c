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
"""Energy: conservation without losses and inputs, and the energy balance with them."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from monowheel_sim.model import MonowheelModel, MonowheelParams, simulate

LOSSLESS = dataclasses.replace(MonowheelParams(), rolling_resistance_length=0.0,
                               air_drag_coefficient=0.0, bearing_damping=0.0)


@pytest.mark.parametrize('variant', ['full', 'paper'])
@pytest.mark.parametrize('x0', [(0.8, 0.0, 1.5, 3.0), (2.5, 1.0, -4.0, 6.0), (0.0, 0.0, 0.0, 8.0)])
def test_energy_is_conserved_without_dissipation_or_input(variant, x0):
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


def _balance(model: MonowheelModel, result) -> tuple[float, dict[str, float]]:
    """E(T) - E(0) and the trapezoid integral of each agent's power over the run."""
    dt = result.time[1] - result.time[0]
    keys = ('engine_power', 'brake_power', 'damping_power', 'rolling_power', 'drag_power')
    work = dict.fromkeys(keys, 0.0)
    previous = None
    for k in range(len(result.time) - 1):
        # Inputs are held over [t_k, t_k+1): evaluate both ends with the step's own couples.
        ce, cb = result.engine_torque[k], result.brake_torque[k]
        a = model.evaluate(result.state[k], ce, cb)
        b = model.evaluate(result.state[k + 1], ce, cb)
        for key in keys:
            work[key] += 0.5 * dt * (getattr(a, key) + getattr(b, key))
        previous = b
    del previous
    return model.energy(result.state[-1]) - model.energy(result.state[0]), work


@pytest.mark.parametrize('variant', ['full', 'paper'])
def test_energy_balance_with_every_input_and_loss(variant):
    model = MonowheelModel(MonowheelParams(), variant)

    def engine(t: float) -> float:
        return 2.0 if t < 3.0 else (-1.5 if t < 5.0 else 1.0)

    def brake(t: float) -> float:
        return 0.0 if t < 5.0 else 40.0

    result = simulate(model, 8.0, dt=2e-4, engine_torque=engine, brake_torque=brake,
                      initial_state=(0.0, 0.0, 0.0, 4.0))
    assert np.all(result.state[:, 3] > 0.0)  # keeps rolling: smooth, no stick events
    assert np.max(np.abs(result.state[:, 0])) < 1.0  # and the frame never loops
    delta, work = _balance(model, result)
    total = sum(work.values())
    scale = sum(abs(w) for w in work.values())
    assert work['engine_power'] != 0.0
    assert work['rolling_power'] < 0.0
    assert work['drag_power'] < 0.0
    assert work['brake_power'] < 0.0
    if variant == 'full':
        assert work['damping_power'] < 0.0
    assert abs(delta - total) < 1e-6 * scale


def test_energy_balance_across_a_stop_and_a_brake_lock():
    """Stick events keep the balance: the locked brake and the stopped wheel do no work."""
    model = MonowheelModel()
    result = simulate(model, 6.0, dt=2e-4, brake_torque=lambda t: 0.0 if t < 0.5 else 120.0,
                      initial_state=(0.0, 0.0, 0.0, 2.0))
    assert result.state[-1, 3] == 0.0  # stopped for good
    delta, work = _balance(model, result)
    scale = sum(abs(w) for w in work.values())
    assert abs(delta - sum(work.values())) < 1e-4 * scale
