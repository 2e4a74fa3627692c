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

from ..model import Evaluation, MonowheelModel
from ..model.dynamics import CONTACT_NAMES, ROLLING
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
    #: the largest |Fx| / (mu_s Fy) at the window's samples with the tyre rolling (None: none)
    slip_margin: float | None = None
    min_fy: float = math.inf  #: the least Fy [N] at the window's samples in contact
    #: the contact modes' codes seen at the window's samples, in the order first seen
    contact_seen: dict[int, None] = field(default_factory=dict)
    slip_speed_peak: float = 0.0  #: the largest |slip speed| [m/s] at the window's samples
    clearance_peak: float = 0.0  #: the largest clearance [m] at the window's samples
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
    now = _evaluate(sim, model)
    return [_commands(node_name, window, sim, now, totals),
            _vehicle(node_name, window, sim, model, now, totals)]


def _evaluate(sim: Stepper, model: MonowheelModel) -> Evaluation | None:
    """Return the model at the current state with the last step's couples (None: it cannot)."""
    try:
        return model.evaluate(sim.state, *sim.last_request)
    except (ArithmeticError, ValueError):
        return None


def _commands(node_name: str, window: Window, sim: Stepper, applied: Evaluation | None,
              totals: Totals) -> DiagnosticStatus:
    rejected = sim.rejected - window.rejected
    timed_out = [c.name for c in (sim.torque, sim.brake) if c.timed_out]
    problems = []
    if rejected:
        problems.append(f'{rejected} commands rejected')
    if timed_out:
        problems.append(f'{", ".join(timed_out)} timed out')
    na = 'n/a'
    return diagnostic_status(
        status_name(node_name, 'commands'), _WARN if problems else _OK,
        '; '.join(problems) or 'ok', HARDWARE_ID, {
            'cmd_torque': sim.torque.value,
            'cmd_torque_step': -1 if sim.torque.received_step is None
            else sim.torque.received_step,
            'cmd_brake': sim.brake.value,
            'cmd_brake_step': -1 if sim.brake.received_step is None
            else sim.brake.received_step,
            'applied_engine_torque': na if applied is None else applied.engine_torque,
            'applied_brake_torque': na if applied is None else applied.brake_torque,
            'engine_speed': na if applied is None else applied.engine_speed,
            'engine_limit': na if applied is None else applied.engine_limit,
            'rejected_total': sim.rejected,
            'timeouts_total': totals.timeouts,
        })


def _modes(codes: dict[int, None]) -> list[str]:
    """Return the names of contact-mode ``codes``, each once (both slidings are 'sliding')."""
    return list(dict.fromkeys(CONTACT_NAMES[c] for c in codes))


def _tyre(window: Window, sim: Stepper, model: MonowheelModel,
          now: Evaluation | None) -> tuple[bytes, list[str]]:
    """Return the tyre's level and problems: its contact mode, or where an ideal tyre fails."""
    if not model.c.contact:
        # The paper's variants keep the tyre rolling whatever the forces: say where that fails.
        problems = []
        level = _OK
        if window.min_fy <= 0.0:
            level = _ERROR
            problems.append('Fy <= 0: the wheel would leave the road (this variant keeps it '
                            'rolling: the model does not hold)')
        if window.slip_margin is not None and window.slip_margin >= 1.0:
            level = max(level, _WARN)
            problems.append('|Fx| >= mu_s*Fy: the tyre would slide (this variant keeps it '
                            'rolling: the no-slip assumption fails)')
        return level, problems
    state = sim.state
    if now is not None and now.mode[3] != ROLLING:
        if now.contact == 'flight':
            return _WARN, [f'tyre in flight: clearance {state[6]:.3g} m, clearance rate '
                           f'{state[7]:.3g} m/s']
        return _WARN, [f'tyre sliding: slip speed {state[5]:.3g} m/s (slip {state[4]:.3g} m)']
    left = [m for m in _modes(window.contact_seen) if m != 'rolling']
    if left:
        return _WARN, [f'tyre rolling now, after {" and ".join(left)} since the last report '
                       f'(peaks: slip speed {window.slip_speed_peak:.3g} m/s, clearance '
                       f'{window.clearance_peak:.3g} m)']
    return _OK, []


def _vehicle(node_name: str, window: Window, sim: Stepper, model: MonowheelModel,
             now: Evaluation | None, totals: Totals) -> DiagnosticStatus:
    state = sim.state
    theta1 = state[0]
    params = model.params
    upright = params.body_cog_angle - params.road_grade  # angles from the vertical
    overturned = window.overturned or math.sin(upright + theta1) < 0.0
    problems = []
    level = _OK
    if sim.failure is not None:
        level = _ERROR
        problems.append(f'numerical failure, frozen until ~/reset: {sim.failure}')
    tyre_level, tyre_problems = _tyre(window, sim, model, now)
    level = max(level, tyre_level)
    problems += tyre_problems
    if overturned:
        level = max(level, _WARN)
        problems.append('frame past horizontal (overturn)')
    seen = _modes(window.contact_seen)
    return diagnostic_status(
        status_name(node_name, 'vehicle'), level, '; '.join(problems) or 'ok', HARDWARE_ID, {
            'contact': 'n/a' if now is None else now.contact,
            'contact_window': ', '.join(seen) if seen else 'n/a',
            'slip_m': state[4],
            'slip_speed_m_s': state[5],
            'slip_speed_peak_m_s': window.slip_speed_peak,
            'clearance_m': state[6],
            'clearance_peak_m': window.clearance_peak,
            'slip_margin_max': 'n/a' if window.slip_margin is None else window.slip_margin,
            'normal_force_min_n': window.min_fy if window.min_fy < math.inf else 'n/a',
            'frame_angle_rad': theta1,
            'frame_angle_peak_rad': totals.frame_peak,
            'overturned': overturned,
            'numerical_failure': sim.failure or '',
        })
