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
"""The derived measures (model/measures.py) and the rooms that report them.

One function each for the slip margin, the frame angle from hanging and the engine speed: the
controller's vehicle constants, the closed loop, sim_node's diagnostics, plot, demo and simulate
all call these, so a check here is a check of each of them.
"""

from __future__ import annotations

from dataclasses import replace
import math

import numpy as np
import pytest

from monowheel_sim.control import VehicleConstants
from monowheel_sim.model import MonowheelModel, MonowheelParams
from monowheel_sim.model.measures import frame_angle, slip_margin, wrap_angle

PI = math.pi


@pytest.mark.parametrize(('angle', 'wrapped'), [
    (0.0, 0.0), (0.25, 0.25), (-0.25, -0.25), (PI, PI), (-PI, PI), (3 * PI, PI),
    (2 * PI + 0.5, 0.5), (-2 * PI - 0.5, -0.5), (PI + 0.5, -PI + 0.5),
])
def test_wrap_angle_is_in_the_half_open_interval(angle: float, wrapped: float) -> None:
    got = wrap_angle(angle)
    assert -PI < got <= PI
    assert got == pytest.approx(wrapped, abs=1e-12)


def test_frame_angle_is_zero_hanging_and_signed_like_theta1() -> None:
    # alpha = pi/2 (the default): the CoG hangs below the axle at theta1 = 0.
    assert frame_angle(0.5 * PI, 0.0) == 0.0
    assert frame_angle(0.5 * PI, 0.3) == pytest.approx(0.3, abs=1e-15)
    # Another alpha: hanging at theta1 = pi/2 - alpha, and whole turns make no difference.
    alpha = 1.2
    assert frame_angle(alpha, 0.5 * PI - alpha) == pytest.approx(0.0, abs=1e-15)
    assert frame_angle(alpha, 0.5 * PI - alpha - 0.4 + 4 * PI) == pytest.approx(-0.4, abs=1e-12)
    # Over the top either way is +pi, never -pi.
    assert frame_angle(0.5 * PI, -PI) == PI


def test_frame_angle_of_an_array_is_the_scalar_of_each_element() -> None:
    theta1 = np.array([-7.0, -PI, -1.0, 0.0, 0.5, PI, 9.5])
    got = frame_angle(1.3, theta1)
    assert isinstance(got, np.ndarray) and got.shape == theta1.shape
    assert list(got) == [frame_angle(1.3, float(t)) for t in theta1]


def test_slip_margin_of_floats_and_arrays() -> None:
    assert slip_margin(0.8, 40.0, 100.0) == pytest.approx(0.5)
    assert slip_margin(0.8, -40.0, 100.0) == pytest.approx(0.5)  # either direction
    assert slip_margin(0.8, 1.0, 0.0) == math.inf  # off the ground
    assert slip_margin(0.8, 0.0, -5.0) == math.inf
    fx, fy = np.array([40.0, -90.0, 1.0, 0.0]), np.array([100.0, 100.0, 0.0, -1.0])
    got = slip_margin(0.9, fx, fy)
    assert list(got) == [slip_margin(0.9, float(x), float(y)) for x, y in zip(fx, fy, strict=True)]


def test_the_controller_reads_the_models_coefficients_and_measures() -> None:
    # A vehicle away from the defaults (CoG angle, drag height, rotor inertias): the controller's
    # constants are the model's coefficients, its engine speed and frame angle the shared ones.
    params = replace(MonowheelParams(), body_cog_angle=1.4, drag_height=0.9,
                     engine_inertia=0.01, pinion_inertia=0.004, drivetrain_efficiency=0.9)
    model, veh = MonowheelModel(params), VehicleConstants.from_params(params)
    assert veh.c == model.c
    assert (veh.m11, veh.m12c, veh.m12s, veh.m22, veh.ne) == (
        model.c.m11, model.c.m12c, model.c.m12s, model.c.m22, params.engine_ratio)
    assert veh.pendulum_moment == pytest.approx(params.pendulum_moment, rel=1e-15)
    assert veh.drag_moment(10.0) == pytest.approx(
        (0.9 - params.wheel_radius) * params.air_drag_coefficient * 100.0, rel=1e-15)
    for state in ((0.1, 0.0, 0.3, 8.0), (-2.0, 1.0, -4.0, -3.0)):
        assert veh.engine_speed(state) == model.engine_speed(state)
        assert veh.psi(state[0]) == frame_angle(1.4, state[0])
    # Rates whose product overflows: the controller's engine speed stays finite.
    assert veh.engine_speed((0.0, 0.0, -1e308, 1e308)) == 1e300


def test_the_evaluation_and_the_slip_margin_agree_with_the_tyre_rule() -> None:
    # The margin of an evaluated state is below 1 exactly when |Fx| < mu Fy.
    model = MonowheelModel()
    mu = model.params.friction_coefficient
    for ce in (0.0, 5.0, 10.0):
        ev = model.evaluate((0.0, 0.0, 0.0, 3.0), ce, 0.0)
        margin = slip_margin(mu, ev.fx, ev.fy)
        assert (margin < 1.0) == (abs(ev.fx) < mu * ev.fy)
        assert margin == pytest.approx(abs(ev.fx) / (mu * ev.fy))


def test_the_python_control_output_is_the_frame_angle_from_hanging() -> None:
    from monowheel_sim.model.iosystem import output

    params = replace(MonowheelParams(), body_cog_angle=1.2)
    model = MonowheelModel(params)
    for theta1 in (-4.0, -0.3, 0.0, 0.5 * PI - 1.2, 2.5):
        y = output(0.0, (theta1, 0.0, 0.1, 5.0), (0.0, 0.0), {'model': model})
        assert y[1] == frame_angle(1.2, theta1)
        assert y[2] == model.engine_speed((theta1, 0.0, 0.1, 5.0))
