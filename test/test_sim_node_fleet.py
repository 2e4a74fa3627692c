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
"""A world of vehicles: sim_node's own and those of ``vehicles``, stepped together.

Each vehicle, with its own file, must be bit-identical to its own offline simulation (the
same steps from its initial state, couples 0), whether it was there from the start or joined
at run time; the world has one /clock; a vehicle that leaves stops publishing and its node
leaves the graph; a vehicle file that does not fit the world is refused with one line.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
import signal
import subprocess
import sys
import time

import pytest
from rclpy.parameter import Parameter
from ros_helpers import (
    ROOT,
    TIMEOUT,
    NodeProcess,
    Probe,
    domain_id_for,
    ros_env,
    stamp_ns,
    wait_until,
)
from sensor_msgs.msg import JointState

from monowheel_sim.config import render_parameter_file
from monowheel_sim.model import MonowheelModel, MonowheelParams, simulate
from monowheel_sim.nodes.interfaces import joint_state

DOMAIN = domain_id_for(__name__)
DT = 1e-3
STEP_NS = 1_000_000
OWN = MonowheelParams()
OWN_START = {'initial_theta1': 0.4, 'initial_theta2_dot': 3.0}
B = MonowheelParams(wheel_radius=0.9, body_mass=100.0, body_inertia=9.0)
B_START = {'initial_theta1': -0.3, 'initial_theta2_dot': 1.5}
C = MonowheelParams(wheel_mass=50.0)
C_START = {'initial_theta2_dot': -2.0}


def step_of(msg: object) -> int:
    return round(stamp_ns(msg) / STEP_NS)


def initial(start: dict[str, float]) -> tuple[float, float, float, float]:
    return (start.get('initial_theta1', 0.0), start.get('initial_theta2', 0.0),
            start.get('initial_theta1_dot', 0.0), start.get('initial_theta2_dot', 0.0))


def offline(params: MonowheelParams, start: dict[str, float], steps: int) -> list[tuple]:
    """Return the vehicle alone, offline: its states at steps 0..steps from its start."""
    run = simulate(MonowheelModel(params), steps * DT, dt=DT, initial_state=initial(start))
    return [tuple(x) for x in run.state]


def vehicle_file(path: Path, params: MonowheelParams, start: dict[str, object]) -> Path:
    # cmd_timeout 0: no timeout warnings; the couples stay 0 throughout. The world's options
    # are in the file too (render_parameter_file writes them), as in a copy of the default:
    # compiled_physics false there, true in the world (a warning, the world's holds).
    path.write_text(render_parameter_file(params, options={**start, 'cmd_timeout': 0.0}),
                    encoding='utf-8')
    return path


def check_against_offline(probe: Probe, topic: str, params: MonowheelParams,
                          start: dict[str, float], joined: int = 0) -> int:
    """Every received state of ``topic`` is the offline run's at its step; return how many."""
    got = [m for m in probe.messages(topic) if step_of(m) >= joined]
    assert got, topic
    last = max(step_of(m) for m in got)
    ref = offline(params, start, last - joined)
    for msg in got:
        k = step_of(msg)
        assert joint_state(msg) == ref[k - joined][:4], f'{topic} at step {k}'
    return len(got)


@pytest.fixture(scope='module')
def probe() -> Iterator[Probe]:
    p = Probe(DOMAIN)
    yield p
    p.close()


@pytest.fixture(scope='module')
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp('fleet')
    bad = d / 'bad.yaml'  # a wheel smaller than the frame's CoG distance
    bad.write_text('/**:\n  ros__parameters:\n    wheel_radius: 0.2\n', encoding='utf-8')
    return {'own': vehicle_file(d / 'own.yaml', OWN, OWN_START),
            'b': vehicle_file(d / 'b.yaml', B, B_START),
            # A run-time world option set otherwise: the world's holds, with a warning.
            'c': vehicle_file(d / 'c.yaml', C, {**C_START, 'real_time_factor': 2.0}),
            'bad': bad}


@pytest.fixture(scope='module')
def world(probe: Probe, files: dict[str, Path], tmp_path_factory: pytest.TempPathFactory
          ) -> Iterator[NodeProcess]:
    for ns in ('/fa', '/fb', '/fc'):
        probe.subscribe(f'{ns}/joint_states', JointState)
    probe.subscribe_diagnostics('/fb')
    node = NodeProcess(DOMAIN, files['own'], namespace='/fa',
                       # The compiled step here (test_sim_node runs the CPython one).
                       params={'vehicles': [f'/fb={files["b"]}'], 'compiled_physics': True},
                       log_dir=tmp_path_factory.mktemp('logs'))
    yield node
    if node.proc.poll() is None:
        assert node.stop(signal.SIGTERM) == 0
    assert 'Traceback' not in node.stderr


def test_two_vehicles_with_their_own_files_are_each_their_offline_run(
        probe: Probe, world: NodeProcess, files: dict[str, Path]) -> None:
    wait_until(lambda: len(probe.messages('/fb/joint_states')) >= 150, TIMEOUT,
               'states of the fleet vehicle')
    wait_until(lambda: len(probe.messages('/fa/joint_states')) >= 150, TIMEOUT,
               'states of the own vehicle')
    assert check_against_offline(probe, '/fa/joint_states', OWN, OWN_START) >= 150
    assert check_against_offline(probe, '/fb/joint_states', B, B_START) >= 150
    # Stepped together: the same stamps (each sample of one has its twin in the other).
    a = {step_of(m) for m in probe.messages('/fa/joint_states')}
    b = {step_of(m) for m in probe.messages('/fb/joint_states')}
    assert len(a & b) >= 100
    # One world, one clock.
    assert probe.node.count_publishers('/clock') == 1
    assert 'vehicle /fb/sim_node from' in world.stderr
    assert (f'{files["b"]}: compiled_physics = False is a world option: the world\'s True holds '
            'for /fb/sim_node') in world.stderr
    # The fleet vehicle's diagnostics are its own (named after its node).
    diag = probe.wait_for('/fb/diagnostics')
    names = {s.name for s in diag.status}
    assert {'/fb/sim_node: commands', '/fb/sim_node: vehicle'} <= names


def test_a_vehicle_joins_and_leaves_at_run_time(probe: Probe, world: NodeProcess,
                                                files: dict[str, Path]) -> None:
    wait_until(lambda: probe.messages('/fb/joint_states'), TIMEOUT, 'the world')
    ok = probe.set_parameters('/fa/sim_node', [Parameter(
        'vehicles', Parameter.Type.STRING_ARRAY, [f'/fb={files["b"]}', f'/fc={files["c"]}'])])
    assert ok[0].successful, ok[0].reason
    wait_until(lambda: 'vehicle /fc/sim_node from' in world.stderr, TIMEOUT, 'the spawn line')
    assert (f'{files["c"]}: real_time_factor = 2.0 is a world option: the world\'s 1.0 holds '
            'for /fc/sim_node') in world.stderr
    joined = int(world.stderr.split('vehicle /fc/sim_node from', 1)[1]
                 .split('joins the world at step ', 1)[1].split()[0])
    wait_until(lambda: len(probe.messages('/fc/joint_states')) >= 100, TIMEOUT, '/fc states')
    assert check_against_offline(probe, '/fc/joint_states', C, C_START, joined) >= 100
    assert min(step_of(m) for m in probe.messages('/fc/joint_states')) >= joined
    # The others go on as they were (the same trajectories through the spawn).
    check_against_offline(probe, '/fa/joint_states', OWN, OWN_START)
    check_against_offline(probe, '/fb/joint_states', B, B_START)
    # Its own parameters, on its own node.
    got = probe.get_parameters('/fc/sim_node', ['wheel_mass'])
    assert got[0].double_value == 50.0
    # Leaving: the empty list as `ros2 param set ... vehicles "[]"` sends it (a bool array).
    ok = probe.set_parameters('/fa/sim_node', [Parameter('vehicles', Parameter.Type.BOOL_ARRAY,
                                                         [])])
    assert ok[0].successful, ok[0].reason
    wait_until(lambda: 'vehicle /fc/sim_node leaves the world' in world.stderr, TIMEOUT,
               'the kill line')
    wait_until(lambda: probe.node.count_publishers('/fc/joint_states') == 0, TIMEOUT,
               '/fc gone from the graph')
    probe.clear('/fc/joint_states')
    probe.clear('/fb/joint_states')
    n = len(probe.messages('/fa/joint_states'))
    wait_until(lambda: len(probe.messages('/fa/joint_states')) >= n + 50, TIMEOUT,
               'the own vehicle going on')
    time.sleep(0.2)
    assert probe.messages('/fc/joint_states') == []
    assert probe.messages('/fb/joint_states') == []  # /fb left with the empty list too
    check_against_offline(probe, '/fa/joint_states', OWN, OWN_START)


def test_a_vehicle_that_does_not_fit_the_world_is_refused(probe: Probe, world: NodeProcess,
                                                          files: dict[str, Path]) -> None:
    wait_until(lambda: probe.messages('/fa/joint_states'), TIMEOUT, 'the world')
    cases = [
        ([f'/fd={files["own"].parent / "missing.yaml"}'], 'missing.yaml'),
        ([f'/fd={files["bad"]}'], 'bad.yaml: '),
        ([f'/fa={files["b"]}'], "is the namespace of this node's own vehicle"),
        (['fd=x.yaml'], "'fd' is not a namespace"),
        (['/fd'], 'expected NAMESPACE=FILE'),
    ]
    for entries, words in cases:
        result, = probe.set_parameters('/fa/sim_node', [Parameter(
            'vehicles', Parameter.Type.STRING_ARRAY, entries)])
        assert not result.successful, entries
        assert words in result.reason, (words, result.reason)
    assert probe.node.count_publishers('/fd/joint_states') == 0


def test_a_bad_vehicle_file_at_start_up_is_one_line(files: dict[str, Path],
                                                    tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, '-m', 'monowheel_sim.nodes.sim_node', '--ros-args', '-r',
         '__ns:=/fx', '-p', f'vehicles:=["/fy={files["bad"]}"]'],
        cwd=ROOT, env=ros_env(DOMAIN), capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    lines = [ln for ln in done.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and 'Traceback' not in done.stderr, done.stderr
    assert lines[0].startswith(f'[FATAL] [sim_node]: invalid parameter: {files["bad"]}: ')
