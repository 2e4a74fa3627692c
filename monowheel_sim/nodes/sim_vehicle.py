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
"""One vehicle of sim_node's world: its topics, model, stepper and counters.

A :class:`Vehicle` lives on an rclpy node whose namespace is the vehicle's: ``sim_node``
itself for the world's own vehicle, a node of its own (``<namespace>/sim_node``, in the
world's process) for each of the world's ``vehicles``. The world (:class:`World`, which
``sim_node`` implements) owns time: it steps every vehicle together from its one writer, the
pacing thread, which is the only caller of the methods here but the subscription callbacks
(those only post to the world's inbox).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
import contextlib
import math
from typing import Any, Protocol

from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from visualization_msgs.msg import MarkerArray

from ..config import VehicleOptions, WorldOptions, check_sim_node
from ..config.vehicle import check_against_world
from ..model import PARAMETER_NAMES, MonowheelModel, MonowheelParams, ParameterError, State
from ..model.dynamics import FLIGHT, ROLLING
from ..model.integrator import advance
from ..model.measures import frame_angle, slip_margin
from ..world.inbox import InboxClosedError
from ..world.stepper import CommandError, Stepper
from . import messages, sim_diagnostics
from .interfaces import QOS_COMMAND, QOS_STATE, QOS_TF, TYRE_CONTACT_TOPIC, TYRE_CONTACT_TYPE

__all__ = ['COMMAND_TOPICS', 'COUPLE_NAMES', 'SimOptions', 'Vehicle', 'World', 'first_state',
           'keep_wheel_centre', 'sim_options']

REJECT_LOG_PERIOD_NS = 1_000_000_000  # at most one rejected-command warning per stream per s
#: The two couples of ``cmd_couples`` (sensor_msgs/JointState ``name`` / ``effort``), named
#: as in ``powertrain_states``.
COUPLE_NAMES = {'engine': 'torque', 'brake': 'brake'}
#: The command topics whose publishers are lockstep's controllers.
COMMAND_TOPICS = ('cmd_torque', 'cmd_brake', 'cmd_couples')
RCLError = _rclpy.RCLError  # the middleware's error type (public in neither distribution)


class SimOptions:
    """The world's and one vehicle's options, read as one."""

    def __init__(self, world: WorldOptions, vehicle: VehicleOptions) -> None:
        self.world = world
        self.vehicle = vehicle

    def __getattr__(self, name: str) -> Any:
        owner = self.world if name in _WORLD_NAMES or name in ('dt', 'steps_per') else \
            self.vehicle
        return getattr(owner, name)


_WORLD_NAMES = frozenset(WorldOptions.names())


def sim_options(values: Mapping[str, Any]) -> SimOptions:
    """Validate sim_node's own option values (the world's and its vehicle's) as one."""
    checked = check_sim_node(values)
    return SimOptions(checked.world, checked.vehicle)


def vehicle_options(values: Mapping[str, Any], world: WorldOptions) -> SimOptions:
    """Validate a vehicle's own option values against ``world`` (missing: the defaults)."""
    vehicle = VehicleOptions.from_mapping(values)
    check_against_world(vehicle, world)
    return SimOptions(world, vehicle)


def first_state(model: MonowheelModel, opts: SimOptions) -> State:
    """Return the initial state of ``opts``, checked: the first step from it must be finite.

    The ``initial_*`` options give theta1, theta2 and their rates: the tyre starts rolling on
    the road (slip 0, so the wheel centre is at x = R * theta2; slip speed, clearance and its
    rate 0), and the first step decides the contact mode. Raises
    :class:`~monowheel_sim.model.ParameterError` naming the ``initial_*`` parameters when the
    first RK4 step from the state (couples 0) fails or leaves a non-finite state.
    """
    given = opts.initial_state
    state = model.check_state(given)
    names = 'initial_theta1, initial_theta2, initial_theta1_dot, initial_theta2_dot'
    try:
        after = advance(model, state, 0.0, 0.0, opts.dt)
    except (ArithmeticError, ValueError) as exc:
        msg = f'{names} = {given!r}: the first step from this state fails ({exc})'
        raise ParameterError(msg) from None
    if not all(math.isfinite(v) for v in after):
        msg = f'{names} = {given!r}: the first step from this state is not finite'
        raise ParameterError(msg)
    return state


def keep_wheel_centre(state: State, old_radius: float, new_radius: float) -> State:
    """Re-map the wheel's angle and rate so that its centre keeps its position and speed.

    A run-time change of ``wheel_radius`` [m] would otherwise move the wheel centre
    ``x = R * theta2 + slip`` and change its speed ``R * theta2_dot + slip_speed`` in one step.
    The slip, the slip speed, the clearance and its rate are kept (so in flight the centre's
    height R + clearance changes with R). The frame keeps its angle and rate; the energy
    changes, as with any change of the vehicle.
    """
    th1, th2, w1, w2, slip, u, z, zd = state
    ratio = old_radius / new_radius
    return (th1, th2 * ratio, w1, w2 * ratio, slip, u, z, zd)


def checked_vehicle(values: Mapping[str, Any], opts: SimOptions) -> MonowheelModel:
    """Return the model of ``values`` (vehicle parameters), its first step checked."""
    vehicle = MonowheelParams.from_mapping({n: values[n] for n in PARAMETER_NAMES})
    model = MonowheelModel(vehicle, opts.variant)
    first_state(model, opts)
    return model


class World(Protocol):
    """What a vehicle needs of its world (sim_node)."""

    def post(self, action: Callable[[], None]) -> None:
        """Hand ``action`` to the pacing thread, applied at the step of its arrival."""

    def answer(self, topic: str) -> None:
        """Count a message on command topic ``topic`` for lockstep (pacing thread)."""

    def stamp_ns(self, k: int) -> int:
        """Return the sim time of step ``k`` [ns]."""

    def now_ns(self) -> int:
        """Return the steady wall time [ns]."""


class Vehicle:
    """One vehicle: its publishers and command subscriptions on ``node``, its stepper.

    ``values`` are its validated parameter values (the vehicle's parameters and its own
    options; the world's own vehicle's include the world's options), ``opts`` the options in
    force; it starts at the world's step ``k``.
    """

    def __init__(self, node: Node, world: World, values: dict[str, Any], opts: SimOptions,
                 k: int) -> None:
        self.node = node
        self.world = world
        self.values = values
        self.opts = opts
        vehicle = MonowheelParams.from_mapping({n: values[n] for n in PARAMETER_NAMES})
        self.model = MonowheelModel(vehicle, opts.variant)
        self.sim = Stepper(self.model, opts.dt, first_state(self.model, opts), opts.cmd_timeout,
                           compiled=opts.compiled_physics)
        self.sim.k = k
        self.joined = k  #: the world's step at which it joined
        self.msgs = messages.StateMessages(self.model, self._frames())
        self.pub_joints = node.create_publisher(JointState, 'joint_states', QOS_STATE)
        self.pub_powertrain = node.create_publisher(JointState, 'powertrain_states', QOS_STATE)
        self.pub_odom = node.create_publisher(Odometry, 'odom', QOS_STATE)
        self.pub_wheel = node.create_publisher(PoseStamped, 'wheel_pose', QOS_STATE)
        self.pub_wrench = node.create_publisher(WrenchStamped, 'contact_wrench', QOS_STATE)
        self.pub_tyre = node.create_publisher(TYRE_CONTACT_TYPE, TYRE_CONTACT_TOPIC, QOS_STATE)
        self.pub_markers = node.create_publisher(MarkerArray, 'markers', QOS_STATE)
        self.state_streams: tuple[tuple[Any, Any], ...] = (
            (self.pub_joints, self.msgs.joint_state),
            (self.pub_powertrain, self.msgs.powertrain_state),
            (self.pub_odom, self.msgs.odometry),
            (self.pub_wheel, self.msgs.wheel_pose),
            (self.pub_wrench, self.msgs.contact_wrench),
            (self.pub_tyre, self.msgs.tyre_contact),
        )
        if opts.publish_tf and messages.TF_AVAILABLE:  # odom -> base_link, stamped like odom
            pub_tf = node.create_publisher(messages.TFMessage, '/tf', QOS_TF)
            self.state_streams += ((pub_tf, self.msgs.tf),)
        elif opts.publish_tf:
            node.get_logger().info('/tf is off: tf2_msgs is not installed (odom carries the '
                                   'same odom -> base_link pose)')
        #: Polled for subscribers by the world: the state streams, then markers.
        self.polled = (*(pub for pub, _ in self.state_streams), self.pub_markers)
        #: What the world reads for it before a poll has seen it: no subscriber.
        self.unpolled = (False,) * len(self.polled)
        node.create_subscription(Float64, 'cmd_torque', self._on_torque, QOS_COMMAND)
        node.create_subscription(Float64, 'cmd_brake', self._on_brake, QOS_COMMAND)
        node.create_subscription(JointState, 'cmd_couples', self._on_couples, QOS_COMMAND)
        #: This vehicle's command topics, resolved (lockstep's barrier counts them).
        self.command_topics = tuple(node.resolve_topic_name(t) for t in COMMAND_TOPICS)
        self.name = node.get_fully_qualified_name()
        self.totals = sim_diagnostics.Totals()
        self.window = sim_diagnostics.Window(world.now_ns(), k)
        self._reject_logged: dict[str, int] = {}
        self.reported_failure = False
        self.set_streams()

    def _frames(self) -> messages.Frames:
        o = self.opts
        return messages.Frames(o.odom_frame_id, o.base_frame_id, o.contact_frame_id)

    def set_streams(self) -> None:
        """Take the stream rates of the options in force (steps between messages)."""
        opts = self.opts
        self.n_pub = opts.steps_per(opts.publish_rate_hz)
        self.n_markers = opts.steps_per(opts.marker_rate_hz)
        #: Step counts between the boundaries at which this vehicle may publish.
        self.periods = (self.n_pub, *((self.n_markers,) if opts.publish_markers else ()))

    # ------------------------------------------------------------------ stepping

    def report_failure(self) -> None:
        """Log the numerical failure (once until the next reset)."""
        if not self.reported_failure:
            self.reported_failure = True
            self.node.get_logger().error(
                f'numerical failure, simulation frozen until ~/reset: {self.sim.failure}')

    def check_timeouts(self) -> None:
        """Log (once each) the command streams that have just timed out."""
        for cmd in (self.sim.torque, self.sim.brake):
            if cmd.timed_out and not cmd.reported:
                cmd.reported = True
                self.totals.timeouts += 1
                # Not throttled: one line per stream and timeout (a throttle is per call site,
                # so two streams timing out together would show only one).
                self.node.get_logger().warning(
                    f'{cmd.name}: no command for {self.opts.cmd_timeout:g} s of sim time, '
                    'holding 0 until the next one')

    def reset(self, k: int) -> None:
        """Back to the initial state at the world's step ``k``, commands cleared.

        Raises :class:`~monowheel_sim.model.ParameterError` (nothing changes) if the first
        step from the initial state fails.
        """
        state = first_state(self.model, self.opts)
        self.sim.reset(state)
        self.sim.k = k
        self.totals.frame_peak = 0.0
        self.reported_failure = False

    # ------------------------------------------------------------------ publishing

    def sample(self) -> messages.Sample:
        """Return the state at the current step, with the couples that acted up to it."""
        sim = self.sim
        ev = self.model.evaluate(sim.state, *sim.last_request)
        return messages.Sample(self.world.stamp_ns(sim.k), sim.state, sim.last_request, ev)

    def publish(self, k: int, live: tuple[bool, ...], *, force: bool = False) -> None:
        """Publish what is due at step ``k``; ``live[i]``: ``polled[i]`` has a subscriber."""
        publish_state = force or k % self.n_pub == 0
        publish_markers = self.opts.publish_markers and (force or k % self.n_markers == 0)
        if not (publish_state or publish_markers):
            return
        try:
            sample = self.sample()
        except (ArithmeticError, ValueError) as exc:
            self.node.get_logger().error(f'cannot evaluate the state at step {k}: {exc}',
                                         throttle_duration_sec=5.0)
            return
        n_streams = len(self.state_streams)
        if publish_state:
            for i, (pub, build) in enumerate(self.state_streams):
                if live[i]:
                    self.send(pub, build(sample))
            self.track(sample)
        if publish_markers and live[n_streams]:
            self.send(self.pub_markers, self.msgs.markers(sample))

    def send(self, publisher: Any, msg: Any) -> None:
        """Publish, counting (not raising) a middleware failure while the context is alive.

        Fast DDS can refuse a sample (``RCLError: cannot publish data``), e.g. when a reliable
        reader stalls or vanishes mid-write; one lost sample must not take the simulation down.
        """
        try:
            publisher.publish(msg)
        except RCLError as exc:
            if not self.node.context.ok():
                raise  # shutting down: let the caller's shutdown handling see it
            self.totals.publish_failures += 1
            self.node.get_logger().warning(
                f'{publisher.topic_name}: publish failed ({exc}); '
                f'{self.totals.publish_failures} failures so far, continuing',
                throttle_duration_sec=5.0)

    def track(self, sample: messages.Sample) -> None:
        """Fold a published sample into the diagnostics window and the frame's peak.

        The window keeps the contact modes seen, the peaks of |slip speed| and clearance, and,
        over the samples in contact, the least normal force and (rolling only) the largest
        slip margin |Fx| / (mu_s Fy): how much of the static friction the rolling tyre used.
        """
        w = self.window
        ev = sample.evaluation
        state = sample.state
        params = self.model.params
        code = ev.mode[3]
        w.contact_seen[code] = None  # (an ordered set: the modes in the order first seen)
        w.slip_speed_peak = max(w.slip_speed_peak, abs(state[5]))
        w.clearance_peak = max(w.clearance_peak, state[6])
        if code == ROLLING:
            margin = slip_margin(params.friction_coefficient, ev.fx, ev.fy)
            w.slip_margin = margin if w.slip_margin is None else max(w.slip_margin, margin)
        if code != FLIGHT:
            w.min_fy = min(w.min_fy, ev.fy)
        # Hanging is theta1 = road_grade - (body_cog_angle - pi/2): angles from the vertical.
        upright = params.body_cog_angle - params.road_grade
        if math.sin(upright + state[0]) < 0.0:
            w.overturned = True
        self.totals.frame_peak = max(self.totals.frame_peak, abs(frame_angle(upright,
                                                                             state[0])))

    def statuses(self, now_ns: int) -> list[Any]:
        """Its commands and vehicle diagnostics statuses; a new window starts."""
        out = sim_diagnostics.vehicle_statuses(self.name, self.window, self.sim, self.model,
                                               self.totals)
        self.new_window(now_ns)
        return out

    def new_window(self, now_ns: int) -> None:
        """Start a new diagnostics window at wall time ``now_ns``."""
        self.window = sim_diagnostics.Window(now_ns, self.sim.k, rejected=self.sim.rejected)

    # ------------------------------------------------------------------ commands

    def _post(self, action: Callable[[], None]) -> None:
        # Closed: shutting down, or the simulation failed (the executor raises that).
        with contextlib.suppress(InboxClosedError):
            self.world.post(action)

    def command(self, values: dict[str, float], topic: str) -> None:
        """Latch ``values`` (pacing thread): ``'torque'`` and/or ``'brake'`` [N m].

        The message on ``topic`` (resolved) is an answer for lockstep, valid or not.
        """
        self.world.answer(topic)
        try:
            self.sim.commands(values)
        except CommandError as exc:
            self._log_rejection('+'.join(sorted(values)), str(exc))

    def _log_rejection(self, stream: str, text: str) -> None:
        # Throttled per stream (rclpy's throttle is per call site, shared by all).
        now = self.world.now_ns()
        if now - self._reject_logged.get(stream, -(10**18)) >= REJECT_LOG_PERIOD_NS:
            self._reject_logged[stream] = now
            self.node.get_logger().warning(
                f'rejected: {text} ({self.sim.rejected} rejected commands so far)')

    def _on_torque(self, msg: Float64) -> None:
        value = msg.data
        topic = self.command_topics[0]
        self._post(lambda: self.command({'torque': value}, topic))

    def _on_brake(self, msg: Float64) -> None:
        value = msg.data
        topic = self.command_topics[1]
        self._post(lambda: self.command({'brake': value}, topic))

    def _on_couples(self, msg: JointState) -> None:
        """``cmd_couples``: engine and/or brake couple in one message, latched together."""
        names, effort = list(msg.name), list(msg.effort)
        topic = self.command_topics[2]
        problem = None
        if len(names) != len(effort) or not names:
            problem = (f'name and effort must have the same length >= 1, got {len(names)} '
                       f'names and {len(effort)} efforts')
        elif len(set(names)) != len(names) or not set(names) <= set(COUPLE_NAMES):
            problem = f'names must be distinct, of engine and brake, got {names!r}'
        if problem is not None:
            def reject(text: str = f'cmd_couples: {problem}; keeping the commands') -> None:
                self.world.answer(topic)
                self.sim.rejected += 1
                self._log_rejection('cmd_couples', text)

            self._post(reject)
            return
        values = {COUPLE_NAMES[n]: float(e) for n, e in zip(names, effort, strict=True)}
        self._post(lambda: self.command(values, topic))

    # ------------------------------------------------------------------ parameters

    def change(self, values: dict[str, Any], opts: SimOptions, changed: set[str]) -> None:
        """Take validated new ``values`` and ``opts`` (pacing thread), ``changed`` names."""
        self.values = values
        self.opts = opts
        if changed & set(PARAMETER_NAMES):
            vehicle = MonowheelParams.from_mapping({n: values[n] for n in PARAMETER_NAMES})
            old_radius = self.model.params.wheel_radius
            self.model = MonowheelModel(vehicle, opts.variant)
            self.sim.set_model(self.model)
            self.msgs.model = self.model
            if vehicle.wheel_radius != old_radius:
                self.sim.state = keep_wheel_centre(self.sim.state, old_radius,
                                                   vehicle.wheel_radius)
        self.sim.set_timeout(opts.cmd_timeout)
        self.msgs.set_frames(self._frames())
        self.set_streams()

    def world_changed(self, world: WorldOptions) -> None:
        """Take the world's new options (pacing thread): the same vehicle options."""
        self.opts = SimOptions(world, self.opts.vehicle)
        self.set_streams()
