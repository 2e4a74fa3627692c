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
"""Copy a bag and add what a 3D view of the URDF needs: ``/tf`` and ``/robot_description``.

::

    scene run/bag run/bag_scene                       # the default vehicle
    scene run/bag run/bag_scene --params my_vehicle.yaml --namespace /mw1

On a full ROS install robot_state_publisher turns ``joint_states`` into ``/tf`` while the
bag is recorded, and sim_node broadcasts ``odom`` -> ``base_link``. On the PyPI install path
neither exists (no ``tf2_msgs`` or robot_state_publisher wheel), so a bag has the joint states
and the odometry but no transforms, and Foxglove's or RViz's 3D view cannot place the URDF.
This tool writes a new bag with every message of the old one unchanged, plus

- ``/tf`` (tf2_msgs/msg/TFMessage), one message per ``joint_states`` sample, stamped with its
  header stamp and written at its bag time: ``base_link`` -> ``wheel`` (theta2), ``base_link``
  -> ``frame`` (theta1), ``frame`` -> ``drive`` (theta2 - theta1), rotations about +y as
  robot_state_publisher computes them from the URDF, and, from the ``odom`` message of the
  same stamp, its ``header.frame_id`` -> ``child_frame_id`` pose (sim_node's ``/tf``);
- ``/robot_description`` (std_msgs/msg/String, offered transient local, as
  robot_state_publisher publishes it), once, at the bag's first time: the URDF of the vehicle
  (``--params``; default: the built-in vehicle, and the report line says which).

The transforms are the URDF's kinematics of the recorded joint angles: nothing is simulated
again. A bag that already has ``/tf`` or ``/robot_description`` is refused (it has its
scene). Errors (a missing or unreadable bag, no joint states, an existing output) are one
line and exit status 2. No ROS import: rosbags and mcap only.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import math
from pathlib import Path
import sys
from typing import Any

from ..config.description import (
    DRIVE_JOINT,
    DRIVE_LINK,
    FRAME_JOINT,
    FRAME_LINK,
    ROOT_LINK,
    WHEEL_JOINT,
    WHEEL_LINK,
    render_urdf,
)
from ..config.run_files import load_run_vehicle
from ..model import MonowheelParams, ParameterError
from .bagio import BagError, bag_files
from .mcapbag import BagIOError, BagWriter, McapScan, TopicSpec, topic_spec

__all__ = ['DESCRIPTION_TOPIC', 'TF_TOPIC', 'SceneError', 'add_scene', 'main']

TF_TOPIC = '/tf'
DESCRIPTION_TOPIC = '/robot_description'
TF_TYPE = 'tf2_msgs/msg/TFMessage'
STRING_TYPE = 'std_msgs/msg/String'
#: rmw's "infinite" duration, as rosbag2 writes it in the offered QoS.
_INFINITE = {'sec': 9223372036, 'nsec': 854775807}
#: The joints as the URDF hangs them: (joint, parent link, child link).
_TREE = ((WHEEL_JOINT, ROOT_LINK, WHEEL_LINK), (FRAME_JOINT, ROOT_LINK, FRAME_LINK),
         (DRIVE_JOINT, FRAME_LINK, DRIVE_LINK))


class SceneError(ValueError):
    """A bag this tool cannot add a scene to; the message names the path and the reason."""


def _qos(durability: str, depth: int) -> dict[str, Any]:
    return {'history': 'keep_last', 'depth': depth, 'reliability': 'reliable',
            'durability': durability, 'deadline': _INFINITE, 'lifespan': _INFINITE,
            'liveliness': 'automatic', 'liveliness_lease_duration': _INFINITE,
            'avoid_ros_namespace_conventions': False}


def _topic(name: str, namespace: str) -> str:
    return f'{namespace.rstrip("/")}/{name}' if namespace.strip('/') else f'/{name}'


def add_scene(bag: Path, out: Path, params: MonowheelParams, *, namespace: str = '',
              source: str | None = None) -> dict[str, int]:
    """Write ``out``: ``bag``'s messages and the scene (module docstring); return the counts.

    ``namespace`` is the vehicle's (its ``joint_states`` and ``odom`` topics); ``source``
    names the vehicle file in the URDF's header comment. Raises :class:`SceneError`.
    """
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_KILTED)
    types = store.types
    joints_topic, odom_topic = _topic('joint_states', namespace), _topic('odom', namespace)
    try:
        files = bag_files(bag)
    except BagError as exc:
        raise SceneError(str(exc)) from None
    if not files or any(f.suffix != '.mcap' for f in files):
        msg = f'{bag}: not an MCAP bag (the scene is written for MCAP bags, as record writes)'
        raise SceneError(msg)
    # Read everything first: the output holds the input's messages in its order.
    specs: dict[str, TopicSpec] = {}
    records: list[tuple[str, int, int, bytes]] = []
    try:
        for path in files:
            for channel, schema, message in McapScan(path).messages():
                specs.setdefault(channel.topic, topic_spec(channel, schema))
                records.append((channel.topic, message.log_time, message.publish_time,
                                bytes(message.data)))
    except BagIOError as exc:
        raise SceneError(str(exc)) from None
    for taken in (TF_TOPIC, DESCRIPTION_TOPIC):
        if taken in specs:
            msg = f'{bag}: it has {taken} already (recorded with its scene); nothing to add'
            raise SceneError(msg)
    if joints_topic not in specs:
        names = ', '.join(sorted(specs)) or 'none'
        msg = f'{bag}: no {joints_topic} in it (topics: {names}); see --namespace'
        raise SceneError(msg)
    if not records:
        msg = f'{bag}: no messages'
        raise SceneError(msg)

    odom_at: dict[int, Any] = {}  # header stamp [ns] -> odom message
    for topic, _, _, data in records:
        if topic == odom_topic:
            m: Any = store.deserialize_cdr(data, specs[topic].msgtype)
            odom_at[m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec] = m

    def transform(stamp: Any, parent: str, child: str, translation: Any, rotation: Any) -> Any:
        return types['geometry_msgs/msg/TransformStamped'](
            header=types['std_msgs/msg/Header'](stamp=stamp, frame_id=parent),
            child_frame_id=child,
            transform=types['geometry_msgs/msg/Transform'](translation=translation,
                                                           rotation=rotation))

    vector, quaternion = types['geometry_msgs/msg/Vector3'], types['geometry_msgs/msg/Quaternion']
    origin = vector(x=0.0, y=0.0, z=0.0)

    counts = {TF_TOPIC: 0, DESCRIPTION_TOPIC: 0, 'skipped': 0, 'without_odom': 0}

    def tf_of(joints: Any) -> Any | None:
        names = list(joints.name)
        angles: dict[str, float] = {}
        for joint in (WHEEL_JOINT, FRAME_JOINT):
            if joint not in names:
                return None
            angles[joint] = float(joints.position[names.index(joint)])
        # The drive's angle is theta2 - theta1 whether or not the bag carries drive_joint.
        angles[DRIVE_JOINT] = angles[WHEEL_JOINT] - angles[FRAME_JOINT]
        stamp = joints.header.stamp
        out = []
        odom = odom_at.get(stamp.sec * 1_000_000_000 + stamp.nanosec)
        if odom is None:
            counts['without_odom'] += 1  # its vehicle is placed at the last odom pose
        else:
            p = odom.pose.pose.position
            out.append(transform(stamp, odom.header.frame_id, odom.child_frame_id,
                                 vector(x=p.x, y=p.y, z=p.z), odom.pose.pose.orientation))
        for joint, parent, child in _TREE:
            half = 0.5 * angles[joint]  # rotation about +y
            out.append(transform(stamp, parent, child, origin,
                                 quaternion(x=0.0, y=math.sin(half), z=0.0, w=math.cos(half))))
        return types[TF_TYPE](transforms=out)

    try:
        writer = BagWriter(out, library='monowheel_sim scene')
    except BagIOError as exc:
        raise SceneError(str(exc)) from None
    try:
        for spec in specs.values():
            writer.add_topic(spec)
        for name, msgtype, qos in ((TF_TOPIC, TF_TYPE, _qos('volatile', 100)),
                                   (DESCRIPTION_TOPIC, STRING_TYPE,
                                    _qos('transient_local', 1))):
            msgdef, _ = store.generate_msgdef(msgtype, ros_version=2)
            writer.add_topic(TopicSpec(name, msgtype, msgdef, store.hash_rihs01(msgtype),
                                       (qos,)))
        first = min(r[1] for r in records)
        urdf = render_urdf(params, source=source)
        writer.write(DESCRIPTION_TOPIC, first,
                     bytes(store.serialize_cdr(types[STRING_TYPE](data=urdf), STRING_TYPE)))
        counts[DESCRIPTION_TOPIC] += 1
        for topic, log_time, publish_time, data in records:
            writer.write(topic, log_time, data, publish_time)
            if topic != joints_topic:
                continue
            tf = tf_of(store.deserialize_cdr(data, specs[topic].msgtype))
            if tf is None:
                counts['skipped'] += 1
                continue
            writer.write(TF_TOPIC, log_time, bytes(store.serialize_cdr(tf, TF_TYPE)),
                         publish_time)
            counts[TF_TOPIC] += 1
        writer.close()
    except BagIOError as exc:
        writer.abort()
        raise SceneError(str(exc)) from None
    return counts


def build_parser() -> argparse.ArgumentParser:
    """Return the command-line parser of ``scene``."""
    parser = argparse.ArgumentParser(
        prog='scene', description='Copy a bag and add /tf and /robot_description (the URDF), '
        'so that a 3D view shows the vehicle (module docstring: monowheel_sim.tools.scene).')
    parser.add_argument('bag', type=Path, help='the bag (directory or .mcap file) to read')
    parser.add_argument('out', type=Path, help='the new bag directory (must not exist)')
    parser.add_argument('--params', type=Path, default=None,
                        help='vehicle parameter file of the run (default: the built-in vehicle)')
    parser.add_argument('--node-name', default=None,
                        help='node whose section of --params to read (default: '
                        'NAMESPACE/sim_node, the vehicle\'s sim_node)')
    parser.add_argument('--namespace', default='',
                        help="the vehicle's namespace in the bag, e.g. /mw1 (default: none)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns 0, or 2 for a bad bag, parameter file or output."""
    args = build_parser().parse_args(argv)
    try:
        if args.params is not None:
            # Read as the vehicle's sim_node read it: in its namespace, unless told otherwise.
            node = args.node_name or f'{args.namespace.rstrip("/")}/sim_node'
            params = load_run_vehicle(args.params, node)
            vehicle, source = f'vehicle file {args.params}', str(args.params)
        else:
            params, vehicle, source = MonowheelParams(), 'the built-in default vehicle', None
        counts = add_scene(args.bag, args.out, params, namespace=args.namespace,
                           source=source)
    except (SceneError, ParameterError, ValueError) as exc:
        print(f'scene: error: {exc}', file=sys.stderr)
        return 2
    skipped = (f'; {counts["skipped"]} joint states without frame_joint and wheel_joint '
               'skipped' if counts['skipped'] else '')
    without = (f'; {counts["without_odom"]} of them without odom -> base_link (no odom '
               'sample of their stamp in the bag)' if counts['without_odom'] else '')
    print(f'scene: {args.bag} -> {args.out}: {counts[TF_TOPIC]} /tf messages{without} and the '
          f'URDF of {vehicle} on /robot_description{skipped}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
