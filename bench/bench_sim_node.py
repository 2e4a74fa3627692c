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
"""Benchmark of sim_node (not a test): rates, real-time factor, jitter, CPU, command latency.

Runs ``sim_node`` as a child process, the way ``ros2 run`` would, and measures from this one:

1. real_time_factor 1 for ``--duration`` s of sim time: achieved physics rate (the node's
   diagnostics), achieved publish rate and real-time factor (joint_states stamps against
   arrival times), tick jitter (the node's diagnostics: standard deviation and largest deviation
   of the timer period; arrival jitter here), CPU of the node process per sim second and in % of
   one core (``/proc/<pid>/stat``), and command-to-state latency: ``cmd_torque`` alternates
   between +T and -T at random moments, and the latency is the wall time until the first
   joint_states whose wheel effort has the new sign.
2. real_time_factor 0 for ``--fast-duration`` s of sim time, with this process subscribed to
   joint_states: the as-fast-as-possible real-time factor (stamps over arrival times), and the
   CPU of the node and of this process meanwhile. Run twice: with a subscriber that
   deserialises every message (an rclpy callback, as a Python controller would), and with one
   that takes them serialised (``raw=True``) and decodes only the stamp, which costs this
   process less CPU; on a 2-core machine the subscriber's own cost competes with the node's.
   "sim s per CPU s of the node" is the factor the node would reach with a core to itself.

Each phase also prints the machine's busy and stolen CPU shares (``/proc/stat``; on a virtual
machine the hypervisor's steal slows every process) and the load average.

ROS traffic must stay on this machine; run it in a network namespace of its own::

    unshare -n bash -c 'ip link set lo up; .venv/bin/python bench/bench_sim_node.py'

(as root; otherwise ``unshare -rn``). The script itself sets ROS_AUTOMATIC_DISCOVERY_RANGE to
LOCALHOST and a ROS_DOMAIN_ID of its own (``--domain-id``).
"""

from __future__ import annotations

import argparse
import itertools
import os
from pathlib import Path
import random
import statistics
import struct
import subprocess
import sys
import tempfile
import threading
import time
from typing import Any

from machine_load import cpu_times, machine

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _cpu_seconds(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(q / 100 * (len(ordered) - 1)))]


class _Spinner:
    """Spins the probe's executor in a thread; stopped while subscriptions change."""

    def __init__(self, executor: Any) -> None:
        self._executor = executor
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def _spin(self) -> None:
        while not self._stop.is_set():
            self._executor.spin_once(timeout_sec=0.05)

    def start(self) -> None:
        self._stop.clear()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5)
            self._thread = None


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the results; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--duration', type=float, default=30.0,
                        help='sim time at real_time_factor 1 [s]')
    parser.add_argument('--fast-duration', type=float, default=60.0,
                        help='sim time at real_time_factor 0 [s]')
    parser.add_argument('--torque', type=float, default=10.0,
                        help='magnitude of the alternating cmd_torque [N m]')
    parser.add_argument('--domain-id', type=int, default=97, help='ROS_DOMAIN_ID to use')
    args = parser.parse_args(argv)

    os.environ['ROS_DOMAIN_ID'] = str(args.domain_id)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ['PYTHONPATH'] = os.pathsep.join(filter(None, [str(ROOT),
                                                             os.environ.get('PYTHONPATH')]))
    from diagnostic_msgs.msg import DiagnosticArray
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64

    from monowheel_sim.config import render_parameter_file

    rclpy.init()
    probe = Node('bench')
    executor = SingleThreadedExecutor()
    executor.add_node(probe)
    lock = threading.Lock()
    joints: list[tuple[float, int, float]] = []  # (arrival, stamp ns, wheel effort)
    diags: list[dict[str, str]] = []

    def on_joints(msg: JointState) -> None:
        t = time.monotonic()
        with lock:
            joints.append((t, msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
                           msg.effort[1]))

    def on_raw_joints(data: bytes) -> None:
        # CDR: a 4-byte encapsulation header (0x0001: little endian), then header.stamp.
        t = time.monotonic()
        sec, nanosec = struct.unpack_from('<iI' if data[1] == 1 else '>iI', data, 4)
        with lock:
            joints.append((t, sec * 10**9 + nanosec, 0.0))

    def on_diag(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name.endswith('timing'):
                with lock:
                    diags.append({kv.key: kv.value for kv in status.values})

    joints_sub = probe.create_subscription(JointState, 'joint_states', on_joints, 1000)
    probe.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 100)
    cmd = probe.create_publisher(Float64, 'cmd_torque', 10)
    spinner = _Spinner(executor)
    spinner.start()
    params = Path(tempfile.mkdtemp()) / 'monowheel.yaml'

    def run_node(rtf: float) -> subprocess.Popen[bytes]:
        params.write_text(render_parameter_file(options={'real_time_factor': rtf}),
                          encoding='utf-8')
        return subprocess.Popen([sys.executable, '-m', 'monowheel_sim.nodes.sim_node',
                                 '--ros-args', '--params-file', str(params)], cwd=ROOT)

    def wait_joints(n: int, timeout: float = 60.0) -> None:
        end = time.monotonic() + timeout
        while len(joints) < n:
            if time.monotonic() > end:
                sys.exit('no joint_states from sim_node')
            time.sleep(0.01)

    # ---------------------------------------------------------------- real time
    load0 = os.getloadavg()
    node = run_node(1.0)
    wait_joints(1)
    time.sleep(2.0)  # let discovery and start-up settle
    with lock:
        joints.clear()
        diags.clear()
    cpu0, wall0, machine0 = _cpu_seconds(node.pid), time.monotonic(), cpu_times()
    latencies = []
    sign = 1.0
    rng = random.Random(1)
    while time.monotonic() - wall0 < args.duration:
        sign = -sign
        sent = time.monotonic()
        with lock:
            seen = len(joints)
        cmd.publish(Float64(data=sign * args.torque))
        deadline = sent + 1.0
        while time.monotonic() < deadline:
            with lock:
                hit = next((t for t, _, e in joints[seen:] if e * sign > 0.0), None)
            if hit is not None:
                latencies.append(hit - sent)
                break
            time.sleep(0.0005)
        time.sleep(rng.uniform(0.1, 0.3))
    cpu1, wall1, machine1 = _cpu_seconds(node.pid), time.monotonic(), cpu_times()
    with lock:
        rt_joints = list(joints)
        rt_diags = list(diags)
    node.terminate()
    node.wait(30)

    sim_s = (rt_joints[-1][1] - rt_joints[0][1]) * 1e-9
    arrival_s = rt_joints[-1][0] - rt_joints[0][0]
    gaps = [b[0] - a[0] for a, b in itertools.pairwise(rt_joints)]
    windows = rt_diags[1:-1] or rt_diags
    physics = [float(d['physics_rate_hz_achieved']) for d in windows]
    rtf_node = [float(d['real_time_factor_achieved']) for d in windows]
    tick_std = [float(d['tick_period_std_s']) for d in windows]
    tick_dev = [float(d['tick_period_max_deviation_s']) for d in windows]
    overruns = int(rt_diags[-1]['overruns_total']) if rt_diags else -1
    cpu = cpu1 - cpu0
    print(f'== real_time_factor 1.0, {args.duration:g} s ({sim_s:.2f} s of sim time seen)')
    print(f'physics rate (node, per 1 s window): mean {statistics.mean(physics):.1f} Hz, '
          f'min {min(physics):.1f}, max {max(physics):.1f}')
    print(f'publish rate (joint_states arrivals): {(len(rt_joints) - 1) / arrival_s:.2f} Hz')
    print(f'real-time factor: {sim_s / arrival_s:.4f} (stamps over arrivals); node windows '
          f'mean {statistics.mean(rtf_node):.4f}, min {min(rtf_node):.4f}, '
          f'max {max(rtf_node):.4f}')
    print(f'tick jitter (node ticks): period std mean {statistics.mean(tick_std) * 1e3:.3f} ms, '
          f'largest deviation {max(tick_dev) * 1e3:.3f} ms; overruns {overruns}')
    print(f'arrival jitter (joint_states here): std {statistics.pstdev(gaps) * 1e3:.3f} ms, '
          f'max gap {max(gaps) * 1e3:.3f} ms')
    print(f'load average at the start: {" ".join(f"{v:.2f}" for v in load0)}')
    print(f'CPU of sim_node: {cpu / sim_s:.4f} s per sim s, '
          f'{100 * cpu / (wall1 - wall0):.1f} % of one core')
    print(machine(machine0, machine1))
    if latencies:
        print(f'command-to-state latency ({len(latencies)} commands): '
              f'p50 {_percentile(latencies, 50) * 1e3:.2f} ms, '
              f'p99 {_percentile(latencies, 99) * 1e3:.2f} ms, '
              f'max {max(latencies) * 1e3:.2f} ms')

    # ---------------------------------------------------------------- as fast as possible
    spinner.stop()  # entities must not be destroyed while another thread spins them
    probe.destroy_subscription(joints_sub)
    for raw in (False, True):
        sub = probe.create_subscription(JointState, 'joint_states',
                                        on_raw_joints if raw else on_joints, 1000, raw=raw)
        spinner.start()
        with lock:
            joints.clear()
        node = run_node(0.0)
        wait_joints(1)
        time.sleep(1.0)  # discovery and start-up
        with lock:
            t_first, s_first, _ = joints[-1]
            n_first = len(joints)
        cpu0, probe0, machine0 = _cpu_seconds(node.pid), _cpu_seconds(os.getpid()), cpu_times()
        target = s_first + int(args.fast_duration * 1e9)
        while True:
            with lock:
                t_last, s_last, _ = joints[-1]
                count = len(joints)
            if s_last >= target:
                break
            time.sleep(0.01)
        cpu1, probe1, machine1 = _cpu_seconds(node.pid), _cpu_seconds(os.getpid()), cpu_times()
        node.terminate()
        node.wait(30)
        spinner.stop()
        probe.destroy_subscription(sub)
        wall = t_last - t_first
        sim_s = (s_last - s_first) * 1e-9
        kind = 'raw, stamp decoded only' if raw else 'deserialising rclpy callback'
        print(f'== real_time_factor 0 (as fast as possible), {args.fast_duration:g} s of sim '
              f'time, this process subscribed to joint_states ({kind})')
        print(f'real-time factor: {sim_s / wall:.1f}x ({count - n_first} messages received)')
        node_cpu = cpu1 - cpu0
        print(f'CPU: sim_node {node_cpu / sim_s * 1e3:.1f} ms per sim s '
              f'({100 * node_cpu / wall:.0f} % of one core; sim s per CPU s of the node: '
              f'{sim_s / node_cpu:.1f}), this process {100 * (probe1 - probe0) / wall:.0f} % '
              'of one core')
        print(machine(machine0, machine1))
    # ------------------------------------- as fast as possible, no state subscriber at all
    # The node skips topics nobody subscribes to, so this is its stepping speed with only the
    # 1 Hz diagnostics published: the factor read from its own diagnostics (sim time over
    # wall time between the first and the last report).
    with lock:
        diags.clear()
    spinner.start()
    node = run_node(0.0)
    cpu0 = None
    while True:
        with lock:
            reports = list(diags)
        if len(reports) >= 2 and cpu0 is None:
            cpu0, sim0, wall0 = _cpu_seconds(node.pid), float(reports[-1]['sim_time']), \
                time.monotonic()
            machine0 = cpu_times()
        if cpu0 is not None and float(reports[-1]['sim_time']) - sim0 >= args.fast_duration:
            break
        time.sleep(0.05)
    cpu1, wall1, machine1 = _cpu_seconds(node.pid), time.monotonic(), cpu_times()
    sim1 = float(reports[-1]['sim_time'])
    node.terminate()
    node.wait(30)
    print(f'== real_time_factor 0 (as fast as possible), {args.fast_duration:g} s of sim time, '
          'no state subscriber (diagnostics only)')
    print(f'real-time factor: {(sim1 - sim0) / (wall1 - wall0):.1f}x (node diagnostics)')
    print(f'CPU: sim_node {(cpu1 - cpu0) / (sim1 - sim0) * 1e3:.1f} ms per sim s '
          f'(sim s per CPU s of the node: {(sim1 - sim0) / (cpu1 - cpu0):.1f})')
    print(machine(machine0, machine1))
    spinner.stop()
    executor.shutdown()
    probe.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
