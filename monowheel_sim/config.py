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
"""ROS 2 parameter files (YAML) for the vehicle: reading, validating and rendering.

A parameter file has the ROS 2 layout that ``--ros-args --params-file`` accepts::

    sim_node:
      ros__parameters:
        wheel_radius: 0.75
        ...

``/**`` (all nodes) sections are honoured too; a section named for the node overrides them.
This module does not import ROS: offline tools read the same file the node does.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
import json
from pathlib import Path
from typing import Any

import yaml

from .model.errors import ParameterError
from .model.params import PARAMETER_NAMES, PARAMETER_SPECS, MonowheelParams
from .sim_options import SIM_OPTION_NAMES, SIM_OPTIONS

__all__ = ['load_parameter_file', 'load_vehicle', 'render_parameter_file', 'vehicle_from_values',
           'yaml_scalar']

DEFAULT_NODE = 'sim_node'


def load_parameter_file(path: str | Path, node_name: str = DEFAULT_NODE) -> dict[str, Any]:
    """Return the ``ros__parameters`` of ``node_name`` in a ROS 2 parameter file.

    Raises :class:`ParameterError` with the file name for an unreadable or malformed file, or
    one without parameters for the node.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8')
    except OSError as exc:
        msg = f'{path}: cannot read parameter file: {exc.strerror}'
        raise ParameterError(msg) from exc
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        where = ''
        mark = getattr(exc, 'problem_mark', None)
        if mark is not None:
            where = f' at line {mark.line + 1}, column {mark.column + 1}'
        problem = getattr(exc, 'problem', None) or 'invalid YAML'
        msg = f'{path}: malformed YAML{where}: {problem}'
        raise ParameterError(msg) from exc
    if not isinstance(doc, dict):
        msg = f'{path}: expected a mapping of node names to ros__parameters'
        raise ParameterError(msg)
    merged: dict[str, Any] = {}
    found = False
    for key in ('/**', node_name, '/' + node_name.lstrip('/')):
        section = doc.get(key)
        if section is None:
            continue
        if not isinstance(section, dict) or not isinstance(
                section.get('ros__parameters'), dict):
            msg = f'{path}: section {key!r} must hold a ros__parameters mapping'
            raise ParameterError(msg)
        merged.update(section['ros__parameters'])
        found = True
    if not found:
        msg = f'{path}: no parameters for node {node_name!r} (expected {node_name}: or /**:)'
        raise ParameterError(msg)
    return merged


def vehicle_from_values(values: Mapping[str, Any],
                        other_keys: Collection[str] = ()) -> MonowheelParams:
    """Build :class:`MonowheelParams` from parameter values, ignoring ``other_keys``.

    Any key that is neither a vehicle parameter nor in ``other_keys`` is an error: a misspelt
    parameter must never silently fall back to its default.
    """
    unknown = sorted(set(values) - set(PARAMETER_NAMES) - set(other_keys))
    if unknown:
        msg = f'{unknown[0]}: unknown parameter'
        raise ParameterError(msg)
    return MonowheelParams.from_mapping({k: v for k, v in values.items()
                                         if k in PARAMETER_NAMES})


def load_vehicle(path: str | Path, node_name: str = DEFAULT_NODE,
                 other_keys: Collection[str] = SIM_OPTION_NAMES) -> MonowheelParams:
    """Read a parameter file and return the validated vehicle; errors name file and parameter.

    ``other_keys`` (by default the simulation node's own parameters,
    :data:`monowheel_sim.sim_options.SIM_OPTION_NAMES`) may appear in the file and are ignored.
    """
    values = load_parameter_file(path, node_name)
    try:
        return vehicle_from_values(values, other_keys)
    except ParameterError as exc:
        msg = f'{path}: {exc}'
        raise ParameterError(msg) from exc


def _yaml_float(x: float) -> str:
    # repr round-trips exactly; YAML needs a dot or exponent to read a float back as float.
    text = repr(float(x))
    return text if any(c in text for c in '.eEn') else text + '.0'


def yaml_scalar(value: float | bool | str) -> str:
    """Format a parameter value as a YAML scalar that reads back as the same type and value."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return json.dumps(value)  # a double-quoted JSON string is a valid YAML scalar
    return _yaml_float(value)


def render_parameter_file(params: MonowheelParams | None = None,
                          node_name: str = DEFAULT_NODE, *,
                          options: Mapping[str, Any] | None = None,
                          include_node_options: bool = True) -> str:
    """Render a commented ROS 2 parameter file for the vehicle (the format of config/).

    With ``include_node_options`` (the default) the simulation node's own parameters follow the
    vehicle's, with the values in ``options`` (others at their defaults,
    :data:`monowheel_sim.sim_options.SIM_OPTIONS`).
    """
    p = params if params is not None else MonowheelParams()
    lines = [
        '# Monowheel vehicle parameters (ROS 2 parameter file).',
        '# Generated from monowheel_sim/model/params.py by',
        '#   python -m monowheel_sim.tools.generate',
        '# Edit a copy for another vehicle; units are SI, angles in radians.',
        f'{node_name}:',
        '  ros__parameters:',
    ]
    width = max(len(s.name) for s in PARAMETER_SPECS)
    for spec in PARAMETER_SPECS:
        value = _yaml_float(getattr(p, spec.name))
        lines.append(f'    {spec.name + ":":<{width + 1}} {value:<20} '
                     f'# [{spec.unit}] {spec.symbol}: {spec.description} ({spec.basis})')
    if include_node_options:
        values = dict(options or {})
        unknown = sorted(set(values) - set(SIM_OPTION_NAMES))
        if unknown:
            msg = f'{unknown[0]}: unknown node parameter'
            raise ParameterError(msg)
        lines.append('    # The simulation node\'s own parameters (monowheel_sim/sim_options.py);')
        lines.append('    # "read-only" ones can only be set at start-up.')
        width = max(len(o.name) for o in SIM_OPTIONS)
        for o in SIM_OPTIONS:
            value = yaml_scalar(o.check(values.get(o.name, o.default)))
            ro = ', read-only' if o.read_only else ''
            lines.append(f'    {o.name + ":":<{width + 1}} {value:<20} '
                         f'# [{o.unit}] {o.description} ({o.rule_text}{ro})')
    return '\n'.join(lines) + '\n'
