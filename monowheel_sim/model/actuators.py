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
"""Actuator limits: the one function every caller (node, CLI, controller, tools) applies."""

from __future__ import annotations

import math

from .errors import InputError
from .params import MonowheelParams

__all__ = ['limit_couples', 'limit_values']


def limit_couples(params: MonowheelParams, engine_torque: float, brake_torque: float,
                  engine_speed: float) -> tuple[float, float]:
    """Clamp requested couples to what the vehicle can produce.

    ``engine_torque`` Ce [N m] (forward +) is limited to ``|Ce| <= max_engine_torque`` and to
    ``|Ce * engine_speed| <= max_engine_power``; ``engine_speed`` [rad/s] is the engine shaft's
    speed relative to the frame (:meth:`MonowheelModel.engine_speed`). ``brake_torque`` Cb
    [N m] is limited to ``0 <= Cb <= max_brake_torque``. Returns the limited (Ce, Cb).
    Non-finite inputs raise :class:`InputError`.
    """
    if not (math.isfinite(engine_torque) and math.isfinite(brake_torque)
            and math.isfinite(engine_speed)):
        # Written out, not looped: this runs before every physics step of the sim node.
        for name, value in (('engine_torque', engine_torque), ('brake_torque', brake_torque),
                            ('engine_speed', engine_speed)):
            if not math.isfinite(value):
                msg = f'{name}: must be finite, got {value!r}'
                raise InputError(msg)
    return limit_values(engine_torque, brake_torque, engine_speed, params.max_engine_torque,
                        params.max_engine_power, params.max_brake_torque)


def limit_values(engine_torque: float, brake_torque: float, engine_speed: float,
                 max_engine_torque: float, max_engine_power: float,
                 max_brake_torque: float) -> tuple[float, float]:
    """:func:`limit_couples` with the limits given as numbers and no input checks.

    Plain floats and ``min``/``max`` only: the batch integrator compiles it with numba.
    """
    limit = max_engine_torque
    speed = abs(engine_speed)
    if speed * limit > max_engine_power:
        limit = max_engine_power / speed
    ce = min(max(float(engine_torque), -limit), limit)
    cb = min(max(float(brake_torque), 0.0), max_brake_torque)
    return ce, cb
