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
"""How a world of N vehicles should step a publish period (not a test; issue 13's question).

A world takes one publish period at a time: 10 steps of 1 ms, each vehicle's couples held.
Three ways, for N vehicles of different parameters, each timed over ``--periods`` periods:

1. one :class:`~monowheel_sim.world.stepper.Stepper` per vehicle, ``run(10)`` each (what
   sim_node does for its one vehicle: the scalar model in CPython);
2. one :class:`~monowheel_sim.model.batch.CompiledVehicle` per vehicle, one call of 10 steps
   each (the scalar step compiled);
3. one :class:`~monowheel_sim.model.batch.BatchModel` of all N, ``step(..., steps=10)``: one
   kernel call per period for every vehicle, over all cores.

The three end in the same states bit for bit (checked). Printed: wall time per period and per
vehicle-period, and which way is fastest for each N.

Run: ``.venv/bin/python bench/bench_world_step.py`` (no ROS).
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

from monowheel_sim.model import MonowheelModel, MonowheelParams  # noqa: E402
from monowheel_sim.model.batch import BatchModel, CompiledVehicle  # noqa: E402
from monowheel_sim.world.stepper import Stepper  # noqa: E402

STEPS = 10  # a publish period of 10 ms at 1 kHz
DT = 1e-3


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--sizes', type=int, nargs='+', default=[1, 2, 4, 8, 16, 64, 256])
    parser.add_argument('--periods', type=int, default=200)
    args = parser.parse_args(argv)
    print(f'nproc {os.cpu_count()}, load average {os.getloadavg()[0]:.2f}; {args.periods} '
          f'periods of {STEPS} steps of {DT * 1e3:g} ms')
    warm = BatchModel([MonowheelParams()])
    warm.step(np.zeros((1, 4)), 1.0, 0.0, DT, steps=STEPS)  # compile or load: not timed
    CompiledVehicle(MonowheelModel(MonowheelParams())).run((0.0, 0.0, 0.0, 1.0), 1.0, 0.0, DT,
                                                           1)
    print('\n| vehicles | Steppers (CPython) | CompiledVehicle per vehicle | one batch call | '
          'fastest |')
    print('| --- | --- | --- | --- | --- |')
    for n in args.sizes:
        batch = BatchModel.sweep(MonowheelParams(), body_cog_distance=np.linspace(0.25, 0.35, n))
        models = [MonowheelModel(p) for p in batch.params]
        x0 = np.zeros((n, 4))
        x0[:, 3] = np.linspace(1.0, 5.0, n)
        ce = np.linspace(0.5, 2.0, n)
        times = {}
        # 1. Steppers.
        steppers = [Stepper(m, DT, tuple(x0[i])) for i, m in enumerate(models)]
        for i, s in enumerate(steppers):
            s.command('torque', float(ce[i]))
        t0 = time.perf_counter()
        for _ in range(args.periods):
            for s in steppers:
                s.run(STEPS)
        times['Steppers (CPython)'] = time.perf_counter() - t0
        # 2. CompiledVehicle per vehicle.
        vehicles = [CompiledVehicle(m) for m in models]
        xs = [x0[i].copy() for i in range(n)]
        t0 = time.perf_counter()
        for _ in range(args.periods):
            for i, v in enumerate(vehicles):
                xs[i] = v.run(xs[i], ce[i], 0.0, DT, STEPS)[-1]
        times['CompiledVehicle per vehicle'] = time.perf_counter() - t0
        # 3. One batch call per period.
        x = x0.copy()
        t0 = time.perf_counter()
        for _ in range(args.periods):
            x = batch.step(x, ce, 0.0, DT, steps=STEPS)
        times['one batch call'] = time.perf_counter() - t0
        same = (np.array_equal(np.array([s.state for s in steppers]), x)
                and np.array_equal(np.array(xs), x))
        if not same:
            print(f'| {n} | the three ways DIFFER | | | |')
            return 1
        cells = [f'{t / args.periods * 1e6:.0f} us ({t / args.periods / n * 1e6:.1f} per '
                 'vehicle)' for t in times.values()]
        fastest = min(times, key=lambda k: times[k])
        print(f'| {n} | {" | ".join(cells)} | {fastest} |')
    print('\n(per period of all vehicles; the three end in the same states, bit for bit)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
