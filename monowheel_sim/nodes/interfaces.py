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
"""The interface facts that several nodes share: QoS profiles, names and the joint_states parser.

``sim_node``, ``controller_node`` and ``teleop_node`` all import from here, and no node imports
another (``docs/ros_interfaces.md`` documents each topic's QoS):

* :data:`QOS_COMMAND` (``cmd_torque``, ``cmd_brake``, ``cmd_vel``) and :data:`QOS_STATE` (state
  topics, ``markers``, ``/diagnostics``): reliable, keep last 10, volatile;
  :data:`QOS_NEWEST`: best effort, keep last 1 (the controller's newest-state reader);
  :data:`QOS_CLOCK` (``/clock``, rclcpp's ClockQoS); :data:`QOS_TF` (``/tf``, tf2_ros'
  broadcaster QoS).
* :data:`FRAME_JOINT`, :data:`WHEEL_JOINT`, :data:`DRIVE_JOINT` (:data:`JOINT_NAMES` in
  state order; declared
  with the URDF in :mod:`monowheel_sim.config.description`), the
  :data:`HARDWARE_ID` of every diagnostics status, and :data:`DIAGNOSTICS_TOPIC`, the absolute
  ``/diagnostics`` (as diagnostic_updater publishes it: one aggregator sees every vehicle;
  each status is named after its node's fully qualified name, :func:`status_name`).
* :data:`TYRE_CONTACT_TOPIC` (relative, of type :data:`TYRE_CONTACT_TYPE`) with the entries
  :data:`TYRE_CONTACT_NAMES` and the contact-mode codes :data:`CONTACT_CODES`: the tyre's
  contact state, stamped like ``joint_states`` (a bag carries it).
* :func:`joint_state` and :func:`frame_effort`: the readers of ``joint_states``;
  :func:`tyre_contact`: the reader of :data:`TYRE_CONTACT_TOPIC`.
"""

from __future__ import annotations

from typing import NamedTuple

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

# The joint names are the URDF's (the lower room, no ROS): one declaration for both.
from ..config.description import (
    DRIVE_JOINT,
    FRAME_JOINT,
    JOINT_NAMES,
    TYRE_CLEARANCE,
    TYRE_CONTACT_NAMES,
    TYRE_CONTACT_TOPIC,
    TYRE_MODE,
    TYRE_SLIP,
    WHEEL_JOINT,
)
from ..model.dynamics import CONTACT_NAMES, FLIGHT, ROLLING

__all__ = [
    'CONTACT_CODES',
    'DIAGNOSTICS_TOPIC',
    'DRIVE_JOINT',
    'FRAME_JOINT',
    'HARDWARE_ID',
    'JOINT_NAMES',
    'QOS_CLOCK',
    'QOS_COMMAND',
    'QOS_NEWEST',
    'QOS_STATE',
    'QOS_TF',
    'TYRE_CLEARANCE',
    'TYRE_CONTACT_NAMES',
    'TYRE_CONTACT_TOPIC',
    'TYRE_CONTACT_TYPE',
    'TYRE_MODE',
    'TYRE_SLIP',
    'WHEEL_JOINT',
    'TyreContact',
    'frame_effort',
    'joint_state',
    'status_name',
    'tyre_contact',
]

#: Commands: reliable, keep the last 10, volatile (a late joiner must not get stale commands).
QOS_COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
#: State, diagnostics and markers: reliable depth 10, volatile (no transient_local on streams,
#: so that ``ros2 bag record`` and ``ros2 topic echo`` match with their defaults).
QOS_STATE = QOS_COMMAND
#: The newest-state reader: best effort, keep last 1 (only the newest stamp matters).
QOS_NEWEST = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                        reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)
#: /clock: rclcpp's ClockQoS (best effort, keep last 1, volatile), what use_sim_time expects.
QOS_CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
#: /tf: reliable, keep the last 100, volatile (tf2_ros' broadcaster QoS).
QOS_TF = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)

#: ``hardware_id`` of every diagnostics status of this package's nodes.
HARDWARE_ID = 'monowheel_sim'
#: Diagnostics go to the absolute topic, whatever the node's namespace.
DIAGNOSTICS_TOPIC = '/diagnostics'


#: The tyre's contact state: sim_node publishes :data:`TYRE_CONTACT_TOPIC` (relative:
#: ``<namespace>/tyre_contact``) at ``publish_rate_hz``, stamped like ``joint_states``, as a
#: sensor_msgs/JointState whose entries :data:`TYRE_CONTACT_NAMES` (named in
#: :mod:`monowheel_sim.config.description`, without ROS) are the contact's coordinates
#: (docs/ros_interfaces.md):
TYRE_CONTACT_TYPE = JointState
#: ``tyre_slip``: position = slip = x - R*theta2 [m] (how far the wheel centre has slid along
#: the road since start-up or ~/reset), velocity = slip speed x_dot - R*theta2_dot [m/s] (the
#: tyre's lowest point along the road; positive in a braking skid), effort = Fx [N] (the
#: road's tangential force on the tyre, forward positive: the force that does work on slip).
#: ``tyre_clearance``: position = clearance [m] (the tyre's lowest point above the road, 0 in
#: contact), velocity = its rate [m/s], effort = Fy [N] (the road's normal force, up positive).
#: ``tyre_contact_mode``: position = the contact mode's code (:data:`CONTACT_CODES`);
#: velocity and effort 0.
#: The codes of ``tyre_contact_mode``'s position, the model's own (``Evaluation.mode[3]``):
#: 0 rolling, +1 sliding with a positive slip speed (a braking skid), -1 sliding with a
#: negative one (a wheel spinning forward faster than it travels), 2 flight.
CONTACT_CODES: dict[int, str] = {code: CONTACT_NAMES[code] for code in (ROLLING, 1, -1, FLIGHT)}


class TyreContact(NamedTuple):
    """One ``tyre_contact`` message, read back (units and signs of :data:`TYRE_CONTACT_NAMES`)."""

    mode: str  #: 'rolling', 'sliding' or 'flight'
    code: int  #: the mode's code (:data:`CONTACT_CODES`): the sliding direction too
    slip: float  #: [m]
    slip_speed: float  #: [m/s]
    clearance: float  #: [m]
    clearance_rate: float  #: [m/s]
    fx: float  #: [N]
    fy: float  #: [N]


def status_name(node_fqn: str, task: str) -> str:
    """Return a diagnostics status name, ``'<node_fqn>: <task>'`` (``/mw1/sim_node: vehicle``).

    ``node_fqn`` is the node's fully qualified name: on the shared :data:`DIAGNOSTICS_TOPIC`
    it tells apart the statuses of vehicles in different namespaces.
    """
    return f'{node_fqn}: {task}'


def joint_state(msg: JointState) -> tuple[float, float, float, float] | None:
    """(theta1, theta2, theta1', theta2') from a JointState, or None if a joint is missing."""
    try:
        i = msg.name.index(FRAME_JOINT)
        j = msg.name.index(WHEEL_JOINT)
        return (float(msg.position[i]), float(msg.position[j]), float(msg.velocity[i]),
                float(msg.velocity[j]))
    except (ValueError, IndexError):
        return None


def frame_effort(msg: JointState) -> float | None:
    """Return the frame joint's effort [N m] of a JointState, or None if it has none."""
    try:
        return float(msg.effort[msg.name.index(FRAME_JOINT)])
    except (ValueError, IndexError):
        return None


def tyre_contact(msg: JointState) -> TyreContact | None:
    """Return a ``tyre_contact`` message's contents, or None if an entry or a code is missing."""
    try:
        i, j, k = (msg.name.index(n) for n in TYRE_CONTACT_NAMES)
        code = int(msg.position[k])
        if code != msg.position[k] or code not in CONTACT_CODES:
            return None
        return TyreContact(CONTACT_CODES[code], code, float(msg.position[i]),
                           float(msg.velocity[i]), float(msg.position[j]),
                           float(msg.velocity[j]), float(msg.effort[i]), float(msg.effort[j]))
    except (ValueError, IndexError, OverflowError):  # (int() of a NaN or an infinity)
        return None
