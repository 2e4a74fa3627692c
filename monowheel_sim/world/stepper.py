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
"""Deterministic fixed-step simulation of the vehicle with latched commands (no ROS here).

The world owns a :class:`Stepper` and only decides *when* to call :meth:`Stepper.step`; the
trajectory is a function of the initial state and of the step index at which each command
took effect, never of wall-clock timing. Sim time is ``t_k = k * dt`` with an integer step
counter ``k`` (floats are never accumulated), which is exactly the time grid of
:func:`monowheel_sim.model.simulate`, so the node reproduces the offline reference bit for bit:

* a command received while the simulation is at step ``k`` is held from step ``k`` on;
* the held command is the request over each step, as in :func:`~monowheel_sim.model.simulate`:
  the integrator applies the vehicle's limits at every instant of the step;
* ``cmd_timeout`` is counted in whole steps of sim time since the command was received.

``compiled=True`` takes the steps with :class:`~monowheel_sim.model.batch.CompiledVehicle`
(numba), a run of steps with the same couples at a time: bit for bit the same states.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from ..model import InputError, MonowheelModel, State
from ..model.integrator import advance

__all__ = ['Command', 'CommandError', 'Stepper']


class CommandError(InputError):
    """A command is non-finite or outside its range; the last valid command stays in force."""


@dataclass
class Command:
    """One command stream (engine torque or brake): the last valid value and when it came."""

    name: str
    value: float = 0.0
    received_step: int | None = None  # None: never received (or cleared by a reset)
    timed_out: bool = False
    reported: bool = False  # the node has logged the current timeout

    def at(self, k: int, timeout_steps: int) -> float:
        """Return the value in force over step ``k`` (0 if timed out or never set)."""
        if self.received_step is None:
            return 0.0
        if timeout_steps and k - self.received_step >= timeout_steps:
            self.timed_out = True
            return 0.0
        return self.value

    def window(self, timeout_steps: int) -> tuple[float, float]:
        """Return ``(value, end)``: :meth:`at` is ``value`` for steps ``k < end``, 0 from ``end``.

        ``end`` is ``-inf`` if never set and ``inf`` without a timeout, so that one comparison
        per step replaces :meth:`at` in :meth:`Stepper.run`.
        """
        if self.received_step is None:
            return 0.0, -math.inf
        if not timeout_steps:
            return self.value, math.inf
        return self.value, self.received_step + timeout_steps


def _state(row: Any) -> State:
    """Return a row of CompiledVehicle's states as a state tuple of Python floats."""
    return (float(row[0]), float(row[1]), float(row[2]), float(row[3]), float(row[4]),
            float(row[5]), float(row[6]), float(row[7]))


class Stepper:
    """The simulation's state, step counter, commands and fault status.

    ``last_request`` holds the couples (Ce, Cb) requested over the last step: the commands held,
    0 once timed out, a negative brake as 0, exactly what :func:`~monowheel_sim.model.simulate`
    passes to the integrator, which applies the vehicle's limits (the engine's envelope, the
    rev limiter, the brake's maximum) at every instant of the step. The state topics report the
    state at ``t_k`` with the couples that acted up to it (the left limit):
    :meth:`~monowheel_sim.model.MonowheelModel.evaluate` of ``last_request`` at that state.
    """

    def __init__(self, model: MonowheelModel, dt: float, initial_state: Sequence[float],
                 cmd_timeout: float = 0.0, *, compiled: bool = False) -> None:
        """Start at step 0 in ``initial_state``; ``dt`` [s] is the fixed physics step.

        ``compiled``: step with the compiled single-vehicle step (module docstring).
        """
        self.model = model
        self.compiled = compiled
        self._vehicle: Any = None  # the CompiledVehicle of ``model`` (made on first use)
        self.dt = float(dt)
        self.k = 0
        self.state: State = model.check_state(initial_state)
        self.torque = Command('cmd_torque')
        self.brake = Command('cmd_brake')
        self.timeout_steps = 0
        self.set_timeout(cmd_timeout)
        self.last_request: tuple[float, float] = (0.0, 0.0)
        # Whether the last step ended at ``state`` with ``last_request`` and this model: the
        # next step with the same couples needs no new decision of the tyre's contact mode.
        self._checked = False
        self.failure: str | None = None  # set when the state became non-finite: frozen
        self.rejected = 0

    # ------------------------------------------------------------------ commands

    def set_timeout(self, cmd_timeout: float) -> None:
        """Commands older than ``cmd_timeout`` s of sim time go to zero (0 disables)."""
        self.timeout_steps = math.ceil(cmd_timeout / self.dt - 1e-9) if cmd_timeout > 0 else 0

    def command(self, which: str, value: float) -> None:
        """Hold ``value`` for ``'torque'`` (Ce, N m) or ``'brake'`` (Cb >= 0, N m) from step k.

        Raises :class:`CommandError` (and counts it) for a non-finite value or a negative
        brake; the previous command is kept.
        """
        self.commands({which: value})

    def commands(self, values: Mapping[str, float]) -> None:
        """Hold each of ``values`` (``'torque'`` and/or ``'brake'``) from step k, all or none.

        Raises :class:`CommandError` (and counts one rejection) if any value is non-finite or
        the brake negative: then no command changes.
        """
        checked = []
        for which, value in values.items():
            cmd = self.torque if which == 'torque' else self.brake
            x = float(value)
            if not math.isfinite(x):
                self.rejected += 1
                msg = f'{cmd.name}: must be finite, got {x!r}; keeping {cmd.value!r}'
                raise CommandError(msg)
            if which == 'brake' and x < 0.0:
                self.rejected += 1
                msg = f'{cmd.name}: must be >= 0 N m, got {x!r}; keeping {cmd.value!r}'
                raise CommandError(msg)
            checked.append((cmd, x))
        for cmd, x in checked:
            cmd.value, cmd.received_step, cmd.timed_out, cmd.reported = x, self.k, False, False

    def requested(self) -> tuple[float, float]:
        """Return the (Ce, Cb) commands in force at the current step, before limits."""
        return self.torque.at(self.k, self.timeout_steps), self.brake.at(
            self.k, self.timeout_steps)

    # ------------------------------------------------------------------ time

    @property
    def time(self) -> float:
        """Sim time t_k = k * dt [s] (the grid of :func:`~monowheel_sim.model.simulate`)."""
        return self.k * self.dt

    def step(self) -> bool:
        """Advance one step; False (and nothing changes) if frozen or the step fails.

        A step that raises or yields a non-finite state freezes the simulation: ``failure``
        says why, the last finite state is kept, and only :meth:`reset` resumes.
        """
        return self.run(1) == 1

    def run(self, n: int) -> int:
        """Advance up to ``n`` steps exactly as ``n`` calls of :meth:`step`; return how many.

        Fewer than ``n`` only if the simulation is or becomes frozen. The commands cannot change
        during a run, so each one's value and timeout step are looked up once, not per step
        (the loop is the node's hot path: it costs about as much as the core's step otherwise).
        """
        if self.failure is not None or n <= 0:
            return 0
        if self.compiled:
            return self._run_compiled(n)
        model, dt = self.model, self.dt
        isfinite = math.isfinite
        ce_held, ce_end = self.torque.window(self.timeout_steps)
        cb_held, cb_end = self.brake.window(self.timeout_steps)
        k0 = k = self.k
        k_stop = k0 + n
        x, request, checked = self.state, self.last_request, self._checked
        try:
            while k < k_stop:
                ce = ce_held if k < ce_end else 0.0
                cb = cb_held if k < cb_end else 0.0
                if cb < 0.0:
                    cb = 0.0  # the brake's range is [0, max_brake_torque], as in simulate
                # Commands were validated on arrival, the state is checked below: no re-check.
                # The limits act inside the step (clamping here first would lose the instant
                # at which a bound changes within it, e.g. the engine speed coming back below
                # the rev limiter).
                new = advance(model, x, ce, cb, dt, not checked or (ce, cb) != request)
                # All 8: the contact's coordinates too (slip, slip speed, clearance, its rate).
                if not (isfinite(new[0]) and isfinite(new[1]) and isfinite(new[2])
                        and isfinite(new[3]) and isfinite(new[4]) and isfinite(new[5])
                        and isfinite(new[6]) and isfinite(new[7])):
                    self.failure = (f'step {k} (t = {k * dt:.6f} s): non-finite state '
                                    f'{new!r}')
                    break
                x, request, checked = new, (ce, cb), True
                k += 1
        except (ArithmeticError, ValueError) as exc:
            self.failure = f'step {k} (t = {k * dt:.6f} s): {exc}'
        return self._finish(k0, k, x, request, ce_end, cb_end)

    def _finish(self, k0: int, k: int, x: State, request: tuple[float, float], ce_end: float,
                cb_end: float) -> int:
        """End a run at step ``k``: mark the timeouts it reached, keep the state; the count."""
        # The last step whose couples were looked up (as at() would have been called for it).
        last = k if self.failure is not None else k - 1
        if last >= ce_end > -math.inf:
            self.torque.timed_out = True
        if last >= cb_end > -math.inf:
            self.brake.timed_out = True
        self.k, self.state, self.last_request = k, x, request
        self._checked = k > k0 or self._checked
        return k - k0

    def _run_compiled(self, n: int) -> int:
        """:meth:`run` with the compiled step: one call per run of steps with equal couples."""
        if self._vehicle is None:
            from ..model.batch import CompiledVehicle  # numba: only where it is asked for

            self._vehicle = CompiledVehicle(self.model)
        dt = self.dt
        ce_held, ce_end = self.torque.window(self.timeout_steps)
        cb_held, cb_end = self.brake.window(self.timeout_steps)
        k0 = k = self.k
        k_stop = k0 + n
        x, request = self.state, self.last_request
        while k < k_stop:
            ce = ce_held if k < ce_end else 0.0
            cb = cb_held if k < cb_end else 0.0
            if cb < 0.0:
                cb = 0.0  # the brake's range is [0, max_brake_torque], as in simulate
            end = k_stop  # the couples are held up to the first timeout within the run
            for timeout in (ce_end, cb_end):
                if k < timeout < end:
                    end = int(timeout)
            try:
                states = self._vehicle.run(x, ce, cb, dt, end - k)
            except (ArithmeticError, ValueError) as exc:
                self.failure = f'step {k} (t = {k * dt:.6f} s): {exc}'
                break
            finite = np.isfinite(states).all(axis=1)
            if not finite.all():
                bad = int(np.argmin(finite))
                if bad:
                    x, request = _state(states[bad - 1]), (ce, cb)
                k += bad
                self.failure = (f'step {k} (t = {k * dt:.6f} s): non-finite state '
                                f'{_state(states[bad])!r}')
                break
            x, request = _state(states[-1]), (ce, cb)
            k = end
        return self._finish(k0, k, x, request, ce_end, cb_end)

    def reset(self, initial_state: Sequence[float]) -> None:
        """Back to ``initial_state`` with commands cleared and any fault cleared; k continues."""
        self.state = self.model.check_state(initial_state)
        self.last_request = (0.0, 0.0)
        self._checked = False
        self.failure = None
        for cmd in (self.torque, self.brake):
            cmd.value, cmd.received_step, cmd.timed_out, cmd.reported = 0.0, None, False, False

    def set_model(self, model: MonowheelModel) -> None:
        """Use ``model`` (new vehicle parameters) from the next step on; the state is kept."""
        self.model = model
        self._checked = False
        self._vehicle = None
