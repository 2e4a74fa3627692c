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
"""Actuator limits at one instant: the engine's envelope and the brake's range.

The integrator applies the same limits inside every step, continuously
(:mod:`.integrator`); :func:`limit_couples` is their value at one engine speed, for a
controller that wants to know what it can command, a display, or a caller that clamps its
commands before each step (harmless: the integrator's limits then find nothing more to cut,
except where a bound grows within the step, which the clamp at the start caps).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .errors import InputError
from .params import MonowheelParams
from .powertrain import envelope_couple

if TYPE_CHECKING:
    from .powertrain import Limits

__all__ = ['limit_couples', 'limit_values']


def limit_couples(params: MonowheelParams, engine_torque: float, brake_torque: float,
                  engine_speed: float) -> tuple[float, float]:
    """Clamp requested couples to what the vehicle can produce at ``engine_speed``.

    ``engine_torque`` Ce [N m] (forward +) is limited to the engine's envelope
    (:mod:`.powertrain`): in drive (Ce * engine_speed >= 0) to max_engine_torque,
    max_engine_power / |engine_speed|, the torque-speed table and nothing beyond
    max_engine_speed; in engine braking to max_engine_braking_torque and
    max_engine_braking_power / |engine_speed|. ``engine_speed`` [rad/s] is the engine shaft's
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
    return limit_values(params.envelope, float(engine_torque), float(brake_torque),
                        float(engine_speed))


def limit_values(e: Limits, engine_torque: float, brake_torque: float,
                 engine_speed: float) -> tuple[float, float]:
    """:func:`limit_couples` for an :class:`~.powertrain.Envelope`, without input checks.

    Plain floats and ``min``/``max`` only: the batch integrator compiles it with numba.
    """
    ce = envelope_couple(e, engine_torque, engine_speed)
    cb = min(max(brake_torque, 0.0), e.bmax)
    return ce, cb
