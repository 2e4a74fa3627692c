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
input overshoots, a locked brake carries the frame round, a ramp meets the engine's envelope)
are found by simulating many candidates at once with the batch integrator and refining the
bracket. Every simulation runs within the vehicle's limits (the engine's envelope, the rev
limiter, the brake's maximum).

Two criteria of an overturn, measured as the frame's angle from hanging, theta1 - (pi/2 - alpha)
(the CoG straight below the axle at 0; negative forward):

* ``'past horizontal'``: beyond pi/2 either way, the CoG above the axle's height. The frame may
  still swing back; a conservative limit for a rider.
* ``'over the top'``: beyond pi, the CoG past the top: the frame goes round (the rider loops).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import math
from typing import Literal

import numpy as np
import numpy.typing as npt

from .batch import BatchModel, BatchResult, simulate_batch
from .errors import ParameterError
from .monowheel import MonowheelModel
from .params import MonowheelParams

__all__ = ['CRITERIA', 'Criterion', 'FrictionLimits', 'ManoeuvreMap', 'RampResponse',
           'SaddleNodeRamp', 'brake_overturn_speed', 'frame_angle_limit', 'friction_limits',
           'manoeuvre_map', 'ramp_overturn_rate', 'ramp_response', 'saddle_node_ramp',
           'step_overturn_limit']

Criterion = Literal['past horizontal', 'over the top']
CRITERIA: tuple[Criterion, ...] = ('past horizontal', 'over the top')


def frame_angle_limit(criterion: Criterion) -> float:
    """Return the frame angle from hanging [rad] beyond which ``criterion`` holds."""
    if criterion == 'past horizontal':
        return 0.5 * math.pi
    if criterion == 'over the top':
        return math.pi
    msg = f'criterion: must be one of {", ".join(CRITERIA)}, got {criterion!r}'
    raise ValueError(msg)


def _hanging(params: MonowheelParams) -> float:
    """theta1 [rad] at which the CoG hangs straight below the axle."""
    return 0.5 * math.pi - params.body_cog_angle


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


def step_overturn_limit(params: MonowheelParams, *, criterion: Criterion = 'past horizontal',
                        duration: float | None = None, dt: float = 2e-3,
                        rounds: int = 3) -> float:
    """Smallest engine couple step [N m] from rest that swings the frame beyond a criterion.

    Forward, beyond ``criterion`` (``math.inf`` if no step up to max_engine_torque does).
    The vehicle starts at rest with the frame hanging; the couple is requested at t = 0 and
    held for ``duration`` [s] (default 3 s past horizontal, 6 s over the top: near the
    threshold the frame lingers below the top); within the engine's envelope; resolved to
    max_engine_torque / 11 ** rounds. A step overshoots the quasi-static tilt, so this limit
    is lower than the saddle-node limit (:func:`~monowheel_sim.model.overturn_limit`).
    """
    bound = _hanging(params) - frame_angle_limit(criterion)
    if duration is None:
        duration = 3.0 if criterion == 'past horizontal' else 6.0

    held = duration

    def overturns(ce: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]:
        batch = BatchModel([params] * ce.size)
        run = simulate_batch(batch, held, dt=dt, engine_torque=ce,
                             every=max(1, math.ceil(held / dt)))
        return np.asarray(run.minimum[:, 0] < bound)

    return _threshold(overturns, 0.0, params.max_engine_torque, rounds=rounds)


def brake_overturn_speed(params: MonowheelParams, *, criterion: Criterion = 'past horizontal',
                         brake_torque: float | None = None, duration: float = 4.0,
                         dt: float = 2e-3, max_speed: float = 30.0, rounds: int = 3) -> float:
    """Lowest speed [m/s] from which a brake couple swings the frame beyond a criterion.

    Backward, beyond ``criterion``, with ``brake_torque`` [N m] (default: the largest);
    ``math.inf`` if no speed up to ``max_speed`` does.
    The vehicle rolls at the speed with the frame hanging; the brake is applied at t = 0 and
    held for ``duration`` [s]; resolved to max_speed / 11 ** rounds. A brake that locks frame
    and wheel together carries the frame round with the wheel until it slips again.
    """
    cb = params.max_brake_torque if brake_torque is None else brake_torque
    bound = _hanging(params) + frame_angle_limit(criterion)

    def overturns(speed: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]:
        batch = BatchModel([params] * speed.size)
        x0 = np.zeros((speed.size, 4))
        x0[:, 0] = _hanging(params)
        x0[:, 3] = speed / params.wheel_radius
        run = simulate_batch(batch, duration, dt=dt, brake_torque=cb, initial_state=x0,
                             every=max(1, math.ceil(duration / dt)))
        return np.asarray(run.maximum[:, 0] > bound)

    return _threshold(overturns, 0.0, max_speed, rounds=rounds)


def _ramp_durations(params: MonowheelParams, rates: npt.NDArray[np.float64],
                    settle: float) -> float:
    return float(params.max_engine_torque / np.min(rates) + settle)


def ramp_overturn_rate(params: MonowheelParams, *, criterion: Criterion = 'past horizontal',
                       min_rate: float = 0.01, max_rate: float = 1000.0, settle: float = 5.0,
                       dt: float = 2e-3, rounds: int = 3) -> float:
    """Slowest ramp of the engine couple [N m/s] from rest that swings the frame beyond.

    Forward, beyond ``criterion``, within the engine's envelope (``math.inf`` if no ramp up to
    ``max_rate`` does).
    The request rises as rate * t from t = 0 (the envelope caps what acts: torque, power,
    table, rev limiter) until ``settle`` [s] after it reaches max_engine_torque. A slow ramp
    lets the vehicle gather speed, where the power limit and the rev limiter take the couple
    away before the frame goes over; a fast one is a step. Searched on a logarithmic grid of
    rates, resolved to a factor (max_rate / min_rate) ** (1 / 11 ** rounds).
    """
    bound = _hanging(params) - frame_angle_limit(criterion)

    def overturns(log_rates: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]:
        rates = 10.0 ** log_rates
        batch = BatchModel([params] * rates.size)
        duration = _ramp_durations(params, rates, settle)
        run = simulate_batch(batch, duration, dt=dt, engine_torque=lambda t: rates * t,
                             every=max(1, math.ceil(duration / dt)))
        return np.asarray(run.minimum[:, 0] < bound)

    found = _threshold(overturns, math.log10(min_rate), math.log10(max_rate), rounds=rounds)
    return found if math.isinf(found) else 10.0 ** found


@dataclass(frozen=True)
class RampResponse:
    """What a ramp of the engine couple from rest does within the envelope.

    ``rate`` [N m/s]; ``peak_tilt`` [rad], the largest forward frame angle from hanging;
    ``peak_couple`` [N m], the largest engine couple that acted (after the envelope);
    ``couple_at_peak`` [N m] and ``speed_at_peak`` [m/s] at the instant of the peak tilt.
    """

    rate: float
    peak_tilt: float
    peak_couple: float
    couple_at_peak: float
    speed_at_peak: float


def ramp_response(params: MonowheelParams, rate: float, *, settle: float = 5.0,
                  dt: float = 2e-3) -> RampResponse:
    """Simulate a ramp of ``rate`` [N m/s] from rest (see :func:`ramp_overturn_rate`)."""
    from .integrator import trajectory

    model = MonowheelModel(params)
    duration = params.max_engine_torque / rate + settle
    hang = _hanging(params)
    peak = (-math.inf, 0.0, 0.0)
    peak_couple = 0.0
    for s in trajectory(model, duration, dt=dt, engine_torque=lambda t: rate * t):
        couple = model.applied_couples(s.state, s.engine_torque, 0.0)[0]
        peak_couple = max(peak_couple, couple)
        tilt = hang - s.state[0]
        if tilt > peak[0]:
            peak = (tilt, couple, params.wheel_radius * s.state[3])
    return RampResponse(rate, peak[0], peak_couple, peak[1], peak[2])


@dataclass(frozen=True)
class SaddleNodeRamp:
    """Where a slow ramp reaches the saddle-node tilt, with no limits and no losses.

    ``rate`` [N m/s]; ``time`` [s], ``engine_torque`` [N m], ``speed`` [m/s] and
    ``engine_power`` [W] at the first instant the frame's tilt from hanging exceeds the
    saddle-node tilt (:func:`~monowheel_sim.model.overturn_limit`), or all NaN if it does not
    within ``duration``.
    """

    rate: float
    time: float
    engine_torque: float
    speed: float
    engine_power: float


def saddle_node_ramp(params: MonowheelParams, rate: float = 0.02, *, dt: float = 2e-3,
                     duration: float | None = None) -> SaddleNodeRamp:
    """Ramp the engine couple at ``rate`` [N m/s] from rest until the saddle-node tilt.

    The vehicle's rolling resistance, drag, bearing damping and drivetrain losses are set to
    zero and its limits are off: the conditions of the saddle-node limit. ``duration``
    defaults to 1.5 times the time the ramp takes to reach the limit's couple.
    """
    from .integrator import trajectory
    from .steady_state import overturn_limit

    lossless = MonowheelParams(**{**params.to_dict(), 'rolling_resistance_length': 0.0,
                                  'air_drag_coefficient': 0.0, 'bearing_damping': 0.0,
                                  'drivetrain_efficiency': 1.0})
    limit = overturn_limit(lossless)
    model = MonowheelModel(lossless)
    hang = _hanging(params)
    span = 1.5 * limit.engine_torque / rate if duration is None else duration
    for s in trajectory(model, span, dt=dt, engine_torque=lambda t: rate * t,
                        apply_limits=False):
        if hang - s.state[0] > limit.tilt:
            omega = model.engine_speed(s.state)
            return SaddleNodeRamp(rate, s.t, s.engine_torque,
                                  params.wheel_radius * s.state[3], s.engine_torque * omega)
    return SaddleNodeRamp(rate, math.nan, math.nan, math.nan, math.nan)


@dataclass(frozen=True)
class FrictionLimits:
    """Where the no-slip and wheel-on-ground assumptions fail (full model, quasi-static).

    ``wheel_couple`` [N m]: the largest drive or brake couple between frame and wheel before
    the tyre slides (|Fx| = mu * Fy with the frame quasi-static, Fy = M g); ``engine_torque``
    is its engine share in forward drive, wheel_couple / (eta * ne). ``lift_off_rate``
    [rad/s]: the frame rate at which, with the CoG at the top of a loop, the wheel leaves the
    ground (Fy = M g - M1 rho1 theta1'^2 <= 0).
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
    share = params.engine_ratio * params.drivetrain_efficiency
    return FrictionLimits(tau, tau / share, lift)


@dataclass(frozen=True)
class ManoeuvreMap:
    """Peak frame angles of a launch-and-stop manoeuvre over a grid of two design parameters.

    ``values[name]`` are the grid axes; ``forward`` and ``backward`` (len(y), len(x)) [rad]
    are the largest forward tilt (-min theta1, launching) and backward swing (max theta1,
    braking) of each vehicle, NaN where the parameter combination is invalid. Above pi/2 the
    frame swung past horizontal; above pi it went over the top (the rider looped).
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
                  dt: float = 1e-3,
                  simulate: Callable[..., BatchResult] = simulate_batch) -> ManoeuvreMap:
    """Simulate every vehicle of the grid through a launch and a stop (one batch run).

    From rest with the frame hanging: a step of ``engine_torque`` [N m] held for ``launch``
    [s], then the engine off and ``brake_torque`` [N m] until ``duration`` [s], both within
    each vehicle's actuator limits. (The default vehicle reaches 7.5 m/s; its frame tilts
    46 deg forward and swings 51 deg back.) ``xs`` and ``ys`` are values of two
    :class:`MonowheelParams` fields. ``simulate`` runs the batch: :func:`~.batch.simulate_batch`,
    or one with its signature, such as
    ``functools.partial(distributed.simulate_distributed, client=c)`` over a Dask cluster.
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
        run = simulate(
            batch, duration, dt=dt, every=max(1, math.ceil(duration / dt)),
            engine_torque=lambda t: engine_torque if t < launch else 0.0,
            brake_torque=lambda t: 0.0 if t < launch else brake_torque)
        rows, cols = np.array(index).T
        forward[rows, cols] = -run.minimum[:, 0]
        backward[rows, cols] = run.maximum[:, 0]
    return ManoeuvreMap(x_name, xs, y_name, ys, forward, backward, engine_torque, launch,
                        brake_torque, duration, dt)
