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
"""sim_node in lockstep: one publish period per answer, deterministic, a timeout, ~/step.

A controller in this process answers every joint_states with cmd_couples computed from the
state alone; the world takes a period only once it has answered. The states it receives are
then checked bit for bit against the ROS-free stepper driven the same way (commands latched
at the step of the state they answer), at real-time factor 0.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
import signal
import threading
import time
from typing import Any

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.signals import SignalHandlerOptions
from ros_helpers import TIMEOUT, NodeProcess, Probe, domain_id_for, stamp_ns, wait_until
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from monowheel_sim.config import render_parameter_file
from monowheel_sim.model import MonowheelModel, MonowheelParams
from monowheel_sim.nodes.interfaces import joint_state
from monowheel_sim.world.stepper import Stepper

DOMAIN = domain_id_for(__name__)
STEP_NS = 1_000_000  # 1 kHz physics
PERIOD = 10  # steps per publish period (100 Hz)


def policy(state: tuple[float, ...]) -> tuple[float, float]:
    """(Ce, Cb) [N m] for a state: drive against the frame's swing, brake once moving."""
    th1, _, w1, w2 = state[:4]  # (joint_states, or the stepper's 8 values)
    return 4.0 - 6.0 * th1 - 1.5 * w1, (1.5 if w2 > 4.0 else 0.0)


class Answerer:
    """A controller in this process: answers each joint_states with cmd_couples."""

    def __init__(self, namespace: str) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=DOMAIN,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node('answerer', namespace=namespace, context=self.context)
        self.states: list[JointState] = []
        self.answering = threading.Event()
        self.answering.set()
        self._pub = self.node.create_publisher(JointState, 'cmd_couples', 10)
        self.node.create_subscription(JointState, 'joint_states', self._on_state,
                                      QoSProfile(depth=1000))
        self._executor = SingleThreadedExecutor(context=self.context)
        self._executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _on_state(self, msg: JointState) -> None:
        self.states.append(msg)
        if self.answering.is_set():
            state = joint_state(msg)
            assert state is not None
            ce, cb = policy(state)
            self._pub.publish(JointState(name=['engine', 'brake'], effort=[ce, cb]))

    def _spin(self) -> None:
        while not self._stop.is_set():
            self._executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(TIMEOUT)
        self._executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture(scope='module')
def params_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp('config') / 'monowheel.yaml'
    path.write_text(render_parameter_file(), encoding='utf-8')
    return path


@pytest.fixture(scope='module')
def probe() -> Iterator[Probe]:
    p = Probe(DOMAIN)
    yield p
    p.close()


def steps(msgs: list[Any]) -> list[int]:
    return [stamp_ns(m) // STEP_NS for m in msgs]


def test_each_period_waits_for_the_answer_and_the_loop_is_deterministic(
        params_file: Path, tmp_path: Path) -> None:
    node = NodeProcess(DOMAIN, params_file, namespace='/ls',
                       params={'lockstep': True, 'real_time_factor': 0.0,
                               'lockstep_timeout_s': 20.0, 'cmd_timeout': 0.0},
                       log_dir=tmp_path)
    answerer = Answerer('/ls')
    try:
        wait_until(lambda: len(answerer.states) >= 300, TIMEOUT, '300 lockstep periods')
        answerer.answering.clear()
        got = list(answerer.states)
    finally:
        answerer.close()
        assert node.stop(signal.SIGTERM) == 0
    # Every period, in order, from step 0 on: nothing skipped, nothing repeated, no matter
    # how fast the world could run (real-time factor 0).
    k = steps(got)
    assert k == list(range(0, PERIOD * len(got), PERIOD))
    # The world, driven offline the same way: each answer latched at its state's step.
    sim = Stepper(MonowheelModel(MonowheelParams()), 1e-3, (0.0, 0.0, 0.0, 0.0))
    for msg in got:
        assert joint_state(msg) == sim.state[:4], f'step {sim.k}'
        ce, cb = policy(sim.state)
        sim.commands({'torque': ce, 'brake': cb})
        sim.run(PERIOD)
    assert max(m.velocity[1] for m in got) > 4.0  # the brake came on
    err = node.stderr
    assert 'lockstep: a controller is there, the world waits for its answers from step 0' in err
    assert 'no answer from every controller' not in err and 'Traceback' not in err


def test_a_fleet_in_lockstep_waits_for_every_vehicle_s_controller(
        probe: Probe, params_file: Path, tmp_path: Path) -> None:
    # Two vehicles (different files), each with its controller: every period waits for both
    # answers, and each vehicle's next state is its own stepper's from the state answered,
    # with that answer latched at the state's step.
    other = MonowheelParams(wheel_radius=0.9, body_mass=100.0)
    other_file = tmp_path / 'other.yaml'
    world = {'lockstep': True, 'start_paused': True, 'real_time_factor': 0.0,
             'lockstep_timeout_s': 20.0}  # as the world's: no warning at the spawn
    other_file.write_text(render_parameter_file(other, options=world), encoding='utf-8')
    node = NodeProcess(DOMAIN, params_file, namespace='/f1',
                       params={'lockstep': True, 'real_time_factor': 0.0, 'start_paused': True,
                               'lockstep_timeout_s': 20.0, 'cmd_timeout': 0.0,
                               'vehicles': [f'/f2={other_file}']},
                       log_dir=tmp_path)
    answerers = [Answerer('/f1'), Answerer('/f2')]
    try:
        for ns in ('/f1', '/f2'):  # every controller and reader known, then unpause
            wait_until(lambda ns=ns: probe.node.count_publishers(f'{ns}/cmd_couples') >= 1
                       and probe.node.count_subscribers(f'{ns}/joint_states') >= 1, TIMEOUT,
                       f'the {ns} controller')
        time.sleep(2.0)  # the world's own view of the graph (polled every 50 ms) catches up
        assert probe.call(SetBool, '/f1/sim_node/pause', SetBool.Request(data=False)).success
        wait_until(lambda: min(len(a.states) for a in answerers) >= 150, TIMEOUT,
                   '150 lockstep periods of both')
        for a in answerers:
            a.answering.clear()
        got = [list(a.states) for a in answerers]
    finally:
        for a in answerers:
            a.close()
        assert node.stop(signal.SIGTERM) == 0
    assert 'Traceback' not in node.stderr
    for msgs, params in zip(got, (MonowheelParams(), other), strict=True):
        k = steps(msgs)
        assert k == list(range(0, PERIOD * len(msgs), PERIOD))  # every period, from step 0
        sim = Stepper(MonowheelModel(params), 1e-3, (0.0, 0.0, 0.0, 0.0))
        for msg in msgs:
            assert joint_state(msg) == sim.state[:4], f'step {sim.k}'
            ce, cb = policy(sim.state)
            sim.commands({'torque': ce, 'brake': cb})
            sim.run(PERIOD)


def test_a_controller_that_stops_answering_times_out_and_one_that_answers_locks_again(
        params_file: Path, tmp_path: Path) -> None:
    node = NodeProcess(DOMAIN, params_file, namespace='/lt',
                       params={'lockstep': True, 'real_time_factor': 1.0,
                               'lockstep_timeout_s': 0.3},
                       log_dir=tmp_path)
    answerer = Answerer('/lt')
    try:
        wait_until(lambda: len(answerer.states) >= 20, TIMEOUT, '20 lockstep periods')
        answerer.answering.clear()
        wait_until(lambda: 'lockstep: no answer from every controller within 0.3 s' in
                   node.stderr, TIMEOUT, 'the timeout warning')
        # Free: time goes on without answers.
        n = len(answerer.states)
        wait_until(lambda: len(answerer.states) >= n + 30, TIMEOUT, 'states while free')
        answerer.answering.set()
        wait_until(lambda: 'lockstep: every controller answered again; locked from step' in
                   node.stderr, TIMEOUT, 'locking again')
        n = len(answerer.states)
        wait_until(lambda: len(answerer.states) >= n + 20, TIMEOUT, 'locked periods')
    finally:
        answerer.close()
        assert node.stop(signal.SIGTERM) == 0
    assert 'running free until every controller answers a period again' in node.stderr
    assert 'cmd_couples 0 of 1' in node.stderr
    assert 'Traceback' not in node.stderr


def test_step_service_takes_one_period_and_is_refused_without_lockstep(
        probe: Probe, params_file: Path, tmp_path: Path) -> None:
    probe.subscribe('/st/joint_states', JointState)
    node = NodeProcess(DOMAIN, params_file, namespace='/st',
                       params={'lockstep': True, 'lockstep_timeout_s': 0.3}, log_dir=tmp_path)
    free = NodeProcess(DOMAIN, params_file, namespace='/fr', log_dir=tmp_path)
    try:
        wait_until(lambda: probe.node.count_publishers('/st/joint_states') > 0, TIMEOUT,
                   'the lockstep node')
        for expected in (PERIOD, 2 * PERIOD, 3 * PERIOD):
            response = probe.call(Trigger, '/st/sim_node/step', Trigger.Request())
            assert response.success, response.message
            assert response.message.endswith(f'(step {expected})')
        # No controller, so no answer: the world stays where ~/step left it, beyond the
        # timeout (a wait without controllers does not time out into running free).
        wait_until(lambda: steps(probe.messages('/st/joint_states'))[-1:] == [3 * PERIOD],
                   TIMEOUT, 'the state of step 30')
        time.sleep(1.0)
        assert steps(probe.messages('/st/joint_states')) == [PERIOD, 2 * PERIOD, 3 * PERIOD]
        assert 'no answer from every controller' not in node.stderr
        refused = probe.call(Trigger, '/fr/sim_node/step', Trigger.Request())
        assert not refused.success
        assert 'not in lockstep (lockstep is false)' in refused.message
    finally:
        assert node.stop(signal.SIGTERM) == 0
        assert free.stop(signal.SIGTERM) == 0
