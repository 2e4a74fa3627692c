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
"""sim_node end to end: the node runs as its own process, the checks run in this one.

Most tests share one node running at real-time factor 1 in the namespace ``/rt`` (which also
checks that every interface name is relative); tests that need other start-up parameters start
their own node in a namespace of their own. Nothing here asserts on wall-clock timing: sim time
is deterministic, wall time is not (that is bench/bench_sim_node.py's job).
"""

from __future__ import annotations

from collections.abc import Iterator
import itertools
import math
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter
from ros_helpers import (
    TIMEOUT,
    NodeProcess,
    Probe,
    diagnostics_status,
    diagnostics_values,
    domain_id_for,
    ros_env,
    stamp_ns,
    wait_until,
)
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import MarkerArray

from monowheel_sim.config import render_parameter_file
from monowheel_sim.model import MonowheelModel, MonowheelParams, simulate
from monowheel_sim.nodes.interfaces import joint_state
from monowheel_sim.nodes.messages import Sample, joint_efforts

DOMAIN = domain_id_for(__name__)
DT = 1e-3
STEP_NS = 1_000_000
STATE_TOPICS = {'joint_states': JointState, 'powertrain_states': JointState, 'odom': Odometry,
                'wheel_pose': PoseStamped, 'contact_wrench': WrenchStamped}
MODEL = MonowheelModel(MonowheelParams())


def step_of(msg: object) -> int:
    return round(stamp_ns(msg) / STEP_NS)


@pytest.fixture(scope='module')
def probe() -> Iterator[Probe]:
    p = Probe(DOMAIN)
    yield p
    p.close()


@pytest.fixture(scope='module')
def params_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp('config') / 'monowheel.yaml'
    path.write_text(render_parameter_file(), encoding='utf-8')
    return path


@pytest.fixture(scope='module')
def log_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp('logs')


def start(probe: Probe, params_file: Path, log_dir: Path, ns: str,
          **params: object) -> NodeProcess:
    """Start a node in namespace ``ns`` and wait until its state topics are flowing."""
    node = NodeProcess(DOMAIN, params_file, namespace=ns, params=params, log_dir=log_dir)
    for topic, msg_type in STATE_TOPICS.items():
        probe.subscribe(f'{ns}/{topic}', msg_type)
    probe.subscribe_diagnostics(ns)
    probe.subscribe(f'{ns}/markers', MarkerArray)
    try:
        probe.wait_for(f'{ns}/joint_states')
        probe.wait_for(f'{ns}/diagnostics')
    except TimeoutError:
        node.stop(signal.SIGKILL)
        pytest.fail(f'sim_node did not start:\n{node.stderr}')
    return node


@pytest.fixture(scope='module')
def rt(probe: Probe, params_file: Path, log_dir: Path) -> Iterator[NodeProcess]:
    node = start(probe, params_file, log_dir, '/rt')
    yield node
    if node.proc.poll() is None:
        node.stop(signal.SIGKILL)


def latest_diag(probe: Probe, ns: str, after_step: int = -1) -> DiagnosticArray:
    """Return the first diagnostics message stamped after ``after_step`` (waits for it)."""
    return probe.wait_for(f'{ns}/diagnostics', lambda m: step_of(m) > after_step)


def wait_diag(probe: Probe, ns: str, predicate, timeout: float = TIMEOUT) -> DiagnosticArray:
    """Wait for a diagnostics message (received from now on) satisfying ``predicate``."""
    probe.clear(f'{ns}/diagnostics')
    return probe.wait_for(f'{ns}/diagnostics', predicate, timeout)


def call_step(probe: Probe, srv_type: type, name: str, request: object) -> int:
    """Call a reset/pause service and return the step its response reports."""
    response = probe.call(srv_type, name, request)
    assert response.success, response.message
    match = re.search(r'\(step (\d+)\)', response.message)
    assert match, response.message
    return int(match.group(1))


def offline(k0: int, k_end: int, torque: dict[range, float] | None = None,
            model: MonowheelModel = MODEL, initial=(0.0, 0.0, 0.0, 0.0)):
    """simulate() from ``initial`` at step k0 to k_end with torque over absolute step ranges."""
    torque = torque or {}

    def ce(t: float) -> float:
        k = k0 + round(t / DT)
        return next((v for r, v in torque.items() if k in r), 0.0)

    return simulate(model, (k_end - k0) * DT, dt=DT, engine_torque=ce, initial_state=initial)


# ---------------------------------------------------------------------- interfaces


def test_topic_names_and_types(probe: Probe, rt: NodeProcess) -> None:
    expected = {
        '/rt/joint_states': 'sensor_msgs/msg/JointState',
        '/rt/powertrain_states': 'sensor_msgs/msg/JointState',
        '/rt/odom': 'nav_msgs/msg/Odometry',
        '/rt/wheel_pose': 'geometry_msgs/msg/PoseStamped',
        '/rt/contact_wrench': 'geometry_msgs/msg/WrenchStamped',
        '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',  # absolute, for any namespace
        '/rt/markers': 'visualization_msgs/msg/MarkerArray',
        '/rt/cmd_torque': 'std_msgs/msg/Float64',
        '/rt/cmd_brake': 'std_msgs/msg/Float64',
        '/clock': 'rosgraph_msgs/msg/Clock',
    }

    def all_there() -> bool:
        types = dict(probe.node.get_topic_names_and_types())
        return all(expected[t] in types.get(t, []) for t in expected)

    wait_until(all_there, what='topics of /rt/sim_node')
    services = dict(probe.node.get_service_names_and_types())
    assert 'std_srvs/srv/Trigger' in services['/rt/sim_node/reset']
    assert 'std_srvs/srv/SetBool' in services['/rt/sim_node/pause']
    info = probe.node.get_publishers_info_by_topic('/rt/joint_states')
    assert info  # (the history depth is not visible through discovery)
    assert info[0].qos_profile.reliability.name == 'RELIABLE'
    assert info[0].qos_profile.durability.name == 'VOLATILE'
    clock_info = probe.node.get_publishers_info_by_topic('/clock')
    assert clock_info[0].qos_profile.reliability.name == 'BEST_EFFORT'


def test_stamps_are_sim_time_at_the_publish_rates(probe: Probe, rt: NodeProcess) -> None:
    probe.subscribe('/clock', Clock, best_effort=True)
    probe.clear()
    wait_until(lambda: len(probe.messages('/rt/joint_states')) >= 150, what='150 joint_states')
    wait_until(lambda: len(probe.messages('/rt/markers')) >= 5, what='5 marker arrays')
    stamps = {t: [stamp_ns(m) for m in probe.messages(f'/rt/{t}')] for t in STATE_TOPICS}
    js = stamps['joint_states']
    gaps = [b - a for a, b in itertools.pairwise(js)]
    assert all(g > 0 and g % 10_000_000 == 0 for g in gaps), 'stamps: increasing, 10 ms grid'
    assert sum(g == 10_000_000 for g in gaps) >= 0.9 * len(gaps), 'publish_rate_hz = 100'
    for topic in STATE_TOPICS:
        assert set(stamps[topic][5:-5]) <= set(js), f'{topic}: stamped like joint_states'
    marks = [stamp_ns(m.markers[0]) for m in probe.messages('/rt/markers')]
    assert all(b - a > 0 and (b - a) % 100_000_000 == 0
               for a, b in itertools.pairwise(marks)), 'markers at 10 Hz sim time'
    clock = [stamp_ns(m) for m in probe.messages('/clock')]
    assert clock, 'no /clock'
    assert all(b > a for a, b in itertools.pairwise(clock)), 'clock monotonic'
    assert all(c % 10_000_000 == 0 for c in clock), 'clock at 100 Hz sim time'
    diag = latest_diag(probe, '/rt')
    # On the absolute /diagnostics, each status named after the node's fully qualified name.
    assert [s.name for s in diag.status] == ['/rt/sim_node: timing', '/rt/sim_node: commands',
                                             '/rt/sim_node: vehicle']
    values = diagnostics_values(diag, 'timing')
    assert float(values['physics_rate_hz_achieved']) > 0.0
    assert values['state'] == 'running'


def test_torque_step_reproduces_the_offline_simulation(probe: Probe, rt: NodeProcess) -> None:
    """A torque command held from step k_c (then timed out) gives simulate()'s numbers."""
    k_r = call_step(probe, Trigger, '/rt/sim_node/reset', Trigger.Request())
    probe.clear()
    probe.publish('/rt/cmd_torque', Float64(data=8.0))
    diag = wait_diag(probe, '/rt', lambda m: diagnostics_values(m, 'commands')[
        'cmd_torque_step'] not in ('-1',) and float(
        diagnostics_values(m, 'commands')['cmd_torque']) == 8.0)
    k_c = int(diagnostics_values(diag, 'commands')['cmd_torque_step'])
    assert k_c >= k_r
    k_end = k_c + 1200  # 500 steps of torque (cmd_timeout 0.5 s), then coasting
    probe.wait_for('/rt/joint_states', lambda m: step_of(m) >= k_end)
    ref = offline(k_r, k_end, {range(k_c, k_c + 500): 8.0})
    compared = 0
    for msg in probe.messages('/rt/joint_states'):
        k = step_of(msg)
        if k_r < k <= k_end:
            x = ref.state[k - k_r]
            # frame_joint, wheel_joint, drive_joint (the wheel relative to the frame)
            assert list(msg.position) == [x[0], x[1], x[1] - x[0]], f'position at step {k}'
            assert list(msg.velocity) == [x[2], x[3], x[3] - x[2]], f'velocity at step {k}'
            couples = (ref.engine_torque[k - k_r - 1], ref.brake_torque[k - k_r - 1])
            ev = MODEL.evaluate(tuple(x), *couples)
            effort = (*joint_efforts(MODEL, Sample(0, tuple(x), couples, ev)), ev.drive_couple)
            assert list(msg.effort) == pytest.approx(effort, rel=1e-12, abs=1e-9)
            compared += 1
    # powertrain_states: what acted, after the envelope and the drivetrain's losses.
    powertrain = 0
    for msg in probe.messages('/rt/powertrain_states'):
        k = step_of(msg)
        if k_r < k <= k_end:
            x = tuple(ref.state[k - k_r])
            ev = MODEL.evaluate(x, ref.engine_torque[k - k_r - 1], ref.brake_torque[k - k_r - 1])
            assert list(msg.name) == ['engine', 'drivetrain', 'brake']
            assert list(msg.position) == []
            assert list(msg.velocity) == [ev.engine_speed, x[3] - x[2], x[3] - x[2]]
            assert list(msg.effort) == [ev.engine_torque, ev.drive_couple, ev.brake_couple]
            assert ev.engine_torque == (8.0 if k_c < k <= k_c + 500 else 0.0)
            powertrain += 1
    assert powertrain >= 50
    assert compared >= 50
    assert ref.state[k_c + 500 - k_r][3] > 0.1, 'the torque moved the wheel'
    # The timeout (sim time, 0.5 s) zeroed the command and is reported.
    status = diagnostics_status(latest_diag(probe, '/rt', k_c + 600), 'commands')
    assert status.level == DiagnosticStatus.WARN
    assert 'cmd_torque timed out' in status.message
    assert 'cmd_torque: no command for 0.5 s' in rt.stderr


def test_topics_agree_with_each_other_and_the_model(probe: Probe, rt: NodeProcess) -> None:
    probe.clear()
    wait_until(lambda: len(probe.messages('/rt/contact_wrench')) >= 30, what='30 wrenches')
    R = MODEL.params.wheel_radius
    joints = {stamp_ns(m): m for m in probe.messages('/rt/joint_states')}
    checked = 0
    for topic in ('odom', 'wheel_pose', 'contact_wrench'):
        for msg in probe.messages(f'/rt/{topic}'):
            js = joints.get(stamp_ns(msg))
            if js is None:
                continue
            th1, th2, _ = js.position
            w1, w2, _ = js.velocity
            if topic == 'odom':
                assert msg.header.frame_id == 'odom' and msg.child_frame_id == 'base_link'
                assert msg.pose.pose.position.x == R * th2
                assert msg.pose.pose.position.z == R
                assert msg.twist.twist.linear.x == R * w2
                assert msg.pose.covariance[0] > 0.0
            elif topic == 'wheel_pose':
                q = msg.pose.orientation
                assert msg.pose.position.x == R * th2
                assert (q.x, q.y, q.z, q.w) == (0.0, math.sin(th2 / 2), 0.0, math.cos(th2 / 2))
            else:  # no command in force (timed out): couples (0, 0)
                ev = MODEL.evaluate((th1, th2, w1, w2), 0.0, 0.0)
                assert msg.wrench.force.x == ev.fx
                assert msg.wrench.force.z == ev.fy
                assert msg.wrench.torque.y == -ev.rolling_couple
            checked += 1
    assert checked >= 30


# ---------------------------------------------------------------------- services


def test_pause_stops_time_and_resume_continues_it(probe: Probe, rt: NodeProcess) -> None:
    k_p = call_step(probe, SetBool, '/rt/sim_node/pause', SetBool.Request(data=True))
    time.sleep(0.2)  # let anything published before the pause arrive
    probe.clear()
    status = diagnostics_values(wait_diag(probe, '/rt', lambda m: True), 'timing')
    assert status['state'] == 'paused'
    assert int(status['step']) == k_p
    assert all(step_of(m) <= k_p for m in probe.messages('/rt/joint_states'))
    k_r = call_step(probe, SetBool, '/rt/sim_node/pause', SetBool.Request(data=False))
    assert k_r == k_p
    first = probe.wait_for('/rt/joint_states', lambda m: step_of(m) > k_p)
    assert step_of(first) == (k_p // 10 + 1) * 10, 'no jump in sim time after resuming'


def test_reset_restores_the_initial_state_and_time_continues(probe: Probe,
                                                             rt: NodeProcess) -> None:
    probe.publish('/rt/cmd_torque', Float64(data=9.0))
    probe.wait_for('/rt/joint_states', lambda m: m.velocity[1] > 0.05)
    before = step_of(probe.messages('/rt/joint_states')[-1])
    k_r = call_step(probe, Trigger, '/rt/sim_node/reset', Trigger.Request())
    assert k_r >= before
    after = probe.wait_for('/rt/joint_states', lambda m: step_of(m) > k_r)
    ref = offline(k_r, step_of(after))
    assert joint_state(after) == tuple(ref.state[-1][:4])  # (rolling: slip etc. 0)


# ---------------------------------------------------------------------- bad input


def test_bad_commands_are_rejected_and_counted(probe: Probe, rt: NodeProcess) -> None:
    probe.publish('/rt/cmd_torque', Float64(data=2.5))
    diag = wait_diag(probe, '/rt', lambda m: diagnostics_values(m, 'commands')[
        'cmd_torque'] == '2.5')
    before = int(diagnostics_values(diag, 'commands')['rejected_total'])
    for topic, value in (('cmd_torque', math.nan), ('cmd_torque', math.inf),
                         ('cmd_torque', -math.inf), ('cmd_brake', -1.0)):
        probe.publish(f'/rt/{topic}', Float64(data=value))
    diag = wait_diag(probe, '/rt', lambda m: int(diagnostics_values(m, 'commands')[
        'rejected_total']) >= before + 4)
    values = diagnostics_values(diag, 'commands')
    assert int(values['rejected_total']) == before + 4
    assert values['cmd_brake'] == '0'
    assert 'cmd_torque: must be finite, got nan' in rt.stderr
    assert 'cmd_brake: must be >= 0 N m, got -1.0' in rt.stderr
    probe.publish('/rt/cmd_torque', Float64(data=3.5))
    wait_diag(probe, '/rt', lambda m: diagnostics_values(m, 'commands')['cmd_torque'] == '3.5')


def test_cmd_couples_sets_both_couples_at_one_step_all_or_none(probe: Probe,
                                                             rt: NodeProcess) -> None:
    k_p = call_step(probe, SetBool, '/rt/sim_node/pause', SetBool.Request(data=True))
    try:
        before = int(diagnostics_values(latest_diag(probe, '/rt'), 'commands')['rejected_total'])
        probe.publish('/rt/cmd_couples', JointState(name=['brake', 'engine'],
                                                    effort=[1.25, 2.75]))
        diag = wait_diag(probe, '/rt', lambda m: diagnostics_values(m, 'commands')[
            'cmd_torque'] == '2.75')
        values = diagnostics_values(diag, 'commands')
        assert values['cmd_brake'] == '1.25'
        assert int(values['cmd_torque_step']) == int(values['cmd_brake_step']) == k_p
        # Rejected whole, each counted once: a bad value, an unknown name, a repeated name,
        # lengths that differ. Nothing changes.
        for name, effort in ((['engine', 'brake'], [5.0, math.nan]), (['engine', 'clutch'],
                             [5.0, 0.0]), (['engine', 'engine'], [5.0, 6.0]),
                             (['engine'], [5.0, 1.0]), (['brake', 'engine'], [-1.0, 5.0])):
            probe.publish('/rt/cmd_couples', JointState(name=name, effort=effort))
        diag = wait_diag(probe, '/rt', lambda m: int(diagnostics_values(m, 'commands')[
            'rejected_total']) >= before + 5)
        values = diagnostics_values(diag, 'commands')
        assert int(values['rejected_total']) == before + 5
        assert (values['cmd_torque'], values['cmd_brake']) == ('2.75', '1.25')
        assert 'cmd_couples: names must be distinct, of engine and brake' in rt.stderr
        # A name left out keeps its command.
        probe.publish('/rt/cmd_couples', JointState(name=['engine'], effort=[0.5]))
        diag = wait_diag(probe, '/rt', lambda m: diagnostics_values(m, 'commands')[
            'cmd_torque'] == '0.5')
        assert diagnostics_values(diag, 'commands')['cmd_brake'] == '1.25'
    finally:
        call_step(probe, SetBool, '/rt/sim_node/pause', SetBool.Request(data=False))
        # Clear both streams: a brake left set would time out under the tests that follow.
        call_step(probe, Trigger, '/rt/sim_node/reset', Trigger.Request())


CONTROLLER = '''
import sys, rclpy
from rclpy.node import Node
from std_msgs.msg import Float64
rclpy.init()
node = Node('controller')
pub = node.create_publisher(Float64, '/rt/cmd_torque', 10)
node.create_timer(0.05, lambda: pub.publish(Float64(data=float(sys.argv[1]))))
rclpy.spin(node)
'''


def test_a_controller_that_dies_or_restarts_never_takes_the_sim_down(
        probe: Probe, rt: NodeProcess) -> None:
    for value in (3.0, 4.0):  # the second run is the controller restarting
        ctl = subprocess.Popen([sys.executable, '-c', CONTROLLER, str(value)],
                               env=ros_env(DOMAIN))
        try:
            wait_diag(probe, '/rt', lambda m, v=value: float(diagnostics_values(
                m, 'commands')['cmd_torque']) == v and 'timed out' not in diagnostics_status(
                m, 'commands').message)
        finally:
            ctl.kill()  # SIGKILL: no goodbye to the sim
            ctl.wait(TIMEOUT)
        diag = wait_diag(probe, '/rt', lambda m: 'cmd_torque timed out' in diagnostics_status(
            m, 'commands').message)
        k = step_of(diag)
        probe.wait_for('/rt/joint_states', lambda m, k=k: step_of(m) > k + 100)
    assert rt.proc.poll() is None


# ---------------------------------------------------------------------- parameters


def _set(probe: Probe, name: str, value: object) -> tuple[bool, str]:
    (result,) = probe.set_parameters('/rt/sim_node', [Parameter(name, value=value)])
    return result.successful, result.reason


def _get(probe: Probe, name: str):
    (value,) = probe.get_parameters('/rt/sim_node', [name])
    return value


def test_parameter_changes_are_validated(probe: Probe, rt: NodeProcess) -> None:
    refused = [
        ('wheel_radius', -1.0, r'wheel_radius.* out of range'),  # rclpy's range check
        ('wheel_radius', 0.0005, r'wheel_radius.* out of range'),  # below the 1 mm floor
        ('body_cog_distance', 0.72, r'body_cog_distance: must be < rim_drive_radius'),
        ('initial_theta2_dot', 1e300, r'initial_theta2_dot.* out of range'),
        ('initial_theta2_dot', 500.0, r'initial_theta2_dot: must be within \+-100 rad/s'),
        ('pinion_radius', 0.8, r'pinion_radius: must be < rim_drive_radius'),
        ('publish_rate_hz', 5000.0, r'publish_rate_hz: must be <= physics_rate_hz'),
        ('real_time_factor', 'fast', r'Wrong parameter type'),  # rclpy's type check
        ('physics_rate_hz', 500.0, r'read-only'),
        ('variant', 'paper', r'read-only'),
        ('cmd_timeout', -1.0, r'cmd_timeout'),
    ]
    for name, value, reason in refused:
        ok, why = _set(probe, name, value)
        assert not ok, name
        assert re.search(reason, why), (name, why)
    assert _get(probe, 'wheel_radius').double_value == 0.75
    assert _get(probe, 'pinion_radius').double_value == 0.05
    # An int for a double parameter is accepted, stored as a double and applied.
    assert _set(probe, 'wheel_radius', 1) == (True, '')
    value = _get(probe, 'wheel_radius')
    assert value.type == ParameterType.PARAMETER_DOUBLE and value.double_value == 1.0
    probe.clear()
    probe.wait_for('/rt/odom', lambda m: m.pose.pose.position.z == 1.0)
    assert _set(probe, 'wheel_radius', 0.75) == (True, '')
    probe.wait_for('/rt/odom', lambda m: m.pose.pose.position.z == 0.75)
    assert 'parameters changed at step' in rt.stderr


# ---------------------------------------------------------------------- other start-ups


def test_as_fast_as_possible_is_deterministic_too(probe: Probe, params_file: Path,
                                                  log_dir: Path) -> None:
    node = start(probe, params_file, log_dir, '/fast', real_time_factor=0.0, cmd_timeout=0.0)
    try:
        k_p = call_step(probe, SetBool, '/fast/sim_node/pause', SetBool.Request(data=True))
        probe.publish('/fast/cmd_torque', Float64(data=6.0))
        diag = wait_diag(probe, '/fast', lambda m: diagnostics_values(m, 'commands')[
            'cmd_torque'] == '6')
        k_c = int(diagnostics_values(diag, 'commands')['cmd_torque_step'])
        assert k_c == k_p
        probe.clear('/fast/joint_states')
        call_step(probe, SetBool, '/fast/sim_node/pause', SetBool.Request(data=False))

        # Unpaced, the node outruns any subscriber, and a reliable keep-last-10 writer drops
        # samples a starved reader has not taken: which steps arrive is up to the scheduler.
        # So take whatever arrives after k_c, pause, and check it all against the reference
        # up to the step the pause reports.
        def received() -> list[JointState]:
            return [m for m in probe.messages('/fast/joint_states') if step_of(m) > k_c]

        wait_until(lambda: len(received()) >= 10 and step_of(received()[-1]) >= k_c + 3000,
                   TIMEOUT, 'fewer than 10 joint_states, or not 3000 steps, after unpausing')
        k_end = call_step(probe, SetBool, '/fast/sim_node/pause', SetBool.Request(data=True))
        got = received()
        assert max(step_of(m) for m in got) <= k_end
        ref = offline(0, k_end, {range(k_c, k_end + 1): 6.0})
        for msg in got:
            x = ref.state[step_of(msg)]
            assert joint_state(msg) == tuple(x[:4])
        timing = diagnostics_values(latest_diag(probe, '/fast'), 'timing')
        assert float(timing['real_time_factor_target']) == 0.0
    finally:
        assert node.stop(signal.SIGTERM) == 0
    assert 'Traceback' not in node.stderr


@pytest.mark.parametrize(('line', 'message'), [
    ('wheel_radius: -1.0', r'wheel_radius: must be >= 0.001 m, got -1.0'),
    # A state the first step cannot integrate (it froze the sim at step 0 before).
    ('initial_theta2_dot: 1.0e+200', r'initial_theta2_dot: must be in \[-10000, 10000\]'),
    ('initial_theta2_dot: 150.0', r'initial_theta2_dot: must be within \+-100 rad/s \(0.1 rad '
                                  r'per physics step at 1000 Hz\)'),
    ('body_cog_distance: 2.0', r'body_cog_distance: must be < rim_drive_radius'),
    ('wheel_mass: 1.0e-300', r'wheel_mass: must be >= 0.1 kg'),
    ('wheel_radiuss: 0.8', r'wheel_radiuss: unknown parameter'),
    ('pinion_radius: 0.9', r'pinion_radius: must be < rim_drive_radius'),
    ('publish_clock: "yes"', r"publish_clock: must be true or false, got str 'yes'"),
    ('variant: sideways', r'variant: must be one of full, paper'),
])
def test_an_invalid_parameter_file_stops_start_up(tmp_path: Path, log_dir: Path, line: str,
                                                  message: str) -> None:
    path = tmp_path / 'bad.yaml'
    path.write_text(f'sim_node:\n  ros__parameters:\n    {line}\n', encoding='utf-8')
    node = NodeProcess(DOMAIN, path, log_dir=log_dir)
    assert node.wait() == 2
    err = node.stderr
    assert re.search(message, err), err
    assert len([ln for ln in err.splitlines() if ln.strip()]) == 1, err
    assert 'Traceback' not in err


def test_ctrl_c_shuts_down_cleanly(rt: NodeProcess) -> None:
    assert rt.stop(signal.SIGINT) == 0
    assert 'Traceback' not in rt.stderr
