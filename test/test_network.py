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
"""Loopback-only DDS (docs/security.md): the environment rules, the profile, what binds where.

The first tests check the rules of :mod:`monowheel_sim.ros_environment` and how the scripts'
``ros_env``, ``demo``, ``record`` and the launch file use them, and the profile against the
XML schema of the installed Fast DDS. The process tests look at every inet socket (TCP, UDP,
raw; IPv4 and IPv6) of the node processes with ``ss``, and play the other host: a second
network namespace joined to the test's by a veth pair, whose peer names the test's namespace
in ``ROS_STATIC_PEERS``. They add a network interface to the namespace they run in, so they run
only in a private one that holds nothing but loopback (``scripts/test``'s); elsewhere they are
skipped, and under ``CI=true`` they fail instead.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
import importlib.metadata
import json
import os
from pathlib import Path
import re
import runpy
import shutil
import signal
import subprocess
import sys
import threading
from types import SimpleNamespace
from typing import IO, Any
from unittest import mock

import pytest
from ros_helpers import (
    ROOT,
    TIMEOUT,
    NodeProcess,
    Probe,
    domain_id_for,
    ros_env,
    wait_until,
)

from monowheel_sim import ros_environment as rules
from monowheel_sim.ros_environment import NetworkSettingError

DOMAIN = domain_id_for(__name__)
PROFILE = ROOT / 'config' / rules.PROFILE_NAME
LAUNCH_FILE = ROOT / 'launch' / 'sim.launch.py'
#: Every variable the rules read or write.
RULE_VARIABLES = (rules.RANGE, *rules.REACHING, *rules.REMOVED, *rules.PROFILE_VARIABLES,
                  rules.SKIP_CWD_PROFILE, rules.OPT_OUT, rules.RMW)
#: The other host's link: RFC 2544's benchmarking range, only ever inside private namespaces.
HERE, THERE = '198.18.0.1', '198.18.0.2'
LINK_HERE, LINK_THERE = 'mwnet0', 'mwnet1'
#: A Fast DDS profile as a careless project might leave it in a working directory: the
#: built-in transports, bound to every interface.
OPEN_PROFILE = """<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="open" is_default_profile="true">
      <rtps><useBuiltinTransports>true</useBuiltinTransports></rtps>
    </participant>
  </profiles>
</dds>
"""

#: Inherited settings the tools refuse, each with the text the refusal must name.
REFUSED = [
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}, 'ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET'),
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'OFF'}, 'ROS_AUTOMATIC_DISCOVERY_RANGE=OFF'),
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'localhost'}, 'ROS_AUTOMATIC_DISCOVERY_RANGE=localhost'),
    ({'ROS_STATIC_PEERS': '192.168.1.7;10.0.0.2'}, 'ROS_STATIC_PEERS=192.168.1.7;10.0.0.2'),
    ({'ROS_DISCOVERY_SERVER': '10.0.0.2:11811'}, 'ROS_DISCOVERY_SERVER=10.0.0.2:11811'),
    ({'ROS2_EASY_MODE': '10.0.0.2'}, 'ROS2_EASY_MODE=10.0.0.2'),
    ({'FASTDDS_ENVIRONMENT_FILE': '/etc/fastdds_env.json'},
     'FASTDDS_ENVIRONMENT_FILE=/etc/fastdds_env.json'),
    ({'FASTDDS_BUILTIN_TRANSPORTS': 'LARGE_DATA'}, 'FASTDDS_BUILTIN_TRANSPORTS=LARGE_DATA'),
    ({'FASTDDS_DEFAULT_PROFILES_FILE': '/tmp/mine.xml'},
     'FASTDDS_DEFAULT_PROFILES_FILE=/tmp/mine.xml'),
    ({'FASTRTPS_DEFAULT_PROFILES_FILE': '/tmp/mine.xml'},
     'FASTRTPS_DEFAULT_PROFILES_FILE=/tmp/mine.xml'),
    ({'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'}, 'RMW_IMPLEMENTATION=rmw_cyclonedds_cpp'),
    ({'MONOWHEEL_ALLOW_NETWORK': 'yes'}, 'MONOWHEEL_ALLOW_NETWORK=yes'),
]
#: Inherited settings the tools accept (they ask for no more than loopback, or say nothing).
ACCEPTED = [
    {},
    {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'},
    {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SYSTEM_DEFAULT'},
    {'ROS_LOCALHOST_ONLY': '1'},
    {'ROS_LOCALHOST_ONLY': '0'},
    {'ROS_STATIC_PEERS': ''},
    {'ROS_SUPER_CLIENT': 'TRUE'},
    {'FASTDDS_DEFAULT_PROFILES_FILE': str(PROFILE)},
    {'FASTRTPS_DEFAULT_PROFILES_FILE': str(PROFILE)},
    {'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp'},
    {'SKIP_DEFAULT_XML_FILE': '0'},
    {'MONOWHEEL_ALLOW_NETWORK': '0'},
]


def base_environment(**extra: str) -> dict[str, str]:
    """Return this process's environment without any variable of the rules, plus ``extra``."""
    env = {k: v for k, v in os.environ.items() if k not in RULE_VARIABLES}
    env.update(extra)
    return env


def plain_env(**extra: str) -> dict[str, str]:
    """Return a child's environment without the loopback settings (main's before them)."""
    env = {k: v for k, v in ros_env(DOMAIN).items() if k not in RULE_VARIABLES}
    env.update(extra)
    return env


def expected_profile_variables() -> set[str]:
    """Return the profile variable the wheels' Fast DDS reads (ros-fastdds 3, ros-fastrtps 2)."""
    names = set()
    for dist, variable in (('ros-fastdds', 'FASTDDS_DEFAULT_PROFILES_FILE'),
                           ('ros-fastrtps', 'FASTRTPS_DEFAULT_PROFILES_FILE')):
        try:
            importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            continue
        names.add(variable)
    return names


def assert_loopback_only(env: Mapping[str, str]) -> None:
    assert env[rules.RANGE] == 'SYSTEM_DEFAULT'
    assert env[rules.SKIP_CWD_PROFILE] == '1'
    set_profiles = {name for name in rules.PROFILE_VARIABLES if name in env}
    assert set_profiles, 'no profile variable set'
    assert all(Path(env[name]).resolve() == PROFILE.resolve() for name in set_profiles)
    for name in (*rules.REACHING, *rules.REMOVED, rules.OPT_OUT):
        assert name not in env, name
    assert env.get(rules.RMW, 'rmw_fastrtps_cpp') in rules.FASTDDS_RMWS


@pytest.fixture
def restored_environ() -> Iterator[None]:
    """Put this process's environment back as it was (the code under test changes it)."""
    saved = dict(os.environ)
    try:
        yield
    finally:
        os.environ.clear()
        os.environ.update(saved)


# ---------------------------------------------------------------------------- the rules


@pytest.mark.parametrize(('extra', 'named'), REFUSED, ids=[n for _, n in REFUSED])
def test_tools_refuse_an_inherited_setting_that_reaches_further(extra: dict[str, str],
                                                                named: str) -> None:
    with pytest.raises(NetworkSettingError) as info:
        rules.checked_environment(base_environment(**extra), 'demo', PROFILE)
    message = str(info.value)
    assert '\n' not in message
    assert named in message
    if 'MONOWHEEL_ALLOW_NETWORK' not in named:
        assert 'demo keeps ROS 2 on loopback' in message
        assert 'MONOWHEEL_ALLOW_NETWORK=1' in message


def test_a_refusal_names_every_setting_on_one_line() -> None:
    env = base_environment(ROS_STATIC_PEERS='10.0.0.2', ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET')
    with pytest.raises(NetworkSettingError) as info:
        rules.checked_environment(env, 'record', PROFILE)
    message = str(info.value)
    assert '\n' not in message
    assert 'ROS_STATIC_PEERS=10.0.0.2' in message
    assert 'ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET' in message


@pytest.mark.parametrize('extra', ACCEPTED, ids=[str(a) for a in ACCEPTED])
def test_tools_accept_what_asks_for_no_more_than_loopback(extra: dict[str, str]) -> None:
    env = rules.checked_environment(base_environment(**extra, ROS_SECURITY_ENABLE='true'),
                                    'demo', PROFILE)
    assert_loopback_only(env)
    assert env['ROS_SECURITY_ENABLE'] == 'true'  # SROS2 settings pass through


def test_the_scripts_replace_what_the_tools_refuse() -> None:
    env = base_environment()
    for extra, _ in REFUSED:
        env.update(extra)
    env.update(ROS_LOCALHOST_ONLY='1', ROS_SUPER_CLIENT='TRUE', SKIP_DEFAULT_XML_FILE='0')
    out = rules.loopback_environment(env, PROFILE)
    assert_loopback_only(out)
    assert out[rules.RMW] == 'rmw_fastrtps_cpp'
    assert {k: v for k, v in out.items() if k not in RULE_VARIABLES} == base_environment()


def test_opting_out_keeps_the_inherited_settings() -> None:
    env = base_environment(MONOWHEEL_ALLOW_NETWORK='1', ROS_STATIC_PEERS='10.0.0.2',
                           ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET')
    assert rules.checked_environment(env, 'demo', PROFILE) == env
    # An unset range stays LOCALHOST, as before the profile existed; no profile is set.
    env = base_environment(MONOWHEEL_ALLOW_NETWORK='1')
    out = rules.checked_environment(env, 'demo', PROFILE)
    assert out == {**env, 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}


def test_the_profile_variable_follows_the_fast_dds_library(tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch
                                                           ) -> None:
    # The venv's own Fast DDS (ros-fastdds: Kilted, 3.x; ros-fastrtps: Jazzy, 2.x).
    wanted = expected_profile_variables()
    assert wanted, 'neither ros-fastdds nor ros-fastrtps is installed'
    assert set(rules.profile_variables(PROFILE)) == wanted
    # A ROS install: the first library directory holding a Fast DDS decides.
    v3, v2, empty = tmp_path / 'v3', tmp_path / 'v2', tmp_path / 'empty'
    for folder, lib in ((v3, 'libfastdds.so.3.2.2'), (v2, 'libfastrtps.so.2.14.5'),
                        (empty, 'libother.so.1')):
        folder.mkdir()
        (folder / lib).touch()
    monkeypatch.setattr(sys, 'prefix', str(tmp_path / 'no-prefix'))
    for path, names in ((f'{empty}:{v3}:{v2}', {'FASTDDS_DEFAULT_PROFILES_FILE'}),
                        (f'{v2}:{v3}', {'FASTRTPS_DEFAULT_PROFILES_FILE'}),
                        (str(empty), set(rules.PROFILE_VARIABLES))):
        env = {'LD_LIBRARY_PATH': path, 'AMENT_PREFIX_PATH': ''}
        assert set(rules.profile_variables(PROFILE, env)) == names, path


def test_a_missing_profile_is_one_clear_error(tmp_path: Path,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(rules, '__file__', str(tmp_path / 'pkg' / 'ros_environment.py'))
    monkeypatch.setattr(sys, 'prefix', str(tmp_path / 'prefix'))
    with pytest.raises(NetworkSettingError, match=r'fastdds_localhost\.xml is not installed'):
        rules.find_profile({'AMENT_PREFIX_PATH': str(tmp_path / 'ament')})
    installed = tmp_path / 'ament' / 'share' / 'monowheel_sim' / 'config' / rules.PROFILE_NAME
    installed.parent.mkdir(parents=True)
    installed.write_text(PROFILE.read_text())
    assert rules.find_profile({'AMENT_PREFIX_PATH': str(tmp_path / 'ament')}) == installed
    # A profile given by path (the launch file's, from the share directory) must exist too.
    with pytest.raises(NetworkSettingError, match='does not exist'):
        rules.checked_environment(base_environment(), 'sim.launch.py', tmp_path / 'none.xml')


def test_the_command_prints_shell_commands_and_refuses_in_one_line() -> None:
    env = base_environment(ROS_LOCALHOST_ONLY='1', ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    done = subprocess.run(
        ['bash', '-c', 'eval "$("$0" -m monowheel_sim.ros_environment)" && env -0',
         sys.executable], env=env, capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert done.returncode == 0, done.stderr
    out = dict(item.split('=', 1) for item in done.stdout.split('\0') if '=' in item)
    assert_loopback_only(out)
    env['ROS_STATIC_PEERS'] = '10.0.0.2'
    done = subprocess.run([sys.executable, '-m', 'monowheel_sim.ros_environment'], env=env,
                          capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert done.returncode == 2
    assert done.stdout == ''
    assert done.stderr.count('\n') == 1
    assert 'ROS_STATIC_PEERS=10.0.0.2' in done.stderr


def test_scripts_ros_env_replaces_inherited_settings_with_a_note_each() -> None:
    env = base_environment(MONOWHEEL_VENV=sys.prefix, ROS_STATIC_PEERS='10.0.0.2',
                           ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET', ROS_LOCALHOST_ONLY='1',
                           FASTRTPS_DEFAULT_PROFILES_FILE='/tmp/mine.xml',
                           ROS2_EASY_MODE='10.0.0.2', MONOWHEEL_ALLOW_NETWORK='1')
    done = subprocess.run(
        ['bash', '-c', 'set -euo pipefail; source scripts/_common.sh; ros_env; env -0', 'demo'],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert done.returncode == 0, done.stderr
    out = dict(item.split('=', 1) for item in done.stdout.split('\0') if '=' in item)
    assert_loopback_only(out)
    for note in ('ROS_STATIC_PEERS=10.0.0.2', 'ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET',
                 'FASTRTPS_DEFAULT_PROFILES_FILE=/tmp/mine.xml', 'ROS2_EASY_MODE=10.0.0.2',
                 'MONOWHEEL_ALLOW_NETWORK=1'):
        assert f'[demo] replacing inherited {note}' in done.stderr


def test_demo_applies_the_rules_to_itself_and_its_children(
        restored_environ: None, capsys: pytest.CaptureFixture[str]) -> None:
    from monowheel_sim.tools import demo

    os.environ.clear()
    os.environ.update(base_environment(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                                       ROS_LOCALHOST_ONLY='1'))
    env = demo.ros_environment()
    assert_loopback_only(env)
    assert_loopback_only(os.environ)  # for the demo's own rclpy, which reads it at init
    assert env['ROS_DOMAIN_ID']
    os.environ['ROS_STATIC_PEERS'] = '10.0.0.2'
    with pytest.raises(SystemExit) as info:
        demo.ros_environment()
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith('demo: error: ROS_STATIC_PEERS=10.0.0.2')
    assert err.count('\n') == 1


@pytest.mark.parametrize('tool', ['record', 'demo'])
def test_record_and_demo_refuse_an_inherited_peer_in_one_line(tool: str, tmp_path: Path
                                                              ) -> None:
    args = ['--out', str(tmp_path / 'out')]
    env = {**ros_env(DOMAIN), 'ROS_STATIC_PEERS': '10.0.0.2',
           'FASTRTPS_DEFAULT_PROFILES_FILE': str(tmp_path / 'mine.xml')}
    done = subprocess.run([sys.executable, '-m', f'monowheel_sim.tools.{tool}', *args],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=TIMEOUT,
                          check=False)
    assert done.returncode == 2, done.stdout + done.stderr
    assert 'Traceback' not in done.stderr
    assert done.stderr.count('\n') == 1, done.stderr
    assert done.stderr.startswith(f'{tool}: error: ')
    assert 'ROS_STATIC_PEERS=10.0.0.2' in done.stderr
    assert f'FASTRTPS_DEFAULT_PROFILES_FILE={tmp_path / "mine.xml"}' in done.stderr
    assert not (tmp_path / 'out' / 'bag').exists()


class NoPackageError(LookupError):
    """Stand-in for ament_index_python's PackageNotFoundError."""


def launch_stand_ins() -> dict[str, Any]:
    """Stand-ins for every launch, launch_ros and ament_index_python module the file imports.

    They record what the file builds; this package's share directory is the repository, and
    no other package is installed.
    """
    names: set[str] = set()
    for node in ast.walk(ast.parse(LAUNCH_FILE.read_text(encoding='utf-8'))):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split('.')[0] in (
                'launch', 'launch_ros', 'ament_index_python'):
            parts = node.module.split('.')
            names.update('.'.join(parts[:i]) for i in range(1, len(parts) + 1))
    stubs: dict[str, Any] = {name: mock.MagicMock() for name in names}
    packages = stubs['ament_index_python.packages']
    packages.PackageNotFoundError = NoPackageError
    packages.get_package_share_directory = lambda _package: str(ROOT)

    def no_prefix(package: str) -> str:
        raise NoPackageError(package)

    packages.get_package_prefix = no_prefix
    actions = stubs['launch.actions']
    actions.OpaqueFunction.side_effect = lambda **kw: SimpleNamespace(kind='Opaque', **kw)
    actions.GroupAction.side_effect = lambda *_a, **_kw: SimpleNamespace(kind='GroupAction')
    return stubs


def test_the_launch_file_gives_every_process_loopback_only_dds() -> None:
    # launch and launch_ros are not on PyPI: stand-ins record what the file builds, and the
    # function that sets the environment runs for real.
    stubs = launch_stand_ins()
    with mock.patch.dict(sys.modules, stubs):
        module = runpy.run_path(str(LAUNCH_FILE))
        module['generate_launch_description']()
    entities = stubs['launch'].LaunchDescription.call_args.args[0]
    opaque = [i for i, e in enumerate(entities)
              if getattr(e, 'function', None) is module['loopback_only']]
    group = [i for i, e in enumerate(entities) if getattr(e, 'kind', None) == 'GroupAction']
    # Before the group of nodes and before the last entity (ros2 bag record, or the line
    # saying it cannot run), so that every process inherits it.
    assert len(opaque) == 1 and len(group) == 1, entities
    assert opaque[0] < group[0] < len(entities) - 1

    context = SimpleNamespace(environment=base_environment(ROS_LOCALHOST_ONLY='1'))
    module['loopback_only'](context)
    assert_loopback_only(context.environment)
    context = SimpleNamespace(environment=base_environment(ROS_STATIC_PEERS='10.0.0.2'))
    with pytest.raises(NetworkSettingError, match=r'sim\.launch\.py keeps ROS 2 on loopback'):
        module['loopback_only'](context)
    assert context.environment['ROS_STATIC_PEERS'] == '10.0.0.2'  # refused: left as it was


def installed_fastdds_schema() -> Path | None:
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in [sys.prefix, *prefixes]:
        for rel in ('share/fastdds/fastdds_profiles.xsd', 'share/fastdds_profiles.xsd',
                    'share/fastrtps/fastRTPS_profiles.xsd', 'share/fastRTPS_profiles.xsd'):
            if (Path(prefix) / rel).is_file():
                return Path(prefix) / rel
    return None


def test_the_profile_is_valid_for_the_installed_fast_dds() -> None:
    from lxml import etree

    xsd = installed_fastdds_schema()
    require(xsd is not None, 'no Fast DDS XML schema (fastdds_profiles.xsd) installed')
    assert xsd is not None
    schema_doc = etree.parse(str(xsd))
    namespace = schema_doc.getroot().get('targetNamespace')
    # Fast DDS's parser ignores the namespace (Fast DDS 2's schema has another one).
    doc = etree.parse(str(PROFILE))
    for element in doc.getroot().iter(etree.Element):
        element.tag = f'{{{namespace}}}{etree.QName(element).localname}'
    schema = etree.XMLSchema(schema_doc)
    assert schema.validate(doc), schema.error_log


# ---------------------------------------------------------------------------- processes


def require(condition: bool, why: str) -> None:
    """Skip the test unless ``condition``; fail instead under CI=true."""
    if not condition:
        if os.environ.get('CI') == 'true':
            pytest.fail(why)
        pytest.skip(why)


@dataclass(frozen=True)
class Socket:
    """One line of ``ss``."""

    netid: str
    state: str
    local: str
    pids: frozenset[int]

    @property
    def host(self) -> str:
        """The local address without port, brackets and interface (``%lo``)."""
        host = self.local.rpartition(':')[0].strip('[]')
        return host.split('%', 1)[0]

    def __str__(self) -> str:
        return f'{self.netid} {self.state} {self.local} pids={sorted(self.pids)}'


def inet_sockets() -> list[Socket]:
    """Every TCP, UDP and raw socket of this network namespace, IPv4 and IPv6, with owners."""
    out = subprocess.run(['ss', '-H', '-a', '-n', '-p', '-t', '-u', '-w'], capture_output=True,
                         text=True, timeout=TIMEOUT, check=True).stdout
    sockets = []
    for line in out.splitlines():
        fields = line.split()
        pids = frozenset(int(p) for p in re.findall(r'pid=(\d+)', line))
        sockets.append(Socket(fields[0], fields[1], fields[4], pids))
    return sockets


def process_tree(root: int) -> set[int]:
    """``root`` and its descendants (the venv's python starts the interpreter as a child)."""
    children: dict[int, list[int]] = {}
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            ppid = int(stat.read_text().rsplit(')', 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        children.setdefault(ppid, []).append(int(stat.parent.name))
    tree, todo = set(), [root]
    while todo:
        pid = todo.pop()
        tree.add(pid)
        todo += children.get(pid, [])
    return tree


def ip(*args: str, prefix: tuple[str, ...] = ()) -> None:
    subprocess.run([*prefix, 'ip', *args], check=True, timeout=TIMEOUT, capture_output=True)


@pytest.fixture(scope='module')
def other_host() -> Iterator[tuple[str, ...]]:
    """Yield the nsenter prefix of a second network namespace, joined by a veth pair.

    This side is HERE/24, the other THERE/24; the pair is removed afterwards.
    """
    tools = ('ss', 'ip', 'unshare', 'nsenter')
    require(all(shutil.which(t) for t in tools), f'needs {", ".join(tools)} (iproute2)')
    links = subprocess.run(['ip', '-o', 'link', 'show'], capture_output=True, text=True,
                           timeout=TIMEOUT, check=True).stdout.splitlines()
    names = [line.split(':')[1].strip().split('@')[0] for line in links]
    require(names == ['lo'], f'not in a private network namespace (links: {", ".join(names)}): '
                             'the test adds an interface, run it through scripts/test')
    holder = subprocess.Popen(['unshare', '-n', '--', 'sleep', 'infinity'])
    try:
        own = os.readlink('/proc/self/ns/net')
        wait_until(lambda: os.readlink(f'/proc/{holder.pid}/ns/net') != own, TIMEOUT,
                   'the other namespace')
        there = ('nsenter', '-t', str(holder.pid), '-n', '--')
        ip('link', 'add', LINK_HERE, 'type', 'veth', 'peer', 'name', LINK_THERE)
        ip('link', 'set', LINK_THERE, 'netns', str(holder.pid))
        ip('addr', 'add', f'{HERE}/24', 'dev', LINK_HERE)
        ip('link', 'set', LINK_HERE, 'up')
        ip('link', 'set', 'lo', 'up', prefix=there)
        ip('addr', 'add', f'{THERE}/24', 'dev', LINK_THERE, prefix=there)
        ip('link', 'set', LINK_THERE, 'up', prefix=there)
        yield there
    finally:
        subprocess.run(['ip', 'link', 'del', LINK_HERE], capture_output=True, timeout=TIMEOUT,
                       check=False)
        holder.kill()
        holder.wait(TIMEOUT)


class Child:
    """A process of the test with its output in a file."""

    def __init__(self, name: str, cmd: list[str], env: dict[str, str], log_dir: Path,
                 cwd: Path = ROOT) -> None:
        self.name = name
        self.log_path = log_dir / f'{name}.log'
        self._log: IO[bytes] = self.log_path.open('wb')
        self.proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=self._log,
                                     stderr=subprocess.STDOUT)

    @property
    def output(self) -> str:
        return self.log_path.read_text(errors='replace')

    def stop(self) -> int | None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            return self.proc.wait(TIMEOUT)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(TIMEOUT)
            return None
        finally:
            self._log.close()


def node_names(probe: Probe) -> set[str]:
    return {f'{ns.rstrip("/")}/{name}' for name, ns in probe.node.get_node_names_and_namespaces()}


def test_every_node_socket_binds_loopback_only(other_host: tuple[str, ...],
                                               tmp_path: Path) -> None:
    """Allowed: a local address of 127.0.0.1, for every inet socket of every node process.

    sim_node starts in a working directory holding wide-open DEFAULT_FASTDDS_PROFILES.xml and
    DEFAULT_FASTRTPS_PROFILES.xml; record starts with the environment main gave before the
    profile (LOCALHOST, no profile) and ROS_LOCALHOST_ONLY=1 (which Jazzy's rcl turns into
    LOCALHOST), so the loopback settings are its own.
    """
    cwd = tmp_path / 'cwd'
    cwd.mkdir()
    for name in ('DEFAULT_FASTDDS_PROFILES.xml', 'DEFAULT_FASTRTPS_PROFILES.xml'):
        (cwd / name).write_text(OPEN_PROFILE)
    py = [sys.executable, '-m']
    probe = Probe(DOMAIN)
    children = []
    try:
        children.append(Child('sim_node', [*py, 'monowheel_sim.nodes.sim_node', '--ros-args',
                                           '-p', 'publish_markers:=false'],
                              ros_env(DOMAIN), tmp_path, cwd))
        children.append(Child('controller_node', [*py, 'monowheel_sim.nodes.controller_node'],
                              ros_env(DOMAIN), tmp_path))
        children.append(Child('record', [*py, 'monowheel_sim.tools.record', '--out',
                                         str(tmp_path / 'bag'), '--clock', 'wall'],
                              plain_env(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                                        ROS_LOCALHOST_ONLY='1'), tmp_path))
        wait_until(lambda: {'/sim_node', '/controller_node', '/record'} <= node_names(probe),
                   TIMEOUT, 'sim_node, controller_node and record')
        record = children[-1]
        wait_until(lambda: 'recording /joint_states' in record.output, TIMEOUT,
                   'record subscribing to /joint_states')
        sockets = inet_sockets()
        # The namespace has a non-loopback address, so binding 0.0.0.0 would reach it.
        assert f'inet {HERE}/' in subprocess.run(['ip', '-o', 'addr'], capture_output=True,
                                                 text=True, timeout=TIMEOUT, check=True).stdout
        owned = {}
        for child in children:
            assert child.proc.poll() is None, f'{child.name} ended:\n{child.output}'
            tree = process_tree(child.proc.pid)
            owned[child.name] = [s for s in sockets if s.pids & tree]
        report = '\n'.join(f'{name}: ' + '; '.join(map(str, own)) for name, own in owned.items())
        print(report)  # shown with -rP
        for own in owned.values():
            # Discovery in, data in, and out, at the least; every one on 127.0.0.1.
            assert len([s for s in own if s.netid == 'udp']) >= 3, report
            assert {s.host for s in own} == {'127.0.0.1'}, report
    finally:
        statuses = {child.name: child.stop() for child in children}
        probe.close()
    assert statuses == dict.fromkeys(statuses, 0), [c.output for c in children]


class Peer:
    """test/network_peer.py in the other namespace; its latest findings as they come."""

    def __init__(self, prefix: tuple[str, ...], env: dict[str, str], log_dir: Path,
                 *args: str) -> None:
        self.stderr_path = log_dir / 'peer.err'
        self._err = self.stderr_path.open('wb')
        self.proc = subprocess.Popen(
            [*prefix, sys.executable, str(ROOT / 'test' / 'network_peer.py'), *args],
            env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._err,
            text=True)
        self.findings: dict[str, Any] = {}
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.findings = json.loads(line)

    def wait_for(self, key: str, what: str) -> None:
        """Wait until the finding ``key`` is set; fail with everything the peer said."""
        try:
            wait_until(lambda: bool(self.findings.get(key)) or self.proc.poll() is not None,
                       3 * TIMEOUT, what)
        except TimeoutError as exc:
            msg = f'{exc}: {self.findings}\n{self.stderr}'
            raise AssertionError(msg) from None
        assert self.findings.get(key), f'the peer ended: {self.findings}\n{self.stderr}'

    def stop(self) -> int:
        """Close its stdin (it stops), wait; returns its status."""
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        try:
            return self.proc.wait(TIMEOUT)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait(TIMEOUT)
            self._reader.join(TIMEOUT)
            self._err.close()

    @property
    def stderr(self) -> str:
        return self.stderr_path.read_text(errors='replace')


def test_another_host_cannot_discover_or_command_the_nodes(other_host: tuple[str, ...],
                                                           tmp_path: Path) -> None:
    """A peer that lists this namespace in ROS_STATIC_PEERS reaches sim_node only without it.

    /exposed/sim_node runs with the environment main gave before the profile (LOCALHOST, no
    profile): the peer must discover it, command it (its diagnostics show the command) and
    reset it, which shows that the peer works. /safe/sim_node runs with the loopback-only
    environment: nothing of it may reach the peer, in at least twice the time /exposed needed
    and one more announcement period. (The test's own probe only waits for /safe: a participant
    with the profile finds one without it more slowly, see docs/security.md.)
    """
    torque = 0.75
    probe = Probe(DOMAIN)
    params = {'publish_markers': False}
    safe = NodeProcess(DOMAIN, namespace='/safe', params=params, log_dir=tmp_path)
    exposed = Child('exposed', [sys.executable, '-m', 'monowheel_sim.nodes.sim_node',
                                '--ros-args', '-r', '__ns:=/exposed', '-p',
                                'publish_markers:=false'],
                    plain_env(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST'), tmp_path)
    peer = None
    try:
        wait_until(lambda: '/safe/sim_node' in node_names(probe), TIMEOUT, '/safe/sim_node')
        wait_until(lambda: 'simulating the' in exposed.output, TIMEOUT,
                   "/exposed/sim_node's start-up line")
        peer = Peer(other_host,
                    plain_env(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_STATIC_PEERS=HERE),
                    tmp_path, '--anchor', '/exposed', '--torque', str(torque),
                    '/exposed', '/safe')
        # The peer gets through to the node without the profile (else the test proves
        # nothing): discovered, command publisher matched, reset answered, command applied.
        peer.wait_for('anchor_after_s', 'the peer reaching /exposed/sim_node')
        peer.wait_for('window_done', 'the peer trying /safe for as long again')
        status = peer.stop()
        print(peer.findings)  # shown with -rP
        assert status == 0, peer.stderr
        exposed_found = peer.findings['/exposed']
        assert exposed_found['node'] and exposed_found['matched'] >= 1
        assert exposed_found['reset'] and exposed_found['applied']
        assert peer.findings['/safe'] == {'node': False, 'matched': 0, 'reset': False,
                                          'applied': False}
    finally:
        if peer is not None and peer.proc.poll() is None:
            peer.stop()
        exposed_status = exposed.stop()
        safe_status = safe.stop()
        probe.close()
    assert safe_status == 0, safe.stderr
    assert exposed_status == 0, exposed.output


@pytest.mark.parametrize('keystore', ['none', 'placeholder files'])
def test_sros2_enforce_without_usable_credentials_does_not_start(tmp_path: Path,
                                                                  keystore: str) -> None:
    """With ROS_SECURITY_ENABLE=true and Enforce, sim_node refuses to run unauthenticated.

    ``none``: an empty keystore (no enclave at all). ``placeholder files``: the enclave's six files
    exist but hold no certificates; the wheels' Fast DDS has no security plugins and
    rmw_fastrtps refuses, a Fast DDS with them fails to load the files.
    """
    (tmp_path / 'keystore').mkdir()
    if keystore == 'placeholder files':
        enclave = tmp_path / 'keystore' / 'enclaves'
        enclave.mkdir()
        for name in ('identity_ca.cert.pem', 'cert.pem', 'key.pem', 'permissions_ca.cert.pem',
                     'governance.p7s', 'permissions.p7s'):
            (enclave / name).write_text('not a certificate\n')
    env = {**ros_env(DOMAIN), 'ROS_SECURITY_ENABLE': 'true', 'ROS_SECURITY_STRATEGY': 'Enforce',
           'ROS_SECURITY_KEYSTORE': str(tmp_path / 'keystore')}
    done = subprocess.run([sys.executable, '-m', 'monowheel_sim.nodes.sim_node'], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert done.returncode == 2, done.stderr
    assert 'simulating the' not in done.stdout + done.stderr  # its start-up line
    # One line says why (rcl may log its own INFO about the keystore before it).
    assert 'Traceback' not in done.stderr and 'Warning' not in done.stderr, done.stderr
    (line,) = [ln for ln in done.stderr.splitlines() if '[FATAL]' in ln]
    assert line.startswith('[FATAL] [sim_node]: cannot '), line
    assert 'SECURITY ERROR' in line or 'security libraries' in line, line
    assert all('[INFO]' in ln or ln == line for ln in done.stderr.splitlines() if ln.strip())
