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
"""Benchmark of sweeps over Dask (not a test): scaling with workers, overhead per task.

One sweep, ``--vehicles`` vehicles (body_cog_distance from 0.2 to 0.4 m) braking from 3 m/s
for ``--duration`` s at 1 ms, run:

1. in this process with :func:`~monowheel_sim.model.batch.simulate_batch` (numba over all
   cores, and with one numba thread);
2. with :func:`~monowheel_sim.model.distributed.simulate_distributed` on a LocalCluster of 1,
   2 and 4 worker processes (``--workers``), one thread each and one numba thread each, four
   tasks per worker; each cluster is warmed up first (the workers load the compiled kernel).

Every distributed result is checked to be the single-process one, bit for bit. Then the
overhead per task: ``--tasks`` tasks of one vehicle and one step on the largest cluster, the
wall time divided by the number of tasks.

Run: ``NUMBA_NUM_THREADS`` unset, ``.venv/bin/python bench/bench_distributed.py``. The
clusters bind to 127.0.0.1; run it in a network namespace of its own to be sure nothing else
can reach them (``unshare -n bash -c 'ip link set lo up; ...'``).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import sys
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from machine_load import cpu_times, machine  # noqa: E402

from monowheel_sim.model import MonowheelParams  # noqa: E402
from monowheel_sim.model.batch import BatchModel, simulate_batch  # noqa: E402
from monowheel_sim.model.distributed import local_client, simulate_distributed  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--vehicles', type=int, default=4096)
    parser.add_argument('--duration', type=float, default=2.0, help='sim time [s]')
    parser.add_argument('--workers', type=int, nargs='+', default=[1, 2, 4])
    parser.add_argument('--tasks', type=int, default=200, help='tiny tasks for the overhead')
    args = parser.parse_args(argv)
    p = MonowheelParams()
    batch = BatchModel.sweep(p, body_cog_distance=np.linspace(0.2, 0.4, args.vehicles))
    x0 = np.zeros((batch.n, 4))
    x0[:, 0] = 0.5 * np.pi - p.body_cog_angle
    x0[:, 3] = 3.0 / p.wheel_radius
    kwargs = {'dt': 1e-3, 'brake_torque': 100.0, 'initial_state': x0, 'every': 100}
    steps = args.vehicles * round(args.duration / 1e-3)
    print(f'{args.vehicles} vehicles x {args.duration:g} s at 1 ms = {steps:.3g} vehicle-steps; '
          f'nproc {os.cpu_count()}, load average {os.getloadavg()[0]:.2f}')
    before = cpu_times()
    simulate_batch(batch, 0.01, **kwargs)  # compile or load the kernel: not timed
    rows = []
    t0 = time.perf_counter()
    ref = simulate_batch(batch, args.duration, **kwargs)
    single = time.perf_counter() - t0
    rows.append(('this process, numba on every core', single, ''))
    # Workers inherit the environment: one numba thread each, so that N workers use N cores.
    os.environ['NUMBA_NUM_THREADS'] = '1'
    overhead = None
    for n in args.workers:
        with local_client(n) as client:
            simulate_distributed(batch, 0.01, client=client, **kwargs)  # warm up the workers
            t0 = time.perf_counter()
            got = simulate_distributed(batch, args.duration, client=client, **kwargs)
            wall = time.perf_counter() - t0
            same = 'bit for bit' if np.array_equal(got.state, ref.state) and np.array_equal(
                got.maximum, ref.maximum) else 'DIFFERENT'
            rows.append((f'LocalCluster, {n} worker process{"es" if n > 1 else ""}, '
                         f'{4 * n} tasks', wall, same))
            if n == max(args.workers):
                tiny = BatchModel([p] * args.tasks)
                simulate_distributed(tiny, 1e-3, client=client, tasks=args.tasks)
                t0 = time.perf_counter()
                simulate_distributed(tiny, 1e-3, client=client, tasks=args.tasks)
                overhead = (time.perf_counter() - t0) / args.tasks
            client.cluster.close()
    print('\n| run | wall time | vehicle-steps/s | speed-up | result |')
    print('| --- | --- | --- | --- | --- |')
    for name, wall, same in rows:
        print(f'| {name} | {wall:.2f} s | {steps / wall:.3g} | {single / wall:.2f}x | '
              f'{same or "the reference"} |')
    if overhead is not None:
        print(f'\noverhead per task ({args.tasks} tasks of one vehicle-step, '
              f'{max(args.workers)} workers): {overhead * 1e3:.2f} ms')
    print(f'\n{machine(before, cpu_times())}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
