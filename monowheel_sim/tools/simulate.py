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
r"""Offline simulation: a vehicle file and a couple profile in, a CSV trajectory out (no ROS).

Example::

    simulate --params config/monowheel.yaml --duration 35 --out run.csv \\
        --segments "0:2:0, 10:0.7:0, 18:0:0, 20:0:120"

The profile is piecewise constant: each segment ``START:CE:CB`` sets, from time START [s] on,
the requested engine couple CE [N m] and brake couple CB [N m]; the vehicle's limits always
apply (the engine's envelope and rev limiter, the brake's maximum). The CSV's
``engine_torque`` and ``brake_torque`` are the couples that act at each sample, after the
limits; ``engine_speed`` [rad/s] is the engine's speed relative to the frame,
ne * (theta2_dot - theta1_dot), positive when the wheel turns forward relative to the frame.

The tyre (``full`` variant) rolls, slides or flies (docs/model.md, "The tyre's contact"): ``x``
[m] is the wheel centre's position along the road, R * theta2 + slip, and ``speed`` [m/s] its
rate dx/dt = R * theta2_dot + slip_speed; ``slip_speed`` [m/s] is the velocity of the tyre's
lowest point along the road (0 while rolling, positive in a braking skid), ``clearance`` [m] the
height of that point above the road (0 in contact) and ``contact`` the mode that starts at the
sample (rolling, sliding or flight). ``fx`` and ``fy`` [N] are the road's forces that act (0 in
flight; sliding, fx = -mu_k * fy * sign(slip_speed)); ``slip_margin`` [1] is |Fx| / (mu_s Fy),
the share of static friction the rolling tyre needs, ``nan`` where the tyre does not roll.
The summary says whether and when the tyre left rolling. ``--initial`` starts the tyre rolling
on the road (x0 = R * theta2_0, dx/dt = R * theta2_dot_0, clearance 0); the contact mode is
decided at t = 0 and after every change of the couples, within the step. With ``--variant
paper`` or ``printed``, or ``--ideal-rolling``, the tyre rolls whatever the forces (the classical
model): there the slip margin may pass 1 and fy fall below 0, and the summary says from when the
results are outside the model's validity.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable, Sequence
import csv
from dataclasses import dataclass
import math
from pathlib import Path
import sys
from typing import TextIO

from ..config import load_vehicle
from ..model import VARIANTS, InputError, MonowheelModel, MonowheelParams, ParameterError
from ..model.dynamics import State
from ..model.integrator import MAX_STEP, MIN_STEP, Sample, trajectory
from ..model.measures import slip_margin
from .schedule import parse_schedule, value_at

__all__ = ['BASE_COLUMNS', 'COLUMNS', 'CONTACT_COLUMNS', 'Segment', 'Summary', 'main',
           'parse_segments', 'summary_lines', 'write_csv']

#: Pull away with a moderate couple, cruise, coast, brake to a stop. (Full engine torque,
#: 10 N m, is 665 N m at the wheel through the default drivetrain, above the frame's 383 N m
#: pendulum moment: the rider would loop. Keeping the frame upright under any command is the
#: controller's job.)
DEFAULT_SEGMENTS = '0:2:0, 10:0.7:0, 18:0:0, 20:0:120'

Segment = tuple[float, float, float]

#: The columns of the CSV before the tyre's contact model, in their order (what ``plot`` needs).
BASE_COLUMNS = ('time', 'theta1', 'theta2', 'theta1_dot', 'theta2_dot', 'x', 'speed',
                'engine_torque', 'brake_torque', 'engine_speed', 'fx', 'fy', 'rolling_couple',
                'slip_margin', 'energy', 'work')
#: The tyre's contact: slip speed [m/s], clearance [m] and the mode (rolling|sliding|flight).
#: Appended, so that every earlier column keeps its position.
CONTACT_COLUMNS = ('slip_speed', 'clearance', 'contact')
COLUMNS = BASE_COLUMNS + CONTACT_COLUMNS


@dataclass
class Summary:
    """What :func:`write_csv` saw over every step of a run (not only the rows it wrote).

    SI units. ``distance`` is x at the end minus x at the start [m]; ``top_speed`` and
    ``final_speed`` are dx/dt [m/s] (the wheel centre's, also while sliding);
    ``peak_frame_angle`` the largest |theta1| [rad]; ``engine_work`` [J] by the trapezoid rule.
    ``peak_slip_margin`` [1] is the largest |Fx| / (mu_s Fy) at the samples where the tyre
    rolls (the ideal-rolling models: at every sample, possibly above 1 or infinite).

    The tyre's contact model (``ideal_rolling`` false): ``left_rolling`` [s] is the first
    sample time at which the tyre was not rolling (its mode there is sliding or flight, or it
    slid within the step that ends there), ``first_sliding`` and ``first_flight`` [s] the first
    samples in those modes, NaN if never; ``peak_slip_speed`` [m/s] the largest |slip_speed|,
    ``peak_clearance`` [m] the largest clearance, ``slid`` [m] the slip x - R * theta2 at the
    end minus at the start, ``final_contact`` the mode at the end. Events lie inside the step
    before the sample that shows them (or at it): these times are to within one step.

    Ideal rolling (the paper variants, ``--ideal-rolling``): ``would_slide`` [s] is the first
    sample with |Fx| > mu_s Fy > 0, ``would_lift`` [s] the first with Fy <= 0 (NaN if never); from
    the earlier of them on, the results are outside the model's validity.
    """

    ideal_rolling: bool
    friction_coefficient: float
    top_speed: float = 0.0
    final_speed: float = 0.0
    distance: float = 0.0
    peak_frame_angle: float = 0.0
    peak_slip_margin: float = 0.0
    engine_work: float = 0.0
    left_rolling: float = math.nan
    first_sliding: float = math.nan
    first_flight: float = math.nan
    peak_slip_speed: float = 0.0
    peak_clearance: float = 0.0
    slid: float = 0.0
    final_contact: str = 'rolling'
    would_slide: float = math.nan
    would_lift: float = math.nan

    @property
    def valid_until(self) -> float:
        """Ideal rolling: the first time [s] the rolling assumption fails (NaN: never)."""
        times = [t for t in (self.would_slide, self.would_lift) if not math.isnan(t)]
        return min(times) if times else math.nan


def parse_segments(text: str) -> list[Segment]:
    """Parse ``"START:CE:CB, ..."`` into sorted (start, Ce, Cb) tuples; ValueError if bad."""
    # Each tuple has one float per field named (mypy cannot tie the length to the names).
    return parse_schedule(text, ('START', 'CE', 'CB'), 'segment',  # type: ignore[return-value]
                          nonnegative=('CB',))


def _profile(segments: Sequence[Segment], index: int):
    return lambda t: value_at(segments, t, index)


def _first(value: float, t: float) -> float:
    """``value`` if already set (not NaN), else ``t``."""
    return t if math.isnan(value) else value


def _track_contact(summary: Summary, t: float, x: State, contact: str, slid_in_step: bool,
                   fx: float, fy: float) -> None:
    """Fold one sample's contact into ``summary`` (the departures and the peaks)."""
    if summary.ideal_rolling:
        if fy <= 0.0:
            summary.would_lift = _first(summary.would_lift, t)
        elif abs(fx) > summary.friction_coefficient * fy:
            summary.would_slide = _first(summary.would_slide, t)
        return
    if contact != 'rolling' or slid_in_step:
        summary.left_rolling = _first(summary.left_rolling, t)
    if contact == 'sliding':
        summary.first_sliding = _first(summary.first_sliding, t)
    elif contact == 'flight':
        summary.first_flight = _first(summary.first_flight, t)
    summary.peak_slip_speed = max(summary.peak_slip_speed, abs(x[5]))
    summary.peak_clearance = max(summary.peak_clearance, x[6])
    summary.final_contact = contact


def write_csv(out: TextIO, model: MonowheelModel, samples: Iterable[Sample],
              every: int = 1) -> Summary:
    """Write a trajectory (every ``every``-th sample and the last) as CSV; return a summary.

    ``samples`` are consumed as they come (:func:`monowheel_sim.model.integrator.trajectory`),
    so a run of any length needs constant memory; the rows are flushed as they are written.
    The summary covers every sample, written or not.
    """
    p = model.params
    R, mu = p.wheel_radius, p.friction_coefficient
    writer = csv.writer(out, lineterminator='\n')
    writer.writerow(COLUMNS)
    summary = Summary(model.ideal_rolling, mu)
    work = 0.0
    previous_power: float | None = None
    previous_t = 0.0
    pending: list[str] | None = None
    x_start: float | None = None
    slip_start = slip_before = 0.0
    final: State = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for s in samples:
        final = x = s.state
        e = model.evaluate(x, s.engine_torque, s.brake_torque)
        # Engine work by the trapezoid rule over the held couples (what the engine delivered).
        if previous_power is not None:
            work += 0.5 * (s.t - previous_t) * (previous_power + e.engine_power)
        previous_power, previous_t = e.engine_power, s.t
        position = R * x[1] + x[4]  # the wheel centre along the road
        speed = R * x[3] + x[5]  # its rate, dx/dt
        if x_start is None:
            x_start, slip_start, slip_before = position, x[4], x[4]
        rolling = e.contact == 'rolling'
        # The rolling tyre's share of static friction; undefined where it slides or flies.
        margin = slip_margin(mu, e.fx, e.fy) if rolling or summary.ideal_rolling else math.nan
        _track_contact(summary, s.t, x, e.contact, x[4] != slip_before, e.fx, e.fy)
        slip_before = x[4]
        summary.peak_frame_angle = max(summary.peak_frame_angle, abs(x[0]))
        if not math.isnan(margin):
            summary.peak_slip_margin = max(summary.peak_slip_margin, margin)
        summary.top_speed = max(summary.top_speed, speed)
        row = [f'{s.t:.6f}', *(repr(v) for v in x[:4]), repr(position), repr(speed),
               repr(e.engine_torque), repr(e.brake_torque), repr(e.engine_speed), repr(e.fx),
               repr(e.fy), repr(e.rolling_couple), repr(margin), repr(model.energy(x)),
               repr(work), repr(x[5]), repr(x[6]), e.contact]
        if s.k % every == 0:
            writer.writerow(row)
            pending = None
        else:
            pending = row
    if pending is not None:  # the final sample, if the stride skipped it
        writer.writerow(pending)
    summary.distance = R * final[1] + final[4] - (x_start or 0.0)
    summary.final_speed = R * final[3] + final[5]
    summary.slid = final[4] - slip_start
    summary.engine_work = work
    return summary


def _time(t: float) -> str:
    return 'never' if math.isnan(t) else f't = {t:.4f} s'


def _at(key: str, t: float) -> str:
    """Return a summary line for a time [s]: aligned like the numbers, or ``never``."""
    return f'  {key:<17} {"never":>12}' if math.isnan(t) else f'  {key:<17} {t:12.4f} s'


def summary_lines(summary: Summary, variant: str) -> list[str]:
    """Return the lines of the summary that ``simulate`` prints after the run."""
    lines = []
    for key, unit in (('top_speed', 'm/s'), ('final_speed', 'm/s'), ('distance', 'm'),
                      ('peak_frame_angle', 'rad'), ('engine_work', 'J')):
        lines.append(f'  {key:<17} {getattr(summary, key):12.4f} {unit}')
    margin = f'  {"peak_slip_margin":<17} {summary.peak_slip_margin:12.4f} 1'
    if summary.ideal_rolling:
        model = ('--ideal-rolling' if variant == 'full' else f'the {variant} variant')
        lines.append(f'{margin}    |Fx| / (mu_s Fy) of the held-rolling tyre')
        lines.append(f'  {"contact":<17} ideal rolling ({model}): the tyre rolls whatever the '
                     'forces')
        end = summary.valid_until
        if math.isnan(end):
            lines.append(f'  {"valid":<17} throughout: |Fx| <= mu_s Fy and Fy > 0 at every '
                         'step')
        else:
            lines.append(f'  {"valid_until":<17} {end:12.4f} s    a real tyre (mu_s '
                         f'{summary.friction_coefficient:g}) would slide from '
                         f'{_time(summary.would_slide)} (|Fx| > mu_s Fy) and lift off from '
                         f'{_time(summary.would_lift)} (Fy <= 0): the results past t = '
                         f'{end:.4f} s are outside the model\'s validity')
        return lines
    if math.isnan(summary.left_rolling):
        lines.append(f'{margin}    |Fx| / (mu_s Fy); the tyre slides at 1')
        lines.append(f'  {"contact":<17} the tyre rolled throughout')
        return lines
    lines.append(f'{margin}    while rolling only (|Fx| / (mu_s Fy); the tyre slides at 1)')
    lines.append(f'  {"contact":<17} the tyre left rolling (the times below to within one '
                 f'step); at the end: {summary.final_contact}')
    lines.append(_at('left_rolling', summary.left_rolling))
    lines.append(_at('first_sliding', summary.first_sliding))
    lines.append(_at('first_flight', summary.first_flight))
    lines.append(f'  {"peak_slip_speed":<17} {summary.peak_slip_speed:12.4f} m/s')
    lines.append(f'  {"peak_clearance":<17} {summary.peak_clearance:12.4f} m')
    lines.append(f'  {"slid":<17} {summary.slid:12.4f} m    x - R theta2 at the end, less '
                 'at the start')
    return lines


def build_parser() -> argparse.ArgumentParser:
    """Build the command-line interface."""
    parser = argparse.ArgumentParser(
        prog='simulate', description=__doc__.split('\n\n')[0],
        epilog=__doc__.split('\n\n', 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--params', type=Path, default=None,
                        help='ROS 2 parameter file of the vehicle (default: built-in vehicle)')
    parser.add_argument('--node-name', default='/sim_node',
                        help='read the parameter file as this node would (a name in the root '
                             'namespace or a fully qualified name such as /mw1/sim_node; '
                             'default: %(default)s)')
    parser.add_argument('--variant', choices=VARIANTS, default='full',
                        help='model variant (default: %(default)s)')
    parser.add_argument('--ideal-rolling', action='store_true',
                        help='full variant: keep the tyre rolling whatever the forces (the '
                             'classical model, as the paper variants always do; default: the '
                             'tyre rolls, slides or lifts off)')
    parser.add_argument('--duration', type=float, default=35.0,
                        help='simulated time in s (default: %(default)s)')
    parser.add_argument('--dt', type=float, default=1e-3,
                        help=f'fixed RK4 step in s, in [{MIN_STEP:g}, {MAX_STEP:g}] (at '
                             f'{MAX_STEP:g} s the default run stays within 5e-7 rad of a '
                             'converged one; see docs/tools.md) (default: %(default)s)')
    parser.add_argument('--segments', default=DEFAULT_SEGMENTS,
                        help='requested couple profile START:CE:CB,... in s, N m, N m '
                             '(default: "%(default)s")')
    parser.add_argument('--initial', type=float, nargs=4, default=(0.0, 0.0, 0.0, 0.0),
                        metavar=('THETA1', 'THETA2', 'THETA1_DOT', 'THETA2_DOT'),
                        help='initial state in rad and rad/s, the tyre rolling on the road: '
                             'x0 = R*THETA2, dx/dt = R*THETA2_DOT, clearance 0 (default: at '
                             'rest)')
    parser.add_argument('--every', type=int, default=10,
                        help='write every N-th step (default: %(default)s)')
    parser.add_argument('--out', type=Path, default=None,
                        help='CSV file to write (default: standard output)')
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status.

    2 for bad arguments, parameters or an output that cannot be opened; 1 for a write that fails
    midway, such as a full disk (the rows written until then stay in the file).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        segments = parse_segments(args.segments)
        if args.every < 1:
            raise ValueError('--every: must be >= 1')
        if not (math.isfinite(args.dt) and MIN_STEP <= args.dt <= MAX_STEP):
            msg = (f'--dt: must be in [{MIN_STEP:g}, {MAX_STEP:g}] s, got {args.dt!r} (the '
                   f'RK4 step: beyond {MAX_STEP:g} s its error grows past 1e-6 rad)')
            raise ValueError(msg)
        if not (math.isfinite(args.duration) and args.duration >= 0.0):
            raise ValueError(f'--duration: must be a finite number >= 0 s, got '
                             f'{args.duration!r}')
        params = load_vehicle(args.params, args.node_name) if args.params else MonowheelParams()
        model = MonowheelModel(params, args.variant, ideal_rolling=args.ideal_rolling)
        samples = trajectory(model, args.duration, dt=args.dt,
                             engine_torque=_profile(segments, 1),
                             brake_torque=_profile(segments, 2), initial_state=args.initial)
        first = next(samples)  # checks the initial state before anything is written
    except (ParameterError, InputError, ValueError) as exc:
        print(f'simulate: error: {exc}', file=sys.stderr)
        return 2
    rows = _chain(first, samples)
    if args.out is None:
        summary = write_csv(sys.stdout, model, rows, args.every)
    else:
        try:
            args.out.parent.mkdir(parents=True, exist_ok=True)
            out = args.out.open('w', encoding='utf-8')
        except OSError as exc:
            print(f'simulate: error: cannot write {args.out}: {exc.strerror or exc}',
                  file=sys.stderr)
            return 2
        try:
            with out:
                summary = write_csv(out, model, rows, args.every)
        except OSError as exc:
            print(f'simulate: error: writing {args.out} failed: {exc.strerror or exc} (the '
                  'rows written before it are in the file)', file=sys.stderr)
            return 1
    report = sys.stderr if args.out is None else sys.stdout
    steps = max(0, math.ceil(args.duration / args.dt - 1e-9))
    print(f'simulated {args.duration:g} s of the {args.variant} model '
          f'({steps} steps of {args.dt:g} s)', file=report)
    for line in summary_lines(summary, args.variant):
        print(line, file=report)
    if args.out is not None:
        print(f'wrote {args.out}', file=report)
    return 0


def _chain(first: Sample, rest: Iterable[Sample]) -> Iterable[Sample]:
    yield first
    yield from rest


if __name__ == '__main__':
    sys.exit(main())
