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
"""Benchmark of ``record`` (not a test): close time on a signal, loss after kill -9.

Traffic: ``sim_node`` at ``--rtf`` (3: the demo's; 0: as fast as possible) publishing every
state topic, ``/clock`` and markers to the recorder, plus two numbered streams from this
process (``/bench/seq_a``, ``/bench/seq_b``: std_msgs/Float64 k = 0, 1, ..., reliable, keep
last 10000, ``--rate`` messages per second each). This process notes the wall time at which
it sent each number and, in the signal trials, after every 20 checks (waiting at most 50 ms)
that the recorder has acknowledged them (its middleware has received them:
``wait_for_all_acked``). ``record`` runs as a user runs it, with its default topics plus the
two streams, and polls the graph as always (every 0.2 s).

1. Signals (``--trials``, SIGINT and SIGTERM alternately, 3 s into a recording): the time from
   the signal to ``metadata.yaml`` existing (the bag closed) and to the process' exit, the
   recorder's own figure (signal handler to bag closed) and how many messages it took from
   the middleware at the close; and completeness: every number acknowledged before the
   signal must be in the bag (standard readers: rosbags' AnyReader).
2. kill -9 (``--kill-trials``, at a random moment 2 to 4 s into a recording): ``record
   --recover``, then the loss: the time from the kill back to the send time of the first
   number missing from the bag (0 if none is missing). The recorder promises at most
   ``--flush-period`` plus the time one of its callbacks takes (the graph poll included).

Each phase prints the machine's busy share and load average. ROS traffic must stay on this
machine; run it in a network namespace of its own::

    unshare -n bash -c 'ip link set lo up; .venv/bin/python bench/bench_record.py'

(as root; otherwise ``unshare -rn``). The script sets ROS_AUTOMATIC_DISCOVERY_RANGE to
LOCALHOST and a ROS_DOMAIN_ID of its own (``--domain-id``).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import random
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from typing import Any

from machine_load import cpu_times, machine

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


class Streams:
    """The two numbered streams, published from a thread at ``rate`` per second each."""

    def __init__(self, node: Any, rate: float) -> None:
        from rclpy.qos import QoSProfile
        from std_msgs.msg import Float64

        # Keep last 10000 rather than keep all: a killed recorder stays matched until its
        # lease runs out and would block a keep-all writer once its history is full.
        qos = QoSProfile(depth=10000)
        self.pubs = [node.create_publisher(Float64, name, qos)
                     for name in ('/bench/seq_a', '/bench/seq_b')]
        self.rate = rate
        self.sent: list[int] = []  # wall time [ns] at which number k was sent
        self.acked = -1  # every number up to this one has been acknowledged
        self.error: BaseException | None = None  # what stopped the sending thread
        self._float = Float64
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        #: Set while acknowledgements are watched (the signal trials). rclpy's
        #: wait_for_all_acked holds the GIL while it waits (so it is called with a short
        #: timeout, from the sending thread), and a killed recorder, matched until its lease
        #: runs out, never acknowledges: during the kill trials it would slow the sender.
        self.watch_acks = threading.Event()

    def start(self) -> None:
        """Start publishing."""
        self._thread.start()

    def stop(self) -> None:
        """Stop publishing."""
        self._stop.set()
        self._thread.join(10)

    def _run(self) -> None:
        try:
            self._send()
        except BaseException as exc:  # reported by the main thread
            self.error = exc
            raise

    def _send(self) -> None:
        from rclpy.duration import Duration

        period = 1.0 / self.rate
        t_next = time.monotonic()
        while not self._stop.is_set():
            k = len(self.sent)
            self.sent.append(time.time_ns())
            for pub in self.pubs:
                pub.publish(self._float(data=float(k)))
            # Every 20 numbers: once both writers report every sample acknowledged, the
            # recorder's middleware has received every number up to k.
            if (k % 20 == 19 and self.watch_acks.is_set()
                    and all([p.wait_for_all_acked(Duration(seconds=0.05)) for p in self.pubs])):
                self.acked = k
            t_next += period
            delay = t_next - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            elif delay < -1.0:
                t_next = time.monotonic()  # far behind: do not burst to catch up


def _sequence(bag: Path, topic: str) -> list[int]:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    typestore = get_typestore(Stores.ROS2_KILTED)
    out = []
    with AnyReader([bag], default_typestore=typestore) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        for conn, _, raw in reader.messages(connections=conns):
            msg: Any = reader.deserialize(raw, conn.msgtype)
            out.append(int(msg.data))
    return out


def _last_sent(bag: Path, topic: str) -> int:
    """Return the publish (send) time [ns, wall clock] of the last ``topic`` message in the bag."""
    from monowheel_sim.tools.bagio import read_messages

    return max((m.publish_time for m in read_messages(bag) if m.topic == topic), default=0)


def _last_contiguous(values: list[int]) -> int:
    """Return the last number of the gap-free run that starts at the first one (-1 if empty)."""
    if not values:
        return -1
    last = values[0]
    for v in values[1:]:
        if v != last + 1:
            break
        last = v
    return last


def _start_recorder(bag: Path, log: Path, flush_period: float) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, '-m', 'monowheel_sim.tools.record', '--out', str(bag),
         '--flush-period', repr(flush_period), '/clock', 'cmd_vel', 'cmd_torque', 'cmd_brake',
         'joint_states', 'odom', 'wheel_pose', 'contact_wrench', 'markers', '/diagnostics',
         '/tf', '/tf_static', '/bench/seq_a', '/bench/seq_b'],
        cwd=ROOT, stdout=log.open('wb'), stderr=subprocess.STDOUT)


def _receiving(bag: Path) -> bool:
    """Return True once numbered messages are on disk in the (live) bag.

    A subscription that exists is not yet matched: under load, discovery can take seconds.
    """
    from monowheel_sim.tools.mcapbag import BagIOError, McapScan, storage_file

    if not storage_file(bag).exists():
        return False
    try:  # stops at the first numbered message: cheap even when the bag has grown large
        return any(channel.topic == '/bench/seq_a'
                   for channel, _, _ in McapScan(storage_file(bag)).messages())
    except BagIOError:
        return False


def _wait(cond: Any, timeout: float, what: str, every: float = 0.005,
          streams: Streams | None = None) -> None:
    end = time.monotonic() + timeout
    while not cond():
        if streams is not None and streams.error is not None:
            sys.exit(f'the numbered streams stopped: {streams.error!r}')
        if time.monotonic() > end:
            sys.exit(f'timed out: {what}')
        time.sleep(every)


def _stats(values: list[float]) -> str:
    if not values:
        return '-'
    return (f'median {statistics.median(values):.3f} s, max {max(values):.3f} s, '
            f'min {min(values):.3f} s ({len(values)} trials)')


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the results; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--rtf', type=float, nargs='+', default=[3.0, 0.0],
                        help='sim_node real_time_factor values to run (0: as fast as possible)')
    parser.add_argument('--trials', type=int, default=10, help='signal trials per rtf')
    parser.add_argument('--kill-trials', type=int, default=10, help='kill -9 trials per rtf')
    parser.add_argument('--rate', type=float, default=500.0,
                        help='messages per second on each numbered stream')
    parser.add_argument('--flush-period', type=float, default=0.5,
                        help="the recorder's --flush-period [s]")
    parser.add_argument('--domain-id', type=int, default=78, help='ROS_DOMAIN_ID to use')
    parser.add_argument('--seed', type=int, default=1, help='seed of the kill moments')
    args = parser.parse_args(argv)

    os.environ['ROS_DOMAIN_ID'] = str(args.domain_id)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ['PYTHONPATH'] = os.pathsep.join(filter(None, [str(ROOT),
                                                             os.environ.get('PYTHONPATH')]))
    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    from monowheel_sim.tools.mcapbag import recover

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)  # a signal must not end it
    node = Node('bench_record')  # publishes and asks the graph only: nothing to spin
    rng = random.Random(args.seed)
    tmp = Path(tempfile.mkdtemp(prefix='bench_record_'))
    print(f'record benchmark: --flush-period {args.flush_period:g} s, numbered streams at '
          f'{args.rate:g}/s each, {time.strftime("%Y-%m-%d %H:%M")}')
    failures = 0
    children: list[subprocess.Popen[bytes]] = []
    try:
        for rtf in args.rtf:
            sim = subprocess.Popen(
                [sys.executable, '-m', 'monowheel_sim.nodes.sim_node', '--ros-args', '-p',
                 f'real_time_factor:={rtf!r}'], cwd=ROOT, stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL)
            children.append(sim)
            streams = Streams(node, args.rate)
            _wait(lambda: bool(node.get_publishers_info_by_topic('/clock')), 60, 'sim_node')
            # The graph poll: what the recorder asks per poll (14 topics), timed here.
            names = ['/clock', '/cmd_vel', '/cmd_torque', '/cmd_brake', '/joint_states',
                     '/odom', '/wheel_pose', '/contact_wrench', '/markers', '/diagnostics',
                     '/tf', '/tf_static', '/bench/seq_a', '/bench/seq_b']
            polls = []
            for _ in range(50):
                t0 = time.perf_counter()
                for name in names:
                    node.get_publishers_info_by_topic(name)
                polls.append(time.perf_counter() - t0)
            print(f'\nsim_node real_time_factor {rtf:g}; one graph poll (14 topics) takes '
                  f'{1e3 * statistics.median(polls):.2f} ms median, '
                  f'{1e3 * max(polls):.2f} ms max')
            streams.start()
            streams.watch_acks.set()
            cpu0 = cpu_times()
            closes, metas, exits, taken = [], [], [], []
            for trial in range(args.trials):
                sig = signal.SIGINT if trial % 2 == 0 else signal.SIGTERM
                bag = tmp / f'sig-{rtf:g}-{trial}'
                log = tmp / f'sig-{rtf:g}-{trial}.log'
                rec = _start_recorder(bag, log, args.flush_period)
                children.append(rec)
                _wait(lambda b=bag: _receiving(b), 60, 'numbered messages in the bag', 0.1,
                      streams)
                time.sleep(3.0)
                acked = streams.acked
                t_sig = time.monotonic()
                rec.send_signal(sig)
                _wait(lambda b=bag, r=rec: (b / 'metadata.yaml').exists() or r.poll() is not None,
                      60, 'bag closed')
                t_meta = time.monotonic()
                rec.wait(60)
                t_exit = time.monotonic()
                text = log.read_text(errors='replace')
                match = re.search(r'closed ([0-9.]+) s after SIG\w+ \((\d+) messages', text)
                seq = _sequence(bag, '/bench/seq_a')
                last = _last_contiguous(seq)
                complete = last >= acked
                failures += 0 if complete and rec.returncode == 0 and match else 1
                if match:
                    closes.append(float(match.group(1)))
                    taken.append(int(match.group(2)))
                metas.append(t_meta - t_sig)
                exits.append(t_exit - t_sig)
                print(f'  {sig.name:<7} bag closed {t_meta - t_sig:.3f} s after the signal, '
                      f'exit {t_exit - t_sig:.3f} s; recorder: '
                      f'{match.group(1) if match else "?"} s, '
                      f'{match.group(2) if match else "?"} messages taken at the close; '
                      f'acknowledged ..{acked}, in the bag {seq[0] if seq else "-"}..{last}'
                      f'{"" if complete else "  INCOMPLETE"}')
                shutil.rmtree(bag, ignore_errors=True)
            print(f'  signal to metadata.yaml: {_stats(metas)}')
            print(f'  signal to exit:          {_stats(exits)}')
            if taken:
                print(f"  recorder's own figure:   {_stats(closes)}; messages taken at the "
                      f'close: median {statistics.median(taken):.0f}, max {max(taken)}')
            print(f'  {machine(cpu0, cpu_times())}')
            streams.watch_acks.clear()
            cpu0 = cpu_times()
            losses: list[float] = []
            sim_gaps: list[float] = []
            empty = 0
            for trial in range(args.kill_trials):
                bag = tmp / f'kill-{rtf:g}-{trial}'
                log = tmp / f'kill-{rtf:g}-{trial}.log'
                rec = _start_recorder(bag, log, args.flush_period)
                children.append(rec)
                _wait(lambda b=bag: _receiving(b), 60, 'numbered messages in the bag', 0.1,
                      streams)
                time.sleep(rng.uniform(2.0, 4.0))
                t_kill = time.time_ns()
                rec.kill()
                rec.wait(60)
                report = recover(bag)
                seq = _sequence(bag, '/bench/seq_a')
                last = _last_contiguous(seq)
                if not seq:  # nothing numbered in the bag: say what is, keep the evidence
                    print(f'  kill -9: no numbered message in the bag; it holds '
                          f'{report.counts}; kept {bag} and {log}')
                    empty += 1
                    continue
                sent = sum(1 for s in list(streams.sent) if s <= t_kill)
                if last != seq[-1]:
                    print(f'  kill -9: the bag has {len(seq)} numbers from {seq[0]} to '
                          f'{seq[-1]}, the first gap after {last}')
                lost_from = streams.sent[last + 1] if 0 <= last + 1 < sent else t_kill
                loss = max(0.0, (t_kill - lost_from) * 1e-9)
                losses.append(loss)
                # The sim sends joint_states steadily (every 10 ms of sim time): how long before
                # the kill the last one in the bag was sent bounds the window not on disk,
                # whatever reached the recorder from this process.
                sim_gap = (t_kill - _last_sent(bag, '/joint_states')) * 1e-9
                sim_gaps.append(sim_gap)
                gaps = [b - a for a, b in zip(streams.sent[sent - 200:sent],
                                              streams.sent[sent - 199:sent], strict=False)]
                print(f'  kill -9: in the bag {seq[0] if seq else "-"}..{last}, sent up to '
                      f'{sent - 1} before the kill; lost the last {loss:.3f} s (the last 200 '
                      f'sends before it: longest gap {max(gaps, default=0) * 1e-6:.1f} ms); '
                      f'the last joint_states in the bag was sent {sim_gap:.3f} s before it')
                if loss > 2 * args.flush_period:
                    print(f'    kept {bag} and {log} (loss more than twice the flush period)')
                else:
                    shutil.rmtree(bag, ignore_errors=True)
            note = f'; {empty} bags without a numbered message' if empty else ''
            print(f'  last joint_states sent before the kill: {_stats(sim_gaps)}')
            print(f'  kill -9 loss:            {_stats(losses)} (flush '
                  f'period {args.flush_period:g} s){note}')
            print(f'  {machine(cpu0, cpu_times())}')
            streams.stop()
            sim.send_signal(signal.SIGINT)
            try:
                sim.wait(20)
            except subprocess.TimeoutExpired:
                sim.kill()
                sim.wait(20)
            for pub in streams.pubs:
                node.destroy_publisher(pub)
            time.sleep(1.0)
    finally:
        for child in children:  # whatever went wrong, no process of ours outlives the run
            if child.poll() is None:
                child.kill()
                child.wait(20)
        node.destroy_node()
        rclpy.try_shutdown()
        if not any(tmp.iterdir()):
            tmp.rmdir()
    if failures:
        print(f'{failures} signal trials were incomplete or failed')
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
