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
``delay_steps`` physics steps later (the transport delay of the ROS loop; a function of the
sample's step for a delay that varies, as when the sim outpaces the controller). Commands take
effect in the order they were sent, as on a reliable stream, and ``cmd_timeout`` zeroes the
held couples as sim_node's does. Used by the tests to check the controller quickly, and to
compare with the ROS run.

The controller gets what controller_node gets: the model's 8-value state (controller_node
builds it from joint_states and odom: the wheel centre's position and speed along the road,
its height), so that it sees the tyre slide or lift off exactly as it happens. With
``tyre_measured`` false it gets the 4 rolling values only (theta1, theta2, theta1',
theta2'), as a controller that assumes rolling.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
import math

import numpy as np
import numpy.typing as npt

from ..model import MonowheelModel, limit_couples
from ..model.dynamics import State
from ..model.measures import frame_angle
from .controller import ControlOutput, SpeedController

__all__ = ['ClosedLoopRun', 'run_closed_loop']


@dataclass(frozen=True)
class ClosedLoopRun:
    """Samples at every control period: time [s], state rows (8 values), the controller outputs.

    Over every physics step, not only the sampled ones: ``peak_frame_angle`` is the largest
    |frame angle from hanging| [rad]; ``sliding_time`` and ``flight_time`` [s] the sim time
    the tyre slid and flew; ``departed`` [s] the end of the first step in which it left
    rolling (NaN: it rolled throughout); ``peak_slip_speed`` the largest |slip speed| [m/s];
    ``distance`` [m] the wheel centre's travel along the road, start to end.
    """

    time: npt.NDArray[np.float64]
    state: npt.NDArray[np.float64]
    outputs: list[ControlOutput]
    peak_frame_angle: float = 0.0
    sliding_time: float = 0.0
    flight_time: float = 0.0
    departed: float = math.nan
    peak_slip_speed: float = 0.0
    distance: float = 0.0

    @property
    def speed(self) -> npt.NDArray[np.float64]:
        """The controller's measured speed [m/s]: the wheel centre's along the road (odom's).

        ``R theta2'`` with ``tyre_measured`` false.
        """
        return np.array([o.speed for o in self.outputs])

    @property
    def frame_angle(self) -> npt.NDArray[np.float64]:
        """Frame angle from hanging [rad]."""
        return np.array([o.frame_angle for o in self.outputs])


def run_closed_loop(model: MonowheelModel, controller: SpeedController,
                    setpoint: Callable[[float], float], duration: float, *,
                    dt: float = 1e-3, delay_steps: int | Callable[[int], int] = 1,
                    initial_state: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
                    stop: Callable[[State], bool] | None = None,
                    cmd_timeout: float = 0.0,
                    report_delay: bool = False,
                    tyre_measured: bool = True) -> ClosedLoopRun:
    """Run the loop for ``duration`` [s] of sim time with set-point ``setpoint(t)`` [m/s].

    ``delay_steps`` (an int, or a function of the sample's step) is the number of physics
    steps from a state sample to its command taking effect, at the earliest: commands take
    effect in order. ``report_delay`` hands the delay that results [s] to the controller as
    its measured loop delay. ``cmd_timeout`` [s] (0: none) zeroes
    the couples when no command has taken effect for that long, as sim_node does.
    ``stop(state)`` may end the run early (e.g. once the frame has overturned).
    ``initial_state`` has 4 values (rolling) or 8; ``tyre_measured`` (module docstring).
    """
    per = max(1, round(controller.options.period / dt))
    n = round(duration / dt)
    timeout_steps = math.ceil(cmd_timeout / dt - 1e-9) if cmd_timeout > 0.0 else 0
    state: State = model.check_state(initial_state)
    pending: list[tuple[int, float, float]] = []
    ce = cb = 0.0
    last_effect = -1
    received = 0
    times, states, outputs = [], [], []
    alpha = model.params.body_cog_angle
    radius = model.params.wheel_radius
    start = radius * state[1] + state[4]
    peak = peak_slip = sliding = flight = 0.0
    departed = math.nan
    for k in range(n + 1):
        t = k * dt
        peak = max(peak, abs(frame_angle(alpha, state[0])))
        peak_slip = max(peak_slip, abs(state[5]))
        if k % per == 0:
            d = delay_steps(k) if callable(delay_steps) else delay_steps
            # In order: a command never takes effect before the one sent before it.
            last_effect = max(last_effect, k + d)
            delay = (last_effect - k) * dt if report_delay else None
            measured = state if tyre_measured else state[:4]
            out = controller.update(t, measured, setpoint(t), delay)
            pending.append((last_effect, out.engine_torque, out.brake_torque))
            times.append(t)
            states.append(state)
            outputs.append(out)
            if stop is not None and stop(state):
                break
        while pending and pending[0][0] <= k:
            _, ce, cb = pending.pop(0)
            received = k
        if timeout_steps and k - received >= timeout_steps:
            ce = cb = 0.0
        if k == n:
            break
        ce_l, cb_l = limit_couples(model.params, ce, cb, model.engine_speed(state))
        state = model.step(state, ce_l, cb_l, dt)
        rolled = state[5] == 0.0 and state[6] == 0.0 and state[7] == 0.0
        if not rolled:
            # Exactly: rolling is slip speed, clearance and its rate all 0 (dynamics.State).
            if state[6] > 0.0:
                flight += dt
            else:
                sliding += dt
            if math.isnan(departed):
                departed = (k + 1) * dt
    distance = radius * state[1] + state[4] - start
    return ClosedLoopRun(np.array(times), np.array(states), outputs, peak, sliding, flight,
                         departed, peak_slip, distance)
