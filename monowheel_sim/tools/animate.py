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
"""Animate a run (``plot --animate``): the wheel, the frame and rider, and the couples.

The vehicle is drawn to scale in metres, in the axes of ``docs/model.md`` (x forward along the
road, z up; the view follows the wheel centre, and road marks every :data:`ROAD_MARK_M` show
the motion): the tyre of radius R, four spokes at the wheel angle theta2 (as sim_node's
markers draw them), the frame arm from the wheel centre O to the inner body's CoG
G1 = O + rho1 (cos(alpha + theta1), -sin(alpha + theta1)), and the CoG as a disc. Below it,
bars show the engine couple Ce and the brake's couple limit Cb [N m] against their maxima.

Frames are taken at equal steps of sim time, ``speedup / fps`` seconds apart, so the
animation plays in sim time (``speedup`` 1: real time). The state is interpolated linearly
between samples, the couples held from the sample at or before each frame. A ``.gif`` is
written with Pillow (matplotlib's PillowWriter); an ``.mp4`` needs ffmpeg on the PATH. This
module does not import ROS.
"""

from __future__ import annotations

from collections.abc import Callable
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..model import MonowheelParams
from ..model.measures import frame_angle

if TYPE_CHECKING:  # for annotations only: plot imports this module when it animates
    from .plot import RunData

__all__ = ['ROAD_MARK_M', 'AnimationError', 'VehicleDrawing', 'animate_run', 'frame_times',
           'vehicle_drawing']

#: Spacing of the road marks [m].
ROAD_MARK_M = 0.5
#: Most frames one animation may have (a 10 min run at 20 fps): beyond it, ask for less.
MAX_FRAMES = 12_000
#: Highest frame rate [1/s] (GIF frame durations are whole hundredths of a second).
MAX_FPS = 100


class VehicleDrawing(NamedTuple):
    """Points of the drawn vehicle [m] in (x along the road, z up).

    ``centre`` is the wheel centre O, ``cog`` the inner body's CoG G1, ``spokes`` the rim ends
    of the four spokes (from the point below O at theta2 = 0, turning with the wheel).
    """

    centre: tuple[float, float]
    cog: tuple[float, float]
    spokes: tuple[tuple[float, float], ...]


def vehicle_drawing(params: MonowheelParams, x: float, theta1: float, theta2: float,
                    clearance: float = 0.0) -> VehicleDrawing:
    """Return the drawn vehicle's points with the wheel centre at ``x`` [m] along the road.

    The same geometry as sim_node's ``markers``: the centre O at height R + ``clearance``
    [m] (the tyre's lowest point above the road, 0 in contact), G1 = O + rho1 (cos phi,
    -sin phi) with phi = alpha + theta1, and a rim point at angle a = theta2 + i pi/2 at
    O + R (-sin a, -cos a) (a rotation by a about +y of the point below the centre).
    """
    R, rho1 = params.wheel_radius, params.body_cog_distance
    z = R + clearance
    phi = params.body_cog_angle + theta1
    spokes = tuple((x - R * math.sin(a), z - R * math.cos(a))
                   for a in (theta2 + 0.5 * math.pi * i for i in range(4)))
    return VehicleDrawing((x, z), (x + rho1 * math.cos(phi), z - rho1 * math.sin(phi)), spokes)


class AnimationError(ValueError):
    """The animation cannot be made as asked (times, format, encoder): one line says why."""


def frame_times(t: np.ndarray, fps: float, speedup: float, start: float | None = None,
                end: float | None = None) -> np.ndarray:
    """Sim times [s] of the frames: from ``start`` to ``end`` every ``speedup / fps`` s.

    ``start``/``end`` default to the run's first and last sample time; both must lie within
    the run and ``start < end``. Raises :class:`AnimationError` for a bad request.
    """
    for name, value in (('fps', fps), ('speedup', speedup)):
        if not (math.isfinite(value) and value > 0.0):
            msg = f'--{name}: must be a finite number > 0, got {value!r}'
            raise AnimationError(msg)
    t0 = float(t[0]) if start is None else start
    t1 = float(t[-1]) if end is None else end
    if not (math.isfinite(t0) and math.isfinite(t1) and t[0] <= t0 < t1 <= t[-1]):
        msg = (f'the animated span [{t0:g}, {t1:g}] s must lie within the run, '
               f'[{t[0]:g}, {t[-1]:g}] s, and be longer than 0')
        raise AnimationError(msg)
    step = speedup / fps
    n = math.floor((t1 - t0) / step + 1e-9) + 1
    if n > MAX_FRAMES:
        msg = (f'{n} frames ({t1 - t0:g} s of sim time at {fps:g} fps, speedup {speedup:g}): '
               f'more than {MAX_FRAMES}; raise --speedup, lower --fps or shorten --from/--to')
        raise AnimationError(msg)
    return t0 + step * np.arange(n)


def _writer(out: Path, fps: int) -> Any:
    from matplotlib import animation

    suffix = out.suffix.lower()
    if suffix == '.gif':
        return animation.PillowWriter(fps=fps)
    if suffix == '.mp4':
        if not animation.writers.is_available('ffmpeg'):
            msg = f'cannot write {out}: ffmpeg is not installed (write a .gif instead)'
            raise AnimationError(msg)
        return animation.FFMpegWriter(fps=fps)
    msg = f'cannot write {out}: an animation is a .gif or an .mp4, not {out.suffix or "no suffix"}'
    raise AnimationError(msg)


def animate_run(data: RunData, params: MonowheelParams, out: Path, title: str, *,
                fps: int = 20, speedup: float = 1.0, start: float | None = None,
                end: float | None = None, dpi: float = 80.0,
                progress: Callable[[int, int], None] | None = None) -> int:
    """Write the animation of ``data`` to ``out`` (.gif or .mp4); return the frame count.

    ``params`` gives the geometry (R, rho1, alpha) and the couple maxima; ``title`` heads the
    figure. See the module docstring for the drawing, :func:`frame_times` for ``fps``,
    ``speedup``, ``start`` and ``end``. Raises :class:`AnimationError` (bad request, unknown
    format, no ffmpeg) or OSError (the file cannot be written).
    """
    import matplotlib

    matplotlib.use('Agg')
    from matplotlib.patches import Circle
    import matplotlib.pyplot as plt

    if isinstance(fps, bool) or not isinstance(fps, int) or not 1 <= fps <= MAX_FPS:
        msg = f'--fps: must be a whole number in [1, {MAX_FPS}], got {fps!r}'
        raise AnimationError(msg)
    times = frame_times(data.t, fps, speedup, start, end)
    writer = _writer(out, fps)
    R, alpha = params.wheel_radius, params.body_cog_angle
    theta1 = np.interp(times, data.t, data.state[:, 0])
    theta2 = np.interp(times, data.t, data.state[:, 1])
    x = np.interp(times, data.t, data.x)
    lift = (np.zeros_like(times) if data.clearance is None
            else np.interp(times, data.t, data.clearance))
    speed = np.interp(times, data.t, data.speed)
    held = np.clip(np.searchsorted(data.t, times, side='right') - 1, 0, len(data.t) - 1)
    ce, cb = data.engine_torque[held], data.brake_torque[held]
    psi = np.degrees(frame_angle(alpha, theta1))

    fig = plt.figure(figsize=(6.4, 4.8))
    ax = fig.add_axes((0.1, 0.38, 0.85, 0.54))
    bars = fig.add_axes((0.2, 0.12, 0.72, 0.14))
    half = 2.2 * R
    ax.set_aspect('equal')
    ax.set_ylim(-0.25 * R, 2.4 * R)
    ax.set_xlabel('x along the road [m]')
    ax.set_ylabel('z [m]')
    ax.set_title(title, fontsize=10)
    ax.axhline(0.0, color='0.3', lw=1.5)
    marks = ax.plot([], [], ls='none', marker='|', ms=10, color='0.4')[0]
    tyre = Circle((0.0, R), R, fill=False, lw=4, color='0.25')
    ax.add_patch(tyre)
    spokes = ax.plot([], [], color='0.45', lw=1.5)[0]
    arm = ax.plot([], [], color='C0', lw=3)[0]
    body = Circle((0.0, R), 0.12 * R, color='C3', zorder=3)
    ax.add_patch(body)
    label = ax.text(0.02, 0.96, '', transform=ax.transAxes, va='top', fontsize=9,
                    family='monospace')
    top = max(params.max_engine_torque, params.max_engine_braking_torque)
    bars.set_xlim(-1.05, 1.05)
    bars.set_ylim(-0.6, 1.6)
    bars.set_yticks([0, 1], ['brake Cb', 'engine Ce'])
    bars.set_xticks([-1, -0.5, 0, 0.5, 1])
    bars.set_xlabel(f'fraction of the maximum (engine {top:g} N m, brake '
                    f'{params.max_brake_torque:g} N m)', fontsize=8)
    bars.tick_params(labelsize=8)
    bar = bars.barh([0, 1], [0.0, 0.0], color=['C4', 'C2'])
    bar_text = [bars.text(1.0, y, '', va='center', ha='right', fontsize=8) for y in (0, 1)]

    def draw(k: int) -> None:
        ox = float(x[k])
        ax.set_xlim(ox - half, ox + half)
        first = math.floor((ox - half) / ROAD_MARK_M)
        road = ROAD_MARK_M * np.arange(first, first + int(2 * half / ROAD_MARK_M) + 2)
        marks.set_data(road, np.zeros_like(road))
        drawing = vehicle_drawing(params, ox, float(theta1[k]), float(theta2[k]),
                                  float(lift[k]))
        tyre.center = drawing.centre
        sx: list[float] = []
        sz: list[float] = []
        for ex, ez in drawing.spokes:
            sx += [ox, ex, math.nan]
            sz += [R, ez, math.nan]
        spokes.set_data(sx, sz)
        gx, gz = drawing.cog
        arm.set_data([ox, gx], [R, gz])
        body.center = (gx, gz)
        label.set_text(f't = {times[k]:7.2f} s (sim)   v = {speed[k]:6.2f} m/s   '
                       f'frame {psi[k]:+6.1f} deg')
        bar[1].set_width(float(np.clip(ce[k] / top, -1.0, 1.0)))
        bar[0].set_width(float(np.clip(cb[k] / params.max_brake_torque, 0.0, 1.0)))
        bar_text[1].set_text(f'{ce[k]:+.2f} N m')
        bar_text[0].set_text(f'{cb[k]:.0f} N m')

    try:
        with writer.saving(fig, str(out), dpi):
            for k in range(len(times)):
                draw(k)
                writer.grab_frame()
                if progress is not None:
                    progress(k + 1, len(times))
    finally:
        plt.close(fig)
    return len(times)
