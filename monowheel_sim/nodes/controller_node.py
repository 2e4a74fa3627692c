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
"""``controller_node``: closes the speed loop around ``sim_node`` with the rider-safety supervisor.

``ros2 run monowheel_sim controller_node`` (or the venv's ``controller_node`` script). It
subscribes ``cmd_vel`` (geometry_msgs/Twist, or TwistStamped with ``use_stamped_cmd_vel``;
``linear.x`` is the speed set-point [m/s], the rest is ignored), ``joint_states`` (the sim's
``frame_joint`` / ``wheel_joint``) and ``odom`` (the wheel centre's position, speed and height
along and above the road), and publishes ``cmd_torque`` (engine couple Ce [N m], forward
positive) and ``cmd_brake`` (brake couple Cb >= 0 [N m]) ``control_rate_hz`` times per second
of sim time. The control law is :class:`monowheel_sim.control.SpeedController`
(``docs/control.md``).

The tyre: each update pairs its ``joint_states`` sample with the ``odom`` sample of the same
stamp (the sim publishes both at each publish boundary) into the model's 8-value state, so that
the controller sees the tyre slide (odom's speed against ``R * wheel rate``) or lift off
(odom's height above ``R``) and reacts (:mod:`monowheel_sim.control.traction`). While odom
samples come, an update waits for its own (at most :data:`ODOM_WAIT_S` of wall time since the
last one came, and at the latest until the next state comes); without one the tyre is taken to
roll, and ``odom_missing_total`` counts it. odom is read raw (:func:`cdr_odometry`).

Time: the loop is clocked by the stamps of ``joint_states`` (sim time), not by a wall-clock
timer, and needs no ``use_sim_time``. A second, keep-last-1 reader of ``joint_states`` gives
the newest sim time the sim has published; with it the node measures the loop delay of each
command (:class:`~monowheel_sim.control.timing.LoopDelayMeter`), and beyond ``max_loop_delay``
(the sim outpaces the controller) the controller coasts with zero couples and says so.
``cmd_timeout`` counts both sim and wall time. A sim that resets or restarts (state or time
jumps) restarts the controller from the measured state, without a windup spike.

Vehicle: with ``follow_vehicle`` the node reads the vehicle parameters of the node
``vehicle_source`` (``sim_node`` in its namespace) from its ``get_parameters`` service, without
blocking any callback, and follows their changes on ``/parameter_events``; its own vehicle
parameters serve until then.

``/diagnostics`` (1 Hz wall; absolute, the status named ``<node's full name>: control``)
reports the loop, the loop delay, the supervisor's interventions, the actuator saturations and
the vehicle in use, with running totals.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
import math
import struct
import sys
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterEvent, ParameterType, SetParametersResult
from rcl_interfaces.srv import GetParameters
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_parameter_events
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from ..config import SIM_NODE_OPTION_NAMES
from ..config.controller import CONTROLLER_OPTION_NAMES, CONTROLLER_OPTIONS, ControllerOptions
from ..control import ControlOutput, SetpointTimeout, SpeedController
from ..control.controller import MODE_CONTROL, MODE_OUTPACED, TRACTION_MODES
from ..control.timing import STUCK_RATE, CommandLag, LoopDelayMeter
from ..control.traction import ROLLING
from ..model import PARAMETER_NAMES, MonowheelParams, ParameterError
from . import messages
from .interfaces import (
    DIAGNOSTICS_TOPIC,
    HARDWARE_ID,
    QOS_COMMAND,
    QOS_NEWEST,
    QOS_STATE,
    frame_effort,
    joint_state,
    status_name,
)
from .parameters import NodeParameters
from .runner import spin_node

__all__ = ['ControllerNode', 'cdr_odometry', 'cdr_stamp', 'main', 'resolve_node_name']

#: setpoint_sync: the stamped set-points kept while no state uses them (10 s at 100 Hz).
SYNC_SETPOINTS_KEPT = 1000
#: odom samples kept to pair with joint_states by stamp (0.5 s of sim time at 100 Hz).
ODOM_KEPT = 50
#: While odom samples come (the last within this much wall time [s]), an update waits for the
#: one stamped like its state; after that it runs without (the tyre taken to roll).
ODOM_WAIT_S = 0.1

DIAGNOSTICS_PERIOD_S = 1.0
#: No joint_states for this long (wall time) turns the diagnostics WARN.
STALE_STATE_S = 2.0
#: Wall time between two checks of the vehicle source, and the longest a query may take [s].
VEHICLE_POLL_S = 1.0
VEHICLE_QUERY_TIMEOUT_S = 5.0
#: The controller's parameters; a shared file may also carry sim_node's, which are dropped.
_PARAMETERS = NodeParameters('controller_node', CONTROLLER_OPTIONS, ignored=SIM_NODE_OPTION_NAMES)


def cdr_stamp(data: bytes) -> float | None:
    """Return the header stamp [s] of a serialized message that starts with a Header.

    CDR: a 4-byte encapsulation header (00 01: little endian, 00 00: big endian), then
    ``stamp.sec`` (int32) and ``stamp.nanosec`` (uint32). None for anything else. Read without
    deserialising the message: the newest-state reader only needs the stamp.
    """
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        return None
    sec, nanosec = struct.unpack_from('<iI' if data[1] == 1 else '>iI', data, 4)
    return sec + nanosec * 1e-9


def cdr_odometry(data: bytes) -> tuple[int, float, float, float, float] | None:
    """Return (stamp [ns], x [m], x' [m/s], z [m], z' [m/s]) of a serialized nav_msgs/Odometry.

    The pose's position x and z and the twist's linear x and z, read from the CDR without
    deserialising the message (with its two covariances that costs 3.5 times a JointState's,
    135 against 38 us; this 1.5 us, measured 2026-12-22). CDR: the 4-byte encapsulation
    header, then the header (stamp: int32, uint32; frame_id: uint32 length with the NUL, the
    bytes), the child_frame_id (4-aligned length, bytes), the pose (position and orientation:
    7 doubles, 8-aligned; covariance: 36 doubles) and the twist (linear, angular: 6 doubles;
    covariance), alignment counted from the end of the encapsulation header. None if it does
    not parse.
    """
    if len(data) < 16 or data[0] != 0 or data[1] not in (0, 1):
        return None
    end = '<' if data[1] == 1 else '>'
    try:
        sec, nanosec, length = struct.unpack_from(end + 'iII', data, 4)
        offset = 16 + length  # the frame_id's bytes end here
        offset += -(offset - 4) % 4
        (length,) = struct.unpack_from(end + 'I', data, offset)
        offset += 4 + length
        offset += -(offset - 4) % 8
        x, _, z = struct.unpack_from(end + '3d', data, offset)
        offset += 8 * (7 + 36)
        xd, _, zd = struct.unpack_from(end + '3d', data, offset)
    except struct.error:
        return None
    return sec * 1_000_000_000 + nanosec, x, xd, z, zd


def resolve_node_name(name: str, namespace: str) -> str:
    """Return the fully qualified node name: ``name`` if it starts with /, else in ``namespace``.

    The form of ``ParameterEvent.node`` and of a node's service prefix: ``/ns/name``.
    """
    if name.startswith('/'):
        return name
    return f'{namespace.rstrip("/")}/{name}'


class ControllerNode(Node):
    """The controller node: set-point and state in, engine and brake couples out."""

    def __init__(self, node_name: str = 'controller_node', *,
                 parameter_files: Sequence[str] = (), overrides: Sequence[str] = (),
                 **kwargs: Any) -> None:
        """Declare and validate the parameters; raises ParameterError for an invalid one.

        ``parameter_files`` are the ``--params-file`` s given (each must give the node
        something).
        """
        super().__init__(node_name, automatically_declare_parameters_from_overrides=True,
                         **kwargs)
        self._values = _PARAMETERS.declare_all(self, parameter_files, overrides)
        self._options = ControllerOptions.from_mapping(
            {n: self._values[n] for n in CONTROLLER_OPTION_NAMES})
        self._own_vehicle = MonowheelParams.from_mapping(
            {n: self._values[n] for n in PARAMETER_NAMES})
        self._controller = SpeedController(self._own_vehicle, self._options)
        self._watchdog = SetpointTimeout(self._options.cmd_timeout)
        self._meter = LoopDelayMeter()
        self._lag = CommandLag()
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)

        self._state_time: float | None = None
        self._state_wall: float | None = None
        self._last_update: float | None = None
        self._pending_setpoint: float | None = None
        #: setpoint_sync: stamped set-points (t [s], value [m/s]) not yet used, oldest first
        #: (at most SYNC_SETPOINTS_KEPT: a source that runs ahead of the states cannot fill the
        #: memory), and the update that waits for one stamped at or after its state.
        self._stamped: deque[tuple[float, float]] = deque(maxlen=SYNC_SETPOINTS_KEPT)
        #: The update that waits (for its set-point, for its odom sample): the state's
        #: message, its 4 joint values, its stamp [s] and [ns].
        self._deferred: tuple[JointState, tuple[float, float, float, float], float,
                              int] | None = None
        #: odom samples by stamp [ns]: (x [m], x' [m/s], z [m], z' [m/s]), oldest first.
        self._odom: dict[int, tuple[float, float, float, float]] = {}
        self._odom_wall: float | None = None  # wall time the last odom sample came [s]
        self._odom_missing = 0
        self._last: ControlOutput | None = None
        self._stamp_ns = 0
        self._updates = 0
        self._rejected = 0
        #: updates, interventions, saturations, outpaced, skids, wheel-spins, flights
        self._window = (0, 0, 0, 0, 0, 0, 0)
        self._delay_max = 0.0  # largest loop delay since the last report [s]

        # The vehicle source (follow_vehicle): its values, what is known, the query in flight.
        self._source = ''
        self._source_values: dict[str, float] = {}
        self._source_vehicle: MonowheelParams | None = None
        self._source_problem = 'not asked yet'
        self._source_variant = ''  # the source's model variant, if it has one
        self._events = 0  # parameter events of the source received
        self._query: Future | None = None
        self._query_events = 0
        self._query_wall = 0.0
        self._vehicle_client: Any = None
        self._vehicle_updates = 0

        self._pub_torque = self.create_publisher(Float64, 'cmd_torque', QOS_COMMAND)
        self._pub_brake = self.create_publisher(Float64, 'cmd_brake', QOS_COMMAND)
        self._pub_diag = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, QOS_STATE)
        # Created first: the executor takes the newest stamp before the backlog's next sample.
        # Raw: only the stamp is read, from the serialized bytes.
        self.create_subscription(JointState, 'joint_states', self._on_newest_state, QOS_NEWEST,
                                 raw=True)
        if self._options.use_stamped_cmd_vel:
            self.create_subscription(TwistStamped, 'cmd_vel', self._on_cmd_vel_stamped,
                                     QOS_COMMAND)
        else:
            self.create_subscription(Twist, 'cmd_vel', self._on_cmd_vel, QOS_COMMAND)
        # Before the states' reader: with both ready, the executor takes the odom sample of a
        # state before the next state (creation order), so that an update finds its own.
        # Raw: four values are read from the serialized bytes.
        self.create_subscription(Odometry, 'odom', self._on_odom, QOS_STATE, raw=True)
        self.create_subscription(JointState, 'joint_states', self._on_state, QOS_STATE)
        self.create_subscription(ParameterEvent, '/parameter_events', self._on_parameter_event,
                                 qos_profile_parameter_events)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.add_pre_set_parameters_callback(_PARAMETERS.as_double)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self._set_source()

        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics, clock=self._steady)
        self.create_timer(VEHICLE_POLL_S, self._poll_vehicle, clock=self._steady)
        # An update waiting for an odom sample that does not come runs after ODOM_WAIT_S.
        self.create_timer(0.5 * ODOM_WAIT_S, self._run_deferred, clock=self._steady)
        o = self._options
        self.get_logger().info(
            f'speed control at {o.control_rate_hz:g} Hz of sim time, supervisor '
            f'{"on" if o.supervisor_enabled else "OFF"} (max frame angle '
            f'{math.degrees(o.max_frame_angle):g} deg), cmd_vel as '
            f'{"TwistStamped" if o.use_stamped_cmd_vel else "Twist"}, vehicle '
            f'{"of " + self._source if o.follow_vehicle else "from own parameters"}')

    # ------------------------------------------------------------------ parameters

    def _check(self, values: dict[str, Any]) -> tuple[ControllerOptions, MonowheelParams]:
        options = ControllerOptions.from_mapping({n: values[n] for n in CONTROLLER_OPTION_NAMES})
        vehicle = MonowheelParams.from_mapping({n: values[n] for n in PARAMETER_NAMES})
        return options, vehicle

    def _validate_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        values = dict(self._values)
        try:
            for p in parameters:
                if p.name not in values:
                    continue  # rclpy's own (use_sim_time, ...)
                values[p.name] = _PARAMETERS.validate(p.name, p.value)
            self._check(values)
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters: list[Parameter]) -> None:
        for p in parameters:
            if p.name in self._values:
                self._values[p.name] = _PARAMETERS.validate(p.name, p.value)
        self._options, self._own_vehicle = self._check(self._values)
        self._set_source()
        self._controller.configure(self.vehicle, self._options)
        self._watchdog.timeout = self._options.cmd_timeout
        self.get_logger().info(
            f'parameters changed: {", ".join(sorted(p.name for p in parameters))}')

    @property
    def options(self) -> ControllerOptions:
        """The controller parameters in force."""
        return self._options

    @property
    def vehicle(self) -> MonowheelParams:
        """The vehicle the controller uses: the source's once confirmed, else its own."""
        if self._options.follow_vehicle and self._source_vehicle is not None:
            return self._source_vehicle
        return self._own_vehicle

    # ------------------------------------------------------------------ the vehicle source

    def _set_source(self) -> None:
        """(Re)target the vehicle source after start-up or a change of its parameters."""
        source = resolve_node_name(self._options.vehicle_source, self.get_namespace())
        if source == self._source and self._vehicle_client is not None:
            return
        if self._vehicle_client is not None:
            self.destroy_client(self._vehicle_client)
        self._source = source
        self._source_values = {}
        self._source_vehicle = None
        self._source_problem = 'not asked yet'
        self._query = None
        self._vehicle_client = self.create_client(GetParameters, f'{source}/get_parameters')
        self._ask_vehicle()

    def _ask_vehicle(self) -> None:
        """Send a get_parameters query to the source if it is there and none is in flight."""
        if not self._options.follow_vehicle or self._query is not None:
            return
        if not self._vehicle_client.service_is_ready():
            self._source_problem = f'no parameter service {self._source}/get_parameters'
            return
        self._query_events = self._events
        self._query_wall = time.monotonic()
        self._query = self._vehicle_client.call_async(
            GetParameters.Request(names=[*PARAMETER_NAMES, 'variant']))
        self._query.add_done_callback(self._on_vehicle_answer)

    def _poll_vehicle(self) -> None:
        """Timer: drop a query that took too long, ask again while not confirmed."""
        if self._query is not None and (time.monotonic() - self._query_wall
                                        > VEHICLE_QUERY_TIMEOUT_S):
            self._query = None
            self._source_problem = f'{self._source}/get_parameters did not answer'
        if self._source_vehicle is None:
            self._ask_vehicle()

    def _on_vehicle_answer(self, future: Future) -> None:
        if future is not self._query:
            return  # dropped (timed out or re-targeted)
        self._query = None
        if self._events != self._query_events:
            self._ask_vehicle()  # a change arrived meanwhile: this answer may predate it
            return
        response = future.result()
        if response is None:
            self._source_problem = f'{self._source}/get_parameters failed'
            return
        values: dict[str, float] = {}
        for name, value in zip(PARAMETER_NAMES, response.values, strict=False):
            if value.type == ParameterType.PARAMETER_DOUBLE:
                values[name] = value.double_value
        answers = list(response.values)
        variant = answers[len(PARAMETER_NAMES)] if len(answers) > len(PARAMETER_NAMES) else None
        self._source_variant = (variant.string_value if variant is not None
                                and variant.type == ParameterType.PARAMETER_STRING else '')
        self._source_values = values
        self._adopt_source()

    def _on_parameter_event(self, msg: ParameterEvent) -> None:
        if msg.node != self._source:
            return
        touched = False
        for p in (*msg.new_parameters, *msg.changed_parameters):
            if p.name in PARAMETER_NAMES:
                touched = True
                if p.value.type == ParameterType.PARAMETER_DOUBLE:
                    self._source_values[p.name] = p.value.double_value
                else:
                    self._source_values.pop(p.name, None)
        for p in msg.deleted_parameters:
            if p.name in PARAMETER_NAMES:
                touched = True
                self._source_values.pop(p.name, None)
        if not touched:
            return
        self._events += 1
        if self._options.follow_vehicle:
            self._adopt_source()
            self._ask_vehicle()  # confirm: the event and the last answer may cross

    def _adopt_source(self) -> None:
        """Use the source's vehicle if its values are complete and valid; else say why not."""
        missing = [n for n in PARAMETER_NAMES if n not in self._source_values]
        if missing:
            self._source_vehicle = None
            self._source_problem = f'{self._source} has no double parameter {missing[0]}'
        else:
            try:
                vehicle = MonowheelParams.from_mapping(self._source_values)
            except ParameterError as exc:
                self._source_vehicle = None
                self._source_problem = f'{self._source} has an invalid vehicle: {exc}'
            else:
                if vehicle != self._source_vehicle:
                    changed = self._source_vehicle is not None
                    self._source_vehicle = vehicle
                    self._vehicle_updates += 1
                    if changed:
                        self.get_logger().info(f'vehicle of {self._source} changed: following')
                    else:
                        self.get_logger().info(f'vehicle of {self._source} confirmed')
                self._source_problem = ''
        self._controller.configure(self.vehicle, self._options)

    # ------------------------------------------------------------------ inputs

    def _setpoint(self, value: float) -> None:
        if not math.isfinite(value):
            self._rejected += 1
            self.get_logger().warning(f'cmd_vel rejected: linear.x = {value!r} is not finite',
                                      throttle_duration_sec=1.0)
            return
        if self._state_time is None:
            self._pending_setpoint = value  # takes effect with the first state sample
        else:
            self._watchdog.receive(value, self._state_time, time.monotonic())

    def _on_cmd_vel(self, msg: Twist) -> None:
        self._setpoint(msg.linear.x)

    def _on_cmd_vel_stamped(self, msg: TwistStamped) -> None:
        if not self._options.setpoint_sync:
            self._setpoint(msg.twist.linear.x)
            return
        value = msg.twist.linear.x
        if not math.isfinite(value):
            self._setpoint(value)  # rejected and counted, as unsynchronised
            return
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        if self._stamped and t < self._stamped[-1][0]:
            self._stamped.clear()  # the source's time went back (a restart): start anew
        self._stamped.append((t, value))
        self._run_deferred()

    def _run_deferred(self) -> None:
        """Run the waiting update once what it waits for came.

        setpoint_sync: a set-point stamped at or after its state. While odom samples come
        (one within ODOM_WAIT_S of wall time): the odom sample stamped like its state.
        """
        if self._deferred is None:
            return
        msg, joints, t, ns = self._deferred
        if self._options.setpoint_sync and (not self._stamped or self._stamped[-1][0] < t):
            return
        odom = self._odom.get(ns)
        now = time.monotonic()
        if (odom is None and self._odom_wall is not None
                and now - self._odom_wall < ODOM_WAIT_S):
            return
        self._deferred = None
        if self._options.setpoint_sync:
            value = None
            while self._stamped and self._stamped[0][0] <= t:
                value = self._stamped.popleft()[1]
            if value is not None:
                self._watchdog.receive(value, t, now)
        if odom is None:
            self._odom_missing += 1
            self._update(msg, joints, t)
        else:
            self._update(msg, self._tyre_state(joints, odom), t)

    def _tyre_state(self, joints: tuple[float, float, float, float],
                    odom: tuple[float, float, float, float]) -> tuple[float, ...]:
        """Return the model's 8-value state from the joints and the odom sample of their stamp.

        slip = x - R theta2, slip_speed = x' - R theta2', clearance = z - R, its rate z', with
        the wheel radius R the controller uses (the sim's, with follow_vehicle).
        """
        th1, th2, w1, w2 = joints
        x, xd, z, zd = odom
        radius = self._controller.params.wheel_radius
        return (th1, th2, w1, w2, x - radius * th2, xd - radius * w2, z - radius, zd)

    def _on_odom(self, data: bytes) -> None:
        parsed = cdr_odometry(data)
        if parsed is None or not all(math.isfinite(x) for x in parsed[1:]):
            self._rejected += 1
            self.get_logger().warning('odom that does not parse or has non-finite values: '
                                      'ignored', throttle_duration_sec=1.0)
            return
        ns, x, xd, z, zd = parsed
        sample = (x, xd, z, zd)
        if self._odom and ns < next(reversed(self._odom)):
            self._odom.clear()  # the sim's time went back (a restart): start anew
        self._odom[ns] = sample
        while len(self._odom) > ODOM_KEPT:
            del self._odom[next(iter(self._odom))]
        self._odom_wall = time.monotonic()
        self._run_deferred()

    def _on_newest_state(self, data: bytes) -> None:
        t = cdr_stamp(data)
        if t is not None:
            self._meter.observe(t, time.monotonic())

    def _on_state(self, msg: JointState) -> None:
        state = joint_state(msg)
        if state is None or not all(math.isfinite(x) for x in state):
            self._rejected += 1
            self.get_logger().warning('joint_states without finite frame_joint/wheel_joint '
                                      'position and velocity: ignored',
                                      throttle_duration_sec=1.0)
            return
        wall = time.monotonic()
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        if self._state_time is not None and t < self._state_time:
            self._watchdog.restart(t)  # the sim restarted: its clock went back
            self._last_update = None
            self._meter.reset()
            self._source_vehicle = None  # a new sim process: confirm its vehicle again
            self._source_problem = 'sim restarted: asking again'
            self._controller.configure(self.vehicle, self._options)
            self._ask_vehicle()
        self._meter.observe(t, wall)
        self._state_time = t
        self._state_wall = wall
        self._stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if self._pending_setpoint is not None:
            self._watchdog.receive(self._pending_setpoint, t, wall)
            self._pending_setpoint = None
        period = self._options.period
        # Half a publish step of tolerance: stamps are whole physics steps.
        if self._last_update is not None and t - self._last_update < period - 0.5e-3:
            return
        self._last_update = t
        waiting = self._deferred
        if waiting is not None and not (self._options.setpoint_sync and (
                not self._stamped or self._stamped[-1][0] < waiting[2])):
            # It waits only for its odom sample, which did not come before the next state:
            # it runs without (no update is lost for odom).
            self._deferred = None
            self._odom_missing += 1
            self._update(*waiting[:3])
        # A newer state replaces one still waiting for its set-point.
        self._deferred = (msg, state, t, self._stamp_ns)
        self._run_deferred()

    def _update(self, msg: JointState, state: Sequence[float], t: float) -> None:
        """Compute and publish the couples for the state ``state`` stamped ``t`` [s]."""
        now = time.monotonic()
        delay = max(self._meter.delay(t, now), self._command_lag(msg, state, t))
        self._delay_max = max(self._delay_max, delay)
        # With the largest delay of the last second of wall time: resume after a calm second.
        out = self._controller.update(t, state, self._watchdog.setpoint(t, now), delay,
                                      self._meter.worst(delay, now))
        if out.reset:
            self._lag.reset()
        self._lag.sent(t, out.tau_command)
        was = self._last.mode if self._last is not None else MODE_CONTROL
        if out.mode != was and MODE_OUTPACED in (out.mode, was):
            if out.mode == MODE_OUTPACED:
                self.get_logger().warning(
                    f'sim outpaces the controller at t = {t:.3f} s: loop delay {delay:.3g} s '
                    f'of sim time > max_loop_delay {self._options.max_loop_delay:g} s: '
                    'coasting with zero couples', throttle_duration_sec=1.0)
            else:
                self.get_logger().info(f'loop delay back within max_loop_delay at '
                                       f't = {t:.3f} s: controlling again',
                                       throttle_duration_sec=1.0)
        self._log_tyre(out, self._last)
        self._last = out
        self._updates += 1
        self._pub_torque.publish(Float64(data=out.engine_torque))
        self._pub_brake.publish(Float64(data=out.brake_torque))
        if out.reset:
            self.get_logger().info(f'state jump at t = {t:.3f} s (sim reset or restart): '
                                   'controller restarted from the measured state')
        if out.remapped:
            self.get_logger().info(
                f'wheel angle re-mapped at t = {t:.3f} s: the sim\'s wheel radius is '
                f'{self._controller.params.wheel_radius:.6g} m (not a reset)')
            self._ask_vehicle()

    def _log_tyre(self, out: ControlOutput, last: ControlOutput | None) -> None:
        """Say when the tyre leaves rolling (and what the controller does) and rolls again."""
        was = last.tyre if last is not None else ROLLING
        if out.tyre == was or out.tyre == 'unknown':
            return
        t = out.time
        if out.tyre == ROLLING:
            if was in TRACTION_MODES:
                self.get_logger().info(f'tyre rolls again at t = {t:.3f} s',
                                       throttle_duration_sec=1.0)
            return
        what = {'skid': f'skids (slip speed {out.slip_speed:.3g} m/s)',
                'spin': f'spins (slip speed {out.slip_speed:.3g} m/s)',
                'flight': f'is off the road (clearance {out.clearance:.3g} m)'}[out.tyre]
        if out.mode in TRACTION_MODES:
            action = {'skid': 'brake released', 'spin': 'drive cut',
                      'flight': 'zero couples'}[out.mode]
        elif not self._options.traction_control:
            action = 'no reaction (traction_control false)'
        else:
            action = f'mode {out.mode}'
        self.get_logger().warning(f'tyre {what} at t = {t:.3f} s: {action}',
                                  throttle_duration_sec=1.0)

    def _command_lag(self, msg: JointState, state: Sequence[float], t: float) -> float:
        """Return the lag [s] of the command in force at ``t`` (0 if it cannot be told).

        From the couple the sim applied, recovered from the frame joint's effort
        (:class:`~monowheel_sim.control.timing.CommandLag`). Nothing can be told without an
        effort, of the paper variant (no reaction on the frame), or with a brake that may be
        stuck. After a sim reset (the sim cleared its commands) the history restarts.
        """
        effort = frame_effort(msg)
        relative = state[3] - state[2]
        if effort is None or not math.isfinite(effort) or self._source_variant == 'paper':
            return 0.0
        applied = -effort + self._controller.params.bearing_damping * relative
        lag = self._lag.lag(t, applied, abs(relative) > STUCK_RATE)
        return 0.0 if lag is None else lag

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response
                  ) -> Trigger.Response:
        self._controller.restart()
        self._last_update = None
        response.success = True
        response.message = 'controller restarted: integral cleared, reference = measured speed'
        return response

    # ------------------------------------------------------------------ diagnostics

    def _vehicle_text(self) -> tuple[str, str]:
        """Return (what vehicle is in use, a problem to report or '')."""
        if not self._options.follow_vehicle:
            return 'own parameters (follow_vehicle false)', ''
        if self._source_vehicle is None:
            return (f'own parameters: {self._source} not confirmed ({self._source_problem})',
                    f'vehicle of {self._source} not confirmed: using own parameters')
        used = self._controller.params
        if used.wheel_radius != self._source_vehicle.wheel_radius:
            return (f'{self._source}, wheel radius {used.wheel_radius:.6g} m inferred from a '
                    're-mapped wheel angle', '')
        return f'{self._source} (confirmed)', ''

    def _publish_diagnostics(self) -> None:
        c, o, out = self._controller, self._options, self._last
        traction = c.traction
        totals = (self._updates, c.supervisor_interventions, c.saturations, c.outpaced,
                  traction.skids, traction.spins, traction.flights)
        updates, interventions, saturations, outpaced = totals[:4]
        (w_updates, w_interventions, w_saturations, w_outpaced, w_skids, w_spins,
         w_flights) = (now_total - was for now_total, was in zip(totals, self._window,
                                                                 strict=True))
        self._window = totals
        delay_max, self._delay_max = self._delay_max, 0.0
        problems = []
        level = DiagnosticStatus.OK
        now = time.monotonic()
        if self._state_wall is None or now - self._state_wall > STALE_STATE_S:
            level = DiagnosticStatus.WARN
            problems.append('no joint_states: not controlling')
        mode = out.mode if out else MODE_CONTROL
        if mode == MODE_OUTPACED or w_outpaced:
            level = DiagnosticStatus.WARN
            problems.append(f'sim outpaces the controller: loop delay up to {delay_max:.3g} s '
                            f'of sim time (max_loop_delay {o.max_loop_delay:g} s): coasting '
                            'with zero couples')
        if self._watchdog.timed_out:
            level = DiagnosticStatus.WARN
            problems.append(f'no cmd_vel for {o.cmd_timeout:g} s: stopping')
        tyre = out.tyre if out else ROLLING
        if tyre not in (ROLLING, 'unknown') or w_skids or w_spins or w_flights:
            level = DiagnosticStatus.WARN
            left = ', '.join(f'{n} {k}' for n, k in ((w_skids, 'skids'), (w_spins, 'wheel-spins'),
                                                    (w_flights, 'flights')) if n)
            reaction = ('brake released in a skid, drive cut in a wheel-spin, zero couples in '
                        'flight' if o.traction_control else 'traction_control off: no reaction')
            problems.append(f'tyre not rolling (now: {tyre}; this period: {left or "none"}): '
                            f'{reaction}')
        if not o.supervisor_enabled:
            level = DiagnosticStatus.WARN
            problems.append('supervisor OFF: the frame may swing past horizontal or over the top')
        vehicle, vehicle_problem = self._vehicle_text()
        if vehicle_problem:
            level = DiagnosticStatus.WARN
            problems.append(vehicle_problem)
        if w_interventions:
            problems.append(f'supervisor limited {w_interventions} of {w_updates} updates')
        if w_saturations:
            problems.append(f'actuators saturated in {w_saturations} updates')
        differs = ''
        if self._source_vehicle is not None:
            own, theirs = self._own_vehicle.to_dict(), self._source_vehicle.to_dict()
            differs = ','.join(n for n in PARAMETER_NAMES if own[n] != theirs[n])
        values: dict[str, object] = {
            'setpoint': out.setpoint if out else 0.0,
            'reference': out.reference if out else 0.0,
            'speed': out.speed if out else 0.0,
            'frame_angle_rad': out.frame_angle if out else 0.0,
            'wheel_couple_request': out.tau_request if out else 0.0,
            'wheel_couple_command': out.tau_command if out else 0.0,
            'engine_torque': out.engine_torque if out else 0.0,
            'brake_torque': out.brake_torque if out else 0.0,
            'mode': mode,
            'tyre': tyre,
            'wheel_speed': out.wheel_speed if out else 0.0,
            'slip_speed': out.slip_speed if out else 0.0,
            'clearance': out.clearance if out else 0.0,
            'traction_control': o.traction_control,
            'loop_delay_s': out.loop_delay if out and out.loop_delay is not None else 0.0,
            'loop_delay_max_s': delay_max,
            'supervisor_enabled': o.supervisor_enabled,
            'supervisor_limited': bool(out and out.supervisor_limited),
            'vehicle': vehicle,
            'vehicle_differs_from_own': differs,
            'wheel_radius': c.params.wheel_radius,
            'updates_total': updates,
            'supervisor_interventions_total': interventions,
            'saturations_total': saturations,
            'held_updates_total': c.holds,
            'outpaced_total': outpaced,
            'resets_total': c.resets,
            'wheel_remaps_total': c.remaps,
            'vehicle_updates_total': self._vehicle_updates,
            'setpoint_timeouts_total': self._watchdog.timeouts,
            'rejected_total': self._rejected,
            'invalid_inputs_total': c.invalid_inputs,
            'skids_total': traction.skids,
            'wheel_spins_total': traction.spins,
            'flights_total': traction.flights,
            'traction_interventions_total': traction.interventions,
            'odom_missing_total': self._odom_missing,
        }
        name = status_name(self.get_fully_qualified_name(), 'control')
        status = messages.diagnostic_status(name, level, '; '.join(problems) or 'ok',
                                            HARDWARE_ID, values)
        self._pub_diag.publish(messages.diagnostic_array(self._stamp_ns, [status]))


def main(args: list[str] | None = None) -> int:
    """Run the node until Ctrl-C or SIGTERM; return the exit status (2: invalid parameters)."""
    return spin_node(ControllerNode, 'controller_node', args)


if __name__ == '__main__':
    sys.exit(main())
