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
world with its own vehicle, so its parameters are these plus the vehicle's
(:mod:`monowheel_sim.config.vehicle`); ``vehicles`` adds more, each ``NAMESPACE=FILE``
(:func:`fleet`). This module does not import ROS.
"""

from __future__ import annotations

from dataclasses import dataclass
import re
from typing import ClassVar

from ..model.errors import ParameterError
from ..model.integrator import MAX_STEP
from .options import Options, option

__all__ = ['WorldOptions', 'fleet']

#: A ROS namespace as rcl accepts one: absolute, tokens of letters, digits and underscores,
#: not starting with a digit, separated by single slashes.
_NAMESPACE = re.compile(r'(/[A-Za-z_][A-Za-z0-9_]*)+')


def fleet(entries: tuple[str, ...]) -> tuple[tuple[str, str], ...]:
    """Return the ``(namespace, file)`` pairs of ``vehicles`` entries ``NAMESPACE=FILE``.

    Raises :class:`ParameterError` naming the entry: no ``=``, a namespace rcl would refuse
    (absolute, ``[A-Za-z_][A-Za-z0-9_]*`` tokens), an empty file, or a namespace twice.
    """
    out: list[tuple[str, str]] = []
    for entry in entries:
        ns, sep, path = entry.partition('=')
        ns, path = ns.strip(), path.strip()
        if not sep or not path:
            msg = f'vehicles: {entry!r}: expected NAMESPACE=FILE, e.g. /mw2=vehicle_b.yaml'
            raise ParameterError(msg)
        if not _NAMESPACE.fullmatch(ns):
            msg = (f'vehicles: {entry!r}: {ns!r} is not a namespace (absolute, tokens of '
                   'letters, digits and underscores, e.g. /mw2 or /fleet/mw2)')
            raise ParameterError(msg)
        if any(ns == seen for seen, _ in out):
            msg = f'vehicles: {ns} is given twice'
            raise ParameterError(msg)
        out.append((ns, path))
    return tuple(out)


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
    compiled_physics: bool = option(
        'bool', False, '-', 'step every vehicle with the numba-compiled step (CompiledVehicle): '
        'bit for bit the same states, at a fraction of the CPU; it compiles, or loads its '
        'cache, at start-up (bench/RESULTS.md)', read_only=True)
    vehicles: tuple[str, ...] = option(
        'string_array', (), '-', 'more vehicles in this world, each NAMESPACE=FILE (a vehicle '
        'file read as NAMESPACE/sim_node reads it); stepped with this node\'s own vehicle, '
        'at its physics rate; set at run time to add (spawn) or remove (kill) vehicles')

    def check_rules(self) -> None:
        """Check the clock rate against the physics rate, and the ``vehicles`` entries."""
        fleet(self.vehicles)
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
