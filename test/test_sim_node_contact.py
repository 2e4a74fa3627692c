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
"""sim_node through a skid: the tyre slides, then rolls again, and every topic says so exactly.

A vehicle on a slippery road (mu_s 0.2, mu_k 0.16) starts rolling at 3 m/s with a 400 N m
brake held from step 0: the wheel locks, the tyre slides for 1.97 s of sim time (2.46 m),
then rolls again with the brake still on. ``tyre_contact``, ``odom`` and ``contact_wrench``
are checked bit for bit against the model's own :func:`~monowheel_sim.model.simulate`, and
``/diagnostics`` names the mode (WARN while sliding, OK once a window has only rolled).
"""

from __future__ import annotations

from collections.abc import Iterator
import re
import signal

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import pytest
from ros_helpers import (
    NodeProcess,
    Probe,
    diagnostics_status,
    diagnostics_values,
    domain_id_for,
    stamp_ns,
)
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import SetBool

from monowheel_sim.config import render_parameter_file
from monowheel_sim.model import MonowheelModel, MonowheelParams, simulate
from monowheel_sim.nodes.interfaces import TYRE_CONTACT_TOPIC, TYRE_CONTACT_TYPE, tyre_contact

DOMAIN = domain_id_for(__name__)
NS = '/skid'
STEP_NS = 1_000_000
PARAMS = MonowheelParams(friction_coefficient=0.2, kinetic_friction_coefficient=0.16)
MODEL = MonowheelModel(PARAMS)
BRAKE = 400.0
W0 = 4.0  # rad/s: 3 m/s
K_END = 2400  # the last step compared


def step_of(msg: object) -> int:
    return round(stamp_ns(msg) / STEP_NS)


@pytest.fixture(scope='module')
def probe() -> Iterator[Probe]:
    p = Probe(DOMAIN)
    yield p
    p.close()


@pytest.fixture(scope='module')
def node(probe: Probe, tmp_path_factory: pytest.TempPathFactory) -> Iterator[NodeProcess]:
    folder = tmp_path_factory.mktemp('skid')
    path = folder / 'slippery.yaml'
    path.write_text(render_parameter_file(PARAMS), encoding='utf-8')
    proc = NodeProcess(DOMAIN, path, namespace=NS, log_dir=folder, params={
        'start_paused': True, 'initial_theta2_dot': W0, 'cmd_timeout': 0.0})
    probe.subscribe(f'{NS}/{TYRE_CONTACT_TOPIC}', TYRE_CONTACT_TYPE)
    probe.subscribe(f'{NS}/odom', Odometry)
    probe.subscribe(f'{NS}/contact_wrench', WrenchStamped)
    probe.subscribe(f'{NS}/joint_states', JointState)
    probe.subscribe_diagnostics(NS)
    try:
        probe.wait_for(f'{NS}/diagnostics')
    except TimeoutError:
        proc.stop(signal.SIGKILL)
        pytest.fail(f'sim_node did not start:\n{proc.stderr}')
    yield proc
    if proc.proc.poll() is None:
        assert proc.stop(signal.SIGINT) == 0
    assert 'Traceback' not in proc.stderr


def pause(probe: Probe, on: bool) -> int:
    """Pause or resume the world; return the step its response reports."""
    response = probe.call(SetBool, f'{NS}/sim_node/pause', SetBool.Request(data=on))
    assert response.success, response.message
    match = re.search(r'\(step (\d+)\)', response.message)
    assert match, response.message
    return int(match.group(1))


def vehicle(msg: object) -> tuple[DiagnosticStatus, dict[str, str]]:
    return diagnostics_status(msg, ': vehicle'), diagnostics_values(msg, ': vehicle')


def test_a_skid_on_every_topic_is_the_model_s_own(probe: Probe, node: NodeProcess) -> None:
    ref = simulate(MODEL, K_END * 1e-3, dt=1e-3, brake_torque=BRAKE,
                   initial_state=(0.0, 0.0, 0.0, W0))
    slip_speed = ref.state[:, 5]
    skid_end = next(k for k in range(1, K_END + 1) if slip_speed[k] == 0.0)  # rolling again
    assert 1500 < skid_end < K_END - 200, skid_end  # 1974 (2026-12-22)
    assert (slip_speed[1:skid_end] > 0.0).all() and (slip_speed[skid_end:] == 0.0).all()
    assert (ref.state[:, 6] == 0.0).all()  # never off the road
    # The brake from step 0 (the world is paused there), then the skid.
    probe.publish(f'{NS}/cmd_brake', Float64(data=BRAKE))
    probe.wait_for_subscriber(f'{NS}/cmd_brake')
    probe.publish(f'{NS}/cmd_brake', Float64(data=BRAKE))
    probe.wait_for(f'{NS}/diagnostics', lambda m: diagnostics_values(m, 'commands')[
        'cmd_brake_step'] == '0')
    probe.clear()
    assert pause(probe, False) == 0
    topic = f'{NS}/{TYRE_CONTACT_TOPIC}'
    probe.wait_for(topic, lambda m: tyre_contact(m).mode == 'sliding')
    # Paused in the skid: /diagnostics says so, with the state at the paused step.
    k_p = pause(probe, True)
    assert k_p < skid_end, f'paused at step {k_p}, after the skid (a stalled machine?)'
    diag = probe.wait_for(f'{NS}/diagnostics', lambda m: step_of(m) == k_p)
    status, values = vehicle(diag)
    x = ref.state[k_p]
    assert status.level == DiagnosticStatus.WARN
    assert status.message.startswith(f'tyre sliding: slip speed {x[5]:.3g} m/s')
    assert (values['contact'], values['contact_window']) == ('sliding', 'rolling, sliding') \
        or (values['contact'], values['contact_window']) == ('sliding', 'sliding')
    assert (values['slip_m'], values['slip_speed_m_s'], values['clearance_m']) == (
        f'{x[4]:.6g}', f'{x[5]:.6g}', '0')
    # On to the end of the skid and beyond: a window that only rolled is OK again.
    pause(probe, False)
    probe.wait_for(topic, lambda m: step_of(m) >= K_END)
    later = probe.wait_for(f'{NS}/diagnostics', lambda m: step_of(m) > skid_end and vehicle(
        m)[1]['contact_window'] == 'rolling')
    status, values = vehicle(later)
    assert (status.level, status.message, values['contact']) == (DiagnosticStatus.OK, 'ok',
                                                                 'rolling')
    assert float(values['slip_m']) == pytest.approx(ref.state[skid_end][4], rel=1e-5)
    pause(probe, True)

    R = PARAMS.wheel_radius
    codes = []
    for msg in probe.messages(topic):
        k = step_of(msg)
        if not 0 < k <= K_END:
            continue
        x = ref.state[k]
        ev = MODEL.evaluate(tuple(x), 0.0, BRAKE)  # the couples of the step ending at k
        code = ev.mode[3]
        codes.append(code)
        assert list(msg.position) == [x[4], x[6], float(code)], k
        assert list(msg.velocity) == [x[5], x[7], 0.0], k
        assert list(msg.effort) == [ev.fx, ev.fy, 0.0], k
    # Sliding (a braking skid: code 1) at every sample up to the skid's end, rolling after.
    assert len(codes) >= 100
    assert codes == sorted(codes, reverse=True) and set(codes) == {1, 0}
    odom = 0
    for msg in probe.messages(f'{NS}/odom'):
        k = step_of(msg)
        if 0 < k <= K_END:
            x = ref.state[k]
            p, v = msg.pose.pose.position, msg.twist.twist.linear
            assert (p.x, p.z, v.x, v.z) == (R * x[1] + x[4], R + x[6], R * x[3] + x[5], x[7])
            odom += 1
    assert odom >= 100
    assert ref.state[K_END][4] > 2.0  # the real x is R*theta2 + 2.46 m: odom followed the slide
    wrenches = 0
    for msg in probe.messages(f'{NS}/contact_wrench'):
        k = step_of(msg)
        if 0 < k < skid_end:  # sliding: the friction force itself
            fz = msg.wrench.force.z
            assert msg.wrench.force.x == -PARAMS.kinetic_friction_coefficient * fz < 0.0
            wrenches += 1
    assert wrenches >= 50
