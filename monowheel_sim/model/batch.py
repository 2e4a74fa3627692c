# Copyright 2026 monowheel_sim developers
# SPDX-License-Identifier: Apache-2.0
"""Vectorised integration of many vehicles at once (parameter sweeps, design studies).

:class:`BatchModel` holds N vehicles (any mix of parameters, one variant) as numpy arrays and
advances all of them per numpy operation. It uses the very equations of
:class:`~monowheel_sim.model.MonowheelModel` (the functions :func:`~.dynamics.terms`,
:func:`~.dynamics.slipping`, ... are written for floats and arrays alike) and the same
integration scheme: classical RK4 with the contact mode fixed within a step and stick/slip
events located inside the step, per vehicle. ``test/test_model_batch.py`` checks that a batch
and the scalar model give the same trajectories.

States are arrays of shape (N, 4) in the model's state order (theta1, theta2, theta1_dot,
theta2_dot); couples are arrays of shape (N,) or scalars [N m].
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
import math
from typing import Any

import numpy as np
import numpy.typing as npt

from .dynamics import (
    MonowheelModel,
    Variant,
    both_stuck,
    brake_stuck,
    slipping,
    terms,
    wheel_stuck,
)
from .errors import InputError
from .integrator import MAX_EVENTS_PER_STEP
from .params import MonowheelParams

__all__ = ['BatchModel', 'BatchResult', 'limit_couples_batch', 'simulate_batch']

Array = npt.NDArray[np.float64]
Arrays4 = tuple[Array, Array, Array, Array]

#: The coefficient attributes of MonowheelModel that the shared equations read.
_COEFFICIENTS = ('_alpha', '_R', '_ne', '_s', '_kS', '_m11', '_m12c', '_m22', '_mrho',
                 '_mass', '_damping', '_m12s', '_gravity_moment', '_weight')


class _Coefficients:
    """The model coefficients of a set of vehicles, one array per attribute."""

    def __init__(self, full: bool, values: dict[str, Array]) -> None:
        self._full = full
        for name, value in values.items():
            setattr(self, name, value)
        self._values = values

    def take(self, idx: npt.NDArray[np.intp]) -> _Coefficients:
        return _Coefficients(self._full, {k: v[idx] for k, v in self._values.items()})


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
        self._c = _Coefficients(variant == 'full', {
            name: np.array([getattr(m, name) for m in models]) for name in _COEFFICIENTS})
        self.max_engine_torque = np.array([p.max_engine_torque for p in params])
        self.max_engine_power = np.array([p.max_engine_power for p in params])
        self.max_brake_torque = np.array([p.max_brake_torque for p in params])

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
        """Engine speed relative to the frame [rad/s], as MonowheelModel.engine_speed."""
        if self._c._full:
            return self._c._ne * (x[:, 3] - x[:, 2])
        return self._c._ne * x[:, 3]

    # ------------------------------------------------------------------ equations

    def _solve(self, c: _Coefficients, x: Arrays4, ce: Any, cb: Any, sr: Array,
               sb: Array) -> tuple[Array, ...]:
        th1, _, w1, w2 = x
        m12, f1, f2, fy0, fy1 = terms(c, th1, w1, w2, ce, np.sin, np.cos)
        if c._full:
            extra = 0.0
            brake_on = cb > 0.0
            bslip = np.where(brake_on, cb * sb, 0.0)
            sb = np.where(brake_on, sb, 1.0)
        else:
            extra, bslip, sb = cb, 0.0, np.ones_like(sr)
        slip = slipping(c, m12, f1, f2, fy0, fy1, sr, bslip, extra)
        moving = (sr != 0.0) & (sb != 0.0)
        if moving.all():
            return slip
        wheel = wheel_stuck(c, m12, f1, f2, fy0, fy1, bslip, extra)
        brake = brake_stuck(c, m12, f1, f2, fy0, fy1, sr, extra)
        both = both_stuck(c, f1, f2, fy0, extra)
        conds = [moving, (sr == 0.0) & (sb != 0.0), (sr != 0.0) & (sb == 0.0)]
        return tuple(np.select(conds, [a, b, d], default=e) + 0.0 * f1
                     for a, b, d, e in zip(slip, wheel, brake, both, strict=True))

    def _guard(self, c: _Coefficients, x: Arrays4, cb: Any, sr: Array, sb: Array,
               sol: tuple[Array, ...]) -> Array:
        """Per-vehicle margin of the mode's validity, as MonowheelModel.guard."""
        a1, a2, rr, brake, limit = sol
        _, _, w1, w2 = x
        rolling_on, brake_on = _elements(c, cb)
        inf = np.inf
        g_r = np.where(sr == 0.0, limit - np.abs(rr), sr * np.where(w2 != 0.0, w2, a2))
        ub = w2 - w1
        g_b = np.where(sb == 0.0, cb - np.abs(brake), sb * np.where(ub != 0.0, ub, a2 - a1))
        return np.minimum(np.where(rolling_on, g_r, inf), np.where(brake_on, g_b, inf))

    def _mode(self, c: _Coefficients, x: Arrays4, ce: Any, cb: Any) -> tuple[Array, Array]:
        """Per-vehicle contact mode, as MonowheelModel.mode_at (first consistent candidate)."""
        _, _, w1, w2 = x
        ub = w2 - w1
        sr = np.where(w2 > 0.0, 1.0, -1.0)
        sb = np.where(ub > 0.0, 1.0, -1.0)
        rolling_on, brake_on = _elements(c, cb)
        rest_r = (w2 == 0.0) & rolling_on
        rest_b = (ub == 0.0) & brake_on
        sr = np.where((w2 == 0.0) & ~rolling_on, 1.0, sr)
        undecided = rest_r | rest_b
        if not undecided.any():
            return sr, sb
        idx = np.flatnonzero(undecided)
        cs = c.take(idx)
        xs = tuple(v[idx] for v in x)
        ces = _take(ce, idx)
        cbs = _take(cb, idx)
        rr_, rb_ = rest_r[idx], rest_b[idx]
        sr_out, sb_out = sr[idx].copy(), sb[idx].copy()
        open_ = np.ones(idx.size, dtype=bool)
        for cand_r in (0.0, 1.0, -1.0):
            for cand_b in (0.0, 1.0, -1.0):
                tr = np.where(rr_, cand_r, sr[idx])
                tb = np.where(rb_, cand_b, sb[idx])
                ok = self._guard(cs, xs, cbs, tr, tb, self._solve(cs, xs, ces, cbs, tr, tb))
                take = open_ & (ok >= 0.0)
                sr_out[take], sb_out[take] = tr[take], tb[take]
                open_ &= ~take
        # No consistent candidate (degenerate): stick where at rest, as the scalar model.
        sr_out[open_] = np.where(rr_[open_], 0.0, sr[idx][open_])
        sb_out[open_] = np.where(rb_[open_], 0.0, sb[idx][open_])
        sr, sb = sr.copy(), sb.copy()
        sr[idx], sb[idx] = sr_out, sb_out
        return sr, sb

    def _rk4(self, c: _Coefficients, x: Arrays4, ce: Any, cb: Any, sr: Array, sb: Array,
             h: Any) -> Arrays4:
        th1, th2, w1, w2 = x
        a1, b1, *_ = self._solve(c, x, ce, cb, sr, sb)
        hh = 0.5 * h
        x2 = (th1 + hh * w1, th2 + hh * w2, w1 + hh * a1, w2 + hh * b1)
        a2, b2, *_ = self._solve(c, x2, ce, cb, sr, sb)
        x3 = (th1 + hh * x2[2], th2 + hh * x2[3], w1 + hh * a2, w2 + hh * b2)
        a3, b3, *_ = self._solve(c, x3, ce, cb, sr, sb)
        x4 = (th1 + h * x3[2], th2 + h * x3[3], w1 + h * a3, w2 + h * b3)
        a4, b4, *_ = self._solve(c, x4, ce, cb, sr, sb)
        h6 = h / 6.0
        return (th1 + h6 * (w1 + 2.0 * x2[2] + 2.0 * x3[2] + x4[2]),
                th2 + h6 * (w2 + 2.0 * x2[3] + 2.0 * x3[3] + x4[3]),
                w1 + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
                w2 + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4))

    def _margin(self, c: _Coefficients, x: Arrays4, ce: Any, cb: Any, sr: Array,
                sb: Array) -> Array:
        return self._guard(c, x, cb, sr, sb, self._solve(c, x, ce, cb, sr, sb))

    # ------------------------------------------------------------------ stepping

    def step(self, state: npt.ArrayLike, engine_torque: npt.ArrayLike,
             brake_torque: npt.ArrayLike, dt: float) -> Array:
        """Advance every vehicle by ``dt`` [s] with its couples held; return the (N, 4) state.

        The couples are used as given (apply :func:`limit_couples_batch` first).
        """
        x = np.asarray(state, dtype=float)
        if x.shape != (self.n, 4) or not np.isfinite(x).all():
            msg = f'state: must be a finite array of shape ({self.n}, 4), got shape {x.shape}'
            raise InputError(msg)
        ce = np.broadcast_to(np.asarray(engine_torque, dtype=float), (self.n,))
        cb = np.broadcast_to(np.asarray(brake_torque, dtype=float), (self.n,))
        if not (np.isfinite(ce).all() and np.isfinite(cb).all()) or (cb < 0.0).any():
            msg = 'engine_torque, brake_torque: must be finite, and brake_torque >= 0 N m'
            raise InputError(msg)
        if not (math.isfinite(dt) and dt > 0.0):
            msg = f'dt: must be a finite number > 0 s, got {dt!r}'
            raise InputError(msg)
        out = self._advance((x[:, 0], x[:, 1], x[:, 2], x[:, 3]), ce, cb, float(dt))
        return np.column_stack(out)

    def _advance(self, x: Arrays4, ce: Array, cb: Array, dt: float) -> Arrays4:
        """RK4 step with per-vehicle event location, as integrator.advance."""
        c = self._c
        result = [v.copy() for v in x]
        idx = np.arange(self.n)
        left: Any = dt
        for _ in range(MAX_EVENTS_PER_STEP):
            sr, sb = self._mode(c, x, ce, cb)
            x_end = self._rk4(c, x, ce, cb, sr, sb, left)
            g_end = self._margin(c, x_end, ce, cb, sr, sb)
            bad = g_end < 0.0
            if bad.any():
                g_start = self._margin(c, x, ce, cb, sr, sb)
                bad &= g_start >= 0.0  # no consistent mode at the start: nothing to locate
            for r, v in zip(result, x_end, strict=True):
                r[idx[~bad]] = v[~bad]
            if not bad.any():
                return tuple(result)  # type: ignore[return-value]
            # Locate each event inside the step (Illinois regula falsi, bracket kept).
            sel = np.flatnonzero(bad)
            c, x, ce, cb = c.take(sel), tuple(v[sel] for v in x), ce[sel], cb[sel]
            sr, sb, idx = sr[sel], sb[sel], idx[sel]
            left = np.broadcast_to(np.asarray(left, dtype=float), bad.shape)[sel]
            h = self._locate(c, x, ce, cb, sr, sb, g_start[sel], left, g_end[sel])
            x = _snap(self._rk4(c, x, ce, cb, sr, sb, h), sr, sb)
            left = left - h
            done = left <= 1e-15 * dt
            for r, v in zip(result, x, strict=True):
                r[idx[done]] = v[done]
            keep = np.flatnonzero(~done)
            if keep.size == 0:
                return tuple(result)  # type: ignore[return-value]
            c, x, ce, cb = c.take(keep), tuple(v[keep] for v in x), ce[keep], cb[keep]
            idx, left = idx[keep], left[keep]
        sr, sb = self._mode(c, x, ce, cb)
        for r, v in zip(result, self._rk4(c, x, ce, cb, sr, sb, left), strict=True):
            r[idx] = v
        return tuple(result)  # type: ignore[return-value]

    def _locate(self, c: _Coefficients, x: Arrays4, ce: Array, cb: Array, sr: Array,
                sb: Array, g_lo: Array, hi: Array, g_hi: Array) -> Array:
        lo = np.zeros_like(hi)
        hi = hi.copy()
        g_lo, g_hi = g_lo.copy(), g_hi.copy()
        tol = np.maximum(1e-13 * hi, 1e-16)
        side = np.zeros_like(hi)
        for _ in range(100):
            active = hi - lo > tol  # converged vehicles keep their bracket, as in the scalar
            if not active.any():
                break
            denom = g_lo - g_hi
            with np.errstate(divide='ignore', invalid='ignore'):
                mid = np.where(denom > 0.0, lo + (hi - lo) * (g_lo / denom), 0.5 * (lo + hi))
            mid = np.where((lo < mid) & (mid < hi), mid, 0.5 * (lo + hi))
            g_mid = self._margin(c, self._rk4(c, x, ce, cb, sr, sb, mid), ce, cb, sr, sb)
            up = active & (g_mid >= 0.0)
            down = active & ~(g_mid >= 0.0)
            g_hi = np.where(up & (side == -1.0), 0.5 * g_hi, g_hi)
            g_lo = np.where(down & (side == 1.0), 0.5 * g_lo, g_lo)
            lo, g_lo = np.where(up, mid, lo), np.where(up, g_mid, g_lo)
            hi, g_hi = np.where(down, mid, hi), np.where(down, g_mid, g_hi)
            side = np.where(up, -1.0, np.where(down, 1.0, side))
        return hi


def _elements(c: _Coefficients, cb: Array) -> tuple[Array, Array]:
    """Which vehicles have a rolling and a brake element (as MonowheelModel.mode_at)."""
    if c._full:
        return c._s > 0.0, cb > 0.0
    # Paper variant: the brake is merged into the wheel couple; no frame-wheel element.
    return (c._s > 0.0) | (cb > 0.0), np.zeros(np.shape(c._s), dtype=bool)


def _take(value: Any, idx: npt.NDArray[np.intp]) -> Any:
    return value[idx] if isinstance(value, np.ndarray) and value.ndim else value


def _snap(x: Arrays4, sr: Array, sb: Array) -> Arrays4:
    """Set exactly to zero the velocities that have just crossed zero (integrator._snap)."""
    th1, th2, w1, w2 = x
    stop_r = (sr != 0.0) & (sr * w2 < 0.0)
    stop_b = (sb != 0.0) & (sb * (w2 - w1) < 0.0)
    w2 = np.where(stop_r, 0.0, w2)
    w1 = np.where(stop_r & ((sb == 0.0) | stop_b), 0.0, w1)
    w1 = np.where(stop_b, w2, w1)
    return th1, th2, w1, w2


def limit_couples_batch(model: BatchModel, engine_torque: npt.ArrayLike,
                        brake_torque: npt.ArrayLike,
                        engine_speed: npt.ArrayLike) -> tuple[Array, Array]:
    """Apply the actuator limits of :func:`~monowheel_sim.model.limit_couples` per vehicle."""
    ce = np.asarray(engine_torque, dtype=float)
    cb = np.asarray(brake_torque, dtype=float)
    speed = np.abs(np.asarray(engine_speed, dtype=float))
    if not (np.isfinite(ce).all() and np.isfinite(cb).all() and np.isfinite(speed).all()):
        msg = 'engine_torque, brake_torque, engine_speed: must be finite'
        raise InputError(msg)
    limit = model.max_engine_torque
    with np.errstate(divide='ignore'):
        limit = np.where(speed * limit > model.max_engine_power,
                         model.max_engine_power / speed, limit)
    return np.clip(ce, -limit, limit), np.clip(cb, 0.0, model.max_brake_torque)


@dataclass(frozen=True)
class BatchResult:
    """Sampled trajectories: ``time`` (m,) [s] and ``state`` (m, N, 4), every ``every`` steps."""

    time: Array
    state: Array


Profile = float | Callable[[float], npt.ArrayLike]


def simulate_batch(model: BatchModel, duration: float, *, dt: float = 1e-3,
                   engine_torque: Profile = 0.0, brake_torque: Profile = 0.0,
                   initial_state: npt.ArrayLike = (0.0, 0.0, 0.0, 0.0),
                   apply_limits: bool = True, every: int = 1) -> BatchResult:
    """Simulate every vehicle for ``duration`` s, as :func:`~monowheel_sim.model.simulate`.

    Couples are constants, arrays (N,) or functions of time returning either; sampled at the
    start of each step and held over it; limited per vehicle unless ``apply_limits`` is false.
    ``initial_state`` is (4,) for all vehicles or (N, 4). States are kept every ``every`` steps
    (and the last one).
    """
    if not (math.isfinite(duration) and duration >= 0.0):
        msg = f'duration: must be a finite number >= 0 s, got {duration!r}'
        raise InputError(msg)
    n_steps = max(0, math.ceil(duration / dt - 1e-9))
    x = np.broadcast_to(np.asarray(initial_state, dtype=float), (model.n, 4)).copy()
    ce_of = engine_torque if callable(engine_torque) else (lambda _t: engine_torque)
    cb_of = brake_torque if callable(brake_torque) else (lambda _t: brake_torque)
    times, states = [0.0], [x.copy()]
    for k in range(n_steps):
        t = k * dt
        ce = np.broadcast_to(np.asarray(ce_of(t), dtype=float), (model.n,))
        cb = np.broadcast_to(np.asarray(cb_of(t), dtype=float), (model.n,))
        if apply_limits:
            ce, cb = limit_couples_batch(model, ce, cb, model.engine_speed(x))
        x = model.step(x, ce, cb, dt)
        if (k + 1) % every == 0 or k + 1 == n_steps:
            times.append((k + 1) * dt)
            states.append(x.copy())
    return BatchResult(np.array(times), np.array(states))
