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
"""Regenerate the files derived from the declarations (parameters, options).

``python -m monowheel_sim.tools.generate`` rewrites ``config/monowheel.yaml`` and the parameter
table in ``docs/model.md`` from :data:`monowheel_sim.model.params.PARAMETER_SPECS`;
the world and vehicle option tables in ``docs/ros_interfaces.md``
from :class:`~monowheel_sim.config.WorldOptions` and
:class:`~monowheel_sim.config.VehicleOptions`; ``config/controller.yaml`` and the controller and
teleop tables in ``docs/control.md`` from
:class:`~monowheel_sim.config.controller.ControllerOptions` and
:class:`~monowheel_sim.config.teleop.TeleopOptions`; and ``urdf/monowheel.urdf`` (the default
vehicle's robot description, :func:`monowheel_sim.config.description.render_urdf`). With
``--check`` it only reports whether they are up to date (the test suite runs that).
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys

from ..config import (
    Option,
    VehicleOptions,
    WorldOptions,
    render_parameter_file,
)
from ..config.controller import CONTROLLER_OPTIONS, render_controller_file
from ..config.description import render_urdf
from ..config.teleop import TeleopOptions
from ..model.params import PARAMETER_SPECS

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / 'config' / 'monowheel.yaml'
MODEL_DOC = ROOT / 'docs' / 'model.md'
BEGIN = '<!-- BEGIN PARAMETER TABLE (generated: python -m monowheel_sim.tools.generate) -->'
END = '<!-- END PARAMETER TABLE -->'
INTERFACES_DOC = ROOT / 'docs' / 'ros_interfaces.md'
CONTROLLER_CONFIG = ROOT / 'config' / 'controller.yaml'
CONTROL_DOC = ROOT / 'docs' / 'control.md'
URDF = ROOT / 'urdf' / 'monowheel.urdf'


def markers(what: str) -> tuple[str, str]:
    """Return the BEGIN and END comment lines around the generated table ``what``."""
    return (f'<!-- BEGIN {what} (generated: python -m monowheel_sim.tools.generate) -->',
            f'<!-- END {what} -->')


def parameter_table() -> str:
    """Markdown table of every vehicle parameter: name, symbol, unit, default, rule, basis."""
    rows = ['| parameter | paper symbol | unit | default | valid | basis | meaning |',
            '| --- | --- | --- | --- | --- | --- | --- |']
    for s in PARAMETER_SPECS:
        rows.append(f'| `{s.name}` | {s.symbol} | {s.unit} | {s.default:g} | {s.rule_text} '
                    f'| {s.basis} | {s.description} |')
    return '\n'.join(rows)


def node_parameter_table(options: tuple[Option, ...]) -> str:
    """Markdown table of a node's own parameters: name, type, default, unit, rule, meaning."""
    rows = ['| parameter | type | default | unit | valid | run time | meaning |',
            '| --- | --- | --- | --- | --- | --- | --- |']
    for o in options:
        default = (str(o.default).lower() if isinstance(o.default, bool)
                   else f'`{o.default}`' if isinstance(o.default, str)
                   else f'`{list(o.default)}`' if isinstance(o.default, tuple)
                   else f'{o.default:g}')
        when = 'read-only' if o.read_only else 'changeable'
        rows.append(f'| `{o.name}` | {o.kind} | {default} | {o.unit} | {o.rule_text} | {when} '
                    f'| {o.description} |')
    return '\n'.join(rows)


def _render_between(path: Path, text: str, begin: str, end: str, table: str) -> str:
    head, sep, rest = text.partition(begin)
    _, sep2, tail = rest.partition(end)
    if not sep or not sep2:
        msg = f'{path}: markers for the generated table not found ({begin})'
        raise SystemExit(msg)
    return f'{head}{begin}\n{table}\n{end}{tail}'


def render_tables(path: Path, text: str, tables: dict[str, str]) -> str:
    """Return ``text`` with each table of ``tables`` ({what: table}) between its markers."""
    for what, table in tables.items():
        text = _render_between(path, text, *markers(what), table)
    return text


def render_model_doc(text: str) -> str:
    """Return ``text`` with the generated table between the BEGIN and END markers."""
    return _render_between(MODEL_DOC, text, BEGIN, END, parameter_table())


def interfaces_tables() -> dict[str, str]:
    """Return the generated tables of docs/ros_interfaces.md, by name."""
    return {
        'WORLD PARAMETER TABLE': node_parameter_table(WorldOptions.declarations()),
        'VEHICLE PARAMETER TABLE': node_parameter_table(VehicleOptions.declarations()),
    }


def control_tables() -> dict[str, str]:
    """Return the generated tables of docs/control.md, by name."""
    return {
        'CONTROLLER PARAMETER TABLE': node_parameter_table(CONTROLLER_OPTIONS),
        'TELEOP PARAMETER TABLE': node_parameter_table(TeleopOptions.declarations()),
    }


def render_interfaces_doc(text: str) -> str:
    """Return ``text`` with the world and vehicle option tables between their markers."""
    return render_tables(INTERFACES_DOC, text, interfaces_tables())


def render_control_doc(text: str) -> str:
    """Return ``text`` with the controller and teleop tables between their markers."""
    return render_tables(CONTROL_DOC, text, control_tables())


def main(argv: list[str] | None = None) -> int:
    """Rewrite (or with --check, verify) the generated files; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--check', action='store_true',
                        help='only check that the files are up to date (exit 1 if not)')
    args = parser.parse_args(argv)
    wanted = {CONFIG: render_parameter_file(), MODEL_DOC: render_model_doc(
        MODEL_DOC.read_text(encoding='utf-8')), INTERFACES_DOC: render_interfaces_doc(
        INTERFACES_DOC.read_text(encoding='utf-8')),
        CONTROLLER_CONFIG: render_controller_file(node_name='/**/controller_node'),
        CONTROL_DOC: render_control_doc(CONTROL_DOC.read_text(encoding='utf-8')),
        URDF: render_urdf()}
    stale = [path for path, text in wanted.items()
             if not path.exists() or path.read_text(encoding='utf-8') != text]
    if args.check:
        for path in stale:
            print(f'{path} is out of date: run python -m monowheel_sim.tools.generate',
                  file=sys.stderr)
        return 1 if stale else 0
    for path in stale:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(wanted[path], encoding='utf-8')
        print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
