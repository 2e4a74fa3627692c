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
"""Design-study analyses: limits found by simulation, friction, grades, lift-off.

The closed forms live in :mod:`.steady_state`; the limits here that need the dynamics (a step
input overshoots, a locked brake carries the frame round, a ramp meets the engine's envelope)
are found by simulating many candidates at once with the batch integrator and refining the
bracket. Every simulation runs within the vehicle's limits (the engine's envelope, the rev
limiter, the brake's maximum) and with the full model's tyre contact (rolling, sliding,
flight: :mod:`.dynamics`).

Every batch run says, per vehicle, whether and when its tyre left rolling (it slid or lifted
off; :attr:`~.batch.BatchResult.departed`): a limit found by bisection reports it for the runs
that bracket it (:class:`Threshold`), a map for each of its cells. Past that instant a result
is no longer that of a rolling vehicle: a brake limit on a slippery road may be a skid, not a
loop of the frame.

Two criteria of an overturn, measured as the frame's angle from hanging, theta1 - (pi/2 - alpha)
(the CoG straight below the axle at 0; negative forward):

* ``'past horizontal'``: beyond pi/2 either way, the CoG above the axle's height. The frame may
  still swing back; a conservative limit for a rider.
* ``'over the top'``: beyond pi, the CoG past the top: the frame goes round (the rider loops).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
import math
from typing import Literal

import numpy as np
import numpy.typing as npt

from .batch import BatchModel, BatchResult, simulate_batch
from .errors import ParameterError
from .monowheel import MonowheelModel
from .params import MonowheelParams

__all__ = ['BRAKE_OUTCOMES', 'CRITERIA', 'BrakeLimits', 'BrakeMap', 'ClimbCheck', 'Criterion',
           'FrictionLimits', 'HillStart', 'ManoeuvreMap', 'RampResponse', 'SaddleNodeRamp',
           'StandstillCheck', 'Threshold', 'brake_limits', 'brake_map',
           'brake_overturn_speed', 'brake_overturn_threshold', 'climb_check',
           'frame_angle_limit', 'friction_limits', 'hill_start_window', 'hill_starts',
           'manoeuvre_map', 'ramp_overturn_rate', 'ramp_overturn_threshold', 'ramp_response',
           'saddle_node_ramp', 'standstill_check', 'step_overturn_limit',
           'step_overturn_threshold', 'tyre_departures', 'with_friction']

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
    """theta1 [rad] at which the CoG hangs straight below the axle (on the road's grade)."""
    return 0.5 * math.pi - params.body_cog_angle + params.road_grade


def tyre_departures(run: BatchResult) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """Per vehicle of a batch run from rolling starts: (slid, lifted off).

    From the run's envelope, at the ends of the steps: ``lifted`` if the tyre's clearance was
    ever above 0 (it may also have slid); ``slid`` if it never lifted but its slip distance or
    slip speed changed. Both false: it rolled throughout (``run.rolled``), except for a flight
    shorter than a step, which shows here as a slide.
    """
    lo, hi = run.minimum, run.maximum
    lifted = (hi[:, 6] > 0.0) | (hi[:, 7] > 0.0) | (lo[:, 7] < 0.0)
    moved = (hi[:, 4] != lo[:, 4]) | (hi[:, 5] != 0.0) | (lo[:, 5] != 0.0)
    slid = moved & ~lifted
    return np.asarray(slid | (~run.rolled & ~lifted)), np.asarray(lifted)


@dataclass(frozen=True)
class Threshold:
    """A limit found on refined grids, with what the tyre did in the runs that bracket it.

    ``value``: the smallest grid value whose run went beyond the criterion (``math.inf`` if
    none up to the search's bound did); ``below``: the largest value whose run did not, one
    resolution step under ``value`` (the search's bound itself when none went beyond; NaN when
    the lowest value already did). ``departed`` and ``departed_below`` [s]: when the tyre of
    those two runs first left rolling (slid or lifted off), NaN if it rolled throughout
    (``departed`` is NaN where there is no run beyond the criterion); ``tyre`` and
    ``tyre_below``: how, ``'rolled'`` (throughout), ``'slid'`` or ``'lifted off'``
    (:func:`tyre_departures`). A run that left rolling went beyond the criterion, or not, as a
    sliding or flying vehicle: its limit is not that of a rolling one.
    """

    value: float
    below: float
    departed: float
    departed_below: float
    tyre: str = 'rolled'
    tyre_below: str = 'rolled'

    @property
    def rolled(self) -> bool:
        """Whether the run at ``value`` rolled throughout (False if there is no such run)."""
        return math.isfinite(self.value) and math.isnan(self.departed)

    @property
    def rolled_below(self) -> bool:
        """Whether the run at ``below`` rolled throughout (False if there is no such run)."""
        return not math.isnan(self.below) and math.isnan(self.departed_below)


Grid = npt.NDArray[np.float64]
#: Evaluates a grid of candidates at once: whether each went beyond the criterion, and its run.
Probe = Callable[[Grid], tuple[npt.NDArray[np.bool_], BatchResult]]


def _tyre_words(run: BatchResult) -> list[str]:
    """Per vehicle: 'rolled', 'slid' or 'lifted off' (:func:`tyre_departures`)."""
    slid, lifted = tyre_departures(run)
    return ['lifted off' if up else ('slid' if sl else 'rolled')
            for sl, up in zip(slid, lifted, strict=True)]


def _threshold(overturns: Probe, lo: float, hi: float, *, points: int = 12,
               rounds: int = 3) -> Threshold:
    """Smallest value in [lo, hi] for which ``overturns`` is true, by refined grids.

    ``overturns`` evaluates a whole grid at once (one batch simulation per round) and returns,
    per candidate, whether it went beyond and when its tyre left rolling. ``value`` is
    ``math.inf`` if even ``hi`` does not overturn; it is resolved to
    (hi - lo) / (points - 1) ** rounds.
    """
    below, departed_below, departed = math.nan, math.nan, math.nan
    tyre_below, tyre = 'rolled', 'rolled'
    for _ in range(rounds):
        grid = np.linspace(lo, hi, points)
        over, run = overturns(grid)
        left, how = run.departed, _tyre_words(run)
        if not over.any():
            return Threshold(math.inf, float(grid[-1]), math.nan, float(left[-1]), 'rolled',
                             how[-1])
        first = int(np.argmax(over))
        if first == 0:
            return Threshold(float(grid[0]), below, float(left[0]), departed_below, how[0],
                             tyre_below)
        lo, hi = float(grid[first - 1]), float(grid[first])
        below, departed_below, departed = lo, float(left[first - 1]), float(left[first])
        tyre_below, tyre = how[first - 1], how[first]
    return Threshold(hi, below, departed, departed_below, tyre, tyre_below)


def step_overturn_threshold(params: MonowheelParams, *,
                            criterion: Criterion = 'past horizontal',
                            duration: float | None = None, dt: float = 2e-3,
                            rounds: int = 3) -> Threshold:
    """:func:`step_overturn_limit` [N m] with whether the runs at the limit left rolling."""
    bound = _hanging(params) - frame_angle_limit(criterion)
    if duration is None:
        duration = 3.0 if criterion == 'past horizontal' else 6.0

    held = duration

    def overturns(ce: Grid) -> tuple[npt.NDArray[np.bool_], BatchResult]:
        batch = BatchModel([params] * ce.size)
        run = simulate_batch(batch, held, dt=dt, engine_torque=ce,
                             every=max(1, math.ceil(held / dt)))
        return np.asarray(run.minimum[:, 0] < bound), run

    return _threshold(overturns, 0.0, params.max_engine_torque, rounds=rounds)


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
    :func:`step_overturn_threshold` also says whether the runs at it left rolling.
    """
    return step_overturn_threshold(params, criterion=criterion, duration=duration, dt=dt,
                                   rounds=rounds).value


def brake_overturn_threshold(params: MonowheelParams, *,
                             criterion: Criterion = 'past horizontal',
                             brake_torque: float | None = None, duration: float = 4.0,
                             dt: float = 2e-3, max_speed: float = 30.0,
                             rounds: int = 3) -> Threshold:
    """:func:`brake_overturn_speed` [m/s] with whether the runs at the limit left rolling.

    On a slippery road (friction_coefficient below the stop's |Fx| / Fy) the runs at the
    threshold skid: the frame then swings, or not, with a sliding tyre.
    """
    cb = params.max_brake_torque if brake_torque is None else brake_torque
    bound = _hanging(params) + frame_angle_limit(criterion)

    def overturns(speed: Grid) -> tuple[npt.NDArray[np.bool_], BatchResult]:
        batch = BatchModel([params] * speed.size)
        x0 = np.zeros((speed.size, 4))
        x0[:, 0] = _hanging(params)
        x0[:, 3] = speed / params.wheel_radius
        run = simulate_batch(batch, duration, dt=dt, brake_torque=cb, initial_state=x0,
                             every=max(1, math.ceil(duration / dt)))
        return np.asarray(run.maximum[:, 0] > bound), run

    return _threshold(overturns, 0.0, max_speed, rounds=rounds)


def brake_overturn_speed(params: MonowheelParams, *, criterion: Criterion = 'past horizontal',
                         brake_torque: float | None = None, duration: float = 4.0,
                         dt: float = 2e-3, max_speed: float = 30.0, rounds: int = 3) -> float:
    """Lowest speed [m/s] from which a brake couple swings the frame beyond a criterion.

    Backward, beyond ``criterion``, with ``brake_torque`` [N m] (default: the largest);
    ``math.inf`` if no speed up to ``max_speed`` does.
    The vehicle rolls at the speed with the frame hanging; the brake is applied at t = 0 and
    held for ``duration`` [s]; resolved to max_speed / 11 ** rounds. A brake that locks frame
    and wheel together carries the frame round with the wheel until it slips again.
    :func:`brake_overturn_threshold` also says whether the runs at it left rolling (skidded).
    """
    return brake_overturn_threshold(params, criterion=criterion, brake_torque=brake_torque,
                                    duration=duration, dt=dt, max_speed=max_speed,
                                    rounds=rounds).value


def _ramp_durations(params: MonowheelParams, rates: npt.NDArray[np.float64],
                    settle: float) -> float:
    return float(params.max_engine_torque / np.min(rates) + settle)


def ramp_overturn_threshold(params: MonowheelParams, *,
                            criterion: Criterion = 'past horizontal', min_rate: float = 0.01,
                            max_rate: float = 1000.0, settle: float = 5.0, dt: float = 2e-3,
                            rounds: int = 3) -> Threshold:
    """:func:`ramp_overturn_rate` [N m/s] with whether the runs at the limit left rolling."""
    bound = _hanging(params) - frame_angle_limit(criterion)

    def overturns(log_rates: Grid) -> tuple[npt.NDArray[np.bool_], BatchResult]:
        rates = 10.0 ** log_rates
        batch = BatchModel([params] * rates.size)
        duration = _ramp_durations(params, rates, settle)
        run = simulate_batch(batch, duration, dt=dt, engine_torque=lambda t: rates * t,
                             every=max(1, math.ceil(duration / dt)))
        return np.asarray(run.minimum[:, 0] < bound), run

    found = _threshold(overturns, math.log10(min_rate), math.log10(max_rate), rounds=rounds)
    return Threshold(found.value if math.isinf(found.value) else 10.0 ** found.value,
                     10.0 ** found.below, found.departed, found.departed_below, found.tyre,
                     found.tyre_below)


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
    :func:`ramp_overturn_threshold` also says whether the runs at it left rolling.
    """
    return ramp_overturn_threshold(params, criterion=criterion, min_rate=min_rate,
                                   max_rate=max_rate, settle=settle, dt=dt,
                                   rounds=rounds).value


@dataclass(frozen=True)
class RampResponse:
    """What a ramp of the engine couple from rest does within the envelope.

    ``rate`` [N m/s]; ``peak_tilt`` [rad], the largest forward frame angle from hanging;
    ``peak_couple`` [N m], the largest engine couple that acted (after the envelope);
    ``couple_at_peak`` [N m] and ``speed_at_peak`` [m/s] (the wheel centre's) at the instant of
    the peak tilt; ``departed`` [s], the end of the first step in which the tyre left rolling,
    NaN if it rolled throughout.
    """

    rate: float
    peak_tilt: float
    peak_couple: float
    couple_at_peak: float
    speed_at_peak: float
    departed: float = math.nan


def ramp_response(params: MonowheelParams, rate: float, *, settle: float = 5.0,
                  dt: float = 2e-3) -> RampResponse:
    """Simulate a ramp of ``rate`` [N m/s] from rest (see :func:`ramp_overturn_rate`)."""
    from .integrator import trajectory

    model = MonowheelModel(params)
    duration = params.max_engine_torque / rate + settle
    hang = _hanging(params)
    peak = (-math.inf, 0.0, 0.0)
    peak_couple = 0.0
    departed = math.nan
    for s in trajectory(model, duration, dt=dt, engine_torque=lambda t: rate * t):
        couple = model.applied_couples(s.state, s.engine_torque, 0.0)[0]
        peak_couple = max(peak_couple, couple)
        tilt = hang - s.state[0]
        if tilt > peak[0]:
            peak = (tilt, couple, params.wheel_radius * s.state[3] + s.state[5])
        if math.isnan(departed) and _left_rolling(s.state):
            departed = s.t
    return RampResponse(rate, peak[0], peak_couple, peak[1], peak[2], departed)


def _left_rolling(state: npt.ArrayLike) -> bool:
    """Whether a state (8 values, from a rolling start with slip 0) is off rolling contact."""
    x = np.asarray(state, dtype=float)
    return bool(x[4] != 0.0 or x[5] != 0.0 or x[6] != 0.0 or x[7] != 0.0)


@dataclass(frozen=True)
class SaddleNodeRamp:
    """Where a slow ramp reaches the saddle-node tilt, with no limits and no losses.

    ``rate`` [N m/s]; ``time`` [s], ``engine_torque`` [N m], ``speed`` [m/s] and
    ``engine_power`` [W] at the first instant the frame's tilt from hanging exceeds the
    saddle-node tilt (:func:`~monowheel_sim.model.overturn_limit`), or all NaN if it does not
    within ``duration``. ``departed`` [s]: the end of the first step in which the tyre left
    rolling before that instant, NaN if it rolled until then.
    """

    rate: float
    time: float
    engine_torque: float
    speed: float
    engine_power: float
    departed: float = math.nan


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
    departed = math.nan
    for s in trajectory(model, span, dt=dt, engine_torque=lambda t: rate * t,
                        apply_limits=False):
        if math.isnan(departed) and _left_rolling(s.state):
            departed = s.t
        if hang - s.state[0] > limit.tilt:
            omega = model.engine_speed(s.state)
            return SaddleNodeRamp(rate, s.t, s.engine_torque,
                                  params.wheel_radius * s.state[3] + s.state[5],
                                  s.engine_torque * omega, departed)
    return SaddleNodeRamp(rate, math.nan, math.nan, math.nan, math.nan, departed)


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

    ``xs`` and ``ys`` are the grid axes; ``forward`` and ``backward`` (len(y), len(x)) [rad]
    are the largest forward tilt (-min theta1, launching) and backward swing (max theta1,
    braking) of each vehicle from hanging, NaN where the parameter combination is invalid.
    Above pi/2 the frame swung past horizontal; above pi it went over the top (the rider
    looped). ``departed`` (len(y), len(x)) [s]: the end of the first step in which the
    vehicle's tyre left rolling, NaN if it rolled throughout (or is invalid); ``slid`` and
    ``lifted``: how it left (:func:`tyre_departures`).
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
    departed: npt.NDArray[np.float64]
    slid: npt.NDArray[np.bool_]
    lifted: npt.NDArray[np.bool_]

    @property
    def rolled(self) -> npt.NDArray[np.bool_]:
        """Per valid vehicle: its tyre rolled throughout (False where invalid)."""
        return np.asarray(np.isfinite(self.forward) & np.isnan(self.departed))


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
    departed = np.full((ys.size, xs.size), np.nan)
    slid = np.zeros((ys.size, xs.size), dtype=bool)
    lifted = np.zeros((ys.size, xs.size), dtype=bool)
    if vehicles:
        batch = BatchModel(vehicles)
        hanging = np.array([_hanging(v) for v in vehicles])
        x0 = np.zeros((batch.n, 4))
        x0[:, 0] = hanging
        run = simulate(
            batch, duration, dt=dt, every=max(1, math.ceil(duration / dt)),
            engine_torque=lambda t: engine_torque if t < launch else 0.0,
            brake_torque=lambda t: 0.0 if t < launch else brake_torque, initial_state=x0)
        rows, cols = np.array(index).T
        forward[rows, cols] = hanging - run.minimum[:, 0]
        backward[rows, cols] = run.maximum[:, 0] - hanging
        departed[rows, cols] = run.departed
        slid[rows, cols], lifted[rows, cols] = tyre_departures(run)
    return ManoeuvreMap(x_name, xs, y_name, ys, forward, backward, engine_torque, launch,
                        brake_torque, duration, dt, departed, slid, lifted)


# ---------------------------------------------------------------------------- friction, grades

def with_friction(params: MonowheelParams, mu: float) -> MonowheelParams:
    """Return the vehicle on a road of static friction ``mu`` (friction_coefficient).

    The kinetic coefficient keeps the vehicle's ratio mu_k / mu_s (0.75 / 0.9 by default), so
    that a wet road is the dry one scaled.
    """
    ratio = params.kinetic_friction_coefficient / params.friction_coefficient
    return MonowheelParams(**{**params.to_dict(), 'friction_coefficient': float(mu),
                              'kinetic_friction_coefficient': float(mu) * ratio})


def _on_grade(params: MonowheelParams, grade: float) -> MonowheelParams:
    return MonowheelParams(**{**params.to_dict(), 'road_grade': float(grade)})


def _frame_at(params: MonowheelParams, moment: float) -> float:
    """theta1 [rad] at which the frame's weight gives ``moment`` [N m] forward (0 to M1 g rho1).

    M1 g rho1 cos(phi - gamma) = moment, the CoG forward of hanging (moment M1 g rho1: level).
    """
    c = min(1.0, max(0.0, moment / params.pendulum_moment))
    return _hanging(params) - 0.5 * math.pi + math.acos(c)


@dataclass(frozen=True)
class ClimbCheck:
    """Whether the vehicle holds a steady climb on each grade (by simulation).

    At ``speed`` [m/s] on each of ``grades`` [rad] the couple between frame and wheel is the
    steady climb's (:func:`~.steady_state.cruise`) where the frame and the engine can give it,
    else the most they can give (the frame level, or the engine's bound at that engine speed:
    the state of :func:`~.steady_state.climbing_grade`'s limit); the frame starts where it
    balances that couple, at rest, the wheel rolling at ``speed``; the couple is held for
    ``duration`` [s]. ``engine_torque`` [N m] per grade; ``speed_change`` [m/s] at the end;
    ``departed`` [s] (NaN if the tyre rolled throughout).
    """

    speed: float
    grades: npt.NDArray[np.float64]
    engine_torque: npt.NDArray[np.float64]
    speed_change: npt.NDArray[np.float64]
    departed: npt.NDArray[np.float64]

    @property
    def holds(self) -> npt.NDArray[np.bool_]:
        """Per grade: the speed held (to 1e-9 m/s) or gained, the tyre rolling throughout."""
        return np.asarray((self.speed_change >= -1e-9) & np.isnan(self.departed))


def climb_check(params: MonowheelParams, speed: float, grades: npt.ArrayLike, *,
                duration: float = 0.2, dt: float = 1e-3) -> ClimbCheck:
    """Simulate a steady climb at ``speed`` [m/s] > 0 up each grade (see :class:`ClimbCheck`).

    The couple between frame and wheel is te = min(need, M1 g rho1 + c omega - D (h - R),
    eta ne D_e(ne omega)), need = s Fy + R D + R M g sin(gamma) + c omega: the steady climb's,
    else all the frame can react (level) or all the engine gives. Below
    :func:`~.steady_state.climbing_grade` the speed holds and the tyre rolls; above it the
    speed falls (pendulum, engine) or the tyre slides (friction); the tests check both.
    """
    from .powertrain import drive_bound

    if not (math.isfinite(speed) and speed > 0.0):
        msg = (f'speed: must be finite and > 0 m/s (at rest the stuck rolling resistance holds '
               f'the wheel: see standstill_check), got {speed!r}')
        raise ValueError(msg)
    gs = np.atleast_1d(np.asarray(grades, dtype=float))
    vehicles = [_on_grade(params, g) for g in gs]
    p = params
    omega = speed / p.wheel_radius
    drag = p.air_drag_coefficient * speed * speed
    share = p.drivetrain_efficiency * p.engine_ratio
    arm = drag * (p.effective_drag_height - p.wheel_radius)
    weight = p.total_mass * p.gravity
    need = (p.rolling_resistance_length * weight * np.cos(gs) + p.wheel_radius * drag
            + p.wheel_radius * weight * np.sin(gs) + p.bearing_damping * omega)
    most = min(p.pendulum_moment + p.bearing_damping * omega - arm,
               share * drive_bound(p.envelope, p.engine_ratio * omega))
    te = np.minimum(need, most)
    moment = te - p.bearing_damping * omega + arm
    x0 = np.zeros((gs.size, 4))
    x0[:, 0] = [_frame_at(v, m) for v, m in zip(vehicles, moment, strict=True)]
    x0[:, 3] = omega
    run = simulate_batch(BatchModel(vehicles), duration, dt=dt, engine_torque=te / share,
                         initial_state=x0, every=max(1, math.ceil(duration / dt)))
    end = run.state[-1]
    return ClimbCheck(float(speed), gs, te / share,
                      p.wheel_radius * end[:, 3] + end[:, 5] - speed, run.departed)


@dataclass(frozen=True)
class StandstillCheck:
    """Whether the vehicle stays at rest on each grade, held as well as it can be (simulated).

    On each of ``grades`` [rad], from rest with the frame where its moment is the least that
    holds the wheel (R M g sin(gamma) - s M g cos(gamma), at most M1 g rho1: level), held by
    ``holder`` (the brake at its maximum, or the engine couple whose drivetrain friction holds
    that moment) for ``duration`` [s]: ``distance`` [m], the wheel centre's displacement along
    the road at the end (negative: rolled or slid back), ``departed`` [s] (NaN if it rolled).
    """

    holder: str
    grades: npt.NDArray[np.float64]
    distance: npt.NDArray[np.float64]
    departed: npt.NDArray[np.float64]

    @property
    def stands(self) -> npt.NDArray[np.bool_]:
        """Per grade: it did not move at all, the tyre rolling (at rest) throughout."""
        return np.asarray((self.distance == 0.0) & np.isnan(self.departed))


def standstill_check(params: MonowheelParams, grades: npt.ArrayLike, *,
                     holder: str = 'brake', duration: float = 2.0,
                     dt: float = 1e-3) -> StandstillCheck:
    """Simulate a vehicle held at rest on each grade (see :class:`StandstillCheck`)."""
    if holder not in ('brake', 'engine'):
        msg = f"holder: must be 'brake' or 'engine', got {holder!r}"
        raise ValueError(msg)
    gs = np.atleast_1d(np.asarray(grades, dtype=float))
    vehicles = [_on_grade(params, g) for g in gs]
    p = params
    weight = p.total_mass * p.gravity
    need = (p.wheel_radius * weight * np.sin(gs)
            - p.rolling_resistance_length * weight * np.cos(gs))
    moment = np.clip(need, 0.0, p.pendulum_moment)
    x0 = np.zeros((gs.size, 4))
    x0[:, 0] = [_frame_at(v, m) for v, m in zip(vehicles, moment, strict=True)]
    if holder == 'brake':
        ce, cb = np.zeros(gs.size), np.full(gs.size, p.max_brake_torque)
    else:
        # The stuck drivetrain holds the frame's moment up to ne * Ce / eta (the engine turned
        # back against its couple): the least couple that holds it.
        ce, cb = moment * p.drivetrain_efficiency / p.engine_ratio, np.zeros(gs.size)
    run = simulate_batch(BatchModel(vehicles), duration, dt=dt, engine_torque=ce,
                         brake_torque=cb, initial_state=x0,
                         every=max(1, math.ceil(duration / dt)))
    end = run.state[-1]
    return StandstillCheck(holder, gs, p.wheel_radius * end[:, 1] + end[:, 4], run.departed)


@dataclass(frozen=True)
class HillStart:
    """A start from rest up a grade: what the closed forms allow and what a simulation does.

    ``grade`` [rad]. Closed forms (quasi-static): ``stands``, a standstill held by the brake
    exists (:func:`~.steady_state.standstill_grade`); ``low`` [N m], the least engine couple
    that moves the vehicle, (R M g sin(gamma) + s M g cos(gamma)) / (eta ne); ``high`` [N m],
    the most before the frame passes level, min(D_e(0), M1 g rho1 / (eta ne)), D_e(0) the
    engine's drive bound at rest; ``grips``, tan(gamma) <= mu_s (the tyre holds the weight's
    pull down the road). ``can_start``: a couple between low and high exists and the tyre grips.

    Simulated: from rest with the brake holding (the frame where its moment holds the wheel,
    or level if none does), the brake released at t = 0 and the engine couple ramped from the
    holding couple to ``engine_torque`` [N m] over ``ramp`` [s], then held, until
    ``duration`` [s]. ``outcome``: ``'over the top'`` or ``'past horizontal'`` (the frame,
    forward, beyond that criterion at some instant), else ``'lifts off'`` or ``'slides'`` (the
    tyre left rolling), else ``'starts'`` (uphill and still moving up at the end), ``'rolls
    back'`` (below its start at the end) or ``'stays'``. ``distance`` [m] along the road and
    ``speed`` [m/s] (the wheel centre's) at the end, ``peak_tilt`` [rad] the largest forward
    tilt from hanging, ``departed`` [s] when the tyre first left rolling (NaN if never) and
    ``tyre`` how: ``'rolled'`` (throughout), ``'slid'`` or ``'lifted off'``.
    """

    grade: float
    stands: bool
    low: float
    high: float
    grips: bool
    engine_torque: float
    ramp: float
    duration: float
    outcome: str
    distance: float
    speed: float
    peak_tilt: float
    departed: float
    tyre: str

    @property
    def can_start(self) -> bool:
        """Quasi-statically: some engine couple moves it up with the frame below level."""
        return self.low < self.high and self.grips


def hill_start_window(params: MonowheelParams, grade: float) -> tuple[float, float]:
    """Engine couples [N m] (low, high) between which a start up ``grade`` [rad] is possible.

    Quasi-static (see :class:`HillStart`): ``low`` moves the vehicle against the slope and
    rolling resistance, ``high`` is the most the engine gives at rest or the frame reacts
    level. No start if low >= high.
    """
    from .powertrain import drive_bound

    p = params
    weight = p.total_mass * p.gravity
    share = p.drivetrain_efficiency * p.engine_ratio
    low = (p.wheel_radius * weight * math.sin(grade)
           + p.rolling_resistance_length * weight * math.cos(grade)) / share
    high = min(drive_bound(p.envelope, 0.0), p.pendulum_moment / share)
    return low, high


def hill_starts(params: MonowheelParams, grades: Sequence[float], *,
                engine_torque: float | Sequence[float] | None = None, ramp: float = 2.0,
                duration: float = 6.0, dt: float = 2e-3) -> list[HillStart]:
    """Start from rest up each of ``grades`` [rad] (>= 0), in one batch (see :class:`HillStart`).

    ``engine_torque`` [N m] (one, or one per grade): the couple the start ramps to; default the
    middle of the window (low + high) / 2 where there is one, else ``high`` (the most the frame
    or the engine allows: the vehicle rolls back). The vehicle's own friction applies.
    """
    from .steady_state import standstill_grade

    gs = [float(g) for g in grades]
    if not gs or any(not (math.isfinite(g) and 0.0 <= g < 0.5 * math.pi) for g in gs):
        msg = f'grades: must be finite, in [0, pi/2) rad (uphill), at least one; got {gs!r}'
        raise ValueError(msg)
    if not (math.isfinite(ramp) and ramp >= 0.0):
        msg = f'ramp: must be finite and >= 0 s, got {ramp!r}'
        raise ValueError(msg)
    p = params
    share = p.drivetrain_efficiency * p.engine_ratio
    windows = [hill_start_window(p, g) for g in gs]
    if engine_torque is None:
        targets = [0.5 * (lo + hi) if lo < hi else hi for lo, hi in windows]
    else:
        given = np.broadcast_to(np.asarray(engine_torque, dtype=float), (len(gs),))
        targets = [float(v) for v in given]
    vehicles = [_on_grade(p, g) for g in gs]
    weight = p.total_mass * p.gravity
    # The brake held the frame where its moment balances the slope (rolling resistance idle),
    # level if it cannot; the engine takes over from the couple that holds that moment.
    moment = np.array([min(p.pendulum_moment, p.wheel_radius * weight * math.sin(g))
                       for g in gs])
    x0 = np.zeros((len(gs), 4))
    x0[:, 0] = [_frame_at(v, m) for v, m in zip(vehicles, moment, strict=True)]
    start = moment / share
    target = np.array(targets)

    def couple(t: float) -> npt.NDArray[np.float64]:
        share_done = 1.0 if ramp == 0.0 else min(1.0, t / ramp)
        return np.asarray(start + (target - start) * share_done)

    run = simulate_batch(BatchModel(vehicles), duration, dt=dt, engine_torque=couple,
                         initial_state=x0, every=max(1, math.ceil(duration / dt)))
    slid, lifted = tyre_departures(run)
    tyres = _tyre_words(run)
    end = run.state[-1]
    hanging = np.array([_hanging(v) for v in vehicles])
    tilt = hanging - run.minimum[:, 0]
    out = []
    for i, g in enumerate(gs):
        lo, hi = windows[i]
        distance = p.wheel_radius * end[i, 1] + end[i, 4]
        speed = p.wheel_radius * end[i, 3] + end[i, 5]
        if tilt[i] > frame_angle_limit('over the top'):
            outcome = 'over the top'
        elif tilt[i] > frame_angle_limit('past horizontal'):
            outcome = 'past horizontal'
        elif lifted[i]:
            outcome = 'lifts off'
        elif slid[i]:
            outcome = 'slides'
        elif distance > 0.0 and speed > 0.0:
            outcome = 'starts'
        elif distance < 0.0:
            outcome = 'rolls back'
        else:
            outcome = 'stays'
        out.append(HillStart(
            g, g <= standstill_grade(p).grade, lo, hi,
            math.tan(g) <= p.friction_coefficient, targets[i], ramp, duration, outcome,
            float(distance), float(speed), float(tilt[i]), float(run.departed[i]), tyres[i]))
    return out


# ------------------------------------------------------------------------- braking with friction

def _stops(run: BatchResult, radius: float) -> tuple[npt.NDArray[np.float64],
                                                     npt.NDArray[np.float64]]:
    """Per vehicle: when [s] its wheel centre's speed first reached 0, and how far [m] it ran.

    Linear between the run's samples (so within its sampling interval of the instant); NaN if
    it did not stop within the run.
    """
    speed = radius * run.state[:, :, 3] + run.state[:, :, 5]
    position = radius * run.state[:, :, 1] + run.state[:, :, 4]
    n = speed.shape[1]
    time, distance = np.full(n, np.nan), np.full(n, np.nan)
    for i in range(n):
        stopped = np.flatnonzero(speed[:, i] <= 0.0)
        if stopped.size == 0:
            continue
        k = int(stopped[0])
        if k == 0:
            time[i], distance[i] = 0.0, 0.0
            continue
        v0, v1 = speed[k - 1, i], speed[k, i]
        f = v0 / (v0 - v1)
        time[i] = run.time[k - 1] + f * (run.time[k] - run.time[k - 1])
        distance[i] = position[k - 1, i] + f * (position[k, i] - position[k - 1, i])
    return time, distance


def _brake_runs(vehicles: Sequence[MonowheelParams], speeds: npt.ArrayLike,
                brake: npt.ArrayLike, duration: float, dt: float,
                every: int) -> tuple[BatchResult, npt.NDArray[np.float64]]:
    """Brake from each speed with the frame hanging; returns the run and the hanging angles."""
    batch = BatchModel(list(vehicles))
    hanging = np.array([_hanging(v) for v in vehicles])
    x0 = np.zeros((batch.n, 4))
    x0[:, 0] = hanging
    x0[:, 3] = np.asarray(speeds, dtype=float) / np.array([v.wheel_radius for v in vehicles])
    run = simulate_batch(batch, duration, dt=dt, brake_torque=np.asarray(brake, dtype=float),
                         initial_state=x0, every=every)
    return run, hanging


def _failure(beyond: bool, over: bool, slid: bool, lifted: bool,
             criterion: Criterion) -> str:
    """Words for what made a brake run fail: the tyre, then the frame."""
    parts = []
    if lifted:
        parts.append('lift-off')
    elif slid:
        parts.append('skid')
    if beyond:
        parts.append('frame over the top' if over else f'frame {criterion}')
    return ' and '.join(parts)


@dataclass(frozen=True)
class BrakeLimits:
    """The hardest brake from speed that keeps the tyre rolling and the frame within a criterion.

    Arrays (len(mus), len(speeds)), per road friction mu (static; kinetic at the vehicle's
    ratio, :func:`with_friction`) and speed [m/s]. The brake couple is a step at t = 0, from a
    roll with the frame hanging, held for ``duration`` [s]; a run *passes* if its tyre rolled
    throughout and the frame's backward swing from hanging stayed within ``criterion``.

    ``brake_torque`` [N m]: the largest couple of the refined grid below which every grid
    couple passed (max_brake_torque if all did); ``failed_torque`` [N m]: the next one, which
    failed (``math.inf`` if none up to max_brake_torque did), resolved to max_brake_torque /
    (points - 1) ** rounds; ``mechanism``: what the failing run did (``'skid'``,
    ``'lift-off'``, ``'frame past horizontal'``, ``'frame over the top'``, joined by "and"), or
    ``"the brake's maximum"`` where none failed. For the passing run: ``stop_time`` [s] and
    ``stop_distance`` [m] to the first instant its speed reached 0 (NaN if not within the run;
    to within ``every`` * ``dt``, the sampling interval), ``deceleration`` [m/s^2] =
    speed / stop_time (its mean), ``peak`` [rad] its largest backward swing from hanging.
    ``failed_departed`` [s]: when the failing run's tyre left rolling (NaN if it rolled).

    A larger couple need not stop sooner (a frame that swings far gives the wheel back some of
    its couple): ``fastest_torque`` [N m] and ``fastest_time`` [s] are those of the shortest
    stop among every passing run the search tried, on all its grids (NaN if none stopped).
    """

    mus: npt.NDArray[np.float64]
    speeds: npt.NDArray[np.float64]
    criterion: Criterion
    duration: float
    dt: float
    every: int
    brake_torque: npt.NDArray[np.float64]
    failed_torque: npt.NDArray[np.float64]
    mechanism: list[list[str]]
    stop_time: npt.NDArray[np.float64]
    stop_distance: npt.NDArray[np.float64]
    deceleration: npt.NDArray[np.float64]
    peak: npt.NDArray[np.float64]
    failed_departed: npt.NDArray[np.float64]
    fastest_torque: npt.NDArray[np.float64]
    fastest_time: npt.NDArray[np.float64]


def _brake_duration(params: MonowheelParams, mus: npt.NDArray[np.float64],
                    speeds: npt.NDArray[np.float64]) -> float:
    """Return the default run [s] of a brake study: 4 s and a slow stop from the top speed.

    The stop at half the weakest skid's deceleration, mu_k g / 2.
    """
    ratio = params.kinetic_friction_coefficient / params.friction_coefficient
    slowest = 0.5 * params.gravity * ratio * float(np.min(mus))
    return 4.0 + float(np.max(speeds)) / slowest


def brake_limits(params: MonowheelParams, mus: npt.ArrayLike, speeds: npt.ArrayLike, *,
                 criterion: Criterion = 'past horizontal', duration: float | None = None,
                 dt: float = 2e-3, points: int = 12, rounds: int = 3,
                 every: int = 5) -> BrakeLimits:
    """Find, per friction and speed, the hardest brake that neither skids nor loops the rider.

    See :class:`BrakeLimits`. One batch per round holds every (mu, speed, couple) candidate;
    ``duration`` defaults to :func:`_brake_duration` (long enough for the slowest skid to
    stop); states are sampled every ``every`` steps for the stop's instant.
    """
    mu_axis = np.atleast_1d(np.asarray(mus, dtype=float))
    v_axis = np.atleast_1d(np.asarray(speeds, dtype=float))
    if duration is None:
        duration = _brake_duration(params, mu_axis, v_axis)
    frame_angle_limit(criterion)
    roads = [with_friction(params, mu) for mu in mu_axis]
    shape = (mu_axis.size, v_axis.size)
    cells = [(i, j) for i in range(shape[0]) for j in range(shape[1])]
    lo = {c: 0.0 for c in cells}
    hi = {c: params.max_brake_torque for c in cells}
    passed: dict[tuple[int, int], tuple[float, float, float, float]] = {}
    failed: dict[tuple[int, int], tuple[float, str, float]] = {}
    fastest = {c: (math.nan, math.inf) for c in cells}
    active = list(cells)
    for _ in range(rounds):
        if not active:
            break
        grids = {c: np.linspace(lo[c], hi[c], points) for c in active}
        vehicles = [roads[c[0]] for c in active for _ in range(points)]
        speed = np.repeat([v_axis[c[1]] for c in active], points)
        couples = np.concatenate([grids[c] for c in active])
        run, hanging = _brake_runs(vehicles, speed, couples, duration, dt, every)
        swing = run.maximum[:, 0] - hanging
        beyond = swing > frame_angle_limit(criterion)
        slid, lifted = tyre_departures(run)
        fails = beyond | ~run.rolled
        stop_time, stop_distance = _stops(run, params.wheel_radius)
        still = []
        for n, c in enumerate(active):
            k = slice(n * points, (n + 1) * points)
            bad = fails[k]
            grid = grids[c]
            first = int(np.argmax(bad)) if bad.any() else points
            for q in range(n * points, n * points + first):  # the passing runs
                if stop_time[q] < fastest[c][1]:
                    fastest[c] = (float(couples[q]), float(stop_time[q]))
            if first < points:
                q = n * points + first
                failed[c] = (float(grid[first]),
                             _failure(bool(beyond[q]), bool(swing[q] > math.pi),
                                      bool(slid[q]), bool(lifted[q]), criterion),
                             float(run.departed[q]))
            if first > 0:
                q = n * points + first - 1
                passed[c] = (float(grid[first - 1]), float(stop_time[q]),
                             float(stop_distance[q]), float(swing[q]))
            if 0 < first < points:
                lo[c], hi[c] = float(grid[first - 1]), float(grid[first])
                still.append(c)
            elif first == points:
                failed.pop(c, None)
        active = still
    brake = np.full(shape, np.nan)
    failed_torque = np.full(shape, math.inf)
    mechanism = [["the brake's maximum"] * shape[1] for _ in range(shape[0])]
    stop_time = np.full(shape, np.nan)
    stop_distance = np.full(shape, np.nan)
    peak = np.full(shape, np.nan)
    failed_departed = np.full(shape, np.nan)
    for c in cells:
        if c in passed:
            brake[c], stop_time[c], stop_distance[c], peak[c] = passed[c]
        if c in failed:
            failed_torque[c], mechanism[c[0]][c[1]], failed_departed[c] = failed[c]
    with np.errstate(divide='ignore', invalid='ignore'):
        deceleration = np.where(stop_time > 0.0, v_axis[None, :] / stop_time, np.nan)
    fastest_torque = np.full(shape, np.nan)
    fastest_time = np.full(shape, np.nan)
    for c, (couple, time) in fastest.items():
        if math.isfinite(time):
            fastest_torque[c], fastest_time[c] = couple, time
    return BrakeLimits(mu_axis, v_axis, criterion, duration, dt, every, brake, failed_torque,
                       mechanism, stop_time, stop_distance, deceleration, peak,
                       failed_departed, fastest_torque, fastest_time)


#: The outcomes of a hard brake on :class:`BrakeMap`, in the order of its ``code``.
BRAKE_OUTCOMES = (
    'rolled, stopped, frame within horizontal',
    'rolled, frame within horizontal, not stopped within the run',
    'rolled, frame past horizontal',
    'rolled, frame over the top',
    'slid, frame within horizontal',
    'slid, frame past horizontal',
    'slid, frame over the top',
    'lifted off (and may have slid)',
)


@dataclass(frozen=True)
class BrakeMap:
    """What one brake step does over a grid of road friction and speed.

    ``mus`` (static friction; kinetic at the vehicle's ratio, :func:`with_friction`) and
    ``speeds`` [m/s] are the axes; arrays are (len(mus), len(speeds)). From a roll with the
    frame hanging, ``brake_torque`` [N m] from t = 0 for ``duration`` [s]: ``peak`` [rad], the
    largest backward swing of the frame from hanging (beyond pi/2 past horizontal, beyond pi
    over the top); ``departed`` [s], when the tyre first left rolling (NaN: it rolled
    throughout); ``slid`` and ``lifted`` (:func:`tyre_departures`); ``stop_time`` [s], the
    first instant the wheel centre's speed reached 0 (NaN if not within the run).
    """

    mus: npt.NDArray[np.float64]
    speeds: npt.NDArray[np.float64]
    brake_torque: float
    duration: float
    dt: float
    peak: npt.NDArray[np.float64]
    departed: npt.NDArray[np.float64]
    slid: npt.NDArray[np.bool_]
    lifted: npt.NDArray[np.bool_]
    stop_time: npt.NDArray[np.float64]

    @property
    def code(self) -> npt.NDArray[np.int64]:
        """Per cell: the index of its outcome in :data:`BRAKE_OUTCOMES`."""
        frame = np.where(self.peak > math.pi, 2, np.where(self.peak > 0.5 * math.pi, 1, 0))
        code = np.where(self.slid, 4 + frame, np.where(frame > 0, 1 + frame, 0))
        code = np.where(~self.slid & (frame == 0) & np.isnan(self.stop_time), 1, code)
        return np.asarray(np.where(self.lifted, 7, code), dtype=np.int64)

    def labels(self) -> list[list[str]]:
        """Per cell, in short words.

        'stop' (rolled, stopped, frame within horizontal), 'roll' (the same, not stopped
        within the run), else S (slid) or L (lifted off), H (frame past horizontal) or O (over
        the top), joined by spaces.
        """
        out = []
        for i in range(self.mus.size):
            row = []
            for j in range(self.speeds.size):
                parts = []
                if self.lifted[i, j]:
                    parts.append('L')
                elif self.slid[i, j]:
                    parts.append('S')
                if self.peak[i, j] > math.pi:
                    parts.append('O')
                elif self.peak[i, j] > 0.5 * math.pi:
                    parts.append('H')
                if not parts:
                    parts.append('roll' if math.isnan(self.stop_time[i, j]) else 'stop')
                row.append(' '.join(parts))
            out.append(row)
        return out


def brake_map(params: MonowheelParams, mus: npt.ArrayLike, speeds: npt.ArrayLike, *,
              brake_torque: float | None = None, duration: float | None = None,
              dt: float = 2e-3, every: int = 5) -> BrakeMap:
    """Brake with ``brake_torque`` [N m] (default the largest) over friction x speed (one batch).

    See :class:`BrakeMap`; ``duration`` defaults as for :func:`brake_limits`.
    """
    mu_axis = np.atleast_1d(np.asarray(mus, dtype=float))
    v_axis = np.atleast_1d(np.asarray(speeds, dtype=float))
    cb = params.max_brake_torque if brake_torque is None else float(brake_torque)
    if duration is None:
        duration = _brake_duration(params, mu_axis, v_axis)
    roads = [with_friction(params, mu) for mu in mu_axis]
    vehicles = [roads[i] for i in range(mu_axis.size) for _ in range(v_axis.size)]
    speed = np.tile(v_axis, mu_axis.size)
    run, hanging = _brake_runs(vehicles, speed, np.full(len(vehicles), cb), duration, dt, every)
    slid, lifted = tyre_departures(run)
    stop_time, _ = _stops(run, params.wheel_radius)
    shape = (mu_axis.size, v_axis.size)
    return BrakeMap(mu_axis, v_axis, cb, duration, dt,
                    (run.maximum[:, 0] - hanging).reshape(shape), run.departed.reshape(shape),
                    slid.reshape(shape), lifted.reshape(shape), stop_time.reshape(shape))
