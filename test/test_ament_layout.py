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
"""The install in use has the layout of a colcon install: what ``ros2 run`` and launch look for.

Where the suite runs, no ``ros2`` CLI may exist (the PyPI install path); the package's
executables and its launch file are found here the way ros2run, launch_ros and ros2launch find
them (test/ament_helpers.py, checked against a colcon install by test/test_colcon.py), through
the ament index of this environment (``AMENT_PREFIX_PATH``: the venv under scripts/test), and
then run. The second half tests scripts/_ament_layout.py, which gives the venv that layout
(scripts/_common.sh, ensure_venv), on prefixes of its own.
"""

from __future__ import annotations

from collections.abc import Iterator
import importlib.util
import os
from pathlib import Path
import runpy
import signal
import subprocess
import sys
from types import ModuleType
from typing import Any
from unittest import mock

from ament_helpers import executable_paths, launch_ros_executable, ros2run_executable, share_file
from ament_index_python.packages import (
    PackageNotFoundError,
    get_package_prefix,
    get_package_share_directory,
)
import pytest
from ros_helpers import TIMEOUT, Probe, domain_id_for, ros_env
from sensor_msgs.msg import JointState

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = 'monowheel_sim'
DOMAIN = domain_id_for(__name__)
LAYOUT_SCRIPT = ROOT / 'scripts' / '_ament_layout.py'


def setup_arguments() -> dict[str, Any]:
    """Return the keyword arguments setup.py passes to setuptools.setup."""
    captured: dict[str, Any] = {}
    with (mock.patch('setuptools.setup', lambda **kwargs: captured.update(kwargs)),
          pytest.MonkeyPatch.context() as patch):
        patch.chdir(ROOT)
        runpy.run_path(str(ROOT / 'setup.py'), run_name='__main__')
    return captured


def console_script_names() -> list[str]:
    entries = setup_arguments()['entry_points']['console_scripts']
    return sorted(entry.split('=', 1)[0].strip() for entry in entries)


def data_file_paths() -> list[tuple[str, str]]:
    """(destination folder, repository file) of every file in setup.py's data_files."""
    return [(destination, source) for destination, sources in setup_arguments()['data_files']
            for source in sources]


def installed_prefix() -> Path:
    """Return the ament prefix of this package; under scripts/test, the venv itself."""
    try:
        prefix = Path(get_package_prefix(PACKAGE))
    except PackageNotFoundError:
        if os.environ.get('MONOWHEEL_DISTRO'):
            raise  # scripts/test puts the venv on AMENT_PREFIX_PATH: the layout is broken
        pytest.skip(f'{PACKAGE} is not in the ament index here (no AMENT_PREFIX_PATH holds it)')
    if os.environ.get('MONOWHEEL_DISTRO') and sys.prefix != sys.base_prefix:
        assert prefix == Path(sys.prefix), f'{PACKAGE} found in {prefix}, not in this venv'
    return prefix


# ---------------------------------------------------------------- the install in use


def test_ros2_pkg_executables_lists_every_console_script():
    prefix = installed_prefix()
    found = executable_paths(PACKAGE)
    assert sorted(Path(p).name for p in found) == console_script_names(), (
        f'{prefix}/lib/{PACKAGE} does not hold the console scripts (ros2 run finds {found})')


@pytest.mark.parametrize('name', console_script_names())
def test_ros2_run_and_launch_ros_find_the_same_executable(name):
    installed_prefix()
    path = ros2run_executable(PACKAGE, name)
    assert path is not None, f'ros2 run {PACKAGE} {name}: No executable found'
    assert launch_ros_executable(PACKAGE, name) == path
    assert os.access(path, os.X_OK)


def test_ros2_launch_finds_the_launch_file_in_the_share_directory():
    installed_prefix()
    matches = share_file(PACKAGE, 'sim.launch.py')
    assert len(matches) == 1, f'ros2 launch {PACKAGE} sim.launch.py finds {matches}'
    repository_copy = ROOT / 'launch' / 'sim.launch.py'
    assert matches[0].read_bytes() == repository_copy.read_bytes()


def test_share_directory_holds_every_data_file_where_os_walk_sees_it():
    prefix = installed_prefix()
    walked: set[Path] = set()
    for root, _dirs, files in os.walk(prefix / 'share'):
        walked.update((Path(root) / name).relative_to(prefix) for name in files)
    for destination, source in data_file_paths():
        installed = Path(destination) / Path(source).name
        assert installed in walked, f'{installed} is not a file os.walk finds under {prefix}'
        assert (prefix / installed).read_bytes() == (ROOT / source).read_bytes(), installed


def test_sim_node_found_as_ros2_run_finds_it_runs_with_the_installed_vehicle(tmp_path):
    # The README's command: ros2 run monowheel_sim sim_node --ros-args --params-file
    #     $(ros2 pkg prefix monowheel_sim)/share/monowheel_sim/config/monowheel.yaml
    installed_prefix()
    exe = ros2run_executable(PACKAGE, 'sim_node')
    assert exe is not None, 'ros2 run: No executable found'
    vehicle = Path(get_package_share_directory(PACKAGE)) / 'config' / 'monowheel.yaml'
    log = tmp_path / 'sim_node.log'
    with log.open('wb') as out:
        proc = subprocess.Popen([exe, '--ros-args', '--params-file', str(vehicle)],
                                env=ros_env(DOMAIN), cwd=tmp_path, stdout=out,
                                stderr=subprocess.STDOUT)
        probe = Probe(DOMAIN, 'layout_probe')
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


# ---------------------------------------------------------------- scripts/_ament_layout.py


def layout_module() -> ModuleType:
    spec = importlib.util.spec_from_file_location('ament_layout', LAYOUT_SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def make_prefix(path: Path) -> Path:
    """Make a prefix like a fresh venv after the editable install: console scripts in bin/."""
    (path / 'bin').mkdir(parents=True)
    for name in console_script_names():
        script = path / 'bin' / name
        script.write_text(f'#!/bin/sh\necho {name}\n', encoding='utf-8')
        script.chmod(0o755)
    return path


def tree(path: Path) -> dict[str, str]:
    """Every entry under ``path`` (no symlink followed): relative path -> what it is."""
    out = {}
    for root, dirs, files in os.walk(path):
        for name in dirs + files:
            entry = Path(root) / name
            kind = f'-> {os.readlink(entry)}' if entry.is_symlink() else (
                'dir' if entry.is_dir() else 'file')
            out[str(entry.relative_to(path))] = kind
    return out


@pytest.fixture
def prefix(tmp_path: Path) -> Iterator[Path]:
    yield make_prefix(tmp_path / 'prefix')


def test_layout_links_executables_and_each_data_file(prefix):
    layout = layout_module()
    changed, removed = layout.lay_out(prefix)
    assert removed == 0
    lib = prefix / 'lib' / PACKAGE
    for name in console_script_names():
        assert (lib / name).is_symlink()
        assert (lib / name).resolve() == (prefix / 'bin' / name).resolve()
        assert not Path(os.readlink(lib / name)).is_absolute()  # relative: lib/ -> bin/
    for destination, source in data_file_paths():
        link = prefix / destination / Path(source).name
        assert link.is_symlink() and link.resolve() == (ROOT / source).resolve(), link
        assert not link.parent.is_symlink(), f'{link.parent} must be a real directory'
    assert changed == len(console_script_names()) + len(data_file_paths())


def test_layout_is_idempotent_and_prunes_stale_entries(prefix):
    layout = layout_module()
    layout.lay_out(prefix)
    before = tree(prefix)
    assert layout.lay_out(prefix) == (0, 0)
    assert tree(prefix) == before
    stale = [prefix / 'lib' / PACKAGE / 'removed_tool',
             prefix / 'share' / PACKAGE / 'config' / 'removed.yaml',
             prefix / 'share' / PACKAGE / 'meshes' / 'old.stl']
    for path in stale:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.symlink_to(ROOT / 'package.xml')
    assert layout.lay_out(prefix) == (0, 4)  # three links and the folder meshes/ left empty
    assert tree(prefix) == before
    # The temporary link of a run that died before renaming it goes; one of a live run stays.
    lib = prefix / 'lib' / PACKAGE
    live = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'])
    try:
        dead = subprocess.run([sys.executable, '-c', 'import os; print(os.getpid())'],
                              capture_output=True, text=True, check=True).stdout.strip()
        for pid in (dead, live.pid):
            (lib / f'.sim_node.{pid}.layout-tmp').symlink_to('../../bin/sim_node')
        assert layout.lay_out(prefix) == (0, 1)
        assert sorted(p.name for p in lib.glob('.*')) == [f'.sim_node.{live.pid}.layout-tmp']
    finally:
        live.kill()
        live.wait(TIMEOUT)


def test_layout_replaces_the_directory_symlinks_of_the_old_venv_layout(prefix, tmp_path):
    # The earlier _mw_link_share linked whole folders (share/monowheel_sim/config -> the repo's
    # config/), which os.walk does not enter. Here they point at a copy: the layout must
    # replace them and write nothing through them.
    old = tmp_path / 'repo_copy'
    share = prefix / 'share' / PACKAGE
    share.mkdir(parents=True)
    for folder in ('config', 'launch', 'urdf', 'rviz'):
        (old / folder).mkdir(parents=True)
        (old / folder / 'kept.txt').write_text('untouched\n', encoding='utf-8')
        (share / folder).symlink_to(old / folder, target_is_directory=True)
    snapshot = tree(old)
    layout = layout_module()
    layout.lay_out(prefix)
    assert tree(old) == snapshot
    walked = sorted(str(Path(root, name).relative_to(share))
                    for root, _dirs, files in os.walk(share) for name in files)
    want = sorted(str(Path(d).relative_to(f'share/{PACKAGE}') / Path(s).name)
                  for d, s in data_file_paths() if d.startswith(f'share/{PACKAGE}'))
    assert walked == want


def test_setup_py_is_read_without_setuptools_and_with_it_if_it_asks(tmp_path):
    # ensure_venv runs the script as python -I -S (no site-packages): setup.py's setup() and
    # find_packages() come from a stand-in; another name it imports, from the real setuptools.
    code = ('import runpy, sys; from pathlib import Path; '
            'm = runpy.run_path(sys.argv[1]); print(m["setup_arguments"](Path(sys.argv[2])))')
    plain = subprocess.run([sys.executable, '-I', '-S', '-c', code, str(LAYOUT_SCRIPT), str(ROOT)],
                           capture_output=True, text=True, timeout=TIMEOUT, check=True)
    assert "'name': 'monowheel_sim'" in plain.stdout
    (tmp_path / 'setup.py').write_text(
        'from setuptools import Command, setup\n'
        "setup(name='x', data_files=[], command=Command.__name__)\n", encoding='utf-8')
    asks = subprocess.run([sys.executable, '-I', '-S', '-c', code, str(LAYOUT_SCRIPT),
                           str(tmp_path)], capture_output=True, text=True, timeout=TIMEOUT,
                          check=False)
    assert asks.returncode == 0, asks.stderr
    assert "'command': 'Command'" in asks.stdout


def test_reading_setup_py_leaves_sys_modules_as_it_was():
    before = sys.modules.get('setuptools')  # the real one if imported (mock.patch does), or None
    layout = layout_module()
    assert layout.setup_arguments()['name'] == PACKAGE
    assert sys.modules.get('setuptools') is before


def test_layout_refuses_a_prefix_without_the_console_scripts(prefix, capsys):
    missing = console_script_names()[0]
    (prefix / 'bin' / missing).unlink()
    layout = layout_module()
    assert layout.main([str(prefix)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert f'console script {missing} is missing' in err[0]
    assert not (prefix / 'lib' / PACKAGE).exists()


def test_layout_refuses_a_folder_that_is_not_a_prefix(tmp_path, capsys):
    layout = layout_module()
    assert layout.main([str(tmp_path / 'nowhere')]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'not an install prefix' in err[0], err


def test_ensure_venv_lays_out_the_prefix_on_its_fast_path(prefix):
    # A venv whose stamp is current takes ensure_venv's fast path (no pip); the layout must
    # still be made there, so that an existing venv gets it, and follows new data files.
    (prefix / 'bin' / 'python').write_text(f'#!/bin/sh\nexec {sys.executable} "$@"\n',
                                           encoding='utf-8')
    (prefix / 'bin' / 'python').chmod(0o755)
    env = {**os.environ, 'MONOWHEEL_VENV': str(prefix)}
    common = ROOT / 'scripts' / '_common.sh'
    stamp = subprocess.run(['bash', '-c', f'source {common} && _mw_want_stamp'], env=env,
                           capture_output=True, text=True, timeout=TIMEOUT, check=True).stdout
    (prefix / '.monowheel-stamp').write_text(stamp, encoding='utf-8')
    result = subprocess.run(
        ['bash', '-c', f'source {common} && ensure_venv && printf %s "$AMENT_PREFIX_PATH"'],
        env=env, capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert result.returncode == 0, result.stderr
    assert 'installing' not in result.stderr, 'not the fast path: ' + result.stderr
    assert str(prefix) in result.stdout.split(':')
    assert (prefix / 'lib' / PACKAGE / 'sim_node').is_symlink()
    assert (prefix / 'share' / PACKAGE / 'launch' / 'sim.launch.py').is_symlink()
