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
"""sim_node's ``/diagnostics``: the timing, commands and vehicle statuses of one window.

:class:`Window` gathers what happens between two diagnostics messages; :func:`statuses` turns
it, with the simulation and the pacer, into the three ``DiagnosticStatus`` es
(``docs/ros_interfaces.md`` lists their keys). The node only publishes them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
import time

from diagnostic_msgs.msg import DiagnosticStatus

from ..model import MonowheelModel
from ..world.pacing import Pacer, TickStats
from ..world.stepper import Stepper
from .interfaces import HARDWARE_ID, status_name
from .messages import diagnostic_status

__all__ = ['Totals', 'Window', 'statuses', 'vehicle_statuses']

_OK, _WARN, _ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


@dataclass
class Window:
    """What happened between two diagnostics messages: from wall ``wall_ns`` and step ``k``."""

    wall_ns: int
    k: int
    rejected: int = 0  # the stepper's rejected total at the window's start
    cpu: float = field(default_factory=time.process_time)
    slip_margin: float = 0.0
    min_fy: float = math.inf
    overturned: bool = False
    paused_ns: int = 0


@dataclass
class Totals:
    """The node's running totals since start-up (and the frame's peak since ~/reset)."""

    publish_failures: int = 0
    timeouts: int = 0
    frame_peak: float = 0.0


def statuses(node_name: str, now_ns: int, window: Window, ticks: TickStats, pacer: Pacer,
             sim: Stepper, model: MonowheelModel, totals: Totals, *, paused: bool
             ) -> list[DiagnosticStatus]:
    """Return the timing, commands and vehicle statuses of ``window`` up to ``now_ns``.

    ``node_name`` is the node's fully qualified name (the statuses are named after it);
    ``ticks`` the pacing loop's wake-up statistics over the window.
    """
    wall = (now_ns - window.wall_ns) * 1e-9
    running_wall = max(wall - window.paused_ns * 1e-9, 1e-9)
    dt = 1.0 / pacer.physics_rate_hz
    steps = sim.k - window.k
    sim_s = steps * dt
    cpu = time.process_time() - window.cpu
    state = 'frozen' if sim.failure else 'paused' if paused else 'running'
    timing = diagnostic_status(
        status_name(node_name, 'timing'), _WARN if ticks.overruns else _OK,
        f'{state}; {ticks.overruns} overruns in the last {wall:.1f} s' if ticks.overruns
        else state, HARDWARE_ID, {
            'sim_time': sim.time,
            'step': sim.k,
            'state': state,
            'physics_rate_hz_target': pacer.physics_rate_hz,
            'physics_rate_hz_achieved': steps / running_wall,
            'real_time_factor_target': pacer.real_time_factor,
            'real_time_factor_achieved': sim_s / running_wall,
            'tick_period_mean_s': ticks.mean,
            'tick_period_std_s': ticks.std,
            'tick_period_max_deviation_s': ticks.period_max_dev,
            'catch_up_ticks_total': pacer.catch_ups,
            'overruns_total': pacer.overruns,
            'publish_failures_total': totals.publish_failures,
            'cpu_s_per_sim_s': cpu / sim_s if sim_s > 0 else 0.0,
        })
    return [timing, *vehicle_statuses(node_name, window, sim, model, totals)]


def vehicle_statuses(node_name: str, window: Window, sim: Stepper, model: MonowheelModel,
                     totals: Totals) -> list[DiagnosticStatus]:
    """Return the commands and vehicle statuses of one vehicle (named after its node)."""
    return [_commands(node_name, window, sim, model, totals),
            _vehicle(node_name, window, sim, model, totals)]


def _commands(node_name: str, window: Window, sim: Stepper, model: MonowheelModel,
              totals: Totals) -> DiagnosticStatus:
    rejected = sim.rejected - window.rejected
    applied = model.evaluate(sim.state, *sim.last_request)
    timed_out = [c.name for c in (sim.torque, sim.brake) if c.timed_out]
    problems = []
    if rejected:
        problems.append(f'{rejected} commands rejected')
    if timed_out:
        problems.append(f'{", ".join(timed_out)} timed out')
    return diagnostic_status(
        status_name(node_name, 'commands'), _WARN if problems else _OK,
        '; '.join(problems) or 'ok', HARDWARE_ID, {
            'cmd_torque': sim.torque.value,
            'cmd_torque_step': -1 if sim.torque.received_step is None
            else sim.torque.received_step,
            'cmd_brake': sim.brake.value,
            'cmd_brake_step': -1 if sim.brake.received_step is None
            else sim.brake.received_step,
            'applied_engine_torque': applied.engine_torque,
            'applied_brake_torque': applied.brake_torque,
            'engine_speed': applied.engine_speed,
            'engine_limit': applied.engine_limit,
            'rejected_total': sim.rejected,
            'timeouts_total': totals.timeouts,
        })


def _vehicle(node_name: str, window: Window, sim: Stepper, model: MonowheelModel,
             totals: Totals) -> DiagnosticStatus:
    theta1 = sim.state[0]
    phi = model.params.body_cog_angle + theta1
    overturned = window.overturned or math.sin(phi) < 0.0
    problems = []
    level = _OK
    if sim.failure is not None:
        level = _ERROR
        problems.append(f'numerical failure, frozen until ~/reset: {sim.failure}')
    if window.min_fy <= 0.0:
        level = _ERROR
        problems.append('wheel off the ground (Fy <= 0): the model does not hold')
    if window.slip_margin >= 1.0:
        level = max(level, _WARN)
        problems.append('|Fx| >= mu*Fy: the tyre would slip (no-slip assumption fails)')
    if overturned:
        level = max(level, _WARN)
        problems.append('frame past horizontal (overturn)')
    return diagnostic_status(
        status_name(node_name, 'vehicle'), level, '; '.join(problems) or 'ok', HARDWARE_ID, {
            'slip_margin_max': window.slip_margin,
            'normal_force_min_n': window.min_fy if window.min_fy < math.inf else 'n/a',
            'frame_angle_rad': theta1,
            'frame_angle_peak_rad': totals.frame_peak,
            'overturned': overturned,
            'numerical_failure': sim.failure or '',
        })
