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
"""State-to-message conversion: the one place that maps the model's numbers onto ROS messages.

Every state topic of ``sim_node`` is built here from one :class:`Sample` (state, couples and the
model's :class:`~monowheel_sim.model.Evaluation` at one sim time), so all topics published for a
tick carry the same stamp and agree with each other.

Frames and signs (REP 103 / REP 105): ``odom`` is fixed, its origin on the road below the
wheel centre at the start (theta2 = 0, no slip), x forward along the road, z along the road's
normal (up on a flat road; on a grade ``road_grade`` the odom frame is the road's axes, tilted
by the grade, and gravity has a component -g sin(grade) along x). ``base_link`` is the wheel
centre O, axes parallel to ``odom`` (it does not pitch: the frame and the wheel hang off it by
``frame_joint`` = theta1 and ``wheel_joint`` = theta2, both rotations about +y). O is at
(x, 0, R + clearance) with x = R * theta2 + slip, the model's own coordinates (state
:data:`~monowheel_sim.model.State`): rolling keeps slip constant and the clearance 0, sliding
changes the slip, flight the clearance. The model's tangential contact force Fx is along +x,
its normal force Fy along +z (both 0 in flight).
"""

from __future__ import annotations

from array import array
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
import math

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped, TransformStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

from ..model import Evaluation, MonowheelModel, State
from .interfaces import JOINT_NAMES, TYRE_CONTACT_NAMES

try:  # a ROS install has tf2_msgs; PyPI has no wheel of it, so there the node runs without /tf
    from tf2_msgs.msg import TFMessage
except ImportError:
    TFMessage = None

__all__ = [
    'ODOM_VARIANCE',
    'POWERTRAIN_NAMES',
    'TF_AVAILABLE',
    'Frames',
    'Sample',
    'StateMessages',
    'TFMessage',
    'centre',
    'diagnostic_array',
    'diagnostic_status',
    'joint_efforts',
    'markers',
    'stamp',
]


#: Names of ``powertrain_states`` (sensor_msgs/JointState, no positions): ``engine`` (velocity:
#: the engine speed relative to the frame [rad/s]; effort: the engine's couple Ce on its shaft
#: after its envelope [N m]), ``drivetrain`` (velocity: theta2' - theta1' [rad/s]; effort: the
#: drivetrain's couple on the wheel [N m], after its losses; the frame gets the opposite) and
#: ``brake`` (velocity: theta2' - theta1'; effort: the brake's couple on the frame [N m],
#: positive when the wheel turns forward relative to the frame; the wheel gets the opposite).
#: Paper variants: the engine speed is ne * theta2' and the drivetrain acts on the wheel only.
POWERTRAIN_NAMES = ('engine', 'drivetrain', 'brake')

#: Whether tf2_msgs is importable, i.e. whether :meth:`StateMessages.tf` can build /tf messages.
TF_AVAILABLE = TFMessage is not None

#: Variance on the diagonal of the odometry covariances. The simulated odometry is the model's
#: exact pose and twist of the wheel centre (ground truth, slip and lift-off included; the
#: planar model fixes y, roll and yaw), so it carries no noise; a tiny positive value, rather
#: than 0, keeps estimators that invert the matrix well conditioned.
ODOM_VARIANCE = 1e-9


@dataclass(frozen=True)
class Frames:
    """Frame ids of the published messages."""

    odom: str = 'odom'
    base: str = 'base_link'
    contact: str = 'wheel_contact'


@dataclass(frozen=True)
class Sample:
    """What the state topics show at sim time ``stamp_ns``.

    ``couples`` are the limited (Ce, Cb) that acted over the step ending at this time and
    ``evaluation`` is :meth:`MonowheelModel.evaluate` at ``state`` with them.
    """

    stamp_ns: int
    state: State
    couples: tuple[float, float]
    evaluation: Evaluation


def centre(R: float, state: State) -> tuple[float, float, float, float]:
    """Return the wheel centre O in ``odom``, (x, z) [m], and its velocity (x_dot, z_dot) [m/s].

    x = R * theta2 + slip along the road, z = R + clearance along its normal; x_dot =
    R * theta2_dot + slip_speed, z_dot = the clearance rate (``R`` the wheel radius [m]).
    """
    return (R * state[1] + state[4], R + state[6], R * state[3] + state[5], state[7])


def stamp(ns: int) -> Time:
    """builtin_interfaces/Time for ``ns`` nanoseconds of sim time."""
    sec, nanosec = divmod(ns, 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def _set_stamp(t: Time, ns: int) -> None:
    t.sec, t.nanosec = divmod(ns, 1_000_000_000)


def joint_efforts(model: MonowheelModel, sample: Sample) -> tuple[float, float]:
    """Couples about the joints' axes (+y) on the frame and on the wheel [N m].

    The drivetrain, brake and bearing couples between frame and wheel (``full``: ne*Ce on the
    wheel with its reaction on the frame; brake and damping on both with opposite signs), and
    on the wheel also the ground's rolling-resistance couple. Gravity and the contact force Fx
    are not joint efforts and are left out. In the ``paper`` variant the engine acts on the
    wheel only and the brake is merged into the wheel's resisting couple, so the frame's effort
    is 0. The drivetrain's couple is the one after its losses (``Evaluation.drive_couple``).
    """
    ev = sample.evaluation
    if model.variant == 'full':
        w1, w2 = sample.state[2], sample.state[3]
        internal = ev.drive_couple - ev.brake_couple - model.params.bearing_damping * (w2 - w1)
        return -internal, internal - ev.rolling_couple
    return 0.0, ev.drive_couple - ev.rolling_couple


def _diagonal(variance: float) -> list[float]:
    return [variance if i % 7 == 0 else 0.0 for i in range(36)]


class StateMessages:
    """Builds every state message of the node from a :class:`Sample`.

    The messages are allocated once and refilled for each sample (rclpy serialises a message
    when it is published, so reuse is safe and saves most of the cost of a publish). Each method
    returns the refilled message; publish it before calling the method again.

    The refill touches as little as possible, since the generated setters check every value:
    the four state messages share one ``builtin_interfaces/Time`` as their header stamp, and the
    joint arrays are ``array('d')`` objects updated in place (what the setter would store).
    """

    def __init__(self, model: MonowheelModel, frames: Frames) -> None:
        """Prepare the messages for ``model``'s vehicle and the frame ids ``frames``."""
        self.model = model
        self._stamp_ns = -1
        self._clock = Clock()
        self._stamp = Time()  # the header stamp of every state message
        self._joints = JointState()
        self._joints.header.stamp = self._stamp
        self._joints.name = list(JOINT_NAMES)
        self._joints.position = array('d', (0.0,) * len(JOINT_NAMES))
        self._joints.velocity = array('d', (0.0,) * len(JOINT_NAMES))
        self._joints.effort = array('d', (0.0,) * len(JOINT_NAMES))
        self._position = self._joints.position
        self._velocity = self._joints.velocity
        self._effort = self._joints.effort
        self._powertrain = JointState()
        self._powertrain.header.stamp = self._stamp
        self._powertrain.name = list(POWERTRAIN_NAMES)
        self._powertrain.velocity = array('d', (0.0, 0.0, 0.0))
        self._powertrain.effort = array('d', (0.0, 0.0, 0.0))
        self._pt_velocity = self._powertrain.velocity
        self._pt_effort = self._powertrain.effort
        self._tyre = JointState()
        self._tyre.header.stamp = self._stamp
        self._tyre.name = list(TYRE_CONTACT_NAMES)
        self._tyre.position = array('d', (0.0, 0.0, 0.0))
        self._tyre.velocity = array('d', (0.0, 0.0, 0.0))
        self._tyre.effort = array('d', (0.0, 0.0, 0.0))
        self._tyre_position = self._tyre.position
        self._tyre_velocity = self._tyre.velocity
        self._tyre_effort = self._tyre.effort
        self._odom = Odometry()
        self._odom.header.stamp = self._stamp
        self._odom.pose.pose.orientation.w = 1.0
        self._odom.pose.covariance = _diagonal(ODOM_VARIANCE)
        self._odom.twist.covariance = _diagonal(ODOM_VARIANCE)
        self._odom_position = self._odom.pose.pose.position
        self._odom_velocity = self._odom.twist.twist.linear
        self._wheel = PoseStamped()
        self._wheel.header.stamp = self._stamp
        self._wheel_position = self._wheel.pose.position
        self._wheel_orientation = self._wheel.pose.orientation
        self._wrench = WrenchStamped()
        self._wrench.header.stamp = self._stamp
        self._wrench_force = self._wrench.wrench.force
        self._wrench_torque = self._wrench.wrench.torque
        self._transform = TransformStamped()
        self._transform.header.stamp = self._stamp
        self._transform.transform.rotation.w = 1.0
        self._transform_translation = self._transform.transform.translation
        self._tf = None if TFMessage is None else TFMessage(transforms=[self._transform])
        self.set_frames(frames)

    def set_frames(self, frames: Frames) -> None:
        """Use new frame ids from the next message on."""
        self.frames = frames
        self._odom.header.frame_id = frames.odom
        self._odom.child_frame_id = frames.base
        self._wheel.header.frame_id = frames.odom
        self._wrench.header.frame_id = frames.contact
        self._transform.header.frame_id = frames.odom
        self._transform.child_frame_id = frames.base

    def clock(self, ns: int) -> Clock:
        """rosgraph_msgs/Clock at ``ns``."""
        _set_stamp(self._clock.clock, ns)
        return self._clock

    def _set_sample_stamp(self, ns: int) -> None:
        if ns != self._stamp_ns:
            self._stamp_ns = ns
            _set_stamp(self._stamp, ns)

    def joint_state(self, sample: Sample) -> JointState:
        """sensor_msgs/JointState: frame_joint (theta1), wheel_joint (theta2), drive_joint.

        drive_joint is the wheel relative to the frame: position theta2 - theta1, its rate,
        and as effort the drivetrain's couple on the wheel (after its losses).
        """
        th1, th2, w1, w2 = sample.state[:4]
        self._set_sample_stamp(sample.stamp_ns)
        position, velocity, effort = self._position, self._velocity, self._effort
        position[0], position[1], position[2] = th1, th2, th2 - th1
        velocity[0], velocity[1], velocity[2] = w1, w2, w2 - w1
        effort[0], effort[1] = joint_efforts(self.model, sample)
        effort[2] = sample.evaluation.drive_couple
        return self._joints

    def powertrain_state(self, sample: Sample) -> JointState:
        """sensor_msgs/JointState ``powertrain_states``: the couples that act.

        See :data:`POWERTRAIN_NAMES`: after the engine's envelope and the drivetrain's losses.
        """
        ev = sample.evaluation
        relative = sample.state[3] - sample.state[2]
        self._set_sample_stamp(sample.stamp_ns)
        velocity, effort = self._pt_velocity, self._pt_effort
        velocity[0], velocity[1], velocity[2] = ev.engine_speed, relative, relative
        effort[0], effort[1], effort[2] = ev.engine_torque, ev.drive_couple, ev.brake_couple
        return self._powertrain

    def odometry(self, sample: Sample) -> Odometry:
        """nav_msgs/Odometry ``odom`` -> ``base_link`` (wheel centre), twist in ``base_link``.

        Pose (x, 0, z) of :func:`centre`, identity orientation; twist linear.x = x_dot,
        linear.z = z_dot (``base_link`` 's axes are ``odom`` 's).
        """
        x, z, xd, zd = centre(self.model.params.wheel_radius, sample.state)
        self._set_sample_stamp(sample.stamp_ns)
        self._odom_position.x = x
        self._odom_position.z = z
        self._odom_velocity.x = xd
        self._odom_velocity.z = zd
        return self._odom

    def transform(self, sample: Sample) -> TransformStamped:
        """geometry_msgs/TransformStamped ``odom`` -> ``base_link``: the pose of :meth:`odometry`.

        Translation (x, 0, z) of :func:`centre`, identity rotation, the same stamp as ``odom``.
        """
        x, z, _, _ = centre(self.model.params.wheel_radius, sample.state)
        self._set_sample_stamp(sample.stamp_ns)
        self._transform_translation.x = x
        self._transform_translation.z = z
        return self._transform

    def tf(self, sample: Sample) -> TFMessage:
        """tf2_msgs/TFMessage holding :meth:`transform` (RuntimeError without tf2_msgs)."""
        if self._tf is None:
            msg = 'tf2_msgs is not installed: /tf messages cannot be built'
            raise RuntimeError(msg)
        self.transform(sample)
        return self._tf

    def wheel_pose(self, sample: Sample) -> PoseStamped:
        """geometry_msgs/PoseStamped of the wheel in ``odom``: centre, rotation theta2 about +y."""
        th2 = sample.state[1]
        x, z, _, _ = centre(self.model.params.wheel_radius, sample.state)
        self._set_sample_stamp(sample.stamp_ns)
        self._wheel_position.x = x
        self._wheel_position.z = z
        q = self._wheel_orientation
        q.y = math.sin(0.5 * th2)
        q.w = math.cos(0.5 * th2)
        return self._wheel

    def contact_wrench(self, sample: Sample) -> WrenchStamped:
        """geometry_msgs/WrenchStamped of the ground on the tyre, at the contact point.

        force.x = Fx (forward +), force.z = Fy (normal, up +), torque.y = -rolling_couple (the
        rolling-resistance couple opposes forward rolling, which is a rotation about +y).
        Rolling: the constraint's reaction, |Fx| <= mu_s * Fy; sliding: the friction force
        Fx = -mu_k * Fy * sign(slip speed); flight: all zero.
        """
        ev = sample.evaluation
        self._set_sample_stamp(sample.stamp_ns)
        self._wrench_force.x = ev.fx
        self._wrench_force.z = ev.fy
        self._wrench_torque.y = -ev.rolling_couple
        return self._wrench

    def tyre_contact(self, sample: Sample) -> JointState:
        """sensor_msgs/JointState ``tyre_contact``: the tyre's contact state.

        Entries :data:`~.interfaces.TYRE_CONTACT_NAMES`: ``tyre_slip`` (slip [m], slip speed
        [m/s], Fx [N]), ``tyre_clearance`` (clearance [m], its rate [m/s], Fy [N]) and
        ``tyre_contact_mode`` (position: the mode's code, :data:`~.interfaces.CONTACT_CODES`,
        the mode that acts from the stamp on with the couples of the step that ended there).
        """
        state, ev = sample.state, sample.evaluation
        self._set_sample_stamp(sample.stamp_ns)
        position, velocity, effort = self._tyre_position, self._tyre_velocity, self._tyre_effort
        position[0], position[1], position[2] = state[4], state[6], float(ev.mode[3])
        velocity[0], velocity[1] = state[5], state[7]
        effort[0], effort[1] = ev.fx, ev.fy
        return self._tyre

    def markers(self, sample: Sample) -> MarkerArray:
        """visualization_msgs/MarkerArray in ``odom``: rim, spokes, frame arm, inner-body CoG."""
        return markers(self.model, sample, self.frames)


def _point(marker: Marker, x: float, z: float) -> None:
    p = Point()
    p.x, p.z = x, z
    marker.points.append(p)


def markers(model: MonowheelModel, sample: Sample, frames: Frames) -> MarkerArray:
    """visualization_msgs/MarkerArray in ``odom``: rim, spokes, frame arm and inner-body CoG."""
    p = model.params
    R, rho1 = p.wheel_radius, p.body_cog_distance
    th1, th2 = sample.state[0], sample.state[1]
    ox, oz, _, _ = centre(R, sample.state)
    phi = p.body_cog_angle + th1
    gx, gz = ox + rho1 * math.cos(phi), oz - rho1 * math.sin(phi)
    st = stamp(sample.stamp_ns)

    def new(mid: int, kind: int, rgba: tuple[float, float, float, float]) -> Marker:
        m = Marker()
        m.header.stamp = st
        m.header.frame_id = frames.odom
        m.ns = 'monowheel'
        m.id = mid
        m.type = kind
        m.action = Marker.ADD
        m.pose.orientation.w = 1.0
        m.color.r, m.color.g, m.color.b, m.color.a = rgba
        return m

    rim = new(0, Marker.CYLINDER, (0.3, 0.3, 0.3, 0.5))
    rim.pose.position.x, rim.pose.position.z = ox, oz
    # A cylinder's axis is its z: turn it onto the axle (+y), a quarter turn about x.
    rim.pose.orientation.x = rim.pose.orientation.w = math.sqrt(0.5)
    rim.scale.x = rim.scale.y = 2.0 * R
    rim.scale.z = 0.1 * R
    spokes = new(1, Marker.LINE_LIST, (0.1, 0.1, 0.1, 1.0))
    spokes.scale.x = 0.02 * R
    for i in range(4):
        # Rim point at angle theta2 + i*pi/2: a rotation by a about +y takes the point below
        # the centre, (0, -R) in (x, z), to (-R sin a, -R cos a).
        a = th2 + 0.5 * math.pi * i
        _point(spokes, ox, oz)
        _point(spokes, ox - R * math.sin(a), oz - R * math.cos(a))
    arm = new(2, Marker.LINE_STRIP, (0.1, 0.4, 0.9, 1.0))
    arm.scale.x = 0.04 * R
    _point(arm, ox, oz)
    _point(arm, gx, gz)
    cog = new(3, Marker.SPHERE, (0.9, 0.3, 0.1, 1.0))
    cog.pose.position.x, cog.pose.position.z = gx, gz
    cog.scale.x = cog.scale.y = cog.scale.z = 0.15 * R
    return MarkerArray(markers=[rim, spokes, arm, cog])


def diagnostic_status(name: str, level: bytes, message: str, hardware_id: str,
                      values: Mapping[str, object]) -> DiagnosticStatus:
    """diagnostic_msgs/DiagnosticStatus with ``values`` as key/value strings.

    Floats are written with ``repr`` precision (``%.6g``), booleans as true/false.
    """
    kv = []
    for key, value in values.items():
        if isinstance(value, bool):
            text = 'true' if value else 'false'
        elif isinstance(value, float):
            text = f'{value:.6g}'
        else:
            text = str(value)
        kv.append(KeyValue(key=key, value=text))
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id,
                            values=kv)


def diagnostic_array(ns: int, statuses: Iterable[DiagnosticStatus]) -> DiagnosticArray:
    """diagnostic_msgs/DiagnosticArray stamped with sim time ``ns``."""
    msg = DiagnosticArray()
    msg.header.stamp = stamp(ns)
    msg.status = list(statuses)
    return msg
