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
"""The ``scene`` tool: a bag's copy with ``/tf`` and ``/robot_description`` for a 3D view.

The transforms are checked against the URDF's own kinematics (the joints' parents, children
and axes read from the rendered URDF, composed here as robot_state_publisher would), the copy
against the input message by message, and the output with rosbags' reader, which a standard
tool would use.
"""

from __future__ import annotations

from collections.abc import Iterable
import math
from pathlib import Path
import subprocess
import sys
from typing import Any
import xml.etree.ElementTree as ET

from bag_helpers import SIM_TOPICS, TYPESTORE, _stamp, sim_messages, write_bag
import numpy as np
import pytest

from monowheel_sim.config import render_parameter_file
from monowheel_sim.config.description import render_urdf
from monowheel_sim.model import MonowheelParams
from monowheel_sim.tools.scene import main

ROOT = Path(__file__).resolve().parents[1]
TOPICS = {**SIM_TOPICS, '/odom': 'nav_msgs/msg/Odometry'}


def with_odometry(messages: Iterable[tuple[str, int, Any]], radius: float = 0.75
                  ) -> Iterable[tuple[str, int, Any]]:
    """Yield the made-up run, with sim_node's odom (x = R theta2) at each joint state's stamp."""
    t = TYPESTORE.types
    for topic, stamp, msg in messages:
        yield topic, stamp, msg
        if topic == '/joint_states':
            pose = t['geometry_msgs/msg/Pose'](
                position=t['geometry_msgs/msg/Point'](x=radius * msg.position[1], y=0.0,
                                                      z=radius),
                orientation=t['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0))
            odom = t['nav_msgs/msg/Odometry'](
                header=t['std_msgs/msg/Header'](stamp=msg.header.stamp, frame_id='odom'),
                child_frame_id='base_link',
                pose=t['geometry_msgs/msg/PoseWithCovariance'](pose=pose,
                                                               covariance=np.zeros(36)),
                twist=t['geometry_msgs/msg/TwistWithCovariance'](
                    twist=t['geometry_msgs/msg/Twist'](
                        linear=t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0),
                        angular=t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)),
                    covariance=np.zeros(36)))
            yield '/odom', stamp, odom


def read(bag: Path) -> dict[str, list[tuple[int, bytes, Any]]]:
    """(bag time, raw CDR, decoded) per topic, read with rosbags' AnyReader."""
    from rosbags.highlevel import AnyReader

    out: dict[str, list[tuple[int, bytes, Any]]] = {}
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append(
                (t, bytes(raw), reader.deserialize(raw, conn.msgtype)))
    return out


def rotation_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def matrix(q: Any) -> np.ndarray:
    """Return the rotation matrix of a unit quaternion message."""
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def scene(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, '-m', 'monowheel_sim.tools.scene', *args],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)


@pytest.fixture()
def bag(tmp_path: Path) -> Path:
    path = tmp_path / 'run'
    write_bag(path, with_odometry(sim_messages(50)), topics=TOPICS)
    return path


def test_the_scene_is_the_urdfs_kinematics_of_the_recorded_joints(bag: Path,
                                                                   tmp_path: Path) -> None:
    out = tmp_path / 'scene'
    assert main([str(bag), str(out)]) == 0
    before, after = read(bag), read(out)
    # Every message of the input, unchanged, in its place; two topics more.
    assert set(after) == set(before) | {'/tf', '/robot_description'}
    for topic, messages in before.items():
        assert [(t, raw) for t, raw, _ in after[topic]] == [(t, raw) for t, raw, _ in messages]
    (t0, _, description), = after['/robot_description']
    assert t0 == min(t for messages in before.values() for t, _, _ in messages)
    assert description.data == render_urdf(MonowheelParams())
    urdf = ET.fromstring(description.data)
    tree = {j.find('child').get('link'): (j.get('name'), j.find('parent').get('link'),
                                          [float(v) for v in j.find('axis').get('xyz').split()])
            for j in urdf.findall('joint')}
    states, odoms, tfs = before['/joint_states'], before['/odom'], after['/tf']
    assert len(tfs) == len(states) == 50
    for (t_js, _, js), (_, _, odom), (t_tf, _, tf) in zip(states, odoms, tfs, strict=True):
        assert t_tf == t_js
        angle = dict(zip(js.name, js.position, strict=True))
        angle['drive_joint'] = angle['wheel_joint'] - angle['frame_joint']  # 2-joint bag
        by_child = {x.child_frame_id: x for x in tf.transforms}
        # odom -> base_link, then each URDF link from its parent: the tree is connected.
        assert set(by_child) == {'base_link'} | set(tree)
        assert by_child['base_link'].header.frame_id == 'odom'
        assert by_child['base_link'].transform.translation.x == odom.pose.pose.position.x
        for child, (joint, parent, axis) in tree.items():
            x = by_child[child]
            assert x.header.frame_id == parent and x.header.stamp == js.header.stamp
            assert axis == [0.0, 1.0, 0.0]
            np.testing.assert_allclose(matrix(x.transform.rotation), rotation_y(angle[joint]),
                                       atol=1e-15)
        # The drive turns with the wheel: frame then drive is the wheel's rotation.
        drive = matrix(by_child['frame'].transform.rotation) @ matrix(
            by_child['drive'].transform.rotation)
        np.testing.assert_allclose(drive, matrix(by_child['wheel'].transform.rotation),
                                   atol=1e-14)


def test_the_vehicle_file_and_namespace_are_the_runs(tmp_path: Path) -> None:
    params = MonowheelParams(wheel_radius=0.9)
    vehicle = tmp_path / 'big.yaml'
    # A section for /mw1's sim_node only: read as that node reads it (--namespace).
    vehicle.write_text(render_parameter_file(params, vehicle_section='/mw1/sim_node',
                                             node_name='/mw1/sim_node'), encoding='utf-8')
    messages = [(f'/mw1{topic}', stamp, msg) for topic, stamp, msg in
                with_odometry(sim_messages(5), radius=0.9)]
    bag = tmp_path / 'run'
    write_bag(bag, messages, topics={f'/mw1{k}': v for k, v in TOPICS.items()})
    out = tmp_path / 'scene'
    done = scene(str(bag), str(out), '--params', str(vehicle), '--namespace', '/mw1')
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f'scene: {bag} -> {out}: 5 /tf messages and the URDF of '
                                  f'vehicle file {vehicle}')
    urdf = ET.fromstring(read(out)['/robot_description'][0][2].data)
    tyre = urdf.find("link[@name='wheel']/visual[@name='tyre']/geometry/cylinder")
    assert float(tyre.get('radius')) == 0.9


def test_bad_inputs_are_one_line(bag: Path, tmp_path: Path) -> None:
    out = tmp_path / 'scene'
    assert scene(str(bag), str(out)).returncode == 0
    cases = [
        ((str(tmp_path / 'nothing'), str(tmp_path / 'x')), 'nothing'),
        ((str(out), str(tmp_path / 'y')), 'it has /tf already'),  # a bag with its scene
        ((str(bag), str(out)), 'exists already'),
        ((str(bag), str(tmp_path / 'z'), '--namespace', '/mw9'),
         'no /mw9/joint_states in it'),
        ((str(bag), str(tmp_path / 'w'), '--params', str(tmp_path / 'none.yaml')),
         'none.yaml'),
    ]
    for args, words in cases:
        done = scene(*args)
        lines = [ln for ln in done.stderr.splitlines() if ln.strip()]
        assert done.returncode == 2, (args, done.stderr)
        assert len(lines) == 1 and lines[0].startswith('scene: error: '), done.stderr
        assert words in lines[0], (words, lines[0])
    assert not (tmp_path / 'z').exists() and not (tmp_path / 'w').exists()


def test_a_joint_state_without_the_joints_is_skipped_and_counted(tmp_path: Path) -> None:
    t = TYPESTORE.types
    messages = list(sim_messages(3))
    odd = t['sensor_msgs/msg/JointState'](
        header=t['std_msgs/msg/Header'](stamp=_stamp(9_000_000_000), frame_id=''),
        name=['other'], position=np.array([1.0]), velocity=np.array([0.0]),
        effort=np.array([0.0]))
    bag = tmp_path / 'run'
    write_bag(bag, [*messages, ('/joint_states', 9_000_000_000, odd)])
    out = tmp_path / 'scene'
    done = scene(str(bag), str(out))
    assert done.returncode == 0, done.stderr
    assert '3 /tf messages; 3 of them without odom -> base_link' in done.stdout
    assert '1 joint states without frame_joint and wheel_joint skipped' in done.stdout
    # Without odom in the bag the joints' transforms are there, odom -> base_link is not.
    tf = read(out)['/tf'][0][2]
    assert {x.child_frame_id for x in tf.transforms} == {'wheel', 'frame', 'drive'}
