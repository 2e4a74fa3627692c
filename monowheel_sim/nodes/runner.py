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
"""The ``main`` of a long-running node, written once (ros2/examples' pattern).

Initialise rclpy, build the node, spin until Ctrl-C or SIGTERM, and shut down without a
traceback. Every start-up error is one line on stderr, ``[FATAL] [<node>]: ...``, naming the
file or the parameter, and exit status 2:

* the parameter files given with ``--params-file`` are read first with rcl's rules
  (:mod:`monowheel_sim.config.rcl_yaml`): a missing, unreadable or malformed file, a value
  missing, a mixed-type sequence;
* whatever rcl itself refuses while parsing the ROS arguments (e.g. ``-p x:=``): rcl's own
  message, which rcl also logs as an extra ``[ERROR]`` line; that line is held back and only
  its content is shown, in the one line;
* a parameter file that gives the node nothing (checked by the node, which knows its fully
  qualified name), an unknown parameter, a value of the wrong type or out of its range.

SIGINT at any moment, during start-up too, ends the node quietly with status 0 (the console
scripts enter through :mod:`monowheel_sim.launcher`, which also covers the imports).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
import os
import re
import signal
import sys
import tempfile
from typing import Any
import warnings

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node

from ..config import ParameterFileError, read_parameter_files
from ..model import ParameterError

__all__ = ['StartupError', 'check_overrides', 'init_rclpy', 'parameter_files', 'ros_flags',
           'spin_node']

#: rcl's flags that take the next argument (rcl/arguments.h); only --params-file matters here.
_FLAGS_WITH_VALUE = frozenset(('--param', '-p', '--remap', '-r', '--params-file',
                               '--log-level', '--log-config-file', '--enclave', '-e',
                               '--log-file-name'))
_RCL_SOURCE = re.compile(r', at /\S+:\d+')


class StartupError(Exception):
    """A start-up failure to report in one line (the message says what and where)."""


def ros_flags(args: Sequence[str]) -> list[tuple[str, str | None]]:
    """Return the (flag, value) pairs of the ROS arguments of ``args``, in order.

    ROS arguments are those between ``--ros-args`` and ``--`` (or the end), as rcl parses
    them; ``args[0]`` is the program name. ``value`` is None for a trailing flag without one.
    """
    flags: list[tuple[str, str | None]] = []
    in_ros_args = False
    i = 1
    while i < len(args):
        arg = args[i]
        if arg == '--ros-args':
            in_ros_args = True
        elif arg == '--' and in_ros_args:
            in_ros_args = False
        elif in_ros_args and arg in _FLAGS_WITH_VALUE:
            flags.append((arg, args[i + 1] if i + 1 < len(args) else None))
            i += 1
        i += 1
    return flags


def parameter_files(args: Sequence[str]) -> list[str]:
    """Return the ``--params-file`` paths among the ROS arguments of ``args``, in order."""
    return [v for f, v in ros_flags(args) if f == '--params-file' and v is not None]


def init_rclpy(args: Sequence[str]) -> None:
    """``rclpy.init(args=args)``; a refusal raises :class:`StartupError` with rcl's reason.

    rcl logs its own ``[ERROR] ... Failed to parse global arguments`` line before raising;
    stderr is held in a file during the call and passed on only if the call succeeds, so a
    refusal is reported once, by the caller.
    """
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as held:
        os.dup2(held.fileno(), 2)
        try:
            rclpy.init(args=list(args))
        except Exception as exc:  # rclpy's RCLError types are not public
            os.dup2(saved, 2)
            os.close(saved)
            reason = _RCL_SOURCE.sub('', str(exc)).strip()
            reason = ' '.join(reason.removeprefix('failed to initialize rcl: ').split())
            what = 'invalid ROS arguments' if reason.startswith("Couldn't parse") else \
                'cannot start ROS 2'
            raise StartupError(f'{what}: {reason}') from None
        os.dup2(saved, 2)
        os.close(saved)
        held.seek(0)
        text = held.read()
    if text:
        sys.stderr.buffer.write(text)
        sys.stderr.flush()


def check_overrides(args: Sequence[str]) -> None:
    """Refuse ``-p`` rules without a value (rcl's own message says only "error not set")."""
    for flag, rule in ros_flags(args):
        if flag in ('-p', '--param') and rule is not None and (
                rule.endswith(':=') or ':=' not in rule):
            msg = (f'invalid ROS arguments: {flag} {rule}: a parameter override is '
                   'NAME:=VALUE (or NODE:NAME:=VALUE) with a value after ":="')
            raise StartupError(msg)


def _valueless(files: Sequence[str], args: Sequence[str]) -> list[str]:
    """Parameters given without a value: in a file (any section) or as ``-p name:=[]``."""
    found = []
    store = read_parameter_files(files)
    for section in store.sections:
        for pname, value in section.values().items():
            if value is None:
                found.append(f'{pname} ({", ".join(section.sources)}, section {section.name})')
    for flag, rule in ros_flags(args):
        if flag in ('-p', '--param') and rule is not None and ':=' in rule:
            head, _, value = rule.partition(':=')
            if value.replace(' ', '') == '[]':
                found.append(f'{head.rsplit(":", 1)[-1]} ({flag} {rule})')
    return found


def _fatal(name: str, message: str) -> None:
    print(f'[FATAL] [{name}]: {" ".join(message.split())}', file=sys.stderr, flush=True)


def spin_node(factory: Callable[..., Node], name: str, args: Sequence[str] | None = None
              ) -> int:
    """Run the node ``factory(parameter_files=..., overrides=...)`` builds; return the status.

    0 after Ctrl-C or SIGTERM; 2 for any start-up error (module docstring), reported in one
    line. ``args`` are the command-line arguments (``sys.argv`` if None).
    """
    argv = list(sys.argv if args is None else args)
    node: Any = None
    status = 0
    initialised = False
    try:
        files = parameter_files(argv)
        read_parameter_files(files)  # rcl's reading, with our messages
        check_overrides(argv)
        init_rclpy(argv)
        initialised = True
        try:
            overrides = tuple(v for f, v in ros_flags(argv) if f in ('-p', '--param') and v)
            # rclpy warns about the clean-up of a node the middleware refused; the refusal
            # itself is the one line. Warnings of a node that starts are shown as usual.
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter('always')
                node = factory(parameter_files=tuple(files), overrides=overrides)
            for w in caught:
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)
        except _rclpy.RCLError as exc:  # the middleware refused the node (e.g. SROS2)
            reason = ' '.join(_RCL_SOURCE.sub('', str(exc)).split())
            raise StartupError(f'cannot create the node: {reason}') from None
        except ValueError as exc:
            if 'PARAMETER_NOT_SET' not in str(exc):
                raise
            # rclpy refuses to declare an override without a value (``x: []``, ``-p x:=[]``)
            # before the node's own checks run; name what has no value.
            missing = ', '.join(_valueless(files, argv)) or 'one of them'
            msg = (f'invalid parameter: no value for {missing}: an empty list has no type, '
                   'and rclpy cannot declare a parameter without one')
            raise StartupError(msg) from None
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ParameterFileError as exc:
        _fatal(name, str(exc))
        status = 2
    except ParameterError as exc:
        _fatal(name, f'invalid parameter: {exc}')
        status = 2
    except StartupError as exc:
        _fatal(name, str(exc))
        status = 2
    except Exception:
        # A signal shuts the context down at any moment; a callback that was publishing then
        # fails with an RCLError. That is a normal shutdown, anything else is a bug.
        if not initialised or rclpy.ok():
            raise
    finally:
        # A second Ctrl-C (ros2 launch sends one to every node) must not cut the shutdown
        # short with a traceback: the node is going anyway.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return status
