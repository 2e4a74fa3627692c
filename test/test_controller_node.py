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
"""controller_node in closed loop with sim_node: both as their own processes, checked from here.

One sim and one controller share the namespace ``/cl``, in lockstep: the sim takes each
publish period only once the controller has answered its state (at most at real-time factor
2), so the loop's response does not depend on the machine's load (a starved controller is
waited for, never outpaced). Each test sets the initial state it needs through the sim's
``initial_*`` parameters and ``~/reset`` (the controller sees the state jump and restarts,
which is itself under test). Nothing here asserts on wall-clock timing. (The controller
outpaced by a free-running sim is test_supervisor_rtf.py's.)
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
import math
from pathlib import Path
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Twist
import pytest
from rclpy.parameter import Parameter
from ros_helpers import (
    TIMEOUT,
    NodeProcess,
    Probe,
    diagnostics_status,
    diagnostics_values,
    domain_id_for,
    stamp_ns,
)
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from monowheel_sim.config import render_parameter_file
from monowheel_sim.model import MonowheelParams, cruise

DOMAIN = domain_id_for(__name__)
NS = '/cl'
PARAMS = MonowheelParams()
R = PARAMS.wheel_radius
LIMIT = math.radians(45.0)
CONTROLLER = 'monowheel_sim.nodes.controller_node'


@pytest.fixture(scope='module')
def log_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp('logs')


@pytest.fixture(scope='module')
def loop(tmp_path_factory: pytest.TempPathFactory, log_dir: Path) -> Iterator[Probe]:
    params_file = tmp_path_factory.mktemp('config') / 'monowheel.yaml'
    params_file.write_text(render_parameter_file(), encoding='utf-8')
    probe = Probe(DOMAIN)
    # Lockstep with a long timeout: a controller starved of CPU for a moment on a loaded
    # machine is waited for (the world never falls back to running free here). The sim's
    # command timeout is its default: the controller answers every period.
    sim = NodeProcess(DOMAIN, params_file, namespace=NS, log_dir=log_dir,
                      params={'real_time_factor': 2.0, 'publish_markers': False,
                              'lockstep': True, 'lockstep_timeout_s': 60.0})
    ctl = NodeProcess(DOMAIN, namespace=NS, log_dir=log_dir, module=CONTROLLER)
    try:
        for topic, msg_type in ((f'{NS}/joint_states', JointState),
                                (f'{NS}/cmd_torque', Float64)):
            probe.subscribe(topic, msg_type)
        probe.subscribe_diagnostics(NS)
        probe.publish(f'{NS}/cmd_vel', Twist())
        probe.wait_for_subscriber(f'{NS}/cmd_vel')
        probe.wait_for(f'{NS}/cmd_torque')
        yield probe
    finally:
        ctl_status = ctl.stop()
        sim_status = sim.stop()
        probe.close()
    assert ctl_status == 0, ctl.stderr
    assert sim_status == 0, sim.stderr
    assert 'Traceback' not in ctl.stderr


def sim_time(msg: JointState) -> float:
    return stamp_ns(msg) * 1e-9


def samples(probe: Probe) -> list[tuple[float, float, float]]:
    """(sim time, frame angle theta1, speed) of every joint_states sample so far."""
    return [(sim_time(m), m.position[0], R * m.velocity[1])
            for m in probe.messages(f'{NS}/joint_states')]


def drive(probe: Probe, setpoint: float | None, duration: float,
          until: Callable[[list[tuple[float, float, float]]], bool] | None = None,
          timeout: float = 120.0) -> list[tuple[float, float, float]]:
    """Publish ``setpoint`` (None: nothing) at 20 Hz wall for ``duration`` s of sim time.

    Returns the samples from the start; stops early once ``until(samples)`` holds.
    """
    start = samples(probe)[-1][0]
    end_wall = time.monotonic() + timeout
    while True:
        if setpoint is not None:
            twist = Twist()
            twist.linear.x = setpoint
            probe.publish(f'{NS}/cmd_vel', twist)
        time.sleep(0.05)
        got = [s for s in samples(probe) if s[0] >= start]
        if got and (got[-1][0] - start >= duration or (until is not None and until(got))):
            return got
        if time.monotonic() > end_wall:
            msg = f'timed out driving at {setpoint} m/s'
            raise TimeoutError(msg)


def restart_at(probe: Probe, speed: float, setpoint: float) -> None:
    """Reset the sim to a steady cruise at ``speed`` [m/s] while asking for ``setpoint``."""
    c = cruise(PARAMS, speed)
    probe.set_parameters(f'{NS}/sim_node', [
        Parameter('initial_theta1', Parameter.Type.DOUBLE, c.theta1 if speed else 0.0),
        Parameter('initial_theta2_dot', Parameter.Type.DOUBLE, speed / R)])
    twist = Twist()
    twist.linear.x = setpoint
    probe.publish(f'{NS}/cmd_vel', twist)
    probe.call(Trigger, f'{NS}/sim_node/reset', Trigger.Request())
    probe.clear(f'{NS}/joint_states')
    probe.wait_for(f'{NS}/joint_states')


def controller_diagnostics(probe: Probe) -> dict[str, str]:
    msg = probe.wait_for(f'{NS}/diagnostics', lambda m: any(
        s.name.endswith(': control') for s in m.status))
    latest = [m for m in probe.messages(f'{NS}/diagnostics')
              if any(s.name.endswith(': control') for s in m.status)]
    status = diagnostics_status(latest[-1] if latest else msg, ': control')
    assert status.name == f'{NS}/controller_node: control'  # absolute /diagnostics: named by FQN
    return diagnostics_values(latest[-1] if latest else msg, ': control')


def settled(setpoint: float, after: float, window: float = 1.5
            ) -> Callable[[list[tuple[float, float, float]]], bool]:
    """``until`` for :func:`drive`: the last ``window`` s of speeds sit at ``setpoint``.

    At least ``after`` s of sim time from the start, every speed of the window within 0.1 m/s
    of the set-point and their mean within 0.03 m/s.
    """
    def check(got: list[tuple[float, float, float]]) -> bool:
        t_end = got[-1][0]
        if t_end - got[0][0] < after:
            return False
        late = [v for t, _, v in got if t > t_end - window]
        return (all(abs(v - setpoint) < 0.1 for v in late)
                and abs(sum(late) / len(late) - setpoint) < 0.03)

    return check


def test_speed_steps_are_reached_without_steady_error(loop: Probe) -> None:
    restart_at(loop, 0.0, 6.0)
    done = settled(6.0, 8.0)
    got = drive(loop, 6.0, 60.0, until=done)  # settled after about 8 s
    assert done(got), got[-20:]
    done = settled(9.0, 4.0, window=1.0)
    got = drive(loop, 9.0, 60.0, until=done)
    assert done(got), got[-20:]
    assert max(abs(th) for _, th, _ in got) < LIMIT


def test_full_brake_from_speed_stays_within_max_frame_angle(loop: Probe) -> None:
    resets_before = int(controller_diagnostics(loop)['resets_total'])
    restart_at(loop, 22.0, 0.0)
    # Up to 40 s of sim time: the stop takes about 11 s.
    got = drive(loop, 0.0, 40.0, until=lambda g: g[-1][0] - g[0][0] > 6 and
                abs(g[-1][2]) < 0.05)
    peak = max(abs(th) for _, th, _ in got)
    assert got[0][2] > 21.0  # it did start at speed
    assert peak <= LIMIT, math.degrees(peak)
    assert peak > math.radians(20)  # it did brake hard
    assert abs(got[-1][2]) < 0.1
    time.sleep(1.5)  # one diagnostics period (wall)
    diag = controller_diagnostics(loop)
    assert int(diag['resets_total']) > resets_before  # the state jump restarted it
    assert int(diag['supervisor_interventions_total']) > 0


def test_full_brake_without_supervisor_overturns_the_frame(loop: Probe) -> None:
    # The same manoeuvre with the supervisor off loops the rider: the test above can fail.
    node = f'{NS}/controller_node'
    result = loop.set_parameters(node, [Parameter('supervisor_enabled', value=False)])
    assert result[0].successful
    try:
        restart_at(loop, 22.0, 0.0)
        got = drive(loop, 0.0, 10.0, until=lambda g: abs(g[-1][1]) > 0.5 * math.pi)
        assert max(abs(th) for _, th, _ in got) > 0.5 * math.pi  # past horizontal
        sim_diag = loop.wait_for(f'{NS}/diagnostics', lambda m: any(
            s.name.endswith(': vehicle') and diagnostics_values(m, ': vehicle')['overturned']
            == 'true' for s in m.status))
        assert sim_diag is not None
    finally:
        loop.set_parameters(node, [Parameter('supervisor_enabled', value=True)])
        restart_at(loop, 0.0, 0.0)


def test_a_1_hz_setpoint_does_not_time_out(loop: Probe) -> None:
    # `ros2 topic pub` publishes at 1 Hz of wall time: 2 s of sim time apart at factor 2. The
    # default set-point timeout counts both clocks and is 3 s, so a steady set-point holds.
    # (The old default, 1 s of sim time, timed out after every message here.)
    restart_at(loop, 0.0, 4.0)
    before = int(controller_diagnostics(loop)['setpoint_timeouts_total'])
    start = samples(loop)[-1][0]
    end = time.monotonic() + 120.0
    while True:
        twist = Twist()
        twist.linear.x = 4.0
        loop.publish(f'{NS}/cmd_vel', twist)
        time.sleep(1.0)
        got = [s for s in samples(loop) if s[0] >= start]
        if got[-1][0] - start >= 14.0:
            break
        assert time.monotonic() < end, 'timed out'
    time.sleep(1.5)  # one diagnostics period (wall)
    assert int(controller_diagnostics(loop)['setpoint_timeouts_total']) == before
    assert abs(got[-1][2] - 4.0) < 0.2  # it kept the set-point


def test_setpoint_timeout_stops_the_vehicle(loop: Probe) -> None:
    node = f'{NS}/controller_node'
    # A shorter timeout, set at run time: the watchdog takes it.
    result = loop.set_parameters(node, [Parameter('cmd_timeout', value=1.0)])
    assert result[0].successful, result[0].reason
    try:
        restart_at(loop, 0.0, 5.0)
        got = drive(loop, 5.0, 30.0, until=lambda g: g[-1][2] > 4.5)
        assert got[-1][2] > 4.0
        before = int(controller_diagnostics(loop)['setpoint_timeouts_total'])
        # No more cmd_vel.
        got = drive(loop, None, 40.0, until=lambda g: g[-1][0] - g[0][0] > 3 and
                    abs(g[-1][2]) < 0.05)
        assert abs(got[-1][2]) < 0.05
        assert max(abs(th) for _, th, _ in got) < LIMIT
        time.sleep(1.5)
        assert int(controller_diagnostics(loop)['setpoint_timeouts_total']) > before
    finally:
        loop.set_parameters(node, [Parameter('cmd_timeout', value=3.0)])
        restart_at(loop, 0.0, 0.0)


def test_invalid_parameter_stops_startup(log_dir: Path) -> None:
    node = NodeProcess(DOMAIN, namespace='/bad', log_dir=log_dir, module=CONTROLLER,
                       params={'speed_kp': -1.0})
    assert node.wait(TIMEOUT) == 2
    assert 'invalid parameter: speed_kp: must be in [0, 1000] 1/s, got -1.0' in node.stderr


def test_controller_follows_the_sims_vehicle(loop: Probe) -> None:
    # The controller reads the vehicle of sim_node in its namespace and follows a run-time
    # change: the wheel radius it uses becomes the sim's, and the change is not taken for a
    # sim reset (with the sim re-mapping the wheel angle or not).
    node = f'{NS}/sim_node'
    msg = loop.wait_for(f'{NS}/diagnostics', lambda m: any(
        s.name.endswith(': control') and diagnostics_values(m, ': control')['vehicle']
        == f'{NS}/sim_node (confirmed)' for s in m.status))
    assert diagnostics_values(msg, ': control')['vehicle_differs_from_own'] == ''
    restart_at(loop, 8.0, 8.0)
    drive(loop, 8.0, 3.0)
    before = controller_diagnostics(loop)
    try:
        result = loop.set_parameters(node, [Parameter('wheel_radius', value=0.8)])
        assert result[0].successful, result[0].reason
        got = drive(loop, 8.0, 6.0)
        assert max(abs(th) for _, th, _ in got) < LIMIT
        time.sleep(1.5)
        diag = controller_diagnostics(loop)
        assert float(diag['wheel_radius']) == 0.8
        assert diag['vehicle'] == f'{NS}/sim_node (confirmed)'
        assert diag['vehicle_differs_from_own'] == 'wheel_radius'
        assert int(diag['vehicle_updates_total']) == int(before['vehicle_updates_total']) + 1
        assert diag['resets_total'] == before['resets_total']
    finally:
        loop.set_parameters(node, [Parameter('wheel_radius', value=PARAMS.wheel_radius)])
        restart_at(loop, 0.0, 0.0)


def test_controller_says_when_the_vehicle_differs_or_cannot_be_confirmed(log_dir: Path,
                                                                           loop: Probe) -> None:
    # Two more controllers: one with a different own vehicle that follows /cl/sim_node from
    # another namespace, and one whose vehicle source does not exist. (Parameter files, not
    # -p: a string given with -p is quoted, which the override check reads literally.)
    follower_file = log_dir / 'follower.yaml'
    follower_file.write_text(f'/**:\n  ros__parameters:\n    vehicle_source: {NS}/sim_node\n'
                             '    body_mass: 100.0\n', encoding='utf-8')
    lost_file = log_dir / 'lost.yaml'
    lost_file.write_text('/**:\n  ros__parameters:\n    vehicle_source: nowhere\n',
                         encoding='utf-8')
    follower = NodeProcess(DOMAIN, follower_file, namespace='/other', log_dir=log_dir,
                           module=CONTROLLER)
    lost = NodeProcess(DOMAIN, lost_file, namespace='/lost', log_dir=log_dir, module=CONTROLLER)
    try:
        for ns in ('/other', '/lost'):
            loop.subscribe_diagnostics(ns)

        def status(ns: str, text: str) -> Any:
            return loop.wait_for(f'{ns}/diagnostics', lambda m: any(
                s.name.endswith(': control') and text in diagnostics_values(
                    m, ': control')['vehicle'] for s in m.status))

        msg = status('/other', '(confirmed)')
        values = diagnostics_values(msg, ': control')
        assert values['vehicle'] == f'{NS}/sim_node (confirmed)'
        assert values['vehicle_differs_from_own'] == 'body_mass'
        msg = status('/lost', 'not confirmed')
        values = diagnostics_values(msg, ': control')
        assert values['vehicle'].startswith('own parameters: /lost/nowhere not confirmed')
        warn = diagnostics_status(msg, ': control')
        assert warn.level == DiagnosticStatus.WARN
        assert 'vehicle of /lost/nowhere not confirmed: using own parameters' in warn.message
    finally:
        assert follower.stop() == 0, follower.stderr
        assert lost.stop() == 0, lost.stderr
    assert 'Traceback' not in follower.stderr + lost.stderr


def test_cdr_odometry_reads_the_centre_of_serialized_odometry() -> None:
    # Against rclpy's own serialisation, for frame names of every length modulo 8 (the CDR
    # alignment of what follows them).
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message

    from monowheel_sim.nodes.controller_node import cdr_odometry
    for n in range(9):
        for m in range(9):
            msg = Odometry()
            msg.header.stamp.sec, msg.header.stamp.nanosec = 77, 5_000_000 + n
            msg.header.frame_id = 'o' * n
            msg.child_frame_id = 'b' * m
            p, v = msg.pose.pose.position, msg.twist.twist.linear
            p.x, p.y, p.z = 12.5 + n, -1.0, 0.75 + m * 1e-3
            v.x, v.y, v.z = 9.25, -2.0, -0.5 * m
            msg.pose.pose.orientation.w = 3.0
            msg.pose.covariance[0] = msg.twist.covariance[35] = 99.0
            msg.twist.twist.angular.x = 7.0
            assert cdr_odometry(serialize_message(msg)) == (
                77_005_000_000 + n, p.x, v.x, p.z, v.z), (n, m)
    assert cdr_odometry(b'\x00\x01\x00\x00' + bytes(12)) is None  # too short for a centre
    assert cdr_odometry(b'\x01\x00\x00\x00' + bytes(800)) is None


def test_cdr_stamp_reads_the_header_of_serialized_messages() -> None:
    from rclpy.serialization import serialize_message

    from monowheel_sim.nodes.controller_node import cdr_stamp
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1234, 567_000_000
    msg.header.frame_id = 'x' * 7
    assert cdr_stamp(serialize_message(msg)) == pytest.approx(1234.567, abs=1e-9)
    assert cdr_stamp(b'\x00\x00\x00\x00' + (5).to_bytes(4, 'big') + (9).to_bytes(4, 'big')) == \
        pytest.approx(5 + 9e-9)  # big-endian CDR
    assert cdr_stamp(b'\x00\x01') is None
    assert cdr_stamp(b'\x01\x00\x00\x00' + bytes(8)) is None


def test_the_node_pairs_joint_states_with_odom_and_says_when_the_tyre_skids() -> None:
    # In this process, no sim: the node's own callbacks fed by hand. Each update takes the
    # odom sample of its state's stamp (waiting for it while odom comes), so that the
    # controller sees the skid; without odom for ODOM_WAIT_S it runs on, taking the tyre to
    # roll, and counts it.
    from nav_msgs.msg import Odometry
    import rclpy
    from rclpy.context import Context
    from rclpy.serialization import serialize_message
    from rclpy.signals import SignalHandlerOptions

    from monowheel_sim.nodes.controller_node import ODOM_WAIT_S, ControllerNode

    def joints(t: float, theta1: float, speed: float) -> JointState:
        msg = JointState()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(round(t * 1e9), 1_000_000_000)
        msg.name = ['frame_joint', 'wheel_joint']
        msg.position = [theta1, 2.0 + 8.0 * t]
        msg.velocity = [0.0, speed / R]
        return msg

    def odom(t: float, speed: float) -> bytes:
        msg = Odometry()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(round(t * 1e9), 1_000_000_000)
        msg.pose.pose.position.x = R * (2.0 + 8.0 * t)
        msg.pose.pose.position.z = R
        msg.twist.twist.linear.x = speed
        return serialize_message(msg)  # the node reads odom raw

    context = Context()
    rclpy.init(context=context, domain_id=DOMAIN, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = ControllerNode('pairing', context=context)
        sent: list[float] = []
        node._pub_brake.publish = lambda m: sent.append(m.data)  # type: ignore[method-assign]
        diagnostics: list[Any] = []
        node._pub_diag.publish = diagnostics.append  # type: ignore[method-assign]
        node._setpoint(0.0)
        node._on_odom(odom(0.0, 8.0))
        node._on_state(joints(0.0, 0.35, 8.0))  # braking hard, rolling
        assert len(sent) == 1 and node._last is not None and node._last.tyre == 'rolling'
        assert node._last.tau_command < -100.0
        node._on_state(joints(0.01, 0.35, 6.0))  # the wheel at 6 m/s ...
        assert len(sent) == 1  # ... waits for its odom sample
        node._on_odom(odom(0.01, 7.96))  # ... the vehicle at 7.96 m/s: a skid
        assert len(sent) == 2 and sent[-1] == 0.0
        assert (node._last.mode, node._last.tyre) == ('skid', 'skid')
        assert node._last.slip_speed == pytest.approx(1.96)
        node._on_state(joints(0.02, 0.35, 7.92))  # no odom for this one
        assert len(sent) == 2
        time.sleep(ODOM_WAIT_S + 0.02)
        node._run_deferred()  # (the node's timer does this)
        assert len(sent) == 3 and node._last.tyre == 'rolling'
        assert node._last.traction_limited  # braking within the limit learned in the skid
        # A state whose odom sample has not come when the next state comes runs then,
        # without: no update is lost for odom.
        node._on_odom(odom(0.03, 7.88))
        node._on_state(joints(0.03, 0.35, 7.88))
        node._on_state(joints(0.04, 0.35, 7.84))
        node._on_state(joints(0.05, 0.35, 7.80))
        assert len(sent) == 5 and node._last.time == pytest.approx(0.04)
        node._on_odom(odom(0.05, 7.80))
        assert len(sent) == 6 and node._last.time == pytest.approx(0.05)
        node._publish_diagnostics()
        values = {kv.key: kv.value for kv in diagnostics[-1].status[0].values}
        assert values['skids_total'] == '1' and values['odom_missing_total'] == '2'
        assert values['updates_total'] == '6'
        assert diagnostics[-1].status[0].level == DiagnosticStatus.WARN
        assert 'tyre not rolling' in diagnostics[-1].status[0].message
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
