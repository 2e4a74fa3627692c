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
"""Peer benchmark of issue 5 (not a test): our RK4 core against scipy and MuJoCo, side by side.

One vehicle, one manoeuvre, four methods in one run:

1. our scalar RK4 core (``monowheel_sim.model.simulate`` / ``advance``), dt = 1 ms, and the
   same step compiled (``monowheel_sim.model.batch.CompiledVehicle``, as MonowheelEnv steps),
   one step per call and one 10 ms period per call;
2. our batch integrator (``monowheel_sim.model.batch.simulate_batch``) for N identical copies
   of the vehicle, dt = 1 ms (the first call is timed separately: it may JIT-compile);
3. scipy ``solve_ivp(method='DOP853')`` on our equations of motion
   (``MonowheelModel.accelerations``), integrated piecewise between the instants where the
   input changes, so the input is held over each 1 ms interval exactly as in the fixed-step
   integrators; at scipy's default tolerance and at the loosest tolerance that is as accurate
   as our RK4;
4. MuJoCo (optional, ``pip install mujoco``): the same vehicle as an MJCF model, RK4,
   timestep 1 ms, stepped with ``mujoco.mj_step`` from Python. The rim is a body with slide x,
   slide z and a hinge about +y carrying a sphere geom of the tyre radius (one contact point
   under the axle, in the plane of motion) on a ground plane; the inner frame is a child body
   hinged at the rim centre, its hinge about -y so that its coordinate is the wheel's angle
   relative to the frame, theta2 - theta1; the engine is a motor on that hinge with
   gear = engine_ratio, so its reaction acts on the frame; bearing damping is that hinge's
   joint damping. RK4 is run with two contact settings, MuJoCo's defaults and a stiff one;
   MuJoCo's default Euler integrator is run as well, for scale (see :data:`MUJOCO_CONTACTS`).

The vehicle (the same for all four methods, so that the errors compare like with like) is the
default vehicle with the terms MuJoCo cannot express set to zero: pinion_inertia =
engine_inertia = 0 (rotors geared to frame and wheel), rolling_resistance_length = 0 (Crr = s *
Fy) and air_drag_coefficient = 0 (quadratic drag); and drivetrain_efficiency = 1 (a MuJoCo
motor's gear is lossless; the default 0.95 made the sign check below differ by 5 %). Bearing
damping (0.5 N m s/rad) is kept: it is a joint damping in MuJoCo. With s = 0 and no brake there
is no Coulomb element, so the equations are smooth and solve_ivp needs no event handling.

The manoeuvre keeps the wheel rolling: start at 2 m/s with the frame hanging at rest, engine
couple 2 N m for the first 40 % of the run, -1 N m until 70 %, then 0 (4 s / 3 s / 3 s for the
default 10 s). The default vehicle's frame cannot hold a 10 N m couple (ne * Ce = 700 N m is
more than its pendulum moment of 383 N m: it would loop over), hence the small couples; the
script checks they are inside the actuator limits along the whole run (``limit_couples``).

Reference: solve_ivp DOP853 at rtol = atol = 1e-13, checked against our RK4 at dt = 1e-5 s.
Errors are measured at every 1 ms sample (every 0.1 s for the batch): max |theta1 error| [rad],
max |speed error| [m/s] and the final position error [m], plus the no-slip drift
max |x_centre - R * theta2| [m] (0 by construction for our model; for MuJoCo the rim's slide x
minus R times its hinge angle). Costs are wall-clock microseconds per 1 ms step (per vehicle
for the batch), the best and the median of ``--repeats`` runs where a run is cheap.

Run: ``PYTHONPATH=. python bench/bench_peers.py`` (options: ``--help``). No ROS.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import dataclasses
from dataclasses import dataclass
import importlib
import importlib.metadata
import math
import os
import platform
import statistics
import time
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy
from scipy.integrate import solve_ivp

from monowheel_sim.model import (
    MonowheelModel,
    MonowheelParams,
    advance,
    limit_couples,
    simulate,
)
from monowheel_sim.model.batch import CompiledVehicle

Array = npt.NDArray[np.floating[Any]]

#: Fixed step of every fixed-step method [s].
DT = 1e-3
#: Tolerance of the reference solution (rtol = atol).
REFERENCE_TOL = 1e-13
#: Step of the fine RK4 cross-check of the reference [s].
FINE_DT = 1e-5
#: Initial forward speed [m/s].
INITIAL_SPEED = 2.0
#: Engine couple per phase [N m] and the fraction of the run at which each phase starts.
PHASES: tuple[tuple[float, float], ...] = ((0.0, 2.0), (0.4, -1.0), (0.7, 0.0))


# ---------------------------------------------------------------------- vehicle and manoeuvre


def bench_vehicle() -> MonowheelParams:
    """Return the benchmark vehicle: defaults, with the terms MuJoCo cannot express set to zero.

    And a lossless drivetrain (drivetrain_efficiency = 1): a MuJoCo motor's gear has no loss.
    """
    return dataclasses.replace(MonowheelParams(), pinion_inertia=0.0, engine_inertia=0.0,
                               rolling_resistance_length=0.0, air_drag_coefficient=0.0,
                               drivetrain_efficiency=1.0)


@dataclass(frozen=True)
class Manoeuvre:
    """Piecewise-constant engine couple: ``couples[i]`` [N m] from ``starts[i]`` [s] on.

    The phase starts are whole multiples of :data:`DT`, so every fixed-step method (dt = DT or
    a divisor of it) holds each couple over whole steps, and solve_ivp integrates each phase
    as one smooth segment.
    """

    duration: float
    starts: tuple[float, ...]
    couples: tuple[float, ...]

    @classmethod
    def standard(cls, duration: float) -> Manoeuvre:
        """Return the benchmark manoeuvre scaled to ``duration`` [s] (see the module docstring)."""
        starts = tuple(round(f * duration / DT) * DT for f, _ in PHASES)
        return cls(duration, starts, tuple(c for _, c in PHASES))

    def engine_torque(self, t: float) -> float:
        """Engine couple at time ``t`` [s] (a step that starts at a phase start gets the new one).

        The 1e-9 s margin makes ``k * dt`` computed in floating point land on the right side.
        """
        ce = self.couples[0]
        for start, couple in zip(self.starts, self.couples, strict=True):
            if t >= start - 1e-9:
                ce = couple
        return ce

    def segments(self) -> list[tuple[float, float, float]]:
        """(t0, t1, couple) of each phase, clipped to the run [s, s, N m]."""
        ends = [*self.starts[1:], self.duration]
        return [(t0, min(t1, self.duration), c)
                for t0, t1, c in zip(self.starts, ends, self.couples, strict=True)
                if t0 < self.duration]


def initial_state(params: MonowheelParams) -> tuple[float, float, float, float]:
    """Return the start: :data:`INITIAL_SPEED`, frame hanging at rest (theta1 = theta1_dot = 0)."""
    return (0.0, 0.0, 0.0, INITIAL_SPEED / params.wheel_radius)


# ---------------------------------------------------------------------- trajectories, errors


@dataclass(frozen=True)
class Trajectory:
    """Samples of one run: time [s], theta1 [rad], speed [m/s], wheel centre x [m], R*theta2 [m].

    For our model x = R * theta2 by construction; for MuJoCo x is the rim's slide-x position
    and the speed its slide-x velocity.
    """

    time: Array
    theta1: Array
    speed: Array
    position: Array
    rolled: Array

    @classmethod
    def from_states(cls, time_s: Array, states: Array, radius: float) -> Trajectory:
        """From states (m, 4) or (m, 8) in the model's order: the centre at R theta2 + slip.

        The order is (theta1, theta2, theta1_dot, theta2_dot[, slip, slip_speed, ...]).
        """
        slip = states[:, 4] if states.shape[1] > 4 else 0.0
        slip_speed = states[:, 5] if states.shape[1] > 4 else 0.0
        return cls(time_s, states[:, 0].copy(), radius * states[:, 3] + slip_speed,
                   radius * states[:, 1] + slip, radius * states[:, 1])

    def at(self, index: npt.NDArray[np.intp]) -> Trajectory:
        """Return the samples at ``index``."""
        return Trajectory(self.time[index], self.theta1[index], self.speed[index],
                          self.position[index], self.rolled[index])


@dataclass(frozen=True)
class Errors:
    """Errors against the reference: theta1 [rad], speed [m/s], final position [m]; drift [m]."""

    theta1: float
    speed: float
    position: float
    drift: float

    def text(self) -> str:
        """One line of the four numbers."""
        return (f'max|theta1 err| {self.theta1:.3e} rad, max|speed err| {self.speed:.3e} m/s, '
                f'final position err {self.position:.3e} m, no-slip drift {self.drift:.3e} m')


def errors(run: Trajectory, ref: Trajectory) -> Errors:
    """Errors of ``run`` against ``ref`` sampled on the same grid (1 ms reference grid)."""
    index = np.rint(run.time / DT).astype(np.intp)
    if np.max(np.abs(ref.time[index] - run.time)) > 1e-9:
        msg = 'run and reference are not on the same time grid'
        raise RuntimeError(msg)
    r = ref.at(index)
    return Errors(float(np.max(np.abs(run.theta1 - r.theta1))),
                  float(np.max(np.abs(run.speed - r.speed))),
                  float(abs(run.position[-1] - r.position[-1])),
                  float(np.max(np.abs(run.position - run.rolled))))


@dataclass(frozen=True)
class Timing:
    """Wall-clock cost per step [us]: best and median over the repeats, and how many."""

    best: float
    median: float
    repeats: int

    def text(self) -> str:
        """``best (median of n)``."""
        if self.repeats == 1:
            return f'{self.best:.2f} us'
        return f'{self.best:.2f} us (median {self.median:.2f} of {self.repeats})'


def timing(samples: Sequence[float]) -> Timing:
    """Summarise per-step costs given in seconds."""
    return Timing(min(samples) * 1e6, statistics.median(samples) * 1e6, len(samples))


@dataclass
class Row:
    """One line of the final table."""

    method: str
    cost: str
    err: Errors | None
    us: float | None = None  # best cost per step [us] (per vehicle-step for the batch)
    note: str = ''


# ---------------------------------------------------------------------- reference, scipy


def _ivp(model: MonowheelModel, man: Manoeuvre, x0: Sequence[float], rtol: float,
         atol: float, grid: Array) -> tuple[Array, int, float]:
    """Integrate with DOP853 phase by phase; return states (m, 4) on ``grid``, RHS calls, wall.

    Each phase is one ``solve_ivp`` call from its start to its end, so its couple is held
    exactly; the next phase starts from the state at the phase end. Wall time in s.
    """
    accelerations = model.accelerations
    y = np.asarray(x0, dtype=float)
    pieces = [y[None, :]]
    nfev = 0
    t_start = time.perf_counter()
    for t0, t1, ce in man.segments():

        def rhs(_t: float, s: Array, ce: float = ce) -> list[float]:
            a1, a2 = accelerations((s[0], s[1], s[2], s[3]), ce, 0.0)
            return [s[2], s[3], a1, a2]

        # Grid points in (t0, t1]; t1 is always a grid point (the phase starts are on it).
        t_eval = np.clip(grid[(grid > t0 + 1e-9) & (grid <= t1 + 1e-9)], t0, t1)
        sol = solve_ivp(rhs, (t0, t1), y, method='DOP853', rtol=rtol, atol=atol,
                        t_eval=t_eval)
        if sol.status != 0:
            msg = f'solve_ivp failed on [{t0}, {t1}]: {sol.message}'
            raise RuntimeError(msg)
        nfev += sol.nfev
        pieces.append(sol.y.T)
        y = sol.y[:, -1]
    wall = time.perf_counter() - t_start
    return np.concatenate(pieces), nfev, wall


# ---------------------------------------------------------------------- our integrators


def fine_rk4(model: MonowheelModel, man: Manoeuvre, x0: Sequence[float]) -> Trajectory:
    """Our RK4 at dt = :data:`FINE_DT`, sampled every :data:`DT` (the reference cross-check)."""
    per = round(DT / FINE_DT)
    n = round(man.duration / DT)
    out = np.empty((n + 1, 4))
    x = model.check_state(x0)  # 8 values: the tyre rolls on the road
    out[0] = x[:4]
    ce_of = man.engine_torque
    for k in range(n):
        for j in range(per):
            x = advance(model, x, ce_of((k * per + j) * FINE_DT), 0.0, FINE_DT)
        out[k + 1] = x[:4]
    return Trajectory.from_states(np.arange(n + 1) * DT, out, model.params.wheel_radius)


def run_scalar(model: MonowheelModel, man: Manoeuvre, x0: Sequence[float], repeats: int,
               ref: Trajectory) -> tuple[list[Row], Errors, Trajectory]:
    """Our scalar RK4: ``simulate`` (records every step) and a bare ``advance`` loop."""
    n = round(man.duration / DT)
    costs = []
    result = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = simulate(model, man.duration, dt=DT, engine_torque=man.engine_torque,
                          initial_state=x0, apply_limits=False)
        costs.append((time.perf_counter() - t0) / n)
    assert result is not None
    traj = Trajectory.from_states(result.time, result.state, model.params.wheel_radius)
    err = errors(traj, ref)
    t_sim = timing(costs)
    # Bare loop: the couples precomputed, nothing recorded but the final state.
    ces = [man.engine_torque(k * DT) for k in range(n)]
    costs = []
    same = 0.0
    for _ in range(repeats):
        x = model.check_state(x0)
        t0 = time.perf_counter()
        for ce in ces:
            x = advance(model, x, ce, 0.0, DT)
        costs.append((time.perf_counter() - t0) / n)
        same = max(same, float(np.max(np.abs(np.asarray(x) - result.state[-1]))))
    t_adv = timing(costs)
    print(f'  simulate(): {t_sim.text()} per step; {err.text()}')
    print(f'  advance() loop: {t_adv.text()} per step (final state differs from simulate() by '
          f'{same:.1e})')
    rows = [Row('our RK4, scalar `advance` loop', t_adv.text(), err, t_adv.best),
            Row('our RK4, scalar `simulate()` (records every step)', t_sim.text(), err,
                t_sim.best)]
    # The same step compiled (CompiledVehicle: what MonowheelEnv steps with), one step per
    # call and one 10 ms control period (10 steps, the couple held) per call.
    vehicle = CompiledVehicle(model)
    vehicle.run(x0, 0.0, 0.0, DT, 1)  # compiles, or loads the cache: not timed
    for per_call, label in ((1, 'one step per call'), (10, 'a 10 ms period per call')):
        costs = []
        diff = 0.0
        for _ in range(repeats):
            xs = np.asarray(x0, dtype=float)
            t0 = time.perf_counter()
            for k in range(0, n, per_call):
                xs = vehicle.run(xs, ces[k], 0.0, DT, per_call)[-1]
            costs.append((time.perf_counter() - t0) / n)
            diff = max(diff, float(np.max(np.abs(xs - result.state[-1]))))
        t_c = timing(costs)
        print(f'  compiled, {label}: {t_c.text()} per step (final state differs from '
              f'simulate() by {diff:.1e})')
        rows.append(Row(f'our RK4 compiled (`CompiledVehicle.run`), {label}', t_c.text(), err,
                        t_c.best))
    return rows, err, traj


def run_batch(params: MonowheelParams, man: Manoeuvre, x0: Sequence[float],
              sizes: Sequence[int], duration: float, scalar: Trajectory,
              ref: Trajectory) -> list[Row]:
    """Our batch integrator for N identical vehicles; cost per vehicle-step."""
    try:
        from monowheel_sim.model.batch import BatchModel, simulate_batch
    except Exception as exc:  # the batch module may be mid-rewrite
        print(f'  batch integrator skipped: import failed: {exc!r}')
        return [Row('our RK4, batch', 'import failed', None, note=repr(exc))]
    rows = []
    every = 100
    for n_vehicles in sizes:
        try:
            t0 = time.perf_counter()
            model = BatchModel([params] * n_vehicles)
            t_build = time.perf_counter() - t0
            warm_steps = 10
            t0 = time.perf_counter()
            simulate_batch(model, warm_steps * DT, dt=DT, engine_torque=man.engine_torque,
                           initial_state=x0, apply_limits=False, every=1)
            t_warm = time.perf_counter() - t0
            n_steps = round(duration / DT)
            t0 = time.perf_counter()
            res = simulate_batch(model, n_steps * DT, dt=DT, engine_torque=man.engine_torque,
                                 initial_state=x0, apply_limits=False, every=every)
            wall = time.perf_counter() - t0
        except Exception as exc:
            print(f'  batch N = {n_vehicles}: failed: {exc!r}')
            rows.append(Row(f'our RK4, batch N = {n_vehicles}', 'failed', None,
                            note=repr(exc)))
            continue
        # Kernel throughput alone: a constant couple needs no per-step Python (one kernel call).
        const_steps = min(n_steps, 1000)
        t0 = time.perf_counter()
        simulate_batch(model, const_steps * DT, dt=DT, engine_torque=PHASES[0][1],
                       initial_state=x0, apply_limits=False, every=const_steps)
        const = (time.perf_counter() - t0) / (const_steps * n_vehicles)
        per = wall / (n_steps * n_vehicles)
        states = res.state
        # Every vehicle is the same: they must agree with each other and with the scalar run.
        spread = float(np.max(np.abs(states - states[:, :1, :])))
        index = np.rint(res.time / DT).astype(np.intp)
        traj = Trajectory.from_states(res.time, states[:, 0, :], params.wheel_radius)
        s = scalar.at(index)
        vs_scalar = max(float(np.max(np.abs(traj.theta1 - s.theta1))),
                        float(np.max(np.abs(traj.speed - s.speed))),
                        float(np.max(np.abs(traj.position - s.position))))
        err = errors(traj, ref)
        rate = 1.0 / per
        print(f'  N = {n_vehicles}: build {t_build:.2f} s; first call ({warm_steps} steps, '
              f'includes any JIT compilation) {t_warm:.2f} s; timed call {n_steps} steps in '
              f'{wall:.2f} s = {per * 1e6:.4f} us per vehicle-step = {rate:.3g} '
              f'vehicle-steps/s ({wall / n_steps * 1e3:.3f} ms per step of all vehicles); '
              f'constant couple, {const_steps} steps: {const * 1e6:.4f} us per vehicle-step = '
              f'{1.0 / const:.3g} vehicle-steps/s')
        print(f'    vehicle 0 (sampled every {every} steps): {err.text()}; max difference '
              f'from the scalar run {vs_scalar:.1e}; spread over the vehicles {spread:.1e}')
        rows.append(Row(f'our RK4, batch N = {n_vehicles} (per vehicle)',
                        f'{per * 1e6:.4f} us ({rate:.3g} vehicle-steps/s; first call '
                        f'{t_warm:.2f} s)', err, per * 1e6))
    return rows


# ---------------------------------------------------------------------- scipy


def run_scipy(model: MonowheelModel, man: Manoeuvre, x0: Sequence[float], grid: Array,
              ref: Trajectory, target: Errors, repeats: int) -> list[Row]:
    """solve_ivp DOP853 at its default tolerance, a sweep, and the one matching our RK4."""
    n = round(man.duration / DT)
    radius = model.params.wheel_radius
    cases: list[tuple[str, float, float]] = [('default rtol=1e-3 atol=1e-6', 1e-3, 1e-6)]
    cases += [(f'rtol=atol=1e-{k}', 10.0**-k, 10.0**-k) for k in range(4, 13)]
    results: dict[str, tuple[Errors, float, int, float, float]] = {}
    matched = None
    for name, rtol, atol in cases:
        states, nfev, wall = _ivp(model, man, x0, rtol, atol, grid)
        err = errors(Trajectory.from_states(grid, states, radius), ref)
        results[name] = (err, wall / n, nfev, rtol, atol)
        print(f'  {name}: {wall / n * 1e6:.2f} us per 1 ms, {nfev} RHS calls; {err.text()}')
        if matched is None and err.theta1 <= target.theta1 and err.speed <= target.speed:
            matched = name
    rows = []
    picks: tuple[tuple[str, str | None], ...] = (('default', cases[0][0]),
                                                ('matched to our RK4', matched))
    for label, pick in picks:
        if pick is None:
            rows.append(Row(f'scipy DOP853, {label}', 'n/a', None,
                            note='no tolerance in the sweep is as accurate as our RK4'))
            continue
        name = pick
        err, _, nfev, rtol, atol = results[name]
        costs = []
        for _ in range(repeats):
            _, _, wall = _ivp(model, man, x0, rtol, atol, grid)
            costs.append(wall / n)
        t = timing(costs)
        print(f'  {label} ({name}), re-timed: {t.text()} per 1 ms of simulated time')
        rows.append(Row(f'scipy DOP853, {label} ({name}, {nfev} RHS calls)',
                        f'{t.text()} per 1 ms', err, t.best))
        if name != cases[0][0]:
            continue
        # Restarted at every 1 ms step, as a simulator with a controller in the loop (a new
        # input each step) would have to call it. Each call then takes a single 1 ms step of
        # DOP853 (its first-step guess is clipped to the interval), whatever the tolerance.
        t0 = time.perf_counter()
        states, nfev = _ivp_stepwise(model, man, x0, rtol, atol)
        per = (time.perf_counter() - t0) / n
        err = errors(Trajectory.from_states(grid, states, radius), ref)
        print(f'  {label} ({name}), restarted every 1 ms: {per * 1e6:.1f} us per step, {nfev} '
              f'RHS calls; {err.text()}')
        rows.append(Row(f'scipy DOP853, {label} ({name}), one `solve_ivp` per 1 ms step',
                        f'{per * 1e6:.1f} us', err, per * 1e6))
    return rows


def _ivp_stepwise(model: MonowheelModel, man: Manoeuvre, x0: Sequence[float], rtol: float,
                  atol: float) -> tuple[Array, int]:
    """One ``solve_ivp`` DOP853 call per 1 ms step; return states (n+1, 4) and RHS calls."""
    accelerations = model.accelerations

    def rhs(_t: float, s: Array, ce: float) -> list[float]:
        a1, a2 = accelerations((s[0], s[1], s[2], s[3]), ce, 0.0)
        return [s[2], s[3], a1, a2]

    n = round(man.duration / DT)
    out = np.empty((n + 1, 4))
    y = np.asarray(x0, dtype=float)
    out[0] = y
    nfev = 0
    for k in range(n):
        t = k * DT
        sol = solve_ivp(rhs, (t, t + DT), y, method='DOP853', rtol=rtol, atol=atol,
                        args=(man.engine_torque(t),))
        nfev += sol.nfev
        y = sol.y[:, -1]
        out[k + 1] = y
    return out, nfev


# ---------------------------------------------------------------------- MuJoCo


@dataclass(frozen=True)
class Contact:
    """MuJoCo integrator and contact settings of the tyre on the ground (MuJoCo's defaults).

    ``solref`` (time constant [s], damping ratio), ``solimp`` (d0, dwidth, width [m]), the
    friction cone, ``impratio`` (friction to normal impedance ratio), noslip post-solver
    iterations.
    """

    name: str
    integrator: str = 'RK4'
    solref: tuple[float, float] = (0.02, 1.0)
    solimp: tuple[float, float, float] = (0.9, 0.95, 0.001)
    cone: str = 'pyramidal'
    impratio: float = 1.0
    noslip_iterations: int = 0


#: The settings run: RK4 with MuJoCo's default contact; RK4 with a stiff contact: the smallest
#: time constant MuJoCo recommends at a 1 ms step (2 * timestep, critically damped), impedance
#: 0.99 to 0.999 (less sinkage) and an elliptic cone with a high impratio (stiff friction: no
#: creep; the noslip post-solver was tried and changed nothing then); and, for scale only (not
#: an RK4 peer), MuJoCo's default Euler integrator with the default contact.
MUJOCO_CONTACTS: tuple[Contact, ...] = (
    Contact('RK4, default contact'),
    Contact('RK4, stiff contact', solref=(2 * DT, 1.0), solimp=(0.99, 0.999, 0.001),
            cone='elliptic', impratio=100.0),
    Contact('Euler (for scale), default contact', integrator='Euler'),
)


def mjcf(params: MonowheelParams, contact: Contact, geom: str = 'sphere') -> str:
    """MJCF of the planar monowheel (SI units; see the module docstring for the structure).

    qpos = (x, z, wheel, drive): the rim centre's displacement [m] forward and up from
    (0, R), the wheel angle theta2 [rad] about +y (positive = forward rolling, REP 103) and
    drive = theta2 - theta1 [rad], the wheel's angle relative to the frame. The frame CoG is at
    rho1 * (cos alpha, -sin alpha) in (x, z) of the frame, i.e. G1 = O + rho1 (cos phi,
    -sin phi) with phi = alpha + theta1 as in our model; J1 is about the CoG. Only the inertia
    about y matters in this planar model; the others are set to keep MuJoCo's checks happy.
    """
    p = params
    R = p.wheel_radius
    a = p.body_cog_angle
    rho1 = p.body_cog_distance
    mu = p.friction_coefficient
    if geom == 'sphere':
        shape = f'type="sphere" size="{R!r}"'
    elif geom == 'cylinder':
        shape = f'type="cylinder" size="{R!r} 0.1" zaxis="0 1 0"'
    else:
        msg = f'geom: sphere or cylinder, got {geom!r}'
        raise ValueError(msg)
    solref = ' '.join(repr(v) for v in contact.solref)
    solimp = ' '.join(repr(v) for v in contact.solimp)
    return f"""<mujoco model="monowheel_peer_benchmark">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{DT!r}" integrator="{contact.integrator}" gravity="0 0 {-p.gravity!r}"
          cone="{contact.cone}" impratio="{contact.impratio!r}"
          noslip_iterations="{contact.noslip_iterations}"/>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" friction="{mu!r} 0 0" condim="3"/>
    <body name="rim" pos="0 0 {R!r}">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <joint name="wheel" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="{p.wheel_mass!r}"
                diaginertia="{p.wheel_inertia / 2!r} {p.wheel_inertia!r} {p.wheel_inertia / 2!r}"/>
      <geom name="tyre" {shape} friction="{mu!r} 0 0" condim="3"
            solref="{solref}" solimp="{solimp}"/>
      <body name="frame" pos="0 0 0">
        <joint name="drive" type="hinge" axis="0 -1 0" damping="{p.bearing_damping!r}"/>
        <inertial pos="{rho1 * math.cos(a)!r} 0 {-rho1 * math.sin(a)!r}" mass="{p.body_mass!r}"
                  diaginertia="{p.body_inertia!r} {p.body_inertia!r} {p.body_inertia!r}"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="engine" joint="drive" gear="{p.engine_ratio!r}"/>
  </actuator>
</mujoco>
"""


class MujocoVehicle:
    """A compiled MJCF vehicle and its data, with the state mapping to our model's."""

    def __init__(self, mujoco: Any, params: MonowheelParams, contact: Contact,
                 geom: str) -> None:
        self.mj = mujoco
        self.params = params
        self.model = mujoco.MjModel.from_xml_string(mjcf(params, contact, geom))
        self.data = mujoco.MjData(self.model)
        self.z_rest = self._settle()

    def _settle(self) -> float:
        """Return the static sinkage [m] (negative) of the tyre, at rest, frame hanging."""
        mj, m, d = self.mj, self.model, self.data
        mj.mj_resetData(m, d)
        for _ in range(round(2.0 / DT)):
            mj.mj_step(m, d)
        return float(d.qpos[1])

    def reset(self, x0: Sequence[float]) -> None:
        """Set our model's state (theta1, theta2, theta1_dot, theta2_dot) on the settled rim."""
        mj, m, d = self.mj, self.model, self.data
        th1, th2, w1, w2 = x0
        R = self.params.wheel_radius
        mj.mj_resetData(m, d)
        d.qpos[:] = (R * th2, self.z_rest, th2, th2 - th1)
        d.qvel[:] = (R * w2, 0.0, w2, w2 - w1)
        mj.mj_forward(m, d)

    def state(self) -> tuple[float, float, float, float]:
        """Our model's state from MuJoCo's qpos/qvel."""
        q, v = self.data.qpos, self.data.qvel
        return (float(q[2] - q[3]), float(q[2]), float(v[2] - v[3]), float(v[2]))

    def reduced_mass_matrix(self) -> Array:
        """MuJoCo's mass matrix reduced to (theta1, theta2) with x = R theta2, z fixed [SI]."""
        m, d = self.model, self.data
        full = np.zeros((m.nv, m.nv))
        if hasattr(d, 'qM'):  # MuJoCo < 4: mj_fullM(m, dst, qM)
            self.mj.mj_fullM(m, full, d.qM)
        else:  # MuJoCo 4: mj_fullM(m, d, dst)
            self.mj.mj_fullM(m, d, full)
        R = self.params.wheel_radius
        # dq/d(theta1, theta2) for q = (x, z, wheel, drive) = (R th2, z, th2, th2 - th1).
        jac = np.array([[0.0, R], [0.0, 0.0], [0.0, 1.0], [-1.0, 1.0]])
        return jac.T @ full @ jac


def _our_mass_matrix(p: MonowheelParams, theta1: float) -> Array:
    """docs/model.md's mass matrix with J3 = Je = 0 [kg m^2]."""
    m11 = p.body_mass * p.body_cog_distance**2 + p.body_inertia
    m12 = -p.body_mass * p.wheel_radius * p.body_cog_distance * math.sin(
        p.body_cog_angle + theta1)
    m22 = (p.body_mass + p.wheel_mass) * p.wheel_radius**2 + p.wheel_inertia
    return np.array([[m11, m12], [m12, m22]])


def mujoco_checks(mujoco: Any, params: MonowheelParams, model: MonowheelModel,
                  geom: str) -> None:
    """Check the mapping: mass matrix, sign of the engine, initial accelerations."""
    veh = MujocoVehicle(mujoco, params, MUJOCO_CONTACTS[0], geom)
    worst = 0.0
    for th1 in (0.0, 0.5, -1.0, 2.5):
        veh.reset((th1, 0.3, 0.0, 1.0))
        ours = _our_mass_matrix(params, th1)
        worst = max(worst, float(np.max(np.abs(veh.reduced_mass_matrix() - ours))
                                 / np.max(np.abs(ours))))
    print(f'  mass matrix reduced to (theta1, theta2) vs docs/model.md: largest difference '
          f'{worst:.1e} relative')
    # Sign: +1 N m from rest for 0.5 s in both models.
    veh.reset((0.0, 0.0, 0.0, 0.0))
    veh.data.ctrl[0] = 1.0
    for _ in range(500):
        mujoco.mj_step(veh.model, veh.data)
    q, v = veh.data.qpos, veh.data.qvel
    ours = simulate(model, 0.5, dt=DT, engine_torque=1.0, apply_limits=False).state[-1]
    R = params.wheel_radius
    print(f'  sign check, Ce = +1 N m from rest for 0.5 s: MuJoCo slide-x speed {v[0]:+.4f} '
          f'm/s, R*wheel rate {R * v[2]:+.4f} m/s, theta1 {q[2] - q[3]:+.4f} rad; ours speed '
          f'{R * ours[3]:+.4f} m/s, theta1 {ours[0]:+.4f} rad')
    if not (v[0] > 0.0 and ours[3] > 0.0 and (q[2] - q[3]) * ours[0] > 0.0):
        print('  WARNING: MuJoCo and our model disagree on the sign conventions')
    x0 = initial_state(params)
    ce0 = PHASES[0][1]
    a1, a2 = model.accelerations(x0, ce0, 0.0)
    print(f'  accelerations at t = 0 (Ce = {ce0} N m): ours theta1_ddot {a1:+.5f}, theta2_ddot '
          f'{a2:+.5f} rad/s^2 (x_ddot/R the same)')
    for contact in MUJOCO_CONTACTS:
        veh = MujocoVehicle(mujoco, params, contact, geom)
        veh.reset(x0)
        veh.data.ctrl[0] = ce0
        mujoco.mj_forward(veh.model, veh.data)
        qacc = veh.data.qacc
        print(f'    MuJoCo {contact.name}: theta1_ddot {qacc[2] - qacc[3]:+.5f}, theta2_ddot '
              f'{qacc[2]:+.5f}, x_ddot/R {qacc[0] / R:+.5f} rad/s^2, z_ddot {qacc[1]:+.5f} '
              f'm/s^2 (settled {-veh.z_rest * 1e3:.4f} mm into the ground)')


def run_mujoco(mujoco: Any, params: MonowheelParams, man: Manoeuvre, x0: Sequence[float],
               geom: str, repeats: int, ref: Trajectory) -> list[Row]:
    """MuJoCo at 1 ms, for each setting of :data:`MUJOCO_CONTACTS`."""
    n = round(man.duration / DT)
    rows = []
    ces = [man.engine_torque(k * DT) for k in range(n)]
    for contact in MUJOCO_CONTACTS:
        veh = MujocoVehicle(mujoco, params, contact, geom)
        m, d = veh.model, veh.data
        step = mujoco.mj_step
        # Recorded run (the error), the same work per step as our simulate().
        costs = []
        out = np.empty((n + 1, 8))
        for _ in range(repeats):
            veh.reset(x0)
            # Views into MjData's own arrays, fetched once (they stay valid while d lives).
            ctrl, qpos, qvel = d.ctrl, d.qpos, d.qvel
            out[0, :4], out[0, 4:] = qpos, qvel
            t0 = time.perf_counter()
            for k in range(n):
                ctrl[0] = ces[k]
                step(m, d)
                out[k + 1, :4] = qpos
                out[k + 1, 4:] = qvel
            costs.append((time.perf_counter() - t0) / n)
        t_rec = timing(costs)
        R = params.wheel_radius
        grid = np.arange(n + 1) * DT
        traj = Trajectory(grid, out[:, 2] - out[:, 3], out[:, 4].copy(), out[:, 0].copy(),
                          R * out[:, 2])
        err = errors(traj, ref)
        # Bare mj_step calls from Python, as our advance() loop.
        costs = []
        for _ in range(repeats):
            veh.reset(x0)
            ctrl = d.ctrl
            t0 = time.perf_counter()
            for k in range(n):
                ctrl[0] = ces[k]
                step(m, d)
            costs.append((time.perf_counter() - t0) / n)
        t_bare = timing(costs)
        # MuJoCo's own C loop, for scale: constant control (first phase's couple).
        veh.reset(x0)
        d.ctrl[0] = ces[0]
        t0 = time.perf_counter()
        step(m, d, n)
        t_c = (time.perf_counter() - t0) / n * 1e6
        sink = out[:, 1]
        # Rolling without slip at the contact point, which MuJoCo puts mid-way through the
        # sinkage: the rolling radius is R - sinkage/2, hence this drift.
        geometric = float(np.sum(0.5 * sink[1:] * out[1:, 6]) * DT)
        print(f'  {contact.name} (solref {contact.solref}, solimp {contact.solimp}, cone '
              f'{contact.cone}, impratio {contact.impratio:g}, noslip_iterations '
              f'{contact.noslip_iterations}, friction {params.friction_coefficient}, {geom}):')
        print(f'    mj_step from Python: {t_bare.text()} per step; with recording: '
              f'{t_rec.text()}; mj_step(m, d, {n}) in C: {t_c:.2f} us per step')
        print(f'    {err.text()}; sinkage {-sink.max() * 1e3:.4f} to {-sink.min() * 1e3:.4f} '
              f'mm; final R*theta2 err {abs(traj.rolled[-1] - ref.position[-1]):.3e} m')
        print(f'    final drift {traj.position[-1] - traj.rolled[-1]:+.3e} m, of which '
              f'{geometric:+.3e} m from the rolling radius R - sinkage/2, the rest creep of the '
              'soft friction')
        rows.append(Row(f'MuJoCo {contact.name}, `mj_step` from Python', t_bare.text(),
                        err, t_bare.best))
        rows.append(Row(f'MuJoCo {contact.name}, `mj_step` + recording', t_rec.text(),
                        err, t_rec.best))
    return rows


# ---------------------------------------------------------------------- machine, summary


def _version(name: str) -> str:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return 'not installed'


def machine_info() -> str:
    """nproc, CPU model, Python and library versions."""
    cpu = 'unknown'
    try:
        with open('/proc/cpuinfo', encoding='utf-8') as f:
            for line in f:
                if line.startswith('model name'):
                    cpu = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    nproc = len(os.sched_getaffinity(0)) if hasattr(os, 'sched_getaffinity') else os.cpu_count()
    threads = os.environ.get('NUMBA_NUM_THREADS', 'default')
    return (f'nproc {nproc}, CPU "{cpu}", {platform.python_implementation()} '
            f'{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, '
            f'numba {_version("numba")} (NUMBA_NUM_THREADS {threads}), '
            f'mujoco {_version("mujoco")}')


def _load() -> str:
    return ' '.join(f'{v:.2f}' for v in os.getloadavg())


def _ratio(a: float, b: float) -> str:
    return f'{a / b:.3g}x' if b > 0.0 else 'inf'


def summary(rows: list[Row], rk4: Errors, t_ours: float, t_mj: float | None,
            mj_errs: dict[str, Errors], batch_rate: float | None) -> None:
    """Print the Markdown tables: every method, then the issue's targets."""
    print('\n| method | cost per 1 ms step | max abs theta1 err [rad] | max abs speed err '
          '[m/s] | final position err [m] | no-slip drift [m] |')
    print('| --- | --- | --- | --- | --- | --- |')
    for r in rows:
        if r.err is None:
            print(f'| {r.method} | {r.cost} {r.note} | - | - | - | - |')
        else:
            e = r.err
            print(f'| {r.method} | {r.cost} | {e.theta1:.2e} | {e.speed:.2e} | '
                  f'{e.position:.2e} | {e.drift:.2e} |')
    print('\n| target (issue 5) | measured | verdict |')
    print('| --- | --- | --- |')
    if t_mj is not None:
        ok = 'met' if t_ours < t_mj else 'NOT met'
        print(f'| single-vehicle step faster than MuJoCo RK4 `mj_step` via Python | ours '
              f'{t_ours:.2f} us (`advance`), MuJoCo {t_mj:.2f} us (fastest setting): MuJoCo/ours '
              f'= {_ratio(t_mj, t_ours)} | {ok} |')
    else:
        print('| single-vehicle step faster than MuJoCo RK4 via Python | MuJoCo skipped | - |')
    # Issue 15: the compiled single-vehicle step against MuJoCo's Euler, both one step per call.
    compiled = next((r.us for r in rows if r.method.startswith('our RK4 compiled')
                     and r.method.endswith('one step per call')), None)
    euler = next((r.us for r in rows if r.method.startswith('MuJoCo Euler')
                  and r.method.endswith('from Python')), None)
    if compiled is not None and euler is not None:
        ok = 'met' if compiled <= euler else 'NOT met'
        print(f'| (issue 15) compiled single-vehicle step no slower than MuJoCo Euler `mj_step` '
              f'via Python, one step per call | ours {compiled:.2f} us (`CompiledVehicle.run`), '
              f'MuJoCo Euler {euler:.2f} us: MuJoCo/ours = {_ratio(euler, compiled)} | {ok} |')
    for name, e in mj_errs.items():
        ratios = (e.theta1 / rk4.theta1, e.speed / rk4.speed, e.position / rk4.position)
        ok = 'met' if min(ratios) >= 1e4 else 'NOT met'
        print(f'| our error >= 1e4 x smaller than MuJoCo ({name}) | theta1 '
              f'{_ratio(e.theta1, rk4.theta1)}, speed {_ratio(e.speed, rk4.speed)}, final '
              f'position {_ratio(e.position, rk4.position)} | {ok} |')
    if not mj_errs:
        print('| our error >= 1e4 x smaller than MuJoCo | MuJoCo skipped | - |')
    drifts = ''.join(f'; MuJoCo ({name}) {e.drift:.2e} m' for name, e in mj_errs.items())
    print(f'| zero no-slip drift | ours {rk4.drift:.1e} m (by construction){drifts} | '
          f'{"met" if rk4.drift == 0.0 else "NOT met"} |')
    if batch_rate is not None:
        ok = 'met' if batch_rate >= 1e7 else 'NOT met'
        print(f'| batch >= 1e7 vehicle-steps/s | {batch_rate:.3g} vehicle-steps/s (best N; '
              f'{_ratio(batch_rate, 1e7)} the target) | {ok} |')
    else:
        print('| batch >= 1e7 vehicle-steps/s | batch failed | - |')


# ---------------------------------------------------------------------- main


def main() -> int:
    """Run the benchmark and print the numbers and the summary tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=10.0,
                        help='simulated time of the manoeuvre [s] (default 10)')
    parser.add_argument('--batch-sizes', type=int, nargs='+', default=[1000, 10000],
                        help='batch sizes N (default 1000 10000)')
    parser.add_argument('--batch-duration', type=float, default=None,
                        help='simulated time of each batch run [s] (default: --duration)')
    parser.add_argument('--repeats', type=int, default=3,
                        help='timed repeats of the cheap runs (default 3)')
    parser.add_argument('--skip-mujoco', action='store_true', help='do not run MuJoCo')
    parser.add_argument('--skip-fine-rk4', action='store_true',
                        help='skip the dt = 1e-5 s RK4 cross-check of the reference (~15 s)')
    parser.add_argument('--mujoco-geom', choices=('sphere', 'cylinder'), default='sphere',
                        help='MuJoCo tyre geom (default sphere: one contact point)')
    args = parser.parse_args()
    if args.duration <= 0.0 or args.repeats < 1:
        parser.error('--duration must be > 0 and --repeats >= 1')
    print(f'load average at the start: {_load()}')
    print(f'machine: {machine_info()}')

    params = bench_vehicle()
    model = MonowheelModel(params)
    man = Manoeuvre.standard(args.duration)
    x0 = initial_state(params)
    changed = {k: v for k, v in params.to_dict().items() if v != getattr(MonowheelParams(), k)}
    print(f'vehicle: defaults with {changed} (the same for every method); engine_ratio '
          f'{params.engine_ratio:g}, pendulum moment {params.pendulum_moment:.1f} N m')
    print(f'manoeuvre: {INITIAL_SPEED} m/s, frame hanging at rest; engine couple '
          + ', '.join(f'{c:g} N m from {t:g} s' for t, c in zip(man.starts, man.couples,
                                                                strict=True))
          + f'; {args.duration:g} s; dt = {DT * 1e3:g} ms; no brake')

    grid = np.arange(round(args.duration / DT) + 1) * DT
    print(f'\nreference: solve_ivp DOP853, rtol = atol = {REFERENCE_TOL:g}, on the 1 ms grid')
    t0 = time.perf_counter()
    ref_states, _, _ = _ivp(model, man, x0, REFERENCE_TOL, REFERENCE_TOL, grid)
    ref = Trajectory.from_states(grid, ref_states, params.wheel_radius)
    print(f'  took {time.perf_counter() - t0:.2f} s; final x {ref.position[-1]:.6f} m, speed '
          f'{ref.speed.min():.3f} to {ref.speed.max():.3f} m/s, theta1 {ref.theta1.min():.3f} '
          f'to {ref.theta1.max():.3f} rad')
    # The couples must be inside the actuator limits all along (no clamping anywhere).
    worst = 0.0
    power = 0.0
    for k in range(grid.size):
        ce = man.engine_torque(float(grid[k]))
        speed = model.engine_speed(ref_states[k])
        limited, _ = limit_couples(params, ce, 0.0, speed)
        worst = max(worst, abs(limited - ce))
        power = max(power, abs(ce * speed))
    print(f'  actuator limits: largest clamping {worst:g} N m (must be 0); largest engine power '
          f'{power:.0f} W of {params.max_engine_power:g} W; |Ce| <= '
          f'{max(abs(c) for c in man.couples):g} of {params.max_engine_torque:g} N m')
    if not args.skip_fine_rk4:
        t0 = time.perf_counter()
        fine = fine_rk4(model, man, x0)
        e = errors(fine, ref)
        print(f'  cross-check, our RK4 at dt = 1e-5 s ({time.perf_counter() - t0:.1f} s) vs '
              f'the reference: {e.text()}')

    rows: list[Row] = []
    print('\nour scalar RK4, dt = 1 ms, apply_limits=False (the couples were checked above)')
    scalar_rows, rk4, scalar = run_scalar(model, man, x0, args.repeats, ref)
    rows += scalar_rows
    t_ours = scalar_rows[0].us

    print('\nour batch integrator, dt = 1 ms, N identical vehicles')
    batch_rows = run_batch(params, man, x0, args.batch_sizes,
                           args.batch_duration or args.duration, scalar, ref)
    rows += batch_rows
    rates = [1e6 / r.us for r in batch_rows if r.us is not None]
    batch_rate = max(rates) if rates else None

    print('\nscipy solve_ivp DOP853 on our equations, piecewise (inputs held per 1 ms exactly)')
    rows += run_scipy(model, man, x0, grid, ref, rk4, args.repeats)

    t_mj = None
    mj_errs: dict[str, Errors] = {}
    mujoco: Any = None
    if not args.skip_mujoco:
        try:
            mujoco = importlib.import_module('mujoco')
        except ImportError:
            print('\nMuJoCo skipped: the mujoco module is not installed (pip install mujoco)')
            mujoco = None
    else:
        print('\nMuJoCo skipped (--skip-mujoco)')
    if mujoco is not None:
        print(f'\nMuJoCo {mujoco.__version__}: timestep 1 ms, {args.mujoco_geom} tyre on a '
              'plane, condim 3, Newton solver (defaults)')
        mujoco_checks(mujoco, params, model, args.mujoco_geom)
        mj_rows = run_mujoco(mujoco, params, man, x0, args.mujoco_geom, args.repeats, ref)
        rows += mj_rows
        rk4_rows = [(c, r) for c, r in zip(MUJOCO_CONTACTS, mj_rows[::2], strict=True)
                    if c.integrator == 'RK4']
        t_mj = min(r.us for _, r in rk4_rows if r.us is not None)
        mj_errs = {c.name: r.err for c, r in rk4_rows if r.err is not None}

    assert t_ours is not None
    summary(rows, rk4, t_ours, t_mj, mj_errs, batch_rate)
    print(f'\nmachine: {machine_info()}')
    print(f'load average at the end: {_load()}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
