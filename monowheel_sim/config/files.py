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
"""ROS 2 parameter files (YAML): reading with rcl's rules, validating, rendering.

A parameter file has the layout that ``--ros-args --params-file`` accepts::

    /**/sim_node:
      ros__parameters:
        wheel_radius: 0.75
        ...

It is read exactly as rcl reads it for the node (:mod:`monowheel_sim.config.rcl_yaml`): a
section applies to a node by its fully qualified name (``/**/sim_node`` to ``sim_node`` in
any namespace, ``sim_node`` only in the root namespace, ``/mw1/sim_node``, ``/**`` to every
node), matching sections merge in file order, and scalars are typed as rcl types them
(``6e3`` is a double). A file that gives the node nothing is an error here, never a silent
fall-back to the defaults. This module does not import ROS: the offline tools read the same
file the node does, the same way.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
import json
from pathlib import Path
from typing import Any

from ..model.errors import ParameterError
from ..model.params import PARAMETER_NAMES, PARAMETER_SPECS, MonowheelParams
from .options import Option
from .rcl_yaml import (
    ParameterFileError,
    ParameterStore,
    ParameterValue,
    node_fqn,
    section_matches,
)
from .vehicle import SIM_NODE_OPTION_NAMES, VehicleOptions
from .world import WorldOptions

__all__ = ['DEFAULT_NODE', 'DEFAULT_SECTION', 'SIM_NODE_OPTIONS', 'VEHICLE_SECTION',
           'ParameterFileError', 'ParameterStore', 'load_parameter_file',
           'load_vehicle', 'node_fqn', 'parameters_for_node', 'read_parameter_files',
           'render_parameter_file', 'section_matches',
           'vehicle_from_values', 'yaml_scalar']

#: The simulation node's fully qualified name in the root namespace.
DEFAULT_NODE = '/sim_node'
#: The section of the generated files' node options: sim_node in any namespace.
DEFAULT_SECTION = '/**/sim_node'
#: The section of the generated files' vehicle: every node given the file, in any namespace.
VEHICLE_SECTION = '/**'
#: ``sim_node``'s own options: the world's, then its vehicle's.
SIM_NODE_OPTIONS: tuple[Option, ...] = WorldOptions.declarations() + VehicleOptions.declarations()


def read_parameter_files(paths: Sequence[str | Path]) -> ParameterStore:
    """Parse parameter files into one store, in the order given (as ``--params-file`` s).

    Raises :class:`ParameterFileError` naming the file for an unreadable file or one that
    rcl would refuse (malformed YAML, a value before ``ros__parameters``, an invalid node
    name, a value missing, a mixed-type sequence, an alias).
    """
    store = ParameterStore()
    for path in paths:
        store.add_file(path)
    return store


def parameters_for_node(store: ParameterStore, path: str | Path, node: str
                        ) -> dict[str, ParameterValue]:
    """Return the parameters that the file ``path`` (parsed into ``store``) gives ``node``.

    ``node`` is a node name or fully qualified name. Raises :class:`ParameterFileError`
    with the file and the sections it holds when the file gives the node nothing: an empty
    or comment-only file, no section that matches the node, or matching sections without
    parameters.
    """
    fqn = node_fqn(node)
    names = store.section_names
    if not names:
        msg = f'{path}: no parameters at all (empty, or comments only)'
        raise ParameterFileError(msg)
    matching = store.matching(fqn)
    found = ', '.join(f'{n}:' for n in names)
    if not matching:
        base = fqn.rsplit('/', 1)[-1]
        msg = (f'{path}: no section for node {fqn} (sections: {found}); a section applies by '
               f'the node\'s fully qualified name: /**/{base}: in any namespace, {fqn}: '
               'exactly')
        raise ParameterFileError(msg)
    values = store.parameters_for(fqn)
    if not values:
        msg = (f'{path}: the sections for node {fqn} ({", ".join(s.name for s in matching)}) '
               'hold no parameters')
        raise ParameterFileError(msg)
    return values


def load_parameter_file(path: str | Path, node_name: str = DEFAULT_NODE
                        ) -> dict[str, ParameterValue]:
    """Return the parameters the file at ``path`` gives the node ``node_name``, as rcl does.

    ``node_name`` is a node name (``sim_node``, the root namespace) or a fully qualified
    name (``/mw1/sim_node``). Raises :class:`ParameterFileError` (a ``ParameterError``) with
    the file name for an unreadable or malformed file, or one that gives the node nothing.
    """
    store = read_parameter_files([path])
    return parameters_for_node(store, path, node_name)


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
                 other_keys: Collection[str] = SIM_NODE_OPTION_NAMES) -> MonowheelParams:
    """Read a parameter file and return the validated vehicle; errors name file and parameter.

    The file is read as the node ``node_name`` would read it (:func:`load_parameter_file`).
    ``other_keys`` (by default the simulation node's own parameters,
    :data:`monowheel_sim.config.vehicle.SIM_NODE_OPTION_NAMES`) may appear in the file and are
    ignored.
    """
    values = load_parameter_file(path, node_name)
    try:
        return vehicle_from_values(values, other_keys)
    except ParameterError as exc:
        msg = f'{path}: {exc}'
        raise ParameterFileError(msg) from exc


def _yaml_float(x: float) -> str:
    # repr round-trips exactly; YAML needs a dot or exponent to read a float back as float.
    text = repr(float(x))
    return text if any(c in text for c in '.eEn') else text + '.0'


def yaml_scalar(value: float | int | bool | str | tuple[str, ...]) -> str:
    """Format a parameter value as YAML that reads back as the same type and value.

    A tuple of strings becomes a flow sequence of double-quoted strings.
    """
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return json.dumps(value)  # a double-quoted JSON string is a valid YAML scalar
    if isinstance(value, tuple):
        return '[' + ', '.join(json.dumps(v) for v in value) + ']'
    if isinstance(value, int):
        return str(value)
    return _yaml_float(value)


def _option_lines(declared: tuple[Option, ...], values: Mapping[str, Any]) -> list[str]:
    """Commented ``name: value`` lines of options (values given, or their defaults)."""
    width = max(len(o.name) for o in declared)
    lines = []
    for o in declared:
        checked = o.check(values.get(o.name, o.default))
        ro = ', read-only' if o.read_only else ''
        if checked == ():  # rcl gives an empty list no type: the line is an example
            lines.append(f'    # {o.name}: [\'/mw2=vehicle_b.yaml\']  '
                         f'# [{o.unit}] {o.description} ({o.rule_text}{ro}; default: none)')
            continue
        value = yaml_scalar(checked)
        lines.append(f'    {o.name + ":":<{width + 1}} {value:<20} '
                     f'# [{o.unit}] {o.description} ({o.rule_text}{ro})')
    return lines


def render_parameter_file(params: MonowheelParams | None = None,
                          node_name: str = DEFAULT_SECTION, *,
                          vehicle_section: str = VEHICLE_SECTION,
                          options: Mapping[str, Any] | None = None,
                          include_node_options: bool = True) -> str:
    """Render a commented ROS 2 parameter file for the vehicle (the format of config/).

    The vehicle's parameters go in the section ``vehicle_section``, by default ``/**``: every
    node given the file (sim_node, and controller_node, which models the same vehicle) reads
    them, in any namespace. With ``include_node_options`` (the default) the simulation node's
    own parameters follow in the section ``node_name``, by default ``/**/sim_node`` (sim_node
    in any namespace), with the values in ``options`` (others at their defaults,
    :data:`SIM_NODE_OPTIONS`). The same name for both sections gives one section
    (``sim_node``: the root namespace only, the layout of earlier releases).
    """
    p = params if params is not None else MonowheelParams()
    lines = [
        '# Monowheel vehicle parameters (ROS 2 parameter file).',
        '# Generated from monowheel_sim/model/params.py by',
        '#   python -m monowheel_sim.tools.generate',
        '# Edit a copy for another vehicle; units are SI, angles in radians. Sections apply by',
        '# the node\'s fully qualified name: the node options to sim_node in any namespace; the',
        '# vehicle to every node given this file (sim_node, controller_node), in any namespace.',
        '# rcl merges matching sections in file order and adds -p overrides to the /** section:',
        '# keep /** last, so that a -p override wins over the section above it.',
    ]
    vehicle = [f'{vehicle_section}:', '  ros__parameters:']
    width = max(len(s.name) for s in PARAMETER_SPECS)
    for spec in PARAMETER_SPECS:
        value = _yaml_float(getattr(p, spec.name))
        vehicle.append(f'    {spec.name + ":":<{width + 1}} {value:<20} '
                       f'# [{spec.unit}] {spec.symbol}: {spec.description} ({spec.basis})')
    node: list[str] = []
    if include_node_options:
        values = dict(options or {})
        unknown = sorted(set(values) - set(SIM_NODE_OPTION_NAMES))
        if unknown:
            msg = f'{unknown[0]}: unknown node parameter'
            raise ParameterError(msg)
        if node_name != vehicle_section:
            node += [f'{node_name}:', '  ros__parameters:']
        node.append('    # The world\'s options (monowheel_sim/config/world.py); "read-only" ones')
        node.append('    # can only be set at start-up.')
        node += _option_lines(WorldOptions.declarations(), values)
        node.append('    # The vehicle\'s own options (monowheel_sim/config/vehicle.py).')
        node += _option_lines(VehicleOptions.declarations(), values)
    if node and node_name != vehicle_section:
        lines += node + vehicle  # the node's section first, /** last (see above)
    else:
        lines += vehicle + node
    return '\n'.join(lines) + '\n'
