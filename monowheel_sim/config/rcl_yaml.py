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
"""ROS 2 parameter files read exactly as rcl reads them, without ROS.

The nodes get their parameter files through rcl (``--ros-args --params-file FILE``), whose
parser is ``rcl_yaml_param_parser`` (C, on libyaml events). The offline tools read the same
files with this module, a port of that parser's rules, so that one file never means two
things:

* **Structure.** Every mapping level above ``ros__parameters`` adds a name to the node's
  namespace (``mw1: {sim_node: {ros__parameters: ...}}`` is the node ``mw1/sim_node``);
  node names are validated like ROS names, where ``*`` and ``**`` are allowed as whole
  tokens. Mappings below ``ros__parameters`` join parameter names with ``.``. Values before
  ``ros__parameters``, aliases and sequences as keys are errors; an empty plain value
  (``wheel_radius:``) is the error "No value at line N".
* **Scalar types** (:func:`rcl_scalar`): unquoted ``true``/``yes``/``on``/... are bools; then
  anything C's ``strtoll(value, NULL, 0)`` reads whole is an integer (``1``, ``-3``,
  ``0x1f``, octal ``010``); then anything ``strtod`` reads whole is a double (``6e3``,
  ``.5``, ``inf``, ``.nan``); everything else, quoted values and ``!!str`` ones are strings
  (so ``null`` and ``~`` are the strings "null" and "~"). A sequence must hold one type.
* **Several files and sections** accumulate in one store in the order names first appear;
  a parameter given twice keeps one entry per name (with rcl's quirk that a later value of a
  *different* type does not replace an earlier one of a type that comes first in
  bool, integer, double, string, then the arrays).
* **Matching a node** (:meth:`ParameterStore.parameters_for`), as rclpy does: every section
  name gets a leading ``/``; ``/*`` matches one name token and ``/**`` any number of them
  (the section name ``/**/sim_node`` matches ``/sim_node`` and ``/mw1/sim_node``; ``sim_node``
  matches only ``/sim_node`` in the root namespace); every matching section is merged in the
  store's order, later ones overriding earlier ones.

References: ``rcl_yaml_param_parser/src/parse.c`` and ``namespace.c`` (ros2/rcl) and
``_populate_node_parameters_from_rcl_params`` in ``rclpy/src/rclpy/node.cpp`` (ros2/rclpy,
Jazzy and Kilted). ``test/test_parameter_files.py`` checks this module against rcl itself,
through rclpy, on a corpus of files.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
import math
from pathlib import Path
import re
import sys
from typing import Any

import yaml

from ..model.errors import ParameterError

__all__ = ['PARAMS_KEY', 'ParameterFileError', 'ParameterStore', 'ParameterValue', 'Section',
           'node_fqn', 'rcl_scalar', 'rcl_value', 'section_matches']

PARAMS_KEY = 'ros__parameters'
#: A parameter value as rcl types it (None: declared without a value, rclpy's NOT_SET).
ParameterValue = bool | int | float | str | list[bool] | list[int] | list[float] | list[str] \
    | None

_YAML_STR_TAG = 'tag:yaml.org,2002:str'
_TRUE = frozenset(('Y', 'y', 'yes', 'Yes', 'YES', 'true', 'True', 'TRUE', 'on', 'On', 'ON'))
_FALSE = frozenset(('N', 'n', 'no', 'No', 'NO', 'false', 'False', 'FALSE', 'off', 'Off',
                    'OFF'))
_DOT_SPECIALS = frozenset(('.nan', '.NaN', '.NAN', '.inf', '.Inf', '.INF', '+.inf', '+.Inf',
                           '+.INF', '-.inf', '-.Inf', '-.INF'))
_QUOTED = ("'", '"')
_C_SPACE = ' \t\n\v\f\r'
_INT64_MIN, _INT64_MAX = -(2**63), 2**63 - 1
_MAP_NODE_NAME_LVL, _MAP_PARAMS_LVL = 1, 2
# The types of rcl_variant_t in the order rclpy's conversion tests them.
_TYPE_ORDER = ('bool', 'integer', 'double', 'string', 'bool_array', 'integer_array',
               'double_array', 'string_array')
_NAME_TOKEN = re.compile(r'[A-Za-z_][A-Za-z0-9_]*', re.ASCII)


class ParameterFileError(ParameterError):
    """A parameter file rcl would refuse, or one that gives a node nothing; names the file."""


# ---------------------------------------------------------------------------- scalars


def _strtoll(text: str) -> tuple[int, int, bool]:
    """C's ``strtoll(text, &end, 0)``: (value, characters consumed, ERANGE)."""
    i = 0
    n = len(text)
    while i < n and text[i] in _C_SPACE:
        i += 1
    sign = 1
    if i < n and text[i] in '+-':
        sign = -1 if text[i] == '-' else 1
        i += 1
    if text[i:i + 2] in ('0x', '0X') and i + 2 < n and text[i + 2] in '0123456789abcdefABCDEF':
        base, start, digits = 16, i + 2, '0123456789abcdefABCDEF'
    elif i < n and text[i] == '0':
        base, start, digits = 8, i, '01234567'
    else:
        base, start, digits = 10, i, '0123456789'
    j = start
    while j < n and text[j] in digits:
        j += 1
    if j == start:
        return 0, 0, False  # no conversion: end = text
    value = sign * int(text[start:j], base)
    if not _INT64_MIN <= value <= _INT64_MAX:
        return (_INT64_MAX if sign > 0 else _INT64_MIN), j, True
    return value, j, False


_DECIMAL = re.compile(r'(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?', re.ASCII)
_HEX = re.compile(r'0[xX](?:[0-9a-fA-F]+(?:\.[0-9a-fA-F]*)?|\.[0-9a-fA-F]+)(?:[pP][+-]?[0-9]+)?',
                  re.ASCII)
_SPECIAL = re.compile(r'(infinity|inf|nan(?:\([0-9A-Za-z_]*\))?)', re.ASCII | re.IGNORECASE)


def _strtod(text: str) -> tuple[float, int, bool]:
    """C's ``strtod(text, &end)`` in the C locale: (value, characters consumed, ERANGE).

    ERANGE: the result overflows to infinity, or a non-zero number comes out below the
    smallest normal double (glibc's underflow).
    """
    i = 0
    n = len(text)
    while i < n and text[i] in _C_SPACE:
        i += 1
    negative = False
    if i < n and text[i] in '+-':
        negative = text[i] == '-'
        i += 1
    m = _HEX.match(text, i)
    if m is not None:
        body = m.group(0)[2:]
        mantissa = re.split('[pP]', body)[0]
        value = float.fromhex('0x' + body + ('' if re.search('[pP]', body) else 'p0'))
    else:
        m = _DECIMAL.match(text, i)
        if m is None:
            special = _SPECIAL.match(text, i)
            if special is None:
                return 0.0, 0, False
            value = math.inf if special.group(0).lower().startswith('inf') else math.nan
            return (-value if negative else value), special.end(), False
        mantissa = re.split('[eE]', m.group(0))[0]
        value = float(m.group(0))
    nonzero = any(c not in '0.' for c in mantissa)
    erange = math.isinf(value) or (nonzero and value < sys.float_info.min)
    return (-value if negative else value), m.end(), erange


def rcl_scalar(value: str, style: str = '', tag: str | None = None) -> bool | int | float | str:
    """Type one YAML scalar the way rcl's ``get_value`` does (module docstring).

    ``style`` is the scalar's YAML style (``''`` plain, ``"'"`` or ``'"'`` quoted, ``'|'``
    or ``'>'`` block) and ``tag`` its resolved tag, if any.
    """
    if tag == _YAML_STR_TAG:
        return value
    if style in _QUOTED:
        return value
    if value in _TRUE:
        return True
    if value in _FALSE:
        return False
    integer, used, erange = _strtoll(value)
    if used and not erange and value and used == len(value):
        return integer
    if value in _DOT_SPECIALS:
        special = math.nan if 'nan' in value.lower() else math.inf
        return -special if value.startswith('-') else special
    real, used, erange = _strtod(value)
    if used and not erange and value and used == len(value):
        return real
    return value


def rcl_value(text: str) -> ParameterValue:
    """Type the value of a ``-p NAME:=VALUE`` rule as rcl does (``rcl_parse_yaml_value``).

    The text is YAML: one scalar (``0.5``, ``'a string'``) or one flow sequence (``[1, 2]``).
    Returns None where rcl would store no value (an empty sequence) or refuse the text.
    """
    try:
        events = list(yaml.parse(text, Loader=_LOADER))
    except yaml.YAMLError:
        return None
    scalars = [e for e in events if isinstance(e, yaml.ScalarEvent)]
    if any(isinstance(e, yaml.SequenceStartEvent) for e in events):
        values = [rcl_scalar(e.value, e.style or '', e.tag) for e in scalars]
        if not values or len({type(v) for v in values}) != 1:
            return None
        # One element type (checked above): mypy cannot narrow a list of the scalar union to
        # one of the homogeneous lists of the return type.
        return values  # type: ignore[return-value]
    if len(scalars) != 1:
        return None
    e = scalars[0]
    return rcl_scalar(e.value, e.style or '', e.tag)


# ---------------------------------------------------------------------------- names


def _validate_node_name(name: str) -> str | None:
    if not name:
        return 'node name must not be empty'
    if len(name) > 255:
        return 'node name must not be longer than 255 characters'
    if not _NAME_TOKEN.fullmatch(name):
        if name[0].isdigit():
            return 'node name must not start with a number'
        return 'node name must only contain alphanumeric characters and underscores'
    return None


def _validate_namespace(ns: str) -> str | None:
    if ns == '/':
        return None
    if not ns.startswith('/'):
        return 'namespace must be absolute, it must lead with a "/"'
    if ns.endswith('/'):
        return 'namespace must not end with a "/", unless only a "/"'
    for token in ns[1:].split('/'):
        if not token:
            return 'namespace must not contain repeated "/"'
        if not _NAME_TOKEN.fullmatch(token):
            if token[0].isdigit():
                return 'namespace tokens must not start with a number'
            return 'namespace must only contain alphanumeric characters, "_", or "/"'
    return None


def _validate_name(name: str) -> str | None:
    """Check a section's full node name as rcl's ``_validate_name``: the problem, or None."""
    if name in ('/**', '/*'):
        return None
    cut = name.rfind('/')
    absolute = None
    if cut < 0:
        node = name
    else:
        absolute = name[:cut + 1]  # the namespace with its trailing '/'
        if not absolute.startswith('/'):
            absolute = '/' + absolute
        node = name[cut + 1:]
    if absolute is not None:
        i = 0
        nxt = absolute.find('/', i + 1)
        if nxt < 0:
            problem = _validate_namespace(absolute)
            if problem:
                return problem
        while nxt >= 0:
            segment = absolute[i:nxt]
            if segment == '/':
                return f'{absolute} contains repeated forward slash'
            if segment not in ('/**', '/*'):
                problem = _validate_namespace(segment)
                if problem:
                    return problem
            i = nxt
            nxt = absolute.find('/', i + 1)
    if node not in ('*', '**'):
        return _validate_node_name(node)
    return None


def node_fqn(name: str) -> str:
    """Return a node's fully qualified name: ``sim_node`` -> ``/sim_node``; ``/mw1/x`` as is."""
    return name if name.startswith('/') else '/' + name


def section_matches(section: str, fqn: str) -> bool:
    """Whether the section ``section`` applies to the node ``fqn``, by rclpy's rule."""
    name = node_fqn(section)
    pattern = name.replace('/*', r'(/\w+)')
    return re.fullmatch(pattern, fqn, re.ASCII) is not None


# ---------------------------------------------------------------------------- the store


@dataclass
class _Variant:
    """rcl_variant_t: one slot per type; a later value of another type leaves the others."""

    slots: dict[str, Any] = field(default_factory=dict)

    def value(self) -> ParameterValue:
        for kind in _TYPE_ORDER:
            if kind in self.slots:
                value = self.slots[kind]
                return list(value) if isinstance(value, list) else value
        return None


@dataclass
class Section:
    """One node name of the store, with its parameters in the order they first appeared.

    ``sources`` are the files (or ``-p`` rules) that contributed to it, ``line`` the line of
    its first ``ros__parameters`` key.
    """

    name: str
    parameters: list[tuple[str, _Variant]] = field(default_factory=list)
    sources: list[str] = field(default_factory=list)

    def find(self, name: str) -> int:
        """Index of parameter ``name``, appended (without a value) if new (find_parameter)."""
        for i, (n, _) in enumerate(self.parameters):
            if n == name:
                return i
        self.parameters.append((name, _Variant()))
        return len(self.parameters) - 1

    def values(self) -> dict[str, ParameterValue]:
        """Return the parameters as a dict (a name given twice: the later entry wins)."""
        out: dict[str, ParameterValue] = {}
        for name, variant in self.parameters:
            out[name] = variant.value()
        return out


class _Tracker:
    """rcl's namespace_tracker_t: the node and parameter namespaces being read."""

    def __init__(self) -> None:
        self.ns: dict[str, str | None] = {'node': None, 'param': None}
        self.count: dict[str, int] = {'node': 0, 'param': 0}

    def add(self, kind: str, name: str) -> None:
        sep = '/' if kind == 'node' else '.'
        current = self.ns[kind]
        if self.count[kind] == 0 or current is None:
            self.ns[kind] = name
        else:
            self.ns[kind] = current + ('' if current.endswith(sep) else sep) + name
        self.count[kind] += 1

    def remove(self, kind: str) -> None:
        if self.count[kind] == 0:
            return
        current = self.ns[kind]
        if self.count[kind] == 1 or current is None:
            self.ns[kind] = None
        else:
            cut = current.rfind('/' if kind == 'node' else '.')
            if cut >= 0:
                self.ns[kind] = current[:cut]
        self.count[kind] -= 1

    def replace(self, kind: str, ns: str, count: int) -> None:
        self.ns[kind] = ns
        self.count[kind] = count


class ParameterStore:
    """rcl's ``rcl_params_t``: the sections of one or more parameter files, in order.

    :meth:`add_file` parses a file into the store (raising :class:`ParameterFileError` for
    anything rcl refuses, with the file name and line); :meth:`parameters_for` merges what
    applies to one node.
    """

    def __init__(self) -> None:
        self.sections: list[Section] = []
        self.files: list[str] = []

    def _section(self, name: str, source: str) -> Section:
        for s in self.sections:
            if s.name == name:
                if source not in s.sources:
                    s.sources.append(source)
                return s
        s = Section(name, sources=[source])
        self.sections.append(s)
        return s

    # ------------------------------------------------------------------ reading

    def add_file(self, path: str | Path) -> None:
        """Parse the parameter file at ``path`` into the store (rcl_parse_yaml_file)."""
        path = Path(path)
        try:
            data = path.read_bytes()
        except OSError as exc:
            msg = f'{path}: cannot read parameter file: {exc.strerror or exc}'
            raise ParameterFileError(msg) from None
        self.add_text(data, str(path))
        self.files.append(str(path))

    def add_text(self, data: bytes | str, source: str) -> None:
        """Parse the text of a parameter file; ``source`` names it in messages."""
        try:
            events = list(yaml.parse(data, Loader=_LOADER))
        except yaml.YAMLError as exc:
            mark = getattr(exc, 'problem_mark', None)
            where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
            problem = getattr(exc, 'problem', None) or str(exc).splitlines()[0]
            msg = f'{source}: malformed YAML{where}: {problem}'
            raise ParameterFileError(msg) from None
        _Parser(self, source).run(events)

    # ------------------------------------------------------------------ matching

    def matching(self, fqn: str) -> list[Section]:
        """Return the sections that apply to node ``fqn`` (fully qualified), in merge order."""
        return [s for s in self.sections if section_matches(s.name, fqn)]

    def parameters_for(self, fqn: str) -> dict[str, ParameterValue]:
        """Every parameter the store gives node ``fqn``, merged as rclpy merges them."""
        merged: dict[str, ParameterValue] = {}
        for section in self.matching(fqn):
            merged.update(section.values())
        return merged

    @property
    def section_names(self) -> list[str]:
        """The node names of every section, in the store's order."""
        return [s.name for s in self.sections]


try:
    _LOADER: Any = yaml.CSafeLoader  # libyaml, the parser rcl uses
except AttributeError:  # PyYAML built without libyaml: the same events from Python
    _LOADER = yaml.SafeLoader


class _Parser:
    """``parse_file_events`` of rcl_yaml_param_parser, event by event."""

    def __init__(self, store: ParameterStore, source: str) -> None:
        self.store = store
        self.source = source
        self.ns = _Tracker()
        self.section: Section | None = None
        self.param = 0

    def fail(self, problem: str, line: int) -> ParameterFileError:
        return ParameterFileError(f'{self.source}: {problem} at line {line}')

    def run(self, events: Iterable[yaml.Event]) -> None:
        is_key = True
        is_seq = False
        seq_type: str | None = None
        map_level = _MAP_NODE_NAME_LVL
        map_depth = 0
        is_new_map = False
        for event in events:
            line = event.start_mark.line + 1 if event.start_mark else 0
            if isinstance(event, yaml.ScalarEvent):
                if is_key:
                    map_level, is_new_map = self._key(event, line, map_level, is_new_map)
                    is_key = False
                else:
                    if map_level < _MAP_PARAMS_LVL or self.section is None \
                            or not self.section.parameters:
                        raise self.fail(f'Cannot have a value before {PARAMS_KEY}', line)
                    seq_type = self._value(event, line, is_seq, seq_type)
                    if not is_seq:
                        is_key = True
            elif isinstance(event, yaml.SequenceStartEvent):
                if is_key:
                    raise self.fail('Sequences cannot be key', line)
                if map_level < _MAP_PARAMS_LVL:
                    raise self.fail('Sequences can only be values and not keys in params. '
                                    'Error', line)
                is_seq = True
                seq_type = None
            elif isinstance(event, yaml.SequenceEndEvent):
                is_seq = False
                is_key = True
            elif isinstance(event, yaml.MappingStartEvent):
                map_depth += 1
                is_new_map = True
                is_key = True
                if map_level == _MAP_PARAMS_LVL and \
                        map_depth - (self.ns.count['node'] + 1) == 2:
                    is_new_map = False
            elif isinstance(event, yaml.MappingEndEvent):
                if map_level == _MAP_PARAMS_LVL:
                    if self.ns.count['param'] > 0:
                        self.ns.remove('param')
                    else:
                        map_level -= 1
                elif map_level == _MAP_NODE_NAME_LVL and \
                        map_depth == self.ns.count['node'] + 1:
                    self.ns.remove('node')
                map_depth -= 1
            elif isinstance(event, yaml.AliasEvent):
                raise self.fail('Will not support aliasing', line)

    def _key(self, event: yaml.ScalarEvent, line: int, map_level: int,
             is_new_map: bool) -> tuple[int, bool]:
        value = event.value
        if not value:
            raise self.fail('No key', line)
        if map_level == _MAP_NODE_NAME_LVL:
            if not value.startswith(PARAMS_KEY):
                self.ns.add('node', value)
                return map_level, is_new_map
            if self.ns.count['node'] == 0 or self.ns.ns['node'] is None:
                raise self.fail(f'There are no node names before {PARAMS_KEY}', line)
            name = self.ns.ns['node']
            assert name is not None
            problem = _validate_name(name)
            if problem:
                raise self.fail(f'invalid node name {name!r}: {problem}', line)
            self.section = self.store._section(name, self.source)
            self.ns.remove('node')
            return map_level + 1, is_new_map
        section = self.section
        assert section is not None
        if is_new_map:
            self.ns.replace('param', section.parameters[self.param][0],
                            self.ns.count['param'] + 1)
            is_new_map = False
        prefix = self.ns.ns['param']
        if prefix is None:
            self.param = section.find(value)
        else:
            self.param = section.find(prefix)
            section.parameters[self.param] = (f'{prefix}.{value}',
                                              section.parameters[self.param][1])
        return map_level, is_new_map

    def _value(self, event: yaml.ScalarEvent, line: int, is_seq: bool,
               seq_type: str | None) -> str | None:
        style = event.style or ''
        if style not in _QUOTED and not event.value:
            raise self.fail('No value', line)
        section = self.section
        assert section is not None
        variant = section.parameters[self.param][1]
        value = rcl_scalar(event.value, style, event.tag)
        kind = ('bool' if isinstance(value, bool) else 'integer' if isinstance(value, int)
                else 'double' if isinstance(value, float) else 'string')
        if not is_seq:
            variant.slots[kind] = value
            return seq_type
        if seq_type is None:
            variant.slots[f'{kind}_array'] = []
            seq_type = kind
        elif seq_type != kind:
            raise self.fail(f'Sequence should be of same type. Value type {kind!r} do not '
                            'belong', line)
        variant.slots[f'{kind}_array'].append(value)
        return seq_type
