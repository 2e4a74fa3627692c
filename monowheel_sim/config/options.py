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
"""The one option type: a declaration per option, written once as a dataclass field.

Every node option (the world's, a vehicle's, the controller's, teleop's) is a field of a
frozen dataclass derived from :class:`Options`, declared with :func:`option`::

    @dataclass(frozen=True)
    class WorldOptions(Options):
        KIND: ClassVar[str] = 'world'
        real_time_factor: float = option('double', 1.0, '1', 'sim seconds per wall second',
                                         low=0.0, high=1000.0)

The field is the declaration: its name, type, default, unit, meaning, range and whether it may
change at run time (an :class:`Option` in the field's metadata). From it come the values'
checks (``__post_init__``, so that no instance holds an unchecked value), the ROS parameter
descriptors (:mod:`monowheel_sim.nodes.parameters`), the generated parameter files and the
docs tables (:mod:`monowheel_sim.tools.generate`). That is how the vehicle parameters already
work (:class:`monowheel_sim.model.MonowheelParams`, whose fields carry a ``ParamSpec``).
This module does not import ROS.
"""

from __future__ import annotations

from collections.abc import Mapping
import dataclasses
from dataclasses import dataclass, field
import math
from typing import Any, ClassVar, Literal, Self

from ..model.errors import ParameterError
from ..model.params import finite_real

__all__ = ['OPTION_KEY', 'Kind', 'Option', 'Options', 'Value', 'option']

#: A ROS parameter type: ``'double'`` also accepts an integer (converted), ``'integer'`` a
#: whole number, ``'string_array'`` a sequence of strings (kept as a tuple).
Kind = Literal['double', 'integer', 'bool', 'string', 'string_array']
Value = float | int | bool | str | tuple[str, ...]
#: The key of a field's metadata that holds its :class:`Option`.
OPTION_KEY = 'option'


@dataclass(frozen=True)
class Option:
    """Declaration of one option (one ROS parameter of a node).

    A double or integer must be finite and in ``[low, high]`` (``low_open`` makes ``low``
    exclusive); a string with ``choices`` must be one of them, any other string must be
    non-empty; a string array holds non-empty strings. ``read_only`` options can only be given
    at start-up (parameter file or ``-p``).
    """

    name: str
    kind: Kind
    default: Value
    unit: str
    description: str
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    choices: tuple[str, ...] = ()
    read_only: bool = False

    def check(self, value: object) -> Value:
        """Return ``value`` normalised (int -> float, list -> tuple), or raise ParameterError."""
        if self.kind in ('double', 'integer'):
            return self._number(value)
        if self.kind == 'bool':
            if not isinstance(value, bool):
                msg = f'{self.name}: must be true or false, got {type(value).__name__} {value!r}'
                raise ParameterError(msg)
            return value
        if self.kind == 'string_array':
            if isinstance(value, str) or not isinstance(value, (list, tuple)) or not all(
                    isinstance(v, str) and v.strip() for v in value):
                msg = (f'{self.name}: must be a list of non-empty strings, got '
                       f'{type(value).__name__} {value!r}')
                raise ParameterError(msg)
            return tuple(value)
        if not isinstance(value, str):
            msg = f'{self.name}: must be a string, got {type(value).__name__} {value!r}'
            raise ParameterError(msg)
        if self.choices and value not in self.choices:
            msg = f'{self.name}: must be one of {", ".join(self.choices)}, got {value!r}'
            raise ParameterError(msg)
        if not value.strip():
            msg = f'{self.name}: must not be empty'
            raise ParameterError(msg)
        return value

    def _number(self, value: object) -> float | int:
        if self.kind == 'integer':
            if isinstance(value, bool) or not isinstance(value, int):
                msg = f'{self.name}: must be an integer, got {type(value).__name__} {value!r}'
                raise ParameterError(msg)
            x: float | int = value
        else:
            x = finite_real(self.name, value)
        if (self.low_open and not x > self.low) or not self.low <= x <= self.high:
            msg = f'{self.name}: must be {self.rule_text} {self.unit}, got {x!r}'
            raise ParameterError(msg)
        return x

    @property
    def rule_text(self) -> str:
        """Human-readable rule, for error messages and the docs tables."""
        if self.kind == 'bool':
            return 'true or false'
        if self.kind == 'string':
            return ' or '.join(self.choices) if self.choices else 'non-empty'
        if self.kind == 'string_array':
            return 'list of non-empty strings'
        if self.low == -math.inf and self.high == math.inf:
            return 'finite'
        lo = '(' if self.low_open else '['
        low = '-inf' if self.low == -math.inf else f'{self.low:g}'
        high = 'inf' if self.high == math.inf else f'{self.high:g}'
        return f'in {lo}{low}, {high}]'


def option(kind: Kind, default: Value, unit: str, description: str, *,
           low: float = -math.inf, high: float = math.inf, low_open: bool = False,
           choices: tuple[str, ...] = (), read_only: bool = False) -> Any:
    """Declare a field of an :class:`Options` dataclass (its name is the field's name)."""
    declared = Option('', kind, default, unit, description, low, high, low_open, choices,
                      read_only)
    return field(default=default, metadata={OPTION_KEY: declared})


_DECLARATIONS: dict[type, tuple[Option, ...]] = {}


class Options:
    """Base of a frozen dataclass of options, each field declared with :func:`option`.

    ``KIND`` names the options in messages (``'x: unknown world parameter'``). Subclasses add
    cross-field rules in :meth:`check_rules`; ``__post_init__`` checks every field first (and
    normalises it: an int for a double becomes a float), so an instance only ever holds valid
    values. Build one from parameter values with :meth:`from_mapping` (unknown names are
    refused: a typo must never fall back to a default).
    """

    KIND: ClassVar[str] = 'node'

    def __post_init__(self) -> None:
        """Check and normalise every field, then the cross-field rules."""
        for declared in self.declarations():
            # object.__setattr__ because the dataclass is frozen.
            object.__setattr__(self, declared.name,
                               declared.check(getattr(self, declared.name)))
        self.check_rules()

    def check_rules(self) -> None:
        """Raise :class:`ParameterError` if a rule across fields fails (none by default)."""

    @classmethod
    def declarations(cls) -> tuple[Option, ...]:
        """Return every option of the class, in declaration order (of files and docs)."""
        found = _DECLARATIONS.get(cls)
        if found is None:
            # Every subclass is a dataclass (the base cannot be declared one for mypy).
            found = tuple(dataclasses.replace(f.metadata[OPTION_KEY], name=f.name)
                          for f in dataclasses.fields(cls)  # type: ignore[arg-type]
                          if OPTION_KEY in f.metadata)
            _DECLARATIONS[cls] = found
        return found

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Return the option names, in declaration order."""
        return tuple(o.name for o in cls.declarations())

    @classmethod
    def declaration(cls, name: str) -> Option:
        """Return the declaration of option ``name`` (KeyError if there is none)."""
        for declared in cls.declarations():
            if declared.name == name:
                return declared
        raise KeyError(name)

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> Self:
        """Build from ``{name: value}`` (missing names take their defaults).

        Raises :class:`ParameterError` naming the parameter: an unknown name, a wrong type or
        range, or a failed cross-field rule.
        """
        unknown = sorted(set(values) - set(cls.names()))
        if unknown:
            msg = f'{unknown[0]}: unknown {cls.KIND} parameter'
            raise ParameterError(msg)
        return cls(**dict(values))

    def to_dict(self) -> dict[str, Value]:
        """Return ``{name: value}`` in declaration order."""
        return {name: getattr(self, name) for name in self.names()}
