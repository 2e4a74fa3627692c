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
"""The robot description (URDF) of a vehicle, generated from its parameters.

``urdf/monowheel.urdf`` is :func:`render_urdf` of the default vehicle, written by
``python -m monowheel_sim.tools.generate`` (and checked to be current by the test suite), so
its masses, inertias and sizes cannot drift from :data:`monowheel_sim.model.PARAMETER_SPECS`.
This module does not import ROS.

Frames and joints (as ``sim_node`` publishes them, see ``docs/ros_interfaces.md``):

* ``base_link``: the wheel centre O, x forward, z up, not rotating (``odom`` -> ``base_link``
  is the odometry / ``/tf``). It carries no inertia (KDL, and so robot_state_publisher, warn
  about a root link with one).
* ``wheel_joint`` (continuous, axis +y, parent ``base_link``, child ``wheel``): theta2;
  positive rolls the vehicle forward (+x). ``wheel``: mass ``wheel_mass``, ``iyy`` =
  ``wheel_inertia`` about the axle; ``ixx`` = ``izz`` = half of it (a thin ring or disc).
* ``frame_joint`` (continuous, axis +y, parent ``base_link``, child ``frame``): theta1.
  ``frame``: mass ``body_mass`` at its CoG G1 = rho1 (cos alpha, 0, -sin alpha) in the frame's
  axes, so that G1 = O + rho1 (cos(alpha + theta1), 0, -sin(alpha + theta1)) as in the model;
  ``iyy`` = ``body_inertia`` about G1, and ``ixx`` = ``izz`` = the same (the planar model
  defines only ``iyy``; equal moments are a valid inertia tensor).
* ``drive_joint`` (continuous, axis +y, parent ``frame``, child ``drive``): the drive, the
  wheel relative to the frame, theta2 - theta1; the actuated joint (its effort is the
  drivetrain's couple on the wheel). ``drive`` is a reference link without mass or visual that
  turns with the wheel: the wheel's mass stays on ``wheel``, a child of ``base_link``, so that
  the joint states keep the model's coordinates theta1 and theta2 as they are.

The ``<ros2_control>`` block (:func:`ros2_control_lines`) names the same interfaces for a
ros2_control user: ``drive_joint`` takes an effort command, bounded by
:func:`drive_effort_limit`; the brake is a ``<gpio>`` (it acts across the same joint, but is
an actuator of its own); every joint has position, velocity and effort states. Its hardware
is ``mock_components/GenericSystem``: the block describes the interfaces, it does not
simulate (sim_node does, through its topics; docs/ros_interfaces.md).

The pinion and engine rotors (``pinion_inertia``, ``engine_inertia``) have no joint state and
no mass parameter, so they are not links; their inertia is part of the model only. Visuals
are primitives: the tyre (a cylinder of radius R about y), two spokes that show its rotation,
the frame arm from O to G1 and a box for the engine and rider at G1.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

from ..model import MonowheelParams

__all__ = ['DRIVE_JOINT', 'DRIVE_LINK', 'FRAME_JOINT', 'FRAME_LINK', 'JOINT_AXIS', 'JOINT_NAMES',
           'ROOT_LINK', 'ROS2_CONTROL_PLUGIN', 'TYRE_CLEARANCE', 'TYRE_CONTACT_NAMES',
           'TYRE_CONTACT_TOPIC', 'TYRE_MODE', 'TYRE_SLIP', 'TYRE_WIDTH', 'WHEEL_JOINT',
           'WHEEL_LINK', 'drive_effort_limit', 'drive_velocity_limit', 'render_urdf',
           'ros2_control_lines']

ROOT_LINK = 'base_link'
WHEEL_LINK = 'wheel'
FRAME_LINK = 'frame'
DRIVE_LINK = 'drive'
#: The frame's joint (theta1) and the wheel's (theta2), in the URDF and in ``joint_states``.
FRAME_JOINT = 'frame_joint'
WHEEL_JOINT = 'wheel_joint'
#: The drive (wheel relative to frame, theta2 - theta1): the actuated joint.
DRIVE_JOINT = 'drive_joint'
#: The joints in state order (the names of ``joint_states``).
JOINT_NAMES = (FRAME_JOINT, WHEEL_JOINT, DRIVE_JOINT)
#: The tyre's contact state: sim_node's topic (relative: ``<namespace>/tyre_contact``), a
#: sensor_msgs/JointState whose entries are the contact's coordinates (docs/ros_interfaces.md;
#: their units and signs in :mod:`monowheel_sim.nodes.interfaces`). Named here, without ROS,
#: for the offline tools that read bags.
TYRE_CONTACT_TOPIC = 'tyre_contact'
TYRE_SLIP = 'tyre_slip'
TYRE_CLEARANCE = 'tyre_clearance'
TYRE_MODE = 'tyre_contact_mode'
TYRE_CONTACT_NAMES = (TYRE_SLIP, TYRE_CLEARANCE, TYRE_MODE)
#: The hardware plugin of the ``<ros2_control>`` block: a description, not a simulation.
ROS2_CONTROL_PLUGIN = 'mock_components/GenericSystem'
#: Axis of every joint in its parent link: positive rotation about +y rolls forward.
JOINT_AXIS = (0.0, 1.0, 0.0)
#: Width of the tyre's visual cylinder [m] (visual only: the planar model has no width).
TYRE_WIDTH = 0.2
_HALF_PI = 0.5 * math.pi


def _num(x: float) -> str:
    """Return ``x`` with 12 significant digits, rounding noise below 1e-12 as 0."""
    return '0' if abs(x) < 1e-12 else f'{float(x):.12g}'


def _xyz(*values: float) -> str:
    return ' '.join(_num(v) for v in values)


def _inertial(mass: float, xyz: tuple[float, float, float], ixx: float, iyy: float,
              izz: float) -> list[str]:
    return [
        '    <inertial>',
        f'      <origin xyz="{_xyz(*xyz)}" rpy="0 0 0"/>',
        f'      <mass value="{_num(mass)}"/>',
        f'      <inertia ixx="{_num(ixx)}" ixy="0" ixz="0" iyy="{_num(iyy)}" iyz="0" '
        f'izz="{_num(izz)}"/>',
        '    </inertial>',
    ]


def _visual(name: str, xyz: tuple[float, float, float], rpy: tuple[float, float, float],
            geometry: str, material: str) -> list[str]:
    return [
        f'    <visual name={quoteattr(name)}>',
        f'      <origin xyz="{_xyz(*xyz)}" rpy="{_xyz(*rpy)}"/>',
        f'      <geometry>{geometry}</geometry>',
        f'      <material name={quoteattr(material)}/>',
        '    </visual>',
    ]


def _joint(name: str, child: str, parent: str = ROOT_LINK,
           limit: tuple[float, float] | None = None) -> list[str]:
    """Return a continuous joint about +y; ``limit`` = (effort [N m], velocity [rad/s])."""
    return [
        f'  <joint name={quoteattr(name)} type="continuous">',
        f'    <parent link={quoteattr(parent)}/>',
        f'    <child link={quoteattr(child)}/>',
        '    <origin xyz="0 0 0" rpy="0 0 0"/>',
        f'    <axis xyz="{_xyz(*JOINT_AXIS)}"/>',
        *(() if limit is None else
          (f'    <limit effort="{_num(limit[0])}" velocity="{_num(limit[1])}"/>',)),
        '  </joint>',
    ]


def drive_effort_limit(p: MonowheelParams) -> float:
    """Bound on the drivetrain's couple on the wheel in any mode [N m].

    max(max_engine_torque, max_engine_braking_torque) * engine_ratio / drivetrain_efficiency:
    the couple at the wheel is ne * Ce times eta in drive and divided by eta in overrun
    (:func:`monowheel_sim.model.dynamics.transmitted`), so this bounds both; the power limits
    lower it further at speed.
    """
    peak = max(p.max_engine_torque, p.max_engine_braking_torque)
    return peak * p.engine_ratio / p.drivetrain_efficiency


def drive_velocity_limit(p: MonowheelParams) -> float:
    """Return the relative rate of wheel and frame at the engine's top speed [rad/s]."""
    return p.max_engine_speed / p.engine_ratio


def ros2_control_lines(p: MonowheelParams, name: str) -> list[str]:
    """Return the ``<ros2_control>`` block of vehicle ``p`` (module docstring), as lines."""
    effort = _num(drive_effort_limit(p))
    states = ['      <state_interface name="position"/>',
              '      <state_interface name="velocity"/>',
              '      <state_interface name="effort"/>']
    return [
        '  <!-- The interfaces as ros2_control names them. The mock hardware loads them in',
        '       ros2_control_node; it does not simulate: sim_node does, through its topics',
        '       (docs/ros_interfaces.md). Efforts [N m], about +y. -->',
        f'  <ros2_control name={quoteattr(name)} type="system">',
        '    <hardware>',
        f'      <plugin>{ROS2_CONTROL_PLUGIN}</plugin>',
        '    </hardware>',
        f'    <joint name="{DRIVE_JOINT}">',
        '      <command_interface name="effort">',
        f'        <param name="min">-{effort}</param>',
        f'        <param name="max">{effort}</param>',
        '      </command_interface>',
        *states,
        '    </joint>',
        f'    <joint name="{FRAME_JOINT}">',
        *states,
        '    </joint>',
        f'    <joint name="{WHEEL_JOINT}">',
        *states,
        '    </joint>',
        '    <gpio name="brake">',
        '      <command_interface name="couple">',
        '        <param name="min">0</param>',
        f'        <param name="max">{_num(p.max_brake_torque)}</param>',
        '      </command_interface>',
        '      <state_interface name="couple"/>',
        '    </gpio>',
        '  </ros2_control>',
    ]


def render_urdf(params: MonowheelParams | None = None, *, name: str = 'monowheel',
                source: str | None = None) -> str:
    """Return the URDF text of the vehicle ``params`` (default: the default vehicle).

    ``source`` names where the parameters came from (a vehicle file) in the header comment;
    without it the comment is that of the generated ``urdf/monowheel.urdf``.
    """
    p = MonowheelParams() if params is None else params
    if source is None:
        origin = ['<!-- Generated from monowheel_sim/model/params.py (the default vehicle) by',
                  '     python -m monowheel_sim.tools.generate; do not edit by hand.']
    else:
        # '--' may not appear inside an XML comment.
        origin = [f'<!-- Generated from the vehicle file {source.replace("--", "- -")}',
                  '     by monowheel_sim.config.description.render_urdf.']
    R = p.wheel_radius
    rho1, alpha = p.body_cog_distance, p.body_cog_angle
    g1 = (rho1 * math.cos(alpha), 0.0, -rho1 * math.sin(alpha))
    arm_pitch = -math.atan2(g1[2], g1[0])  # rotation about y taking +x onto O -> G1
    lines = [
        '<?xml version="1.0"?>',
        *origin,
        '     Joints, frames and signs: monowheel_sim/config/description.py,',
        '     docs/ros_interfaces.md. -->',
        f'<robot name={quoteattr(name)}>',
        '  <material name="tyre"><color rgba="0.15 0.15 0.15 1"/></material>',
        '  <material name="spoke"><color rgba="0.8 0.8 0.8 1"/></material>',
        '  <material name="body"><color rgba="0.85 0.35 0.1 1"/></material>',
        '',
        '  <!-- The wheel centre O; x forward, z up; does not rotate. -->',
        f'  <link name="{ROOT_LINK}"/>',
        '',
        f'  <link name="{WHEEL_LINK}">',
        *_inertial(p.wheel_mass, (0.0, 0.0, 0.0), 0.5 * p.wheel_inertia, p.wheel_inertia,
                   0.5 * p.wheel_inertia),
        *_visual('tyre', (0.0, 0.0, 0.0), (_HALF_PI, 0.0, 0.0),
                 f'<cylinder radius="{_num(R)}" length="{_num(TYRE_WIDTH)}"/>', 'tyre'),
        *_visual('spoke_x', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                 f'<box size="{_xyz(1.9 * R, 0.3 * TYRE_WIDTH, 0.04)}"/>', 'spoke'),
        *_visual('spoke_z', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                 f'<box size="{_xyz(0.04, 0.3 * TYRE_WIDTH, 1.9 * R)}"/>', 'spoke'),
        '  </link>',
        *_joint(WHEEL_JOINT, WHEEL_LINK),
        '',
        f'  <link name="{FRAME_LINK}">',
        *_inertial(p.body_mass, g1, p.body_inertia, p.body_inertia, p.body_inertia),
        *_visual('arm', (0.5 * g1[0], 0.0, 0.5 * g1[2]), (0.0, arm_pitch, 0.0),
                 f'<box size="{_xyz(max(rho1, 0.01), 0.05, 0.05)}"/>', 'body'),
        *_visual('body', g1, (0.0, 0.0, 0.0),
                 f'<box size="{_xyz(0.4 * R, 0.5 * TYRE_WIDTH, 0.4 * R)}"/>', 'body'),
        '  </link>',
        *_joint(FRAME_JOINT, FRAME_LINK),
        '',
        '  <!-- The drive: the wheel relative to the frame (theta2 - theta1), actuated. The',
        '       wheel\'s mass is on wheel (above); this reference link has none. -->',
        f'  <link name="{DRIVE_LINK}"/>',
        *_joint(DRIVE_JOINT, DRIVE_LINK, FRAME_LINK,
                (drive_effort_limit(p), drive_velocity_limit(p))),
        '',
        *ros2_control_lines(p, name),
        '</robot>',
    ]
    return '\n'.join(lines) + '\n'
