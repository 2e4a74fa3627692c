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
"""The world's options: time, /clock and pacing (one declaration each).

The world owns time: one physics rate, one real-time factor, one ``/clock``. ``sim_node`` is a
world with one vehicle, so its parameters are these plus the vehicle's
(:mod:`monowheel_sim.config.vehicle`). This module does not import ROS.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..model.errors import ParameterError
from ..model.integrator import MAX_STEP
from .options import Options, option

__all__ = ['WorldOptions']


def _rate(default: float, what: str, *, read_only: bool = False) -> float:
    result: float = option('double', default, 'Hz', what, low=0.0, high=100_000.0,
                           low_open=True, read_only=read_only)
    return result


@dataclass(frozen=True)
class WorldOptions(Options):
    """Validated values of the world's options (each field is its declaration)."""

    KIND: ClassVar[str] = 'world'

    physics_rate_hz: float = option(
        'double', 1000.0, 'Hz', 'physics steps per second of sim time, for every vehicle '
        f'(dt = 1/rate, at most {MAX_STEP:g} s: the RK4 step that stays within 5e-7 rad of a '
        'converged run)', low=1.0 / MAX_STEP, high=100_000.0, read_only=True)
    real_time_factor: float = option(
        'double', 1.0, '1', 'sim seconds per wall second; 0 = as fast as possible',
        low=0.0, high=1000.0)
    clock_rate_hz: float = _rate(
        100.0, '/clock messages per second of sim time; rounded to whole physics steps')
    publish_clock: bool = option(
        'bool', True, '-', 'publish /clock (the world owns sim time; other nodes use '
        'use_sim_time)', read_only=True)

    lockstep: bool = option(
        'bool', False, '-', 'advance one publish period at a time, each once every publisher of '
        'cmd_torque, cmd_brake and cmd_couples has answered the state that began it (or '
        '~/step is called): the closed loop is deterministic at any real_time_factor',
        read_only=True)
    lockstep_timeout_s: float = option(
        'double', 1.0, 's', 'wall time a lockstep period waits for every controller; then the '
        'world runs free (with a warning) until every controller answers a period again',
        low=0.0, high=3600.0, low_open=True)
    start_paused: bool = option(
        'bool', False, '-', 'start paused at step 0 (~/pause false starts it), so that a '
        'recorder or a controller can connect before sim time moves', read_only=True)

    def check_rules(self) -> None:
        """Check the clock rate against the physics rate."""
        if self.clock_rate_hz > self.physics_rate_hz:
            msg = (f'clock_rate_hz: must be <= physics_rate_hz ({self.physics_rate_hz!r} Hz), '
                   f'got {self.clock_rate_hz!r}')
            raise ParameterError(msg)

    @property
    def dt(self) -> float:
        """Physics step [s]."""
        return 1.0 / self.physics_rate_hz

    def steps_per(self, rate_hz: float) -> int:
        """Whole physics steps between two messages of a stream at ``rate_hz`` (>= 1)."""
        return max(1, round(self.physics_rate_hz / rate_hz))
