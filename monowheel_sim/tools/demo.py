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
r"""The closed-loop demo: sim_node + controller_node drive a scripted set-point profile.

``demo`` (or ``bash scripts/demo``) starts ``sim_node`` and ``controller_node`` as child
processes, drives the speed set-point profile on ``cmd_vel``, records every topic of the loop
into a rosbag2 bag (MCAP) with the ``record`` tool's recorder
(:class:`~monowheel_sim.tools.record.BagRecorder`), then reads the bag back
(:func:`~monowheel_sim.tools.plot.read_bag`) and writes a figure (``demo.png``,
:func:`~monowheel_sim.tools.plot.plot_run`), the bag's copy with ``/tf`` and the URDF for a 3D
view (``scene/``, :func:`~monowheel_sim.tools.scene.add_scene`) and a summary table (printed,
and ``summary.txt``) into a fresh run directory, whose path it prints. Headless; the sim runs
faster than real time. The summary says whether the tyre left rolling (how often and how long
it slid and flew, from the bag's ``tyre_contact``, else ``odom`` against ``joint_states``) and
what the controller counted and did about it.

The default profile pulls away, cruises at 4 and 8 m/s, runs towards top speed and then
asks for a hard stop (set-point 0) that, without the controller's supervisor, would loop the
rider (``--no-supervisor`` shows it).

Every ROS process runs with loopback-only DDS (:mod:`monowheel_sim.ros_environment`; an
inherited setting that would reach further is refused with one line) and the
``ROS_DOMAIN_ID`` of the environment (one derived from the process id if unset).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
import datetime
import json
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Any

import numpy as np
import numpy.typing as npt

from ..config.controller import ControllerOptions, render_controller_file
from ..config.run_files import load_run_vehicle
from ..model import MonowheelModel, MonowheelParams, ParameterError, top_speed
from ..model.dynamics import engine_speed
from ..model.measures import frame_angle
from .bagio import BagError
from .mcapbag import BagIOError
from .plot import RunData as DemoData
from .plot import plot_run, read_bag
from .record import BagRecorder
from .scene import SceneError, add_scene
from .schedule import parse_schedule, value_at

__all__ = ['DEFAULT_PROFILE', 'TOPICS', 'DemoData', 'main', 'parse_profile', 'read_bag']

ROOT = Path(__file__).resolve().parents[2]
#: Pull away, cruise at 4 and 8 m/s, flat out (to the rev limiter's 10.1 m/s for the default
#: vehicle), then a hard stop from near top speed.
DEFAULT_PROFILE = '0:0, 1:4, 10:8, 19:30, 34:0'
DEFAULT_DURATION = 52.0
#: Recorded topics and their types (markers, RViz only, are left out; /clock is the time base).
#: The recorder gives each topic its interface's type (``record.PACKAGE_TYPES``); the types
#: here document the bag.
TOPICS: dict[str, str] = {
    '/cmd_vel': 'geometry_msgs/msg/Twist',
    '/cmd_torque': 'std_msgs/msg/Float64',
    '/cmd_brake': 'std_msgs/msg/Float64',
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/powertrain_states': 'sensor_msgs/msg/JointState',
    '/odom': 'nav_msgs/msg/Odometry',
    '/wheel_pose': 'geometry_msgs/msg/PoseStamped',
    '/contact_wrench': 'geometry_msgs/msg/WrenchStamped',
    '/tyre_contact': 'sensor_msgs/msg/JointState',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
    '/clock': 'rosgraph_msgs/msg/Clock',
}
SETPOINT_RATE_HZ = 20.0
#: --lockstep: the sim's lockstep_timeout_s [s of wall time]: long, so that a loaded machine
#: never makes a run fall back to running free.
LOCKSTEP_TIMEOUT_S = 30.0
LOCKSTEP_SETTLE_S = 0.5
START_TIMEOUT_S = 60.0

Profile = list[tuple[float, float]]


def parse_profile(text: str) -> Profile:
    """Parse ``"T:V, ..."`` (from time T [s] on, set-point V [m/s]) into sorted pairs."""
    # Each tuple has one float per field named (mypy cannot tie the length to the names).
    return parse_schedule(text, ('TIME', 'SPEED'), 'profile item')  # type: ignore[return-value]


def setpoint_at(profile: Profile, t: float) -> float:
    """Set-point [m/s] of a piecewise-constant profile at time ``t`` [s] (0 before it)."""
    return value_at(profile, t, 1)


# ---------------------------------------------------------------------------- processes


def ros_environment() -> dict[str, str]:
    """Return the children's environment: loopback-only DDS, the (or a private) domain id.

    The loopback-only settings (:mod:`monowheel_sim.ros_environment`, docs/security.md) go
    into this process's environment as well, for its own rclpy. An inherited setting that would
    reach further ends the demo with one line and exit status 2, unless
    ``MONOWHEEL_ALLOW_NETWORK=1``.
    """
    from ..ros_environment import NetworkSettingError, apply_checked_environment

    try:
        apply_checked_environment('demo')
    except NetworkSettingError as exc:
        print(f'demo: error: {exc}', file=sys.stderr)
        raise SystemExit(2) from None
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 101 + 1))
    env['PYTHONUNBUFFERED'] = '1'
    env['PYTHONPATH'] = os.pathsep.join(filter(None, [str(ROOT), env.get('PYTHONPATH')]))
    return env


class Child:
    """A node in a child process, its output in ``<run>/logs/<name>.log``."""

    def __init__(self, name: str, cmd: list[str], env: dict[str, str], log_dir: Path) -> None:
        self.name = name
        self.log_path = log_dir / f'{name}.log'
        self._log = self.log_path.open('wb')
        self.proc = subprocess.Popen(cmd, env=env, stdout=self._log, stderr=subprocess.STDOUT)

    def alive(self) -> bool:
        """Return True while the process runs."""
        return self.proc.poll() is None

    def stop(self, timeout: float = 20.0) -> int:
        """SIGINT, then SIGKILL after ``timeout`` s; returns the exit status."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait(timeout)
        finally:
            self._log.close()


# ---------------------------------------------------------------------------- the run


@dataclass
class RunConfig:
    """What one demo run does (see ``demo --help``)."""

    vehicle_file: Path
    profile: Profile
    duration: float
    real_time_factor: float
    supervisor: bool
    run_dir: Path
    wall_timeout: float
    lockstep: bool = False


def _run_ros(cfg: RunConfig, params: MonowheelParams, env: dict[str, str]) -> dict[str, Any]:
    """Start the nodes, drive the profile, record the bag; return run facts."""
    # rclpy reads the discovery settings from the environment at init.
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = env['ROS_AUTOMATIC_DISCOVERY_RANGE']
    os.environ['ROS_DOMAIN_ID'] = env['ROS_DOMAIN_ID']
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Twist, TwistStamped
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_srvs.srv import SetBool, Trigger

    from ..nodes.interfaces import DIAGNOSTICS_TOPIC, QOS_STATE

    log_dir = cfg.run_dir / 'logs'
    log_dir.mkdir()
    controller_file = cfg.run_dir / 'controller.yaml'
    # Lockstep: the controller matches each state with the set-point stamped like it.
    options = ControllerOptions.from_mapping(
        {'supervisor_enabled': cfg.supervisor, 'use_stamped_cmd_vel': cfg.lockstep,
         'setpoint_sync': cfg.lockstep})
    controller_file.write_text(render_controller_file(params, options), encoding='utf-8')
    py = sys.executable
    sim = Child('sim_node', [py, '-m', 'monowheel_sim.nodes.sim_node', '--ros-args',
                             '--params-file', str(cfg.vehicle_file),
                             '-p', f'real_time_factor:={cfg.real_time_factor!r}',
                             '-p', 'publish_markers:=false',
                             *(('-p', 'lockstep:=true', '-p', 'start_paused:=true',
                                '-p', f'lockstep_timeout_s:={LOCKSTEP_TIMEOUT_S!r}')
                               if cfg.lockstep else ())], env, log_dir)
    ctl = Child('controller_node', [py, '-m', 'monowheel_sim.nodes.controller_node',
                                    '--ros-args', '--params-file', str(controller_file)],
                env, log_dir)
    children = [sim, ctl]
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(env['ROS_DOMAIN_ID']),
               signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('demo', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    facts: dict[str, Any] = {}
    state: dict[str, Any] = {'sim_time': None, 't0': None, 'next_setpoint': 0.0,
                             'end_ns': math.inf, 'control_diagnostics': -1}
    recorder: BagRecorder | None = None
    try:
        recorder = BagRecorder(node, cfg.run_dir / 'bag', topics=list(TOPICS), clock='sim',
                               log=lambda _text: None)
        recorder.enabled = False  # from the start of the profile on

        def spin(condition: Any, what: str, timeout: float) -> None:
            end = time.monotonic() + timeout
            while not condition():
                if recorder.failed is not None:
                    msg = f'recording failed: {recorder.failed}'
                    raise RuntimeError(msg)
                for child in children:
                    if not child.alive():
                        msg = (f'{child.name} exited with status {child.proc.returncode} '
                               f'while {what}; see {child.log_path}')
                        raise RuntimeError(msg)
                if time.monotonic() > end:
                    msg = f'timed out after {timeout:g} s {what}'
                    raise TimeoutError(msg)
                executor.spin_once(timeout_sec=0.02)
                recorder.take_pending()

        pub = node.create_publisher(TwistStamped if cfg.lockstep else Twist, 'cmd_vel', 10)

        def on_state(msg: JointState) -> None:
            # Lockstep: answer every state of the run with the set-point stamped like it.
            ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            if ns > state['end_ns']:
                return
            out = TwistStamped()
            out.header.stamp = msg.header.stamp
            out.twist.linear.x = setpoint_at(cfg.profile, (ns - (state['t0'] or 0)) * 1e-9)
            pub.publish(out)

        def on_diagnostics(msg: DiagnosticArray) -> None:
            # The controller's stamp is that of the newest state it has received.
            ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            if any(s.name.endswith('controller_node: control') for s in msg.status):
                state['control_diagnostics'] = ns

        if cfg.lockstep:
            node.create_subscription(JointState, 'joint_states', on_state, QOS_STATE)
            node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_diagnostics,
                                     QOS_STATE)

        def on_clock(msg: Clock) -> None:
            now = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
            state['sim_time'] = now
            t0 = state['t0']
            if t0 is None:
                return
            t = (now - t0) * 1e-9
            if not cfg.lockstep and t >= state['next_setpoint']:
                state['next_setpoint'] = t + 1.0 / SETPOINT_RATE_HZ
                twist = Twist()
                twist.linear.x = setpoint_at(cfg.profile, t)
                pub.publish(twist)

        clock_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        node.create_subscription(Clock, '/clock', on_clock, clock_qos)

        pause: Any = node.create_client(SetBool, 'sim_node/pause')
        reset: Any = node.create_client(Trigger, 'sim_node/reset')

        def call(client: Any, request: Any) -> Any:
            spin(client.service_is_ready, f'waiting for {client.srv_name}', START_TIMEOUT_S)
            future = client.call_async(request)
            spin(future.done, f'calling {client.srv_name}', START_TIMEOUT_S)
            return future.result()

        # Hold the sim until the controller is connected, then start from the initial state.
        if not cfg.lockstep:
            spin(lambda: state['sim_time'] is not None, 'waiting for /clock', START_TIMEOUT_S)
            call(pause, SetBool.Request(data=True))
        # (In lockstep the sim starts paused at step 0 and publishes nothing before it runs.)
        spin(lambda: (pub.get_subscription_count() > 0
                      and node.count_publishers('cmd_torque') > 0
                      and node.count_subscribers('joint_states') >= 2 + cfg.lockstep
                      and recorder.subscribed >= set(TOPICS)
                      and recorder.matched(list(TOPICS))),
             'waiting for controller_node', START_TIMEOUT_S)
        if cfg.lockstep:
            # The sim's writers match the recorder's readers a moment after the readers have
            # matched them; the sim polls its subscriber counts every 50 ms.
            settle = time.monotonic() + LOCKSTEP_SETTLE_S
            spin(lambda: time.monotonic() >= settle, 'letting discovery settle',
                 START_TIMEOUT_S)
            state['t0'] = 0
        else:
            call(reset, Trigger.Request())
            state['t0'] = state['sim_time']
        recorder.enabled = True
        wall_start = time.monotonic()
        call(pause, SetBool.Request(data=False))
        end_ns = state['t0'] + round(cfg.duration * 1e9)
        state['end_ns'] = end_ns
        if cfg.lockstep:
            # The set-point source answers no state after the end, so the loop stops there:
            # once the world is past it, the controller's totals are those of the run.
            spin(lambda: state['sim_time'] > end_ns, f'running {cfg.duration:g} s of sim time',
                 cfg.wall_timeout)
            facts['wall_time_s'] = time.monotonic() - wall_start
            # Stamped after the end: published after the controller's last update of the run.
            spin(lambda: state['control_diagnostics'] > end_ns,
                 "waiting for the controller's final diagnostics", START_TIMEOUT_S)
        spin(lambda: state['sim_time'] >= end_ns, f'running {cfg.duration:g} s of sim time',
             cfg.wall_timeout)
        facts.setdefault('wall_time_s', time.monotonic() - wall_start)
        facts['t0_ns'] = state['t0']
    finally:
        statuses = {child.name: child.stop() for child in reversed(children)}
        facts['exit_status'] = statuses
        if recorder is not None:
            try:
                recorder.close()
            except BagIOError as exc:
                facts['bag_error'] = str(exc)
            facts['messages'] = sum(recorder.counts.values())
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return facts


# ---------------------------------------------------------------------------- the bag


# ---------------------------------------------------------------------------- results


def summary_rows(data: DemoData, params: MonowheelParams, max_frame_angle: float
                 ) -> list[tuple[str, str]]:
    """Return the summary table: (quantity, value with unit) rows."""
    rel = data.state[:, 3] - data.state[:, 2]
    states: Any = data.state.T  # rows of the state, vectors over time (what engine_speed reads)
    engine_power = data.engine_torque * engine_speed(MonowheelModel(params).c, states)
    brake_power = data.brake_torque * np.abs(rel)
    dt = np.diff(data.t, prepend=data.t[0])
    psi = np.abs(frame_angle(params.body_cog_angle, data.state[:, 0]))
    ctl = next((v for k, v in data.diagnostics.items() if k.endswith(': control')), {})
    peak = float(np.max(psi))
    # NaN where the tyre did not roll (the margin of static friction is a rolling tyre's).
    rolling_margin = data.slip_margin[np.isfinite(data.slip_margin)]
    margin = (f'{np.max(rolling_margin):.3f} (|Fx|/(mu Fy) while rolling, slips at 1)'
              if rolling_margin.size else 'n/a (no contact_wrench while rolling)')
    return [
        ('sim time', f'{data.t[-1]:.1f} s'),
        # The steady top speed; the rev limiter bounds the engine speed relative to the frame,
        # so a swinging frame can carry the wheel beyond it for a moment.
        ('top speed', f'{np.max(data.speed):.2f} m/s (steady top speed '
                      f'{top_speed(params):.2f} m/s)'),
        ('distance', f'{data.x[-1] - data.x[0]:.1f} m'),
        ('final speed', f'{data.speed[-1]:.2f} m/s'),
        ('peak frame angle', f'{math.degrees(peak):.1f} deg (limit '
                             f'{math.degrees(max_frame_angle):.0f} deg)'
                             + (' OVERTURNED' if peak > 0.5 * math.pi else '')),
        ('peak slip margin', margin),
        *tyre_rows(data),
        ('energy used (engine)', f'{np.sum(np.clip(engine_power, 0, None) * dt) / 1e3:.1f} kJ'),
        ('energy braked (brake)', f'{np.sum(brake_power * dt) / 1e3:.1f} kJ'),
        ('state samples missing', missing_row(data)),
        ('supervisor interventions', f'{ctl.get("supervisor_interventions_total", "n/a")} of '
                                     f'{ctl.get("updates_total", "n/a")} updates'),
        ('actuator saturations', f'{ctl.get("saturations_total", "n/a")} updates'),
        ('controller traction', f'saw {ctl.get("skids_total", "n/a")} skids, '
                                f'{ctl.get("wheel_spins_total", "n/a")} wheel-spins, '
                                f'{ctl.get("flights_total", "n/a")} flights; reacted in '
                                f'{ctl.get("traction_interventions_total", "n/a")} updates'),
    ]


def contact_spells(t: npt.NDArray[np.float64], contact: npt.NDArray[np.str_], mode: str
                   ) -> tuple[int, float]:
    """Return how often the tyre entered ``mode`` and for how long in all [s].

    A sample's mode holds until the next sample (the switch lies between them; the last sample
    counts for nothing), so the time is the sum of the sample steps that start in the mode.
    """
    inside = contact == mode
    entered = int(inside[0]) + int(np.count_nonzero(inside[1:] & ~inside[:-1]))
    steps = np.diff(t)
    return entered, float(np.sum(steps[inside[:-1]]))


def tyre_rows(data: DemoData) -> list[tuple[str, str]]:
    """Return the summary's rows on the tyre: did it leave rolling, how far, how often.

    From the bag's ``tyre_contact`` (the sim's own contact mode), or without it from ``odom``
    against ``joint_states`` (:func:`~monowheel_sim.tools.plot.read_bag`); says which, and
    that nothing is known without either.
    """
    if data.contact is None or data.slip_speed is None or data.clearance is None:
        return [('tyre contact', 'not known (the bag has neither tyre_contact nor odom): '
                                 'the distance and speeds assume rolling')]
    source = ('tyre_contact' if any(k.rsplit('/', 1)[-1] == 'tyre_contact' for k in data.counts)
              else 'odom against joint_states')
    n = len(data.contact)
    slid, slid_s = contact_spells(data.t, data.contact, 'sliding')
    flew, flew_s = contact_spells(data.t, data.contact, 'flight')
    if not slid and not flew:
        text = f'rolled throughout ({n} samples, {source})'
    else:
        first = data.t[np.argmax(data.contact != 'rolling')]
        text = (f'left rolling at {first:.2f} s: sliding {slid} times, {slid_s:.2f} s; flight '
                f'{flew} times, {flew_s:.2f} s ({n} samples, {source})')
    return [
        ('tyre contact', text),
        ('peak slip speed', f'{np.max(np.abs(data.slip_speed)):.3f} m/s (|x\' - R theta2\'|)'),
        ('peak clearance', f'{1e3 * np.max(data.clearance):.1f} mm'),
    ]


def missing_row(data: DemoData) -> str:
    """Return the summary's count of state samples lost between the sim and the bag."""
    lost = {name: n for name, n in data.missing.items() if n}
    if not lost:
        checked = ', '.join(sorted(data.missing))
        return f'none ({checked} checked)' if checked else 'not checked (no stamped state topics)'
    return (', '.join(f'{name} {n}' for name, n in sorted(lost.items()))
            + ' (publish stamps the other state topics have; the figures hold the sample '
              'before)')


def format_table(rows: Sequence[tuple[str, str]]) -> str:
    """Two-column plain-text table."""
    width = max(len(k) for k, _ in rows)
    return '\n'.join(f'{k:<{width}}  {v}' for k, v in rows)


def _fresh_dir(base: Path) -> Path:
    stamp = datetime.datetime.now(datetime.UTC).strftime('%Y%m%dT%H%M%SZ')
    path = base / stamp
    n = 1
    while True:
        try:
            path.mkdir(parents=True)
            return path
        except FileExistsError:
            n += 1
            path = base / f'{stamp}-{n}'


def main(argv: list[str] | None = None) -> int:
    """Run the demo; returns 0, 1 (the run failed) or 2 (bad arguments or vehicle file)."""
    parser = argparse.ArgumentParser(
        description=__doc__.split('\n\n')[0].strip(),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--params', type=Path, default=ROOT / 'config' / 'monowheel.yaml',
                        help='vehicle parameter file (ROS 2 YAML, sim_node or /** section)')
    parser.add_argument('--profile', default=DEFAULT_PROFILE,
                        help='set-point profile "TIME:SPEED, ...": from TIME [s] on, '
                             'cmd_vel linear.x = SPEED [m/s]')
    parser.add_argument('--duration', type=float, default=DEFAULT_DURATION,
                        help='sim time to run [s]')
    parser.add_argument('--real-time-factor', type=float, default=3.0,
                        help='sim seconds per wall second (> 0)')
    parser.add_argument('--no-supervisor', action='store_true',
                        help='switch the rider-safety supervisor off (the hard stop then '
                             'loops the rider)')
    parser.add_argument('--out', type=Path, default=None,
                        help='run directory (new, or without a previous run\'s bag; default: '
                             'a fresh runs/<UTC time>/)')
    parser.add_argument('--lockstep', action='store_true',
                        help='run the loop in lockstep (sim_node lockstep, the controller\'s '
                             'synchronous set-points, a set-point answering every state): '
                             'two runs give the same bag and summary')
    parser.add_argument('--wall-timeout', type=float, default=300.0,
                        help='give up after this much wall time for the run [s]')
    args = parser.parse_args(argv)
    try:
        profile = parse_profile(args.profile)
        params = load_run_vehicle(args.params)
    except (ValueError, ParameterError) as exc:
        print(f'demo: {exc}', file=sys.stderr)
        return 2
    if not (math.isfinite(args.duration) and args.duration > 0.0):
        print(f'demo: --duration must be > 0 s, got {args.duration!r}', file=sys.stderr)
        return 2
    if not (math.isfinite(args.real_time_factor) and 0.0 < args.real_time_factor <= 1000.0):
        print(f'demo: --real-time-factor must be in (0, 1000], got {args.real_time_factor!r}',
              file=sys.stderr)
        return 2
    env = ros_environment()  # refuses before anything is created
    try:
        if args.out is None:
            run_dir = _fresh_dir(Path('runs'))
        else:
            run_dir = args.out
            if any((run_dir / name).exists()
                   for name in ('bag', 'logs', 'demo.png', 'scene')):
                print(f'demo: {run_dir} holds a previous run; give a new run directory',
                      file=sys.stderr)
                return 2
            run_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f'demo: cannot create the run directory: {exc.strerror or exc} '
              f'({exc.filename or args.out})', file=sys.stderr)
        return 2
    print(f'run directory: {run_dir}', flush=True)
    cfg = RunConfig(args.params, profile, args.duration, args.real_time_factor,
                    not args.no_supervisor, run_dir, args.wall_timeout, args.lockstep)
    print(f'running {cfg.duration:g} s of sim time at {cfg.real_time_factor:g}x real time '
          f'(ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}, supervisor '
          f'{"on" if cfg.supervisor else "OFF"}) ...', flush=True)
    start = time.monotonic()
    try:
        facts = _run_ros(cfg, params, env)
    except (RuntimeError, TimeoutError, BagIOError) as exc:
        print(f'demo: {exc}', file=sys.stderr)
        return 1
    if 'bag_error' in facts:
        print(f'demo: {facts["bag_error"]}', file=sys.stderr)
        return 1
    try:
        # The run: from the reset to the end of the profile (the recorder goes on while the
        # nodes stop).
        data = read_bag(run_dir / 'bag', params, facts['t0_ns'],
                        facts['t0_ns'] + round(cfg.duration * 1e9))
    except BagError as exc:
        print(f'demo: {exc}', file=sys.stderr)
        return 1
    options = ControllerOptions.from_mapping({'supervisor_enabled': cfg.supervisor})
    rows = summary_rows(data, params, options.max_frame_angle)
    rows.append(('wall time (loop)', f'{facts["wall_time_s"]:.1f} s, '
                                     f'{data.t[-1] / facts["wall_time_s"]:.2f}x real time'))
    rows.append(('bag', f'{run_dir / "bag"} ({facts["messages"]} messages, MCAP)'))
    figure = run_dir / 'demo.png'
    plot_run(data, figure, f'{args.params.stem}, closed loop, supervisor '
             f'{"on" if cfg.supervisor else "OFF"}: {args.profile}',
             max_frame_angle=options.max_frame_angle)
    rows.append(('figure', str(figure)))
    try:
        scene = add_scene(run_dir / 'bag', run_dir / 'scene', params, source=str(args.params))
    except SceneError as exc:
        print(f'demo: {exc}', file=sys.stderr)
        return 1
    without = f', {scene["without_odom"]} without odom' if scene['without_odom'] else ''
    rows.append(('scene (3D)', f'{run_dir / "scene"} (the bag, /tf and the URDF: '
                               f'{scene["/tf"]} transforms{without}; '
                               'foxglove/monowheel_layout.json)'))
    table = format_table(rows)
    (run_dir / 'summary.txt').write_text(table + '\n', encoding='utf-8')
    (run_dir / 'run.json').write_text(json.dumps(
        {'profile': args.profile, 'duration': cfg.duration, 'params': str(args.params),
         'real_time_factor': cfg.real_time_factor, 'supervisor': cfg.supervisor,
         'domain_id': env['ROS_DOMAIN_ID'], **facts, 'total_wall_s': time.monotonic() - start},
        indent=2) + '\n', encoding='utf-8')
    print(table)
    print(f'run directory: {run_dir}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
