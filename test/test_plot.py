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
"""``plot``: PNG figures from a bag (several layouts) and from the ``simulate`` CSV; bad inputs."""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys

from bag_helpers import sim_messages, write_bag
import pytest
from ros_helpers import ROOT

from monowheel_sim.tools import plot, simulate


def png_size(path: Path) -> tuple[int, int]:
    import matplotlib.image
    image = matplotlib.image.imread(path)
    assert image.std() > 0.0  # not a blank canvas
    return image.shape[0], image.shape[1]


@pytest.mark.parametrize(('storage', 'ros2_layout'), [('mcap', False), ('sqlite3', True)])
def test_png_from_a_small_bag(tmp_path: Path, storage: str, ros2_layout: bool,
                              capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / 'bag'
    write_bag(bag, sim_messages(), storage=storage, ros2_layout=ros2_layout)
    assert plot.main([str(bag)]) == 0
    out = tmp_path / 'bag.png'
    assert out.stat().st_size > 10_000
    height, width = png_size(out)
    assert height > 1000 and width > 800
    assert '"default vehicle: bag"' in capsys.readouterr().out


def test_bag_data_has_every_panel(tmp_path: Path) -> None:
    from monowheel_sim.model import MonowheelParams

    bag = tmp_path / 'bag'
    write_bag(bag, sim_messages(50))
    data = plot.read_bag(bag, MonowheelParams())
    assert len(data.t) == 50 and data.t[0] == 0.0
    assert len(data.force_t) == 50
    assert data.engine_torque[-1] == pytest.approx(2.0)
    assert data.slip_margin[0] == pytest.approx(20.0 / (MonowheelParams().friction_coefficient
                                                        * 1500.0))
    assert data.energy[-1] > data.energy[0]
    assert data.work[-1] > 0.0


def test_png_from_the_simulate_csv_names_the_vehicle(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]
                                                     ) -> None:
    csv_path = tmp_path / 'run.csv'
    assert simulate.main(['--duration', '3', '--segments', '0:2:0, 2:0:50',
                          '--out', str(csv_path)]) == 0
    out = tmp_path / 'figs' / 'run.png'
    params = ROOT / 'config' / 'monowheel.yaml'
    assert plot.main([str(csv_path), '--params', str(params), '--out', str(out)]) == 0
    assert '"vehicle monowheel: run.csv"' in capsys.readouterr().out
    assert out.stat().st_size > 10_000
    png_size(out)
    data = plot.read_csv(csv_path)
    assert data.t[-1] == pytest.approx(3.0)
    assert data.speed.max() > 0.0


def run_plot(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, '-m', 'monowheel_sim.tools.plot', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120, check=False)


def test_help_and_bad_input_path(tmp_path: Path) -> None:
    done = run_plot('--help')
    assert done.returncode == 0
    assert '--params' in done.stdout and '--out' in done.stdout
    missing = tmp_path / 'no_such_bag'
    done = run_plot(str(missing))
    assert done.returncode == 2
    assert f'plot: error: {missing}: no such file or directory' in done.stderr
    assert not list(tmp_path.iterdir())


def test_bad_inputs_give_status_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad_csv = tmp_path / 'bad.csv'
    bad_csv.write_text('a,b\n1,2\n')
    assert plot.main([str(bad_csv)]) == 2
    assert 'not a simulate CSV' in capsys.readouterr().err
    empty = tmp_path / 'empty'
    empty.mkdir()
    assert plot.main([str(empty)]) == 2
    assert r'no .mcap or .db3 file' in capsys.readouterr().err
    bag = tmp_path / 'bag'
    write_bag(bag, [m for m in sim_messages(20) if m[0] != '/joint_states'])
    assert plot.main([str(bag)]) == 2
    assert 'no joint_states in the bag' in capsys.readouterr().err
    assert plot.main([str(bag), '--params', str(tmp_path / 'nope.yaml')]) == 2
    assert 'nope.yaml' in capsys.readouterr().err
