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
"""A simulated vehicle's own options: variant, streams, frames, command timeout, initial state.

One declaration each (:mod:`.options`); the physical parameters are the model's
(:data:`monowheel_sim.model.PARAMETER_SPECS`). Every vehicle of a world has these, in its own
node (``sim_node`` in the vehicle's namespace); ``sim_node`` run alone carries them beside the
world's (:func:`check_sim_node`). Rules that involve the world's physics rate (a stream no
faster than the physics, an initial rate the first step resolves) are
:func:`check_against_world`. This module does not import ROS.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from ..model.dynamics import VARIANTS
from ..model.errors import ParameterError
from .options import Options, option
from .world import WorldOptions

__all__ = ['MAX_INITIAL_ANGLE', 'MAX_INITIAL_TURN_PER_STEP', 'SIM_NODE_OPTION_NAMES',
           'SimNodeOptions', 'VehicleOptions', 'check_against_world', 'check_sim_node']

#: Largest magnitude of an initial angle [rad]: beyond it theta2 (and the odometry position
#: R * theta2) keeps less than 1e-10 rad of resolution.
MAX_INITIAL_ANGLE = 1e6
#: Largest turn of a body in one physics step from the initial state [rad]: the first RK4 step
#: must resolve the motion (|initial rate| * dt <= this).
MAX_INITIAL_TURN_PER_STEP = 0.1
_MAX_INITIAL_RATE = MAX_INITIAL_TURN_PER_STEP * 100_000.0


def _rate(default: float, what: str) -> float:
    result: float = option('double', default, 'Hz', what, low=0.0, high=100_000.0,
                           low_open=True)
    return result


def _initial(unit: str, what: str, bound: float) -> float:
    result: float = option('double', 0.0, unit,
                           f'{what} after start-up and after ~/reset (read at each reset)',
                           low=-bound, high=bound)
    return result


_RATE_RULE = (f'; also |rate| <= {MAX_INITIAL_TURN_PER_STEP:g} rad * physics_rate_hz (the '
              'first step resolves it)')


@dataclass(frozen=True)
class VehicleOptions(Options):
    """Validated values of a vehicle's own options (each field is its declaration)."""

    KIND: ClassVar[str] = 'vehicle'

    variant: str = option(
        'string', 'full', '-', 'model variant: full (the complete model), paper (the Lagrangian '
        'of the paper\'s energies, eqs. 14 and 17) or printed (eqs. 20 and 21 as printed, '
        'errors included)', choices=VARIANTS, read_only=True)
    publish_rate_hz: float = _rate(
        100.0, 'state topics per second of sim time (joint_states, powertrain_states, odom, '
        'wheel_pose, contact_wrench, tyre_contact); rounded to whole physics steps')
    cmd_timeout: float = option(
        'double', 0.5, 's', 'sim time without a command after which that command goes to 0; '
        '0 disables', low=0.0, high=3600.0)
    publish_markers: bool = option('bool', True, '-', 'publish the markers topic (RViz)')
    marker_rate_hz: float = _rate(
        10.0, 'markers per second of sim time; rounded to whole physics steps')
    publish_tf: bool = option(
        'bool', True, '-', 'broadcast the odom -> base_link transform on /tf, stamped like '
        'odom (needs tf2_msgs: without it, as on the PyPI install path, /tf is off and the '
        'node says so at start-up)', read_only=True)
    odom_frame_id: str = option(
        'string', 'odom', '-', 'fixed frame of odom, wheel_pose and markers (REP 105)')
    base_frame_id: str = option(
        'string', 'base_link', '-', 'child frame of odom: the wheel centre, x forward, z up, '
        'not rotating')
    contact_frame_id: str = option(
        'string', 'wheel_contact', '-', 'frame of contact_wrench: the contact point, axes '
        'parallel to odom')
    initial_theta1: float = _initial('rad', 'frame angle theta1', MAX_INITIAL_ANGLE)
    initial_theta2: float = _initial('rad', 'wheel angle theta2', MAX_INITIAL_ANGLE)
    initial_theta1_dot: float = _initial('rad/s', 'frame rate theta1_dot' + _RATE_RULE,
                                         _MAX_INITIAL_RATE)
    initial_theta2_dot: float = _initial('rad/s', 'wheel rate theta2_dot' + _RATE_RULE,
                                         _MAX_INITIAL_RATE)

    @property
    def initial_state(self) -> tuple[float, float, float, float]:
        """(theta1, theta2, theta1_dot, theta2_dot) at start-up and after a reset."""
        return (self.initial_theta1, self.initial_theta2, self.initial_theta1_dot,
                self.initial_theta2_dot)


def check_against_world(vehicle: VehicleOptions, world: WorldOptions) -> None:
    """Raise :class:`ParameterError` if a vehicle option breaks a rule of the world's rate.

    A stream (state, markers) faster than ``physics_rate_hz``, or an initial rate that turns
    a body by more than :data:`MAX_INITIAL_TURN_PER_STEP` in one physics step.
    """
    for name in ('publish_rate_hz', 'marker_rate_hz'):
        rate = getattr(vehicle, name)
        if rate > world.physics_rate_hz:
            msg = (f'{name}: must be <= physics_rate_hz ({world.physics_rate_hz!r} Hz), '
                   f'got {rate!r}')
            raise ParameterError(msg)
    for name in ('initial_theta1_dot', 'initial_theta2_dot'):
        rate = getattr(vehicle, name)
        limit = MAX_INITIAL_TURN_PER_STEP * world.physics_rate_hz
        if abs(rate) > limit:
            msg = (f'{name}: must be within +-{limit:g} rad/s ({MAX_INITIAL_TURN_PER_STEP:g} rad '
                   f'per physics step at {world.physics_rate_hz:g} Hz), got {rate!r}')
            raise ParameterError(msg)


@dataclass(frozen=True)
class SimNodeOptions:
    """``sim_node``'s own options: the world's and its one vehicle's, checked together."""

    world: WorldOptions
    vehicle: VehicleOptions


#: ``sim_node``'s own option names (the world's, then the vehicle's), in file order.
SIM_NODE_OPTION_NAMES: tuple[str, ...] = WorldOptions.names() + VehicleOptions.names()


def check_sim_node(values: Mapping[str, Any]) -> SimNodeOptions:
    """Validate ``sim_node``'s own option values (missing ones take the defaults).

    Raises :class:`ParameterError` naming the parameter: an unknown name (``... unknown node
    parameter``), a wrong type or range, or a rule across the world and the vehicle.
    """
    unknown = sorted(set(values) - set(SIM_NODE_OPTION_NAMES))
    if unknown:
        msg = f'{unknown[0]}: unknown node parameter'
        raise ParameterError(msg)
    world_names = set(WorldOptions.names())
    # In file order (the world's options first): the first bad value is the one reported.
    world = WorldOptions.from_mapping({k: v for k, v in values.items() if k in world_names})
    vehicle = VehicleOptions.from_mapping({k: v for k, v in values.items()
                                           if k not in world_names})
    check_against_world(vehicle, world)
    return SimNodeOptions(world, vehicle)
