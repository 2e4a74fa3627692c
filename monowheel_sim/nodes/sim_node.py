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
  :class:`~monowheel_sim.nodes.stepper.Stepper`); sim time is ``k * dt`` for the integer step
  counter ``k``, published on ``/clock`` and used for every stamp.
* A pacing thread of its own advances the simulation; the executor's thread only serves the
  subscriptions, services, parameters and the diagnostics timer. (An rclpy timer wake-up costs
  about 0.7 ms of CPU in the executor, a thread's sleep on the monotonic clock about 20 us:
  at 100 wake-ups per second that is most of the node's cost at real time.) One lock, the
  :class:`_Gate`, guards the simulation; the pacing thread hands it to waiting callbacks between
  publish periods, so they are served promptly even at real_time_factor 0.
* ``real_time_factor`` > 0: the pacing thread sleeps until the wall time at which the next
  publish boundary is due (the period scaled by the factor), then advances the simulation to the
  wall-clock target in whole steps, catching up after a late wake-up (at most
  :data:`MAX_CATCH_UP_S` of sim time at once; beyond that the lag is dropped and counted as an
  overrun). A command is latched at the step the target has reached when it arrives, so
  wall-clock jitter never changes the physics.
  ``real_time_factor`` = 0: publish periods run back to back, and callbacks that wait for the
  lock get it between two periods.
* With the same commands taking effect at the same steps the trajectory is bit-identical to
  :func:`monowheel_sim.model.simulate` at any real-time factor. ``/diagnostics`` (absolute,
  statuses named ``<node's full name>: <task>``) reports the step at which the latest command
  of each stream took effect.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
import math
import sys
import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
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
from . import messages
from .interfaces import (
    DIAGNOSTICS_TOPIC,
    HARDWARE_ID,
    QOS_CLOCK,
    QOS_COMMAND,
    QOS_STATE,
    QOS_TF,
    status_name,
)
from .parameters import SIM_PARAMETERS, is_builtin
from .runner import spin_node
from .stepper import CommandError, Stepper

__all__ = ['MAX_CATCH_UP_S', 'SimNode', 'main']

#: Most sim time one wake-up may integrate to catch up with the wall clock [s].
MAX_CATCH_UP_S = 0.1
#: The pacing thread wakes this long after a publish boundary is due, so that rounding of the
#: due time never leaves the boundary one step short [ns].
WAKE_MARGIN_NS = 1_000
#: Wall time between two polls of the publishers' subscription counts [ns]: topics without a
#: subscriber are not built; a subscriber gets its first message at most this long after
#: rclpy has discovered it.
SUBSCRIBERS_POLL_NS = 50_000_000
DIAGNOSTICS_PERIOD_S = 1.0
REJECT_LOG_PERIOD_NS = 1_000_000_000  # at most one rejected-command warning per stream per s
_OK, _WARN, _ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
RCLError = _rclpy.RCLError  # the middleware's error type (public in neither distribution)


class _Window:
    """Statistics gathered between two diagnostics messages."""

    def __init__(self, now_ns: int, k: int) -> None:
        self.wall_ns = now_ns
        self.k = k
        self.cpu = time.process_time()
        self.ticks = 0
        self.period_sum = 0.0
        self.period_sq = 0.0
        self.period_max_dev = 0.0
        self.overruns = 0
        self.rejected = 0
        self.slip_margin = 0.0
        self.min_fy = math.inf
        self.overturned = False
        self.paused_ns = 0


class _Gate:
    """The lock around the simulation, which the pacing thread hands over to waiting callbacks.

    Callbacks take it with ``with gate:``, the pacing thread with ``with gate.lock:``. A plain
    lock would starve the executor at real_time_factor 0: the pacing thread would release and
    retake it before a woken waiter got the GIL. :meth:`give_way`, called by the pacing thread
    between publish periods while not holding the lock, waits until every callback that asked
    for the lock has got it.
    """

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self._turn = threading.Condition(threading.Lock())
        self._waiting = 0

    def __enter__(self) -> None:
        with self._turn:
            self._waiting += 1
        self.lock.acquire()
        with self._turn:
            self._waiting -= 1
            self._turn.notify_all()

    def __exit__(self, *exc_info: object) -> None:
        self.lock.release()

    def give_way(self) -> None:
        """Return once no callback is waiting for the lock (pacing thread, lock not held)."""
        if self._waiting:  # unlocked read: a callback arriving now is served after one period
            with self._turn:
                while self._waiting:
                    self._turn.wait()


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
        self._gate = _Gate()
        self._wake = threading.Event()  # interrupts the pacing thread's sleep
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
        self._subscribed_now = (False,) * len(self._polled)
        self._subscribers_due = 0
        self.create_subscription(Float64, 'cmd_torque', self._on_torque, QOS_COMMAND)
        self.create_subscription(Float64, 'cmd_brake', self._on_brake, QOS_COMMAND)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.create_service(SetBool, '~/pause', self._on_pause)

        self.add_pre_set_parameters_callback(SIM_PARAMETERS.as_double)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        # Run-time statistics (diagnostics) and pacing state.
        self._paused = False
        self._reported_failure = False
        #: Largest |frame angle from hanging| [rad] at the publish steps since start or ~/reset.
        self._frame_peak = 0.0
        self._catch_ups = 0
        self._overruns = 0
        self._publish_failures = 0
        self._timeouts = 0
        self._reject_logged: dict[str, int] = {}
        self._last_tick_ns: int | None = None
        now = self._now_ns()
        self._window = _Window(now, 0)
        self._pause_start_ns: int | None = None
        self._diag_timer = self.create_timer(DIAGNOSTICS_PERIOD_S, self._on_diagnostics,
                                             clock=self._steady)
        self._thread_failed = self.create_guard_condition(self._raise_thread_error)
        self._publish_boundaries(self._sim.k, force=True)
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
        self._max_steps = max(self._n_pub, math.ceil(MAX_CATCH_UP_S * opts.physics_rate_hz))
        # Step counts between the boundaries at which something may be published.
        self._periods = tuple(n for n, on in ((self._n_pub, True),
                                              (self._n_clock, opts.publish_clock),
                                              (self._n_markers, opts.publish_markers)) if on)

    def _schedule(self) -> None:
        """(Re)start pacing from now: after start-up, a reset, a resume or a rate change."""
        self._anchor_ns = self._now_ns()
        self._anchor_k = self._sim.k
        self._last_tick_ns = None
        rtf = self._opts.real_time_factor
        if rtf > 0.0:
            self._tick_period_s = self._n_pub * self._opts.dt / rtf
            self._wall_ns_per_step = 1e9 / (rtf * self._opts.physics_rate_hz)
        else:
            self._tick_period_s = self._wall_ns_per_step = 0.0
        self._wake.set()

    def _running(self) -> bool:
        return not self._paused and self._sim.failure is None

    def _target_k(self, now_ns: int) -> int:
        elapsed = (now_ns - self._anchor_ns) * 1e-9
        return self._anchor_k + math.floor(
            elapsed * self._opts.real_time_factor * self._opts.physics_rate_hz + 1e-9)

    def _pace(self) -> None:
        """Advance the simulation until :meth:`destroy_node` (the pacing thread's loop)."""
        gate, wake = self._gate, self._wake
        try:
            while True:
                with gate.lock:
                    wake.clear()  # under the lock, so a _schedule() after this is not lost
                    if self._stopping:
                        return
                    delay = self._advance()
                if delay is None:
                    wake.wait()
                elif delay > 0.0:
                    wake.wait(delay)
                gate.give_way()
        except Exception as exc:  # handed to the executor's thread, which raises it
            if self._stopping or not self.context.ok():
                return  # shutting down: publishing on a context that is gone fails
            self._thread_error = exc
            self._thread_failed.trigger()

    def _raise_thread_error(self) -> None:
        if self._thread_error is not None:
            raise self._thread_error

    def _advance(self) -> float | None:
        """One turn of the pacing thread (lock held): step, then return the sleep [s].

        ``None``: paused or frozen, sleep until :meth:`_schedule` wakes the thread.
        """
        if not self._running():
            return None
        n_pub = self._n_pub
        if self._opts.real_time_factor <= 0.0:
            self._run(n_pub - self._sim.k % n_pub)
            return 0.0
        now = self._now_ns()
        if self._last_tick_ns is not None:
            w = self._window
            period = (now - self._last_tick_ns) * 1e-9
            w.ticks += 1
            w.period_sum += period
            w.period_sq += period * period
            w.period_max_dev = max(w.period_max_dev, abs(period - self._tick_period_s))
        self._last_tick_ns = now
        self._catch_up(now)
        k_next = (self._sim.k // n_pub + 1) * n_pub
        due = self._anchor_ns + math.ceil((k_next - self._anchor_k) * self._wall_ns_per_step)
        return (due + WAKE_MARGIN_NS - self._now_ns()) * 1e-9

    def _catch_up(self, now: int | None = None) -> None:
        """Advance to the wall-clock target in whole steps (real_time_factor > 0 only)."""
        if not self._running() or self._opts.real_time_factor <= 0.0:
            return
        now = self._now_ns() if now is None else now
        n = self._target_k(now) - self._sim.k
        if n <= 0:
            return
        if n > 2 * self._n_pub:
            self._catch_ups += 1
        if n > self._max_steps:
            self._overruns += 1
            self._window.overruns += 1
            self.get_logger().warning(
                f'cannot keep up: {n} steps due, integrating {self._max_steps} and dropping '
                f'{(n - self._max_steps) * self._opts.dt:.3f} s of sim time '
                f'({self._overruns} overruns so far)', throttle_duration_sec=5.0)
            n = self._max_steps
            self._anchor_ns = now
            self._anchor_k = self._sim.k + n
        self._run(n)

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
                self._timeouts += 1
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
        """Whether each of ``_polled`` has a subscriber (polled every SUBSCRIBERS_POLL_NS).

        A message nobody subscribes to is not built: that costs more than the physics (a
        get_subscription_count is ~2 us, a build and publish 15 to 40 us), and polling the
        counts at each boundary would cost as much again at real_time_factor 0.
        """
        now = time.monotonic_ns()
        if now >= self._subscribers_due:
            self._subscribers_due = now + SUBSCRIBERS_POLL_NS
            self._subscribed_now = tuple(p.get_subscription_count() > 0 for p in self._polled)
        return self._subscribed_now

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
            self._publish_failures += 1
            self.get_logger().warning(
                f'{publisher.topic_name}: publish failed ({exc}); '
                f'{self._publish_failures} failures so far, continuing',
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
        self._frame_peak = max(self._frame_peak, abs(frame_angle(
            self._model.params.body_cog_angle, sample.state[0])))

    def _on_diagnostics(self) -> None:
        with self._gate:
            self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        now = self._now_ns()
        w = self._window
        sim, opts = self._sim, self._opts
        wall = (now - w.wall_ns) * 1e-9
        if self._pause_start_ns is not None:
            w.paused_ns += now - max(self._pause_start_ns, w.wall_ns)
        running_wall = max(wall - w.paused_ns * 1e-9, 1e-9)
        steps = sim.k - w.k
        sim_s = steps * opts.dt
        cpu = time.process_time() - w.cpu
        level = _WARN if w.overruns else _OK
        state = ('frozen' if sim.failure else 'paused' if self._paused else 'running')
        mean = w.period_sum / w.ticks if w.ticks else 0.0
        std = math.sqrt(max(w.period_sq / w.ticks - mean * mean, 0.0)) if w.ticks else 0.0
        timing = messages.diagnostic_status(
            status_name(self.get_fully_qualified_name(), 'timing'), level,
            f'{state}; {w.overruns} overruns in the last {wall:.1f} s' if w.overruns
            else state, HARDWARE_ID, {
                'sim_time': sim.time,
                'step': sim.k,
                'state': state,
                'physics_rate_hz_target': opts.physics_rate_hz,
                'physics_rate_hz_achieved': steps / running_wall,
                'real_time_factor_target': opts.real_time_factor,
                'real_time_factor_achieved': sim_s / running_wall,
                'tick_period_mean_s': mean,
                'tick_period_std_s': std,
                'tick_period_max_deviation_s': w.period_max_dev,
                'catch_up_ticks_total': self._catch_ups,
                'overruns_total': self._overruns,
                'publish_failures_total': self._publish_failures,
                'cpu_s_per_sim_s': cpu / sim_s if sim_s > 0 else 0.0,
            })
        rejected = sim.rejected - w.rejected
        applied = self._model.evaluate(sim.state, *sim.last_request)
        timed_out = [c.name for c in (sim.torque, sim.brake) if c.timed_out]
        cmd_msg = []
        if rejected:
            cmd_msg.append(f'{rejected} commands rejected')
        if timed_out:
            cmd_msg.append(f'{", ".join(timed_out)} timed out')
        commands = messages.diagnostic_status(
            status_name(self.get_fully_qualified_name(), 'commands'), _WARN if cmd_msg else _OK,
            '; '.join(cmd_msg) or 'ok', HARDWARE_ID, {
                'cmd_torque': sim.torque.value,
                'cmd_torque_step': -1 if sim.torque.received_step is None
                else sim.torque.received_step,
                'cmd_brake': sim.brake.value,
                'cmd_brake_step': -1 if sim.brake.received_step is None
                else sim.brake.received_step,
                'applied_engine_torque': applied.engine_torque,
                'applied_brake_torque': applied.brake_torque,
                'engine_speed': applied.engine_speed,
                'engine_limit': applied.engine_limit,
                'rejected_total': sim.rejected,
                'timeouts_total': self._timeouts,
            })
        vehicle = self._vehicle_status(w)
        self._send(self._pub_diag, messages.diagnostic_array(
            self.stamp_ns(sim.k), [timing, commands, vehicle]))
        self._window = _Window(now, sim.k)
        self._window.rejected = sim.rejected
        if self._pause_start_ns is not None:
            self._pause_start_ns = now

    def _vehicle_status(self, w: _Window) -> DiagnosticStatus:
        sim = self._sim
        theta1 = sim.state[0]
        phi = self._model.params.body_cog_angle + theta1
        overturned = w.overturned or math.sin(phi) < 0.0
        problems = []
        level = _OK
        if sim.failure is not None:
            level = _ERROR
            problems.append(f'numerical failure, frozen until ~/reset: {sim.failure}')
        if w.min_fy <= 0.0:
            level = _ERROR
            problems.append('wheel off the ground (Fy <= 0): the model does not hold')
        if w.slip_margin >= 1.0:
            level = max(level, _WARN)
            problems.append('|Fx| >= mu*Fy: the tyre would slip (no-slip assumption fails)')
        if overturned:
            level = max(level, _WARN)
            problems.append('frame past horizontal (overturn)')
        return messages.diagnostic_status(
            status_name(self.get_fully_qualified_name(), 'vehicle'), level,
            '; '.join(problems) or 'ok', HARDWARE_ID, {
                'slip_margin_max': w.slip_margin,
                'normal_force_min_n': w.min_fy if w.min_fy < math.inf else 'n/a',
                'frame_angle_rad': theta1,
                'frame_angle_peak_rad': self._frame_peak,
                'overturned': overturned,
                'numerical_failure': sim.failure or '',
            })

    # ------------------------------------------------------------------ commands

    def _command(self, which: str, value: float) -> None:
        self._catch_up()  # the command takes effect at the step wall time has reached
        try:
            self._sim.command(which, value)
        except CommandError as exc:
            # Throttled per stream (rclpy's throttle is per call site, shared by both).
            now = self._now_ns()
            if now - self._reject_logged.get(which, -(10**18)) >= REJECT_LOG_PERIOD_NS:
                self._reject_logged[which] = now
                self.get_logger().warning(
                    f'rejected: {exc} ({self._sim.rejected} rejected commands so far)')
            return

    def _on_torque(self, msg: Float64) -> None:
        with self._gate:
            self._command('torque', msg.data)

    def _on_brake(self, msg: Float64) -> None:
        with self._gate:
            self._command('brake', msg.data)

    # ------------------------------------------------------------------ services

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response
                  ) -> Trigger.Response:
        with self._gate:
            return self._reset(response)

    def _reset(self, response: Trigger.Response) -> Trigger.Response:
        self._catch_up()
        try:
            state = first_state(self._model, self._opts)
        except ParameterError as exc:
            response.success = False
            response.message = (f'reset refused, the simulation goes on from t = '
                                f'{self._sim.time:.6f} s (step {self._sim.k}): {exc}')
            self.get_logger().error(response.message)
            return response
        self._sim.reset(state)
        self._frame_peak = 0.0
        self._reported_failure = False
        self._schedule()
        response.success = True
        response.message = (f'reset to the initial state at t = {self._sim.time:.6f} s '
                            f'(step {self._sim.k}); commands cleared')
        self.get_logger().info(response.message)
        return response

    def _on_pause(self, request: SetBool.Request, response: SetBool.Response
                  ) -> SetBool.Response:
        with self._gate:
            return self._pause(request.data, response)

    def _pause(self, pause: bool, response: SetBool.Response) -> SetBool.Response:
        if pause and not self._paused:
            self._catch_up()
            self._paused = True
            self._pause_start_ns = self._now_ns()
        elif not pause and self._paused:
            now = self._now_ns()
            if self._pause_start_ns is not None:
                self._window.paused_ns += now - max(self._pause_start_ns, self._window.wall_ns)
            self._paused = False
            self._pause_start_ns = None
            self._schedule()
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
        """Post-set callback: apply validated changes at the next step boundary."""
        with self._gate:
            self._apply(parameters)

    def _apply(self, parameters: list[Parameter]) -> None:
        self._catch_up()
        ours = [p for p in parameters if not is_builtin(p.name)]
        for p in ours:
            self._values[p.name] = SIM_PARAMETERS.validate(p.name, p.value)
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
        with self._gate:
            self._stopping = True
            self._wake.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join()
        super().destroy_node()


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
