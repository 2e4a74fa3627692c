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
"""``plot --animate``: frames in sim time, the vehicle to scale, one-line errors."""

from __future__ import annotations

import math
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from monowheel_sim.model import MonowheelParams
from monowheel_sim.tools import plot, simulate
from monowheel_sim.tools.animate import (
    MAX_FRAMES,
    AnimationError,
    animate_run,
    frame_times,
    vehicle_drawing,
)

PARAMS = MonowheelParams()


@pytest.fixture(scope='module')
def run_csv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Write a run of a full brake from 3.5 m/s (the frame goes over the top within 3 s)."""
    path = tmp_path_factory.mktemp('anim') / 'brake.csv'
    assert simulate.main(['--duration', '3', '--segments', '0:0:600', '--initial', '0', '0',
                          '0', str(3.5 / PARAMS.wheel_radius), '--out', str(path)]) == 0
    return path


def test_frames_are_equal_steps_of_sim_time() -> None:
    t = np.linspace(0.0, 3.0, 301)
    assert frame_times(t, 20, 1.0) == pytest.approx(np.arange(61) * 0.05)
    assert frame_times(t, 10, 2.0, 1.0, 2.0) == pytest.approx([1.0, 1.2, 1.4, 1.6, 1.8, 2.0])
    for fps, speedup, start, end in ((0, 1.0, None, None), (10, -1.0, None, None),
                                     (10, math.nan, None, None), (10, 1.0, 2.0, 1.0),
                                     (10, 1.0, -1.0, None), (10, 1.0, None, 4.0)):
        with pytest.raises(AnimationError):
            frame_times(t, fps, speedup, start, end)
    with pytest.raises(AnimationError, match='more than'):
        frame_times(np.array([0.0, MAX_FRAMES * 0.1]), 10, 1.0)


def test_the_drawing_is_the_markers_geometry() -> None:
    # The same points as sim_node's markers: O, G1 and the spokes' rim ends.
    from monowheel_sim.model import MonowheelModel
    from monowheel_sim.nodes.messages import Frames, Sample, markers

    model = MonowheelModel(PARAMS)
    for theta1, theta2, slip, clearance in ((0.0, 0.0, 0.0, 0.0), (0.7, 2.0, 0.3, 0.0),
                                            (-2.5, -9.0, -0.2, 0.15)):
        # (The last in flight: the wheel centre at R + clearance, as markers put it.)
        state = model.check_state((theta1, theta2, 0.0, 0.0, slip, 0.0, clearance, 0.0))
        sample = Sample(0, state, (0.0, 0.0), model.evaluate(state, 0.0, 0.0))
        rim, spokes, arm, cog = markers(model, sample, Frames()).markers
        drawing = vehicle_drawing(PARAMS, PARAMS.wheel_radius * theta2 + slip, theta1, theta2,
                                  clearance)
        assert drawing.centre == pytest.approx((rim.pose.position.x, rim.pose.position.z))
        assert drawing.cog == pytest.approx((cog.pose.position.x, cog.pose.position.z))
        assert drawing.cog == pytest.approx((arm.points[1].x, arm.points[1].z))
        ends = [(p.x, p.z) for p in spokes.points[1::2]]
        assert list(drawing.spokes) == [pytest.approx(e) for e in ends]
    # Hanging: G1 straight below O at rho1.
    hanging = vehicle_drawing(PARAMS, 0.0, 0.0, 0.0)
    assert hanging.cog == pytest.approx((0.0, PARAMS.wheel_radius - PARAMS.body_cog_distance))


def test_an_animation_of_a_csv_has_its_frames(run_csv: Path, tmp_path: Path) -> None:
    from PIL import Image

    data = plot.read_csv(run_csv)
    out = tmp_path / 'a.gif'
    seen: list[tuple[int, int]] = []
    n = animate_run(data, PARAMS, out, 'test', fps=10, speedup=1.0, start=1.0, end=2.5,
                    progress=lambda k, total: seen.append((k, total)))
    assert n == 16 and seen[-1] == (16, 16)
    with Image.open(out) as im:
        assert im.n_frames == 16
        assert im.info['duration'] == 100  # ms per frame at 10 fps
        first = np.asarray(im.convert('RGB'))
        im.seek(15)
        last = np.asarray(im.convert('RGB'))
    assert not np.array_equal(first, last)  # the vehicle moved


def test_plot_animate_cli(run_csv: Path, tmp_path: Path) -> None:
    out = tmp_path / 'b.gif'
    done = subprocess.run([sys.executable, '-m', 'monowheel_sim.tools.plot', str(run_csv),
                           '--animate', '--fps', '5', '--speedup', '3', '--out', str(out)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert '(6 frames at 5 fps, speedup 3' in done.stdout  # 0, 0.6, ..., 3.0 s
    assert out.stat().st_size > 0


@pytest.mark.parametrize(('args', 'message'), [
    (['--out', 'x.png'], 'an animation is a .gif or an .mp4, not .png'),
    (['--from', '5'], 'must lie within the run'),
    (['--speedup', '0'], '--speedup: must be a finite number > 0'),
    (['--fps', '500'], '--fps: must be a whole number in [1, 100]'),
])
def test_bad_animation_requests_are_one_line(run_csv: Path, tmp_path: Path, args: list[str],
                                             message: str) -> None:
    args = [str(tmp_path / a) if a.endswith('.png') else a for a in args]
    done = subprocess.run([sys.executable, '-m', 'monowheel_sim.tools.plot', str(run_csv),
                           '--animate', *args], capture_output=True, text=True, timeout=120,
                          check=False, cwd=tmp_path)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], done.stderr


def test_mp4_without_ffmpeg_is_one_line(run_csv: Path, tmp_path: Path,
                                        monkeypatch: pytest.MonkeyPatch) -> None:
    from matplotlib import animation

    monkeypatch.setattr(animation.writers, 'is_available', lambda name: False)
    with pytest.raises(AnimationError, match='ffmpeg is not installed'):
        animate_run(plot.read_csv(run_csv), PARAMS, tmp_path / 'c.mp4', 'test', fps=5)
    assert not (tmp_path / 'c.mp4').exists()
