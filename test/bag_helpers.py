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
"""Write small rosbag2 bags (no ROS needed), in the layouts other tools use.

``ros2 bag record`` on a full ROS install writes ``<dir>/metadata.yaml`` and
``<dir>/<dir>_0.mcap`` (split files ``_1``, ...; or ``.db3``); the rosbags writer writes
``<dir>/<dir>.mcap``. :func:`write_bag` produces either with rosbags; :func:`write_record_bag`
writes with the ``record`` tool's own writer, with separate publish times.
"""

from __future__ import annotations

from collections.abc import Iterable
import math
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
import yaml

from monowheel_sim.tools.mcapbag import BagWriter, TopicSpec

TYPESTORE = get_typestore(Stores.ROS2_KILTED)
SIM_TOPICS = {
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/contact_wrench': 'geometry_msgs/msg/WrenchStamped',
    '/cmd_torque': 'std_msgs/msg/Float64',
    '/cmd_brake': 'std_msgs/msg/Float64',
}


def _stamp(t_ns: int) -> Any:
    time = TYPESTORE.types['builtin_interfaces/msg/Time']
    return time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)


def sim_messages(n: int = 200, dt_ns: int = 10_000_000) -> Iterable[tuple[str, int, Any]]:
    """(topic, stamp, message) of a made-up pull-away: n samples of each sim topic."""
    t = TYPESTORE.types
    header = t['std_msgs/msg/Header']
    for k in range(n):
        stamp = 5_000_000_000 + k * dt_ns
        w2 = 0.05 * k
        js = t['sensor_msgs/msg/JointState'](
            header=header(stamp=_stamp(stamp), frame_id=''),
            name=['frame_joint', 'wheel_joint'],
            position=np.array([-0.1 * math.sin(0.1 * k), 0.01 * k * w2]),
            velocity=np.array([0.0, w2]), effort=np.zeros(2))
        vec = t['geometry_msgs/msg/Vector3']
        wrench = t['geometry_msgs/msg/WrenchStamped'](
            header=header(stamp=_stamp(stamp), frame_id='contact'),
            wrench=t['geometry_msgs/msg/Wrench'](force=vec(x=20.0, y=0.0, z=1500.0),
                                                 torque=vec(x=0.0, y=-1.0, z=0.0)))
        yield '/joint_states', stamp, js
        yield '/contact_wrench', stamp, wrench
        if k % 10 == 0:
            yield '/cmd_torque', stamp, t['std_msgs/msg/Float64'](data=2.0)
            yield '/cmd_brake', stamp, t['std_msgs/msg/Float64'](data=0.0)


def write_bag(path: Path, messages: Iterable[tuple[str, int, Any]], *,
              topics: dict[str, str] | None = None, storage: str = 'mcap',
              ros2_layout: bool = False, metadata: bool = True) -> Path:
    """Write ``messages`` into a bag at ``path``; returns the storage file.

    ``ros2_layout`` renames the file to ``<dir>_0.<ext>`` as ``ros2 bag record`` names it (and
    fixes metadata.yaml); ``metadata=False`` deletes metadata.yaml afterwards.
    """
    topics = topics or SIM_TOPICS
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        conns = {name: writer.add_connection(name, typ, typestore=TYPESTORE)
                 for name, typ in topics.items()}
        for topic, stamp, msg in messages:
            writer.write(conns[topic], stamp, TYPESTORE.serialize_cdr(msg, topics[topic]))
    ext = '.mcap' if storage == 'mcap' else '.db3'
    file = path / f'{path.name}{ext}'
    if ros2_layout:
        new = path / f'{path.name}_0{ext}'
        file.rename(new)
        meta_path = path / 'metadata.yaml'
        meta = yaml.safe_load(meta_path.read_text())
        info = meta['rosbag2_bagfile_information']
        info['relative_file_paths'] = [new.name]
        info['files'][0]['path'] = new.name
        info['ros_distro'] = 'jazzy'
        meta_path.write_text(yaml.safe_dump(meta))
        file = new
    if not metadata:
        (path / 'metadata.yaml').unlink()
    return file


def topic_spec(name: str, msgtype: str) -> TopicSpec:
    """Return a TopicSpec as ``record`` makes it (definition and hash from the typestore)."""
    msgdef, _ = TYPESTORE.generate_msgdef(msgtype, ros_version=2)
    qos = {'history': 'system_default', 'depth': 0, 'reliability': 'reliable',
           'durability': 'volatile', 'deadline': {'sec': 0, 'nsec': 0},
           'lifespan': {'sec': 0, 'nsec': 0}, 'liveliness': 'automatic',
           'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
           'avoid_ros_namespace_conventions': False}
    return TopicSpec(name, msgtype, msgdef, TYPESTORE.hash_rihs01(msgtype), (qos,))


def write_record_bag(path: Path, messages: Iterable[tuple[str, int, int, Any]], *,
                     topics: dict[str, str] | None = None, flush_every: int = 0) -> BagWriter:
    """Write (topic, bag time, publish time, message) with ``record``'s writer; closed.

    ``flush_every`` > 0 flushes after that many messages (a chunk each), as the recorder does
    every flush period.
    """
    topics = topics or SIM_TOPICS
    writer = BagWriter(path, ros_distro='kilted')
    for name, typ in topics.items():
        writer.add_topic(topic_spec(name, typ))
    for k, (topic, stamp, publish, msg) in enumerate(messages, 1):
        writer.write(topic, stamp, bytes(TYPESTORE.serialize_cdr(msg, topics[topic])), publish)
        if flush_every and k % flush_every == 0:
            writer.flush()
    writer.close()
    return writer
