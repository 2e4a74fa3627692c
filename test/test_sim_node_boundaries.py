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
"""sim_node at run time, at its boundaries: vehicle changes, resets, timeouts, rclpy's own.

* A run-time change of ``wheel_radius`` keeps the wheel centre's position and speed
  continuous (the wheel's angle and rate are re-mapped); before, odom jumped 4.18 m.
* ``~/reset`` reports a failure as a failure.
* Both command streams timing out together give two warnings, one per stream.
* ``use_sim_time`` can be set at run time (it was refused as "unknown parameter").
"""

from __future__ import annotations

from collections.abc import Iterator
import copy
import signal

from nav_msgs.msg import Odometry
import pytest
from rcl_interfaces.msg import ParameterType
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from ros_helpers import NodeProcess, Probe, domain_id_for, stamp_ns, wait_until
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from monowheel_sim.config import render_parameter_file
from monowheel_sim.nodes.sim_node import SimNode, SimOptions, keep_wheel_centre

DOMAIN = domain_id_for(__name__)


@pytest.fixture(scope='module')
def probe() -> Iterator[Probe]:
    p = Probe(DOMAIN)
    yield p
    p.close()


@pytest.fixture(scope='module')
def node(probe: Probe, tmp_path_factory: pytest.TempPathFactory) -> Iterator[NodeProcess]:
    folder = tmp_path_factory.mktemp('sim')
    path = folder / 'v.yaml'
    path.write_text(render_parameter_file(), encoding='utf-8')
    proc = NodeProcess(DOMAIN, path, namespace='/b', log_dir=folder,
                       params={'cmd_timeout': 0.3})
    probe.subscribe('/b/odom', Odometry)
    probe.wait_for('/b/odom')
    yield proc
    if proc.proc.poll() is None:
        assert proc.stop(signal.SIGINT) == 0
    assert 'Traceback' not in proc.stderr


def _set(probe: Probe, name: str, value: object) -> tuple[bool, str]:
    (result,) = probe.set_parameters('/b/sim_node', [Parameter(name, value=value)])
    return result.successful, result.reason


def test_keep_wheel_centre_keeps_position_and_speed() -> None:
    """The centre (R*theta2 + slip) and its rate stay; slip, slip speed, clearance, rate too."""
    state = (0.3, 12.0, -0.5, 8.0, 1.25, 0.5, 0.02, -0.1)  # sliding, in flight
    th1, th2, w1, w2, *contact = keep_wheel_centre(state, 0.75, 0.9)
    assert (th1, w1, *contact) == (0.3, -0.5, 1.25, 0.5, 0.02, -0.1)
    assert th2 * 0.9 + 1.25 == pytest.approx(12.0 * 0.75 + 1.25, rel=1e-15)
    assert w2 * 0.9 + 0.5 == pytest.approx(8.0 * 0.75 + 0.5, rel=1e-15)


def test_a_wheel_radius_change_keeps_odometry_continuous(probe: Probe,
                                                         node: NodeProcess) -> None:
    def pulling_away() -> bool:  # kept up within cmd_timeout (0.3 s), so that x and v matter
        probe.publish('/b/cmd_torque', Float64(data=3.0))
        return any(m.twist.twist.linear.x > 1.0 for m in probe.messages('/b/odom'))

    wait_until(pulling_away, what='the vehicle above 1 m/s')
    probe.clear('/b/odom')
    probe.wait_for('/b/odom', lambda m: m.pose.pose.position.z == 0.75)  # a sample before
    probe.publish('/b/cmd_torque', Float64(data=3.0))
    assert _set(probe, 'wheel_radius', 0.9) == (True, '')
    new = probe.wait_for('/b/odom', lambda m: m.pose.pose.position.z == 0.9)
    t_new = stamp_ns(new)
    sample = probe.wait_for('/b/odom', lambda m: stamp_ns(m) > t_new + 50_000_000)
    odom = probe.messages('/b/odom')
    probe.publish('/b/cmd_torque', Float64(data=0.0))
    assert _set(probe, 'wheel_radius', 0.75) == (True, '')
    # 10 ms between samples at a few m/s: before, x jumped by R_new / R_old - 1 of the
    # distance (4.18 m after 21 m); now it moves by v * dt, and v stays continuous.
    before = [m for m in odom if m.pose.pose.position.z == 0.75]
    after = [m for m in odom if m.pose.pose.position.z == 0.9]
    assert before and after and sample in after
    last, first = before[-1], after[0]
    dt = (stamp_ns(first) - stamp_ns(last)) * 1e-9
    v = last.twist.twist.linear.x
    assert abs(first.pose.pose.position.x - last.pose.pose.position.x - v * dt) < 0.01 * v * dt \
        + 1e-3
    assert abs(first.twist.twist.linear.x - v) < 0.05 * v


def test_use_sim_time_can_be_set_at_run_time(probe: Probe, node: NodeProcess) -> None:
    assert _set(probe, 'use_sim_time', True) == (True, '')
    (value,) = probe.get_parameters('/b/sim_node', ['use_sim_time'])
    assert value.type == ParameterType.PARAMETER_BOOL and value.bool_value
    assert _set(probe, 'use_sim_time', False) == (True, '')
    probe.wait_for('/b/odom')  # still running
    assert node.proc.poll() is None


def test_both_streams_timing_out_give_two_warnings(probe: Probe, node: NodeProcess) -> None:
    for topic in ('/b/cmd_torque', '/b/cmd_brake'):
        probe.publish(topic, Float64(data=0.0))  # creates the publisher
        probe.wait_for_subscriber(topic)  # a sample sent before discovery would be lost
    before = node.stderr.count('no command for 0.3 s')
    probe.publish('/b/cmd_torque', Float64(data=0.0))
    probe.publish('/b/cmd_brake', Float64(data=0.0))
    wait_until(lambda: node.stderr.count('no command for 0.3 s') >= before + 2,
               what='two more timeout warnings')
    err = node.stderr
    assert 'cmd_torque: no command for 0.3 s of sim time' in err
    assert 'cmd_brake: no command for 0.3 s of sim time' in err


def test_a_reset_that_cannot_start_reports_failure() -> None:
    """A reset whose first step would fail says so, and the simulation goes on untouched."""
    context = Context()
    rclpy.init(context=context, domain_id=DOMAIN, signal_handler_options=SignalHandlerOptions.NO)
    sim = SimNode('reset_probe', context=context)
    try:
        good = sim.options
        sim._inbox.call(lambda: sim._own.sim.command('torque', 1.0))  # on the sim's writer
        # Values that validation refuses: the node's own check is bypassed on purpose, to reach
        # the path that a reset takes if its first step fails (e.g. a non-finite result).
        # (A copy of the vehicle's options with the field set past __post_init__'s check.)
        bad = copy.copy(good.vehicle)
        object.__setattr__(bad, 'initial_theta2_dot', 1e300)
        sim._own.opts = SimOptions(good.world, bad)
        response = sim._on_reset(Trigger.Request(), Trigger.Response())
        assert not response.success
        assert 'reset refused' in response.message
        assert 'the first step from this state' in response.message
        assert sim._own.sim.torque.value == 1.0  # nothing was reset: the command still holds
        assert sim._own.sim.torque.received_step is not None
        assert sim._own.sim.failure is None
        sim._own.opts = good
        assert sim._on_reset(Trigger.Request(), Trigger.Response()).success
    finally:
        sim.destroy_node()
        rclpy.try_shutdown(context=context)


def test_a_lockstep_timeout_changed_at_run_time_takes_effect() -> None:
    """lockstep_timeout_s may change at run time: the barrier's timeout follows it."""
    context = Context()
    rclpy.init(context=context, domain_id=DOMAIN, signal_handler_options=SignalHandlerOptions.NO)
    sim = SimNode('lockstep_probe', context=context,
                  parameter_overrides=[Parameter('lockstep', value=True)])
    try:
        assert sim._lockstep is not None
        assert sim._lockstep.timeout_ns == 1_000_000_000
        result, = sim.set_parameters([Parameter('lockstep_timeout_s', value=2.5)])
        assert result.successful, result.reason
        assert sim._lockstep.timeout_ns == 2_500_000_000
    finally:
        sim.destroy_node()
        rclpy.try_shutdown(context=context)


def test_a_vehicle_change_that_the_first_step_cannot_take_is_refused(probe: Probe,
                                                                      node: NodeProcess
                                                                      ) -> None:
    ok, why = _set(probe, 'initial_theta1_dot', 100.0)  # the bound itself is accepted
    assert ok, why
    ok, why = _set(probe, 'initial_theta1_dot', 100.5)
    assert not ok and 'initial_theta1_dot: must be within +-100 rad/s' in why
    assert _set(probe, 'initial_theta1_dot', 0.0) == (True, '')
