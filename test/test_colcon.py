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
"""``colcon build`` of a workspace holding this package, and the installed sim_node running.

What a ROS 2 user does: copy (or clone) the repository into ``<ws>/src``, ``colcon build``,
``source install/setup.bash``, ``ros2 run monowheel_sim sim_node``. ``ros2 run`` execs
``<prefix>/lib/monowheel_sim/sim_node``; the test runs exactly that file with the workspace's
``install/setup.bash`` sourced, and checks that it imports the installed copy of the package (not
the repository's), publishes, and ends cleanly on SIGINT; and that test/ament_helpers.py (how
ros2run, launch_ros and ros2launch find files, which test/test_ament_layout.py applies to the venv)
finds the executables and the launch file in this install. colcon comes from PyPI
(colcon-common-extensions, pinned in requirements/<distro>.txt); without it the test skips.
"""

from __future__ import annotations

from collections.abc import Iterator
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys

from ament_helpers import executable_paths, launch_ros_executable, ros2run_executable, share_file
import pytest
from ros_helpers import TIMEOUT, Probe, domain_id_for, ros_env
from sensor_msgs.msg import JointState

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = 'monowheel_sim'
DOMAIN = domain_id_for(__name__)
BUILD_TIMEOUT = 600.0  # s: a loaded 2-core machine
EXECUTABLES = ('sim_node', 'controller_node', 'teleop_node', 'simulate', 'demo')
SHARE_ITEMS = ('package.xml', 'config', 'launch', 'urdf', 'rviz', 'foxglove')
COLCON = Path(sys.executable).parent / 'colcon'
IGNORE = shutil.ignore_patterns('.git', '.venv*', 'runs', 'build', 'install', 'log',
                                '__pycache__', '*.egg-info', '.pytest_cache', '.ruff_cache')

pytestmark = pytest.mark.skipif(
    not COLCON.exists() and shutil.which('colcon') is None,
    reason='colcon is not installed (colcon-common-extensions, in requirements/<distro>.txt)')


def clean_env() -> dict[str, str]:
    """ros_env() without the repository on PYTHONPATH, so only the installed copy imports."""
    env = ros_env(DOMAIN)
    env['PYTHONPATH'] = os.pathsep.join(
        p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p and Path(p) != ROOT)
    if not env['PYTHONPATH']:
        del env['PYTHONPATH']
    env['PATH'] = os.pathsep.join([str(Path(sys.executable).parent), env.get('PATH', '')])
    return env


@pytest.fixture(scope='module')
def workspace(tmp_path_factory) -> Iterator[Path]:
    ws = tmp_path_factory.mktemp('colcon_ws')
    shutil.copytree(ROOT, ws / 'src' / PACKAGE, ignore=IGNORE, symlinks=True)
    env = clean_env()
    env['COLCON_HOME'] = str(ws / '.colcon')  # no user defaults, nothing written to ~
    colcon = str(COLCON) if COLCON.exists() else 'colcon'
    result = subprocess.run(
        [colcon, '--log-base', str(ws / 'log'), 'build', '--base-paths', 'src',
         '--event-handlers', 'console_cohesion+'],
        cwd=ws, env=env, capture_output=True, text=True, timeout=BUILD_TIMEOUT, check=False)
    assert result.returncode == 0, f'colcon build failed:\n{result.stdout}\n{result.stderr}'
    yield ws


def prefix(ws: Path) -> Path:
    # colcon's default is an isolated install: install/<package>/...
    return ws / 'install' / PACKAGE


def in_workspace(ws: Path, command: str) -> list[str]:
    """``bash -c`` running ``command`` with the workspace sourced (as a ROS user's shell)."""
    return ['bash', '-c', f'source {ws}/install/setup.bash && {command}']


def test_installs_the_executables_where_ros2_run_looks(workspace):
    lib = prefix(workspace) / 'lib' / PACKAGE
    for name in EXECUTABLES:
        path = lib / name
        assert path.is_file(), f'{path} missing'
        assert os.access(path, os.X_OK), f'{path} is not executable'


def test_installs_the_ament_index_marker_and_share_files(workspace):
    p = prefix(workspace)
    assert (p / 'share' / 'ament_index' / 'resource_index' / 'packages' / PACKAGE).is_file()
    share = p / 'share' / PACKAGE
    for item in SHARE_ITEMS:
        assert (share / item).exists(), f'{share / item} missing'
    assert (share / 'config' / 'monowheel.yaml').is_file()
    assert (share / 'launch' / 'sim.launch.py').is_file()
    assert (share / 'urdf' / 'monowheel.urdf').is_file()
    assert (share / 'rviz' / 'monowheel.rviz').is_file()


def test_ros_tools_find_the_executables_and_the_launch_file(workspace, monkeypatch):
    # The ament index of the workspace alone, as `source install/setup.bash` would give.
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(prefix(workspace)))
    paths = executable_paths(PACKAGE)
    assert {Path(p).name for p in paths} >= set(EXECUTABLES)
    for path in paths:
        name = Path(path).name
        assert ros2run_executable(PACKAGE, name) == path
        assert launch_ros_executable(PACKAGE, name) == path
    assert share_file(PACKAGE, 'sim.launch.py') == [
        prefix(workspace) / 'share' / PACKAGE / 'launch' / 'sim.launch.py']


def test_setup_bash_finds_the_installed_package(workspace):
    assert (workspace / 'install' / 'setup.bash').is_file()
    code = ('import monowheel_sim, ament_index_python.packages as a; '
            'print(monowheel_sim.__file__); print(a.get_package_share_directory("monowheel_sim"))')
    # cwd: not the repository, whose monowheel_sim/ `python -c` would import first.
    result = subprocess.run(in_workspace(workspace, f'python -c {code!r}'), env=clean_env(),
                            cwd=workspace, capture_output=True, text=True, timeout=TIMEOUT,
                            check=False)
    assert result.returncode == 0, result.stderr
    module, share = result.stdout.split()
    assert Path(module).is_relative_to(workspace / 'install'), module
    assert Path(share) == prefix(workspace) / 'share' / PACKAGE


def test_installed_sim_node_starts_publishes_and_stops_on_sigint(workspace):
    exe = prefix(workspace) / 'lib' / PACKAGE / 'sim_node'
    log = workspace / 'sim_node.log'
    with log.open('wb') as out:
        proc = subprocess.Popen(
            in_workspace(workspace, f'exec {exe} --ros-args -p real_time_factor:=1.0'),
            env=clean_env(), cwd=workspace, stdout=out, stderr=subprocess.STDOUT)
        probe = Probe(DOMAIN, 'colcon_probe')
        try:
            probe.subscribe('/joint_states', JointState)
            msg = probe.wait_for('/joint_states')
            assert list(msg.name) == ['frame_joint', 'wheel_joint', 'drive_joint']
        finally:
            probe.close()
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
            try:
                rc = proc.wait(TIMEOUT)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(TIMEOUT)
                raise
    text = log.read_text(errors='replace')
    assert rc == 0, f'sim_node exited with {rc}:\n{text}'
    assert 'Traceback' not in text, text
    assert 'simulating the full model' in text, text
