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
* A world of vehicles: the node's own (its namespace, its parameters) and one per entry
  ``NAMESPACE=FILE`` of ``vehicles``, each a :class:`~monowheel_sim.nodes.sim_vehicle.Vehicle`
  on a node ``NAMESPACE/sim_node`` of its own in this process (its topics and parameters, read
  from FILE as that node would). Every vehicle takes the same steps; ``vehicles`` changed at
  run time adds (spawns) and removes (kills) them between two steps.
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

from collections.abc import Callable, Sequence
import contextlib
import dataclasses
from fractions import Fraction
import math
import sys
import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from std_srvs.srv import SetBool, Trigger

from ..config import SIM_NODE_OPTION_NAMES, VehicleOptions, WorldOptions, load_parameter_file
from ..config.world import fleet
from ..model import ParameterError
from ..world.inbox import Arrival, Inbox, InboxClosedError
from ..world.lockstep import Lockstep
from ..world.pacing import Pacer
from . import messages, sim_diagnostics
from .interfaces import DIAGNOSTICS_TOPIC, QOS_CLOCK, QOS_STATE
from .parameters import SIM_PARAMETERS, VEHICLE_PARAMETERS, is_builtin
from .runner import spin_node
from .sim_vehicle import (
    COMMAND_TOPICS,
    SimOptions,
    Vehicle,
    checked_vehicle,
    first_state,
    keep_wheel_centre,
    sim_options,
    vehicle_options,
)

__all__ = ['COMMAND_TOPICS', 'MAX_CATCH_UP_S', 'SimNode', 'SimOptions', 'first_state',
           'keep_wheel_centre', 'main']

#: Most sim time one wake-up may integrate to catch up with the wall clock [s].
MAX_CATCH_UP_S = 0.1
#: Wall time between two polls of the graph (the publishers' subscription counts, and in
#: lockstep the command topics' publisher counts) [s]: topics without a subscriber are not
#: built; a subscriber gets its first message at most this long after rclpy has discovered
#: it. The executor polls (a timer); the pacing thread only reads the last poll.
GRAPH_POLL_S = 0.05
DIAGNOSTICS_PERIOD_NS = 1_000_000_000
#: How long a service or parameter change waits for the pacing thread's answer [s].
ANSWER_TIMEOUT_S = 10.0
#: While lockstep waits, the publisher counts are polled this often at least [s].
LOCKSTEP_POLL_S = 0.05
#: How long destroy_node waits for the pacing thread [s].
THREAD_JOIN_TIMEOUT_S = 5.0
_WORLD_NAMES = frozenset(WorldOptions.names())


def _refused(exc: KeyError | ParameterError) -> SetParametersResult:
    """Return the answer of an on-set callback to a refused change: its reason."""
    reason = f'{exc.args[0]}: unknown parameter' if isinstance(exc, KeyError) else str(exc)
    return SetParametersResult(successful=False, reason=reason)


@dataclasses.dataclass(frozen=True)
class GraphPoll:
    """One poll of the graph by the executor (sim_node's ``_on_graph_poll``)."""

    clock: bool  #: whether /clock has a subscriber
    #: per vehicle (by its node's full name): whether each of its polled publishers has one
    subscribed: dict[str, tuple[bool, ...]]
    publishers: dict[str, int]  #: the command topics' publisher counts (lockstep only)


@dataclasses.dataclass(frozen=True)
class FleetVehicle:
    """A vehicle of ``vehicles``: its namespace, file, node and :class:`Vehicle`."""

    namespace: str
    path: str
    node: Node
    vehicle: Vehicle


class SimNode(Node):
    """The world: time, /clock, pause, reset and stepping, for its vehicles (module docstring).

    The node's own vehicle is ``vehicles[0]`` (its topics in the node's namespace).
    """

    def __init__(self, node_name: str = 'sim_node', *, parameter_files: Sequence[str] = (),
                 overrides: Sequence[str] = (), **kwargs: Any) -> None:
        """Declare and validate the parameters, then start the simulation at step 0.

        ``parameter_files`` are the ``--params-file`` s given (each must give the node
        something), ``overrides`` the ``-p`` rules (each must take effect). Raises
        :class:`~monowheel_sim.model.ParameterError` for an invalid parameter (of the node or
        of a vehicle file of ``vehicles``), a parameter file that gives the node nothing or an
        override that a file shadows.
        """
        # Set first: rclpy may call destroy_node() on a node whose __init__ raised.
        self._wake = threading.Event()  # interrupts the pacing thread's sleep
        self._scheduled_wake = True  # the last wake-up was the schedule's (not an arrival's)
        self._inbox = Inbox(self._wake.set, self._now_ns)
        self._pacer: Pacer | None = None
        self._stopping = False
        self._thread: threading.Thread | None = None
        self._thread_error: BaseException | None = None
        self._fleet: tuple[FleetVehicle, ...] = ()
        super().__init__(node_name, automatically_declare_parameters_from_overrides=True,
                         **kwargs)
        values = SIM_PARAMETERS.declare_all(self, parameter_files, overrides)
        self._values = values
        self._opts = opts = sim_options({n: values[n] for n in SIM_NODE_OPTION_NAMES})
        self._k = 0  # the world's step: every vehicle's (but one that failed in it)
        step_ns = Fraction(1_000_000_000) / Fraction(opts.physics_rate_hz)
        self._step_ns_num, self._step_ns_den = step_ns.numerator, step_ns.denominator
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)  # CLOCK_MONOTONIC
        for ns, path in fleet(opts.vehicles):  # a bad vehicle file: one line, nothing made
            self._vehicle_file(ns, path)
        self._own = Vehicle(self, self, values, opts, 0)
        #: Every vehicle, the node's own first; replaced whole (the executor reads it).
        self._vehicles: tuple[Vehicle, ...] = (self._own,)
        self._pub_clock = (self.create_publisher(ClockMsg, '/clock', QOS_CLOCK)
                           if opts.publish_clock else None)
        self._pub_diag = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, QOS_STATE)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.create_service(SetBool, '~/pause', self._on_pause)
        self.create_service(Trigger, '~/step', self._on_step)

        self.add_pre_set_parameters_callback(SIM_PARAMETERS.as_double)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        self._paused = False
        now = self._now_ns()
        self._diagnostics_due_ns = now + DIAGNOSTICS_PERIOD_NS
        self._pause_start_ns: int | None = None
        self._thread_failed = self.create_guard_condition(self._raise_thread_error)
        self._lockstep = (Lockstep(self._own.command_topics,
                                   round(opts.lockstep_timeout_s * 1e9), self._now_ns)
                          if opts.lockstep else None)
        self._lockstep_last_ns: int | None = None  # wall time the last locked period began
        self._halt = False  # set at a boundary where the lockstep world waits: _run stops
        # The fleet at start-up: a bad vehicle file ends the start with one line.
        self._fleet = tuple(self._spawn(ns, path) for ns, path in fleet(opts.vehicles))
        self._set_vehicles(self._fleet)
        # The graph as the executor last polled it (GraphPoll), replaced whole: the pacing
        # thread makes no graph query of its own (its only middleware calls are publishes).
        self._graph = self._poll_graph()
        self.create_timer(GRAPH_POLL_S, self._on_graph_poll, clock=self._steady)
        if self._lockstep is None:
            self._publish_boundaries(self._k, force=True)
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
        for f in self._fleet:
            self._log_spawn(f)

    # ------------------------------------------------------------------ the fleet

    def _vehicle_file(self, ns: str, path: str
                      ) -> tuple[dict[str, Any], SimOptions, list[str]]:
        """Read and check the vehicle file ``path`` as ``ns/sim_node`` reads it.

        Returns the vehicle's parameter values (without the world's options), its options,
        and a warning for each world option the file sets otherwise than this world (a copy
        of the default file has them all; the world's values hold). Raises
        :class:`ParameterError` naming the file: unreadable, nothing for the node, an unknown
        or invalid parameter, or (in lockstep) a publish rate other than the world's own
        vehicle's.
        """
        own_ns = self.get_namespace()
        if ns == own_ns:
            msg = f'vehicles: {ns}={path}: {ns} is the namespace of this node\'s own vehicle'
            raise ParameterError(msg)
        raw = load_parameter_file(path, f'{ns}/sim_node')
        world = self._opts.world
        values: dict[str, Any] = {}
        notes: list[str] = []
        for name, value in raw.items():
            if name in _WORLD_NAMES:
                try:
                    given = WorldOptions.declaration(name).check(value)
                except ParameterError as exc:
                    raise ParameterError(f'{path}: {exc}') from None
                ours = getattr(world, name)
                if given != ours:
                    notes.append(f'{path}: {name} = {value!r} is a world option: the world\'s '
                                 f'{ours!r} holds for {ns}/sim_node')
                continue
            if name not in VEHICLE_PARAMETERS.known_names:
                msg = f'{path}: {name}: unknown parameter for {ns}/sim_node'
                raise ParameterError(msg)
            try:
                values[name] = VEHICLE_PARAMETERS.validate(name, value)
            except ParameterError as exc:
                raise ParameterError(f'{path}: {exc}') from None
        for name in VEHICLE_PARAMETERS.specs:
            values.setdefault(name, VEHICLE_PARAMETERS.default(name))
        try:
            opts = vehicle_options({n: values[n] for n in VehicleOptions.names()}, world)
            checked_vehicle(values, opts)
        except ParameterError as exc:
            raise ParameterError(f'{path}: {exc}') from None
        self._check_lockstep_rate(opts, f'{path}: ')
        return values, opts, notes

    def _check_lockstep_rate(self, opts: SimOptions, where: str) -> None:
        own = self._opts
        if own.lockstep and opts.publish_rate_hz != own.publish_rate_hz:
            msg = (f'{where}publish_rate_hz = {opts.publish_rate_hz!r}: in lockstep every '
                   f'vehicle publishes at the world\'s period ({own.publish_rate_hz!r} Hz, '
                   'the own vehicle\'s rate)')
            raise ParameterError(msg)

    def _spawn(self, ns: str, path: str) -> FleetVehicle:
        """Create the node and the vehicle of entry ``ns=path`` (executor thread, or start)."""
        values, opts, notes = self._vehicle_file(ns, path)
        for note in notes:
            self.get_logger().warning(note)
        node = Node('sim_node', namespace=ns, context=self.context, use_global_arguments=False,
                    automatically_declare_parameters_from_overrides=True,
                    parameter_overrides=[Parameter(n, value=v) for n, v in values.items()])
        try:
            VEHICLE_PARAMETERS.declare_all(node)
            vehicle = Vehicle(node, self, values, opts, self._k)
        except BaseException:
            node.destroy_node()
            raise
        node.add_pre_set_parameters_callback(VEHICLE_PARAMETERS.as_double)
        node.add_on_set_parameters_callback(
            lambda ps: self._validate_vehicle_parameters(vehicle, ps))
        node.add_post_set_parameters_callback(
            lambda ps: self._apply_vehicle_parameters(vehicle, ps))
        executor = self.executor
        if executor is not None:
            executor.add_node(node)
        return FleetVehicle(ns, path, node, vehicle)

    def _log_spawn(self, f: FleetVehicle) -> None:
        k = f.vehicle.joined
        self.get_logger().info(
            f'vehicle {f.vehicle.name} from {f.path} joins the world at step {k} '
            f'(t = {k * self._opts.dt:.6f} s)')

    def _set_vehicles(self, fleet_now: tuple[FleetVehicle, ...]) -> None:
        """Make ``fleet_now`` the world's vehicles besides its own (pacing thread, or start).

        A vehicle new to the world starts at the world's step.
        """
        now = self._now_ns()
        for f in fleet_now:
            if f not in self._fleet:
                f.vehicle.sim.k = f.vehicle.joined = self._k
                f.vehicle.new_window(now)
        self._fleet = fleet_now
        self._vehicles = (self._own, *(f.vehicle for f in fleet_now))
        if self._lockstep is not None:
            self._lockstep.set_topics([t for v in self._vehicles for t in v.command_topics])
        self._set_streams()

    def _on_graph_poll(self) -> None:
        """Timer (executor thread): replace the graph snapshot the pacing thread reads.

        Graph queries stay on the executor's thread, which also creates and destroys the
        nodes' entities: the pacing thread holds no node handle but for a publish. A vehicle
        node created before the node was added to an executor is added here.
        """
        executor = self.executor
        if executor is not None:
            for f in self._fleet:
                if f.node.executor is None:
                    executor.add_node(f.node)
        self._graph = self._poll_graph()

    def _poll_graph(self) -> GraphPoll:
        """Query the graph: who subscribes to the vehicles' topics, who publishes commands."""
        lock = self._lockstep
        return GraphPoll(
            self._pub_clock is not None and self._pub_clock.get_subscription_count() > 0,
            {v.name: tuple(p.get_subscription_count() > 0 for p in v.polled)
             for v in self._vehicles},
            {} if lock is None else {t: self.count_publishers(t) for t in lock.topics})

    # ------------------------------------------------------------------ time loop

    @staticmethod
    def _now_ns() -> int:
        """Steady wall time [ns]: CLOCK_MONOTONIC, the clock of rclpy's STEADY_TIME."""
        return time.monotonic_ns()

    def now_ns(self) -> int:
        """Steady wall time [ns] (the vehicles' clock for their rate limits)."""
        return time.monotonic_ns()

    def stamp_ns(self, k: int) -> int:
        """Sim time of step ``k`` in integer nanoseconds."""
        return k * self._step_ns_num // self._step_ns_den

    def post(self, action: Callable[[], None]) -> None:
        """Hand ``action`` to the pacing thread, applied at the step of its arrival."""
        self._inbox.post(action)

    def answer(self, topic: str) -> None:
        """Count a message on command topic ``topic`` for lockstep (pacing thread)."""
        if self._lockstep is not None:
            self._lockstep.answer(topic)

    def _set_streams(self) -> None:
        """Take the world's boundaries: every vehicle's, and /clock's."""
        opts = self._opts
        self._n_clock = opts.steps_per(opts.clock_rate_hz)
        self._n_pub = self._own.n_pub  # the lockstep period
        periods = {p for v in self._vehicles for p in v.periods}
        if opts.publish_clock:
            periods.add(self._n_clock)
        self._periods = tuple(sorted(periods))
        # The schedule wakes at every vehicle's publish boundaries.
        boundary = math.gcd(*(v.n_pub for v in self._vehicles))
        rates = {'physics_rate_hz': opts.physics_rate_hz, 'boundary_steps': boundary,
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
        self.pacer.restart(self._k)

    def _failed(self) -> Vehicle | None:
        return next((v for v in self._vehicles if v.sim.failure is not None), None)

    def _running(self) -> bool:
        return not self._paused and self._failed() is None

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
            self._take(self.pacer.steps_due(self._k, arrival.wall_ns))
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
        self._take(pacer.steps_due(self._k))
        return pacer.sleep_s(self._k)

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
            own = self._graph.subscribed.get(self._own.name, ())
            if lock.registered(publishers) and own[:1] == (True,):  # joint_states
                self._publish_boundaries(self._k, force=True)
                lock.wait(publishers)
                self.get_logger().info(
                    f'lockstep: a controller is there, the world waits for its answers from '
                    f'step {self._k} on')
                return 0.0
            return LOCKSTEP_POLL_S
        verdict = lock.check(publishers)
        if verdict.timed_out:
            self.get_logger().warning(
                f'lockstep: no answer from every controller within '
                f'{lock.timeout_ns * 1e-9:g} s at step {self._k} '
                f'({lock.missing(publishers)}): running free until every controller answers a '
                f'period again ({lock.timeouts} timeouts so far)')
            self._halt = False
            self.pacer.restart(self._k)  # free from now, owing nothing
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
        self._run(self._n_pub - self._k % self._n_pub)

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
                f'lockstep: every controller answered again; locked from step {self._k}')

    def _on_step(self, request: Trigger.Request, response: Trigger.Response
                 ) -> Trigger.Response:
        # A step may come sooner after a subscriber than the next poll: poll now (this is the
        # executor's thread), so that the period's state reaches every subscriber matched.
        self._graph = self._poll_graph()
        return self._answer(lambda: self._step(response), response, 'step')

    def _step(self, response: Trigger.Response) -> Trigger.Response:
        """``~/step``: take one lockstep period now, whatever the answers."""
        lock = self._lockstep
        problem = None
        failed = self._failed()
        if lock is None:
            problem = 'not in lockstep (lockstep is false): the world runs on its own'
        elif lock.mode == 'free':
            problem = 'lockstep runs free after a timeout: the world runs on its own'
        elif self._paused:
            problem = 'paused'
        elif failed is not None:
            problem = f'frozen until ~/reset: {failed.sim.failure}'
        if problem is not None:
            response.success = False
            response.message = f'step refused at step {self._k}: {problem}'
            return response
        assert lock is not None
        if lock.mode == 'start':
            lock.mode = 'locked'  # its boundary waits from the step on
        self._take_period()
        response.success = True
        response.message = (f'stepped to t = {self._k * self._opts.dt:.6f} s '
                            f'(step {self._k})')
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
        """Take ``n`` steps, stopping at each boundary where something may be published.

        Every vehicle takes the same steps. One that fails freezes the world (the others
        have taken the chunk) until ~/reset.
        """
        end = self._k + n
        periods = self._periods
        vehicles = self._vehicles
        while self._k < end:
            k = self._k
            chunk = end - k
            for period in periods:
                chunk = min(chunk, period - k % period)
            failed = False
            for v in vehicles:
                if v.sim.run(chunk) < chunk:
                    v.report_failure()
                    failed = True
            self._k = k + chunk
            if failed:
                return
            self._publish_boundaries(self._k)
            if self._lockstep is not None and self._k % self._n_pub == 0:
                self._lockstep_boundary()
                if self._halt:
                    break
        for v in vehicles:
            v.check_timeouts()

    # ------------------------------------------------------------------ publishing

    def _publish_boundaries(self, k: int, *, force: bool = False) -> None:
        graph = self._graph
        clock = self._pub_clock
        if clock is not None and (force or k % self._n_clock == 0) and graph.clock:
            self._own.send(clock, self._own.msgs.clock(self.stamp_ns(k)))
        for v in self._vehicles:
            # A vehicle the last poll did not see yet (just spawned) has no subscriber yet.
            live = graph.subscribed.get(v.name, v.unpolled)
            v.publish(k, live, force=force)

    def _publish_diagnostics(self) -> None:
        now = self._now_ns()
        if self._pause_start_ns is not None:
            self._own.window.paused_ns += now - max(self._pause_start_ns,
                                                    self._own.window.wall_ns)
            self._pause_start_ns = now
        own = self._own
        failures = sum(v.totals.publish_failures for v in self._vehicles)
        totals = dataclasses.replace(own.totals, publish_failures=failures)
        statuses = sim_diagnostics.statuses(
            own.name, now, own.window, self.pacer.take_stats(), self.pacer, own.sim,
            own.model, totals, paused=self._paused)
        own.new_window(now)
        for v in self._vehicles[1:]:
            statuses += v.statuses(now)
        own.send(self._pub_diag, messages.diagnostic_array(self.stamp_ns(self._k), statuses))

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
        """``~/reset``: every vehicle back to its initial state, or none of them."""
        for v in self._vehicles:
            try:
                first_state(v.model, v.opts)
            except ParameterError as exc:
                who = '' if v is self._own else f' ({v.name})'
                response.success = False
                response.message = (f'reset refused, the simulation goes on from t = '
                                    f'{self._k * self._opts.dt:.6f} s (step {self._k})'
                                    f'{who}: {exc}')
                self.get_logger().error(response.message)
                return response
        for v in self._vehicles:
            v.reset(self._k)
        self._schedule()
        lock = self._lockstep
        if lock is not None and lock.mode == 'locked' and not self._paused:
            # Controllers answer a state at a new stamp: one period with the commands cleared
            # (couples 0), then the world waits at its boundary for the answers to the new
            # state.
            self._take_period()
        response.success = True
        every = f' (every vehicle of {len(self._vehicles)})' if len(self._vehicles) > 1 else ''
        response.message = (f'reset to the initial state{every} at t = '
                            f'{self._k * self._opts.dt:.6f} s (step {self._k}); commands '
                            'cleared')
        self.get_logger().info(response.message)
        return response

    def _on_pause(self, request: SetBool.Request, response: SetBool.Response
                  ) -> SetBool.Response:
        pause = request.data
        return self._answer(lambda: self._pause(pause, response), response, 'pause')

    def _pause(self, pause: bool, response: SetBool.Response) -> SetBool.Response:
        window = self._own.window
        if pause and not self._paused:
            self._paused = True
            self.pacer.pause()
            self._pause_start_ns = self._now_ns()
        elif not pause and self._paused:
            now = self._now_ns()
            if self._pause_start_ns is not None:
                window.paused_ns += now - max(self._pause_start_ns, window.wall_ns)
            self._paused = False
            self._pause_start_ns = None
            self.pacer.resume(self._k)
        response.success = True
        response.message = (f'{"paused" if self._paused else "running"} at '
                            f't = {self._k * self._opts.dt:.6f} s (step {self._k})')
        return response

    # ------------------------------------------------------------------ parameters

    def _validate_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """On-set callback: accept the change only if every value and cross-rule holds.

        A change of ``vehicles`` reads and checks each vehicle file it adds.
        """
        values = dict(self._values)
        try:
            for p in parameters:
                if is_builtin(p.name):
                    continue  # rclpy's own (use_sim_time, ...): rclpy checks and applies them
                values[p.name] = SIM_PARAMETERS.validate(p.name, p.value)
            opts = sim_options({n: values[n] for n in SIM_NODE_OPTION_NAMES})
            checked_vehicle(values, opts)
            for f in self._fleet:
                # The world's options, and its own vehicle's rate in lockstep, bind them all.
                check = vehicle_options(dataclasses.asdict(f.vehicle.opts.vehicle), opts.world)
                self._check_lockstep_rate(check, f'{f.vehicle.name}: ')
            known = {f.namespace: f.path for f in self._fleet}
            for ns, path in fleet(opts.vehicles):
                if known.get(ns) != path:
                    self._vehicle_file(ns, path)
        except (KeyError, ParameterError) as exc:
            return _refused(exc)
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters: list[Parameter]) -> None:
        """Post-set callback: apply validated changes at the step of their arrival.

        A change of ``vehicles``: the nodes of the vehicles it adds are made here (the
        executor's thread), the world takes them (and drops those it removes) between two
        steps, then the removed vehicles' nodes are destroyed here.
        """
        ours = {p.name: SIM_PARAMETERS.validate(p.name, p.value) for p in parameters
                if not is_builtin(p.name)}
        added: list[FleetVehicle] = []
        keep = self._fleet
        if 'vehicles' in ours:
            wanted = fleet(ours['vehicles'])
            known = {(f.namespace, f.path): f for f in self._fleet}
            try:
                for ns, path in wanted:
                    if (ns, path) not in known:
                        added.append(self._spawn(ns, path))
            except ParameterError as exc:  # the file changed since the check
                for f in added:
                    self._destroy(f.node)
                self.get_logger().error(f'vehicles not changed: {exc}')
                return
            new = {(f.namespace, f.path): f for f in added}
            keep = tuple(known.get(e) or new[e] for e in wanted)
        removed = [f for f in self._fleet if f not in keep]
        try:
            self._inbox.call(lambda: self._apply(ours, keep), ANSWER_TIMEOUT_S)
        except (InboxClosedError, TimeoutError) as exc:
            self.get_logger().error(f'parameter change not applied: {exc}')
            return
        for f in removed:
            self.get_logger().info(f'vehicle {f.vehicle.name} leaves the world at step '
                                   f'{self._k}')
            self._destroy(f.node)
        for f in added:
            self._log_spawn(f)

    def _apply(self, ours: dict[str, Any], fleet_now: tuple[FleetVehicle, ...]) -> None:
        values = {**self._values, **ours}  # replaced whole: the on-set callback reads it
        self._values = values
        changed = set(ours)
        if not changed:
            return
        old = self._opts
        self._opts = opts = sim_options({n: values[n] for n in SIM_NODE_OPTION_NAMES})
        self._own.change(values, opts, changed)
        for f in self._fleet:
            f.vehicle.world_changed(opts.world)
        if self._lockstep is not None:  # the wait under way, too, ends at the new timeout
            self._lockstep.timeout_ns = round(opts.lockstep_timeout_s * 1e9)
        if fleet_now != self._fleet:
            self._set_vehicles(fleet_now)
        else:
            self._set_streams()
        if (opts.real_time_factor, opts.publish_rate_hz) != (old.real_time_factor,
                                                              old.publish_rate_hz):
            self._schedule()
        self.get_logger().info(
            f'parameters changed at step {self._k}: {", ".join(sorted(changed))}')

    def _validate_vehicle_parameters(self, vehicle: Vehicle, parameters: list[Parameter]
                                     ) -> SetParametersResult:
        """On-set callback of a fleet vehicle's node: its parameters, checked as one."""
        values = dict(vehicle.values)
        try:
            for p in parameters:
                if is_builtin(p.name):
                    continue
                values[p.name] = VEHICLE_PARAMETERS.validate(p.name, p.value)
            opts = vehicle_options({n: values[n] for n in VehicleOptions.names()},
                                   self._opts.world)
            checked_vehicle(values, opts)
            self._check_lockstep_rate(opts, '')
        except (KeyError, ParameterError) as exc:
            return _refused(exc)
        return SetParametersResult(successful=True)

    def _apply_vehicle_parameters(self, vehicle: Vehicle, parameters: list[Parameter]) -> None:
        """Post-set callback of a fleet vehicle's node: applied between two steps."""
        ours = {p.name: VEHICLE_PARAMETERS.validate(p.name, p.value) for p in parameters
                if not is_builtin(p.name)}
        if not ours:
            return

        def apply() -> None:
            values = {**vehicle.values, **ours}
            opts = vehicle_options({n: values[n] for n in VehicleOptions.names()},
                                   self._opts.world)
            vehicle.change(values, opts, set(ours))
            self._set_streams()
            vehicle.node.get_logger().info(
                f'parameters changed at step {self._k}: {", ".join(sorted(ours))}')

        try:
            self._inbox.call(apply, ANSWER_TIMEOUT_S)
        except (InboxClosedError, TimeoutError) as exc:
            vehicle.node.get_logger().error(f'parameter change not applied: {exc}')

    @property
    def options(self) -> SimOptions:
        """The node parameters in force (the world's and its own vehicle's)."""
        return self._opts

    def destroy_node(self) -> None:
        """Stop the pacing thread, then destroy the vehicles' nodes and this node."""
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
        for f in self._fleet:
            with contextlib.suppress(Exception):  # a node of a context already shut down
                self._destroy(f.node)
        super().destroy_node()

    def _destroy(self, node: Node) -> None:
        """Take a vehicle's node out of the executor, then destroy it."""
        executor = node.executor
        if executor is not None:
            executor.remove_node(node)
        node.destroy_node()


def main(args: list[str] | None = None) -> int:
    """Run the node until Ctrl-C or SIGTERM; return the exit status (2: invalid parameters)."""
    return spin_node(SimNode, 'sim_node', args)


if __name__ == '__main__':
    sys.exit(main())
