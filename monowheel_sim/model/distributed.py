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
"""Sweeps past one machine: a batch's vehicles over a Dask cluster, and Monte Carlo studies.

:func:`simulate_distributed` splits a :class:`~.batch.BatchModel`'s vehicles into contiguous
tasks, runs :func:`~.batch.simulate_batch` on each in a Dask worker and joins the results in
order. A vehicle's run depends on its own parameters, couples and start only, so the result is
:func:`~.batch.simulate_batch`'s bit for bit, however the vehicles are split
(``test/test_model_distributed.py``).

:func:`brake_loop_probability` is a Monte Carlo study on top: vehicles drawn from parameter
distributions, each braking from a speed, and the share of them whose frame goes beyond the
criterion (by default over the top: the rider loops), with a Wilson score interval.

The client is a ``dask.distributed.Client``: :func:`local_client` starts a LocalCluster on
this machine bound to the loopback interface; a ``Client('tcp://scheduler:8786')`` of a
real cluster works the same (``docs/model.md``). Dask is the ``[dask]`` extra; this module
imports it only when a function is called.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
import itertools
import math
from typing import Any

import numpy as np
import numpy.typing as npt

from .analysis import CRITERIA, Criterion, frame_angle_limit
from .batch import BatchModel, BatchResult, Profile, simulate_batch
from .dynamics import Variant
from .errors import InputError, ParameterError
from .params import PARAMETER_NAMES, MonowheelParams

__all__ = ['DISTRIBUTIONS', 'Distribution', 'MonteCarloResult', 'brake_loop_probability',
           'local_client', 'parse_distributions', 'simulate_distributed', 'wilson_interval']

Array = npt.NDArray[np.float64]


def local_client(workers: int, *, threads_per_worker: int = 1) -> Any:
    """Return a ``dask.distributed.Client`` of a LocalCluster of ``workers`` processes.

    Scheduler, workers and nanny bind to 127.0.0.1, and there is no dashboard: nothing listens
    beyond this machine. Close it (``client.close()`` then ``client.cluster.close()``, or use
    it as a context manager) when done.
    """
    import dask.distributed

    if workers < 1:
        msg = f'workers: must be >= 1, got {workers!r}'
        raise ValueError(msg)
    dd: Any = dask.distributed  # untyped: its calls are not checked
    cluster = dd.LocalCluster(n_workers=workers, threads_per_worker=threads_per_worker,
                              processes=True, host='127.0.0.1', dashboard_address=None)
    return dd.Client(cluster)


class _Slice:
    """A couple profile of all N vehicles, cut to vehicles [start, stop) (picklable)."""

    def __init__(self, profile: Profile, start: int, stop: int, n: int) -> None:
        self.profile, self.start, self.stop, self.n = profile, start, stop, n

    def cut(self, value: npt.ArrayLike) -> npt.ArrayLike:
        a = np.asarray(value, dtype=float)
        if a.ndim == 0:
            return float(a)
        if a.shape != (self.n,):
            msg = f'a couple must be a number or an array of shape ({self.n},), got {a.shape}'
            raise InputError(msg)
        return a[self.start:self.stop]

    def __call__(self, t: float) -> npt.ArrayLike:
        assert callable(self.profile)
        return self.cut(self.profile(t))


def _chunk_profile(profile: Profile, start: int, stop: int, n: int) -> Profile:
    piece = _Slice(profile, start, stop, n)
    return piece if callable(profile) else piece.cut(profile)


def _run_chunk(params: Sequence[MonowheelParams], variant: Variant, duration: float,
               kwargs: dict[str, Any]) -> BatchResult:
    """One task: :func:`simulate_batch` of the vehicles ``params`` (in a Dask worker)."""
    return simulate_batch(BatchModel(params, variant), duration, **kwargs)


def simulate_distributed(model: BatchModel, duration: float, *, client: Any,
                         tasks: int | None = None, dt: float = 1e-3,
                         engine_torque: Profile = 0.0, brake_torque: Profile = 0.0,
                         initial_state: npt.ArrayLike = (0.0, 0.0, 0.0, 0.0),
                         apply_limits: bool = True, every: int = 1) -> BatchResult:
    """:func:`~.batch.simulate_batch` over the Dask ``client``'s cluster, bit for bit.

    The vehicles are split into ``tasks`` contiguous groups (default: four per worker, at
    most one per vehicle), one Dask task each; couples given per vehicle (arrays (N,), or
    functions of time returning them) and per-vehicle initial states are cut to each group.
    The arguments are :func:`~.batch.simulate_batch`'s.
    """
    n = model.n
    if tasks is None:
        tasks = 4 * max(1, len(client.scheduler_info().get('workers', {})))
    if isinstance(tasks, bool) or not isinstance(tasks, int) or tasks < 1:
        msg = f'tasks: must be an integer >= 1, got {tasks!r}'
        raise InputError(msg)
    tasks = min(tasks, n)
    x0 = np.asarray(initial_state, dtype=float)
    bounds = np.linspace(0, n, tasks + 1).round().astype(int)
    futures = []
    for start, stop in itertools.pairwise(int(b) for b in bounds):
        kwargs = {'dt': dt, 'apply_limits': apply_limits, 'every': every,
                  'engine_torque': _chunk_profile(engine_torque, start, stop, n),
                  'brake_torque': _chunk_profile(brake_torque, start, stop, n),
                  'initial_state': x0 if x0.ndim == 1 else x0[start:stop]}
        futures.append(client.submit(_run_chunk, model.params[start:stop], model.variant,
                                     duration, kwargs, pure=False))
    parts: list[BatchResult] = client.gather(futures)
    return BatchResult(parts[0].time, np.concatenate([p.state for p in parts], axis=1),
                       np.concatenate([p.minimum for p in parts], axis=0),
                       np.concatenate([p.maximum for p in parts], axis=0),
                       np.concatenate([p.departed for p in parts], axis=0))


# ---------------------------------------------------------------------- Monte Carlo

#: The distributions a parameter can be drawn from, and what their two numbers are.
DISTRIBUTIONS = {'normal': ('mean', 'standard deviation'), 'uniform': ('low', 'high')}


@dataclass(frozen=True)
class Distribution:
    """A parameter's distribution: ``kind`` (normal, uniform) and its two numbers ``a``, ``b``."""

    kind: str
    a: float
    b: float

    def __post_init__(self) -> None:
        """Check the kind and the numbers."""
        if self.kind not in DISTRIBUTIONS:
            msg = f'distribution {self.kind!r}: expected one of {", ".join(DISTRIBUTIONS)}'
            raise ValueError(msg)
        if not (math.isfinite(self.a) and math.isfinite(self.b)):
            msg = f'{self.kind}: the numbers must be finite, got {self.a!r}, {self.b!r}'
            raise ValueError(msg)
        if self.kind == 'normal' and self.b < 0.0:
            msg = f'normal: the standard deviation must be >= 0, got {self.b!r}'
            raise ValueError(msg)
        if self.kind == 'uniform' and self.b < self.a:
            msg = f'uniform: high must be >= low, got {self.a!r}, {self.b!r}'
            raise ValueError(msg)

    def sample(self, rng: np.random.Generator, n: int) -> Array:
        """Draw ``n`` values."""
        if self.kind == 'normal':
            return rng.normal(self.a, self.b, n)
        return rng.uniform(self.a, self.b, n)


def parse_distributions(text: str) -> dict[str, Distribution]:
    """Parse ``"NAME=KIND:A:B, ..."`` (e.g. ``body_cog_distance=normal:0.3:0.02``).

    NAME is a vehicle parameter (:class:`MonowheelParams`), KIND normal (A mean, B standard
    deviation) or uniform (A low, B high). Raises ValueError, naming the item, if bad.
    """
    out: dict[str, Distribution] = {}
    items = [item.strip() for item in text.split(',') if item.strip()]
    if not items:
        msg = 'no distribution given (expected NAME=KIND:A:B, ...)'
        raise ValueError(msg)
    for item in items:
        name, sep, spec = item.partition('=')
        name = name.strip()
        parts = spec.split(':')
        if not sep or len(parts) != 3:
            msg = f'{item!r}: expected NAME=KIND:A:B'
            raise ValueError(msg)
        if name not in PARAMETER_NAMES:
            msg = f'{item!r}: {name!r} is not a vehicle parameter'
            raise ValueError(msg)
        if name in out:
            msg = f'{item!r}: {name} is given twice'
            raise ValueError(msg)
        try:
            a, b = float(parts[1]), float(parts[2])
        except ValueError:
            msg = f'{item!r}: A and B must be numbers'
            raise ValueError(msg) from None
        try:
            out[name] = Distribution(parts[0].strip(), a, b)
        except ValueError as exc:
            msg = f'{item!r}: {exc}'
            raise ValueError(msg) from None
    return out


def wilson_interval(hits: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Return the Wilson score interval (low, high) of a proportion ``hits``/``n`` (95 %)."""
    if n <= 0:
        return 0.0, 1.0
    p = hits / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    # At 0 and at n the bound is exactly 0 or 1 (rounding would leave 1e-18 off it).
    low = 0.0 if hits == 0 else max(0.0, centre - half)
    high = 1.0 if hits == n else min(1.0, centre + half)
    return low, high


@dataclass(frozen=True)
class MonteCarloResult:
    """A Monte Carlo estimate: ``hits`` of ``n`` valid vehicles beyond the criterion.

    ``probability`` = hits / n with its 95 % Wilson interval (``low``, ``high``); ``invalid``
    draws (parameter combinations the model refuses) were left out and are counted.
    ``left_rolling`` of the n vehicles' tyres slid or lifted off during the brake (their
    stops are skids, not the rolling model's), ``hits_left_rolling`` of the hits among them.
    """

    criterion: Criterion
    speed: float
    brake_torque: float | None
    n: int
    hits: int
    invalid: int
    probability: float
    low: float
    high: float
    left_rolling: int = 0
    hits_left_rolling: int = 0


def _draw(base: MonowheelParams, distributions: Mapping[str, Distribution], n: int,
          seed: int) -> tuple[list[MonowheelParams], int]:
    rng = np.random.default_rng(seed)
    columns = {name: d.sample(rng, n) for name, d in distributions.items()}
    fields = base.to_dict()
    vehicles, invalid = [], 0
    for i in range(n):
        try:
            vehicles.append(MonowheelParams(**{**fields, **{name: float(col[i])
                                                            for name, col in columns.items()}}))
        except ParameterError:
            invalid += 1
    return vehicles, invalid


def brake_loop_probability(base: MonowheelParams, distributions: Mapping[str, Distribution], *,
                           samples: int, seed: int, speed: float,
                           brake_torque: float | None = None,
                           criterion: Criterion = 'over the top', duration: float = 4.0,
                           dt: float = 2e-3, client: Any = None,
                           tasks: int | None = None) -> MonteCarloResult:
    """Estimate the probability that a brake from ``speed`` swings the frame beyond a criterion.

    ``samples`` vehicles are drawn (seeded by ``seed``) from ``distributions`` around ``base``;
    each rolls at ``speed`` [m/s] with its frame hanging and brakes with ``brake_torque`` [N m]
    (default: each vehicle's largest) for ``duration`` [s], within its limits, as in
    :func:`~.analysis.brake_overturn_speed`; a hit is a frame beyond ``criterion`` (over the
    top by default: the frame goes round, the rider loops). With a ``client`` the batch runs
    over its cluster (:func:`simulate_distributed`), with the same result.
    """
    if criterion not in CRITERIA:
        msg = f'criterion: must be one of {", ".join(CRITERIA)}, got {criterion!r}'
        raise ValueError(msg)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        msg = f'samples: must be an integer >= 1, got {samples!r}'
        raise ValueError(msg)
    if not (math.isfinite(speed) and speed >= 0.0):
        msg = f'speed: must be finite and >= 0 m/s, got {speed!r}'
        raise ValueError(msg)
    vehicles, invalid = _draw(base, distributions, samples, seed)
    hits = left = hits_left = 0
    if vehicles:
        batch = BatchModel(vehicles)
        # Hanging on each vehicle's road: theta1 is measured from the road's normal.
        hanging = np.array([0.5 * math.pi - p.body_cog_angle + p.road_grade for p in vehicles])
        x0 = np.zeros((batch.n, 4))
        x0[:, 0] = hanging
        x0[:, 3] = speed / np.array([p.wheel_radius for p in vehicles])
        cb = (np.array([p.max_brake_torque for p in vehicles]) if brake_torque is None
              else float(brake_torque))
        every = max(1, math.ceil(duration / dt))
        run: Callable[..., BatchResult] = simulate_batch
        extra: dict[str, Any] = {}
        if client is not None:
            run, extra = simulate_distributed, {'client': client, 'tasks': tasks}
        result = run(batch, duration, dt=dt, brake_torque=cb, initial_state=x0, every=every,
                     **extra)
        hit = result.maximum[:, 0] > hanging + frame_angle_limit(criterion)
        hits = int(np.count_nonzero(hit))
        left = int(np.count_nonzero(~result.rolled))
        hits_left = int(np.count_nonzero(hit & ~result.rolled))
    n = len(vehicles)
    low, high = wilson_interval(hits, n)
    return MonteCarloResult(criterion, speed, brake_torque, n, hits, invalid,
                            hits / n if n else math.nan, low, high, left, hits_left)
