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
"""``record``: complete bags on signals, recovery after kill -9 / a full disk, types, time base.

The ROS tests run ``record`` as a user would (its own process) against a test-side publisher
that sends numbered messages and waits until the recorder has acknowledged every one of them
(``wait_for_all_acked``: the recorder's middleware has received them): what was acknowledged
must be in the bag, exactly once and in order. Bags are checked with the standard readers
(``rosbags``' Reader and AnyReader, the ``mcap`` library). The reader tests need no ROS: bags
written by rosbags in the layouts ``ros2 bag record`` produces, and MCAP files cut short at
every chunk boundary and inside chunks. Disk-full and read-only targets are small tmpfs
mounts in a private mount namespace (``unshare -m``; CI runs as root, so permissions would
not stop a write).
"""

from __future__ import annotations

from collections.abc import Iterator
import hashlib
from pathlib import Path
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from typing import ClassVar

from bag_helpers import TYPESTORE, sim_messages, topic_spec, write_bag
import pytest
from ros_helpers import ROOT, TIMEOUT, Probe, domain_id_for, ros_env, wait_until
import yaml

from monowheel_sim.tools.bagio import BagError, decoder, read_messages, scan_mcap
from monowheel_sim.tools.mcapbag import BagWriter, recover, storage_file

DOMAIN = domain_id_for(__name__)
CLOCK0_NS = 1_000 * 1_000_000_000  # the test's sim time starts at 1000 s
FLOAT64 = 'std_msgs/msg/Float64'


# ---------------------------------------------------------------------------- helpers


def record_cmd(*args: str) -> list[str]:
    return [sys.executable, '-m', 'monowheel_sim.tools.record', *args]


class Recorder:
    """``record`` in a child process (``--flush-period 0.2``); killed after the test."""

    running: ClassVar[list[Recorder]] = []

    def __init__(self, tmp_path: Path, bag: Path, *args: str) -> None:
        self.log_path = tmp_path / f'record-{bag.name}.log'
        self.err_path = tmp_path / f'record-{bag.name}.err'
        self.log = self.log_path.open('wb')
        self.err = self.err_path.open('wb')
        self.proc = subprocess.Popen(
            record_cmd('--out', str(bag), '--flush-period', '0.2', *args),
            cwd=ROOT, env=ros_env(DOMAIN), stdout=self.log, stderr=self.err)
        Recorder.running.append(self)

    def stop(self, sig: int) -> int:
        self.proc.send_signal(sig)
        try:
            return self.proc.wait(TIMEOUT)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait(TIMEOUT)
            self.log.close()
            self.err.close()

    @property
    def output(self) -> str:
        return (self.log_path.read_text(errors='replace')
                + self.err_path.read_text(errors='replace'))

    @property
    def stderr(self) -> str:
        return self.err_path.read_text(errors='replace')


class Source:
    """Test-side publishers: /clock (best effort) and two reliable numbered streams."""

    def __init__(self, *, clock: bool = True, keep_all: bool = False) -> None:
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import Float64

        self.probe = Probe(DOMAIN, 'source')
        node = self.probe.node
        self.clock = node.create_publisher(
            Clock, '/clock', QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        ) if clock else None
        qos = (QoSProfile(depth=1, history=HistoryPolicy.KEEP_ALL) if keep_all
               else QoSProfile(depth=1000))
        self.torque = node.create_publisher(Float64, 'cmd_torque', qos)
        self.brake = node.create_publisher(Float64, 'cmd_brake', qos)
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
        if self.clock is None:
            return
        t = CLOCK0_NS + self.sent * 1_000_000
        self.clock.publish(self._clock_cls(clock=Time(sec=t // 1_000_000_000,
                                                      nanosec=t % 1_000_000_000)))

    def send(self, n: int, timeout: float = TIMEOUT) -> bool:
        """Publish n numbered messages on both streams; True once all are acknowledged."""
        from rclpy.duration import Duration
        for _ in range(n):
            self.tick_clock()
            self.torque.publish(self._float(data=float(self.sent)))
            self.brake.publish(self._float(data=float(self.sent)))
            self.sent += 1
        return all([pub.wait_for_all_acked(Duration(seconds=timeout))
                    for pub in (self.torque, self.brake)])

    def close(self) -> None:
        self.probe.close()


def values(bag: Path, topic: str) -> list[float]:
    messages = read_messages(bag)
    decode = decoder(messages)
    return [decode(m).data for m in messages if m.topic == topic]


def standard_readers(bag: Path) -> dict[str, list[float]]:
    """Decode the bag's Float64 topics with rosbags' AnyReader; check mcap's reader agrees."""
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    out: dict[str, list[float]] = {}
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        for conn, _stamp, raw in reader.messages():
            if conn.msgtype == FLOAT64:
                out.setdefault(conn.topic, []).append(reader.deserialize(raw, FLOAT64).data)
    (file,) = bag.glob('*.mcap')
    with file.open('rb') as f:
        seen: dict[str, list[float]] = {}
        for _schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            if channel.topic in out:
                msg = TYPESTORE.deserialize_cdr(message.data, FLOAT64)
                seen.setdefault(channel.topic, []).append(msg.data)
    assert seen == out
    return out


def error_lines(text: str) -> list[str]:
    lines = [ln for ln in text.splitlines() if ln.strip()]
    assert 'Traceback' not in text, text
    return lines


def closed_after(output: str) -> float:
    match = re.search(r'closed ([0-9.]+) s after SIG', output)
    assert match, output
    return float(match.group(1))


@pytest.fixture(autouse=True)
def _no_recorder_left() -> Iterator[None]:
    """Whatever a test does or fails to do, no ``record`` outlives it."""
    yield
    while Recorder.running:
        rec = Recorder.running.pop()
        if rec.proc.poll() is None:
            rec.proc.kill()
            rec.proc.wait(TIMEOUT)
        rec.log.close()
        rec.err.close()


@pytest.fixture
def source():
    s = Source()
    yield s
    s.close()


def can_unshare_mount() -> bool:
    return subprocess.run(['unshare', '-m', 'true'], capture_output=True,
                          check=False).returncode == 0


needs_mount_ns = pytest.mark.skipif(not can_unshare_mount(),
                                    reason='needs a private mount namespace (unshare -m)')


# ---------------------------------------------------------------------------- ROS: signals


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_signal_closes_a_complete_bag(tmp_path: Path, source: Source, sig: int) -> None:
    from rosbags.rosbag2 import Reader

    bag = tmp_path / 'bag'
    rec = Recorder(tmp_path, bag)
    source.wait_for_recorder(rec)
    assert source.send(150)
    assert source.send(150)
    assert rec.stop(sig) == 0, rec.output
    assert 'record: wrote' in rec.output
    assert 'stamps in sim time' in rec.output, rec.output

    # The bag is complete: metadata.yaml (format 9) and an MCAP file the readers open.
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9
    assert meta['storage_identifier'] == 'mcap'
    assert meta['relative_file_paths'] == ['bag_0.mcap']
    topics = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    assert topics['/cmd_torque']['message_count'] == 300
    assert topics['/cmd_brake']['message_count'] == 300
    qos = topics['/cmd_torque']['topic_metadata']['offered_qos_profiles']
    assert isinstance(qos, list) and qos[0]['reliability'] == 'reliable'
    assert qos[0]['durability'] == 'volatile'
    assert qos[0]['history'] == 'system_default'  # unknown: history is not on the wire
    clock_qos = topics['/clock']['topic_metadata']['offered_qos_profiles']
    assert clock_qos[0]['reliability'] == 'best_effort'
    assert topics['/cmd_torque']['topic_metadata']['type_description_hash'] == (
        TYPESTORE.hash_rihs01(FLOAT64))
    with Reader(bag) as reader:
        stamps = [stamp for conn, stamp, _ in reader.messages() if conn.topic == '/cmd_torque']
        assert all(c.msgdef.data for c in reader.connections)  # definitions are stored
    # Every acknowledged message, once and in order; stamps in sim time (the test's /clock).
    assert standard_readers(bag) == {'/cmd_torque': [float(k) for k in range(300)],
                                     '/cmd_brake': [float(k) for k in range(300)]}
    assert values(bag, '/cmd_torque') == [float(k) for k in range(300)]
    assert all(CLOCK0_NS <= s <= CLOCK0_NS + 300 * 1_000_000 for s in stamps)
    assert stamps == sorted(stamps)


def test_signal_under_traffic_keeps_every_received_message(tmp_path: Path) -> None:
    """A burst the recorder has acknowledged but not yet taken, and traffic at the signal.

    4000 messages per stream are acknowledged (in the recorder's middleware queue, which a
    keep-last-1000 subscription would overwrite) while a third publisher floods cmd_vel; the
    signal comes at once. Every acknowledged message must be in the bag; the recorder prints
    how long after the signal it had closed the bag (reported, not asserted: timing on a
    shared CI machine is no test).
    """
    from geometry_msgs.msg import Twist

    source = Source(keep_all=True)
    flood = Probe(DOMAIN, 'flood')
    stop = threading.Event()
    try:
        pub = flood.node.create_publisher(Twist, 'cmd_vel', 10)

        def run() -> None:
            k = 0
            while not stop.is_set():
                pub.publish(Twist())
                k += 1
                if k % 200 == 0:
                    time.sleep(0.001)

        bag = tmp_path / 'bag'
        rec = Recorder(tmp_path, bag, 'cmd_torque', 'cmd_brake', 'cmd_vel', '/clock')
        source.wait_for_recorder(rec)
        wait_until(lambda: pub.get_subscription_count() > 0, TIMEOUT, 'record on cmd_vel')
        thread = threading.Thread(target=run, daemon=True)
        thread.start()
        assert source.send(4000)
        status = rec.stop(signal.SIGINT)
        stop.set()
        thread.join(TIMEOUT)
    finally:
        stop.set()
        flood.close()
        source.close()
    assert status == 0, rec.output
    got = standard_readers(bag)
    assert got['/cmd_torque'] == [float(k) for k in range(4000)]
    assert got['/cmd_brake'] == [float(k) for k in range(4000)]
    print(f'closed {closed_after(rec.output):.3f} s after SIGINT')
    counts = {t['topic_metadata']['name']: t['message_count'] for t in yaml.safe_load(
        (bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information'][
            'topics_with_message_count']}
    assert counts['/cmd_vel'] > 0


# ---------------------------------------------------------------------------- ROS: kill -9


def test_kill_9_then_recover_opens_in_standard_readers(tmp_path: Path, source: Source) -> None:
    from rosbags.highlevel import AnyReader

    bag = tmp_path / 'bag'
    rec = Recorder(tmp_path, bag)
    source.wait_for_recorder(rec)
    assert source.send(200)
    # Written through within one flush period: our reader sees it while the recorder runs.
    wait_until(lambda: len(values(bag, '/cmd_torque')) >= 200, TIMEOUT,
               'the first 200 messages flushed to the bag')
    assert source.send(100)
    rec.proc.kill()
    rec.stop(signal.SIGKILL)
    assert not (bag / 'metadata.yaml').exists()
    before = values(bag, '/cmd_torque')  # our reader reads the killed bag as it is
    with pytest.raises(Exception, match='metadata'), AnyReader([bag]):
        pass  # a standard reader does not open it before recovery

    done = subprocess.run(record_cmd('--recover', str(bag)), cwd=ROOT, env=ros_env(DOMAIN),
                          capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'bag_0.mcap: rewrote' in done.stdout
    got = standard_readers(bag)
    assert got['/cmd_torque'] == before
    assert len(before) >= 200
    assert before == [float(k) for k in range(len(before))]  # a prefix: nothing lost before it
    assert got['/cmd_brake'] == [float(k) for k in range(len(got['/cmd_brake']))]
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in meta['topics_with_message_count']}
    assert counts['/cmd_torque'] == len(before)
    # A second run finds the bag complete and leaves it alone.
    again = subprocess.run(record_cmd('--recover', str(bag)), cwd=ROOT, env=ros_env(DOMAIN),
                           capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert again.returncode == 0 and 'bag_0.mcap: complete' in again.stdout


# ---------------------------------------------------------------------------- ROS: types, time


def test_wrongly_typed_publisher_is_warned_about_and_not_recorded(tmp_path: Path) -> None:
    from std_msgs.msg import String

    wrong = Probe(DOMAIN, 'wrong')
    source = None
    try:
        strings = wrong.node.create_publisher(String, 'cmd_torque', 10)
        bag = tmp_path / 'bag'
        rec = Recorder(tmp_path, bag, 'cmd_torque', 'cmd_brake', '/clock')
        wait_until(lambda: 'std_msgs/msg/String' in rec.stderr, TIMEOUT,
                   'a warning about the String publisher')
        for _ in range(50):
            strings.publish(String(data='not a couple'))
        source = Source()  # the real commands, discovered after the String publisher
        source.wait_for_recorder(rec)
        assert source.send(100)
        for _ in range(50):
            strings.publish(String(data='not a couple'))
        assert rec.stop(signal.SIGINT) == 0, rec.output
    finally:
        wrong.close()
        if source is not None:
            source.close()
    warning = [ln for ln in rec.stderr.splitlines() if 'String' in ln]
    assert len(warning) == 1, rec.stderr
    assert 'not std_msgs/msg/Float64' in warning[0] and 'not recorded' in warning[0]
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    types = {t['topic_metadata']['name']: t['topic_metadata']['type']
             for t in meta['topics_with_message_count']}
    assert types['/cmd_torque'] == FLOAT64
    assert standard_readers(bag)['/cmd_torque'] == [float(k) for k in range(100)]


def test_clock_auto_waits_for_discovery_not_for_a_fixed_time(tmp_path: Path) -> None:
    """The sim starts well after the recorder: still sim time."""
    bag = tmp_path / 'bag'
    rec = Recorder(tmp_path, bag, 'cmd_torque', 'cmd_brake', '/clock', '--clock-wait', '1')
    watcher = Probe(DOMAIN, 'watcher')
    try:
        wait_until(lambda: 'record' in watcher.node.get_node_names(), TIMEOUT,
                   'the recorder node discovered')
    finally:
        watcher.close()
    time.sleep(3.0)  # three times --clock-wait after the recorder is up, nothing published
    source = Source()
    try:
        source.wait_for_recorder(rec)
        assert source.send(50)
        assert rec.stop(signal.SIGINT) == 0, rec.output
    finally:
        source.close()
    assert 'stamps in sim time' in rec.output, rec.output
    from rosbags.rosbag2 import Reader
    with Reader(bag) as reader:
        stamps = [s for c, s, _ in reader.messages() if c.topic == '/cmd_torque']
    assert len(stamps) == 50
    assert all(CLOCK0_NS <= s <= CLOCK0_NS + 50 * 1_000_000 for s in stamps)


def test_clock_auto_without_a_clock_publisher_is_wall_time(tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    source = Source(clock=False)
    try:
        rec = Recorder(tmp_path, bag, 'cmd_torque', 'cmd_brake', '/clock',
                       '--clock-wait', '0.5')
        source.wait_for_recorder(rec)
        before = time.time_ns()
        assert source.send(50)
        wait_until(lambda: 'stamps in wall time' in rec.output, TIMEOUT, 'the wall decision')
        assert rec.stop(signal.SIGINT) == 0, rec.output
        after = time.time_ns()
    finally:
        source.close()
    from rosbags.rosbag2 import Reader
    with Reader(bag) as reader:
        stamps = [s for c, s, _ in reader.messages() if c.topic == '/cmd_torque']
    assert len(stamps) == 50
    assert all(before - 1_000_000_000 <= s <= after for s in stamps)


# ---------------------------------------------------------------------------- ROS: file system


@needs_mount_ns
def test_disk_full_gives_one_line_and_stays_recoverable(tmp_path: Path) -> None:
    """A 256 KiB tmpfs fills up while recording: one error line, status 1, data recoverable.

    Inside the mount namespace: record until the disk is full, keep a copy of what it left,
    try ``--recover`` on the full disk (it needs room for the rewrite: one line, status 1,
    the file unchanged); outside: recover the copy and read it with the standard readers.
    """
    mnt = tmp_path / 'mnt'
    mnt.mkdir()
    out = tmp_path / 'out'
    script = f'''
        mount -t tmpfs -o size=256k tmpfs {mnt} || exit 97
        "$@" --out {mnt}/bag --flush-period 0.1 cmd_torque cmd_brake /clock \\
            >{tmp_path}/rec.out 2>{tmp_path}/rec.err
        echo $? >{tmp_path}/rec.rc
        mkdir {out} && cp -a {mnt}/bag {out}/bag
        "$@" --recover {mnt}/bag >{tmp_path}/rcv.out 2>{tmp_path}/rcv.err
        echo $? >{tmp_path}/rcv.rc
        diff -r {mnt}/bag {out}/bag >/dev/null && echo same >{tmp_path}/cmp
        true
    '''
    source = Source()
    try:
        proc = subprocess.Popen(['unshare', '-m', 'bash', '-c', script, 'bash', *record_cmd()],
                                cwd=ROOT, env=ros_env(DOMAIN))
        wait_until(lambda: (proc.poll() is not None
                            or (source.torque.get_subscription_count() > 0
                                and source.brake.get_subscription_count() > 0)),
                   TIMEOUT, 'record subscribed')
        deadline = time.monotonic() + 4 * TIMEOUT
        while not (tmp_path / 'rec.rc').exists() and time.monotonic() < deadline:
            source.send(200, timeout=1.0)
        proc.wait(TIMEOUT)
    finally:
        source.close()
    assert proc.returncode == 0
    assert (tmp_path / 'rec.rc').read_text().strip() == '1'
    lines = error_lines((tmp_path / 'rec.err').read_text())
    assert len(lines) == 1, lines
    assert lines[0].startswith('record: error: cannot write ')
    assert 'No space left on device' in lines[0] and 'record --recover' in lines[0]
    assert (tmp_path / 'rcv.rc').read_text().strip() == '1'
    lines = error_lines((tmp_path / 'rcv.err').read_text())
    assert len(lines) == 1 and 'No space left on device' in lines[0], lines
    assert (tmp_path / 'cmp').read_text().strip() == 'same'  # the failed recovery left it

    bag = out / 'bag'
    assert recover(bag).files[0].rewritten
    got = standard_readers(bag)
    n = len(got['/cmd_torque'])
    assert n >= 500  # thousands fit in 256 KiB; at least the first flushes got through
    assert got['/cmd_torque'] == [float(k) for k in range(n)]
    assert got['/cmd_brake'] == [float(k) for k in range(len(got['/cmd_brake']))]


@needs_mount_ns
def test_read_only_target_gives_one_line(tmp_path: Path) -> None:
    mnt = tmp_path / 'mnt'
    mnt.mkdir()
    script = f'mount -t tmpfs -o ro tmpfs {mnt} || exit 97; exec "$@" --out {mnt}/bag'
    done = subprocess.run(['unshare', '-m', 'bash', '-c', script, 'bash', *record_cmd()],
                          cwd=ROOT, env=ros_env(DOMAIN), capture_output=True, text=True,
                          timeout=TIMEOUT, check=False)
    assert done.returncode == 2, done.stdout + done.stderr
    lines = error_lines(done.stderr)
    assert lines == [f'record: error: cannot create {mnt}/bag: Read-only file system']


# ---------------------------------------------------------------------------- reader, no ROS


def test_truncated_mcap_keeps_every_complete_chunk_and_recovers(tmp_path: Path) -> None:
    float64 = TYPESTORE.types[FLOAT64]
    bag = tmp_path / 'bag'
    writer = BagWriter(bag)
    writer.add_topic(topic_spec('/x', FLOAT64))
    ends = []
    for k in range(200):
        writer.write('/x', 1000 + k, bytes(TYPESTORE.serialize_cdr(float64(data=float(k)),
                                                                   FLOAT64)))
        if k % 50 == 49:  # what the recorder does every flush period
            writer.flush()
            ends.append(writer.file.stat().st_size)
    writer.close()
    full = writer.file.read_bytes()
    assert [m.data for m in scan_mcap(writer.file)] == [m.data for m in read_messages(bag)]
    previous = 0
    cuts = sorted({*range(8, ends[-1] + 40, 97), *ends, *(e - 1 for e in ends),
                   *(e + 1 for e in ends)})
    for n in cuts:
        cut = tmp_path / f'cut{n}'
        cut.mkdir()
        storage_file(cut).write_bytes(full[:n])
        got = [TYPESTORE.deserialize_cdr(m.data, FLOAT64).data for m in read_messages(cut)]
        assert got == [float(k) for k in range(len(got))], n
        complete = sum(1 for e in ends if e <= n)
        assert len(got) >= 50 * complete, n
        assert len(got) >= previous
        previous = len(got)
        report = recover(cut)
        assert report.counts.get('/x', 0) == len(got)
        if len(got):
            assert standard_readers(cut) == {'/x': got}, n
        shutil.rmtree(cut)
    not_mcap = tmp_path / 'junk'
    not_mcap.mkdir()
    storage_file(not_mcap).write_bytes(b'not a bag')
    with pytest.raises(BagError, match='not an MCAP file'):
        read_messages(not_mcap)


def test_bag_layout_is_what_rosbag2_reads(tmp_path: Path) -> None:
    """The metadata and MCAP records rosbag2_storage_mcap and ros2 bag info/play read."""
    from mcap.reader import make_reader

    bag = tmp_path / 'rosbag2_run'
    writer = BagWriter(bag, ros_distro='kilted')
    writer.add_topic(topic_spec('/x', FLOAT64))
    writer.write('/x', 5, bytes(TYPESTORE.serialize_cdr(TYPESTORE.types[FLOAT64](data=1.0),
                                                        FLOAT64)), 7)
    writer.close()
    assert sorted(p.name for p in bag.iterdir()) == ['metadata.yaml', 'rosbag2_run_0.mcap']
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']
    assert set(info) == {'version', 'storage_identifier', 'duration', 'starting_time',
                         'message_count', 'topics_with_message_count',
                         'compression_format', 'compression_mode', 'relative_file_paths',
                         'files', 'custom_data', 'ros_distro'}
    assert info['custom_data'] == {} and info['ros_distro'] == 'kilted'
    assert info['files'][0]['path'] == 'rosbag2_run_0.mcap'
    topic = info['topics_with_message_count'][0]['topic_metadata']
    assert set(topic) == {'name', 'type', 'serialization_format', 'offered_qos_profiles',
                          'type_description_hash'}
    with storage_file(bag).open('rb') as f:
        reader = make_reader(f)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary is not None
        (schema,) = summary.schemas.values()
        (channel,) = summary.channels.values()
        assert (schema.name, schema.encoding) == (FLOAT64, 'ros2msg')
        assert schema.data.decode() == 'float64 data\n'
        assert channel.message_encoding == 'cdr'
        assert set(channel.metadata) == {'offered_qos_profiles', 'topic_type_hash'}
        assert yaml.safe_load(channel.metadata['offered_qos_profiles']) == (
            topic['offered_qos_profiles'])
        (_, _, message), = reader.iter_messages()
        assert (message.log_time, message.publish_time) == (5, 7)
        records = {m.name: m.metadata for m in reader.iter_metadata()}
    serialized = yaml.safe_load(records['rosbag2']['serialized_metadata'])
    assert serialized == info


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


def test_reads_a_compressed_bag(tmp_path: Path) -> None:
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

    bag = tmp_path / 'bag'
    writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.FILE, CompressionFormat.ZSTD)
    with writer:
        conn = writer.add_connection('/x', FLOAT64, typestore=TYPESTORE)
        for k in range(10):
            writer.write(conn, k, TYPESTORE.serialize_cdr(TYPESTORE.types[FLOAT64](
                data=float(k)), FLOAT64))
    assert [decoder([m])(m).data for m in read_messages(bag)] == [float(k) for k in range(10)]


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
        HistoryPolicy,
        QoSProfile,
        ReliabilityPolicy,
        qos_profile_sensor_data,
    )

    from monowheel_sim.tools.record import adapted_qos, offered_qos_dict

    reliable = QoSProfile(depth=10)
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    assert adapted_qos([reliable]).reliability == ReliabilityPolicy.RELIABLE
    assert adapted_qos([reliable, qos_profile_sensor_data]).reliability == (
        ReliabilityPolicy.BEST_EFFORT)
    assert adapted_qos([latched]).durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert adapted_qos([latched, reliable]).durability == DurabilityPolicy.VOLATILE
    assert adapted_qos([reliable]).history == HistoryPolicy.KEEP_ALL
    q = offered_qos_dict(qos_profile_sensor_data)
    assert (q['reliability'], q['depth'], q['history'], q['durability']) == (
        'best_effort', 5, 'keep_last', 'volatile')


def test_package_topics_have_their_interface_types() -> None:
    from monowheel_sim.tools.record import PACKAGE_TOPICS, interface_types

    assert interface_types('/joint_states') == ('sensor_msgs/msg/JointState',)
    assert interface_types('/mw1/cmd_torque') == (FLOAT64,)
    assert interface_types('/mw1/cmd_vel') == ('geometry_msgs/msg/Twist',
                                               'geometry_msgs/msg/TwistStamped')
    assert interface_types('/clock') == ('rosgraph_msgs/msg/Clock',)
    assert interface_types('/mw1/clock') is None
    assert interface_types('/camera/image') is None
    for name in PACKAGE_TOPICS:  # every one is a type the stored definitions come from
        for msgtype in interface_types(name if name.startswith('/') else f'/{name}') or ():
            assert msgtype in TYPESTORE.fielddefs


def run_record(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(record_cmd(*args), cwd=ROOT, env=ros_env(DOMAIN),
                          capture_output=True, text=True, timeout=120, check=False)


def test_record_help_and_bad_arguments(tmp_path: Path) -> None:
    done = run_record('--help')
    assert done.returncode == 0
    assert '--recover' in done.stdout and 'kill -9' in done.stdout
    for args, text in [
            (['--out', str(tmp_path)], f'record: error: {tmp_path} exists already'),
            (['--out', str(tmp_path / 'b'), '/x:std_msgs/Nope'],
             'record: error: type std_msgs/msg/Nope: unknown'),
            (['--out', str(tmp_path / 'b'), '/x:nonsense'],
             "record: error: 'nonsense' is not a message type"),
            (['--out', str(tmp_path / 'b'), '--flush-period', '0'],
             'record: error: --flush-period must be > 0 s'),
            (['--out', str(tmp_path / 'b'), '--storage', 'sqlite3'],
             'record: error: --storage sqlite3: record writes MCAP only'),
            (['--out', str(tmp_path / 'b'), '--clock-wait', 'nan'],
             'record: error: --clock-wait must be >= 0 s'),
            (['--recover', str(tmp_path / 'missing')],
             f'record: error: {tmp_path / "missing"}: not a bag directory'),
            (['--recover', str(tmp_path)],
             f'record: error: {tmp_path}: no .mcap file in the bag directory')]:
        done = run_record(*args)
        assert done.returncode == 2, (args, done.stderr)
        assert error_lines(done.stderr) == [error_lines(done.stderr)[0]], done.stderr
        assert done.stderr.startswith(text), (args, done.stderr)
    assert not (tmp_path / 'b').exists()


def test_recover_leaves_a_complete_bag_alone(tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    writer = BagWriter(bag)
    writer.add_topic(topic_spec('/x', FLOAT64))
    writer.write('/x', 1, bytes(TYPESTORE.serialize_cdr(TYPESTORE.types[FLOAT64](data=2.0),
                                                        FLOAT64)))
    writer.close()
    digest = hashlib.sha256(writer.file.read_bytes()).hexdigest()
    report = recover(bag)
    assert not report.files[0].rewritten and report.counts == {'/x': 1}
    assert hashlib.sha256(writer.file.read_bytes()).hexdigest() == digest
    assert standard_readers(bag) == {'/x': [2.0]}
