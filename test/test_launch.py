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
"""launch/sim.launch.py: its arguments and the executables it starts.

launch and launch_ros are not on PyPI, so on the PyPI install path only the static checks run
(the file parsed with ast: arguments declared, executables of this package present in setup.py,
files it reads installed by setup.py); where launch_ros imports (a ROS install, e.g. under
``colcon test``), the launch description is also built and inspected.
"""

import ast
import importlib.util
from pathlib import Path
import re
import runpy
from unittest import mock

import pytest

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


def console_script_names() -> set[str]:
    captured = {}
    with mock.patch('setuptools.setup', lambda **kwargs: captured.update(kwargs)), \
            pytest.MonkeyPatch.context() as patch:
        patch.chdir(ROOT)
        runpy.run_path(str(ROOT / 'setup.py'), run_name='__main__')
    entries = captured['entry_points']['console_scripts']
    return {re.split(r'\s*=\s*', e.strip())[0] for e in entries}, captured['data_files']


def node_calls() -> list[dict[str, object]]:
    """Keyword arguments (literal ones) of every ``Node(...)`` call in the launch file."""
    calls = []
    for node in ast.walk(launch_tree()):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'Node':
            kwargs = {}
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
                 'no ros2 launch); the static checks above cover the file')


@pytest.mark.skipif(not HAVE_LAUNCH_ROS, reason=NO_LAUNCH_ROS)
def test_launch_description_builds():
    from launch.actions import DeclareLaunchArgument

    module = runpy.run_path(str(LAUNCH_FILE))
    description = module['generate_launch_description']()
    declared = {e.name for e in description.entities if isinstance(e, DeclareLaunchArgument)}
    assert declared == {a[0] for a in module_constant('ARGUMENTS')}
