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
"""Design-study analyses: limits found by simulation, friction limits, lift-off.

The closed forms live in :mod:`.steady_state`; the limits here that need the dynamics (a step
input overshoots, a locked brake carries the frame round) are found by simulating many
candidates at once with the batch integrator and refining the bracket.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import math

import numpy as np
import numpy.typing as npt

from .batch import BatchModel, simulate_batch
from .dynamics import MonowheelModel
from .errors import ParameterError
from .params import MonowheelParams

__all__ = ['FrictionLimits', 'ManoeuvreMap', 'brake_loop_speed', 'friction_limits',
           'manoeuvre_map', 'step_overturn_limit']


def _threshold(overturns: Callable[[npt.NDArray[np.float64]], npt.NDArray[np.bool_]],
               lo: float, hi: float, *, points: int = 12, rounds: int = 3) -> float:
    """Smallest value in [lo, hi] for which ``overturns`` is true, by refined grids.

    ``overturns`` evaluates a whole grid at once (one batch simulation per round). Returns
    ``math.inf`` if even ``hi`` does not overturn; the result is resolved to
    (hi - lo) / (points - 1) ** rounds.
    """
    for _ in range(rounds):
        grid = np.linspace(lo, hi, points)
        over = overturns(grid)
        if not over.any():
            return math.inf
        first = int(np.argmax(over))
        if first == 0:
            return float(grid[0])
        lo, hi = float(grid[first - 1]), float(grid[first])
    return hi


def step_overturn_limit(params: MonowheelParams, *, duration: float = 3.0,
                        dt: float = 2e-3, rounds: int = 3) -> float:
    """Smallest engine couple step [N m] from rest that swings the frame past horizontal.

    The vehicle starts at rest with the frame hanging; the couple is applied at t = 0 and held
    (actuator limits apply); resolved to max_engine_torque / 11 ** rounds. A step overshoots
    the quasi-static tilt, so this limit is lower than
    :func:`~monowheel_sim.model.overturn_limit`.
    """
    def overturns(ce: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]:
        batch = BatchModel([params] * ce.size)
        run = simulate_batch(batch, duration, dt=dt, engine_torque=ce, every=5)
        return np.min(run.state[:, :, 0], axis=0) < -math.pi / 2

    return _threshold(overturns, 0.0, params.max_engine_torque, rounds=rounds)


def brake_loop_speed(params: MonowheelParams, *, brake_torque: float | None = None,
                     duration: float = 4.0, dt: float = 2e-3, max_speed: float = 30.0,
                     rounds: int = 3) -> float:
    """Lowest speed [m/s] from which a brake couple (default: the largest) loops the rider.

    The vehicle rolls at the speed with the frame hanging; the brake is applied at t = 0 and
    held; "loops" means the frame swings backward past horizontal.
    """
    cb = params.max_brake_torque if brake_torque is None else brake_torque

    def overturns(speed: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]:
        batch = BatchModel([params] * speed.size)
        x0 = np.zeros((speed.size, 4))
        x0[:, 3] = speed / params.wheel_radius
        run = simulate_batch(batch, duration, dt=dt, brake_torque=cb, initial_state=x0,
                             every=5)
        return np.max(run.state[:, :, 0], axis=0) > math.pi / 2

    return _threshold(overturns, 0.0, max_speed, rounds=rounds)


@dataclass(frozen=True)
class FrictionLimits:
    """Where the no-slip and wheel-on-ground assumptions fail (full model, quasi-static).

    ``wheel_couple`` [N m]: the largest drive or brake couple between frame and wheel before
    the tyre slides (|Fx| = mu * Fy with the frame quasi-static, Fy = M g); ``engine_torque``
    is its engine share. ``lift_off_rate`` [rad/s]: the frame rate at which, with the CoG at
    the top of a loop, the wheel leaves the ground (Fy = M g - M1 rho1 theta1'^2 <= 0).
    """

    wheel_couple: float
    engine_torque: float
    lift_off_rate: float


def friction_limits(params: MonowheelParams) -> FrictionLimits:
    """Quasi-static friction limit and lift-off frame rate (see :class:`FrictionLimits`).

    With the frame quasi-static, theta2'' = tau / m22 and the horizontal momentum gives
    Fx = M R theta2''; the tyre holds while M R tau / m22 <= mu M g, i.e.
    tau <= mu g m22 / R.
    """
    m22 = MonowheelModel(params).c.m22
    tau = params.friction_coefficient * params.gravity * m22 / params.wheel_radius
    lift = math.sqrt(params.total_mass * params.gravity
                     / (params.body_mass * params.body_cog_distance))
    return FrictionLimits(tau, tau / params.engine_ratio, lift)


@dataclass(frozen=True)
class ManoeuvreMap:
    """Peak frame angles of a launch-and-stop manoeuvre over a grid of two design parameters.

    ``values[name]`` are the grid axes; ``forward`` and ``backward`` (len(y), len(x)) [rad]
    are the largest forward tilt (-min theta1, launching) and backward swing (max theta1,
    braking) of each vehicle, NaN where the parameter combination is invalid. A value above
    pi/2 means the frame swung past horizontal: the rider looped.
    """

    x_name: str
    xs: npt.NDArray[np.float64]
    y_name: str
    ys: npt.NDArray[np.float64]
    forward: npt.NDArray[np.float64]
    backward: npt.NDArray[np.float64]
    engine_torque: float
    launch: float
    brake_torque: float
    duration: float
    dt: float


def manoeuvre_map(base: MonowheelParams, x_name: str, xs: npt.ArrayLike, y_name: str,
                  ys: npt.ArrayLike, *, engine_torque: float = 3.0, launch: float = 6.0,
                  brake_torque: float = 40.0, duration: float = 10.0,
                  dt: float = 1e-3) -> ManoeuvreMap:
    """Simulate every vehicle of the grid through a launch and a stop (one batch run).

    From rest with the frame hanging: a step of ``engine_torque`` [N m] held for ``launch``
    [s], then the engine off and ``brake_torque`` [N m] until ``duration`` [s], both within
    each vehicle's actuator limits. (The default vehicle reaches 7.5 m/s; its frame tilts
    46 deg forward and swings 51 deg back.) ``xs`` and ``ys`` are values of two
    :class:`MonowheelParams` fields.
    """
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    fields = base.to_dict()
    vehicles, index = [], []
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            try:
                vehicles.append(MonowheelParams(**{**fields, x_name: float(x),
                                                   y_name: float(y)}))
            except ParameterError:
                continue  # an invalid combination: NaN on the map
            index.append((i, j))
    forward = np.full((ys.size, xs.size), np.nan)
    backward = np.full((ys.size, xs.size), np.nan)
    if vehicles:
        batch = BatchModel(vehicles)
        run = simulate_batch(
            batch, duration, dt=dt, every=max(1, math.ceil(duration / dt)),
            engine_torque=lambda t: engine_torque if t < launch else 0.0,
            brake_torque=lambda t: 0.0 if t < launch else brake_torque)
        rows, cols = np.array(index).T
        forward[rows, cols] = -run.minimum[:, 0]
        backward[rows, cols] = run.maximum[:, 0]
    return ManoeuvreMap(x_name, xs, y_name, ys, forward, backward, engine_torque, launch,
                        brake_torque, duration, dt)
