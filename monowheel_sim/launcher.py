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
"""Entry points of the console scripts: Ctrl-C is quiet from the first import on.

A console script imports its ``main`` before calling it, and the nodes' modules import rclpy,
which takes a few tenths of a second; Ctrl-C then would end in a ``KeyboardInterrupt``
traceback. Each script therefore enters here: this module imports nothing heavy, imports the
tool's module while SIGINT is deferred, and turns a ``KeyboardInterrupt`` at any later moment
into a quiet exit: status 0 for the nodes (as a node stopped by Ctrl-C while spinning), 130 for
the other tools (interrupted, as a shell reports SIGINT). What Python does before the script's
first line is outside the package's reach: the interpreter's start-up and the site packages'
``.pth`` hooks (in the PyPI venv, the ROS wheels' bootstrapper re-executes Python there), about
the first 0.1 s, during which a SIGINT can still end in Python's own traceback.
"""

from __future__ import annotations

from collections.abc import Callable
import importlib
import signal
import sys

__all__ = ['ENTRY_POINTS', 'analyze', 'controller_node', 'demo', 'plot', 'record', 'scene',
           'sim_node', 'simulate', 'teleop_node']

#: Console script name -> (module, function, exit status after Ctrl-C).
ENTRY_POINTS: dict[str, tuple[str, str, int]] = {
    'sim_node': ('monowheel_sim.nodes.sim_node', 'main', 0),
    'controller_node': ('monowheel_sim.nodes.controller_node', 'main', 0),
    'teleop_node': ('monowheel_sim.nodes.teleop_node', 'main', 0),
    'simulate': ('monowheel_sim.tools.simulate', 'main', 130),
    'analyze': ('monowheel_sim.tools.analyze', 'main', 130),
    'demo': ('monowheel_sim.tools.demo', 'main', 130),
    'record': ('monowheel_sim.tools.record', 'main', 130),
    'plot': ('monowheel_sim.tools.plot', 'main', 130),
    'scene': ('monowheel_sim.tools.scene', 'main', 130),
}


def run(name: str) -> int:
    """Import and run console script ``name``; a Ctrl-C anywhere is a quiet exit.

    During the imports SIGINT only sets a flag (a ``KeyboardInterrupt`` inside a C extension's
    initialisation would surface as an ``ImportError``); the script then ends right after them.
    """
    module, function, interrupted = ENTRY_POINTS[name]
    pending: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, _frame: pending.append(signum))
    try:
        main: Callable[[], int | None] = getattr(importlib.import_module(module), function)
    finally:
        signal.signal(signal.SIGINT, previous)
    if pending:
        return interrupted
    try:
        status = main()
    except KeyboardInterrupt:
        return interrupted
    return 0 if status is None else int(status)


def _entry(name: str) -> Callable[[], int]:
    def entry() -> int:
        return run(name)

    entry.__name__ = entry.__qualname__ = name
    entry.__doc__ = f'The ``{name}`` console script (``{ENTRY_POINTS[name][0]}``).'
    return entry


sim_node = _entry('sim_node')
controller_node = _entry('controller_node')
teleop_node = _entry('teleop_node')
simulate = _entry('simulate')
analyze = _entry('analyze')
demo = _entry('demo')
record = _entry('record')
plot = _entry('plot')
scene = _entry('scene')


if __name__ == '__main__':
    if len(sys.argv) < 2 or sys.argv[1] not in ENTRY_POINTS:
        print(f'usage: python -m monowheel_sim.launcher {{{",".join(ENTRY_POINTS)}}} [ARGS]',
              file=sys.stderr)
        sys.exit(2)
    script = sys.argv.pop(1)
    sys.exit(run(script))
