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
"""The loop delay: how far the sim has run past the state a command is computed from.

``controller_node`` reads ``joint_states`` twice: a keep-last-10 reader whose samples it
controls on (in order, so when the sim outpaces it they come from a backlog), and a
keep-last-1 reader that only tells it the newest sim time the sim has published.
:class:`LoopDelayMeter` turns that into the loop delay of a command about to be sent:

    delay = t_newest + rate * (wall_now - wall_newest) - t_state          [s of sim time]

``t_newest`` is the newest stamp seen (received at wall time ``wall_newest``), ``rate`` the
sim seconds per wall second observed over the last :data:`RATE_WINDOW_S` of wall time (the
real-time factor the sim achieves, 0 while it is paused), and ``t_state`` the stamp of the
state the command is computed from. The extrapolation covers the wall time since the newest
stamp arrived (the controller's own processing, or a stall), up to :data:`MAX_EXTRAPOLATION_S`.
What the measure leaves out (the transport of the command and the sim's latching of it at its
next step, about one publish period of sim time) makes it a slight underestimate.

:meth:`LoopDelayMeter.worst` is the largest delay measured over the last :data:`HOLD_S` of wall
time, which the node hands to the controller as well: a controller that fell far behind in that
second may do so again, so it resumes only after a second of wall time without (at factor 0 a
fresh spell of a few milliseconds is a quarter of a second of sim time, and it does not last).
This module does not import ROS.
"""

from __future__ import annotations

from collections import deque
import math

__all__ = ['HOLD_S', 'LAG_HISTORY_S', 'MATCH_ABSOLUTE', 'MATCH_RELATIVE', 'MAX_EXTRAPOLATION_S',
           'MISS_LIMIT', 'RATE_WINDOW_S', 'SAMPLE_SPACING_S', 'STUCK_RATE', 'CommandLag',
           'LoopDelayMeter']

#: Wall time [s] over which the sim's rate (sim s per wall s) is measured.
RATE_WINDOW_S = 0.25
#: Wall time [s] over which :meth:`LoopDelayMeter.worst` keeps the largest delay.
HOLD_S = 1.0
#: Wall time [s] between two samples kept for the rate.
SAMPLE_SPACING_S = 0.01
#: Longest wall time [s] the newest stamp is extrapolated over (a sim that stopped publishing,
#: paused or gone, is not assumed to run on for longer).
MAX_EXTRAPOLATION_S = 0.25


class LoopDelayMeter:
    """Newest sim time seen and the sim's rate; the loop delay of a command (module docstring).

    Times: ``sim`` [s] are stamps of the sim's messages, ``wall`` [s] any monotonic clock.
    """

    def __init__(self) -> None:
        self._samples: deque[tuple[float, float]] = deque()  # (wall, sim), sim increasing
        self._delays: deque[tuple[float, float]] = deque()  # (wall, delay), maxima decreasing
        self.newest: float | None = None
        self._newest_wall = 0.0
        self.rate = 0.0

    def reset(self) -> None:
        """Forget everything (the sim restarted: its clock went back)."""
        self._samples.clear()
        self._delays.clear()
        self.newest = None
        self.rate = 0.0

    def observe(self, sim: float, wall: float) -> None:
        """Record a stamp ``sim`` [s] received at ``wall`` [s]; older stamps are ignored."""
        if self.newest is not None and sim <= self.newest:
            return
        self.newest = sim
        self._newest_wall = wall
        samples = self._samples
        if samples and wall - samples[-1][0] < SAMPLE_SPACING_S:
            return
        samples.append((wall, sim))
        while len(samples) > 2 and wall - samples[1][0] >= RATE_WINDOW_S:
            samples.popleft()
        w0, s0 = samples[0]
        if wall - w0 >= 0.5 * RATE_WINDOW_S:
            self.rate = (sim - s0) / (wall - w0)

    def delay(self, state_time: float, wall: float) -> float:
        """Return the loop delay [s of sim time] of a command computed now from ``state_time``.

        The sim time reached by now (the newest stamp, extrapolated at the measured rate) minus
        ``state_time``; 0 before any stamp was observed, never negative.
        """
        if self.newest is None:
            return 0.0
        elapsed = min(max(wall - self._newest_wall, 0.0), MAX_EXTRAPOLATION_S)
        # A sim that went quiet (paused) for longer than the window has no current rate.
        rate = self.rate if wall - self._newest_wall <= RATE_WINDOW_S else 0.0
        return max(self.newest + rate * elapsed - state_time, 0.0)

    def worst(self, delay: float, wall: float) -> float:
        """Record ``delay`` [s] measured at ``wall`` [s]; return the largest of the last second.

        The last :data:`HOLD_S` of wall time, that is.
        """
        delays = self._delays
        while delays and delays[-1][1] <= delay:
            delays.pop()  # never the largest again: this one is larger and newer
        delays.append((wall, delay))
        while wall - delays[0][0] > HOLD_S:
            delays.popleft()
        return delays[0][1]


#: Sim time [s] of commands :class:`CommandLag` keeps to match the applied couple against.
LAG_HISTORY_S = 2.0
#: An applied and a sent wheel couple match within this [N m] plus :data:`MATCH_RELATIVE`.
MATCH_ABSOLUTE = 2.0
MATCH_RELATIVE = 0.02
#: Samples in a row whose applied couple matches no command sent: the sim is applying
#: something the controller did not send lately (its command timeout's zero, or commands
#: older than the history): the lag is unbounded.
MISS_LIMIT = 5
#: Below this relative rate [rad/s] of wheel and frame the brake may be stuck, and the couple
#: it passes is its reaction, not the command: the applied couple then says nothing.
STUCK_RATE = 0.05


class CommandLag:
    """The loop delay as the sim saw it: which command was in force at a state it published.

    The sim reports the couples of the step that ended at each ``joint_states`` stamp in the
    frame joint's effort, ``-(ne Ce - Cb_frame - c (theta2' - theta1'))``, so the wheel couple
    it applied is ``tau_a = -effort + c (theta2' - theta1')``. Matched against the commands
    sent (each with the stamp of the state it was computed from), the newest command within
    :data:`MATCH_ABSOLUTE` + :data:`MATCH_RELATIVE` of ``tau_a`` is the one in force at ``t``;
    the command sent after it, computed from the state at ``t_next``, had not taken effect by
    ``t``: its loop delay is at least ``t - t_next``. That is what the stamps alone cannot
    show (a sim that is slow to take its commands, a command queue that backs up). A stall of
    the controller shows no lag: nothing was sent after the command the sim held. Equal
    commands make it a lower bound, which is harmless: a stale couple equal to a fresh one is
    the fresh one. An applied couple that matches no command sent, :data:`MISS_LIMIT` samples
    in a row, is one the controller did not send lately: the lag is then infinite. (It
    assumes the controller's vehicle: the bearing damping ``c`` is the sim's.) This module
    does not import ROS.
    """

    def __init__(self) -> None:
        self._sent: deque[tuple[float, float]] = deque()  # (source stamp [s], wheel couple)
        self._misses = 0

    def reset(self) -> None:
        """Forget the commands sent (the sim reset or restarted: it cleared its commands)."""
        self._sent.clear()
        self._misses = 0

    def sent(self, source_time: float, tau: float) -> None:
        """Record a command of wheel couple ``tau`` [N m] computed from a state.

        ``source_time`` [s] is that state's stamp.
        """
        sent = self._sent
        if sent and source_time < sent[-1][0]:
            sent.clear()  # time went back: the sim restarted
        sent.append((source_time, tau))
        while source_time - sent[0][0] > LAG_HISTORY_S:
            sent.popleft()

    def lag(self, time: float, applied: float, informative: bool = True) -> float | None:
        """Return how long [s of sim time] the sim had kept a sent command waiting at ``time``.

        ``applied`` is the wheel couple [N m] the sim applied over the step that ended at
        ``time``: ``time - t_next`` for the command sent after the one in force (0 if none was
        sent after it before ``time``). None when nothing can be said: ``informative`` false
        (a brake that may be stuck), no command sent before ``time``, or no command matches
        (a single mismatch is no lag: the sim takes the engine and brake commands as two
        streams, and for a step it may apply a new engine couple with the old brake). Math.inf
        after :data:`MISS_LIMIT` mismatches in a row.
        """
        if not informative:
            return None
        tolerance = MATCH_ABSOLUTE + MATCH_RELATIVE * abs(applied)
        after: float | None = None  # source stamp of the command sent after the one checked
        checked = False
        for source, tau in reversed(self._sent):
            if source >= time:
                after = None  # computed from a state at or after ``time``: not yet due
                continue
            checked = True
            if abs(tau - applied) <= tolerance:
                self._misses = 0
                return 0.0 if after is None else time - after
            after = source
        if not checked:
            return None
        self._misses += 1
        return math.inf if self._misses >= MISS_LIMIT else None
