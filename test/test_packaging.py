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
"""Checks of the packaging: package.xml, setup.py, setup.cfg and requirements/*.txt agree.

These run without starting rclpy; they import the modules named by console_scripts entries.
"""

import ast
import configparser
import functools
import importlib
import importlib.metadata
import os
from pathlib import Path
import re
import runpy
import sys
from unittest import mock
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = 'monowheel_sim'

# Top-level Python module -> rosdep key that provides it. An import of a module missing here
# fails test_*_imports_are_declared: add the module with its rosdep key (and that key to
# package.xml and ROSDEP_TO_PYPI below).
MODULE_TO_ROSDEP = {
    'rclpy': 'rclpy',
    'std_msgs': 'std_msgs',
    'geometry_msgs': 'geometry_msgs',
    'sensor_msgs': 'sensor_msgs',
    'nav_msgs': 'nav_msgs',
    'rosgraph_msgs': 'rosgraph_msgs',
    'std_srvs': 'std_srvs',
    'diagnostic_msgs': 'diagnostic_msgs',
    'visualization_msgs': 'visualization_msgs',
    'builtin_interfaces': 'builtin_interfaces',
    'rcl_interfaces': 'rcl_interfaces',
    'ament_index_python': 'ament_index_python',
    'tf2_msgs': 'tf2_msgs',
    'launch': 'launch',
    'launch_ros': 'launch_ros',
    'numpy': 'python3-numpy',
    'scipy': 'python3-scipy',
    'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib',
    'PIL': 'python3-pil',  # Pillow: plot --animate writes GIFs through matplotlib's PillowWriter
    'control': 'python3-control-pip',  # python-control (the [control] extra)
    'gymnasium': 'python3-gymnasium-pip',  # the [gym] extra
    'dask': 'python3-distributed-pip',  # Dask distributed (the [dask] extra)
    'rosbags': 'python3-rosbags-pip',
    'mcap': 'python3-mcap-pip',
    'mcap_ros2': 'python3-mcap-ros2-support-pip',  # the schema test of test_demo
    'numba': 'python3-numba',
    'llvmlite': 'python3-numba',  # numba's compiler back end, installed with it
    'sympy': 'python3-sympy',
    'pytest': 'python3-pytest',
    'lxml': 'python3-lxml',
    'catkin_pkg': 'python3-catkin-pkg',
    'ament_copyright': 'ament_copyright',
    'ament_flake8': 'ament_flake8',
    'ament_pep257': 'ament_pep257',
    'ament_xmllint': 'ament_xmllint',
}

# rosdep key -> distribution in requirements/<distro>.txt (the PyPI install path); None for keys
# with no PyPI counterpart there (tf2_msgs, launch, RViz, ros2 bag and the ament linters come
# with a ROS install only).
ROSDEP_TO_PYPI = {
    'rclpy': 'ros-rclpy',
    'std_msgs': 'ros-std-msgs',
    'geometry_msgs': 'ros-geometry-msgs',
    'sensor_msgs': 'ros-sensor-msgs',
    'nav_msgs': 'ros-nav-msgs',
    'rosgraph_msgs': 'ros-rosgraph-msgs',
    'std_srvs': 'ros-std-srvs',
    'diagnostic_msgs': 'ros-diagnostic-msgs',
    'visualization_msgs': 'ros-visualization-msgs',
    'builtin_interfaces': 'ros-builtin-interfaces',
    'rcl_interfaces': 'ros-rcl-interfaces',
    'ament_index_python': 'ros-ament-index-python',
    'python3-numpy': 'numpy',
    'python3-scipy': 'scipy',
    'python3-yaml': 'pyyaml',
    'python3-matplotlib': 'matplotlib',
    'python3-pil': 'pillow',
    'python3-control-pip': 'control',
    'python3-gymnasium-pip': 'gymnasium',
    'python3-distributed-pip': 'distributed',
    'python3-rosbags-pip': 'rosbags',
    'python3-mcap-pip': 'mcap',
    'python3-mcap-ros2-support-pip': 'mcap-ros2-support',
    'python3-numba': 'numba',
    'python3-sympy': 'sympy',
    'python3-pytest': 'pytest',
    'python3-lxml': 'lxml',
    'python3-catkin-pkg': 'catkin-pkg',
    'python3-colcon-common-extensions': 'colcon-common-extensions',
    'tf2_msgs': None,
    'launch': None,
    'launch_ros': None,
    'robot_state_publisher': None,
    'rviz2': None,
    'ros2bag': None,
    'rosbag2_storage_mcap': None,
    'ament_copyright': None,
    'ament_flake8': None,
    'ament_pep257': None,
    'ament_xmllint': None,
}
DISTROS = ('kilted', 'jazzy')

SCRIPT_DIR = '$base/lib/' + PACKAGE


@functools.cache
def package_xml() -> ET.Element:
    return ET.parse(ROOT / 'package.xml').getroot()


def depends(*tags: str) -> set[str]:
    return {element.text.strip() for tag in tags for element in package_xml().iter(tag)}


@functools.cache
def setup_kwargs() -> dict:
    """Run setup.py with setuptools.setup replaced, and return the arguments it was given."""
    captured = {}
    with (
        pytest.MonkeyPatch.context() as patch,
        mock.patch('setuptools.setup', lambda **kwargs: captured.update(kwargs)),
    ):
        patch.chdir(ROOT)  # setup.py globs relative paths, as colcon and pip run it
        runpy.run_path(str(ROOT / 'setup.py'), run_name='__main__')
    return captured


def console_scripts() -> list[str]:
    return list(setup_kwargs()['entry_points']['console_scripts'])


def imported_modules(path: Path) -> set[str]:
    """Top-level names of the absolute imports in a Python file, wherever they occur."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.partition('.')[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.partition('.')[0])
    return names


def undeclared_imports(files: list[Path], declared: set[str], local: set[str]) -> list[str]:
    problems = []
    for path in files:
        for module in sorted(imported_modules(path) - local - set(sys.stdlib_module_names)):
            key = MODULE_TO_ROSDEP.get(module)
            where = path.relative_to(ROOT)
            if key is None:
                problems.append(
                    f'{where}: imports {module!r}, which is not in MODULE_TO_ROSDEP '
                    f'(test/test_packaging.py): add it with its rosdep key'
                )
            elif key not in declared:
                problems.append(f'{where}: imports {module!r}, but package.xml lacks {key!r}')
    return problems


def normalise(distribution: str) -> str:
    return re.sub(r'[-_.]+', '-', distribution).lower()


def pinned_requirements(distro: str) -> dict[str, str]:
    pins = {}
    path = ROOT / 'requirements' / f'{distro}.txt'
    for line in path.read_text(encoding='utf-8').splitlines():
        line = line.split('#', 1)[0].strip()
        if line:
            name, _, version = line.partition('==')
            pins[normalise(re.sub(r'\[.*\]', '', name))] = version
    return pins


def test_package_xml_is_format_3_ament_python():
    root = package_xml()
    assert root.tag == 'package'
    assert root.get('format') == '3'
    assert root.findtext('name') == PACKAGE
    assert re.fullmatch(r'\d+\.\d+\.\d+', root.findtext('version', ''))
    assert root.findtext('description', '').strip()
    assert root.findtext('license') == 'Apache-2.0'
    maintainer = root.find('maintainer')
    assert maintainer is not None
    assert maintainer.get('email')
    assert root.findtext('export/build_type') == 'ament_python'


#: Modules the package imports only for an optional layer (pip extra -> module, requirement),
#: inside the function that needs them or in a subpackage only that layer's users import: not
#: an exec_depend (a ROS install runs without them), a test_depend (the tests use them).
OPTIONAL_IMPORTS_BY_EXTRA = {
    'control': ('control', 'control'),  # monowheel_sim.model.iosystem.nonlinear_system
    'gym': ('gymnasium', 'gymnasium'),  # monowheel_sim.envs, imported by its users only
    'dask': ('dask', 'distributed'),  # monowheel_sim.model.distributed, inside its functions
}


def test_package_imports_are_exec_depends():
    files = sorted((ROOT / PACKAGE).rglob('*.py'))
    assert files, f'no Python files under {PACKAGE}/'
    optional = {module for module, _ in OPTIONAL_IMPORTS_BY_EXTRA.values()}
    problems = undeclared_imports(files, depends('exec_depend', 'depend'), {PACKAGE, *optional})
    assert not problems, '\n'.join(problems)
    extras = setup_kwargs()['extras_require']
    for extra, (module, requirement) in OPTIONAL_IMPORTS_BY_EXTRA.items():
        assert requirement in extras[extra], (module, extra)
        assert MODULE_TO_ROSDEP[module] in depends('test_depend'), module


def test_test_imports_are_declared():
    files = sorted((ROOT / 'test').rglob('*.py'))
    local = {PACKAGE, 'conftest'} | {path.stem for path in files}
    declared = depends('exec_depend', 'depend', 'test_depend')
    problems = undeclared_imports(files, declared, local)
    assert not problems, '\n'.join(problems)


@pytest.mark.parametrize('distro', DISTROS)
def test_requirements_are_exact_pins(distro):
    text = (ROOT / 'requirements' / f'{distro}.txt').read_text(encoding='utf-8')
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if line:
            assert re.fullmatch(r'[A-Za-z0-9][A-Za-z0-9._-]*(\[[\w,-]+\])?==[^=\s]+', line), line


@pytest.mark.parametrize('distro', DISTROS)
def test_requirements_provide_every_dependency(distro):
    pins = pinned_requirements(distro)
    for key in sorted(depends('exec_depend', 'depend', 'test_depend')):
        assert key in ROSDEP_TO_PYPI, (
            f'package.xml names {key!r}, which is not in ROSDEP_TO_PYPI (test/test_packaging.py)'
        )
        distribution = ROSDEP_TO_PYPI[key]
        if distribution is not None:
            assert normalise(distribution) in pins, (
                f'package.xml names {key!r}, but requirements/{distro}.txt does not pin '
                f'{distribution!r}'
            )


def test_setup_matches_package_xml():
    kwargs = setup_kwargs()
    assert kwargs['name'] == package_xml().findtext('name')
    assert kwargs['version'] == package_xml().findtext('version')
    assert kwargs['license'] == package_xml().findtext('license')


def test_setup_cfg_puts_scripts_where_ros2_run_looks():
    config = configparser.RawConfigParser()
    config.read(ROOT / 'setup.cfg', encoding='utf-8')
    assert config.get('develop', 'script_dir') == SCRIPT_DIR
    assert config.get('install', 'install_scripts') == SCRIPT_DIR


def test_data_files_exist_and_include_ament_marker():
    data_files = dict(setup_kwargs()['data_files'])
    marker = ROOT / 'resource' / PACKAGE
    assert marker.is_file()
    assert data_files['share/ament_index/resource_index/packages'] == ['resource/' + PACKAGE]
    assert 'package.xml' in data_files['share/' + PACKAGE]
    for destination, sources in data_files.items():
        for source in sources:
            assert (ROOT / source).is_file(), f'{destination}: {source} does not exist'


def test_every_python_folder_is_a_package():
    # An editable install finds modules in any folder, a colcon or wheel install only in the
    # packages setup.py lists, i.e. folders with an __init__.py.
    packages = set(setup_kwargs()['packages'])
    for path in sorted((ROOT / PACKAGE).rglob('*.py')):
        folder = path.parent.relative_to(ROOT)
        assert '.'.join(folder.parts) in packages, f'{folder}/ has no __init__.py'


@pytest.mark.parametrize('entry', console_scripts())
def test_console_script_resolves_to_callable(entry):
    match = re.fullmatch(r'\s*([\w-]+)\s*=\s*([\w.]+):([\w.]+)\s*', entry)
    assert match, f'malformed console_scripts entry {entry!r}'
    _, module_name, attribute = match.groups()
    target = importlib.import_module(module_name)
    for part in attribute.split('.'):
        target = getattr(target, part)
    assert callable(target), f'{entry}: {attribute} is not callable'


def test_installed_entry_points_are_current():
    try:
        installed = importlib.metadata.distribution(PACKAGE)
    except importlib.metadata.PackageNotFoundError:
        pytest.skip(f'{PACKAGE} is not installed in this environment')
    have = {
        f'{ep.name} = {ep.value}' for ep in installed.entry_points.select(group='console_scripts')
    }
    want = {re.sub(r'\s*=\s*', ' = ', entry.strip()) for entry in console_scripts()}
    assert have == want, 'stale install: reinstall the package (scripts/test does so itself)'


def test_venv_has_the_rclpy_of_its_distribution():
    # scripts/test exports MONOWHEEL_DISTRO; .ci/run runs the suite once per distribution.
    distro = os.environ.get('MONOWHEEL_DISTRO')
    if distro is None:
        pytest.skip('MONOWHEEL_DISTRO is not set (the suite was not started by scripts/test)')
    try:
        have = importlib.metadata.version('ros-rclpy')
    except importlib.metadata.PackageNotFoundError:
        pytest.skip('rclpy is not a PyPI wheel here (a ROS install)')
    assert have == pinned_requirements(distro)['ros-rclpy'], (
        f'the venv of {distro} has ros-rclpy {have}, requirements/{distro}.txt pins another')


def test_keys_that_rosdistro_lacks_are_defined_in_the_package_rosdep_source():
    """python3-mcap-pip is not in rosdistro's python.yaml: rosdep/monowheel_sim.yaml has it."""
    import yaml

    local = yaml.safe_load((ROOT / 'rosdep' / 'monowheel_sim.yaml').read_text(encoding='utf-8'))
    assert local['python3-mcap-pip']['ubuntu']['pip']['packages'] == ['mcap']
    assert local['python3-control-pip']['ubuntu']['pip']['packages'] == ['control']
    assert local['python3-gymnasium-pip']['ubuntu']['pip']['packages'] == ['gymnasium']
    assert local['python3-distributed-pip']['ubuntu']['pip']['packages'] == ['distributed']
    assert local['python3-mcap-ros2-support-pip']['ubuntu']['pip']['packages'] == [
        'mcap-ros2-support']
    assert 'python3-mcap-pip' in (ROOT / 'package.xml').read_text(encoding='utf-8')


# ---------------------------------------------------------------------- pip's metadata


def requirement_name(requirement: str) -> str:
    """Return the normalised distribution name of a requirement ('ros-rclpy[fastrtps]' ...)."""
    return normalise(re.split(r'[\[<>=!~; ]', requirement, maxsplit=1)[0])


def test_pip_requirements_agree_with_package_xml():
    # Every non-ROS exec_depend is a requirement of `pip install .` or of the batch extra
    # (numba), and every requirement is an exec_depend: package.xml and setup.py say the same.
    kwargs = setup_kwargs()
    core = {requirement_name(r) for r in kwargs['install_requires']} - {'setuptools'}
    extras = {name: {requirement_name(r) for r in reqs}
              for name, reqs in kwargs['extras_require'].items()}
    python_keys = {k for k in depends('exec_depend') if k.startswith('python3-')}
    wanted = {normalise(ROSDEP_TO_PYPI[k]) for k in python_keys}
    assert wanted == core | extras['batch']
    # The ROS extras name the same packages as the requirements/<distro>.in files.
    for extra, distro in (('ros', 'kilted'), ('jazzy', 'jazzy')):
        listed = {requirement_name(line) for line in
                  (ROOT / 'requirements' / f'{distro}.in').read_text().splitlines()
                  if line.strip() and not line.startswith('#')}
        assert extras[extra] == {n for n in listed if n.startswith('ros-')}, extra
    # Each extra's requirements are pinned in the venv's requirements (installable together).
    pins = pinned_requirements('kilted')
    for name in ('ros', 'batch', 'control', 'gym', 'dask', 'dev'):
        assert {n for n in extras[name]} <= {normalise(p) for p in pins}, name


def _closure(names: set[str]) -> set[str]:
    """Installed distributions needed by ``names``, their requirements recursively."""
    seen: set[str] = set()
    todo = list(names)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        try:
            requires = importlib.metadata.requires(name) or []
        except importlib.metadata.PackageNotFoundError:
            continue
        todo.extend(requirement_name(r) for r in requires if 'extra ==' not in r)
    return seen


#: Distributions that a dependency imports when they happen to be installed, and does without.
OPTIONAL_IMPORTS = {
    'coverage': 'numba.misc.coverage_support imports it if installed (the venv has it for '
                'pytest-cov); numba runs without it',
}

_LOADED = '''
import importlib.metadata, json, sys
before = set(sys.modules)  # what the interpreter loaded at start-up (.pth files), not the tool
sys.argv = {argv!r}
try:
    from monowheel_sim.tools.{tool} import main
    code = main(sys.argv[1:])
finally:
    dists = importlib.metadata.packages_distributions()
    top = {{m.split('.')[0] for m in set(sys.modules) - before}}
    found = sorted({{d for m in top for d in dists.get(m, [])}})
    print('DISTRIBUTIONS ' + json.dumps(found))
sys.exit(code)
'''


def test_pip_install_gives_what_the_offline_tools_import(tmp_path):
    # The distributions whose modules simulate, analyze and plot (figure and animation) load
    # when they run are all installed by `pip install .` (the requirements and theirs), or by
    # the batch extra: pip's metadata is enough for the tools to run. (The ROS nodes need the
    # ros extra; test_package_imports_are_exec_depends covers their imports.)
    import json
    import subprocess

    kwargs = setup_kwargs()
    core = {requirement_name(r) for r in kwargs['install_requires']}
    allowed = _closure(core) | _closure({requirement_name(r) for r in
                                         kwargs['extras_require']['batch']})
    csv = tmp_path / 'run.csv'
    runs = [
        ('simulate', ['simulate', '--duration', '0.5', '--out', str(csv)]),
        ('plot', ['plot', str(csv), '--out', str(tmp_path / 'run.png')]),
        ('plot', ['plot', str(csv), '--animate', '--fps', '2', '--out',
                  str(tmp_path / 'run.gif')]),
        ('analyze', ['analyze', '--grid', '3', '--out', str(tmp_path / 'report')]),
    ]
    for tool, argv in runs:
        done = subprocess.run([sys.executable, '-c', _LOADED.format(argv=argv, tool=tool)],
                              capture_output=True, text=True, timeout=300, check=False,
                              cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        line = next(x for x in done.stdout.splitlines() if x.startswith('DISTRIBUTIONS '))
        loaded = {normalise(d) for d in json.loads(line.split(' ', 1)[1])}
        loaded -= {normalise(PACKAGE), 'pip', 'setuptools', *OPTIONAL_IMPORTS}
        assert loaded <= allowed, (argv, sorted(loaded - allowed))
