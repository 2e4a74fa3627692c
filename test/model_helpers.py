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
"""Helpers shared by the model core's tests: random vehicles and the energy balance of a run."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from monowheel_sim.model import MonowheelModel, MonowheelParams


def random_params(rng: np.random.Generator, *, contact: bool = False) -> MonowheelParams:
    """Return a random plausible vehicle; ``contact`` also draws mu_s, mu_k and a road grade."""
    R = rng.uniform(0.5, 1.2)
    Ri = R * rng.uniform(0.7, 0.98)
    fields: dict[str, float] = dict(
        wheel_radius=R, wheel_mass=rng.uniform(10, 80), wheel_inertia=rng.uniform(5, 40),
        body_mass=rng.uniform(60, 250), body_cog_distance=rng.uniform(0.05, 0.6 * R),
        body_cog_angle=rng.uniform(1.0, 2.1), body_inertia=rng.uniform(2, 30),
        rim_drive_radius=Ri, pinion_radius=Ri * rng.uniform(0.03, 0.3),
        gear_ratio=rng.uniform(1, 10), pinion_inertia=rng.uniform(0, 0.01),
        engine_inertia=rng.uniform(0, 0.01), rolling_resistance_length=rng.uniform(0, 0.03),
        air_drag_coefficient=rng.uniform(0, 1), bearing_damping=rng.uniform(0, 3),
        gravity=rng.uniform(9, 10.5), drag_height=rng.uniform(0.2, 1.8),
        drivetrain_efficiency=rng.uniform(0.6, 1.0))
    if contact:
        mu_s = rng.uniform(0.1, 1.2)
        fields.update(friction_coefficient=mu_s,
                      kinetic_friction_coefficient=mu_s * rng.uniform(0.5, 1.0),
                      road_grade=rng.uniform(-0.5, 0.5))
    return MonowheelParams(**fields)  # type: ignore[arg-type]


def energy_balance(model: MonowheelModel, result: Any,
                   keys: Sequence[str]) -> tuple[float, dict[str, float]]:
    """E(T) - E(0) and the trapezoid integral of each agent's power (``keys``) over the run.

    The inputs are held over [t_k, t_k+1): both ends are evaluated with the step's request.
    """
    dt = result.time[1] - result.time[0]
    work = dict.fromkeys(keys, 0.0)
    for k in range(len(result.time) - 1):
        ce, cb = result.engine_torque[k], result.brake_torque[k]
        a = model.evaluate(result.state[k], ce, cb)
        b = model.evaluate(result.state[k + 1], ce, cb)
        for key in keys:
            work[key] += 0.5 * dt * (getattr(a, key) + getattr(b, key))
    return model.energy(result.state[-1]) - model.energy(result.state[0]), work
