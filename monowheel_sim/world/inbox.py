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
"""What arrived for the simulation, in arrival order, for its one writer (no ROS).

Callbacks on other threads never touch the simulation: they :meth:`Inbox.post` what arrived
(a command, a reset, a pause, a parameter change) with its arrival time, or :meth:`Inbox.call`
it and wait for the answer. The simulation's one writer (the pacing loop) :meth:`Inbox.take` s
the arrivals in order and applies each at the step its arrival time belongs to. So commands
are latched in one place, and the simulation's state has one thread that writes it.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
import threading
import time
from typing import Any

__all__ = ['Arrival', 'Inbox', 'InboxClosedError']


class InboxClosedError(RuntimeError):
    """The writer has stopped (shutting down, or failed): nothing posted will be applied."""


@dataclass
class Arrival:
    """One thing that arrived: ``action`` to run by the writer, ``wall_ns`` when it came.

    ``action`` takes no argument; what it returns is the answer to a :meth:`Inbox.call`.
    """

    wall_ns: int
    action: Callable[[], Any]
    done: threading.Event | None = None
    result: Any = None
    error: BaseException | None = field(default=None, repr=False)

    def run(self) -> None:
        """Run the action (writer's thread), keeping its result or error for the caller."""
        try:
            self.result = self.action()
        except Exception as exc:  # handed to the waiting caller, which raises it
            if self.done is None:
                raise
            self.error = exc
        finally:
            if self.done is not None:
                self.done.set()


class Inbox:
    """A thread-safe queue of :class:`Arrival` s; ``wake`` tells the writer something came.

    ``clock_ns`` is the clock of the arrival times (monotonic ns, that of the pacer).
    """

    def __init__(self, wake: Callable[[], None],
                 clock_ns: Callable[[], int] = time.monotonic_ns) -> None:
        """Open the inbox."""
        self._wake = wake
        self._clock = clock_ns
        self._items: deque[Arrival] = deque()
        self._lock = threading.Lock()
        self._closed: str | None = None

    def post(self, action: Callable[[], Any]) -> None:
        """Queue ``action``, stamped now, for the writer; do not wait for it.

        Raises :class:`InboxClosedError` once the writer has stopped.
        """
        self._put(Arrival(self._clock(), action))

    def call(self, action: Callable[[], Any], timeout_s: float = 10.0) -> Any:
        """Queue ``action`` and wait until the writer has run it; return what it returned.

        Raises what the action raised; :class:`InboxClosedError` if the writer stops first;
        :class:`TimeoutError` after ``timeout_s`` [s of wall time].
        """
        arrival = Arrival(self._clock(), action, threading.Event())
        self._put(arrival)
        assert arrival.done is not None
        if not arrival.done.wait(timeout_s):
            msg = f'the simulation did not answer within {timeout_s:g} s'
            raise TimeoutError(msg)
        if arrival.error is not None:
            raise arrival.error
        return arrival.result

    def _put(self, arrival: Arrival) -> None:
        with self._lock:
            if self._closed is not None:
                raise InboxClosedError(self._closed)
            self._items.append(arrival)
        self._wake()

    def take(self) -> list[Arrival]:
        """Return what arrived since the last take, oldest first (writer's thread)."""
        with self._lock:
            items = list(self._items)
            self._items.clear()
        return items

    def close(self, reason: str) -> None:
        """Refuse what comes from now on; callers still waiting get :class:`InboxClosedError`."""
        with self._lock:
            self._closed = reason
            pending = list(self._items)
            self._items.clear()
        for arrival in pending:
            arrival.error = InboxClosedError(reason)
            if arrival.done is not None:
                arrival.done.set()
