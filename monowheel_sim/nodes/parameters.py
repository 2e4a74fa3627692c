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
"""ROS parameter declarations of the nodes, built from the one definition of each parameter.

The vehicle parameters come from :data:`monowheel_sim.model.PARAMETER_SPECS` and each node's own
from its option declarations (:mod:`monowheel_sim.config`: the world's, a vehicle's, the
controller's); this module only turns them into ``ParameterDescriptor`` s and declares them, and
validates values with the same ``check`` functions the offline tools use.

rclpy types a parameter by its default, and would refuse ``wheel_radius: 1`` (an integer) for a
double. :func:`declare_all` therefore reads the start-up values (all overrides are declared
automatically, which also lets it reject unknown names such as typos) and re-declares each
parameter with its static type and descriptor and the value converted to float; at run time
:func:`as_double` (a pre-set callback) converts integers the same way.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..config import (
    SIM_NODE_OPTIONS,
    Option,
    VehicleOptions,
    parameters_for_node,
    read_parameter_files,
)
from ..config.rcl_yaml import rcl_scalar, rcl_value
from ..model import PARAMETER_SPECS, ParameterError, ParamSpec

__all__ = ['BUILTIN_NAMES', 'SIM_PARAMETERS', 'VEHICLE_PARAMETERS', 'NodeParameters', 'is_builtin',
           'shadowed_override']

#: Parameters every rclpy node may have besides ours (declared by rclpy itself).
BUILTIN_NAMES = ('use_sim_time', 'start_type_description_service')
_ROS_BUILTIN_PREFIXES = ('qos_overrides.',)

_TYPES = {'double': ParameterType.PARAMETER_DOUBLE, 'bool': ParameterType.PARAMETER_BOOL,
          'string': ParameterType.PARAMETER_STRING,
          'integer': ParameterType.PARAMETER_INTEGER,
          'string_array': ParameterType.PARAMETER_STRING_ARRAY}


def _range(low: float, high: float) -> list[FloatingPointRange]:
    lo = max(low, -1e300)
    hi = min(high, 1e300)
    return [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]


def is_builtin(name: str) -> bool:
    """Whether ``name`` is one of rclpy's own parameters (declared and applied by rclpy)."""
    return name in BUILTIN_NAMES or name.startswith(_ROS_BUILTIN_PREFIXES)


class NodeParameters:
    """The parameters of one node: the vehicle's (``vehicle``) plus the node's own ``options``.

    ``ignored`` names may appear in the node's parameter file (e.g. the simulation node's
    options in a shared ``/**`` section) and are dropped instead of being refused; a name that
    is also one of the node's own (``cmd_timeout`` of both nodes) is the node's, never dropped.
    """

    def __init__(self, node_name: str, options: Iterable[Option],
                 ignored: Iterable[str] = ()) -> None:
        """Collect the declarations of ``node_name``'s parameters."""
        self.node_name = node_name
        self.options = tuple(options)
        vehicle_specs = PARAMETER_SPECS
        self.specs: dict[str, ParamSpec | Option] = {
            **{s.name: s for s in vehicle_specs}, **{o.name: o for o in self.options}}
        self.known_names = frozenset(self.specs)
        self.ignored = frozenset(ignored) - self.known_names
        self.double_names = frozenset(
            [s.name for s in vehicle_specs]
            + [o.name for o in self.options if o.kind == 'double'])
        self.string_array_names = frozenset(o.name for o in self.options
                                            if o.kind == 'string_array')

    def descriptor(self, name: str) -> ParameterDescriptor:
        """Return the ParameterDescriptor of parameter ``name`` (vehicle or node)."""
        spec = self.specs[name]
        if isinstance(spec, ParamSpec):
            low = 0.0 if spec.rule == 'nonnegative' else spec.low
            return ParameterDescriptor(
                name=name, type=ParameterType.PARAMETER_DOUBLE,
                description=f'[{spec.unit}] {spec.symbol}: {spec.description}',
                additional_constraints=f'{spec.rule_text}; vehicle parameter',
                floating_point_range=_range(low, spec.high))
        d = ParameterDescriptor(name=name, type=_TYPES[spec.kind],
                                description=f'[{spec.unit}] {spec.description}',
                                additional_constraints=spec.rule_text,
                                read_only=spec.read_only)
        if spec.kind == 'double' and (spec.low > -1e300 or spec.high < 1e300):
            d.floating_point_range = _range(spec.low, spec.high)
        if spec.kind == 'integer' and (spec.low > -2**63 or spec.high < 2**63 - 1):
            low = max(int(spec.low) + (1 if spec.low_open else 0), -2**63)
            high = min(int(spec.high), 2**63 - 1)
            d.integer_range = [IntegerRange(from_value=low, to_value=high, step=1)]
        return d

    def default(self, name: str) -> Any:
        """Return the default value of parameter ``name``."""
        return self.specs[name].default

    def validate(self, name: str, value: object) -> Any:
        """Return ``value`` checked and normalised, or raise ParameterError naming it."""
        return self.specs[name].check(value)

    def declare_all(self, node: Node, parameter_files: Iterable[str] = (),
                    overrides: Iterable[str] = ()) -> dict[str, Any]:
        """Declare every parameter with its descriptor; return the validated start-up values.

        ``node`` must have been created with ``automatically_declare_parameters_from_overrides``.
        ``parameter_files`` are the node's ``--params-file`` s: each must give the node (by its
        fully qualified name) at least one parameter, else
        :class:`~monowheel_sim.config.ParameterFileError` names the file and its sections.
        ``overrides`` are its ``-p`` rules: rcl adds them to the files' ``/**`` section, so a
        section for the node that comes after ``/**`` in a file silently beats them; such a
        shadowed override is an error here (:func:`shadowed_override`).
        Raises :class:`ParameterError` naming the parameter for an unknown name or a bad value.
        """
        fqn = node.get_fully_qualified_name()
        files = list(parameter_files)
        for path in files:
            parameters_for_node(read_parameter_files([path]), path, fqn)
        for rule in overrides:
            problem = shadowed_override(node, rule, files)
            if problem:
                raise ParameterError(problem)
        declared = node.list_parameters([], 0).names
        unknown = sorted(n for n in declared if n not in self.known_names
                         and n not in self.ignored and not is_builtin(n))
        if unknown:
            msg = f'{unknown[0]}: unknown parameter for {self.node_name}'
            raise ParameterError(msg)
        values: dict[str, Any] = {}
        for name in self.specs:
            value = self.default(name)
            if node.has_parameter(name):
                value = node.get_parameter(name).value
                node.undeclare_parameter(name)
            value = self.validate(name, value)
            # rclpy stores sequences as lists (a tuple would be refused).
            ros_value = list(value) if isinstance(value, tuple) else value
            if ros_value == [] and name in self.string_array_names:
                # rclpy types a bare [] as a byte array: declare the type, then the value.
                node.declare_parameter(name, Parameter.Type.STRING_ARRAY, self.descriptor(name),
                                       ignore_override=True)
                node.set_parameters([Parameter(name, Parameter.Type.STRING_ARRAY, [])])
            else:
                node.declare_parameter(name, ros_value, self.descriptor(name),
                                       ignore_override=True)
            values[name] = value
        for name in self.ignored:
            if node.has_parameter(name):
                node.undeclare_parameter(name)
        return values

    def as_double(self, parameters: Iterable[Parameter]) -> list[Parameter]:
        """Pre-set callback: a number given for a double parameter becomes that double.

        An integer, and a string that rcl reads as a number: ``ros2 param set NODE x 1e-05``
        and ``ros2 param load`` type values with YAML 1.1, to which ``1e-05`` is a string,
        while rcl (and so a parameter file) reads it as the double 1e-05. Likewise an empty
        list for a string-array parameter (``ros2 param set NODE vehicles "[]"`` sends a bool
        array, rclpy's ``[]`` is a byte array) becomes the empty string array.
        """
        out = []
        for p in parameters:
            if (p.name in self.string_array_names and p.type_ != Parameter.Type.STRING_ARRAY
                    and isinstance(p.value, (list, tuple)) and len(p.value) == 0):
                p = Parameter(p.name, Parameter.Type.STRING_ARRAY, [])
            if p.name in self.double_names:
                if p.type_ == Parameter.Type.INTEGER:
                    p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
                elif p.type_ == Parameter.Type.STRING:
                    number = rcl_scalar(p.value)
                    if isinstance(number, int | float) and not isinstance(number, bool):
                        p = Parameter(p.name, Parameter.Type.DOUBLE, float(number))
            out.append(p)
        return out


def shadowed_override(node: Node, rule: str, files: Iterable[str]) -> str | None:
    """Why the ``-p`` rule ``rule`` did not take effect on ``node``, or None if it did.

    ``rule`` is ``NAME:=VALUE`` or ``NODE:NAME:=VALUE`` (a rule for another node is None).
    Only scalar values are compared, as rcl types them (an integer equals its double).
    """
    head, sep, text = rule.partition(':=')
    if not sep:
        return None
    target, _, name = head.rpartition(':')
    if target and target.lstrip('/') not in (node.get_name(),
                                             node.get_fully_qualified_name().lstrip('/')):
        return None
    wanted = rcl_value(text)
    if not node.has_parameter(name) or wanted is None or isinstance(wanted, list):
        return None
    value = node.get_parameter(name).value
    numbers = (int, float)
    if isinstance(wanted, numbers) and isinstance(value, numbers) and \
            not isinstance(wanted, bool) and not isinstance(value, bool):
        same = float(wanted) == float(value) or (wanted != wanted and value != value)
    else:
        same = wanted == value
    if same:
        return None
    names = ', '.join(str(f) for f in files) or 'the parameter files'
    return (f'{name}: -p {rule} did not take effect ({name} is {value!r}): rcl adds -p '
            f'overrides to the /** section of {names}, and a section for this node after it '
            'overrides them; put /** last in the file, or set the value there')


#: sim_node's parameters: the vehicle's, the world's and the vehicle's own options.
SIM_PARAMETERS = NodeParameters('sim_node', SIM_NODE_OPTIONS)
#: The parameters of each of a world's ``vehicles`` (a node of its own in sim_node's
#: process): the vehicle's and its own options; the world's are the world node's.
VEHICLE_PARAMETERS = NodeParameters('sim_node', VehicleOptions.declarations())
