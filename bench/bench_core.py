# Copyright 2026 monowheel_sim developers
# SPDX-License-Identifier: Apache-2.0
"""Benchmark of the model core (not a test): scalar step cost and batch throughput.

Prints microseconds per scalar RK4 step (moving, and at rest with the rolling element stuck)
and vehicle-steps per second of the batch integrator for a few batch sizes, for the same
default vehicle and the same 1 ms step. No ROS. Run: ``.venv/bin/python bench/bench_core.py``.
"""

from __future__ import annotations

import argparse
from functools import partial
import os
import time

import numpy as np

from monowheel_sim.model import MonowheelModel, MonowheelParams, advance
from monowheel_sim.model.batch import BatchModel


def _per_call(fn, n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def main() -> int:
    """Run the benchmark and print the numbers."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--steps', type=int, default=20000, help='scalar steps per case')
    parser.add_argument('--batch-steps', type=int, default=100, help='steps per batch case')
    args = parser.parse_args()
    print(f'load average at the start: {" ".join(f"{v:.2f}" for v in os.getloadavg())}')
    model = MonowheelModel(MonowheelParams())
    for name, x, ce in (('moving (3 m/s)', (0.1, 0.0, 0.5, 4.0), 2.0),
                        ('at rest, wheel stuck', (0.0, 0.0, 0.0, 0.0), 0.05)):
        checked = _per_call(lambda x=x, ce=ce: model.step(x, ce, 0.0, 1e-3), args.steps)
        raw = _per_call(lambda x=x, ce=ce: advance(model, x, ce, 0.0, 1e-3), args.steps)
        print(f'scalar step, {name}: {checked * 1e6:.2f} us (step), {raw * 1e6:.2f} us '
              '(advance, inputs not re-checked)')
    base = MonowheelParams()
    for side in (10, 32, 100):
        batch = BatchModel.sweep(base, body_cog_distance=np.linspace(0.1, 0.5, side),
                                 gear_ratio=np.linspace(2.0, 8.0, side))
        x = np.tile([0.0, 0.0, 0.0, 3.0], (batch.n, 1))
        ce = np.full(batch.n, 1.0)
        cb = np.zeros(batch.n)
        t = _per_call(partial(batch.step, x, ce, cb, 1e-3), args.batch_steps)
        print(f'batch step, {batch.n} vehicles moving: {t * 1e3:.3f} ms per step, '
              f'{batch.n / t:.3g} vehicle-steps/s, {t / batch.n * 1e9:.0f} ns per vehicle-step')
    print(f'load average at the end: {" ".join(f"{v:.2f}" for v in os.getloadavg())}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
