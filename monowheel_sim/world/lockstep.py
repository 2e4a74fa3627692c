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
"""The lockstep barrier: one publish period at a time, once every controller has answered.

A *controller* is a publisher of a command topic; the world counts them per topic (the
middleware's publisher counts; it cannot tell whose message is whose). The barrier is
*complete* when each command topic has received, since the period's first state was published,
at least as many messages as it had publishers then (fewer, if some have gone since): every
controller has answered that state. Then the world takes the period; it publishes the next
state and waits again. Nothing depends on wall time but the timeout, so the closed loop is a
function of the controllers' answers only: deterministic at any real-time factor.

Modes:

* ``start``: the first state has not been published; it is, once a controller is there.
* ``locked``: waiting at a boundary, its state published. ``timeout_ns`` [ns of wall time]
  after the state was published without a complete barrier, the world runs ``free``. A wait
  without any controller (a world stepped by ``~/step`` alone) does not time out; a
  controller that comes during it is waited for from then on.
* ``free``: the world runs as without lockstep (the pacer's schedule), and counts answers per
  period; the first period whose barrier is complete locks it again.

No ROS, no threads: the node calls it from its one writer with the publisher counts.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

__all__ = ['Lockstep', 'Verdict']

Mode = Literal['start', 'locked', 'free']


@dataclass(frozen=True)
class Verdict:
    """What a locked world does now: ``go`` (take the period), wait, or ``timed_out``.

    ``wait_ns`` [ns] is how long the timeout still allows (when neither go nor timed out).
    """

    go: bool
    timed_out: bool = False
    wait_ns: int = 0


class Lockstep:
    """The barrier over ``topics`` (the command topics), with a wall-clock ``timeout_ns``."""

    def __init__(self, topics: Sequence[str], timeout_ns: int,
                 clock_ns: Callable[[], int]) -> None:
        """Start in mode ``start``."""
        if timeout_ns <= 0:
            msg = f'lockstep timeout must be > 0 ns, got {timeout_ns!r}'
            raise ValueError(msg)
        self.topics = tuple(topics)
        self.timeout_ns = timeout_ns
        self._clock = clock_ns
        self.mode: Mode = 'start'
        self._need = dict.fromkeys(self.topics, 0)
        self._answers = dict.fromkeys(self.topics, 0)
        self._since_ns = clock_ns()
        self.periods = 0  # periods taken with a complete barrier (total)
        self.timeouts = 0  # times the world fell back to running free (total)

    def set_topics(self, topics: Sequence[str]) -> None:
        """Make ``topics`` the command topics (vehicles came or went).

        A topic kept keeps its counts; a new one needs no answer before the next wait.
        """
        self.topics = tuple(topics)
        self._need = {t: self._need.get(t, 0) for t in self.topics}
        self._answers = {t: self._answers.get(t, 0) for t in self.topics}

    @staticmethod
    def registered(publishers: Mapping[str, int]) -> bool:
        """Whether any controller is there (a publisher of a command topic)."""
        return any(n > 0 for n in publishers.values())

    def wait(self, publishers: Mapping[str, int]) -> None:
        """Wait for the answers of ``publishers`` to the state a boundary has just published."""
        self.mode = 'locked'
        self._need = {t: publishers.get(t, 0) for t in self.topics}
        self._answers = dict.fromkeys(self.topics, 0)
        self._since_ns = self._clock()

    def answer(self, topic: str) -> None:
        """Count a message on command topic ``topic`` (in arrival order, by the writer)."""
        if topic in self._answers:
            self._answers[topic] += 1

    def complete(self, publishers: Mapping[str, int]) -> bool:
        """Whether every controller registered at the wait's start (and still there) answered.

        False without any controller.
        """
        need = {t: min(self._need[t], publishers.get(t, 0)) for t in self.topics}
        return (any(n > 0 for n in need.values())
                and all(self._answers[t] >= need[t] for t in self.topics))

    def missing(self, publishers: Mapping[str, int]) -> str:
        """Say which answers a wait lacks (``cmd_torque 0 of 1, ...``), for a warning."""
        parts = [f'{t} {self._answers[t]} of {min(self._need[t], publishers.get(t, 0))}'
                 for t in self.topics if self._need[t]]
        return ', '.join(parts) or 'no controller'

    def check(self, publishers: Mapping[str, int]) -> Verdict:
        """In mode ``locked``: go, keep waiting, or time out (then the mode is ``free``).

        A wait that began without any controller (a world stepped by ``~/step``) never times
        out; once a controller comes, the wait is for it, and the timeout counts from then.
        """
        if self.complete(publishers):
            self.periods += 1
            return Verdict(go=True)
        if not any(self._need.values()):
            if not self.registered(publishers):
                return Verdict(go=False, wait_ns=self.timeout_ns)
            self.wait(publishers)  # a controller came: wait for it from now
        waited = self._clock() - self._since_ns
        if waited >= self.timeout_ns:
            self.mode = 'free'
            self.timeouts += 1
            self._need = {t: publishers.get(t, 0) for t in self.topics}
            self._answers = dict.fromkeys(self.topics, 0)
            return Verdict(go=False, timed_out=True)
        return Verdict(go=False, wait_ns=self.timeout_ns - waited)

    def free_boundary(self, publishers: Mapping[str, int]) -> bool:
        """Lock again, in mode ``free``, at a boundary whose state was just published, if due.

        True (and the world waits at this boundary) if every controller registered at the
        previous boundary answered during the period; otherwise the count starts anew.
        """
        if self.complete(publishers):
            self.wait(publishers)
            return True
        self._need = {t: publishers.get(t, 0) for t in self.topics}
        self._answers = dict.fromkeys(self.topics, 0)
        return False
