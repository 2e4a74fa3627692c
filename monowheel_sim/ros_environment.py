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
"""Loopback-only ROS 2 environment: the rules every tool, script and test applies (no ROS import).

Fast DDS (rmw_fastrtps) binds its sockets to 0.0.0.0 even under
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, so any host that lists this one in its
``ROS_STATIC_PEERS`` can discover the nodes and talk to them. The loopback-only environment
built here makes every socket bind 127.0.0.1 instead (docs/security.md):

* ``config/fastdds_localhost.xml`` as the default Fast DDS profile, in the variable that the
  Fast DDS in use reads: ``FASTDDS_DEFAULT_PROFILES_FILE`` (Fast DDS 3, Kilted) or
  ``FASTRTPS_DEFAULT_PROFILES_FILE`` (Fast DDS 2, Jazzy), both if it cannot be told;
* ``SKIP_DEFAULT_XML_FILE=1``, so that a ``DEFAULT_FASTDDS_PROFILES.xml`` in the working
  directory cannot override the profile;
* ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``: rmw_fastrtps then leaves the transports to
  the profile (under LOCALHOST it adds a UDP transport of its own that binds 0.0.0.0).

What happens to an inherited setting that would reach further depends on who asks:

* :func:`checked_environment` (``demo``, ``record``, the launch file, the command line
  below) refuses it with one line naming the variable and its value, unless
  ``MONOWHEEL_ALLOW_NETWORK=1`` opts out deliberately;
* :func:`loopback_environment` (``scripts/test``, ``scripts/demo`` and the tests) replaces it.

As a command, ``python -m monowheel_sim.ros_environment`` prints the shell commands that make a
POSIX shell's environment loopback-only (``eval "$(python3 -m monowheel_sim.ros_environment)"``
on a ROS install); ``--replace`` replaces instead of refusing, with a note per replaced setting.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, MutableMapping, Sequence
from dataclasses import dataclass
import os
from pathlib import Path
import shlex
import sys

__all__ = [
    'OPT_OUT',
    'PROFILE_NAME',
    'Conflict',
    'NetworkSettingError',
    'apply_checked_environment',
    'checked_environment',
    'conflicts',
    'fastdds_major',
    'find_profile',
    'loopback_environment',
    'main',
    'profile_variables',
]

PACKAGE = 'monowheel_sim'
PROFILE_NAME = 'fastdds_localhost.xml'
#: ``1``: use the inherited network settings as they are (the tools only; see the module doc).
OPT_OUT = 'MONOWHEEL_ALLOW_NETWORK'
RANGE = 'ROS_AUTOMATIC_DISCOVERY_RANGE'
#: The range the loopback-only environment sets: rmw_fastrtps leaves the transports to the
#: profile (participant.cpp adds nothing for SYSTEM_DEFAULT, and ignores ROS_STATIC_PEERS).
RANGE_VALUE = 'SYSTEM_DEFAULT'
#: Inherited ranges that ask for no more than this host: accepted (and set to RANGE_VALUE).
LOCAL_RANGES = ('LOCALHOST', 'SYSTEM_DEFAULT')
#: The variables Fast DDS 3 (first) and Fast DDS 2 read the default profile file from.
PROFILE_VARIABLES = ('FASTDDS_DEFAULT_PROFILES_FILE', 'FASTRTPS_DEFAULT_PROFILES_FILE')
SKIP_CWD_PROFILE = 'SKIP_DEFAULT_XML_FILE'
RMW = 'RMW_IMPLEMENTATION'
#: RMW implementations that read the Fast DDS profile.
FASTDDS_RMWS = ('rmw_fastrtps_cpp', 'rmw_fastrtps_dynamic_cpp')
#: Inherited variables that would send discovery to, or open transports towards, other hosts,
#: with what each does.
REACHING = {
    'ROS_STATIC_PEERS': 'adds hosts to discover',
    'ROS_DISCOVERY_SERVER': 'points discovery at a discovery server',
    'ROS2_EASY_MODE': "switches Fast DDS to easy-mode discovery with transports of its own",
    'FASTDDS_ENVIRONMENT_FILE': 'lets a file set ROS_DISCOVERY_SERVER',
    'FASTDDS_BUILTIN_TRANSPORTS': "selects Fast DDS's built-in transports",
}
#: Removed without a word: they cannot widen what the profile allows. ROS_LOCALHOST_ONLY (the
#: deprecated predecessor of the range) only repeats it, and Jazzy's rcl turns =1 into
#: LOCALHOST, which would bring back rmw_fastrtps' own UDP transport; ROS_SUPER_CLIENT acts
#: only together with a discovery server.
REMOVED = ('ROS_LOCALHOST_ONLY', 'ROS_SUPER_CLIENT')


class NetworkSettingError(ValueError):
    """An inherited setting would let ROS 2 reach beyond loopback (a one-line message)."""


@dataclass(frozen=True)
class Conflict:
    """An inherited variable that the loopback-only environment cannot keep."""

    name: str
    value: str
    why: str

    def __str__(self) -> str:
        return f'{self.name}={self.value} ({self.why})'


def _value(environ: Mapping[str, str], name: str) -> str:
    """Return the variable's value without surrounding blanks; '' if unset (empty = unset)."""
    return environ.get(name, '').strip()


def find_profile(environ: Mapping[str, str] | None = None) -> Path:
    """Return the path of ``config/fastdds_localhost.xml``: the source tree's, else installed.

    Looks next to the package (a source checkout or an editable install), then in
    ``<prefix>/share/monowheel_sim/config/`` of every ``AMENT_PREFIX_PATH`` entry and of
    ``sys.prefix``. Raises :class:`NetworkSettingError` if none has it.
    """
    environ = os.environ if environ is None else environ
    candidates = [Path(__file__).resolve().parents[1] / 'config' / PROFILE_NAME]
    prefixes = [p for p in environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in [*prefixes, sys.prefix]:
        candidates.append(Path(prefix) / 'share' / PACKAGE / 'config' / PROFILE_NAME)
    for path in candidates:
        if path.is_file():
            return path
    msg = (f'the loopback-only Fast DDS profile {PROFILE_NAME} is not installed (looked in '
           f'{", ".join(str(p.parent) for p in candidates)})')
    raise NetworkSettingError(msg)


def _library_dirs(environ: Mapping[str, str]) -> list[Path]:
    """Where the dynamic loader (roughly) looks for Fast DDS, in its order."""
    dirs = [p for p in environ.get('LD_LIBRARY_PATH', '').split(os.pathsep) if p]
    dirs += [os.path.join(p, 'lib')
             for p in environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    dirs.append(os.path.join(sys.prefix, 'lib'))
    return [Path(d) for d in dirs]


def fastdds_major(environ: Mapping[str, str] | None = None) -> int | None:
    """Return the major version of the Fast DDS library in use (3, 2), None if not found.

    Fast DDS 3 is ``libfastdds.so.3`` (Kilted), Fast DDS 2 ``libfastrtps.so.2`` (Jazzy); the
    first library directory (``LD_LIBRARY_PATH``, then ``<prefix>/lib`` of every
    ``AMENT_PREFIX_PATH`` entry and of ``sys.prefix``) holding either decides.
    """
    environ = os.environ if environ is None else environ
    for directory in _library_dirs(environ):
        if any(directory.glob('libfastdds.so.3*')):
            return 3
        if any(directory.glob('libfastrtps.so.2*')):
            return 2
    return None


def profile_variables(profile: Path, environ: Mapping[str, str] | None = None
                      ) -> dict[str, str]:
    """Return the profile variable(s) for the Fast DDS in use; all of them if it is unknown.

    Only the one that is read is set: Kilted's rmw_fastrtps also loads
    ``FASTRTPS_DEFAULT_PROFILES_FILE`` and warns at every start that it is deprecated.
    """
    by_major: dict[int | None, tuple[str, ...]] = {3: PROFILE_VARIABLES[:1],
                                                   2: PROFILE_VARIABLES[1:]}
    names = by_major.get(fastdds_major(environ), PROFILE_VARIABLES)
    return dict.fromkeys(names, str(profile))


def _same_file(value: str, profile: Path) -> bool:
    try:
        return Path(value).resolve() == profile.resolve()
    except OSError:
        return False


def conflicts(environ: Mapping[str, str], profile: Path) -> list[Conflict]:
    """Return the inherited settings the loopback-only environment would replace, in order."""
    found = []
    value = _value(environ, RANGE)
    if value and value not in LOCAL_RANGES:
        why = ('would stop the nodes finding each other' if value == 'OFF'
               else 'discovers beyond this host' if value == 'SUBNET'
               else 'not a range: rcl knows LOCALHOST, SUBNET, OFF and SYSTEM_DEFAULT')
        found.append(Conflict(RANGE, value, why))
    for name, why in REACHING.items():
        if value := _value(environ, name):
            found.append(Conflict(name, value, why))
    for name in PROFILE_VARIABLES:
        if (value := _value(environ, name)) and not _same_file(value, profile):
            found.append(Conflict(name, value, 'another Fast DDS profile'))
    if (value := _value(environ, RMW)) and value not in FASTDDS_RMWS:
        found.append(Conflict(RMW, value, 'does not read the Fast DDS profile'))
    return found


def loopback_environment(environ: Mapping[str, str], profile: Path | None = None
                         ) -> dict[str, str]:
    """Return a copy of ``environ`` made loopback-only, replacing whatever it held.

    Every variable of :data:`REACHING` and :data:`REMOVED`, the opt-out and any other profile
    go; the profile variables, ``SKIP_DEFAULT_XML_FILE=1`` and the range are set; an RMW that
    does not read the profile becomes ``rmw_fastrtps_cpp``. Everything else is kept. Raises
    :class:`NetworkSettingError` if the profile file does not exist.
    """
    profile = find_profile(environ) if profile is None else profile
    if not profile.is_file():
        msg = f'the loopback-only Fast DDS profile {profile} does not exist'
        raise NetworkSettingError(msg)
    drop = {*REACHING, *REMOVED, *PROFILE_VARIABLES, OPT_OUT}
    env = {name: value for name, value in environ.items() if name not in drop}
    if _value(env, RMW) not in ('', *FASTDDS_RMWS):
        env[RMW] = FASTDDS_RMWS[0]
    env[RANGE] = RANGE_VALUE
    env[SKIP_CWD_PROFILE] = '1'
    env.update(profile_variables(profile, env))
    return env


def _refusal(found: Sequence[Conflict], tool: str) -> str:
    settings = ', '.join(str(c) for c in found)
    verb, pronoun = ('is', 'it') if len(found) == 1 else ('are', 'them')
    return (f'{settings} {verb} set, but {tool} keeps ROS 2 on loopback (docs/security.md): '
            f'unset {pronoun}, or set {OPT_OUT}=1 to use the network settings as they are')


def checked_environment(environ: Mapping[str, str], tool: str, profile: Path | None = None
                        ) -> dict[str, str]:
    """Return :func:`loopback_environment` of ``environ``, refusing settings it would replace.

    Raises :class:`NetworkSettingError` (one line naming each such variable and its value, and
    ``tool``). With ``MONOWHEEL_ALLOW_NETWORK=1`` nothing is refused or replaced and the profile
    is not used; an unset range becomes LOCALHOST, as before the profile existed.
    """
    opt_out = _value(environ, OPT_OUT)
    if opt_out == '1':
        env = dict(environ)
        if not _value(env, RANGE):
            env[RANGE] = 'LOCALHOST'
        return env
    if opt_out not in ('', '0'):
        msg = (f'{OPT_OUT}={opt_out}: must be 1 (use the network settings as they are) or 0 '
               '(loopback only, the default)')
        raise NetworkSettingError(msg)
    profile = find_profile(environ) if profile is None else profile
    found = conflicts(environ, profile)
    if found:
        raise NetworkSettingError(_refusal(found, tool))
    return loopback_environment(environ, profile)


def _apply(environ: MutableMapping[str, str], env: Mapping[str, str]) -> None:
    """Make ``environ`` hold exactly ``env``."""
    for name in [n for n in environ if n not in env]:
        del environ[name]
    for name, value in env.items():
        if environ.get(name) != value:
            environ[name] = value


def apply_checked_environment(tool: str, environ: MutableMapping[str, str] | None = None,
                              profile: Path | None = None) -> None:
    """Apply :func:`checked_environment` to ``environ`` (default: this process's), in place.

    Call it before rclpy initialises: rcl reads the range and Fast DDS the profile variables
    when the first node is created. Raises :class:`NetworkSettingError` and leaves ``environ``
    as it was if a setting is refused.
    """
    environ = os.environ if environ is None else environ
    _apply(environ, checked_environment(environ, tool, profile))


def _shell_commands(before: Mapping[str, str], after: Mapping[str, str]) -> list[str]:
    lines = [f'unset {name}' for name in sorted(before) if name not in after]
    lines += [f'export {name}={shlex.quote(value)}' for name, value in sorted(after.items())
              if before.get(name) != value]
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Print shell commands that make the environment loopback-only; 0, or 2 if refused."""
    parser = argparse.ArgumentParser(
        prog='python -m monowheel_sim.ros_environment',
        description='Print the POSIX shell commands (export/unset) that make this environment '
                    'loopback-only for ROS 2 with Fast DDS (docs/security.md); use them with '
                    'eval "$(python3 -m monowheel_sim.ros_environment)". Inherited settings '
                    f'that reach further are refused unless {OPT_OUT}=1.')
    parser.add_argument('--replace', action='store_true',
                        help='replace such settings (and ignore the opt-out) instead of '
                             'refusing them, with a note per replaced setting on stderr')
    parser.add_argument('--tag', default='ros_environment',
                        help='name to start the notes and the error with (default: %(default)s)')
    args = parser.parse_args(argv)
    environ = dict(os.environ)
    try:
        if args.replace:
            profile = find_profile(environ)
            notes = [str(c) for c in conflicts(environ, profile)]
            if _value(environ, OPT_OUT):
                notes.append(f'{OPT_OUT}={_value(environ, OPT_OUT)} (no opt-out here)')
            for note in notes:
                print(f'[{args.tag}] replacing inherited {note}: this runs ROS 2 on loopback '
                      'only', file=sys.stderr)
            env = loopback_environment(environ, profile)
        else:
            env = checked_environment(environ, args.tag)
    except NetworkSettingError as exc:
        print(f'{args.tag}: error: {exc}', file=sys.stderr)
        return 2
    for line in _shell_commands(environ, env):
        print(line)
    return 0


if __name__ == '__main__':
    sys.exit(main())
