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
* :func:`joint_state` and :func:`frame_effort`: the readers of ``joint_states``.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

# The joint names are the URDF's (the lower room, no ROS): one declaration for both.
from ..config.description import DRIVE_JOINT, FRAME_JOINT, JOINT_NAMES, WHEEL_JOINT

__all__ = [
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
    'WHEEL_JOINT',
    'frame_effort',
    'joint_state',
    'status_name',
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
