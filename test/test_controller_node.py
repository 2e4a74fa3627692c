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

One sim (real-time factor 2, so the loop runs faster than real time without the batching of
factor 0) and one controller share the namespace ``/cl``; each test sets the initial state it
needs through the sim's ``initial_*`` parameters and ``~/reset`` (the controller sees the state
jump and restarts, which is itself under test). Nothing here asserts on wall-clock timing.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
import math
from pathlib import Path
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist
import pytest
from rclpy.parameter import Parameter
from ros_helpers import (
    TIMEOUT,
    NodeProcess,
    Probe,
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
    # Both command timeouts at 3 s of sim time (defaults 0.5 s and 1 s, i.e. 0.25 s and 0.5 s of
    # wall time at factor 2): a process starved of CPU for a moment on a loaded machine must not
    # have its command zeroed here, where what is under test is the loop's response (each timeout
    # has tests of its own).
    sim = NodeProcess(DOMAIN, params_file, namespace=NS, log_dir=log_dir,
                      params={'real_time_factor': 2.0, 'publish_markers': False,
                              'cmd_timeout': 3.0})
    ctl = NodeProcess(DOMAIN, namespace=NS, log_dir=log_dir, module=CONTROLLER,
                      params={'cmd_timeout': 3.0})
    try:
        for topic, msg_type in ((f'{NS}/joint_states', JointState),
                                (f'{NS}/diagnostics', DiagnosticArray),
                                (f'{NS}/cmd_torque', Float64)):
            probe.subscribe(topic, msg_type)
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
    return diagnostics_values(latest[-1] if latest else msg, ': control')


def test_speed_steps_are_reached_without_steady_error(loop: Probe) -> None:
    restart_at(loop, 0.0, 6.0)
    got = drive(loop, 6.0, 14.0)  # settled well before; margin for a loaded machine
    t_end = got[-1][0]
    late = [v for t, _, v in got if t > t_end - 1.5]
    assert all(abs(v - 6.0) < 0.1 for v in late), late
    assert abs(sum(late) / len(late) - 6.0) < 0.03
    got = drive(loop, 9.0, 6.0)
    late = [v for t, _, v in got if t > got[-1][0] - 1.0]
    assert all(abs(v - 9.0) < 0.1 for v in late), late
    assert max(abs(th) for _, th, _ in got) < LIMIT


def test_full_brake_from_speed_stays_within_max_frame_angle(loop: Probe) -> None:
    resets_before = int(controller_diagnostics(loop)['resets_total'])
    restart_at(loop, 22.0, 0.0)
    got = drive(loop, 0.0, 16.0, until=lambda g: g[-1][0] - g[0][0] > 6 and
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


def test_setpoint_timeout_stops_the_vehicle(loop: Probe) -> None:
    node = f'{NS}/controller_node'
    # The default timeout (the fixture raised it), set at run time: the watchdog takes it.
    result = loop.set_parameters(node, [Parameter('cmd_timeout', value=1.0)])
    assert result[0].successful, result[0].reason
    try:
        restart_at(loop, 0.0, 5.0)
        got = drive(loop, 5.0, 6.0)
        assert got[-1][2] > 4.0
        before = int(controller_diagnostics(loop)['setpoint_timeouts_total'])
        got = drive(loop, None, 12.0, until=lambda g: g[-1][0] - g[0][0] > 3 and
                    abs(g[-1][2]) < 0.05)  # no more cmd_vel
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
