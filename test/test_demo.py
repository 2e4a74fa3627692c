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
"""The main job: ``demo`` runs sim_node + controller_node and leaves a bag, a PNG and a summary.

Runs the command as a user would (its own process), with a short profile to keep the test
quick; the environment gives it this module's domain id and localhost discovery.
"""

from __future__ import annotations

import json
from pathlib import Path
import re
import subprocess
import sys
from typing import Any
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from ros_helpers import ROOT, domain_id_for, ros_env

DOMAIN = domain_id_for(__name__)


def run_demo(*args: str, timeout: float = 240.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, '-m', 'monowheel_sim.tools.demo', *args], cwd=ROOT,
                          env=ros_env(DOMAIN), capture_output=True, text=True, timeout=timeout,
                          check=False)


def test_demo_writes_a_readable_bag_a_png_and_a_summary(tmp_path: Path) -> None:
    import matplotlib.image
    from rclpy.serialization import deserialize_message
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    from sensor_msgs.msg import JointState

    out = tmp_path / 'run'
    # At 2x real time: a free-running loop at the default 3x left the controller outpaced
    # (coasting, as it must, and saying so) for much of the run in 2 of 4 runs on a 2-core
    # machine with a load average of 3 (2026-12-22, the code before issue 11's controller
    # too), and this test is about the bag and the summary, not about keeping up.
    done = run_demo('--out', str(out), '--profile', '0:0, 0.5:6, 7:0', '--duration', '11',
                    '--real-time-factor', '2')
    assert done.returncode == 0, done.stderr
    assert f'run directory: {out}' in done.stdout
    for row in ('top speed', 'distance', 'peak frame angle', 'peak slip margin',
                'energy used (engine)', 'tyre contact', 'peak slip speed',
                'controller traction'):
        assert row in done.stdout
    assert (out / 'summary.txt').read_text().splitlines()[0].startswith('sim time')
    assert summary_value(out, 'sim time') <= 11.0  # the run, not what came after it

    typestore = get_typestore(Stores.ROS2_KILTED)
    counts: dict[str, int] = {}
    checked = 0
    with Reader(out / 'bag') as reader:
        assert [p.suffix for p in (out / 'bag').iterdir() if p.suffix != '.yaml'] == ['.mcap']
        for conn, _, raw in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            if conn.topic == '/joint_states' and checked < 20:
                # rosbags and rclpy decode the same bytes to the same message (the raw CDR
                # may differ in its padding, which rclpy leaves uninitialised).
                ours = typestore.deserialize_cdr(raw, conn.msgtype)
                theirs = deserialize_message(bytes(raw), JointState)
                assert list(ours.name) == list(theirs.name)
                assert list(ours.position) == list(theirs.position)
                assert list(ours.velocity) == list(theirs.velocity)
                assert (ours.header.stamp.sec, ours.header.stamp.nanosec) == (
                    theirs.header.stamp.sec, theirs.header.stamp.nanosec)
                checked += 1
    for topic in ('/cmd_vel', '/cmd_torque', '/cmd_brake', '/joint_states', '/odom',
                  '/contact_wrench', '/tyre_contact', '/diagnostics', '/clock'):
        assert counts.get(topic, 0) > 0, (topic, counts)
    # 100 Hz over 11 s of sim time at 2x real time; the recorder only joins after discovery,
    # and on a loaded 2-core machine a reliable keep-last-10 stream can drop samples when the
    # recording process is starved: demand a substantial share, not all.
    assert counts['/joint_states'] > 200
    check_every_schema_decodes_with_the_mcap_library(out / 'bag', counts)
    image = matplotlib.image.imread(out / 'demo.png')
    assert image.shape[0] > 500 and image.shape[1] > 500
    check_summary_against_header_stamps(out)
    check_the_tyre_rows_against_the_bag(out)
    check_the_foxglove_layout_reads_the_bag(out / 'scene')  # the bag, /tf and the URDF


def check_the_tyre_rows_against_the_bag(run: Path) -> None:
    """Check the summary's tyre rows against the bag's tyre_contact and odom.

    Independently of the demo's code: the sim's contact-mode codes (rosbags' AnyReader) and
    the slip speed from odom's twist against R * wheel_joint's rate, paired by header stamp.
    On the default road (mu 0.9) the profile's tyre rolls throughout: every code 0, every slip
    speed exactly 0, and the controller saw no skid.
    """
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from monowheel_sim.config import SIM_NODE_OPTION_NAMES, load_vehicle
    from monowheel_sim.config.controller import CONTROLLER_OPTION_NAMES

    r = load_vehicle(ROOT / 'config' / 'monowheel.yaml',
                     other_keys=CONTROLLER_OPTION_NAMES + SIM_NODE_OPTION_NAMES).wheel_radius
    codes: list[float] = []
    odom: dict[int, float] = {}
    wheel: dict[int, float] = {}
    with AnyReader([run / 'bag'], default_typestore=get_typestore(Stores.ROS2_KILTED)) as reader:
        conns = [c for c in reader.connections
                 if c.topic in ('/tyre_contact', '/odom', '/joint_states')]
        for conn, _, raw in reader.messages(connections=conns):
            m: Any = reader.deserialize(raw, conn.msgtype)
            ns = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
            if conn.topic == '/tyre_contact':
                codes.append(m.position[list(m.name).index('tyre_contact_mode')])
            elif conn.topic == '/odom':
                odom[ns] = m.twist.twist.linear.x
            else:
                wheel[ns] = r * m.velocity[list(m.name).index('wheel_joint')]
    paired = [odom[ns] - wheel[ns] for ns in odom.keys() & wheel.keys()]
    assert codes and set(codes) == {0.0}
    assert len(paired) > 200 and max(abs(u) for u in paired) == 0.0
    rows = dict(line.split('  ', 1) for line in (run / 'summary.txt').read_text().splitlines()
                if '  ' in line)
    assert rows['tyre contact'].strip().startswith('rolled throughout'), rows['tyre contact']
    assert 'tyre_contact' in rows['tyre contact']  # names its source
    assert rows['peak slip speed'].strip().startswith('0.000 m/s')
    assert rows['controller traction'].strip().startswith('saw 0 skids, 0 wheel-spins, 0 flights')


def check_every_schema_decodes_with_the_mcap_library(bag: Path, counts: dict[str, int]
                                                    ) -> None:
    """Every message of every channel decodes with the mcap library's ROS 2 decoder.

    mcap-ros2-support parses each channel's ros2msg schema (the message definition with its
    dependencies) and decodes the CDR with it alone, as Foxglove and other MCAP tools do, with
    no ROS type store: the bag is self-describing.
    """
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    (file,) = bag.glob('*.mcap')
    decoded: dict[str, int] = {}
    with file.open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, _message, msg in reader.iter_decoded_messages():
            assert schema is not None and schema.encoding == 'ros2msg', channel.topic
            assert channel.message_encoding == 'cdr'
            decoded[channel.topic] = decoded.get(channel.topic, 0) + 1
            if channel.topic == '/powertrain_states':
                assert list(msg.name) == ['engine', 'drivetrain', 'brake']
            elif channel.topic == '/joint_states':
                assert list(msg.name) == ['frame_joint', 'wheel_joint', 'drive_joint']
    assert decoded == counts


def summary_value(run: Path, row: str) -> float:
    for line in (run / 'summary.txt').read_text().splitlines():
        if line.startswith(row):
            return float(line[len(row):].split()[0])
    msg = f'no row {row!r} in the summary'
    raise AssertionError(msg)


def check_summary_against_header_stamps(run: Path) -> None:
    """Check the summary's distance and engine energy against the header-stamped series.

    Independently of the demo's code: joint_states decoded with rosbags' AnyReader and
    ordered by their header stamps; the distance from the wheel angle, the engine's energy
    from the sim's own account of what the engine did (powertrain_states: the engine's couple
    times its speed), integrated with the header-stamp steps as the summary does (positive
    power only). Bag receive stamps are
    not used: the demo's figures must not depend on how late the recorder took a message.
    """
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from monowheel_sim.config import SIM_NODE_OPTION_NAMES, load_vehicle
    from monowheel_sim.config.controller import CONTROLLER_OPTION_NAMES

    params = load_vehicle(ROOT / 'config' / 'monowheel.yaml',
                          other_keys=CONTROLLER_OPTION_NAMES + SIM_NODE_OPTION_NAMES)
    typestore = get_typestore(Stores.ROS2_KILTED)
    rows = []
    engine: dict[int, float] = {}  # stamp -> engine power Ce * engine speed [W]
    with AnyReader([run / 'bag'], default_typestore=typestore) as reader:
        conns = [c for c in reader.connections
                 if c.topic in ('/joint_states', '/powertrain_states')]
        for conn, _bag_time, raw in reader.messages(connections=conns):
            m: Any = reader.deserialize(raw, conn.msgtype)
            ns = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
            if conn.topic == '/powertrain_states':
                e = list(m.name).index('engine')
                engine[ns] = m.effort[e] * m.velocity[e]
                continue
            j = list(m.name).index('wheel_joint')
            rows.append((ns, m.position[j]))
    facts = json.loads((run / 'run.json').read_text())
    end = facts['t0_ns'] + round(facts['duration'] * 1e9)  # the summary is of the run only
    rows = sorted(r for r in rows if r[0] <= end)
    t = np.array([r[0] for r in rows]) * 1e-9
    theta2 = np.array([r[1] for r in rows])
    # The engine's shaft power, as the sim reports it: each state has its powertrain sample
    # (one stamp per publish boundary) unless it was lost before the bag; then the sample
    # before holds, and the summary must have counted the loss.
    lost = [r[0] for r in rows if r[0] not in engine
            and min(engine) <= r[0] <= max(engine)]
    assert len(lost) <= 0.01 * len(rows), f'{len(lost)} of {len(rows)} powertrain samples lost'
    stamps = sorted(engine)
    held_stamp = [stamps[max(0, int(np.searchsorted(stamps, r[0], side='right')) - 1)]
                  for r in rows]
    power = np.clip(np.array([engine[s] for s in held_stamp]), 0.0, None)
    row = (run / 'summary.txt').read_text().split('state samples missing', 1)[1].splitlines()[0]
    counted = re.search(r'powertrain_states (\d+)', row.split('(')[0])
    assert (int(counted.group(1)) if counted else 0) >= len(lost), row
    energy_kj = float(np.sum(power * np.diff(t, prepend=t[0]))) / 1e3
    distance = params.wheel_radius * float(theta2[-1] - theta2[0])
    assert energy_kj > 1.0 and distance > 10.0  # the profile drives the vehicle
    assert summary_value(run, 'distance') == pytest.approx(distance, abs=0.051)
    assert summary_value(run, 'energy used (engine)') == pytest.approx(
        energy_kj, rel=0.01, abs=0.051)


def test_demo_help_and_bad_arguments(tmp_path: Path) -> None:
    done = run_demo('--help', timeout=60)
    assert done.returncode == 0
    assert '--profile' in done.stdout and '--params' in done.stdout
    done = run_demo('--profile', '1:x', '--out', str(tmp_path / 'r'), timeout=60)
    assert done.returncode == 2
    assert "profile item '1:x': TIME and SPEED must be numbers" in done.stderr


def test_an_unwritable_run_directory_is_one_line(tmp_path: Path) -> None:
    blocker = tmp_path / 'file'
    blocker.write_text('x', encoding='utf-8')
    done = subprocess.run([sys.executable, '-m', 'monowheel_sim.tools.demo', '--out',
                           str(blocker / 'run')], env=ros_env(domain_id_for(__name__)),
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert done.returncode == 2
    lines = [ln for ln in done.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and 'Traceback' not in done.stderr, done.stderr
    assert lines[0].startswith('demo: cannot create the run directory: Not a directory')


def decoded_run(run: Path) -> dict[str, list[Any]]:
    """Return the run's messages per topic, decoded, in bag order (rosbags' AnyReader).

    Up to the run's end by header stamp; unstamped commands (one per state) as many as there
    are joint_states. Not /clock (best effort: a sample may be lost on the way to the
    recorder) and not /diagnostics (wall-clock measurements by definition).
    """
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    facts = json.loads((run / 'run.json').read_text())
    end = facts['t0_ns'] + round(facts['duration'] * 1e9)
    topics: dict[str, list[Any]] = {}
    with AnyReader([run / 'bag'], default_typestore=get_typestore(Stores.ROS2_KILTED)) as reader:
        conns = [c for c in reader.connections if c.topic not in ('/clock', '/diagnostics')]
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            header = getattr(msg, 'header', None)
            if header is None or header.stamp.sec * 1_000_000_000 + header.stamp.nanosec <= end:
                topics.setdefault(conn.topic, []).append(msg)
    n = len(topics['/joint_states'])
    return {topic: msgs[:n] for topic, msgs in topics.items()}


def test_two_lockstep_runs_give_the_same_bag_and_summary(tmp_path: Path) -> None:
    runs = [tmp_path / 'a', tmp_path / 'b']
    for run in runs:
        done = run_demo('--lockstep', '--out', str(run), '--profile', '0:0, 0.5:6, 2:0',
                        '--duration', '3')
        assert done.returncode == 0, done.stderr
    a, b = (decoded_run(run) for run in runs)
    assert set(a) == set(b) >= {'/joint_states', '/powertrain_states', '/odom', '/cmd_vel',
                                '/cmd_torque', '/cmd_brake', '/contact_wrench'}
    assert len(a['/joint_states']) == 301  # every period of the 3 s, the state at 0 s included
    for topic in a:
        assert len(a[topic]) == len(b[topic]), topic
        # Decoded messages compared field by field (never bytes: rclpy leaves CDR padding).
        assert [repr(m) for m in a[topic]] == [repr(m) for m in b[topic]], topic
    wall_rows = ('wall time (loop)', 'bag', 'figure', 'scene')  # wall-clock facts and paths

    def rows(run: Path) -> list[str]:
        return [line for line in (run / 'summary.txt').read_text().splitlines()
                if not line.startswith(wall_rows)]

    assert rows(runs[0]) == rows(runs[1])
    assert any(line.startswith('supervisor interventions') for line in rows(runs[0]))


def check_the_foxglove_layout_reads_the_bag(bag: Path) -> None:
    """Every plotted path of foxglove/monowheel_layout.json is a number in the demo's bag.

    Resolved as Foxglove's message paths are (``/topic.field.sub[i]``) on the first message of
    each topic, decoded with rosbags; the layout's panels and its tree name each other. (Not
    loaded in Foxglove itself: there is none in this environment.)
    """
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    layout = json.loads((ROOT / 'foxglove' / 'monowheel_layout.json').read_text())
    panels = set(layout['configById'])

    def leaves(node: Any) -> set[str]:
        return {node} if isinstance(node, str) else leaves(node['first']) | leaves(node['second'])

    assert leaves(layout['layout']) == panels
    paths = [p['value'] for k, v in layout['configById'].items() if k.startswith('Plot!')
             for p in v['paths']]
    assert len(paths) >= 8
    first: dict[str, Any] = {}
    tfs: list[Any] = []
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_KILTED)) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic not in first or conn.topic == '/tf':
                msg = reader.deserialize(raw, conn.msgtype)
                first.setdefault(conn.topic, msg)
                if conn.topic == '/tf':
                    tfs.append(msg)
    for path in paths:
        topic, _, fields = path.partition('.')
        value: Any = first[topic]
        for part in fields.split('.'):
            name, index = re.fullmatch(r'([a-z_]+)(?:\[(\d+)\])?', part).groups()
            value = getattr(value, name)
            if index is not None:
                value = value[int(index)]
        assert isinstance(float(value), float), path
    scene = layout['configById']['3D!scene']
    assert '/markers' in scene['topics']
    # The URDF layer reads the URDF that the bag carries; /tf places each of its links.
    urdf_layer, = (v for v in scene['layers'].values() if v['layerId'] == 'foxglove.Urdf')
    urdf = ET.fromstring(first[urdf_layer['topic']].data)
    links = {el.get('name') for el in urdf.findall('link')}
    children = {x.child_frame_id: x.header.frame_id for tf in tfs for x in tf.transforms}
    assert set(children) == links  # base_link from odom (followTf), the rest from the joints
    assert children['base_link'] == scene['followTf'] == 'odom'
    # odom -> base_link comes from the odom sample of the state's stamp: only a state whose
    # odom sample was lost on the way to the bag lacks it.
    without_odom = [tf for tf in tfs if 'base_link' not in {x.child_frame_id
                                                            for x in tf.transforms}]
    assert len(without_odom) <= 0.01 * len(tfs), f'{len(without_odom)} of {len(tfs)}'
