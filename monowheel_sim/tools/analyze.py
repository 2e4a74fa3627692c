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
"""Design-study report of a vehicle: cruise, top speed, powertrain, overturn and friction limits.

``analyze --params config/monowheel.yaml --out report/`` writes ``report.md`` and PNG figures:
the paper's eq. (24) next to the full model's cruise couple and frame tilt up to top speed,
the engine's envelope, every overturn limit with its definition (an engine step and a full
brake that swing the frame past horizontal and over the top, the couple held at constant
speed, the saddle-node limit, the ramps the envelope lets through), the friction and lift-off
limits, maps over two design parameters, the gradeability (standing and climbing, with the
mechanism that limits it, checked by simulation), hill starts, the hardest brake that neither
skids nor loops the rider by road friction and speed, and a map of a hard brake over friction
and speed. Every simulated limit and map says whether its runs left rolling (slid or lifted
off). No ROS.

``--workers N`` (a LocalCluster on this machine, bound to 127.0.0.1) or ``--scheduler
ADDRESS`` (an existing Dask cluster) runs the map's batch over Dask, with the same result.
``--monte-carlo "NAME=KIND:A:B, ..."`` instead estimates the probability that a brake from
``--speed`` swings the frame beyond ``--criterion`` (over the top by default: the rider loops)
for vehicles drawn from those distributions, and writes ``monte_carlo.md``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterator, Sequence
import contextlib
from functools import partial
import math
from pathlib import Path
import sys
import time
from typing import Any

import numpy as np

from ..config import load_vehicle
from ..model import (
    MonowheelParams,
    ParameterError,
    constant_speed_limit,
    cruise,
    distributed,
    overturn_limit,
    paper_min_cruise_torque,
    top_speed,
)
from ..model.analysis import (
    BRAKE_OUTCOMES,
    CRITERIA,
    BrakeMap,
    ManoeuvreMap,
    Threshold,
    brake_limits,
    brake_map,
    brake_overturn_threshold,
    climb_check,
    friction_limits,
    hill_starts,
    manoeuvre_map,
    ramp_overturn_threshold,
    ramp_response,
    saddle_node_ramp,
    standstill_check,
    step_overturn_threshold,
)
from ..model.batch import BatchResult, simulate_batch
from ..model.powertrain import braking_bound, drive_bound
from ..model.steady_state import Gradeability, climbing_grade, standstill_grade

__all__ = ['main', 'write_report']

#: The slow ramp whose response the report shows [N m/s].
SLOW_RAMP = 0.5

#: Walking pace [m/s], the default speed of the gradeability's headline (5 km/h).
WALKING_PACE = 1.4

#: Road friction (static) of the braking limits besides the vehicle's own [-].
ROAD_FRICTION = (0.6, 0.4, 0.2)


#: rpm per rad/s.
RPM = 60.0 / (2.0 * math.pi)


def _rpm(omega: float) -> float:
    return omega * RPM


def _figures(p: MonowheelParams, out: Path, v_top: float, sweep: tuple[str, str]) -> list[str]:
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    speeds = np.linspace(0.0, v_top, 60)
    states = [cruise(p, float(v)) for v in speeds]
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(speeds, [c.engine_torque for c in states], label='full model')
    ax[0].plot(speeds, [cruise(p, float(v), 'paper').engine_torque for v in speeds], '--',
               label='paper variant')
    ax[0].axhline(paper_min_cruise_torque(p), color='0.5', lw=0.8, label='paper eq. (24)')
    ax[0].set_ylabel('cruise engine couple Ce [N m]')
    ax[0].legend()
    ax[1].plot(speeds, [math.degrees(c.theta1) for c in states])
    ax[1].set_ylabel('frame angle theta1 [deg]\n(< 0: tilted forward)')
    ax[1].set_xlabel('speed [m/s]')
    fig.suptitle('Steady cruise (drag included) up to the top speed')
    fig.tight_layout()
    fig.savefig(out / 'cruise.png', dpi=100)
    plt.close(fig)

    # The engine's envelope: drive and braking bounds over the engine speed.
    e = p.envelope
    w_top = min(1.2 * e.wmax, 1.2 * p.engine_ratio * max(v_top, 1.0) / p.wheel_radius)
    ws = np.linspace(0.0, w_top, 400)
    drive = [drive_bound(e, float(w)) if w <= e.wmax else 0.0 for w in ws]
    brake = [-braking_bound(e, float(w)) for w in ws]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(ws * RPM, drive, label='drive (Ce * omega > 0)')
    ax.plot(ws * RPM, brake, label='engine braking (Ce * omega < 0)')
    if e.wmax <= w_top:
        ax.axvline(_rpm(e.wmax), color='C3', lw=0.8, label='rev limiter')
    ax.axhline(0.0, color='0.5', lw=0.5)
    ax.set_xlabel('engine speed relative to the frame [rpm]')
    ax.set_ylabel('largest engine couple Ce [N m]')
    ax.legend()
    ax.set_title('Engine envelope (torque, power, table and speed limits)')
    fig.tight_layout()
    fig.savefig(out / 'envelope.png', dpi=100)
    plt.close(fig)

    # Map of the saddle-node limit (closed form: instant for any grid).
    x_name, y_name = sweep
    x0, y0 = getattr(p, x_name), getattr(p, y_name)
    xs = np.linspace(0.5 * x0, 1.5 * x0, 41)
    ys = np.linspace(0.5 * y0, 1.5 * y0, 41)
    grid = np.full((ys.size, xs.size), np.nan)
    fields = p.to_dict()
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            try:
                q = MonowheelParams(**{**fields, x_name: float(x), y_name: float(y)})
                grid[i, j] = overturn_limit(q).engine_torque
            except ValueError:
                continue
    fig, ax = plt.subplots(figsize=(7, 5))
    mesh = ax.pcolormesh(xs, ys, grid, shading='auto')
    fig.colorbar(mesh, label='saddle-node limit, engine couple [N m]')
    ax.plot([x0], [y0], 'w*', ms=12, label='this vehicle')
    ax.set_xlabel(x_name)
    ax.set_ylabel(y_name)
    ax.legend(loc='upper right')
    ax.set_title('Saddle-node limit: largest couple with a frame equilibrium\n'
                 '(lossless vehicle accelerating freely)')
    fig.tight_layout()
    fig.savefig(out / 'overturn_map.png', dpi=100)
    plt.close(fig)
    return ['cruise.png', 'envelope.png', 'overturn_map.png']


def _manoeuvre_figure(p: MonowheelParams, out: Path, sweep: tuple[str, str],
                      grid: int, simulate: Callable[..., BatchResult] = simulate_batch
                      ) -> tuple[ManoeuvreMap, float]:
    """Simulate the launch-and-stop map (batch) and write manoeuvre_map.png."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    x_name, y_name = sweep
    x0, y0 = getattr(p, x_name), getattr(p, y_name)
    start = time.perf_counter()
    result = manoeuvre_map(p, x_name, np.linspace(0.5 * x0, 1.5 * x0, grid),
                           y_name, np.linspace(0.5 * y0, 1.5 * y0, grid), simulate=simulate)
    seconds = time.perf_counter() - start
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.5), sharey=True)
    fig.subplots_adjust(top=0.8)  # room for the three lines of the title
    for ax, values, title in ((axes[0], result.forward, 'launch: peak forward tilt'),
                              (axes[1], result.backward, 'stop: peak backward swing')):
        degrees = np.degrees(values)
        mesh = ax.pcolormesh(result.xs, result.ys, np.minimum(degrees, 200.0), shading='auto',
                             vmin=0.0, vmax=200.0, cmap='viridis')
        ax.contour(result.xs, result.ys, degrees, levels=[90.0], colors='w')
        ax.contour(result.xs, result.ys, degrees, levels=[180.0], colors='r')
        ax.plot([x0], [y0], 'w*', ms=12)
        _departure_marks(ax, result.xs, result.ys, result.slid, result.lifted)
        ax.set_title(title)
        ax.set_xlabel(x_name)
    axes[0].set_ylabel(y_name)
    fig.colorbar(mesh, ax=axes, label='frame angle from hanging [deg]')
    fig.suptitle(f'Ce = {result.engine_torque:g} N m for {result.launch:g} s, then '
                 f'Cb = {result.brake_torque:g} N m to {result.duration:g} s '
                 f'({grid} x {grid} vehicles, batch simulation)\n'
                 'white line: 90 deg, past horizontal; red line: 180 deg, over the top\n'
                 'x: the tyre slid, ^: it lifted off (in the launch or the stop)')
    fig.savefig(out / 'manoeuvre_map.png', dpi=100)
    plt.close(fig)
    return result, seconds


def _departure_marks(ax: Any, xs: np.ndarray, ys: np.ndarray, slid: np.ndarray,
                     lifted: np.ndarray) -> None:
    """Mark the cells of a map whose tyre slid (x) or lifted off (^)."""
    gx, gy = np.meshgrid(xs, ys)
    if slid.any():
        ax.plot(gx[slid], gy[slid], 'x', color='w', ms=4, mew=0.8, ls='none')
    if lifted.any():
        ax.plot(gx[lifted], gy[lifted], '^', color='C3', ms=4, ls='none')


def _fmt(value: float, unit: str, digits: int = 3) -> str:
    return 'none within the envelope' if math.isinf(value) else f'{value:.{digits}f} {unit}'


def _tyre(kind: str, departed: float) -> str:
    """Return 'rolled throughout', or how and when the tyre left rolling."""
    return 'rolled throughout' if kind == 'rolled' else f'{kind} from t = {departed:.3f} s'


def _runs(th: Threshold, unit: str, digits: int) -> str:
    """Say what the tyre did in the runs that bracket a limit found by bisection."""
    if math.isinf(th.value):
        return f'at {th.below:.{digits}f} {unit}: {_tyre(th.tyre_below, th.departed_below)}'
    at = f'at {th.value:.{digits}f} {unit}: {_tyre(th.tyre, th.departed)}'
    if math.isnan(th.below):
        return at
    return f'{at}; at {th.below:.{digits}f} {unit}: {_tyre(th.tyre_below, th.departed_below)}'


def _deg(grade: float) -> str:
    """Write a grade [rad] in degrees and percent, or words where no limit is set."""
    if math.isinf(grade):
        return 'none' if grade > 0 else 'none uphill'
    return f'{math.degrees(grade):.2f} deg ({100 * math.tan(grade):.1f} %)'


#: What each mechanism of :class:`Gradeability` is, in the report's words.
MECHANISMS = {
    'pendulum': 'the pendulum moment M1 g rho1 (frame level)',
    'engine': 'the engine\'s envelope through the drivetrain',
    'brake': 'the brake\'s maximum',
    'friction': 'tyre friction mu_s',
}


def _grade_row(label: str, g: Gradeability) -> str:
    return (f'| {label} | **{_deg(g.grade)}** | {MECHANISMS[g.mechanism]} | '
            f'{_deg(g.pendulum)} | {_deg(g.actuator)} ({g.actuator_name}) | '
            f'{_deg(g.friction)} |')


def _gradeability(p: MonowheelParams, climb_speed: float, v_top: float) -> list[str]:
    """Write the gradeability section: closed forms, checked by simulation at +-1 %."""
    v_rev = p.max_engine_speed * p.wheel_radius / p.engine_ratio
    brake, engine = standstill_grade(p, 'brake'), standstill_grade(p, 'engine')
    speeds = sorted({0.0, climb_speed, 2.5, 5.0, 7.5, v_top} - {s for s in (2.5, 5.0, 7.5)
                                                                 if s >= v_top})
    climbs = [climbing_grade(p, v) for v in speeds if v <= v_rev]
    at = climbing_grade(p, climb_speed)
    lines = [
        '## Gradeability',
        '',
        'The steepest road grade on which the vehicle stands still (held by the brake or the '
        'engine, frame and wheel stuck together, rolling resistance a stuck reaction up to '
        's Fy) or climbs at a steady speed (rolling resistance against the motion; speed 0 is '
        'the limit of a crawl, which a start from rest needs too). Closed forms '
        '(`steady_state.standstill_grade`, `climbing_grade`): each mechanism\'s column is the '
        'grade at which it is used up, the least sets the limit.',
        '',
        f'- Standing still: **{_deg(brake.grade)}**, set by {MECHANISMS[brake.mechanism]}.',
        f'- Climbing at {climb_speed:g} m/s: **{_deg(at.grade)}**, set by '
        f'{MECHANISMS[at.mechanism]}.',
        '',
        '| condition | steepest grade | limited by | pendulum | engine or brake | friction |',
        '| --- | --- | --- | --- | --- | --- |',
        _grade_row('standing, brake held', brake),
        _grade_row('standing, engine held', engine),
    ]
    lines += [_grade_row(f'climbing at {g.speed:.2f} m/s' if g.speed > 0.0 else
                         'crawling (speed -> 0: a start)', g) for g in climbs]
    stand = standstill_check(p, [0.99 * brake.grade, 1.01 * brake.grade])
    lines += [
        '',
        'Checked by simulation (batch, on the road_grade of each vehicle, dt = 1 ms):',
        '',
        f'- standing, brake at {p.max_brake_torque:g} N m, frame where its moment holds the '
        f'wheel, 2 s: on 0.99 x the limit it moved {stand.distance[0]:.3g} m '
        f'({"stands" if stand.stands[0] else "does not stand"}); on 1.01 x, '
        f'{stand.distance[1]:.3g} m ({"stands" if stand.stands[1] else "does not stand"}).',
    ]
    for v in sorted({climb_speed, *(s for s in (5.0, v_top) if s <= v_rev)}):
        g = climbing_grade(p, v)
        if not (math.isfinite(g.grade) and v > 0.0):
            continue
        check = climb_check(p, v, [0.99 * g.grade, 1.01 * g.grade])
        words = ['holds its speed' if h else
                 ('the tyre slid' if not math.isnan(d) else 'loses speed')
                 for h, d in zip(check.holds, check.departed, strict=True)]
        lines.append(
            f'- climbing at {v:.2f} m/s, the steady couple or the most frame and engine give, '
            f'0.2 s: on 0.99 x the limit it {words[0]} ({check.speed_change[0]:+.2g} m/s); on '
            f'1.01 x it {words[1]} ({check.speed_change[1]:+.2g} m/s).')
    lines.append('')
    return lines


def _hill_lines(p: MonowheelParams, low_mu: float | None) -> list[str]:
    """Write the hill-start section (one batch per road friction)."""
    from ..model.analysis import with_friction

    crawl = climbing_grade(p, 0.0).grade
    stand = standstill_grade(p).grade
    degrees = [0.0, 5.0, 10.0, 15.0]
    top = math.degrees(min(crawl, stand))
    degrees += [top - 1.0, top - 0.3, top + 0.3, math.degrees(stand) + 0.5]
    rows = [(p, [math.radians(d) for d in sorted(set(degrees)) if 0.0 <= d < 60.0])]
    if low_mu is not None and low_mu < p.friction_coefficient:
        slip = math.degrees(math.atan(low_mu))
        rows.append((with_friction(p, low_mu),
                     [math.radians(d) for d in (max(0.0, slip - 1.5), slip + 1.5)]))
    lines = [
        '## Hill start',
        '',
        'From rest up a grade, held by the brake with the frame where its moment balances the '
        'slope (level if it cannot); at t = 0 the brake is released and the engine couple '
        'ramps over 2 s from the couple that holds the vehicle to the middle of the start '
        'window (the window\'s top if there is none), then stays; 6 s simulated '
        '(`analysis.hill_starts`). The window (quasi-static): from the least couple that moves '
        'the vehicle, (R M g sin + s M g cos) / (eta ne), to the most before the frame passes '
        'level, min(engine at rest, M1 g rho1 / (eta ne)). The frame criteria are forward, '
        'from hanging.',
        '',
        '| mu_s | grade | stands (brake) | start window Ce (N m) | tyre grips (tan <= mu_s) | '
        'Ce ramped to (N m) | what happens | distance (m), speed (m/s) at 6 s | peak tilt '
        '(deg) | tyre |',
        '| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |',
    ]
    for q, grades in rows:
        for h in hill_starts(q, grades):
            window = (f'{h.low:.3f} to {h.high:.3f}' if h.low < h.high
                      else f'none ({h.low:.3f} > {h.high:.3f})')
            tyre = _tyre(h.tyre, h.departed)
            lines.append(
                f'| {q.friction_coefficient:g} | {_deg(h.grade)} | '
                f'{"yes" if h.stands else "no"} | {window} | {"yes" if h.grips else "no"} | '
                f'{h.engine_torque:.3f} | **{h.outcome}** | {h.distance:.2f}, {h.speed:.2f} | '
                f'{math.degrees(h.peak_tilt):.0f} | {tyre} |')
    lines += [
        '',
        f'The quasi-static start limit is the crawl\'s, {_deg(crawl)}. Near it the window '
        'narrows and a start that gathers speed tilts the frame further (an accelerating '
        'frame needs more tilt): the simulated start fails somewhat below it.',
        '',
    ]
    return lines


def _brake_limit_lines(p: MonowheelParams, mus: Sequence[float], v_top: float,
                       rounds: int) -> list[str]:
    """Write the braking limits with friction, by speed (one study per criterion)."""
    speeds = [v for v in (1.0, 2.0, 3.0, 5.0, 7.5) if v < v_top] + [v_top]
    lines = [
        '## Braking with friction',
        '',
        'The hardest brake step from a roll (frame hanging) that keeps the tyre rolling and '
        'the frame within the criterion, backward from hanging, by road friction mu_s (mu_k '
        f'at the vehicle\'s ratio {p.kinetic_friction_coefficient / p.friction_coefficient:.3f}'
        ') and speed (`analysis.brake_limits`: refined grids of the brake couple up to '
        f'{p.max_brake_torque:g} N m, resolution {p.max_brake_torque / 11 ** rounds:.2g} N m). '
        'Each cell: the largest couple below which every couple tried passed; the mean '
        'deceleration and the time to the stop of that run (to 10 ms); the fastest stop among '
        'all the passing couples tried where that is another couple (a frame that swings far '
        'gives the wheel back some of the brake\'s couple); in brackets what the next couple '
        'did (skid: the tyre slid; lift-off; frame past horizontal / over the top), or the '
        'brake\'s maximum if every couple passed.',
        '',
    ]
    for criterion in CRITERIA:
        study = brake_limits(p, mus, speeds, criterion=criterion, rounds=rounds)
        lines += [
            f'Frame within **{criterion}** (runs of {study.duration:.1f} s, dt = '
            f'{study.dt * 1e3:g} ms):',
            '',
            '| speed (m/s) | ' + ' | '.join(f'mu_s = {mu:g}' for mu in study.mus) + ' |',
            '| --- |' + ' --- |' * study.mus.size,
        ]
        for j, v in enumerate(study.speeds):
            cells = []
            for i in range(study.mus.size):
                cb = study.brake_torque[i, j]
                stop = study.stop_time[i, j]
                how = (f'{study.deceleration[i, j]:.2f} m/s^2, stops in {stop:.2f} s'
                       if math.isfinite(stop) else 'no stop within the run')
                fast, quick = study.fastest_torque[i, j], study.fastest_time[i, j]
                if math.isfinite(quick) and fast != cb:
                    how += (f'; fastest stop tried: {fast:.0f} N m, {v / quick:.2f} m/s^2 in '
                            f'{quick:.2f} s')
                cells.append(f'**{cb:.0f} N m**, {how} ({study.mechanism[i][j]})'
                             if math.isfinite(cb) else f'none ({study.mechanism[i][j]})')
            lines.append(f'| {v:.2f} | ' + ' | '.join(cells) + ' |')
        lines.append('')
    return lines


def _brake_map_lines(p: MonowheelParams, out: Path, side: int,
                     v_top: float) -> tuple[list[str], str]:
    """Map a hard brake over friction x speed: a table for the report, brake_map.png."""
    import matplotlib

    matplotlib.use('Agg')
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch
    import matplotlib.pyplot as plt

    mus = np.round(np.linspace(0.1, 1.0, side), 4)
    speeds = np.round(np.linspace(max(v_top, 1.0) / side, max(v_top, 1.0), side), 4)
    result: BrakeMap = brake_map(p, mus, speeds)
    labels = result.labels()
    lines = [
        '## A hard brake over road friction and speed',
        '',
        f'A brake step of {result.brake_torque:g} N m from a roll with the frame hanging, held '
        f'{result.duration:.1f} s (dt = {result.dt * 1e3:g} ms; `analysis.brake_map`, one '
        f'batch of {mus.size * speeds.size} vehicles; mu_k at the vehicle\'s ratio). **stop**: '
        'the tyre rolled throughout, the vehicle stopped, the frame stayed within horizontal; '
        '**roll**: the same without a stop within the run; **S**: the tyre slid (never lifted); '
        '**L**: it lifted off (and may have slid); **H**: the frame swung past horizontal; '
        '**O**: over the top (the rider loops).',
        '',
        '| mu_s \\ speed (m/s) | ' + ' | '.join(f'{v:.2f}' for v in speeds) + ' |',
        '| --- |' + ' --- |' * speeds.size,
    ]
    for i in reversed(range(mus.size)):
        lines.append(f'| {mus[i]:.2f} | ' + ' | '.join(labels[i]) + ' |')
    codes = result.code
    present = sorted(set(codes.ravel().tolist()))
    lines += ['', 'Cells by outcome: ' + '; '.join(
        f'{BRAKE_OUTCOMES[c]}: {int((codes == c).sum())}' for c in present) + '.', '',
        '![brake map](brake_map.png)', '']
    colours = ['#2ca02c', '#98df8a', '#ff7f0e', '#d62728', '#aec7e8', '#1f77b4', '#9467bd',
               '#333333']
    fig, ax = plt.subplots(figsize=(9, 5.5))
    cmap = ListedColormap(colours)
    norm = BoundaryNorm(np.arange(-0.5, len(colours) + 0.5), cmap.N)
    ax.pcolormesh(speeds, mus, codes, cmap=cmap, norm=norm, shading='nearest')
    ax.set_xlabel('speed when the brake is applied [m/s]')
    ax.set_ylabel('road friction mu_s')
    ax.set_title(f'Brake step of {result.brake_torque:g} N m from a roll, frame hanging '
                 f'({result.duration:.0f} s, batch simulation)')
    ax.legend(handles=[Patch(color=colours[c], label=BRAKE_OUTCOMES[c]) for c in present],
              loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    fig.savefig(out / 'brake_map.png', dpi=100)
    plt.close(fig)
    return lines, 'brake_map.png'


def write_report(p: MonowheelParams, out: Path, *, name: str,
                 sweep: tuple[str, str] = ('body_cog_distance', 'gear_ratio'),
                 rounds: int = 3, grid: int = 41,
                 simulate: Callable[..., BatchResult] = simulate_batch,
                 climb_speed: float = WALKING_PACE, mus: Sequence[float] | None = None,
                 brake_map_side: int = 10) -> Path:
    """Compute the analyses for vehicle ``p`` and write ``out/report.md`` with its figures.

    ``simulate`` runs the manoeuvre map's batch (e.g. over a Dask cluster). ``climb_speed``
    [m/s]: the gradeability's headline speed; ``mus``: the road friction coefficients of the
    braking limits (default: the vehicle's and :data:`ROAD_FRICTION`); ``brake_map_side``:
    cells per side of the hard brake's map over friction and speed.
    """
    out.mkdir(parents=True, exist_ok=True)
    v_top, v_top_paper = top_speed(p), top_speed(p, 'paper')
    unlimited = MonowheelParams(**{**p.to_dict(), 'max_engine_speed': 1e9})
    v_power = top_speed(unlimited)
    v_rev = p.max_engine_speed * p.wheel_radius / p.engine_ratio
    limit = overturn_limit(p)
    step_runs = {c: step_overturn_threshold(p, criterion=c, rounds=rounds) for c in CRITERIA}
    brake_runs = {c: brake_overturn_threshold(p, criterion=c, rounds=rounds,
                                              max_speed=max(v_top, 1.0)) for c in CRITERIA}
    ramp_runs = {c: ramp_overturn_threshold(p, criterion=c, rounds=rounds) for c in CRITERIA}
    steps = {c: t.value for c, t in step_runs.items()}
    brakes = {c: t.value for c, t in brake_runs.items()}
    ramps = {c: t.value for c, t in ramp_runs.items()}
    if mus is None:
        mus = [p.friction_coefficient, *(m for m in ROAD_FRICTION if m != p.friction_coefficient)]
    slow = ramp_response(p, SLOW_RAMP)
    node = saddle_node_ramp(p)
    held = [constant_speed_limit(p, v) for v in (0.0, 0.5 * v_top, v_top)]
    friction = friction_limits(p)
    figures = _figures(p, out, v_top, sweep)
    manoeuvre, manoeuvre_seconds = _manoeuvre_figure(p, out, sweep, grid, simulate)
    figures.append('manoeuvre_map.png')
    me = int(np.argmin(np.abs(manoeuvre.xs - getattr(p, sweep[0]))))
    my = int(np.argmin(np.abs(manoeuvre.ys - getattr(p, sweep[1]))))
    peaks = np.nan_to_num(np.maximum(manoeuvre.forward, manoeuvre.backward))
    ne, eta = p.engine_ratio, p.drivetrain_efficiency
    top_reason = ('the rev limiter, which holds the engine at max_engine_speed'
                  if v_top == v_rev else 'the engine\'s torque and power envelope')
    lines = [
        f'# Design study: {name}',
        '',
        'Generated by `analyze` (monowheel_sim); full model unless said otherwise. Every '
        'simulated limit runs within the vehicle\'s limits: the engine\'s envelope (torque, '
        'power, table, rev limiter, engine braking), the drivetrain\'s efficiency and the '
        'brake\'s maximum.',
        '',
        '## Cruise and top speed',
        '',
        f'- Paper eq. (24), minimum cruise couple at low speed: '
        f'**{paper_min_cruise_torque(p):.4f} N m** (ideal drivetrain).',
        f'- Top speed: **{v_top:.2f} m/s** ({v_top * 3.6:.1f} km/h), set by {top_reason} '
        f'({p.max_engine_speed:.1f} rad/s = {_rpm(p.max_engine_speed):.0f} rpm gives '
        f'{v_rev:.2f} m/s). Without the rev limiter the power would allow {v_power:.2f} m/s '
        f'(engine at {_rpm(v_power * ne / p.wheel_radius):.0f} rpm); paper variant '
        f'{v_top_paper:.2f} m/s.',
        f'- Drivetrain efficiency {eta:g}: the cruise couple is the wheel\'s need divided by '
        f'eta * ne = {eta * ne:.2f}. Drag acts at {p.effective_drag_height:.3g} m above the '
        'road; its height moves the tilt, not the couple.',
        '',
        '| speed (m/s) | Ce full (N m) | frame tilt (deg) | engine power (W) | engine speed (rpm) '
        '| Ce paper (N m) |',
        '| --- | --- | --- | --- | --- | --- |',
    ]
    for v in [*np.arange(0.0, v_top, 5.0), v_top]:
        c, cp = cruise(p, float(v)), cruise(p, float(v), 'paper')
        lines.append(f'| {v:.2f} | {c.engine_torque:.4f} | {math.degrees(c.theta1):.2f} | '
                     f'{c.engine_power:.0f} | {_rpm(c.engine_speed):.0f} | '
                     f'{cp.engine_torque:.4f} |')
    lines += [
        '',
        '![cruise](cruise.png)',
        '',
        '## Engine envelope',
        '',
        f'Drive: at most {p.max_engine_torque:g} N m and {p.max_engine_power:g} W'
        + (', and the torque-speed table' if p.envelope.curve else '')
        + f', none beyond {p.max_engine_speed:.1f} rad/s ({_rpm(p.max_engine_speed):.0f} '
        f'rpm). Engine braking: at most {p.max_engine_braking_torque:g} N m and '
        f'{p.max_engine_braking_power:g} W. At the rev limiter the engine speed is held while '
        'the couple that holds it lies between zero and the request (the limiter takes drive '
        'away, it never brakes).',
        '',
        '![envelope](envelope.png)',
        '',
        '## Overturn limits',
        '',
        'The frame\'s angle is measured from hanging. **Past horizontal**: beyond 90 deg, the '
        'CoG above the axle (the frame may still swing back; a conservative limit). **Over the '
        'top**: beyond 180 deg, the frame goes round and the rider loops.',
        '',
        '| limit | past horizontal | over the top | mechanism |',
        '| --- | --- | --- | --- |',
        f'| engine couple step from rest | **{_fmt(steps["past horizontal"], "N m")}** | '
        f'**{_fmt(steps["over the top"], "N m")}** | the frame overshoots its quasi-static '
        'tilt (by simulation) |',
        f'| full brake ({p.max_brake_torque:g} N m) from speed | '
        f'**{_fmt(brakes["past horizontal"], "m/s", 2)}** | '
        f'**{_fmt(brakes["over the top"], "m/s", 2)}** | the brake locks frame and wheel: the '
        'wheel carries the frame round (by simulation) |',
        f'| engine couple ramp from rest, slowest rate | '
        f'**{_fmt(ramps["past horizontal"], "N m/s", 2)}** | '
        f'**{_fmt(ramps["over the top"], "N m/s", 2)}** | slower ramps let the speed build '
        'up, where power and rev limits take the couple away (by simulation) |',
        '',
        f'The tyre (mu_s = {p.friction_coefficient:g}, mu_k = '
        f'{p.kinetic_friction_coefficient:g}) in the runs that bracket each limit (the run at '
        'the limit and the one a resolution step below it; past the instant it left rolling a '
        'run is that of a sliding or flying vehicle, not a rolling one):',
        '',
    ]
    for label, runs, unit, digits in (('engine couple step', step_runs, 'N m', 3),
                                      ('full brake', brake_runs, 'm/s', 2),
                                      ('engine couple ramp', ramp_runs, 'N m/s', 2)):
        lines += [f'- {label}, {c}: {_runs(runs[c], unit, digits)}.' for c in CRITERIA]
    lines += [
        '',
        f'- **Held at constant speed**: the largest engine couple the frame can react while the '
        f'speed stays constant (CoG level with the axle, M1 g rho1 plus the bearing\'s share, '
        f'through the drivetrain): **{held[0].engine_torque:.3f} N m** at rest, '
        f'{held[1].engine_torque:.3f} N m at {held[1].speed:.2f} m/s, '
        f'{held[2].engine_torque:.3f} N m at {held[2].speed:.2f} m/s. Beyond it no tilt '
        'balances the frame; holding the speed constant above the cruise couple takes an '
        'external resistance (a slope, a load).',
        f'- **Saddle-node limit** (closed form, lossless vehicle accelerating freely): '
        f'{limit.wheel_couple:.1f} N m at the wheel = {limit.engine_torque:.3f} N m of engine '
        f'couple, where the frame\'s equilibrium branch folds at {math.degrees(limit.tilt):.1f} '
        f'deg of tilt. The vehicle accelerates all the while: a ramp of {node.rate:g} N m/s '
        f'without limits reaches that tilt after {node.time:.0f} s, at {node.speed:.0f} m/s '
        f'and {node.engine_power / 1e3:.0f} kW of engine power (the envelope: '
        f'{p.max_engine_power / 1e3:g} kW, {v_top:.1f} m/s). Not a limit a rider meets. (The '
        f'textbook form without drivetrain inertia gives {limit.textbook_couple:.1f} N m, '
        f'{(limit.wheel_couple / limit.textbook_couple - 1) * 100:+.1f} %.)',
        f'- **What the envelope allows**: a ramp of {SLOW_RAMP:g} N m/s from rest tilts the '
        f'frame at most {math.degrees(slow.peak_tilt):.1f} deg (at {slow.speed_at_peak:.2f} '
        f'm/s, Ce {slow.couple_at_peak:.2f} N m); the largest couple that acts on the way is '
        f'{slow.peak_couple:.2f} N m.',
        '',
        '![saddle-node map](overturn_map.png)',
        '',
        '## A launch and a stop over the design space',
        '',
        f'Every vehicle of a {grid} x {grid} grid of {sweep[0]} x {sweep[1]} (0.5 to 1.5 times '
        f'this vehicle\'s values) starts from rest, drives with Ce = '
        f'{manoeuvre.engine_torque:g} N m for {manoeuvre.launch:g} s, then brakes with Cb = '
        f'{manoeuvre.brake_torque:g} N m until {manoeuvre.duration:g} s (dt = '
        f'{manoeuvre.dt * 1e3:g} ms; {grid * grid} vehicles simulated together in '
        f'{manoeuvre_seconds:.1f} s of wall time, which on the first run on a machine includes '
        'compiling the batch kernel).',
        '',
        f'- This vehicle: peak forward tilt **{math.degrees(manoeuvre.forward[my, me]):.1f} '
        f'deg**, peak backward swing **{math.degrees(manoeuvre.backward[my, me]):.1f} deg**; '
        f'its tyre {_tyre(_kind(manoeuvre, my, me), manoeuvre.departed[my, me])}.',
        f'- Of {int(np.isfinite(manoeuvre.forward).sum())} designs of the grid, '
        f'{int((peaks > math.pi / 2).sum())} swing the frame past horizontal and '
        f'{int((peaks > math.pi).sum())} take it over the top in this manoeuvre; '
        f'{int(manoeuvre.slid.sum())} slid and {int(manoeuvre.lifted.sum())} lifted off '
        '(their tyre left rolling: their peaks are those of a sliding or flying vehicle'
        + (f', the first at t = {np.nanmin(manoeuvre.departed):.3f} s'
           if np.isfinite(manoeuvre.departed).any() else '') + ').',
        '',
        '![manoeuvre map](manoeuvre_map.png)',
        '',
        '## Friction and lift-off',
        '',
        f'- The tyre slides (|Fx| > mu Fy, mu = {p.friction_coefficient:g}) beyond a '
        f'quasi-static couple of **{friction.wheel_couple:.0f} N m** at the wheel '
        f'({friction.engine_torque:.2f} N m of engine couple); '
        + ('the frame reaches its saddle-node limit first.'
           if friction.wheel_couple > limit.wheel_couple
           else 'the tyre slides before the frame reaches its saddle-node limit.'),
        f'- The wheel lifts off (Fy <= 0) when the frame, looping with its CoG at the top, '
        f'turns faster than **{friction.lift_off_rate:.2f} rad/s**.',
        '',
    ]
    if p.road_grade != 0.0:
        lines += [f'On this vehicle file\'s road_grade ({_deg(p.road_grade)}): the cruise, top '
                  'speed and simulated limits; the saddle-node and quasi-static friction '
                  'limits are those of a flat road.', '']
    lines += _gradeability(p, climb_speed, v_top)
    lines += _hill_lines(p, min(mus) if mus else None)
    lines += _brake_limit_lines(p, mus, v_top, rounds)
    map_lines, map_figure = _brake_map_lines(p, out, brake_map_side, v_top)
    lines += map_lines
    figures.append(map_figure)
    lines += ['Figures: ' + ', '.join(figures), '']
    path = out / 'report.md'
    path.write_text('\n'.join(lines), encoding='utf-8')
    return path


def _kind(result: ManoeuvreMap, i: int, j: int) -> str:
    """Return 'rolled', 'slid' or 'lifted off' for cell (i, j) of a manoeuvre map."""
    if result.lifted[i, j]:
        return 'lifted off'
    return 'slid' if result.slid[i, j] else 'rolled'


def _check_writable(folder: Path) -> None:
    """Raise ValueError (one line) unless ``folder`` can be created and written into."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / '.analyze-write-test'
        probe.write_bytes(b'')
        probe.unlink()
    except OSError as exc:
        msg = f'--out {folder}: cannot write there: {exc.strerror or exc}'
        raise ValueError(msg) from None


@contextlib.contextmanager
def _dask(args: argparse.Namespace) -> Iterator[Any]:
    """Yield the Dask client that ``--workers`` or ``--scheduler`` asks for (None: none)."""
    if args.workers is None and args.scheduler is None:
        yield None
        return
    if args.workers is not None:
        client = distributed.local_client(args.workers)
    else:
        from dask.distributed import Client

        client = Client(args.scheduler, timeout=30)
    try:
        yield client
    finally:
        cluster = client.cluster if args.workers is not None else None
        client.close()
        if cluster is not None:
            cluster.close()


def _monte_carlo(args: argparse.Namespace) -> int:
    """Run ``analyze --monte-carlo``: print the estimate and write monte_carlo.md."""
    try:
        p = load_vehicle(args.params, args.node_name) if args.params else MonowheelParams()
        spread = distributed.parse_distributions(args.monte_carlo)
        if args.samples < 1:
            raise ValueError(f'--samples: must be >= 1, got {args.samples}')
        if not (math.isfinite(args.speed) and args.speed >= 0.0):
            raise ValueError(f'--speed: must be finite and >= 0 m/s, got {args.speed!r}')
        if args.brake_torque is not None and not (math.isfinite(args.brake_torque)
                                                  and args.brake_torque >= 0.0):
            raise ValueError(f'--brake-torque: must be finite and >= 0 N m, got '
                             f'{args.brake_torque!r}')
        _check_writable(args.out)
    except (ParameterError, ValueError) as exc:
        print(f'analyze: error: {exc}', file=sys.stderr)
        return 2
    start = time.perf_counter()
    with _dask(args) as client:
        r = distributed.brake_loop_probability(
            p, spread, samples=args.samples, seed=args.seed, speed=args.speed,
            brake_torque=args.brake_torque, criterion=args.criterion, client=client)
    seconds = time.perf_counter() - start
    brake = ('each vehicle\'s max_brake_torque' if args.brake_torque is None
             else f'{args.brake_torque:g} N m')
    lines = [
        f'# Monte Carlo: a brake from {args.speed:g} m/s, frame {args.criterion}', '',
        f'Vehicle: {args.params or "default vehicle"}, with {args.monte_carlo} '
        f'({args.samples} draws, seed {args.seed}); brake: {brake}, held 4 s, from a roll '
        'with the frame hanging; within each vehicle\'s actuator limits.', '',
        f'- frame {args.criterion}: **{r.hits} of {r.n}** vehicles, probability '
        f'{r.probability:.4f}, 95 % Wilson interval [{r.low:.4f}, {r.high:.4f}]',
        f'- tyres that slid or lifted off during the brake (a skid, outside the rolling model): '
        f'{r.left_rolling} of {r.n}, {r.hits_left_rolling} of them among the hits',
        f'- draws the model refuses (an invalid parameter combination), left out: {r.invalid}',
        f'- computed in {seconds:.1f} s'
        + ('' if args.workers is None and args.scheduler is None else
           f' on Dask ({args.scheduler or f"{args.workers} local workers"})'), '',
        'Criteria: past horizontal = the frame beyond pi/2 from hanging (its CoG above the '
        'axle); over the top = beyond pi (the frame goes round: the rider loops).', '']
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / 'monte_carlo.md').write_text('\n'.join(lines), encoding='utf-8')
    except OSError as exc:
        print(f'analyze: error: writing {args.out / "monte_carlo.md"} failed: '
              f'{exc.strerror or exc}', file=sys.stderr)
        return 1
    print(lines[4])
    print(f'wrote {args.out / "monte_carlo.md"}')
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (2 for bad arguments or parameters)."""
    parser = argparse.ArgumentParser(prog='analyze', description=__doc__.split('\n\n')[0])
    parser.add_argument('--params', type=Path, default=None,
                        help='ROS 2 parameter file of the vehicle (default: built-in vehicle)')
    parser.add_argument('--node-name', default='/sim_node',
                        help='read the parameter file as this node would (default: '
                             '%(default)s)')
    parser.add_argument('--out', type=Path, default=Path('report'),
                        help='folder for report.md and the figures (default: %(default)s)')
    parser.add_argument('--sweep', nargs=2, default=('body_cog_distance', 'gear_ratio'),
                        metavar=('X', 'Y'), help='two vehicle parameters for the map '
                        '(default: %(default)s)')
    parser.add_argument('--rounds', type=int, default=3, choices=range(1, 6),
                        help='refinements of the simulated limits: each divides the bracket '
                        'by 11 (default: %(default)s)')
    parser.add_argument('--grid', type=int, default=41, metavar='N',
                        help='N x N vehicles for the simulated manoeuvre map, 2 to 400 '
                        '(default: %(default)s)')
    parser.add_argument('--climb-speed', type=float, default=WALKING_PACE, metavar='V',
                        help='speed of the gradeability\'s headline climb [m/s] (default: '
                        '%(default)s, walking pace)')
    parser.add_argument('--mu', type=float, nargs='+', default=None, metavar='MU',
                        help='road friction coefficients (static) of the braking limits; '
                        'kinetic at the vehicle\'s ratio (default: the vehicle\'s and '
                        + ', '.join(f'{m:g}' for m in ROAD_FRICTION) + ')')
    parser.add_argument('--brake-map', type=int, default=10, metavar='N',
                        help='N x N cells of the hard brake\'s map over friction and speed, 2 '
                        'to 60 (default: %(default)s)')
    parser.add_argument('--workers', type=int, default=None, metavar='N',
                        help='run the batch on a Dask LocalCluster of N worker processes on '
                        'this machine (127.0.0.1)')
    parser.add_argument('--scheduler', default=None, metavar='ADDRESS',
                        help='run the batch on the Dask cluster of this scheduler '
                        '(tcp://host:8786)')
    parser.add_argument('--monte-carlo', default=None, metavar='SPEC',
                        help='instead of the report: the probability that a brake from --speed '
                        'swings the frame beyond --criterion, for vehicles drawn from SPEC, '
                        '"NAME=KIND:A:B, ..." (KIND normal: A mean, B standard deviation; '
                        'uniform: A low, B high)')
    parser.add_argument('--samples', type=int, default=1000, help='Monte Carlo draws '
                        '(default: %(default)s)')
    parser.add_argument('--seed', type=int, default=0, help='Monte Carlo seed (default: '
                        '%(default)s)')
    parser.add_argument('--speed', type=float, default=3.0, help='Monte Carlo: speed at which '
                        'the brake is applied [m/s] (default: %(default)s)')
    parser.add_argument('--brake-torque', type=float, default=None, help='Monte Carlo: brake '
                        'couple [N m] (default: each vehicle\'s max_brake_torque)')
    parser.add_argument('--criterion', choices=CRITERIA, default='over the top',
                        help='Monte Carlo: what counts (default: %(default)s)')
    args = parser.parse_args(argv)
    if args.workers is not None and args.scheduler is not None:
        parser.error('--workers and --scheduler: give one or the other')
    if args.workers is not None and not 1 <= args.workers <= 256:
        parser.error(f'--workers: must be between 1 and 256, got {args.workers}')
    if args.monte_carlo is not None:
        return _monte_carlo(args)
    if not 2 <= args.grid <= 400:
        parser.error(f'--grid: must be between 2 and 400, got {args.grid}')
    if not 2 <= args.brake_map <= 60:
        parser.error(f'--brake-map: must be between 2 and 60, got {args.brake_map}')
    try:
        p = load_vehicle(args.params, args.node_name) if args.params else MonowheelParams()
        v_rev = p.max_engine_speed * p.wheel_radius / p.engine_ratio
        if not (math.isfinite(args.climb_speed) and 0.0 <= args.climb_speed <= v_rev):
            raise ValueError(f'--climb-speed: must be between 0 and the rev limiter\'s speed '
                             f'{v_rev:.6g} m/s, got {args.climb_speed!r}')
        for mu in args.mu or ():
            if not (math.isfinite(mu) and 0.0 < mu <= 5.0):
                raise ValueError(f'--mu: each must be in (0, 5] (friction_coefficient\'s '
                                 f'range), got {mu!r}')
        for name in args.sweep:
            if name not in p.to_dict():
                raise ParameterError(f'{name}: unknown vehicle parameter for --sweep')
        if args.sweep[0] == args.sweep[1]:
            raise ParameterError(f'--sweep {args.sweep[0]} {args.sweep[1]}: the map needs two '
                                 'different parameters')
        _check_writable(args.out)
    except (ParameterError, ValueError) as exc:
        print(f'analyze: error: {exc}', file=sys.stderr)
        return 2
    try:
        with _dask(args) as client:
            simulate: Callable[..., BatchResult] = (
                simulate_batch if client is None
                else partial(distributed.simulate_distributed, client=client))
            path = write_report(p, args.out, name=str(args.params or 'default vehicle'),
                                sweep=tuple(args.sweep), rounds=args.rounds, grid=args.grid,
                                simulate=simulate, climb_speed=args.climb_speed,
                                mus=args.mu, brake_map_side=args.brake_map)
    except OSError as exc:
        print(f'analyze: error: writing the report into {args.out} failed: '
              f'{exc.strerror or exc}', file=sys.stderr)
        return 1
    print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
