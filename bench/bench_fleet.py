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
"""Benchmark of a world of N vehicles in sim_node (not a test): CPython or compiled steps.

For each N and each ``compiled_physics`` setting, runs ``sim_node`` with its own vehicle and
N - 1 more (``vehicles``) at real_time_factor 0 (as fast as possible), nobody subscribed to
the state topics (so no state message is built: the cost is the stepping and the world's
loop), for ``--seconds`` of wall time, and reads the world's ``timing`` diagnostics: steps per
wall second and CPU seconds per sim second. It prints vehicle-steps per CPU second (N times
the physics rate over the CPU) and the ratio compiled/CPython in the same run.

ROS traffic must stay on this machine; run it in a network namespace of its own::

    unshare -n bash -c 'ip link set lo up; .venv/bin/python bench/bench_fleet.py'

The script sets ROS_AUTOMATIC_DISCOVERY_RANGE to LOCALHOST and a ROS_DOMAIN_ID of its own.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def run_world(n: int, compiled: bool, seconds: float, folder: Path) -> dict[str, float]:
    """Run one world of ``n`` vehicles; return the medians of its timing diagnostics."""
    from diagnostic_msgs.msg import DiagnosticArray
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile

    from monowheel_sim.config import render_parameter_file
    from monowheel_sim.model import MonowheelParams
    from monowheel_sim.ros_environment import PROFILE_NAME, loopback_environment

    files = []
    for i in range(1, n):
        path = folder / f'v{i}.yaml'
        # The world's read-only options as the world's (a vehicle file must not differ).
        path.write_text(render_parameter_file(
            MonowheelParams(wheel_mass=30.0 + i),
            options={'initial_theta2_dot': 2.0, 'real_time_factor': 0.0,
                     'compiled_physics': compiled}), encoding='utf-8')
        files.append(f'/v{i}={path}')
    cmd = [sys.executable, '-m', 'monowheel_sim.nodes.sim_node', '--ros-args', '-r',
           '__ns:=/v0', '-p', 'real_time_factor:=0.0', '-p',
           f'compiled_physics:={"true" if compiled else "false"}', '-p',
           'initial_theta2_dot:=2.0']
    if files:
        cmd += ['-p', f'vehicles:={files!r}']
    env = loopback_environment(os.environ, ROOT / 'config' / PROFILE_NAME)
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    rows: list[dict[str, Any]] = []
    lock = threading.Lock()

    def record(msg: Any) -> None:
        for status in msg.status:
            if status.name == '/v0/sim_node: timing':
                with lock:
                    rows.append({kv.key: kv.value for kv in status.values})

    node = rclpy.create_node('bench_fleet')
    node.create_subscription(DiagnosticArray, '/diagnostics', record, QoSProfile(depth=100))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    end = time.monotonic() + seconds + 60.0  # start-up (and a first compile) included
    started: float | None = None
    try:
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.1)
            with lock:
                if rows and started is None:
                    started = time.monotonic()
            if started is not None and time.monotonic() - started >= seconds:
                break
    finally:
        proc.terminate()
        proc.wait(30)
        executor.shutdown()
        node.destroy_node()
    with lock:
        usable = rows[1:] or rows  # the first window holds the start-up
    if not usable:
        msg = f'no diagnostics from sim_node (n={n}, compiled={compiled})'
        raise RuntimeError(msg)
    rate = statistics.median(float(r['physics_rate_hz_achieved']) for r in usable)
    cpu = statistics.median(float(r['cpu_s_per_sim_s']) for r in usable)
    return {'rate': rate, 'cpu_per_sim_s': cpu, 'vehicle_steps_per_cpu_s': n * 1000.0 / cpu}


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table (Markdown)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n', 1)[0])
    parser.add_argument('--vehicles', type=int, nargs='+', default=[1, 4, 16],
                        help='world sizes (default: 1 4 16)')
    parser.add_argument('--seconds', type=float, default=8.0,
                        help='wall seconds measured per world (default 8)')
    parser.add_argument('--domain-id', type=int, default=96, help='ROS_DOMAIN_ID to use')
    args = parser.parse_args(argv)
    os.environ['ROS_DOMAIN_ID'] = str(args.domain_id)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    import rclpy

    rclpy.init()
    print('| vehicles | steps | world steps / wall s | CPU s / sim s | vehicle-steps / CPU s '
          '| compiled / CPython |')
    print('| --- | --- | --- | --- | --- | --- |')
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for n in args.vehicles:
                base = None
                for compiled in (False, True):
                    r = run_world(n, compiled, args.seconds, Path(tmp))
                    ratio = '' if base is None else \
                        f'{r["vehicle_steps_per_cpu_s"] / base:.1f}x'
                    base = base or r['vehicle_steps_per_cpu_s']
                    print(f'| {n} | {"compiled" if compiled else "CPython"} | {r["rate"]:.0f} '
                          f'| {r["cpu_per_sim_s"]:.3f} | {r["vehicle_steps_per_cpu_s"]:.3g} '
                          f'| {ratio} |', flush=True)
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
