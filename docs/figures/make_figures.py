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
"""Draw the figures of docs/ and the README from the model.

Run from the repository root: ``.venv/bin/python docs/figures/make_figures.py``.


conventions.png: the vehicle at a tilted frame angle with the coordinates and forces.
pull_away.png:   the offline simulation's default profile (simulate's --segments default).
over_the_top.gif: a full brake (600 N m) from 3.5 m/s, just above the 3.35 m/s at which a
                 locked brake takes the default vehicle's frame over the top (plot --animate).
"""

from __future__ import annotations

import math
from pathlib import Path
import tempfile

import matplotlib

matplotlib.use('Agg')
from matplotlib.patches import Arc, Circle, FancyArrowPatch
import matplotlib.pyplot as plt
import numpy as np

from monowheel_sim.model import MonowheelModel, MonowheelParams, simulate
from monowheel_sim.tools.plot import main as plot_main
from monowheel_sim.tools.simulate import DEFAULT_SEGMENTS, parse_segments
from monowheel_sim.tools.simulate import main as simulate_main

HERE = Path(__file__).resolve().parent


def _arrow(ax, start, end, color, label, offset=(0.02, 0.02)):
    ax.add_patch(FancyArrowPatch(start, end, arrowstyle='-|>', mutation_scale=14, color=color,
                                 lw=1.8))
    ax.annotate(label, (end[0] + offset[0], end[1] + offset[1]), color=color, fontsize=11)


def conventions(path: Path) -> None:
    """Schematic of the conventions, to scale for the default vehicle."""
    p = MonowheelParams()
    R, Ri, rho1 = p.wheel_radius, p.rim_drive_radius, p.body_cog_distance
    theta1 = -0.35  # a forward tilt, as under drive
    phi = p.body_cog_angle + theta1
    fig, ax = plt.subplots(figsize=(7.5, 6.2))
    ax.set_aspect('equal')
    ax.axhline(0.0, color='0.3', lw=2)
    ax.add_patch(Circle((0, R), R, fill=False, lw=6, color='0.25'))
    ax.add_patch(Circle((0, R), Ri, fill=False, lw=1, ls='--', color='0.5'))
    g1 = (rho1 * math.cos(phi), R - rho1 * math.sin(phi))
    # The frame: a bar through O and G1 with the seat; the pinion on the rim gear.
    ax.plot([0, g1[0] * 1.6], [R, R + (g1[1] - R) * 1.6], color='tab:blue', lw=5)
    ax.plot([0], [R], 'ko')
    ax.plot([g1[0]], [g1[1]], 'o', color='tab:blue', ms=10)
    ax.annotate('G1 (inner body CoG)', (g1[0] + 0.12, g1[1] + 0.02), color='tab:blue')
    ax.annotate('O (wheel centre, base_link)', (0.04, R + 0.04))
    ang = phi + 0.9
    pin = (Ri * math.cos(ang) * 0.93, R - Ri * math.sin(ang) * 0.93)
    ax.add_patch(Circle(pin, 0.05, color='tab:orange'))
    ax.annotate('pinion r on rim gear Ri', (pin[0] - 0.3, pin[1] + 0.08), color='tab:orange')
    # theta1: angle of O-G1 from the hanging direction (negative here: CoG forward).
    ax.add_patch(Arc((0, R), 0.5, 0.5, theta1=-90, theta2=-90 - math.degrees(theta1),
                     color='tab:blue'))
    ax.plot([0, 0], [R, R - 0.45], ':', color='tab:blue')
    ax.annotate('theta1 < 0\n(frame tilted forward)', (-0.62, R - 0.33), color='tab:blue',
                fontsize=9)
    # theta2: forward rolling is clockwise in this view (x right, z up, +y into the page).
    ax.add_patch(Arc((0, R), 1.75, 1.75, theta1=40, theta2=110, color='tab:green', lw=1.5))
    _arrow(ax, (0.86 * math.cos(math.radians(48)), R + 0.86 * math.sin(math.radians(48))),
           (0.88 * math.cos(math.radians(38)), R + 0.88 * math.sin(math.radians(38))),
           'tab:green', 'theta2 > 0 (rolls forward)', (0.03, 0.05))
    _arrow(ax, (-1.1, 0.15), (-0.75, 0.15), 'k', 'x forward', (-0.35, 0.05))
    _arrow(ax, (-1.1, 0.15), (-1.1, 0.5), 'k', 'z up', (0.03, 0.0))
    ax.annotate('y (axle) into the page', (-1.25, 0.02), fontsize=9)
    _arrow(ax, (0, 0), (0.4, 0), 'tab:red', 'Fx', (0.0, -0.1))
    _arrow(ax, (0, 0), (0, 0.45), 'tab:red', 'Fy', (-0.12, -0.08))
    ax.annotate('K (contact)', (0.05, -0.12), color='tab:red')
    _arrow(ax, (0.0, R), (-0.45, R), 'tab:purple', 'drag k S v^2', (-0.6, 0.04))
    ax.set_xlim(-1.35, 1.35)
    ax.set_ylim(-0.25, 1.75)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('z [m]')
    ax.set_title('monowheel_sim conventions (default vehicle, to scale)')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def pull_away(path: Path) -> None:
    """Plot the offline simulation's default profile: speed, frame angle and couples."""
    p = MonowheelParams()
    model = MonowheelModel(p)
    segments = parse_segments(DEFAULT_SEGMENTS)

    def profile(index):
        return lambda t: [s[index] for s in segments if s[0] <= t + 1e-12][-1]

    r = simulate(model, 35.0, engine_torque=profile(1), brake_torque=profile(2))
    # The couples that act at each sample (after the limits): the drivetrain's on the wheel,
    # eta * ne * Ce in drive, and the brake's.
    acting = [model.evaluate(x, ce, cb) for x, ce, cb in
              zip(r.state, r.engine_torque, r.brake_torque, strict=True)]
    drive = np.array([e.drive_couple for e in acting])
    brake = np.array([e.brake_torque for e in acting])
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    axes[0].plot(r.time, p.wheel_radius * r.state[:, 3])
    axes[0].set_ylabel('speed [m/s]')
    axes[1].plot(r.time, np.degrees(r.state[:, 0]), color='tab:blue')
    axes[1].axhline(0.0, color='0.6', lw=0.8)
    axes[1].set_ylabel('frame angle theta1 [deg]')
    axes[2].plot(r.time, drive, label='drivetrain couple on the wheel (eta ne Ce)')
    axes[2].plot(r.time, brake, label='brake couple Cb')
    axes[2].set_ylabel('couple [N m]')
    axes[2].set_xlabel('time [s]')
    axes[2].legend(loc='center right')
    fig.suptitle(f'Offline simulation, default profile "{DEFAULT_SEGMENTS}" (full model)')
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def over_the_top(path: Path) -> None:
    """Animate a full brake from 3.5 m/s with ``plot --animate`` (a simulate CSV)."""
    p = MonowheelParams()
    with tempfile.TemporaryDirectory() as tmp:
        csv_path = Path(tmp) / 'brake.csv'
        assert simulate_main(['--duration', '3', '--segments', '0:0:600', '--initial', '0',
                              '0', '0', repr(3.5 / p.wheel_radius), '--out',
                              str(csv_path)]) == 0
        assert plot_main([str(csv_path), '--animate', '--fps', '15', '--out', str(path),
                          '--title', 'Full brake (600 N m) from 3.5 m/s: over the top']) == 0


if __name__ == '__main__':
    conventions(HERE / 'conventions.png')
    pull_away(HERE / 'pull_away.png')
    over_the_top(HERE / 'over_the_top.gif')
    print(f'wrote {HERE / "conventions.png"}, {HERE / "pull_away.png"} and '
          f'{HERE / "over_the_top.gif"}')
