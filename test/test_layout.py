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
"""The package's rooms, read from the import statements (every one, at any depth of the code).

No node imports another node (what they share is in ``nodes/interfaces.py``), and the model
core imports nothing of the package outside ``monowheel_sim/model/``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / 'monowheel_sim'
NODES = ('sim_node', 'controller_node', 'teleop_node')


def module_name(path: Path) -> str:
    """Return the dotted module name of a file of the package (``monowheel_sim.nodes.x``)."""
    parts = path.relative_to(PACKAGE.parent).with_suffix('').parts
    return '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)


def _type_checking(node: ast.AST) -> bool:
    """Whether ``node`` is an ``if TYPE_CHECKING:`` block."""
    return (isinstance(node, ast.If) and isinstance(node.test, ast.Name)
            and node.test.id == 'TYPE_CHECKING')


def imports(path: Path, *, types: bool = True) -> set[str]:
    """Return the package modules that ``path`` imports, relative imports resolved.

    Imports at any depth count (in functions too); with ``types`` false those in an
    ``if TYPE_CHECKING:`` block (for annotations only) do not.
    """
    here = module_name(path).split('.')
    if path.name != '__init__.py':
        here = here[:-1]  # the package the module is in
    tree = ast.parse(path.read_text(encoding='utf-8'))
    if not types:
        for block in [n for n in ast.walk(tree) if _type_checking(n)]:
            assert isinstance(block, ast.If)
            block.body = []
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith('monowheel_sim'))
        elif isinstance(node, ast.ImportFrom):
            base = (here[:len(here) - node.level + 1] if node.level else [])
            target = '.'.join([*base, *(node.module.split('.') if node.module else [])])
            if not target.startswith('monowheel_sim'):
                continue
            found.add(target)
            # "from . import messages": the names may be modules themselves.
            found.update(f'{target}.{a.name}' for a in node.names)
    return found


def test_the_import_reader_resolves_relative_imports(tmp_path: Path) -> None:
    # The reader itself, on the file that motivated it: teleop imported controller_node.
    teleop = PACKAGE / 'nodes' / 'teleop_node.py'
    assert 'monowheel_sim.nodes.interfaces' in imports(teleop)
    assert 'monowheel_sim.config.teleop' in imports(teleop)


@pytest.mark.parametrize('node', NODES)
def test_no_node_imports_another(node: str) -> None:
    path = PACKAGE / 'nodes' / f'{node}.py'
    others = {f'monowheel_sim.nodes.{n}' for n in NODES if n != node}
    assert not imports(path) & others


def test_the_model_imports_nothing_of_the_package_outside_it() -> None:
    for path in sorted((PACKAGE / 'model').glob('*.py')):
        outside = {m for m in imports(path) if not m.startswith('monowheel_sim.model')}
        assert not outside, (path.name, outside)


def cycle(modules: dict[str, set[str]]) -> list[str] | None:
    """Return one import cycle among ``modules`` (name -> what it imports), or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(name: str) -> list[str] | None:
        state[name] = 1
        path.append(name)
        for dep in sorted(modules.get(name, set())):
            if state.get(dep) == 1:
                return [*path[path.index(dep):], dep]
            if dep in modules and dep not in state:
                found = visit(dep)
                if found:
                    return found
        path.pop()
        state[name] = 2
        return None

    for name in sorted(modules):
        if name not in state:
            found = visit(name)
            if found:
                return found
    return None


def test_the_cycle_finder_finds_a_cycle() -> None:
    assert cycle({'a': {'b'}, 'b': {'c'}, 'c': {'a'}}) == ['a', 'b', 'c', 'a']
    assert cycle({'a': {'b'}, 'b': {'c'}, 'c': set()}) is None


def test_the_model_has_no_import_cycle() -> None:
    # Every import that runs counts, at import or at call time. (For annotations only,
    # powertrain names dynamics' Coefficients: the one edge left against the floors.)
    files = [p for p in (PACKAGE / 'model').glob('*.py') if p.name != '__init__.py']
    assert cycle({module_name(p): imports(p, types=False) for p in files}) is None
    # The equations (dynamics) do not know their integrator, and the integrator does not know
    # the facade (monowheel), not even for its annotations.
    every = {module_name(p): imports(p) for p in files}
    assert 'monowheel_sim.model.integrator' not in every['monowheel_sim.model.dynamics']
    assert not every['monowheel_sim.model.integrator'] & {'monowheel_sim.model.monowheel',
                                                          'monowheel_sim.model'}


def test_the_world_is_ros_free_and_stands_on_model_and_config() -> None:
    for path in sorted((PACKAGE / 'world').glob('*.py')):
        ours = {m for m in imports(path) if not m.startswith(('monowheel_sim.world',
                                                              'monowheel_sim.model',
                                                              'monowheel_sim.config'))}
        assert not ours, (path.name, ours)
        tree = ast.parse(path.read_text(encoding='utf-8'))
        roots = {a.name.split('.')[0] for n in ast.walk(tree) if isinstance(n, ast.Import)
                 for a in n.names}
        roots |= {n.module.split('.')[0] for n in ast.walk(tree)
                  if isinstance(n, ast.ImportFrom) and n.module and not n.level}
        assert not roots & {'rclpy', 'std_msgs', 'sensor_msgs', 'diagnostic_msgs'}, path.name


def test_the_package_has_no_import_cycle() -> None:
    # Every import that runs, at import or at call time, across all rooms (a module importing
    # its own package, ``from . import x``, is not an edge). plot imports animate when it
    # animates; animate names plot's RunData for its annotations only.
    modules = {}
    for path in PACKAGE.rglob('*.py'):
        name = module_name(path)
        modules[name] = {m for m in imports(path, types=False)
                         if m != name and not name.startswith(m + '.')}
    assert cycle(modules) is None
