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
"""Many vehicles at once (parameter sweeps, design studies), compiled and over all cores.

:class:`BatchModel` holds N vehicles (any mix of parameters, one variant). Each vehicle is
advanced by the scalar model's own step, :func:`~monowheel_sim.model.integrator.advance_vehicle`
(classical RK4 with the contact mode fixed within a step and stick/slip events located inside
it), compiled with numba and run in parallel over the vehicles (:mod:`.compiled`; without
numba the same code runs in CPython, slowly). ``test/test_model_batch.py`` checks that a
batch and the scalar model give identical trajectories.

States are arrays of shape (N, 8) in the model's state order (theta1, theta2, theta1_dot,
theta2_dot, slip, slip_speed, clearance, clearance_rate) [rad, rad/s, m, m/s]; an initial
state may be given as (N, 4) or (4,) for tyres rolling on the road. Couples are arrays of
shape (N,) or scalars [N m].
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
import math
from typing import Any

import numpy as np
import numpy.typing as npt

from .actuators import limit_values
from .compiled import Kernel, prange
from .dynamics import Coefficients, Variant, engine_speed
from .errors import InputError
from .integrator import advance_vehicle
from .monowheel import MonowheelModel
from .params import MonowheelParams

__all__ = ['BatchModel', 'BatchResult', 'CompiledVehicle', 'limit_couples_batch', 'simulate_batch']

Array = npt.NDArray[np.float64]

#: Largest number of couples (steps x vehicles) a profile is sampled into at once [-].
_CHUNK = 1 << 21


class BatchModel:
    """N vehicles of one variant, integrated together (see the module docstring)."""

    def __init__(self, params: Sequence[MonowheelParams], variant: Variant = 'full') -> None:
        """Build from one :class:`MonowheelParams` per vehicle (validated as usual)."""
        if len(params) == 0:
            msg = 'params: at least one vehicle is needed'
            raise ValueError(msg)
        # The scalar model computes each vehicle's coefficients: one formula for both.
        models = [MonowheelModel(p, variant) for p in params]
        self.params = tuple(params)
        self.variant: Variant = variant
        self.n = len(models)
        self._full = variant == 'full'
        self._printed = variant == 'printed'
        # Row i: vehicle i's Coefficients without the leading ``full`` and ``printed`` flags
        # (the other flags as 0 or 1).
        self._coefficients = np.array([m.c[2:] for m in models], dtype=float)

    @classmethod
    def sweep(cls, base: MonowheelParams, variant: Variant = 'full',
              **values: Sequence[float]) -> BatchModel:
        """One vehicle per combination of the given parameter values (a full grid).

        ``BatchModel.sweep(p, body_cog_distance=[0.2, 0.3], gear_ratio=[4, 5, 6])`` makes 6
        vehicles, the last named parameter varying fastest (``np.meshgrid(..., indexing='ij')``
        order).
        """
        names = list(values)
        grids = np.meshgrid(*[np.asarray(values[n], dtype=float) for n in names], indexing='ij')
        flat = [g.ravel() for g in grids]
        fields = base.to_dict()
        vehicles = []
        for k in range(flat[0].size if flat else 1):
            fields.update({n: float(f[k]) for n, f in zip(names, flat, strict=True)})
            vehicles.append(MonowheelParams(**fields))
        return cls(vehicles, variant)

    def engine_speed(self, x: Array) -> Array:
        """Engine speed relative to the frame [rad/s] of states (N, 4), per vehicle.

        The scalar model's :func:`~.dynamics.engine_speed`, given the coefficients as arrays.
        """
        c = Coefficients(self._full, self._printed, *self._coefficients.T)
        states: Any = np.asarray(x, dtype=np.float64).T  # each row a vector over vehicles
        return np.asarray(engine_speed(c, states), dtype=np.float64)

    def step(self, state: npt.ArrayLike, engine_torque: npt.ArrayLike,
             brake_torque: npt.ArrayLike, dt: float, steps: int = 1) -> Array:
        """Advance every vehicle ``steps`` steps of ``dt`` [s], couples held; return (N, 8).

        The couples are requests: each vehicle's limits act on them within every step, as in
        :func:`~monowheel_sim.model.integrator.advance`. One kernel call for all the steps
        (a world's publish period, say), bit for bit ``steps`` calls of one step.
        """
        x = _check_state(state, self.n)
        ce, cb = _check_couples(engine_torque, brake_torque, self.n)
        if not (math.isfinite(dt) and dt > 0.0):
            msg = f'dt: must be a finite number > 0 s, got {dt!r}'
            raise InputError(msg)
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
            msg = f'steps: must be an integer >= 1, got {steps!r}'
            raise InputError(msg)
        unused = np.empty((0, self.n, 8))
        _run(self._full, self._printed, self._coefficients, x, ce[:, None], cb[:, None],
             float(dt), steps, True, 0, steps, steps, False, unused, unused,
             np.empty(self.n))
        return x

    def _advance_steps(self, state: Array, engine_torque: Array, brake_torque: Array,
                       dt: float, *, steps: int, apply_limits: bool, first_step: int,
                       n_steps: int, every: int, samples: Array, envelope: Array,
                       departed: Array) -> None:
        """Advance ``state`` (N, 8) in place over ``steps`` steps of ``dt`` [s].

        ``engine_torque`` and ``brake_torque`` are (N or 1, steps or 1): per vehicle or shared
        by all, per step or held (see ``_sample``);
        step ``first_step + k + 1`` is stored into ``samples`` (m, N, 4) when it is a multiple
        of ``every`` (row (first_step + k + 1) // every) or the last of ``n_steps``;
        ``envelope`` (2, N, 4) is updated with the per-vehicle minimum and maximum over every
        step; ``departed`` (N,) holds, per vehicle, the first step after which its tyre had
        left rolling (-1 while it has not).
        """
        _run(self._full, self._printed, self._coefficients, state, engine_torque,
             brake_torque, dt, steps, apply_limits, first_step, n_steps, every, True, samples,
             envelope, departed)


def _check_state(state: npt.ArrayLike, n: int) -> Array:
    """Return a copy (N, 8) of states given as (N, 4) (rolling tyres) or (N, 8)."""
    x = np.array(state, dtype=float, order='C')  # a copy: it is advanced in place
    if x.ndim == 2 and x.shape == (n, 4):
        x = np.concatenate([x, np.zeros((n, 4))], axis=1)
    if x.shape != (n, 8) or not np.isfinite(x).all() or (x[:, 6] < 0.0).any():
        msg = (f'state: must be a finite array of shape ({n}, 4) or ({n}, 8) with clearances '
               f'>= 0, got shape {x.shape}')
        raise InputError(msg)
    return x


def _check_couples(engine_torque: npt.ArrayLike, brake_torque: npt.ArrayLike,
                   n: int) -> tuple[Array, Array]:
    """Validate couples of one step: numbers or arrays (n,); returned as (n,) arrays."""
    try:
        # Writable C-ordered copies: the kernel is compiled for exactly one array type.
        ce, cb = (np.array(np.broadcast_to(np.asarray(v, dtype=float), (n,)), order='C')
                  for v in (engine_torque, brake_torque))
    except (TypeError, ValueError) as exc:
        msg = f'engine_torque, brake_torque: must be numbers or arrays of shape ({n},): {exc}'
        raise InputError(msg) from exc
    if not (np.isfinite(ce).all() and np.isfinite(cb).all()) or (cb < 0.0).any():
        msg = 'engine_torque, brake_torque: must be finite, and brake_torque >= 0 N m'
        raise InputError(msg)
    return ce, cb


def _sample(profile: Profile, ks: range, dt: float, n: int, name: str) -> Array:
    """Couples of steps ``ks`` as the kernel takes them: (1, K) if shared, else (n, K)."""
    if not callable(profile):
        values = [np.asarray(profile, dtype=float)]
        held = True
    else:
        values = [np.asarray(profile(k * dt), dtype=float) for k in ks]
        held = False
    try:
        if all(v.ndim == 0 for v in values):
            out = np.array(values, dtype=float)[None, :]  # the same for every vehicle
        else:
            # One vehicle's steps contiguous: the kernel runs each vehicle through its steps.
            out = np.array([np.broadcast_to(v, (n,)) for v in values], dtype=float).T.copy()
    except (TypeError, ValueError) as exc:
        msg = f'{name}: must be a number or an array of shape ({n},) at every step: {exc}'
        raise InputError(msg) from exc
    if not np.isfinite(out).all() or (name == 'brake_torque' and (out < 0.0).any()):
        msg = 'engine_torque, brake_torque: must be finite, and brake_torque >= 0 N m'
        raise InputError(msg)
    return out if not held else out[:, :1]


def _vehicle(full: bool, printed: bool, limited: bool, r: Array) -> Coefficients:
    """Row ``r`` of the coefficient table as the scalar model's :class:`Coefficients`."""
    # The flags first: an expression with control flow in a call of this many arguments is
    # bytecode that numba does not compile.
    lossy = r[16] != 0.0
    jump = r[19] != 0.0
    on = r[20] != 0.0
    if not limited:
        on = False
    curve = r[27] != 0.0
    contact = r[48] != 0.0
    graded = r[52] != 0.0
    return Coefficients(
        full, printed, float(r[0]), float(r[1]), float(r[2]), float(r[3]), float(r[4]),
        float(r[5]), float(r[6]), float(r[7]), float(r[8]), float(r[9]), float(r[10]),
        float(r[11]), float(r[12]), float(r[13]), float(r[14]), float(r[15]), lossy,
        float(r[17]), float(r[18]), jump, on, float(r[21]), float(r[22]), float(r[23]),
        float(r[24]), float(r[25]), float(r[26]), curve, float(r[28]), float(r[29]),
        float(r[30]), float(r[31]), float(r[32]), float(r[33]), float(r[34]), float(r[35]),
        float(r[36]), float(r[37]), float(r[38]), float(r[39]), float(r[40]), float(r[41]),
        float(r[42]), float(r[43]), float(r[44]), float(r[45]), float(r[46]), float(r[47]),
        contact, float(r[49]), float(r[50]), float(r[51]), graded, float(r[53]), float(r[54]),
        float(r[55]))


def _run(full: bool, printed: bool, coefficients: Array, x: Array, ce: Array, cb: Array,
         dt: float, steps: int, apply_limits: bool, first_step: int, n_steps: int,
         every: int, record: bool, samples: Array, envelope: Array, departed: Array) -> None:
    """Advance each vehicle (in parallel) through the steps of one chunk: the batch kernel."""
    # A couple array is (N or 1, steps or 1): per vehicle or shared, per step or held.
    e_vehicle, e_step = min(ce.shape[0] - 1, 1), min(ce.shape[1] - 1, 1)
    b_vehicle, b_step = min(cb.shape[0] - 1, 1), min(cb.shape[1] - 1, 1)
    for i in prange(x.shape[0]):
        c = _vehicle(full, printed, apply_limits, coefficients[i])
        s = (x[i, 0], x[i, 1], x[i, 2], x[i, 3], x[i, 4], x[i, 5], x[i, 6], x[i, 7])
        if record:
            lo = (envelope[0, i, 0], envelope[0, i, 1], envelope[0, i, 2], envelope[0, i, 3],
                  envelope[0, i, 4], envelope[0, i, 5], envelope[0, i, 6], envelope[0, i, 7])
            hi = (envelope[1, i, 0], envelope[1, i, 1], envelope[1, i, 2], envelope[1, i, 3],
                  envelope[1, i, 4], envelope[1, i, 5], envelope[1, i, 6], envelope[1, i, 7])
        # Steps to the next sample (no division per step); the last step is always kept.
        wait = every - first_step % every
        e_was = b_was = 0.0
        for k in range(steps):
            e = ce[i * e_vehicle, k * e_step]
            b = cb[i * b_vehicle, k * b_step]
            slip = s[4]
            s = advance_vehicle(c, s, e, b, dt, k == 0 or e != e_was or b != b_was)
            e_was, b_was = e, b
            if record:
                lo = (min(lo[0], s[0]), min(lo[1], s[1]), min(lo[2], s[2]), min(lo[3], s[3]),
                      min(lo[4], s[4]), min(lo[5], s[5]), min(lo[6], s[6]), min(lo[7], s[7]))
                hi = (max(hi[0], s[0]), max(hi[1], s[1]), max(hi[2], s[2]), max(hi[3], s[3]),
                      max(hi[4], s[4]), max(hi[5], s[5]), max(hi[6], s[6]), max(hi[7], s[7]))
                if departed[i] < 0.0 and (s[4] != slip or s[5] != 0.0 or s[6] != 0.0
                                          or s[7] != 0.0):
                    departed[i] = first_step + k + 1
                wait -= 1
                done = first_step + k + 1
                if wait == 0 or done == n_steps:
                    j = done // every if wait == 0 else done // every + 1
                    for q in range(8):
                        samples[j, i, q] = s[q]
                if wait == 0:
                    wait = every
        for q in range(8):
            x[i, q] = s[q]
            if record:
                envelope[0, i, q] = lo[q]
                envelope[1, i, q] = hi[q]


def _limit_all(printed: bool, coefficients: Array, ce: Array, cb: Array, speed: Array,
               out: Array) -> None:
    for i in prange(ce.shape[0]):
        c = _vehicle(False, printed, True, coefficients[i])
        out[0, i], out[1, i] = limit_values(c, ce[i], cb[i], speed[i])


def _steps_one(full: bool, printed: bool, limited: bool, row: Array, x: Array, ce: float,
               cb: float, dt: float, out: Array) -> None:
    """Advance one vehicle ``out.shape[0]`` steps, couples held; out[k] = state after k + 1."""
    c = _vehicle(full, printed, limited, row)
    s = (x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7])
    for k in range(out.shape[0]):
        s = advance_vehicle(c, s, ce, cb, dt, k == 0)
        for q in range(8):
            out[k, q] = s[q]


# The kernels replace their Python functions (same names, so the compiled code finds them).
# A Kernel is called like the function it wraps, but it is another type to mypy: hence the
# ignores.
_run = Kernel(_run, helpers=(_vehicle,))  # type: ignore[assignment]
_limit_all = Kernel(_limit_all, helpers=(_vehicle,))  # type: ignore[assignment]
_steps_one = Kernel(_steps_one, helpers=(_vehicle,), parallel=False)  # type: ignore[assignment]


class CompiledVehicle:
    """One vehicle's steps, compiled: the scalar model's own step, at a fraction of its cost.

    The step is :func:`~monowheel_sim.model.integrator.advance_vehicle` compiled by numba, as
    in the batch, for one vehicle and without the batch's set-up: one call takes ``steps``
    fixed steps with the couples held and returns every state. Bit for bit what the scalar
    model's :func:`~monowheel_sim.model.integrator.advance` gives
    (``test/test_model_batch.py``); without numba it runs that same code in CPython. The
    first call compiles (or loads the cache, :func:`~monowheel_sim.model.compiled.cache_dir`).
    """

    def __init__(self, model: MonowheelModel) -> None:
        """Compile (on first use) the steps of ``model`` (its vehicle, variant and limits)."""
        c = model.c
        self.model = model
        self._full, self._printed, self._limited = bool(c.full), bool(c.printed), bool(c.limited)
        self._row = np.array(c[2:], dtype=float)  # as a row of BatchModel's table

    def run(self, state: npt.ArrayLike, engine_torque: float, brake_torque: float, dt: float,
            steps: int) -> Array:
        """Return the states (steps, 8) after each of ``steps`` steps of ``dt`` [s].

        ``state`` is 8 values (:data:`~.dynamics.State`) or 4 for a tyre rolling on the road.

        ``engine_torque`` and ``brake_torque`` [N m] are the requests held over every step
        (the vehicle's limits act inside each, as in the scalar model). Raises
        :class:`~monowheel_sim.model.InputError` for a non-finite input, a negative brake,
        ``dt <= 0`` or ``steps < 1``.
        """
        x = np.asarray(state, dtype=np.float64)
        if x.shape == (4,):
            x = np.concatenate([x, np.zeros(4)])
        ce, cb, h = float(engine_torque), float(brake_torque), float(dt)
        if (x.shape != (8,) or not np.isfinite(x).all() or not math.isfinite(ce)
                or not math.isfinite(cb) or cb < 0.0 or not (h > 0.0 and math.isfinite(h))
                or steps < 1):
            msg = (f'state (4 or 8 finite values), couples (finite, brake >= 0), dt > 0 and '
                   f'steps >= 1: got {x.tolist()!r}, {ce!r}, {cb!r}, {h!r}, {steps!r}')
            raise InputError(msg)
        out = np.empty((int(steps), 8))
        _steps_one(self._full, self._printed, self._limited, self._row, x, ce, cb, h, out)
        return out


def limit_couples_batch(model: BatchModel, engine_torque: npt.ArrayLike,
                        brake_torque: npt.ArrayLike,
                        engine_speed: npt.ArrayLike) -> tuple[Array, Array]:
    """Apply the actuator limits of :func:`~monowheel_sim.model.limit_couples` per vehicle."""
    shape = (model.n,)
    try:
        ce, cb, speed = (np.array(np.broadcast_to(np.asarray(v, dtype=float), shape), order='C')
                         for v in (engine_torque, brake_torque, engine_speed))
    except (TypeError, ValueError) as exc:
        msg = f'engine_torque, brake_torque, engine_speed: must be arrays of shape {shape}'
        raise InputError(msg) from exc
    if not (np.isfinite(ce).all() and np.isfinite(cb).all() and np.isfinite(speed).all()):
        msg = 'engine_torque, brake_torque, engine_speed: must be finite'
        raise InputError(msg)
    out = np.empty((2, model.n))
    _limit_all(model._printed, model._coefficients, ce, cb, speed, out)
    return out[0], out[1]


@dataclass(frozen=True)
class BatchResult:
    """Sampled trajectories and their envelope.

    ``time`` (m,) [s] and ``state`` (m, N, 8), every ``every`` steps (and the last one);
    ``minimum`` and ``maximum`` (N, 8): each vehicle's extreme state over every step, sampled
    or not (a peak frame angle without keeping the whole trajectory). ``departed`` (N,) [s]:
    the end of the first step in which each vehicle's tyre left rolling (slid or lifted), NaN
    if it rolled throughout: a result past that time is no longer the rolling model's.
    """

    time: Array
    state: Array
    minimum: Array
    maximum: Array
    departed: Array

    @property
    def rolled(self) -> npt.NDArray[np.bool_]:
        """Per vehicle: whether the tyre rolled without slip or lift-off over the whole run."""
        return np.isnan(self.departed)


Profile = float | npt.ArrayLike | Callable[[float], npt.ArrayLike]


def simulate_batch(model: BatchModel, duration: float, *, dt: float = 1e-3,
                   engine_torque: Profile = 0.0, brake_torque: Profile = 0.0,
                   initial_state: npt.ArrayLike = (0.0, 0.0, 0.0, 0.0),
                   apply_limits: bool = True, every: int = 1) -> BatchResult:
    """Simulate every vehicle for ``duration`` s, as :func:`~monowheel_sim.model.simulate`.

    Couples are constants, arrays (N,) or functions of time returning either; sampled at the
    start of each step and held over it as the request; each vehicle's limits act on it within
    the step unless ``apply_limits`` is false.
    ``initial_state`` is (4,) for all vehicles or (N, 4). States are kept every ``every`` steps
    (and the last one).
    """
    if not (math.isfinite(duration) and duration >= 0.0):
        msg = f'duration: must be a finite number >= 0 s, got {duration!r}'
        raise InputError(msg)
    if not (math.isfinite(dt) and dt > 0.0):
        msg = f'dt: must be a finite number > 0 s, got {dt!r}'
        raise InputError(msg)
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        msg = f'every: must be an integer >= 1, got {every!r}'
        raise InputError(msg)
    n_steps = max(0, math.ceil(duration / dt - 1e-9))
    x0 = np.asarray(initial_state, dtype=float)
    x = _check_state(np.broadcast_to(x0, (model.n, x0.shape[0])) if x0.ndim == 1 else x0,
                     model.n)
    n_samples = 1 + n_steps // every + (1 if n_steps % every else 0)
    samples = np.empty((n_samples, model.n, 8))
    departed = np.full(model.n, -1.0)
    samples[0] = x
    envelope = np.stack([x, x])
    times = np.array([0.0] + [k * dt for k in range(every, n_steps + 1, every)]
                     + ([n_steps * dt] if n_steps % every else []))
    # Couples given as functions of time are sampled a chunk of steps at a time; constant
    # ones need a single kernel call for the whole run.
    timed = callable(engine_torque) or callable(brake_torque)
    chunk = max(1, _CHUNK // model.n) if timed else max(1, n_steps)
    for k0 in range(0, n_steps, chunk):
        ks = range(k0, min(n_steps, k0 + chunk))
        ce = _sample(engine_torque, ks, dt, model.n, 'engine_torque')
        cb = _sample(brake_torque, ks, dt, model.n, 'brake_torque')
        model._advance_steps(x, ce, cb, dt, steps=len(ks), apply_limits=apply_limits,
                             first_step=k0, n_steps=n_steps, every=every, samples=samples,
                             envelope=envelope, departed=departed)
    return BatchResult(times, samples, envelope[0], envelope[1],
                       np.where(departed < 0.0, np.nan, departed * dt))
