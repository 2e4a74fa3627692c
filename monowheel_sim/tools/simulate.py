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
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable, Sequence
import csv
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

__all__ = ['COLUMNS', 'Segment', 'main', 'parse_segments', 'write_csv']

#: Pull away with a moderate couple, cruise, coast, brake to a stop. (Full engine torque,
#: 10 N m, is 665 N m at the wheel through the default drivetrain, above the frame's 383 N m
#: pendulum moment: the rider would loop. Keeping the frame upright under any command is the
#: controller's job.)
DEFAULT_SEGMENTS = '0:2:0, 10:0.7:0, 18:0:0, 20:0:120'

Segment = tuple[float, float, float]

COLUMNS = ('time', 'theta1', 'theta2', 'theta1_dot', 'theta2_dot', 'x', 'speed',
           'engine_torque', 'brake_torque', 'engine_speed', 'fx', 'fy', 'rolling_couple',
           'slip_margin', 'energy', 'work')


def parse_segments(text: str) -> list[Segment]:
    """Parse ``"START:CE:CB, ..."`` into sorted (start, Ce, Cb) tuples; ValueError if bad."""
    # Each tuple has one float per field named (mypy cannot tie the length to the names).
    return parse_schedule(text, ('START', 'CE', 'CB'), 'segment',  # type: ignore[return-value]
                          nonnegative=('CB',))


def _profile(segments: Sequence[Segment], index: int):
    return lambda t: value_at(segments, t, index)


def write_csv(out: TextIO, model: MonowheelModel, samples: Iterable[Sample],
              every: int = 1) -> dict[str, float]:
    """Write a trajectory (every ``every``-th sample and the last) as CSV; return a summary.

    ``samples`` are consumed as they come (:func:`monowheel_sim.model.integrator.trajectory`),
    so a run of any length needs constant memory; the rows are flushed as they are written.
    """
    p = model.params
    writer = csv.writer(out, lineterminator='\n')
    writer.writerow(COLUMNS)
    work = 0.0
    previous_power: float | None = None
    previous_t = 0.0
    peak_frame = peak_slip = top_speed = 0.0
    pending: list[str] | None = None
    final: State = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for s in samples:
        final = s.state
        x, ce, cb = s.state, s.engine_torque, s.brake_torque
        e = model.evaluate(x, ce, cb)
        # Engine work by the trapezoid rule over the held couples (what the engine delivered).
        if previous_power is not None:
            work += 0.5 * (s.t - previous_t) * (previous_power + e.engine_power)
        previous_power, previous_t = e.engine_power, s.t
        slip = slip_margin(p.friction_coefficient, e.fx, e.fy)
        speed = p.wheel_radius * x[3]
        peak_frame = max(peak_frame, abs(x[0]))
        peak_slip = max(peak_slip, slip)
        top_speed = max(top_speed, speed)
        row = [f'{s.t:.6f}', *(repr(v) for v in x), repr(p.wheel_radius * x[1]), repr(speed),
               repr(e.engine_torque), repr(e.brake_torque), repr(e.engine_speed), repr(e.fx),
               repr(e.fy), repr(e.rolling_couple), repr(slip), repr(model.energy(x)),
               repr(work)]
        if s.k % every == 0:
            writer.writerow(row)
            pending = None
        else:
            pending = row
    if pending is not None:  # the final sample, if the stride skipped it
        writer.writerow(pending)
    return {'top_speed': top_speed, 'distance': p.wheel_radius * float(final[1]),
            'final_speed': p.wheel_radius * float(final[3]),
            'peak_frame_angle': peak_frame, 'peak_slip_margin': peak_slip, 'engine_work': work}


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
                        help='initial state in rad and rad/s (default: at rest)')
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
        model = MonowheelModel(params, args.variant)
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
    for key, unit in (('top_speed', 'm/s'), ('final_speed', 'm/s'), ('distance', 'm'),
                      ('peak_frame_angle', 'rad'), ('peak_slip_margin', '1'),
                      ('engine_work', 'J')):
        print(f'  {key:<17} {summary[key]:12.4f} {unit}', file=report)
    if args.out is not None:
        print(f'wrote {args.out}', file=report)
    return 0


def _chain(first: Sample, rest: Iterable[Sample]) -> Iterable[Sample]:
    yield first
    yield from rest


if __name__ == '__main__':
    sys.exit(main())
