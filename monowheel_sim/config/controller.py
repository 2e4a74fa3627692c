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
"""The controller node's own options: one declaration each, for the node, the YAML and the docs.

Each field of :class:`ControllerOptions` is the declaration of one parameter of
``controller_node`` (:mod:`monowheel_sim.config.options`, the option type of every node): type,
default, unit, range and whether it may change at run time. ``controller_node`` builds its
``ParameterDescriptor`` s from it, ``python -m monowheel_sim.tools.generate`` renders
``config/controller.yaml`` and the table in ``docs/control.md`` from it, and
:meth:`ControllerOptions.from_mapping` validates a set of values (also offline, for
:class:`~monowheel_sim.control.SpeedController`). The vehicle parameters
(:data:`monowheel_sim.model.PARAMETER_SPECS`) are declared by the controller node too. This
module does not import ROS.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import re
from typing import ClassVar

from ..model.errors import ParameterError
from ..model.params import PARAMETER_SPECS, MonowheelParams
from .files import yaml_scalar
from .options import Option, Options, option

__all__ = ['CONTROLLER_OPTIONS', 'CONTROLLER_OPTION_NAMES', 'ControllerOptions',
           'render_controller_file']

#: A ROS node name, optionally with a namespace: segments of letters, digits and underscores
#: (not starting with a digit) separated by /, an optional leading /.
_NODE_NAME = re.compile(r'/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*')
_HALF_PI = 0.5 * math.pi


def _double(default: float, unit: str, what: str, low: float, high: float, *,
            low_open: bool = False, read_only: bool = False) -> float:
    result: float = option('double', default, unit, what, low=low, high=high,
                           low_open=low_open, read_only=read_only)
    return result


@dataclass(frozen=True)
class ControllerOptions(Options):
    """Validated values of every controller parameter (each field is its declaration).

    Build with :meth:`from_mapping` (``ControllerOptions()`` gives the defaults); every value
    has passed its rule, and the rules across fields (:meth:`check_rules`).
    """

    KIND: ClassVar[str] = 'controller'

    control_rate_hz: float = _double(
        100.0, 'Hz', 'control updates (cmd_torque + cmd_brake) per second of sim time, '
        'clocked by the joint_states stamps', 0.0, 10_000.0, low_open=True)
    use_stamped_cmd_vel: bool = option(
        'bool', False, '-', 'subscribe cmd_vel as geometry_msgs/TwistStamped instead of Twist',
        read_only=True)
    setpoint_sync: bool = option(
        'bool', False, '-', 'synchronous set-points (needs use_stamped_cmd_vel): each update at '
        'a state stamped t waits until a cmd_vel stamped t or later has arrived and uses the '
        'newest stamped t or earlier, so that a set-point source that answers every state '
        'makes the closed loop deterministic under the sim\'s lockstep', read_only=True)
    cmd_timeout: float = _double(
        3.0, 's', 'time without a cmd_vel, in both sim time and wall time, after which the '
        'set-point goes to 0 (a smooth stop at max_deceleration); 0 disables', 0.0, 3600.0)
    max_speed: float = _double(
        30.0, 'm/s', 'largest forward speed set-point (larger ones are clamped)', 0.0, 1000.0)
    max_reverse_speed: float = _double(
        3.0, 'm/s', 'largest reverse speed set-point magnitude', 0.0, 1000.0)
    max_acceleration: float = _double(
        1.5, 'm/s^2', 'rate limit of the speed reference while its magnitude grows', 0.0,
        100.0, low_open=True)
    max_deceleration: float = _double(
        4.0, 'm/s^2', 'rate limit of the speed reference while its magnitude shrinks (the '
        'supervisor may brake less)', 0.0, 100.0, low_open=True)
    max_tracking_error: float = _double(
        0.5, 'm/s', 'the reference never leads the measured speed by more than this (a '
        'reference governor: no windup while the supervisor limits)', 0.0, 100.0,
        low_open=True)
    speed_kp: float = _double(
        1.5, '1/s', 'speed loop proportional gain: acceleration command per speed error',
        0.0, 1000.0)
    speed_ki: float = _double(
        0.6, '1/s^2', 'speed loop integral gain: acceleration command per integrated speed '
        'error', 0.0, 1000.0)
    integral_limit: float = _double(
        1.0, 'm/s^2', 'largest magnitude of the speed loop\'s integral term', 0.0, 100.0)
    feed_forward: bool = option(
        'bool', True, '-', 'add the model feed-forward (reference acceleration, cruise couple, '
        'quasi-static tilt) to the feedback')
    frame_stiffness_ratio: float = _double(
        1.0, '1', 'frame loop: stiffness added to the frame pendulum by feeding the tilt error '
        'back to the wheel couple, in units of the gravity stiffness M1*g*rho1', 0.0, 100.0)
    slosh_damping_ratio: float = _double(
        0.7, '1', 'frame loop: damping ratio of the frame\'s swing (slosh), by feeding its '
        'rate back to the wheel couple; 0 disables', 0.0, 5.0)
    supervisor_enabled: bool = option(
        'bool', True, '-', 'rider-safety supervisor: limit the tilt the speed loop may ask for '
        'and bound the couples so that the frame stays within max_frame_angle (false only to '
        'demonstrate the danger)')
    max_frame_angle: float = _double(
        math.radians(45.0), 'rad', 'largest frame swing from hanging the supervisor allows '
        '(45 deg)', 0.0, _HALF_PI, low_open=True)
    supervisor_margin: float = _double(
        math.radians(5.0), 'rad', 'the supervisor\'s couple bound plans for max_frame_angle '
        'minus this (what the reduced frame model leaves out)', 0.0, _HALF_PI)
    max_tilt_command: float = _double(
        math.radians(30.0), 'rad', 'largest quasi-static frame tilt the speed loop may ask for '
        'while the supervisor is on (limits acceleration and braking to what the frame can '
        'carry)', 0.0, _HALF_PI, low_open=True)
    traction_control: bool = option(
        'bool', True, '-', 'react to the tyre leaving rolling, seen in odom against the wheel '
        'rate: in a braking skid release the brake (and engine braking), in a wheel-spin cut '
        'the drive, in flight command zero couples, then limit that couple to '
        'skid_couple_ratio times the one the tyre slid at (false only to demonstrate a skid)')
    slip_speed_threshold: float = _double(
        0.01, 'm/s', 'the tyre slides when |odom speed along the road - R * wheel rate| (its '
        'slip speed) exceeds this', 0.0, 100.0, low_open=True)
    skid_couple_ratio: float = _double(
        0.9, '1', 'after the tyre slid, the wheel couple that drove the slide (braking in a '
        'skid, drive in a wheel-spin) is limited to this fraction of the one in force when it '
        'began; the limit relaxes back by a factor e every 2 s', 0.0, 1.0, low_open=True)
    max_loop_delay: float = _double(
        0.05, 's', 'largest sim time from a joint_states sample to the command computed from '
        'it taking effect; beyond it the controller holds its last couple computed from a '
        'fresh state, and beyond it for 0.2 s of sim time or beyond 3 times it (the sim '
        'outpaces the controller) it coasts with zero couples until the delay is back within '
        'it; 0 disables', 0.0, 10.0)
    follow_vehicle: bool = option(
        'bool', True, '-', 'use the vehicle parameters of the node vehicle_source (read at '
        'start-up, followed through /parameter_events) instead of this node\'s own, which '
        'serve until they are confirmed')
    vehicle_source: str = option(
        'string', 'sim_node', '-', 'node whose vehicle parameters follow_vehicle follows: a node '
        'name, relative to this node\'s namespace unless it starts with /')
    reset_speed_jump: float = _double(
        3.0, 'm/s', 'a speed change between two state samples larger than this (or time going '
        'back) is a sim reset or restart: the controller restarts from the measured state',
        0.0, 1000.0, low_open=True)

    def check_rules(self) -> None:
        """Check the supervisor's margin and tilt against its limit, the node name, sync."""
        if self.setpoint_sync and not self.use_stamped_cmd_vel:
            msg = ('setpoint_sync: needs use_stamped_cmd_vel (a set-point is matched to a state '
                   'by its stamp), which is false')
            raise ParameterError(msg)
        if not self.supervisor_margin < self.max_frame_angle:
            msg = (f'supervisor_margin: must be < max_frame_angle ({self.max_frame_angle!r} '
                   f'rad), got {self.supervisor_margin!r}')
            raise ParameterError(msg)
        if not _NODE_NAME.fullmatch(self.vehicle_source):
            msg = (f'vehicle_source: must be a node name (segments of letters, digits and _, '
                   f'separated by /), got {self.vehicle_source!r}')
            raise ParameterError(msg)
        if not self.max_tilt_command <= self.planning_angle:
            msg = (f'max_tilt_command: must be <= max_frame_angle - supervisor_margin '
                   f'({self.planning_angle!r} rad), got {self.max_tilt_command!r}')
            raise ParameterError(msg)

    @property
    def period(self) -> float:
        """Control period [s] of sim time."""
        return 1.0 / self.control_rate_hz

    @property
    def planning_angle(self) -> float:
        """The frame angle the supervisor plans for, max_frame_angle - margin [rad]."""
        return self.max_frame_angle - self.supervisor_margin


#: Every controller parameter, in the order of the YAML file and the docs table.
CONTROLLER_OPTIONS: tuple[Option, ...] = ControllerOptions.declarations()
CONTROLLER_OPTION_NAMES: tuple[str, ...] = ControllerOptions.names()


def render_controller_file(params: MonowheelParams | None = None,
                           options: ControllerOptions | None = None,
                           node_name: str = 'controller_node') -> str:
    """Render a commented ROS 2 parameter file for ``controller_node``.

    The controller's own parameters (``options``, default values if None) and, if ``params``
    is given, the vehicle's (the controller uses the same vehicle as the sim).
    """
    o = options if options is not None else ControllerOptions()
    lines = [
        '# controller_node parameters (ROS 2 parameter file).',
        '# Generated from monowheel_sim/config/controller.py by',
        '#   python -m monowheel_sim.tools.generate',
        '# The vehicle parameters (as in monowheel.yaml) are declared too; pass the same vehicle',
        '# to both nodes, e.g. with a /** section.',
        f'{node_name}:',
        '  ros__parameters:',
    ]
    width = max(len(c.name) for c in CONTROLLER_OPTIONS)
    for c in CONTROLLER_OPTIONS:
        value = yaml_scalar(getattr(o, c.name))
        ro = ', read-only' if c.read_only else ''
        lines.append(f'    {c.name + ":":<{width + 1}} {value:<22} '
                     f'# [{c.unit}] {c.description} ({c.rule_text}{ro})')
    if params is not None:
        lines.append('    # The vehicle (monowheel_sim/model/params.py).')
        for spec in PARAMETER_SPECS:
            lines.append(f'    {spec.name}: {yaml_scalar(getattr(params, spec.name))}')
    return '\n'.join(lines) + '\n'
