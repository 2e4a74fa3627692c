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
"""Offline closed loop: the model and :class:`SpeedController` in one process, no ROS.

The same arrangement as ``sim_node`` + ``controller_node``: physics in fixed steps with the
couples held and passed through :func:`~monowheel_sim.model.limit_couples` at each step's start
state, the controller sampling the state every control period and its command taking effect
``delay_steps`` physics steps later (the transport delay of the ROS loop). Used by the tests
to check the controller quickly, and to compare with the ROS run.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..model import MonowheelModel, limit_couples
from ..model.dynamics import State
from .controller import ControlOutput, SpeedController

__all__ = ['ClosedLoopRun', 'run_closed_loop']


@dataclass(frozen=True)
class ClosedLoopRun:
    """Samples at every control period: time [s], state rows, and the controller outputs."""

    time: npt.NDArray[np.float64]
    state: npt.NDArray[np.float64]
    outputs: list[ControlOutput]

    @property
    def speed(self) -> npt.NDArray[np.float64]:
        """Forward speed R * theta2' [m/s]."""
        return np.array([o.speed for o in self.outputs])

    @property
    def frame_angle(self) -> npt.NDArray[np.float64]:
        """Frame angle from hanging [rad]."""
        return np.array([o.frame_angle for o in self.outputs])


def run_closed_loop(model: MonowheelModel, controller: SpeedController,
                    setpoint: Callable[[float], float], duration: float, *,
                    dt: float = 1e-3, delay_steps: int = 1,
                    initial_state: State = (0.0, 0.0, 0.0, 0.0),
                    stop: Callable[[State], bool] | None = None) -> ClosedLoopRun:
    """Run the loop for ``duration`` [s] of sim time with set-point ``setpoint(t)`` [m/s].

    ``stop(state)`` may end the run early (e.g. once the frame has overturned).
    """
    per = max(1, round(controller.options.period / dt))
    n = round(duration / dt)
    state: State = initial_state
    pending: list[tuple[int, float, float]] = []
    ce = cb = 0.0
    times, states, outputs = [], [], []
    for k in range(n + 1):
        t = k * dt
        if k % per == 0:
            out = controller.update(t, state, setpoint(t))
            pending.append((k + delay_steps, out.engine_torque, out.brake_torque))
            times.append(t)
            states.append(state)
            outputs.append(out)
            if stop is not None and stop(state):
                break
        while pending and pending[0][0] <= k:
            _, ce, cb = pending.pop(0)
        if k == n:
            break
        ce_l, cb_l = limit_couples(model.params, ce, cb, model.engine_speed(state))
        state = model.step(state, ce_l, cb_l, dt)
    return ClosedLoopRun(np.array(times), np.array(states), outputs)
