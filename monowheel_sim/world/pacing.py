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
"""When a fixed-step simulation steps: the wall-clock schedule (no ROS, no threads).

A :class:`Pacer` maps wall time to the step the simulation should have reached, and says how
long to sleep until the next publish boundary is due. It decides nothing about the physics:
the trajectory is a function of the steps at which commands take effect, and the pacer only
says which step a wall time belongs to.

* ``real_time_factor`` f > 0: the step due at wall time ``w`` is
  ``k_a + floor((w - w_a) * f * rate)`` from the anchor (``w_a``, ``k_a``), set by
  :meth:`Pacer.restart` (start-up, reset, resume, rate change). A turn that finds more than
  ``max_catch_up_s`` of sim time due integrates that much and drops the rest: an *overrun*,
  counted; the anchor moves so that the dropped time is not owed later. A turn that finds
  more than two publish periods due is a *catch-up*, counted.
* f = 0 (as fast as possible): one publish period per turn, no sleep; a wall time belongs to
  the step the simulation is at.
* Paused: nothing is due, the sleep is unbounded; :meth:`Pacer.resume` runs again.

The clock is injected (``clock_ns``: monotonic nanoseconds), so that the tests drive it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import math

__all__ = ['WAKE_MARGIN_NS', 'Pacer', 'TickStats', 'Turn']

#: The pacing loop wakes this long after a publish boundary is due, so that rounding of the
#: due time never leaves the boundary one step short [ns].
WAKE_MARGIN_NS = 1_000


@dataclass(frozen=True)
class Turn:
    """What one turn of the pacing loop does: take ``steps``, of which none were dropped.

    ``dropped`` [steps] is the sim time an overrun gave up (0 without one).
    """

    steps: int
    dropped: int = 0


@dataclass
class TickStats:
    """Wake-up periods [s] of the pacing loop since the last :meth:`Pacer.take_stats`."""

    ticks: int = 0
    period_sum: float = 0.0
    period_sq: float = 0.0
    period_max_dev: float = 0.0
    overruns: int = 0

    @property
    def mean(self) -> float:
        """Mean period [s] (0 without ticks)."""
        return self.period_sum / self.ticks if self.ticks else 0.0

    @property
    def std(self) -> float:
        """Standard deviation of the period [s] (0 without ticks)."""
        if not self.ticks:
            return 0.0
        mean = self.mean
        return math.sqrt(max(self.period_sq / self.ticks - mean * mean, 0.0))


class Pacer:
    """The wall-clock schedule of a fixed-step simulation with publish boundaries.

    ``physics_rate_hz`` [Hz] is 1/dt; ``boundary_steps`` the steps between two publish
    boundaries (the loop wakes once per boundary); ``real_time_factor`` [1] sim seconds per
    wall second (0: as fast as possible); ``max_catch_up_s`` [s of sim time] the most one turn
    integrates.
    """

    def __init__(self, clock_ns: Callable[[], int], *, physics_rate_hz: float,
                 boundary_steps: int, real_time_factor: float,
                 max_catch_up_s: float = 0.1) -> None:
        """Configure; the schedule starts at step 0 now."""
        self._clock = clock_ns
        self.catch_ups = 0  # turns that found more than two publish periods due (total)
        self.overruns = 0  # turns that dropped sim time (total)
        self.stats = TickStats()
        self.paused = False
        self._max_catch_up_s = max_catch_up_s
        self._anchor_ns = 0
        self._anchor_k = 0
        self._last_tick_ns: int | None = None
        self.configure(physics_rate_hz=physics_rate_hz, boundary_steps=boundary_steps,
                       real_time_factor=real_time_factor)
        self.restart(0)

    def configure(self, *, physics_rate_hz: float, boundary_steps: int,
                  real_time_factor: float) -> None:
        """Set the rates (takes effect at the next :meth:`restart`)."""
        if not (physics_rate_hz > 0.0 and boundary_steps >= 1 and real_time_factor >= 0.0):
            msg = (f'pacer: rate {physics_rate_hz!r} Hz, {boundary_steps!r} steps per '
                   f'boundary, real-time factor {real_time_factor!r}: out of range')
            raise ValueError(msg)
        self.physics_rate_hz = physics_rate_hz
        self.boundary_steps = boundary_steps
        self.real_time_factor = real_time_factor
        self.max_steps = max(boundary_steps, math.ceil(self._max_catch_up_s * physics_rate_hz))
        if real_time_factor > 0.0:
            self.tick_period_s = boundary_steps / (physics_rate_hz * real_time_factor)
            self._wall_ns_per_step = 1e9 / (real_time_factor * physics_rate_hz)
        else:
            self.tick_period_s = self._wall_ns_per_step = 0.0

    def restart(self, k: int) -> None:
        """Anchor the schedule: step ``k`` is due now (start-up, reset, new rates).

        A paused schedule stays paused (and is anchored anew by :meth:`resume`).
        """
        self._anchor_ns = self._clock()
        self._anchor_k = k
        self._last_tick_ns = None

    def pause(self) -> None:
        """Stop the schedule: nothing is due until :meth:`resume`."""
        self.paused = True

    def resume(self, k: int) -> None:
        """Run again from step ``k``, due now: the paused wall time is not owed."""
        self.paused = False
        self.restart(k)

    def step_at(self, wall_ns: int, k: int) -> int:
        """Return the step the schedule had reached at ``wall_ns`` [ns], at least ``k``.

        ``k`` is the step the simulation is at: with f = 0 or paused it is the answer.
        """
        if self.paused or self.real_time_factor <= 0.0:
            return k
        elapsed = (wall_ns - self._anchor_ns) * 1e-9
        due = self._anchor_k + math.floor(
            elapsed * self.real_time_factor * self.physics_rate_hz + 1e-9)
        return max(due, k)

    def steps_due(self, k: int, wall_ns: int | None = None) -> Turn:
        """Return the steps to take from ``k`` to reach the step due at ``wall_ns`` (now).

        More than ``max_steps`` is an overrun: ``max_steps`` are taken, the rest dropped, and
        the anchor moves to ``wall_ns`` at the step reached. With f = 0: up to the next
        boundary. Paused: none.
        """
        if self.paused:
            return Turn(0)
        if self.real_time_factor <= 0.0:
            return Turn(self.boundary_steps - k % self.boundary_steps)
        now = self._clock() if wall_ns is None else wall_ns
        n = self.step_at(now, k) - k
        if n > 2 * self.boundary_steps:
            self.catch_ups += 1
        if n <= self.max_steps:
            return Turn(n)
        self.overruns += 1
        self.stats.overruns += 1
        self._anchor_ns = now
        self._anchor_k = k + self.max_steps
        return Turn(self.max_steps, n - self.max_steps)

    def tick(self) -> None:
        """Record a wake-up of the pacing loop (for the period statistics, f > 0)."""
        now = self._clock()
        if self._last_tick_ns is not None:
            s = self.stats
            period = (now - self._last_tick_ns) * 1e-9
            s.ticks += 1
            s.period_sum += period
            s.period_sq += period * period
            s.period_max_dev = max(s.period_max_dev, abs(period - self.tick_period_s))
        self._last_tick_ns = now

    def sleep_s(self, k: int) -> float | None:
        """Return how long to sleep [s] at step ``k`` until the next boundary is due.

        None: paused (sleep until woken). 0 with f = 0. Negative when the boundary is late.
        """
        if self.paused:
            return None
        if self.real_time_factor <= 0.0:
            return 0.0
        k_next = (k // self.boundary_steps + 1) * self.boundary_steps
        due = self._anchor_ns + math.ceil((k_next - self._anchor_k) * self._wall_ns_per_step)
        return (due + WAKE_MARGIN_NS - self._clock()) * 1e-9

    def take_stats(self) -> TickStats:
        """Return the period statistics gathered so far and start a new window."""
        stats, self.stats = self.stats, TickStats()
        return stats
