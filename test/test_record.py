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
"""``record``: complete bags on SIGINT/SIGTERM, a readable prefix after kill -9, and our reader.

The ROS tests run ``record`` as a user would (its own process) against a test-side publisher
that sends numbered messages and waits until the recorder has acknowledged every one of them
(``wait_for_all_acked``): what was acknowledged must be in the bag, exactly once and in order.
The reader tests need no ROS: bags written with rosbags in the layouts ``ros2 bag record``
produces, and MCAP files cut short at every chunk boundary and inside chunks.
"""

from __future__ import annotations

from pathlib import Path
import shutil
import signal
import subprocess
import sys

from bag_helpers import TYPESTORE, sim_messages, write_bag
import pytest
from ros_helpers import ROOT, TIMEOUT, Probe, domain_id_for, ros_env, wait_until
import yaml

from monowheel_sim.tools.bagio import BagError, decoder, read_messages, scan_mcap

DOMAIN = domain_id_for(__name__)
CLOCK0_NS = 1_000 * 1_000_000_000  # the test's sim time starts at 1000 s


# ---------------------------------------------------------------------------- helpers


class Recorder:
    """``record`` in a child process."""

    def __init__(self, tmp_path: Path, bag: Path, *args: str) -> None:
        self.log = (tmp_path / 'record.log').open('wb')
        self.proc = subprocess.Popen(
            [sys.executable, '-m', 'monowheel_sim.tools.record', '--out', str(bag),
             '--flush-period', '0.2', *args],
            cwd=ROOT, env=ros_env(DOMAIN), stdout=self.log, stderr=subprocess.STDOUT)
        self.log_path = tmp_path / 'record.log'

    def stop(self, sig: int) -> int:
        self.proc.send_signal(sig)
        try:
            return self.proc.wait(TIMEOUT)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait(TIMEOUT)
            self.log.close()

    @property
    def output(self) -> str:
        return self.log_path.read_text(errors='replace')


class Source:
    """Test-side publishers: /clock (best effort) and two reliable numbered streams."""

    def __init__(self) -> None:
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import Float64

        self.probe = Probe(DOMAIN, 'source')
        node = self.probe.node
        self.clock = node.create_publisher(
            Clock, '/clock', QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        self.torque = node.create_publisher(Float64, 'cmd_torque', QoSProfile(depth=1000))
        self.brake = node.create_publisher(Float64, 'cmd_brake', QoSProfile(depth=1000))
        self.sent = 0
        self._clock_cls, self._float = Clock, Float64

    def wait_for_recorder(self, recorder: Recorder) -> None:
        def matched() -> bool:
            if recorder.proc.poll() is not None:
                msg = f'record exited early:\n{recorder.output}'
                raise AssertionError(msg)
            self.tick_clock()
            return (self.torque.get_subscription_count() > 0
                    and self.brake.get_subscription_count() > 0)
        wait_until(matched, TIMEOUT, 'record subscribed to cmd_torque and cmd_brake')

    def tick_clock(self) -> None:
        from builtin_interfaces.msg import Time
        t = CLOCK0_NS + self.sent * 1_000_000
        self.clock.publish(self._clock_cls(clock=Time(sec=t // 1_000_000_000,
                                                      nanosec=t % 1_000_000_000)))

    def send(self, n: int) -> None:
        """Publish n numbered messages on both streams; wait until all are acknowledged."""
        from rclpy.duration import Duration
        for _ in range(n):
            self.tick_clock()
            self.torque.publish(self._float(data=float(self.sent)))
            self.brake.publish(self._float(data=float(self.sent)))
            self.sent += 1
        for pub in (self.torque, self.brake):
            assert pub.wait_for_all_acked(Duration(seconds=TIMEOUT))

    def close(self) -> None:
        self.probe.close()


def values(bag: Path, topic: str) -> list[float]:
    messages = read_messages(bag)
    decode = decoder(messages)
    return [decode(m).data for m in messages if m.topic == topic]


@pytest.fixture
def source():
    s = Source()
    yield s
    s.close()


# ---------------------------------------------------------------------------- ROS: signals


@pytest.mark.parametrize(('sig', 'storage'), [(signal.SIGINT, 'mcap'),
                                              (signal.SIGTERM, 'sqlite3')])
def test_signal_closes_a_complete_bag(tmp_path: Path, source: Source, sig: int,
                                      storage: str) -> None:
    from rosbags.rosbag2 import Reader

    bag = tmp_path / 'bag'
    # auto clock: sim time once a /clock publisher is discovered (waiting up to 30 s for it)
    rec = Recorder(tmp_path, bag, '--storage', storage, '--clock-wait', '30')
    source.wait_for_recorder(rec)
    source.send(150)
    source.send(150)
    assert rec.stop(sig) == 0, rec.output
    assert 'record: wrote' in rec.output
    assert 'sim time' in rec.output, rec.output

    # The bag is complete: metadata.yaml (format 9) and a storage file rosbags reads directly.
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9
    assert meta['storage_identifier'] == storage
    topics = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    assert topics['/cmd_torque']['message_count'] == 300
    assert topics['/cmd_brake']['message_count'] == 300
    qos = topics['/cmd_torque']['topic_metadata']['offered_qos_profiles']
    assert isinstance(qos, list) and qos[0]['reliability'] == 'reliable'
    assert qos[0]['durability'] == 'volatile'
    assert qos[0]['history'] == 'system_default'  # unknown: history is not on the wire
    clock_qos = topics['/clock']['topic_metadata']['offered_qos_profiles']
    assert clock_qos[0]['reliability'] == 'best_effort'
    assert topics['/cmd_torque']['topic_metadata']['type_description_hash'].startswith('RIHS01_')
    with Reader(bag) as reader:
        counts: dict[str, int] = {}
        stamps = []
        for conn, stamp, raw in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            if conn.topic == '/cmd_torque':
                stamps.append(stamp)
                TYPESTORE.deserialize_cdr(raw, conn.msgtype)
        assert conn.msgdef.data  # the message definitions are stored
    assert counts['/cmd_torque'] == counts['/cmd_brake'] == 300
    # Every acknowledged message, once and in order; stamps in sim time (the test's /clock).
    assert values(bag, '/cmd_torque') == [float(k) for k in range(300)]
    assert values(bag, '/cmd_brake') == [float(k) for k in range(300)]
    assert all(CLOCK0_NS <= s <= CLOCK0_NS + 300 * 1_000_000 for s in stamps)
    assert stamps == sorted(stamps)


def test_kill_9_leaves_everything_flushed_readable(tmp_path: Path, source: Source) -> None:
    from rosbags.rosbag2 import Reader, ReaderError

    bag = tmp_path / 'bag'
    rec = Recorder(tmp_path, bag)
    source.wait_for_recorder(rec)
    source.send(200)
    # Written through within one flush period: our reader sees it while the recorder runs.
    wait_until(lambda: len(values(bag, '/cmd_torque')) >= 200, TIMEOUT,
               'the first 200 messages flushed to the bag')
    source.send(100)
    rec.proc.kill()
    rec.stop(signal.SIGKILL)
    assert not (bag / 'metadata.yaml').exists()
    # rosbags alone cannot open it (no summary, no footer); our reader recovers it.
    with pytest.raises(ReaderError, match='end magic is invalid'), Reader(bag / 'bag.mcap'):
        pass
    got = values(bag, '/cmd_torque')
    assert len(got) >= 200
    assert got == [float(k) for k in range(len(got))]  # a prefix: nothing lost before it


# ---------------------------------------------------------------------------- reader, no ROS


@pytest.mark.parametrize('zstd', [False, True])
def test_truncated_mcap_keeps_every_complete_chunk(tmp_path: Path, zstd: bool) -> None:
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

    msg_type = 'std_msgs/msg/Float64'
    float64 = TYPESTORE.types[msg_type]
    bag = tmp_path / 'bag'
    ends = []
    writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    if zstd:  # chunks compressed as ros2 bag record --compression-mode storage writes them
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with writer:
        conn = writer.add_connection('/x', msg_type, typestore=TYPESTORE)
        for k in range(200):
            writer.write(conn, 1000 + k, TYPESTORE.serialize_cdr(float64(data=float(k)),
                                                                 msg_type))
            if k % 50 == 49:  # what BagRecorder.flush does
                writer.storage.close_chunk()
                ends.append(writer.storage.bio.tell())
    full = (bag / 'bag.mcap').read_bytes()
    assert [m.data for m in scan_mcap(bag / 'bag.mcap')] == [m.data for m in
                                                            read_messages(bag)]
    cut_dir = tmp_path / 'cut'
    cut_dir.mkdir()
    cut = cut_dir / 'cut.mcap'
    previous = 0
    cuts = sorted({*range(8, len(full), 97), *ends, *(e - 1 for e in ends),
                   *(e + 1 for e in ends)})
    for n in cuts:
        cut.write_bytes(full[:n])
        got = [TYPESTORE.deserialize_cdr(m.data, msg_type).data for m in read_messages(cut)]
        assert got == [float(k) for k in range(len(got))], n
        complete = sum(1 for e in ends if e <= n)
        assert len(got) >= 50 * complete, n
        assert len(got) >= previous
        previous = len(got)
    cut.write_bytes(b'not a bag')
    with pytest.raises(BagError, match='not an MCAP file'):
        read_messages(cut)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_reads_ros2_bag_record_layouts(tmp_path: Path, storage: str) -> None:
    expected = len(list(sim_messages()))
    # <dir>/metadata.yaml + <dir>/<dir>_0.mcap (or .db3), as ros2 bag record writes it
    bag = tmp_path / 'rosbag2_2026_12_13-10_00_00'
    file = write_bag(bag, sim_messages(), storage=storage, ros2_layout=True)
    assert file.name == 'rosbag2_2026_12_13-10_00_00_0' + file.suffix
    messages = read_messages(bag)
    assert len(messages) == expected
    assert {m.topic for m in messages} == {'/joint_states', '/contact_wrench', '/cmd_torque',
                                           '/cmd_brake'}
    # the storage file alone, and a directory without metadata.yaml
    assert len(read_messages(file)) == expected
    (bag / 'metadata.yaml').unlink()
    assert len(read_messages(bag)) == expected
    decode = decoder(messages)
    js = decode(next(m for m in messages if m.topic == '/joint_states'))
    assert list(js.name) == ['frame_joint', 'wheel_joint']


def test_reads_split_bag_without_metadata_in_order(tmp_path: Path) -> None:
    messages = list(sim_messages())
    first = write_bag(tmp_path / 'a', messages[:100], metadata=False)
    second = write_bag(tmp_path / 'b', messages[100:], metadata=False)
    bag = tmp_path / 'rosbag2_split'
    bag.mkdir()
    shutil.move(first, bag / 'rosbag2_split_0.mcap')
    shutil.move(second, bag / 'rosbag2_split_1.mcap')
    got = read_messages(bag)
    assert [m.timestamp for m in got] == sorted(s for _, s, _ in messages)


def test_not_a_bag(tmp_path: Path) -> None:
    with pytest.raises(BagError, match='no such file or directory'):
        read_messages(tmp_path / 'missing')
    with pytest.raises(BagError, match=r'no \.mcap or \.db3 file'):
        read_messages(tmp_path)
    (tmp_path / 'x.txt').write_text('x')
    with pytest.raises(BagError, match='not a bag'):
        read_messages(tmp_path / 'x.txt')


def test_qos_adapts_to_the_publishers() -> None:
    from rclpy.qos import (
        DurabilityPolicy,
        QoSProfile,
        ReliabilityPolicy,
        qos_profile_sensor_data,
    )

    from monowheel_sim.tools.record import adapted_qos, to_rosbags_qos

    reliable = QoSProfile(depth=10)
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    assert adapted_qos([reliable]).reliability == ReliabilityPolicy.RELIABLE
    assert adapted_qos([reliable, qos_profile_sensor_data]).reliability == (
        ReliabilityPolicy.BEST_EFFORT)
    assert adapted_qos([latched]).durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert adapted_qos([latched, reliable]).durability == DurabilityPolicy.VOLATILE
    assert adapted_qos([reliable]).depth == 1000
    q = to_rosbags_qos(qos_profile_sensor_data)
    assert q.reliability.name == 'BEST_EFFORT' and q.depth == 5
    assert q.history.name == 'KEEP_LAST' and q.durability.name == 'VOLATILE'


def test_record_help_and_an_existing_bag(tmp_path: Path) -> None:
    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, '-m', 'monowheel_sim.tools.record', *args],
                              cwd=ROOT, env=ros_env(DOMAIN), capture_output=True, text=True,
                              timeout=120, check=False)

    done = run('--help')
    assert done.returncode == 0
    assert '--storage' in done.stdout and 'kill -9' in done.stdout
    done = run('--out', str(tmp_path))
    assert done.returncode == 2
    assert f'record: error: {tmp_path} exists already' in done.stderr
