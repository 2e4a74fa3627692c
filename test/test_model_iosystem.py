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
"""The python-control adapter: the model's own right-hand side, a closed-form linearisation."""

from __future__ import annotations

from dataclasses import replace
import math

import numpy as np
import pytest

from monowheel_sim.model import MonowheelModel, MonowheelParams, cruise, simulate
from monowheel_sim.model.iosystem import INPUTS, OUTPUTS, STATES, output, update

control = pytest.importorskip('control')

from monowheel_sim.model.iosystem import nonlinear_system  # noqa: E402

PARAMS = MonowheelParams()
MODEL = MonowheelModel(PARAMS)


def test_update_is_the_models_right_hand_side() -> None:
    rng = np.random.default_rng(3)
    params = {'model': MODEL}
    for _ in range(50):
        x = (rng.uniform(-3, 3), rng.uniform(-10, 10), rng.uniform(-2, 2), rng.uniform(-5, 15))
        u = (rng.uniform(-12, 12), rng.choice([0.0, rng.uniform(0, 700)]))
        a1, a2 = MODEL.accelerations(x, *u)
        assert list(update(0.0, x, u, params)) == [x[2], x[3], a1, a2]
        y = output(0.0, x, u, params)
        assert y[0] == PARAMS.wheel_radius * x[3]
        assert y[2] == MODEL.engine_speed(x)
        assert y[1] == pytest.approx(math.remainder(x[0], 2 * math.pi))  # alpha = pi/2
    with pytest.raises(TypeError, match="under 'model'"):
        update(0.0, (0, 0, 0, 0), (0, 0), {})


def test_linearised_frame_swings_at_the_pendulum_frequency() -> None:
    # Hanging at rest, no rolling resistance, damping or losses: M q'' = -diag(P, 0) q with
    # the mass matrix of docs/model.md, so the frame swings at omega^2 = P m22 / det(M).
    p = replace(PARAMS, rolling_resistance_length=0.0, bearing_damping=0.0,
                drivetrain_efficiency=1.0)
    sys = nonlinear_system(p)
    assert (sys.state_labels, sys.input_labels, sys.output_labels) == (
        list(STATES), list(INPUTS), list(OUTPUTS))
    lin = control.linearize(sys, [0.0, 0.0, 0.0, 0.0], [0.0, 0.0])
    M1, M2, R, rho1 = p.body_mass, p.wheel_mass, p.wheel_radius, p.body_cog_distance
    n3, ne, J3, Je = p.pinion_ratio, p.engine_ratio, p.pinion_inertia, p.engine_inertia
    m11 = M1 * rho1**2 + p.body_inertia + J3 * (1 - n3) ** 2 + Je * (1 - ne) ** 2
    m12 = J3 * n3 * (1 - n3) + Je * ne * (1 - ne) - M1 * rho1 * R
    m22 = (M1 + M2) * R**2 + p.wheel_inertia + J3 * n3**2 + Je * ne**2
    omega = math.sqrt(M1 * p.gravity * rho1 * m22 / (m11 * m22 - m12**2))
    poles = sorted(np.linalg.eigvals(lin.A), key=lambda z: z.imag)
    assert [z.imag for z in poles] == pytest.approx([-omega, 0.0, 0.0, omega], abs=1e-5)
    assert max(abs(z.real) for z in poles) < 1e-5
    # The engine couple: ne*Ce on the wheel, its reaction on the frame, through M^-1 (at
    # hanging the rotors and the body make the wheel's first response backward, a2 < 0).
    expected = np.linalg.solve(np.array([[m11, m12], [m12, m22]]), [-ne, ne])
    assert lin.B[2:, 0] == pytest.approx(expected, rel=1e-5)
    assert list(lin.B[:2, 0]) == [0.0, 0.0]


def test_python_controls_solver_follows_our_integrator() -> None:
    # From a cruise at 5 m/s, a step to 1.5 N m: python-control's solve_ivp (tight tolerances)
    # and our event-located RK4 agree while the mode stays (wheel rolling, no brake).
    c = cruise(PARAMS, 5.0)
    x0 = [c.theta1, 0.0, 0.0, 5.0 / PARAMS.wheel_radius]
    t = np.linspace(0.0, 2.0, 201)
    sys = nonlinear_system(PARAMS)
    resp = control.input_output_response(sys, t, np.vstack([np.full_like(t, 1.5),
                                                             np.zeros_like(t)]), x0,
                                         solve_ivp_kwargs={'rtol': 1e-10, 'atol': 1e-12})
    ours = simulate(MODEL, 2.0, dt=1e-3, engine_torque=1.5, initial_state=x0)
    assert np.max(np.abs(resp.states.T - ours.state[::10, :4])) < 1e-6
    assert resp.outputs[0] == pytest.approx(PARAMS.wheel_radius * resp.states[3])
