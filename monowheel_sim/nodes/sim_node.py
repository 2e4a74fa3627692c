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
"""``sim_node``: runs the monowheel model at a fixed rate and serves it on ROS 2 interfaces.

``ros2 run monowheel_sim sim_node --ros-args --params-file config/monowheel.yaml`` (or the
``sim_node`` script of the venv). Interfaces, QoS, parameters and time semantics are documented
in ``docs/ros_interfaces.md``; in short:

* The node owns time. Physics advances in whole steps of ``dt = 1/physics_rate_hz`` (the
  :class:`~monowheel_sim.world.stepper.Stepper`); sim time is ``k * dt`` for the integer step
  counter ``k``, published on ``/clock`` and used for every stamp.
* One writer: a pacing thread of its own advances the simulation, latches the commands,
  applies resets, pauses and parameter changes, and publishes. The executor's thread only
  records what arrived, with its arrival time, in the :class:`~monowheel_sim.world.inbox.Inbox`
  (services and parameter changes wait there for their answer). (An rclpy timer wake-up costs
  about 0.7 ms of CPU in the executor, a thread's sleep on the monotonic clock about 20 us:
  at 100 wake-ups per second that is most of the node's cost at real time.)
* When to step is the :class:`~monowheel_sim.world.pacing.Pacer` 's answer.
  ``real_time_factor`` > 0: the pacing thread sleeps until the wall time at which the next
  publish boundary is due (the period scaled by the factor), then advances the simulation to the
  wall-clock target in whole steps, catching up after a late wake-up (at most
  :data:`MAX_CATCH_UP_S` of sim time at once; beyond that the lag is dropped and counted as an
  overrun). What arrived takes effect at the step its arrival time belongs to, so wall-clock
  jitter never changes the physics, and commands that arrive within one step's wall time, on
  different topics, take effect at the same step.
  ``real_time_factor`` = 0: publish periods run back to back; what arrived takes effect at the
  next publish boundary. ``cmd_couples`` sets both couples at one step whatever the rate.
* ``lockstep``: the world takes one publish period at a time, each once every publisher of a
  command topic has answered the state that began it (:mod:`monowheel_sim.world.lockstep`),
  or on ``~/step``; after ``lockstep_timeout_s`` of wall time without every answer it runs
  free (paced as above) until a period is answered in full again.
* With the same commands taking effect at the same steps the trajectory is bit-identical to
  :func:`monowheel_sim.model.simulate` at any real-time factor. ``/diagnostics`` (absolute,
  statuses named ``<node's full name>: <task>``) reports the step at which the latest command
  of each stream took effect.
"""

from __future__ import annotations

from collections.abc import Sequence
import contextlib
import dataclasses
from fractions import Fraction
import math
import sys
import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import MarkerArray

from ..config import SIM_NODE_OPTION_NAMES, VehicleOptions, WorldOptions, check_sim_node
from ..model import PARAMETER_NAMES, MonowheelModel, MonowheelParams, ParameterError, State
from ..model.integrator import advance
from ..model.measures import frame_angle, slip_margin
from ..world.inbox import Arrival, Inbox, InboxClosedError
from ..world.lockstep import Lockstep
from ..world.pacing import Pacer
from ..world.stepper import CommandError, Stepper
from . import messages, sim_diagnostics
from .interfaces import (
    DIAGNOSTICS_TOPIC,
    QOS_CLOCK,
    QOS_COMMAND,
    QOS_STATE,
    QOS_TF,
)
from .parameters import SIM_PARAMETERS, is_builtin
from .runner import spin_node

__all__ = ['MAX_CATCH_UP_S', 'SimNode', 'main']

#: Most sim time one wake-up may integrate to catch up with the wall clock [s].
MAX_CATCH_UP_S = 0.1
#: Wall time between two polls of the graph (the publishers' subscription counts, and in
#: lockstep the command topics' publisher counts) [s]: topics without a subscriber are not
#: built; a subscriber gets its first message at most this long after rclpy has discovered
#: it. The executor polls (a timer); the pacing thread only reads the last poll.
GRAPH_POLL_S = 0.05
DIAGNOSTICS_PERIOD_NS = 1_000_000_000
REJECT_LOG_PERIOD_NS = 1_000_000_000  # at most one rejected-command warning per stream per s
#: The two couples of ``cmd_couples`` (sensor_msgs/JointState ``name`` / ``effort``), named
#: as in ``powertrain_states``.
COUPLE_NAMES = {'engine': 'torque', 'brake': 'brake'}
#: How long a service or parameter change waits for the pacing thread's answer [s].
ANSWER_TIMEOUT_S = 10.0
#: The command topics whose publishers are lockstep's controllers.
COMMAND_TOPICS = ('cmd_torque', 'cmd_brake', 'cmd_couples')
#: While lockstep waits, the publisher counts are polled this often at least [s].
LOCKSTEP_POLL_S = 0.05
#: How long destroy_node waits for the pacing thread [s].
THREAD_JOIN_TIMEOUT_S = 5.0
RCLError = _rclpy.RCLError  # the middleware's error type (public in neither distribution)


class SimNode(Node):
    """The simulation node: time loop, command subscribers, state publishers and services."""

    def __init__(self, node_name: str = 'sim_node', *, parameter_files: Sequence[str] = (),
                 overrides: Sequence[str] = (), **kwargs: Any) -> None:
        """Declare and validate the parameters, then start the simulation at step 0.

        ``parameter_files`` are the ``--params-file`` s given (each must give the node
        something), ``overrides`` the ``-p`` rules (each must take effect). Raises
        :class:`~monowheel_sim.model.ParameterError` for an invalid parameter, a parameter
        file that gives the node nothing or an override that a file shadows.
        """
        # Set first: rclpy may call destroy_node() on a node whose __init__ raised.
        self._wake = threading.Event()  # interrupts the pacing thread's sleep
        self._scheduled_wake = True  # the last wake-up was the schedule's (not an arrival's)
        self._inbox = Inbox(self._wake.set, self._now_ns)
        self._pacer: Pacer | None = None
        self._stopping = False
        self._thread: threading.Thread | None = None
        self._thread_error: BaseException | None = None
        super().__init__(node_name, automatically_declare_parameters_from_overrides=True,
                         **kwargs)
        values = SIM_PARAMETERS.declare_all(self, parameter_files, overrides)
        self._values = values
        self._opts = _options({n: values[n] for n in SIM_NODE_OPTION_NAMES})
        vehicle = MonowheelParams.from_mapping({n: values[n] for n in PARAMETER_NAMES})
        opts = self._opts
        self._model = MonowheelModel(vehicle, opts.variant)
        self._sim = Stepper(self._model, opts.dt, first_state(self._model, opts),
                            opts.cmd_timeout)
        step_ns = Fraction(1_000_000_000) / Fraction(opts.physics_rate_hz)
        self._step_ns_num, self._step_ns_den = step_ns.numerator, step_ns.denominator
        self._frames = messages.Frames(opts.odom_frame_id, opts.base_frame_id,
                                       opts.contact_frame_id)
        self._msgs = messages.StateMessages(self._model, self._frames)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)  # CLOCK_MONOTONIC
        self._set_streams()

        self._pub_clock = (self.create_publisher(ClockMsg, '/clock', QOS_CLOCK)
                           if opts.publish_clock else None)
        self._pub_joints = self.create_publisher(JointState, 'joint_states', QOS_STATE)
        self._pub_powertrain = self.create_publisher(JointState, 'powertrain_states', QOS_STATE)
        self._pub_odom = self.create_publisher(Odometry, 'odom', QOS_STATE)
        self._pub_wheel = self.create_publisher(PoseStamped, 'wheel_pose', QOS_STATE)
        self._pub_wrench = self.create_publisher(WrenchStamped, 'contact_wrench', QOS_STATE)
        self._pub_markers = self.create_publisher(MarkerArray, 'markers', QOS_STATE)
        self._pub_diag = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, QOS_STATE)
        self._state_streams: tuple[tuple[Any, Any], ...] = (
            (self._pub_joints, self._msgs.joint_state),
            (self._pub_powertrain, self._msgs.powertrain_state),
            (self._pub_odom, self._msgs.odometry),
            (self._pub_wheel, self._msgs.wheel_pose),
            (self._pub_wrench, self._msgs.contact_wrench),
        )
        if opts.publish_tf and messages.TF_AVAILABLE:  # odom -> base_link, stamped like odom
            pub_tf = self.create_publisher(messages.TFMessage, '/tf', QOS_TF)
            self._state_streams += ((pub_tf, self._msgs.tf),)
        elif opts.publish_tf:
            self.get_logger().info('/tf is off: tf2_msgs is not installed (odom carries the '
                                   'same odom -> base_link pose)')
        # Polled for subscribers: the state streams, then markers and /clock (if published).
        self._polled = (*(pub for pub, _ in self._state_streams), self._pub_markers,
                        *(() if self._pub_clock is None else (self._pub_clock,)))
        self.create_subscription(Float64, 'cmd_torque', self._on_torque, QOS_COMMAND)
        self.create_subscription(Float64, 'cmd_brake', self._on_brake, QOS_COMMAND)
        self.create_subscription(JointState, 'cmd_couples', self._on_couples, QOS_COMMAND)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.create_service(SetBool, '~/pause', self._on_pause)
        self.create_service(Trigger, '~/step', self._on_step)

        self.add_pre_set_parameters_callback(SIM_PARAMETERS.as_double)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        # Run-time statistics (diagnostics) and pacing state.
        self._paused = False
        self._reported_failure = False
        self._totals = sim_diagnostics.Totals()
        self._reject_logged: dict[str, int] = {}
        now = self._now_ns()
        self._window = sim_diagnostics.Window(now, 0)
        self._diagnostics_due_ns = now + DIAGNOSTICS_PERIOD_NS
        self._pause_start_ns: int | None = None
        self._thread_failed = self.create_guard_condition(self._raise_thread_error)
        self._lockstep = (Lockstep([self.resolve_topic_name(t) for t in COMMAND_TOPICS],
                                   round(opts.lockstep_timeout_s * 1e9), self._now_ns)
                          if opts.lockstep else None)
        self._lockstep_last_ns: int | None = None  # wall time the last locked period began
        # The graph as the executor last polled it (GraphPoll), replaced whole: the pacing
        # thread makes no graph query of its own (its only middleware calls are publishes).
        self._graph = self._poll_graph()
        self.create_timer(GRAPH_POLL_S, self._on_graph_poll, clock=self._steady)
        self._halt = False  # set at a boundary where the lockstep world waits: _run stops
        if self._lockstep is None:
            self._publish_boundaries(self._sim.k, force=True)
        # (In lockstep the first state is published once a controller is there to answer it.)
        if opts.start_paused:
            self._paused = True
            self.pacer.pause()
            self._pause_start_ns = now
        self._schedule()
        self._thread = threading.Thread(target=self._pace, name='sim_node pacing', daemon=True)
        self._thread.start()
        self.get_logger().info(
            f'simulating the {opts.variant} model at {opts.physics_rate_hz:g} Hz, '
            f'real-time factor {opts.real_time_factor:g}, publishing at '
            f'{opts.publish_rate_hz:g} Hz')

    # ------------------------------------------------------------------ time loop

    @staticmethod
    def _now_ns() -> int:
        """Steady wall time [ns]: CLOCK_MONOTONIC, the clock of rclpy's STEADY_TIME."""
        return time.monotonic_ns()

    def stamp_ns(self, k: int) -> int:
        """Sim time of step ``k`` in integer nanoseconds."""
        return k * self._step_ns_num // self._step_ns_den

    def _set_streams(self) -> None:
        opts = self._opts
        self._n_pub = opts.steps_per(opts.publish_rate_hz)
        self._n_clock = opts.steps_per(opts.clock_rate_hz)
        self._n_markers = opts.steps_per(opts.marker_rate_hz)
        # Step counts between the boundaries at which something may be published.
        self._periods = tuple(n for n, on in ((self._n_pub, True),
                                              (self._n_clock, opts.publish_clock),
                                              (self._n_markers, opts.publish_markers)) if on)
        rates = {'physics_rate_hz': opts.physics_rate_hz, 'boundary_steps': self._n_pub,
                 'real_time_factor': opts.real_time_factor}
        if self._pacer is None:
            self._pacer = Pacer(self._now_ns, max_catch_up_s=MAX_CATCH_UP_S, **rates)
        else:
            self._pacer.configure(**rates)

    @property
    def pacer(self) -> Pacer:
        """The wall-clock schedule of the simulation."""
        assert self._pacer is not None
        return self._pacer

    def _schedule(self) -> None:
        """(Re)start pacing from now: after start-up, a reset, a resume or a rate change."""
        self.pacer.restart(self._sim.k)
        self._wake.set()

    def _running(self) -> bool:
        return not self._paused and self._sim.failure is None

    def _pace(self) -> None:
        """Run the simulation's one writer (the pacing thread's loop) until destroy_node.

        Each turn: apply what arrived, each at its step; step as the pacer says; publish
        the diagnostics when due; sleep until the next boundary, an arrival or a wake-up.
        """
        wake = self._wake
        try:
            while not self._stopping:
                wake.clear()  # before taking: an arrival after this sets it again
                for arrival in self._inbox.take():
                    self._apply_arrival(arrival)
                delay = self._advance()
                now = self._now_ns()
                if now >= self._diagnostics_due_ns:
                    self._diagnostics_due_ns = max(self._diagnostics_due_ns
                                                   + DIAGNOSTICS_PERIOD_NS, now)
                    self._publish_diagnostics()
                until_diagnostics = (self._diagnostics_due_ns - now) * 1e-9
                boundary = delay is not None and delay <= until_diagnostics
                delay = until_diagnostics if delay is None else min(delay, until_diagnostics)
                # Only a wake-up for a boundary is a tick of the schedule (for the period
                # statistics): not one for an arrival or for the diagnostics.
                self._scheduled_wake = (delay <= 0.0 or not wake.wait(delay)) and boundary
        except Exception as exc:  # handed to the executor's thread, which raises it
            self._inbox.close(f'the simulation stopped: {exc}')
            if self._stopping or not self.context.ok():
                return  # shutting down: publishing on a context that is gone fails
            self._thread_error = exc
            self._thread_failed.trigger()
        self._inbox.close('sim_node is shutting down')

    def _raise_thread_error(self) -> None:
        if self._thread_error is not None:
            raise self._thread_error

    def _apply_arrival(self, arrival: Arrival) -> None:
        """Step to the step ``arrival`` belongs to (real_time_factor > 0), then apply it."""
        if (self._running() and self.pacer.real_time_factor > 0.0
                and (self._lockstep is None or self._lockstep.mode == 'free')):
            self._take(self.pacer.steps_due(self._sim.k, arrival.wall_ns))
        arrival.run()

    def _advance(self) -> float | None:
        """One turn of the pacing loop: step as due, then return the sleep [s].

        ``None``: paused or frozen, sleep until an arrival or a wake-up.
        """
        if not self._running():
            return None
        if self._lockstep is not None and self._lockstep.mode != 'free':
            return self._lockstep_turn()
        pacer = self.pacer
        if pacer.real_time_factor > 0.0 and self._scheduled_wake:
            pacer.tick()
        self._take(pacer.steps_due(self._sim.k))
        return pacer.sleep_s(self._sim.k)

    # ------------------------------------------------------------------ lockstep

    def _command_publishers(self) -> dict[str, int]:
        """Return the command topics' publisher counts, as polled last (GRAPH_POLL_S).

        A count up to 50 ms of wall time old only delays when a controller that has just come
        or gone is counted.
        """
        return self._graph.publishers

    def _lockstep_turn(self) -> float:
        """One turn of a lockstep world that waits (mode start or locked); return the sleep."""
        lock = self._lockstep
        assert lock is not None
        publishers = self._command_publishers()
        if lock.mode == 'start':
            # The first state, once a controller is there and reads joint_states.
            if lock.registered(publishers) and self._graph.subscribed[0]:  # joint_states
                self._publish_boundaries(self._sim.k, force=True)
                lock.wait(publishers)
                self.get_logger().info(
                    f'lockstep: a controller is there, the world waits for its answers from '
                    f'step {self._sim.k} on')
                return 0.0
            return LOCKSTEP_POLL_S
        verdict = lock.check(publishers)
        if verdict.timed_out:
            self.get_logger().warning(
                f'lockstep: no answer from every controller within '
                f'{lock.timeout_ns * 1e-9:g} s at step {self._sim.k} '
                f'({lock.missing(publishers)}): running free until every controller answers a '
                f'period again ({lock.timeouts} timeouts so far)')
            self._halt = False
            self.pacer.restart(self._sim.k)  # free from now, owing nothing
            return 0.0
        if not verdict.go:
            return min(verdict.wait_ns * 1e-9, LOCKSTEP_POLL_S)
        rtf = self.pacer.real_time_factor
        now = self._now_ns()
        if rtf > 0.0 and self._lockstep_last_ns is not None:
            # Never faster than the real-time factor (and never catching up after a wait).
            due = self._lockstep_last_ns + round(self.pacer.tick_period_s * 1e9)
            if now < due:
                lock.periods -= 1  # not taken yet: counted when it is
                return (due - now) * 1e-9
        self._lockstep_last_ns = now
        self._take_period()
        return 0.0

    def _take_period(self) -> None:
        """Take the steps to the next publish boundary (a lockstep period)."""
        self._halt = False
        self._run(self._n_pub - self._sim.k % self._n_pub)

    def _lockstep_boundary(self) -> None:
        """At a publish boundary of a lockstep world: wait here (locked), or lock again."""
        lock = self._lockstep
        assert lock is not None
        publishers = self._command_publishers()
        if lock.mode == 'locked':
            lock.wait(publishers)
            self._halt = True
        elif lock.mode == 'free' and lock.free_boundary(publishers):
            self._halt = True
            self._lockstep_last_ns = None
            self.get_logger().info(
                f'lockstep: every controller answered again; locked from step {self._sim.k}')

    def _on_step(self, request: Trigger.Request, response: Trigger.Response
                 ) -> Trigger.Response:
        return self._answer(lambda: self._step(response), response, 'step')

    def _step(self, response: Trigger.Response) -> Trigger.Response:
        """``~/step``: take one lockstep period now, whatever the answers."""
        lock = self._lockstep
        problem = None
        if lock is None:
            problem = 'not in lockstep (lockstep is false): the world runs on its own'
        elif lock.mode == 'free':
            problem = 'lockstep runs free after a timeout: the world runs on its own'
        elif self._paused:
            problem = 'paused'
        elif self._sim.failure is not None:
            problem = f'frozen until ~/reset: {self._sim.failure}'
        if problem is not None:
            response.success = False
            response.message = f'step refused at step {self._sim.k}: {problem}'
            return response
        assert lock is not None
        if lock.mode == 'start':
            lock.mode = 'locked'  # its boundary waits from the step on
        self._take_period()
        response.success = True
        response.message = (f'stepped to t = {self._sim.time:.6f} s (step {self._sim.k})')
        return response

    def _take(self, turn: Any) -> None:
        """Take the steps of ``turn`` (a :class:`~monowheel_sim.world.pacing.Turn`)."""
        if turn.dropped:
            self.get_logger().warning(
                f'cannot keep up: {turn.steps + turn.dropped} steps due, integrating '
                f'{turn.steps} and dropping {turn.dropped * self._opts.dt:.3f} s of sim time '
                f'({self.pacer.overruns} overruns so far)', throttle_duration_sec=5.0)
        if turn.steps > 0:
            self._run(turn.steps)

    def _run(self, n: int) -> None:
        """Take ``n`` steps, stopping at each boundary where something may be published."""
        sim = self._sim
        end = sim.k + n
        periods = self._periods
        while sim.k < end:
            k = sim.k
            chunk = end - k
            for period in periods:
                chunk = min(chunk, period - k % period)
            if sim.run(chunk) < chunk:
                self._report_failure()
                return
            self._publish_boundaries(sim.k)
            if self._lockstep is not None and sim.k % self._n_pub == 0:
                self._lockstep_boundary()
                if self._halt:
                    break
        self._check_timeouts()

    def _report_failure(self) -> None:
        if not self._reported_failure:
            self._reported_failure = True
            self.get_logger().error(
                f'numerical failure, simulation frozen until ~/reset: {self._sim.failure}')

    def _check_timeouts(self) -> None:
        for cmd in (self._sim.torque, self._sim.brake):
            if cmd.timed_out and not cmd.reported:
                cmd.reported = True
                self._totals.timeouts += 1
                # Not throttled: one line per stream and timeout (a throttle is per call site,
                # so two streams timing out together would show only one).
                self.get_logger().warning(
                    f'{cmd.name}: no command for {self._opts.cmd_timeout:g} s of sim time, '
                    'holding 0 until the next one')

    # ------------------------------------------------------------------ publishing

    def _sample(self) -> messages.Sample:
        sim = self._sim
        ev = self._model.evaluate(sim.state, *sim.last_request)
        return messages.Sample(self.stamp_ns(sim.k), sim.state, sim.last_request, ev)

    def _subscribed(self) -> tuple[bool, ...]:
        """Whether each of ``_polled`` has a subscriber, as polled last (GRAPH_POLL_S).

        A message nobody subscribes to is not built: that costs more than the physics (a
        get_subscription_count is ~2 us, a build and publish 15 to 40 us), and polling the
        counts at each boundary would cost as much again at real_time_factor 0.
        """
        return self._graph.subscribed

    def _poll_graph(self) -> GraphPoll:
        """Query the graph: who subscribes to ``_polled``, who publishes the commands."""
        topics = () if self._lockstep is None else self._lockstep.topics
        return GraphPoll(tuple(p.get_subscription_count() > 0 for p in self._polled),
                         {t: self.count_publishers(t) for t in topics})

    def _on_graph_poll(self) -> None:
        """Timer (executor thread): replace the graph snapshot the pacing thread reads.

        Graph queries stay on the executor's thread, which also creates and destroys the
        node's entities: the pacing thread holds no node handle but for a publish.
        """
        self._graph = self._poll_graph()

    def _publish_boundaries(self, k: int, *, force: bool = False) -> None:
        live = self._subscribed()
        clock = self._pub_clock
        n_streams = len(self._state_streams)  # live[]: the state streams, markers, /clock
        if clock is not None and (force or k % self._n_clock == 0) and live[n_streams + 1]:
            self._send(clock, self._msgs.clock(self.stamp_ns(k)))
        publish_state = force or k % self._n_pub == 0
        publish_markers = self._opts.publish_markers and (force or k % self._n_markers == 0)
        if not (publish_state or publish_markers):
            return
        try:
            sample = self._sample()
        except (ArithmeticError, ValueError) as exc:
            self.get_logger().error(f'cannot evaluate the state at step {k}: {exc}',
                                    throttle_duration_sec=5.0)
            return
        msgs = self._msgs
        if publish_state:
            for i, (pub, build) in enumerate(self._state_streams):
                if live[i]:
                    self._send(pub, build(sample))
            self._track(sample)
        if publish_markers and live[n_streams]:
            self._send(self._pub_markers, msgs.markers(sample))

    def _send(self, publisher: Any, msg: Any) -> None:
        """Publish, counting (not raising) a middleware failure while the context is alive.

        Fast DDS can refuse a sample (``RCLError: cannot publish data``), e.g. when a reliable
        reader stalls or vanishes mid-write; one lost sample must not take the simulation down.
        """
        try:
            publisher.publish(msg)
        except RCLError as exc:
            if not self.context.ok():
                raise  # shutting down: let the caller's shutdown handling see it
            self._totals.publish_failures += 1
            self.get_logger().warning(
                f'{publisher.topic_name}: publish failed ({exc}); '
                f'{self._totals.publish_failures} failures so far, continuing',
                throttle_duration_sec=5.0)

    def _track(self, sample: messages.Sample) -> None:
        w = self._window
        ev = sample.evaluation
        margin = slip_margin(self._model.params.friction_coefficient, ev.fx, ev.fy)
        w.slip_margin = max(w.slip_margin, margin)
        w.min_fy = min(w.min_fy, ev.fy)
        phi = self._model.params.body_cog_angle + sample.state[0]
        if math.sin(phi) < 0.0:
            w.overturned = True
        self._totals.frame_peak = max(self._totals.frame_peak, abs(frame_angle(
            self._model.params.body_cog_angle, sample.state[0])))

    def _publish_diagnostics(self) -> None:
        now = self._now_ns()
        w = self._window
        if self._pause_start_ns is not None:
            w.paused_ns += now - max(self._pause_start_ns, w.wall_ns)
            self._pause_start_ns = now
        sim = self._sim
        self._send(self._pub_diag, messages.diagnostic_array(
            self.stamp_ns(sim.k), sim_diagnostics.statuses(
                self.get_fully_qualified_name(), now, w, self.pacer.take_stats(), self.pacer,
                sim, self._model, self._totals, paused=self._paused)))
        self._window = sim_diagnostics.Window(now, sim.k, rejected=sim.rejected)

    # ------------------------------------------------------------------ commands

    def _post(self, action: Any) -> None:
        """Hand ``action`` to the pacing thread, applied at the step of its arrival."""
        # Closed: shutting down, or the simulation failed (the executor raises that).
        with contextlib.suppress(InboxClosedError):
            self._inbox.post(action)

    def _command(self, values: dict[str, float], topic: str) -> None:
        """Latch ``values`` (pacing thread): ``'torque'`` and/or ``'brake'`` [N m].

        The message on ``topic`` is an answer for lockstep, valid or not.
        """
        if self._lockstep is not None:
            self._lockstep.answer(self.resolve_topic_name(topic))
        try:
            self._sim.commands(values)
        except CommandError as exc:
            self._log_rejection('+'.join(sorted(values)), str(exc))

    def _log_rejection(self, stream: str, text: str) -> None:
        # Throttled per stream (rclpy's throttle is per call site, shared by all).
        now = self._now_ns()
        if now - self._reject_logged.get(stream, -(10**18)) >= REJECT_LOG_PERIOD_NS:
            self._reject_logged[stream] = now
            self.get_logger().warning(
                f'rejected: {text} ({self._sim.rejected} rejected commands so far)')

    def _on_torque(self, msg: Float64) -> None:
        value = msg.data
        self._post(lambda: self._command({'torque': value}, 'cmd_torque'))

    def _on_brake(self, msg: Float64) -> None:
        value = msg.data
        self._post(lambda: self._command({'brake': value}, 'cmd_brake'))

    def _on_couples(self, msg: JointState) -> None:
        """``cmd_couples``: engine and/or brake couple in one message, latched together."""
        names, effort = list(msg.name), list(msg.effort)
        problem = None
        if len(names) != len(effort) or not names:
            problem = (f'name and effort must have the same length >= 1, got {len(names)} '
                       f'names and {len(effort)} efforts')
        elif len(set(names)) != len(names) or not set(names) <= set(COUPLE_NAMES):
            problem = f'names must be distinct, of engine and brake, got {names!r}'
        if problem is not None:
            def reject(text: str = f'cmd_couples: {problem}; keeping the commands') -> None:
                if self._lockstep is not None:
                    self._lockstep.answer(self.resolve_topic_name('cmd_couples'))
                self._sim.rejected += 1
                self._log_rejection('cmd_couples', text)

            self._post(reject)
            return
        values = {COUPLE_NAMES[n]: float(e) for n, e in zip(names, effort, strict=True)}
        self._post(lambda: self._command(values, 'cmd_couples'))

    # ------------------------------------------------------------------ services

    def _answer(self, action: Any, response: Any, what: str) -> Any:
        """Run ``action`` on the pacing thread and return its response (``what`` for errors)."""
        try:
            return self._inbox.call(action, ANSWER_TIMEOUT_S)
        except (InboxClosedError, TimeoutError) as exc:
            response.success = False
            response.message = f'{what} not done: {exc}'
            return response

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response
                  ) -> Trigger.Response:
        return self._answer(lambda: self._reset(response), response, 'reset')

    def _reset(self, response: Trigger.Response) -> Trigger.Response:
        try:
            state = first_state(self._model, self._opts)
        except ParameterError as exc:
            response.success = False
            response.message = (f'reset refused, the simulation goes on from t = '
                                f'{self._sim.time:.6f} s (step {self._sim.k}): {exc}')
            self.get_logger().error(response.message)
            return response
        self._sim.reset(state)
        self._totals.frame_peak = 0.0
        self._reported_failure = False
        self._schedule()
        lock = self._lockstep
        if lock is not None and lock.mode == 'locked' and not self._paused:
            # Controllers answer a state at a new stamp: one period with the commands cleared
            # (couples 0), then the world waits at its boundary for the answers to the new
            # state.
            self._take_period()
        response.success = True
        response.message = (f'reset to the initial state at t = {self._sim.time:.6f} s '
                            f'(step {self._sim.k}); commands cleared')
        self.get_logger().info(response.message)
        return response

    def _on_pause(self, request: SetBool.Request, response: SetBool.Response
                  ) -> SetBool.Response:
        pause = request.data
        return self._answer(lambda: self._pause(pause, response), response, 'pause')

    def _pause(self, pause: bool, response: SetBool.Response) -> SetBool.Response:
        if pause and not self._paused:
            self._paused = True
            self.pacer.pause()
            self._pause_start_ns = self._now_ns()
        elif not pause and self._paused:
            now = self._now_ns()
            if self._pause_start_ns is not None:
                self._window.paused_ns += now - max(self._pause_start_ns, self._window.wall_ns)
            self._paused = False
            self._pause_start_ns = None
            self.pacer.resume(self._sim.k)
        response.success = True
        response.message = (f'{"paused" if self._paused else "running"} at '
                            f't = {self._sim.time:.6f} s (step {self._sim.k})')
        return response

    # ------------------------------------------------------------------ parameters

    def _validate_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """On-set callback: accept the change only if every value and cross-rule holds."""
        values = dict(self._values)
        try:
            for p in parameters:
                if is_builtin(p.name):
                    continue  # rclpy's own (use_sim_time, ...): rclpy checks and applies them
                values[p.name] = SIM_PARAMETERS.validate(p.name, p.value)
            opts = _options({n: values[n] for n in SIM_NODE_OPTION_NAMES})
            vehicle = MonowheelParams.from_mapping({n: values[n] for n in PARAMETER_NAMES})
            first_state(MonowheelModel(vehicle, opts.variant), opts)
        except KeyError as exc:
            return SetParametersResult(successful=False, reason=f'{exc.args[0]}: unknown '
                                       'parameter')
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters: list[Parameter]) -> None:
        """Post-set callback: apply validated changes at the step of their arrival."""
        try:
            self._inbox.call(lambda: self._apply(parameters), ANSWER_TIMEOUT_S)
        except (InboxClosedError, TimeoutError) as exc:
            self.get_logger().error(f'parameter change not applied: {exc}')

    def _apply(self, parameters: list[Parameter]) -> None:
        ours = [p for p in parameters if not is_builtin(p.name)]
        values = dict(self._values)  # replaced whole: the on-set callback reads it
        for p in ours:
            values[p.name] = SIM_PARAMETERS.validate(p.name, p.value)
        self._values = values
        changed = {p.name for p in ours}
        if not changed:
            return
        old = self._opts
        self._opts = opts = _options({n: self._values[n] for n in SIM_NODE_OPTION_NAMES})
        if changed & set(PARAMETER_NAMES):
            vehicle = MonowheelParams.from_mapping({n: self._values[n] for n in PARAMETER_NAMES})
            old_radius = self._model.params.wheel_radius
            self._model = MonowheelModel(vehicle, opts.variant)
            self._sim.set_model(self._model)
            self._msgs.model = self._model
            if vehicle.wheel_radius != old_radius:
                self._sim.state = keep_wheel_centre(self._sim.state, old_radius,
                                                    vehicle.wheel_radius)
        self._sim.set_timeout(opts.cmd_timeout)
        self._frames = messages.Frames(opts.odom_frame_id, opts.base_frame_id,
                                       opts.contact_frame_id)
        self._msgs.set_frames(self._frames)
        self._set_streams()
        if (opts.real_time_factor, opts.publish_rate_hz) != (old.real_time_factor,
                                                              old.publish_rate_hz):
            self._schedule()
        self.get_logger().info(
            f'parameters changed at step {self._sim.k}: {", ".join(sorted(changed))}')

    @property
    def options(self) -> SimOptions:
        """The node parameters in force."""
        return self._opts

    def destroy_node(self) -> None:
        """Stop the pacing thread, then destroy the node."""
        self._stopping = True
        self._inbox.close('sim_node is shutting down')
        self._wake.set()
        thread = self._thread
        # ident is None until start(): a Ctrl-C can land between the thread's creation and it.
        if (thread is not None and thread.ident is not None
                and thread is not threading.current_thread()):
            # Bounded: a pacing thread that a shutting-down context holds up (rclpy's
            # context lock) must not hold the process forever; it is a daemon thread.
            thread.join(THREAD_JOIN_TIMEOUT_S)
        super().destroy_node()


@dataclasses.dataclass(frozen=True)
class GraphPoll:
    """One poll of the graph by the executor (sim_node's ``_on_graph_poll``)."""

    subscribed: tuple[bool, ...]  #: whether each polled publisher has a subscriber
    publishers: dict[str, int]  #: the command topics' publisher counts (lockstep only)


class SimOptions:
    """The world's and the vehicle's options of sim_node, read as one."""

    def __init__(self, world: WorldOptions, vehicle: VehicleOptions) -> None:
        self.world = world
        self.vehicle = vehicle

    def __getattr__(self, name: str) -> Any:
        owner = self.world if name in _WORLD_NAMES or name in ('dt', 'steps_per') else \
            self.vehicle
        return getattr(owner, name)


_WORLD_NAMES = frozenset(WorldOptions.names())


def _options(values: dict[str, Any]) -> SimOptions:
    checked = check_sim_node(values)
    return SimOptions(checked.world, checked.vehicle)


def first_state(model: MonowheelModel, opts: SimOptions) -> State:
    """Return the initial state of ``opts``, checked: the first step from it must be finite.

    Raises :class:`~monowheel_sim.model.ParameterError` naming the ``initial_*`` parameters
    when the first RK4 step from the state (couples 0) fails or leaves a non-finite state.
    """
    state = model.check_state(opts.initial_state)
    names = 'initial_theta1, initial_theta2, initial_theta1_dot, initial_theta2_dot'
    try:
        after = advance(model, state, 0.0, 0.0, opts.dt)
    except (ArithmeticError, ValueError) as exc:
        msg = f'{names} = {state!r}: the first step from this state fails ({exc})'
        raise ParameterError(msg) from None
    if not all(math.isfinite(v) for v in after):
        msg = f'{names} = {state!r}: the first step from this state is not finite'
        raise ParameterError(msg)
    return state


def keep_wheel_centre(state: State, old_radius: float, new_radius: float) -> State:
    """Re-map the wheel's angle and rate so that its centre keeps its position and speed.

    A run-time change of ``wheel_radius`` [m] would otherwise move the wheel centre
    ``x = R * theta2`` and change its speed ``R * theta2_dot`` in one step. The frame keeps
    its angle and rate; the energy changes, as with any change of the vehicle.
    """
    th1, th2, w1, w2 = state
    ratio = old_radius / new_radius
    return (th1, th2 * ratio, w1, w2 * ratio)


def main(args: list[str] | None = None) -> int:
    """Run the node until Ctrl-C or SIGTERM; return the exit status (2: invalid parameters)."""
    return spin_node(SimNode, 'sim_node', args)


if __name__ == '__main__':
    sys.exit(main())
