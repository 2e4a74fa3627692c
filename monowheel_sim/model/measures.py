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
"""Derived measures of a state that several rooms report: one function each.

* :func:`slip_margin`: |Fx| / (mu Fy), how close the tyre is to sliding (the no-slip
  assumption holds below 1);
* :func:`frame_angle`: the inner frame's angle from hanging, wrapped to (-pi, pi];
* :func:`wrap_angle`: an angle wrapped to (-pi, pi].

The engine speed is the model's own :func:`monowheel_sim.model.dynamics.engine_speed` (of the
coefficients ``MonowheelModel(params).c``). Each function takes a float or an array (the
plots' and summaries' series) and returns the same kind. No ROS import.
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np
import numpy.typing as npt

__all__ = ['frame_angle', 'slip_margin', 'wrap_angle']

Array = npt.NDArray[np.float64]


def wrap_angle(angle: float) -> float:
    """Return ``angle`` [rad] wrapped to (-pi, pi] (exactly: IEEE ``remainder``)."""
    a = math.remainder(angle, 2.0 * math.pi)
    return math.pi if a == -math.pi else a


_wrap_array = np.vectorize(wrap_angle, otypes=[float])


@overload
def frame_angle(body_cog_angle: float, theta1: float) -> float: ...


@overload
def frame_angle(body_cog_angle: float, theta1: Array) -> Array: ...


def frame_angle(body_cog_angle: float, theta1: float | Array) -> float | Array:
    """Return the frame's angle from hanging [rad], ``alpha + theta1 - pi/2`` in (-pi, pi].

    ``body_cog_angle`` is alpha [rad] (the vehicle parameter), ``theta1`` the frame angle of
    the state [rad], a float or an array. 0 with the inner body's CoG straight below the
    axle; positive when the frame swings back (as braking tilts it), magnitude pi/2 with the
    CoG level with the axle (beyond it the rider loops).
    """
    if np.ndim(theta1) == 0:
        return wrap_angle(body_cog_angle + float(theta1) - 0.5 * math.pi)
    return np.asarray(_wrap_array(body_cog_angle + np.asarray(theta1, dtype=float)
                                  - 0.5 * math.pi), dtype=float)


@overload
def slip_margin(friction_coefficient: float, fx: float, fy: float) -> float: ...


@overload
def slip_margin(friction_coefficient: float, fx: Array, fy: Array) -> Array: ...


def slip_margin(friction_coefficient: float, fx: float | Array,
                fy: float | Array) -> float | Array:
    """Return |Fx| / (mu Fy) [1] for the contact forces Fx, Fy [N] (floats or arrays).

    ``friction_coefficient`` is mu; Fx the tangential force of the ground on the tyre, Fy the
    normal force (up positive). The tyre holds (the no-slip assumption is valid) below 1;
    infinite where Fy <= 0 (the wheel is off the ground).
    """
    if np.ndim(fx) == 0 and np.ndim(fy) == 0:
        x, y = float(fx), float(fy)  # 0-d: a number
        return abs(x) / (friction_coefficient * y) if y > 0.0 else math.inf
    fx_a, fy_a = np.asarray(fx, dtype=float), np.asarray(fy, dtype=float)
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(fy_a > 0.0, np.abs(fx_a) / (friction_coefficient * fy_a), math.inf)
