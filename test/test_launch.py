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
"""launch/sim.launch.py: its arguments, what it starts where, and how it ends.

launch and launch_ros are not on PyPI. Everywhere: the static checks (the file parsed with ast:
arguments declared, executables of this package present in setup.py, files it reads installed
by setup.py), and the file's own decisions with launch and launch_ros replaced by recorders
(which programs it starts or skips with a line, as the ament index of the test says; that every
process ends the launch; the parameter files). Where launch_ros imports (a ROS install, e.g.
under ``colcon test``), the launch file also runs as ``ros2 launch`` runs it: a non-default
vehicle in a namespace, a sim_node that fails, a missing file, an installed and a missing
program, and that no process is left running afterwards.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
import contextlib
import importlib.util
import json
import os
from pathlib import Path
import re
import runpy
import signal
import subprocess
import sys
import time
from types import ModuleType
from typing import Any
from unittest import mock
import uuid

from ament_helpers import share_file
from ament_index_python.packages import (
    PackageNotFoundError,
    get_package_prefix,
    get_package_share_directory,
)
import pytest
from ros_helpers import TIMEOUT, Probe, domain_id_for, ros_env, wait_until
import yaml

# What the launch file imports of this package, imported here first: the recorded runs patch
# sys.modules, and a module first imported inside a patch is dropped after it (numpy refuses
# a second import into one process).
import monowheel_sim.config
import monowheel_sim.config.description
import monowheel_sim.ros_environment  # noqa: F401

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILE = ROOT / 'launch' / 'sim.launch.py'
REQUIRED_ARGUMENTS = {'vehicle', 'namespace', 'use_sim_time', 'record', 'teleop'}
PACKAGE = 'monowheel_sim'


def launch_tree() -> ast.Module:
    return ast.parse(LAUNCH_FILE.read_text(encoding='utf-8'), filename=str(LAUNCH_FILE))


def module_constant(name: str):
    for node in launch_tree().body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == name for t in node.targets):
            return ast.literal_eval(node.value)
    msg = f'{LAUNCH_FILE.name} defines no constant {name}'
    raise AssertionError(msg)


def console_script_names() -> tuple[set[str], list[tuple[str, list[str]]]]:
    """Names of setup.py's console scripts, and its data_files."""
    captured: dict[str, Any] = {}
    with mock.patch('setuptools.setup', lambda **kwargs: captured.update(kwargs)), \
            pytest.MonkeyPatch.context() as patch:
        patch.chdir(ROOT)
        runpy.run_path(str(ROOT / 'setup.py'), run_name='__main__')
    entries = captured['entry_points']['console_scripts']
    return {re.split(r'\s*=\s*', e.strip())[0] for e in entries}, captured['data_files']


def node_calls() -> list[dict[str, Any]]:
    """Keyword arguments (literal ones) of every ``Node(...)`` call in the launch file."""
    calls: list[dict[str, Any]] = []
    for node in ast.walk(launch_tree()):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'Node':
            kwargs: dict[str, Any] = {}
            for kw in node.keywords:
                if kw.arg is None:
                    continue
                if isinstance(kw.value, ast.Constant):
                    kwargs[kw.arg] = kw.value.value
                elif isinstance(kw.value, ast.Name):
                    kwargs[kw.arg] = f'<{kw.value.id}>'
            calls.append(kwargs)
    return calls


def test_defines_generate_launch_description():
    names = {n.name for n in launch_tree().body if isinstance(n, ast.FunctionDef)}
    assert 'generate_launch_description' in names


def test_declares_the_arguments():
    arguments = module_constant('ARGUMENTS')
    names = [a[0] for a in arguments]
    assert len(names) == len(set(names)), names
    assert set(names) >= REQUIRED_ARGUMENTS
    for name, default, description in arguments:
        assert description, f'argument {name} has no description'
        assert default is None or isinstance(default, str), name
    defaults = {a[0]: a[1] for a in arguments}
    assert defaults['record'] == 'false'
    assert defaults['teleop'] == 'false'
    assert defaults['use_sim_time'] == 'true'


def test_starts_executables_that_setup_py_installs():
    scripts, _ = console_script_names()
    executables = module_constant('EXECUTABLES')
    assert set(executables) <= scripts
    own = [c for c in node_calls() if c.get('package') == '<PACKAGE>']
    assert {c['executable'] for c in own} == set(executables)
    assert module_constant('PACKAGE') == PACKAGE


def test_reads_only_files_that_setup_py_installs():
    _, data_files = console_script_names()
    installed = {f'{Path(dest).name}/{Path(src).name}' for dest, sources in data_files
                 for src in sources}
    text = LAUNCH_FILE.read_text(encoding='utf-8')
    for folder, name in re.findall(r"share / '(\w+)' / '([\w.]+)'", text):
        assert f'{folder}/{name}' in installed, f'{folder}/{name} is not in data_files'
    assert f'launch/{LAUNCH_FILE.name}' in installed


HAVE_LAUNCH_ROS = importlib.util.find_spec('launch_ros') is not None
NO_LAUNCH_ROS = ('launch_ros is not importable (it is not on PyPI: the PyPI install path has '
                 'no ros2 launch); the static and the recorded checks cover the file')


@pytest.mark.skipif(not HAVE_LAUNCH_ROS, reason=NO_LAUNCH_ROS)
def test_launch_description_builds():
    from launch.actions import DeclareLaunchArgument

    module = runpy.run_path(str(LAUNCH_FILE))
    description = module['generate_launch_description']()
    declared = {e.name for e in description.entities if isinstance(e, DeclareLaunchArgument)}
    assert declared == {a[0] for a in module_constant('ARGUMENTS')}


# ---------------------------------------------------------------- the file's decisions, recorded
#
# launch and launch_ros replaced by recorders: every class the launch file uses records its
# arguments, so that generate_launch_description() runs for real (its ament index look-ups
# included) and what it built can be inspected. Used everywhere, launch_ros installed or not.

LAUNCH_MODULES = ('launch', 'launch_ros')


class Recorded:
    """An action, substitution or condition of launch: its arguments, nothing else."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args = args
        self.kwargs = kwargs

    def __repr__(self) -> str:
        return f'{type(self).__name__}{self.args}{self.kwargs}'


class RecordedLaunchConfiguration(Recorded):
    """``LaunchConfiguration(name)``; ``perform`` does what launch's does: look the name up."""

    def perform(self, context: Any) -> str:
        return context.launch_configurations[self.args[0]]


class RecorderModule(ModuleType):
    """A module of launch or launch_ros whose every name is a Recorded class of that name."""

    def __getattr__(self, name: str) -> type:
        if name.startswith('__'):
            raise AttributeError(name)
        base = RecordedLaunchConfiguration if name == 'LaunchConfiguration' else Recorded
        cls = type(name, (base,), {})
        setattr(self, name, cls)
        return cls


def recorder_modules() -> dict[str, ModuleType]:
    """Return a RecorderModule for each launch/launch_ros module the file imports (and parents)."""
    names: set[str] = set()
    for node in ast.walk(launch_tree()):
        if isinstance(node, ast.ImportFrom) and node.module:
            module = node.module
        elif isinstance(node, ast.Import):
            module = node.names[0].name
        else:
            continue
        if module.partition('.')[0] in LAUNCH_MODULES:
            parts = module.split('.')
            names.update('.'.join(parts[:i]) for i in range(1, len(parts) + 1))
    return {name: RecorderModule(name) for name in names}


def recorded_entities(root: Any) -> Iterator[Recorded]:
    """Every Recorded object reachable from ``root`` through arguments and lists."""
    if isinstance(root, Recorded):
        yield root
        for value in (*root.args, *root.kwargs.values()):
            yield from recorded_entities(value)
    elif isinstance(root, list | tuple):
        for value in root:
            yield from recorded_entities(value)


def by_kind(entities: list[Recorded], kind: str) -> list[Recorded]:
    return [e for e in entities if type(e).__name__ == kind]


def configuration_name(value: Any) -> str | None:
    return value.args[0] if type(value).__name__ == 'LaunchConfiguration' else None


def fake_package(prefix: Path, package: str, executable: str | None = None, *,
                 mode: int = 0o755, body: str = '#!/bin/sh\nexit 0\n') -> Path:
    """Put ``package`` (its ament index marker, and ``executable`` if given) into ``prefix``."""
    index = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
    index.mkdir(parents=True, exist_ok=True)
    (index / package).write_text('', encoding='utf-8')
    if executable is not None:
        lib = prefix / 'lib' / package
        lib.mkdir(parents=True, exist_ok=True)
        (lib / executable).write_text(body, encoding='utf-8')
        (lib / executable).chmod(mode)
    return prefix


def only_prefixes(monkeypatch: pytest.MonkeyPatch, *prefixes: Path) -> None:
    """Make AMENT_PREFIX_PATH ``prefixes`` and this package's own prefix, nothing else.

    Only for look-ups in this process: the launch file needs this package's share directory,
    and every other package is then exactly as installed as ``prefixes`` make it.
    """
    own = get_package_prefix(PACKAGE)
    monkeypatch.setenv('AMENT_PREFIX_PATH', os.pathsep.join([*map(str, prefixes), own]))


#: OpaqueFunctions of the launch file that build actions at launch time from the arguments
#: (and do nothing else): run with the default arguments when the file's decisions are recorded.
BUILDERS = ('state_publisher_of_the_vehicle', 'sim_node_of_the_world',
            'controllers_of_the_fleet')


def expanded(entities: list[Recorded], configurations: dict[str, str] | None = None
             ) -> list[Recorded]:
    """``entities`` plus what the launch-time builders among them return (default arguments)."""
    share = Path(get_package_share_directory(PACKAGE))
    context = Context({'vehicle': str(share / 'config' / 'monowheel.yaml'), 'namespace': '',
                       'fleet': '', 'controller': str(share / 'config' / 'controller.yaml'),
                       **(configurations or {})})
    more: list[Recorded] = []
    for e in by_kind(entities, 'OpaqueFunction'):
        function = e.kwargs.get('function')
        if getattr(function, '__name__', '') in BUILDERS:
            more += recorded_entities(function(context))
    return entities + more


def build_recorded(configurations: dict[str, str] | None = None) -> list[Recorded]:
    """Run generate_launch_description() with launch recorded; every entity it built."""
    with mock.patch.dict(sys.modules, recorder_modules()):
        namespace = runpy.run_path(str(LAUNCH_FILE))
        description = namespace['generate_launch_description']()
        return expanded(list(recorded_entities(description)), configurations)


@pytest.fixture
def own_prefix() -> str:
    try:
        return get_package_prefix(PACKAGE)
    except PackageNotFoundError:
        if os.environ.get('MONOWHEEL_DISTRO'):
            raise  # scripts/test puts the venv on AMENT_PREFIX_PATH
        pytest.skip(f'{PACKAGE} is not in the ament index (the launch file looks up its share)')


OPTIONAL = [('description', 'robot_state_publisher', 'robot_state_publisher'),
            ('rviz', 'rviz2', 'rviz2')]


@pytest.mark.parametrize(('argument', 'package', 'executable'), OPTIONAL)
def test_starts_another_package_s_node_where_the_ament_index_has_it(
        tmp_path, monkeypatch, own_prefix, argument, package, executable):
    only_prefixes(monkeypatch, fake_package(tmp_path, package, executable))
    entities = build_recorded()
    nodes = [n for n in by_kind(entities, 'Node') if n.kwargs.get('package') == package]
    assert len(nodes) == 1, nodes
    assert nodes[0].kwargs['executable'] == executable
    assert configuration_name(nodes[0].kwargs['condition'].args[0]) == argument
    assert not [e for e in by_kind(entities, 'LogInfo') if package in e.kwargs['msg']]


@pytest.mark.parametrize(('argument', 'package', 'executable'), OPTIONAL)
@pytest.mark.parametrize('installed', ['no package', 'no executable', 'not executable'])
def test_skips_another_package_s_node_with_a_line_saying_why(
        tmp_path, monkeypatch, own_prefix, argument, package, executable, installed):
    if installed == 'no executable':
        fake_package(tmp_path, package)
    elif installed == 'not executable':
        fake_package(tmp_path, package, executable, mode=0o644)
    only_prefixes(monkeypatch, tmp_path)
    entities = build_recorded()
    assert not [n for n in by_kind(entities, 'Node') if n.kwargs.get('package') == package]
    lines = [e for e in by_kind(entities, 'LogInfo') if f"'{package}'" in e.kwargs['msg']]
    assert len(lines) == 1, by_kind(entities, 'LogInfo')
    msg = lines[0].kwargs['msg']
    assert msg.startswith(f'{argument}:=true, but '), msg
    if installed == 'no package':
        assert f"package '{package}' not found in the ament index" in msg
    else:
        assert f"package '{package}' has no executable '{executable}' in " in msg
    assert '\n' not in msg
    assert configuration_name(lines[0].kwargs['condition'].args[0]) == argument


def fake_ros2(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / 'ros2').write_text('#!/bin/sh\nexit 0\n', encoding='utf-8')
    (folder / 'ros2').chmod(0o755)
    return folder


@pytest.mark.parametrize(('ros2', 'ros2bag', 'why'), [
    (True, True, None),
    (False, True, "no 'ros2' command on PATH"),
    (True, False, "package 'ros2bag' not found in the ament index"),
])
def test_records_only_where_ros2_bag_is_installed(tmp_path, monkeypatch, own_prefix, ros2,
                                                   ros2bag, why):
    bin_dir = fake_ros2(tmp_path / 'bin') if ros2 else tmp_path / 'empty'
    monkeypatch.setenv('PATH', str(bin_dir))
    only_prefixes(monkeypatch, fake_package(tmp_path / 'prefix', 'ros2bag') if ros2bag
                  else tmp_path / 'prefix')
    entities = build_recorded()
    records = [e for e in by_kind(entities, 'ExecuteProcess') if 'bag' in e.kwargs['cmd']]
    lines = [e for e in by_kind(entities, 'LogInfo') if e.kwargs['msg'].startswith('record:=')]
    if why is None:
        assert len(records) == 1 and not lines
        assert records[0].kwargs['cmd'][:3] == ['ros2', 'bag', 'record']
    else:
        assert not records
        assert len(lines) == 1 and why in lines[0].kwargs['msg'], lines
        assert configuration_name(lines[0].kwargs['condition'].args[0]) == 'record'


def test_every_process_ends_the_launch_when_it_exits(tmp_path, monkeypatch, own_prefix):
    only_prefixes(monkeypatch, fake_package(tmp_path, 'robot_state_publisher',
                                            'robot_state_publisher'),
                  fake_package(tmp_path, 'rviz2', 'rviz2'), fake_package(tmp_path, 'ros2bag'))
    monkeypatch.setenv('PATH', f'{fake_ros2(tmp_path / "bin")}{os.pathsep}{os.environ["PATH"]}')
    with mock.patch.dict(sys.modules, recorder_modules()):
        namespace = runpy.run_path(str(LAUNCH_FILE))
        entities = expanded(list(recorded_entities(
            namespace['generate_launch_description']())))
    processes = by_kind(entities, 'Node') + by_kind(entities, 'ExecuteProcess')
    assert len(processes) == 6, processes  # 3 of this package, state publisher, RViz, record
    for process in processes:
        assert process.kwargs.get('on_exit') is namespace['end_launch'], process


class Event:
    def __init__(self, name: str, returncode: int) -> None:
        self.process_name = name
        self.returncode = returncode


class Context:
    def __init__(self, configurations: dict[str, str] | None = None, *,
                 is_shutdown: bool = False) -> None:
        self.is_shutdown = is_shutdown
        self.launch_configurations = configurations or {}


def test_end_launch_fails_the_launch_on_a_non_zero_status():
    with mock.patch.dict(sys.modules, recorder_modules()):
        end_launch = runpy.run_path(str(LAUNCH_FILE))['end_launch']
        with pytest.raises(RuntimeError) as info:
            end_launch(Event('sim_node-1', 2), Context())
        assert str(info.value) == 'sim_node-1 exited with status 2: ending the launch'
        actions = end_launch(Event('rviz2-4', 0), Context())
        assert [type(a).__name__ for a in actions] == ['Shutdown']
        assert actions[0].kwargs == {'reason': 'rviz2-4 exited'}
        assert end_launch(Event('controller_node-2', -2), Context(is_shutdown=True)) is None


GOOD_ARGUMENTS = {'teleop': 'false', 'record': 'False', 'description': 'true', 'rviz': '1',
                  'use_sim_time': 'TRUE', 'namespace': '', 'fleet': ''}


def test_a_missing_parameter_file_stops_the_launch_before_anything_starts(tmp_path):
    from monowheel_sim.config import render_parameter_file

    existing = tmp_path / 'vehicle.yaml'
    existing.write_text(render_parameter_file(), encoding='utf-8')
    good = {'vehicle': str(existing), 'controller': str(existing), **GOOD_ARGUMENTS}
    with mock.patch.dict(sys.modules, recorder_modules()):
        namespace = runpy.run_path(str(LAUNCH_FILE))
    check_arguments = namespace['check_arguments']
    check_arguments(Context(good))
    for name in ('vehicle', 'controller'):
        with pytest.raises(RuntimeError, match=re.escape(f"{name}:='typo.yaml' is not a file")):
            check_arguments(Context({**good, name: 'typo.yaml'}))
    for value in ('', str(tmp_path)):  # nothing, or a folder
        with pytest.raises(RuntimeError, match=re.escape(f"vehicle:={value!r} is not a file")):
            check_arguments(Context({**good, 'vehicle': value}))


@pytest.mark.parametrize(('name', 'value'), [
    ('rviz', 'yes'), ('description', ''), ('teleop', 'on'), ('record', 'truee'),
    ('use_sim_time', 'maybe'), ('use_sim_time', '1'),  # 1 would become an integer parameter
])
def test_a_switch_that_is_not_true_or_false_stops_the_launch_before_anything_starts(
        tmp_path, name, value):
    existing = tmp_path / 'vehicle.yaml'
    existing.write_text('{}\n', encoding='utf-8')
    arguments = {'vehicle': str(existing), 'controller': str(existing), **GOOD_ARGUMENTS}
    with mock.patch.dict(sys.modules, recorder_modules()):
        check_arguments = runpy.run_path(str(LAUNCH_FILE))['check_arguments']
    with pytest.raises(RuntimeError, match=re.escape(f'{name}:={value!r} must be true or false')):
        check_arguments(Context({**arguments, name: value}))


def test_the_check_runs_before_any_node_and_the_controller_gets_the_vehicle(
        tmp_path, monkeypatch, own_prefix):
    only_prefixes(monkeypatch, tmp_path)
    with mock.patch.dict(sys.modules, recorder_modules()):
        namespace = runpy.run_path(str(LAUNCH_FILE))
        description = namespace['generate_launch_description']()
    top = description.args[0]
    kinds = [type(e).__name__ for e in top]
    first_group = kinds.index('GroupAction')
    checks = [i for i, e in enumerate(top) if type(e).__name__ == 'OpaqueFunction'
              and e.kwargs.get('function') is namespace['check_arguments']]
    assert checks and checks[0] < first_group, kinds
    controller = [n for n in by_kind(list(recorded_entities(description)), 'Node')
                  if n.kwargs.get('executable') == 'controller_node']
    files = [configuration_name(p) for p in controller[0].kwargs['parameters']]
    assert files[:2] == ['vehicle', 'controller'], files


# ---------------------------------------------------------------- the file run, where launch is

DOMAIN = domain_id_for(__name__)
#: What ros2launch's launch_a_launch_file does with ``ros2 launch <file> <name>:=<value> ...``.
LAUNCH_DRIVER = '''
import sys
from launch import LaunchService
from launch.actions import IncludeLaunchDescription
from launch.launch_description_sources import AnyLaunchDescriptionSource
path, *arguments = sys.argv[1:]
service = LaunchService(argv=arguments, noninteractive=True)
service.include_launch_description(IncludeLaunchDescription(
    AnyLaunchDescriptionSource(path),
    launch_arguments=[tuple(a.split(':=', 1)) for a in arguments]))
sys.exit(service.run())
'''
#: A stand-in robot_state_publisher: records its command line, ends on SIGINT, or with status 0
#: once the file ``<its record>.exit`` exists.
FAKE_NODE = '''#!{python}
import json, os, signal, sys, time
record = {record!r}
with open(record + '.tmp', 'w') as f:
    json.dump(sys.argv, f)
os.replace(record + '.tmp', record)
signal.signal(signal.SIGINT, lambda *_: sys.exit(0))
while not os.path.exists(record + '.exit'):
    time.sleep(0.05)
'''

needs_launch = pytest.mark.skipif(not HAVE_LAUNCH_ROS, reason=NO_LAUNCH_ROS)


def token_processes(token: str) -> list[str]:
    """Return the processes (pid, command line) whose environment has MW_LAUNCH_TEST=``token``."""
    found = []
    for proc in Path('/proc').iterdir():
        try:
            environ = (proc / 'environ').read_bytes().split(b'\0')
            if f'MW_LAUNCH_TEST={token}'.encode() in environ:
                found.append(f'{proc.name} {(proc / "cmdline").read_bytes()!r}')
        except OSError:  # gone, or not ours to read
            continue
    return found


class Launch:
    """``ros2 launch`` of the installed sim.launch.py with ``arguments``, in a child process.

    Every process it starts carries a token in its environment, so that :meth:`leftovers` finds
    any that outlives the launch. ``prefix`` goes first on AMENT_PREFIX_PATH.
    """

    def __init__(self, tmp_path: Path, *arguments: str, prefix: Path | None = None) -> None:
        matches = share_file(PACKAGE, LAUNCH_FILE.name)
        assert len(matches) == 1, matches
        self.token = uuid.uuid4().hex
        env = ros_env(DOMAIN)
        env['MW_LAUNCH_TEST'] = self.token
        env['ROS_LOG_DIR'] = str(tmp_path / 'ros_log')
        if prefix is not None:
            env['AMENT_PREFIX_PATH'] = os.pathsep.join(
                filter(None, [str(prefix), env.get('AMENT_PREFIX_PATH')]))
        self.log = tmp_path / f'launch-{self.token[:8]}.log'
        self._out = self.log.open('wb')
        self.proc = subprocess.Popen(
            [sys.executable, '-c', LAUNCH_DRIVER, str(matches[0]), *arguments], cwd=tmp_path,
            env=env, stdout=self._out, stderr=subprocess.STDOUT, start_new_session=True)

    @property
    def output(self) -> str:
        return self.log.read_text(errors='replace')

    def wait_for_output(self, text: str) -> None:
        wait_until(lambda: text in self.output or self.proc.poll() is not None, TIMEOUT,
                   f'{text!r} in the launch output')
        assert text in self.output, self.output

    def wait(self, timeout: float = TIMEOUT) -> int:
        """Wait for the launch to end by itself; its exit status."""
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            pytest.fail(f'the launch did not end within {timeout:g} s:\n{self.output}')

    def interrupt(self) -> int:
        """Ctrl-C (SIGINT to the launch process), then wait; its exit status."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        return self.wait()

    def leftovers(self) -> list[str]:
        """Return the processes of the launch still running a moment after it ended."""
        end = time.monotonic() + 5.0
        while (left := token_processes(self.token)) and time.monotonic() < end:
            time.sleep(0.1)
        return left

    def close(self) -> None:
        """Stop whatever is left (the launch, orphans), so that a failed test leaks nothing."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(TIMEOUT)
        for line in token_processes(self.token):
            with contextlib.suppress(ProcessLookupError):
                os.kill(int(line.split()[0]), signal.SIGKILL)
        self._out.close()


@pytest.fixture
def launches(tmp_path: Path) -> Iterator[list[Launch]]:
    started: list[Launch] = []
    yield started
    for launch in started:
        launch.close()


@pytest.fixture(scope='module')
def probe() -> Iterator[Probe]:
    p = Probe(DOMAIN, 'launch_probe')
    yield p
    p.close()


def installed_config(name: str) -> str:
    from ament_index_python.packages import get_package_share_directory
    return (Path(get_package_share_directory(PACKAGE)) / 'config' / name).read_text(
        encoding='utf-8')


def edited_vehicle(tmp_path: Path, name: str, parameter: str, value: str,
                   section: str | None = None) -> Path:
    """Copy the package's config/monowheel.yaml and edit it, as a user does for a vehicle.

    ``parameter`` gets ``value``; ``section`` replaces the file's node key if given.
    """
    text, count = re.subn(rf'^(\s+{parameter}:\s*)\S+', rf'\g<1>{value}',
                          installed_config('monowheel.yaml'), count=1, flags=re.MULTILINE)
    assert count == 1, f'config/monowheel.yaml has no line for {parameter}'
    if section is not None:
        text, count = re.subn(r'^[^\s#][^:]*:\s*$', f'{section}:', text, count=1,
                              flags=re.MULTILINE)
        assert count == 1, 'config/monowheel.yaml has no node section'
    path = tmp_path / name
    path.write_text(text, encoding='utf-8')
    return path


def double_parameter(probe: Probe, node: str, name: str) -> float:
    (value,) = probe.get_parameters(node, [name])
    return value.double_value


def default_body_mass() -> float:
    loaded = yaml.safe_load(installed_config('monowheel.yaml'))
    (mass,) = [section['ros__parameters']['body_mass'] for section in loaded.values()
               if 'body_mass' in section['ros__parameters']]
    return float(mass)


@needs_launch
def test_launch_in_a_namespace_runs_the_vehicle_file_it_is_given(tmp_path, launches, probe):
    # ros2 launch monowheel_sim sim.launch.py namespace:=mw1 vehicle:=my_vehicle.yaml, with
    # my_vehicle.yaml a copy of the package's file with one value changed.
    mass = default_body_mass() + 17.0
    vehicle = edited_vehicle(tmp_path, 'my_vehicle.yaml', 'body_mass', f'{mass}')
    launch = Launch(tmp_path, 'namespace:=mw1', f'vehicle:={vehicle.name}', 'description:=false')
    launches.append(launch)
    assert double_parameter(probe, '/mw1/sim_node', 'body_mass') == mass, launch.output
    assert launch.interrupt() == 0, launch.output
    assert launch.leftovers() == []


@needs_launch
def test_launch_gives_a_shared_vehicle_section_to_both_nodes(tmp_path, launches, probe):
    # docs/control.md: "a file with a /**: section serves both nodes".
    mass = default_body_mass() + 23.0
    vehicle = edited_vehicle(tmp_path, 'shared.yaml', 'body_mass', f'{mass}', section='/**')
    launch = Launch(tmp_path, 'namespace:=mw2', f'vehicle:={vehicle}', 'description:=false')
    launches.append(launch)
    assert double_parameter(probe, '/mw2/sim_node', 'body_mass') == mass, launch.output
    assert double_parameter(probe, '/mw2/controller_node', 'body_mass') == mass, launch.output
    assert launch.interrupt() == 0, launch.output
    assert launch.leftovers() == []


@needs_launch
def test_launch_ends_with_sim_node_s_failure_and_leaves_nothing_running(tmp_path, launches):
    vehicle = edited_vehicle(tmp_path, 'bad.yaml', 'wheel_radius', '-1.0')
    launch = Launch(tmp_path, f'vehicle:={vehicle}', 'description:=false')
    launches.append(launch)
    assert launch.wait() == 1, launch.output
    # Both nodes are given the vehicle file, and refuse it: whichever exits first ends the launch.
    assert re.search(r'(sim_node-1|controller_node-2) exited with status 2: ending the launch',
                     launch.output), launch.output
    assert 'wheel_radius' in launch.output
    assert launch.leftovers() == []


@needs_launch
def test_launch_with_the_description_refuses_a_bad_vehicle_before_starting_anything(
        tmp_path, launches):
    vehicle = edited_vehicle(tmp_path, 'bad.yaml', 'wheel_radius', '-1.0')
    launch = Launch(tmp_path, f'vehicle:={vehicle}')  # description:=true, the default
    launches.append(launch)
    assert launch.wait() == 1, launch.output
    assert 'wheel_radius: must be >= 0.001 m, got -1.0' in launch.output, launch.output
    assert 'process started' not in launch.output, launch.output
    assert launch.leftovers() == []


@needs_launch
def test_launch_refuses_a_missing_vehicle_file_before_starting_anything(tmp_path, launches):
    launch = Launch(tmp_path, 'vehicle:=no_such_vehicle.yaml')
    launches.append(launch)
    assert launch.wait() == 1, launch.output
    assert "vehicle:='no_such_vehicle.yaml' is not a file" in launch.output, launch.output
    assert 'process started' not in launch.output, launch.output
    assert launch.leftovers() == []


@needs_launch
def test_launch_refuses_a_switch_that_is_not_true_or_false_before_starting_anything(
        tmp_path, launches):
    # rviz is evaluated after sim_node and controller_node have been started: an error there
    # used to leave them running.
    launch = Launch(tmp_path, 'rviz:=yes')
    launches.append(launch)
    assert launch.wait() == 1, launch.output
    assert "rviz:='yes' must be true or false" in launch.output, launch.output
    assert 'process started' not in launch.output, launch.output
    assert launch.leftovers() == []


@needs_launch
def test_launch_starts_an_installed_state_publisher_skips_a_missing_rviz_and_ends_with_them(
        tmp_path, launches):
    prefix = tmp_path / 'prefix'
    record = tmp_path / 'state_publisher_argv.json'
    fake_package(prefix, 'robot_state_publisher', 'robot_state_publisher',
                 body=FAKE_NODE.format(python=sys.executable, record=str(record)))
    fake_package(prefix, 'rviz2')  # found in the index, but without its executable
    launch = Launch(tmp_path, 'rviz:=true', prefix=prefix)
    launches.append(launch)
    launch.wait_for_output(
        "rviz:=true, but RViz is not started: package 'rviz2' has no executable 'rviz2' in "
        f'{prefix / "lib" / "rviz2"}')
    wait_until(record.exists, TIMEOUT, 'the state publisher to start')
    argv = json.loads(record.read_text(encoding='utf-8'))
    params = {}
    for i, arg in enumerate(argv[:-1]):
        if arg == '--params-file':
            for section in yaml.safe_load(Path(argv[i + 1]).read_text()).values():
                params.update(section['ros__parameters'])
    from monowheel_sim.config import load_vehicle
    from monowheel_sim.config.description import render_urdf

    # The default vehicle file's URDF: urdf/monowheel.urdf but for the comment naming the file.
    vehicle = Path(get_package_share_directory(PACKAGE)) / 'config' / 'monowheel.yaml'
    urdf = render_urdf(load_vehicle(vehicle), source=str(vehicle))
    assert params.get('robot_description') == urdf
    body = (ROOT / 'urdf' / 'monowheel.urdf').read_text(encoding='utf-8').split('-->', 1)[1]
    assert urdf.split('-->', 1)[1] == body
    assert params.get('use_sim_time') is True
    for name in ('sim_node-1', 'controller_node-2'):  # launch's own line for each process
        launch.wait_for_output(f'[{name}]: process started with pid')
    (tmp_path / 'state_publisher_argv.json.exit').touch()  # the state publisher ends (status 0)
    assert launch.wait() == 0, launch.output
    assert launch.leftovers() == []


def test_the_robot_description_is_the_vehicle_file_s(tmp_path, monkeypatch, own_prefix):
    # The URDF robot_state_publisher gets is rendered from the vehicle file, read as sim_node
    # in the launch's namespace reads it: a bigger wheel in /mw1's section shows in RViz.
    from monowheel_sim.config import load_vehicle, render_parameter_file
    from monowheel_sim.config.description import render_urdf
    from monowheel_sim.model import MonowheelParams

    only_prefixes(monkeypatch, fake_package(tmp_path, 'robot_state_publisher',
                                            'robot_state_publisher'))
    big = MonowheelParams(wheel_radius=0.9)
    path = tmp_path / 'mine.yaml'
    path.write_text(render_parameter_file(big, vehicle_section='/mw1/sim_node',
                                          node_name='/mw1/sim_node'), encoding='utf-8')

    def description(namespace):
        entities = build_recorded({'vehicle': str(path), 'namespace': namespace})
        (node,) = [n for n in by_kind(entities, 'Node')
                   if n.kwargs.get('package') == 'robot_state_publisher']
        return node.kwargs['parameters'][0]['robot_description']

    urdf = description('mw1')
    assert urdf == render_urdf(load_vehicle(path, '/mw1/sim_node'), source=str(path))
    assert '<cylinder radius="0.9"' in urdf and str(path) in urdf
    assert urdf != (ROOT / 'urdf' / 'monowheel.urdf').read_text(encoding='utf-8')
    with pytest.raises(RuntimeError, match=r'mine\.yaml') as err:
        description('other')  # the file gives /other/sim_node nothing
    assert '\n' not in str(err.value)
    # The check before anything starts reads it too, so the launch ends before any node.
    with mock.patch.dict(sys.modules, recorder_modules()):
        check = runpy.run_path(str(LAUNCH_FILE))['check_arguments']
        arguments = {'vehicle': str(path), 'controller': str(path), 'teleop': 'false',
                     'record': 'false', 'rviz': 'false', 'use_sim_time': 'true', 'fleet': ''}
        check(Context({**arguments, 'description': 'false', 'namespace': 'other'}))
        with pytest.raises(RuntimeError, match=r'no section for node /other/sim_node'):
            check(Context({**arguments, 'description': 'true', 'namespace': 'other'}))
        check(Context({**arguments, 'description': 'true', 'namespace': 'mw1'}))


def test_a_fleet_is_one_world_with_a_controller_and_a_description_per_vehicle(
        tmp_path, monkeypatch, own_prefix):
    # fleet:= becomes sim_node's vehicles (one world, one /clock); each vehicle of it gets
    # its controller_node and robot_state_publisher (with its URDF) in its namespace.
    from monowheel_sim.config import load_vehicle, render_parameter_file
    from monowheel_sim.config.description import render_urdf
    from monowheel_sim.model import MonowheelParams

    only_prefixes(monkeypatch, fake_package(tmp_path, 'robot_state_publisher',
                                            'robot_state_publisher'))
    files = {}
    for name, radius in (('b', 0.8), ('c', 0.9)):
        files[name] = tmp_path / f'{name}.yaml'
        files[name].write_text(render_parameter_file(MonowheelParams(wheel_radius=radius)),
                               encoding='utf-8')
    fleet = f'/mw2={files["b"]}, /mw3={files["c"]}'
    entities = build_recorded({'fleet': fleet, 'description': 'true'})
    sims = [n for n in by_kind(entities, 'Node') if n.kwargs.get('executable') == 'sim_node']
    assert len(sims) == 1
    assert sims[0].kwargs['parameters'][1] == {
        'vehicles': [f'/mw2={files["b"]}', f'/mw3={files["c"]}']}
    groups = [g for g in by_kind(entities, 'GroupAction')
              if by_kind(list(recorded_entities(g)), 'PushRosNamespace')
              and by_kind(list(recorded_entities(g)), 'PushRosNamespace')[0].args[0]
              in ('/mw2', '/mw3')]
    assert len(groups) == 2
    for group, (ns, name) in zip(groups, (('/mw2', 'b'), ('/mw3', 'c')), strict=True):
        inner = list(recorded_entities(group))
        assert by_kind(inner, 'PushRosNamespace')[0].args[0] == ns
        assert [r.args for r in by_kind(inner, 'SetRemap')] == [('/tf', 'tf'),
                                                               ('/tf_static', 'tf_static')]
        controller, = [n for n in by_kind(inner, 'Node')
                       if n.kwargs.get('executable') == 'controller_node']
        assert controller.kwargs['parameters'][0] == str(files[name])
        publisher, = [n for n in by_kind(inner, 'Node')
                      if n.kwargs.get('package') == 'robot_state_publisher']
        urdf = publisher.kwargs['parameters'][0]['robot_description']
        assert urdf == render_urdf(load_vehicle(files[name], f'{ns}/sim_node'),
                                   source=str(files[name]))
    # Without a fleet, sim_node has its vehicle file alone.
    sims = [n for n in by_kind(build_recorded(), 'Node')
            if n.kwargs.get('executable') == 'sim_node']
    assert len(sims[0].kwargs['parameters']) == 1
    # A bad entry or a missing file ends the launch before anything starts, in one line.
    with mock.patch.dict(sys.modules, recorder_modules()):
        check = runpy.run_path(str(LAUNCH_FILE))['check_arguments']
    arguments = {'vehicle': str(files['b']), 'controller': str(files['b']), **GOOD_ARGUMENTS}
    check(Context({**arguments, 'fleet': fleet}))
    for bad, words in (('mw2=x.yaml', "'mw2' is not a namespace"),
                       (f'/mw2={tmp_path / "none.yaml"}', 'none.yaml'),
                       (f'/mw2={files["b"]} /mw2={files["c"]}', '/mw2 is given twice')):
        with pytest.raises(RuntimeError, match=re.escape(words)) as err:
            check(Context({**arguments, 'fleet': bad}))
        assert '\n' not in str(err.value)
