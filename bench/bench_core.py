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
"""Benchmark of the model core (not a test): scalar step cost and batch throughput.

Prints microseconds per scalar RK4 step (moving, and at rest with the rolling element stuck),
then for the batch integrator (numba-compiled, parallel over the cores): the first call's cost
(compilation, or loading the cache), vehicle-steps per second for a few batch sizes with one
thread and with all, for constant couples and for couples given as a function of time, and the
wall time of a 100 x 100 design sweep of a 10 s launch-and-stop manoeuvre
(``analysis.manoeuvre_map``). The same vehicle and 1 ms step throughout. No ROS.
Run: ``.venv/bin/python bench/bench_core.py``.

``--vehicle neutral`` measures the default vehicle with the powertrain's parameters neutral
(an ideal drivetrain, no rev limiter): the physics of the model before the powertrain, to
compare the code's cost with its earlier versions; ``default`` (the default) the default
vehicle as it is.

``--before DIR`` compares, in one process and alternating, with the model core of an older
tree (DIR holds its ``monowheel_sim/``, e.g. ``git archive 35259f7 | tar -x -C DIR``): the
scalar step and the batch throughput of both, each measured in turn several times, best of
each. On a shared machine that compares like with like where separate runs minutes apart do
not (other processes come and go). Without further options it runs only the comparison.
"""

from __future__ import annotations

import argparse
import atexit
import dataclasses
import importlib
import math
import os
from pathlib import Path
import shutil
import sys
import tempfile
import time
import types

import numpy as np

from monowheel_sim.model import MonowheelModel, MonowheelParams, advance
from monowheel_sim.model.analysis import manoeuvre_map
from monowheel_sim.model.batch import BatchModel, simulate_batch

try:
    import numba
except ImportError:  # the batch then runs in CPython
    numba = None


def _per_call(fn, n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def _best(fn, repeats: int) -> float:
    best = float('inf')
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _profile(t: float) -> float:
    return 1.0 if t < 0.5 else -1.0


def _import_before(tree: Path) -> types.ModuleType:
    """Import the older tree's ``monowheel_sim.model`` under another name (a copy in /tmp)."""
    root = Path(tempfile.mkdtemp(prefix='bench_before_'))
    atexit.register(shutil.rmtree, root, True)
    shutil.copytree(tree / 'monowheel_sim', root / 'monowheel_before')
    sys.path.insert(0, str(root))
    return importlib.import_module('monowheel_before.model')


def compare(tree: Path, rounds: int) -> None:
    """In-process comparison with the model core of ``tree`` (see the module docstring)."""
    old = _import_before(tree)
    old_integrator = importlib.import_module('monowheel_before.model.integrator')
    old_batch = importlib.import_module('monowheel_before.model.batch')
    now = MonowheelParams()
    neutral = dataclasses.replace(now, drivetrain_efficiency=1.0, max_engine_speed=1e9)
    scalar = {'before': (old.MonowheelModel(old.MonowheelParams()), old_integrator.advance),
              'neutral': (MonowheelModel(neutral), advance),
              'default': (MonowheelModel(now), advance)}
    grid = {'body_cog_distance': np.linspace(0.1, 0.5, 32),
            'gear_ratio': np.linspace(2.0, 8.0, 32)}
    batches = {'before': (old_batch.BatchModel.sweep(old.MonowheelParams(), **grid),
                          old_batch.simulate_batch),
               'neutral': (BatchModel.sweep(neutral, **grid), simulate_batch),
               'default': (BatchModel.sweep(now, **grid), simulate_batch)}
    for batch, run in batches.values():
        run(batch, 1e-3)  # compile or load each kernel first
    cases = (('moving (3 m/s)', (0.1, 0.0, 0.5, 4.0), 2.0),
             ('at rest, wheel stuck', (0.0, 0.0, 0.0, 0.0), 0.05))
    best: dict[tuple[str, str], float] = {}
    for _ in range(rounds):
        for case, x, ce in cases:
            for name, (model, step) in scalar.items():
                # The older tree's state is 4 values, today's 8 (a rolling tyre's 4 padded).
                xs = x if name == 'before' else model.check_state(x)
                t = _per_call(lambda m=model, f=step, x=xs, ce=ce: f(m, x, ce, 0.0, 1e-3), 5000)
                best[(case, name)] = min(best.get((case, name), math.inf), t)
        for name, (batch, run) in batches.items():
            x0 = np.tile([0.0, 0.0, 0.0, 3.0], (batch.n, 1))
            t = _best(lambda b=batch, f=run, x=x0: f(b, 2.0, engine_torque=1.0,
                                                      initial_state=x, every=2000), 1)
            best[('batch', name)] = min(best.get(('batch', name), math.inf), t)
    for case, _, _ in cases:
        ref = best[(case, 'before')]
        print(f'scalar advance, {case}: ' + ', '.join(
            f'{n} {best[(case, n)] * 1e6:.2f} us ({best[(case, n)] / ref:.2f}x)'
            for n in scalar))
    ref = best[('batch', 'before')]
    n = batches['before'][0].n
    print(f'batch, {n} vehicles moving, constant couple, all threads: ' + ', '.join(
        f'{name} {n * 2000 / best[("batch", name)]:.3g} vehicle-steps/s '
        f'({ref / best[("batch", name)]:.2f}x)' for name in batches))
    print(f'(best of {rounds} rounds, each case in turn; x: cost relative to before for the '
          'scalar step, throughput relative to before for the batch)')
    _sliding(grid, rounds)


#: A skid on ice: mu_s 0.1, mu_k 0.05; locked-brake from 20 m/s, the tyre slides throughout.
ICE = {'friction_coefficient': 0.1, 'kinetic_friction_coefficient': 0.05}


def _sliding(grid: dict[str, np.ndarray], rounds: int) -> None:
    """Scalar step and batch throughput with the tyre sliding (no older tree to compare)."""
    ice = dataclasses.replace(MonowheelParams(), **ICE)
    model = MonowheelModel(ice)
    x = model.check_state((0.0, 0.0, 0.0, 0.0, 0.0, 10.0, 0.0, 0.0))
    scalar = min(_per_call(lambda: advance(model, x, 0.0, 600.0, 1e-3), 5000)
                 for _ in range(rounds))
    batch = BatchModel.sweep(ice, **grid)
    x0 = np.tile([0.0, 0.0, 0.0, 20.0 / ice.wheel_radius], (batch.n, 1))
    simulate_batch(batch, 1e-3)
    t = min(_best(lambda: simulate_batch(batch, 2.0, brake_torque=600.0, initial_state=x0,
                                         every=2000), 1) for _ in range(rounds))
    run = simulate_batch(batch, 2.0, brake_torque=600.0, initial_state=x0, every=2000)
    share = float(np.mean(np.abs(run.state[-1, :, 5]) > 0.0))
    print(f'scalar advance, sliding (brake locked on ice): {scalar * 1e6:.2f} us')
    print(f'batch, {batch.n} vehicles sliding (600 N m brake from 20 m/s on ice, '
          f'{share:.0%} still sliding at 2 s), all threads: {batch.n * 2000 / t:.3g} '
          'vehicle-steps/s')


def main() -> int:
    """Run the benchmark and print the numbers."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--steps', type=int, default=20000, help='scalar steps per case')
    parser.add_argument('--repeats', type=int, default=3, help='best of this many batch runs')
    parser.add_argument('--sides', type=int, nargs='+', default=[10, 32, 100],
                        help='batch sizes, as grid sides (default: %(default)s vehicles per '
                        'side)')
    parser.add_argument('--sweep-side', type=int, default=100,
                        help='vehicles per side of the design sweep (default: %(default)s)')
    parser.add_argument('--vehicle', choices=('default', 'neutral'), default='default',
                        help='the default vehicle, or with an ideal drivetrain and no rev '
                        'limiter (default: %(default)s)')
    parser.add_argument('--before', type=Path, default=None, metavar='DIR',
                        help='compare in one process with the model core of the tree in DIR')
    parser.add_argument('--rounds', type=int, default=7,
                        help='rounds of the comparison (default: %(default)s)')
    args = parser.parse_args()
    print(f'load average at the start: {" ".join(f"{v:.2f}" for v in os.getloadavg())}')
    if args.before is not None:
        compare(args.before, args.rounds)
        print(f'load average at the end: {" ".join(f"{v:.2f}" for v in os.getloadavg())}')
        return 0
    base = MonowheelParams()
    if args.vehicle == 'neutral':
        base = dataclasses.replace(base, drivetrain_efficiency=1.0, max_engine_speed=1e9)
    print(f'vehicle: {args.vehicle}')
    model = MonowheelModel(base)
    for name, x, ce in (('moving (3 m/s)', (0.1, 0.0, 0.5, 4.0), 2.0),
                        ('at rest, wheel stuck', (0.0, 0.0, 0.0, 0.0), 0.05)):
        checked = _per_call(lambda x=x, ce=ce: model.step(x, ce, 0.0, 1e-3), args.steps)
        xs = model.check_state(x)
        raw = _per_call(lambda x=xs, ce=ce: advance(model, x, ce, 0.0, 1e-3), args.steps)
        print(f'scalar step, {name}: {checked * 1e6:.2f} us (step), {raw * 1e6:.2f} us '
              '(advance, inputs not re-checked)')
    batch = BatchModel.sweep(base, body_cog_distance=np.linspace(0.1, 0.5, 4),
                             gear_ratio=np.linspace(2.0, 8.0, 4))
    t0 = time.perf_counter()
    simulate_batch(batch, 1e-3)
    print(f'batch first call (compiles, or loads the cached kernel): '
          f'{time.perf_counter() - t0:.2f} s')
    threads = numba.get_num_threads() if numba else 1
    for side in args.sides:
        batch = BatchModel.sweep(base, body_cog_distance=np.linspace(0.1, 0.5, side),
                                 gear_ratio=np.linspace(2.0, 8.0, side))
        x0 = np.tile([0.0, 0.0, 0.0, 3.0], (batch.n, 1))
        steps = max(10, min(2000, int(2e7 / batch.n)))
        for n_threads in sorted({1, threads}):
            if numba:
                numba.set_num_threads(n_threads)
            for label, couple in (('constant couple', 1.0), ('couple(t)', _profile)):
                t = _best(lambda c=couple, b=batch, x=x0, k=steps: simulate_batch(
                    b, k * 1e-3, engine_torque=c, initial_state=x, every=k), args.repeats)
                rate = batch.n * steps / t
                print(f'batch, {batch.n} vehicles moving, {n_threads} thread(s), {label}: '
                      f'{rate:.3g} vehicle-steps/s ({t / steps / batch.n * 1e9:.0f} ns per '
                      f'vehicle-step; {steps} steps)')
    if numba:
        numba.set_num_threads(threads)
    side = args.sweep_side
    x0, y0 = base.body_cog_distance, base.gear_ratio
    t0 = time.perf_counter()
    result = manoeuvre_map(base, 'body_cog_distance', np.linspace(0.5 * x0, 1.5 * x0, side),
                           'gear_ratio', np.linspace(0.5 * y0, 1.5 * y0, side))
    t = time.perf_counter() - t0
    steps = round(result.duration / result.dt)
    print(f'design sweep, {side} x {side} vehicles, {result.duration:g} s manoeuvre at '
          f'{result.dt * 1e3:g} ms ({side * side * steps:.3g} vehicle-steps), {threads} '
          f'thread(s): {t:.1f} s wall, {side * side * steps / t:.3g} vehicle-steps/s')
    print(f'load average at the end: {" ".join(f"{v:.2f}" for v in os.getloadavg())}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
