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
"""Configuration: the one option type, every node's declarations, parameter files, the URDF.

* :mod:`.options`: :class:`Option` and :class:`Options`, the declaration of an option as a
  dataclass field (the vehicle parameters, :class:`monowheel_sim.model.MonowheelParams`,
  work the same way with their own ``ParamSpec``).
* The declarations: :mod:`.world` (time, /clock, pacing), :mod:`.vehicle` (a
  simulated vehicle's streams, frames and initial state; ``sim_node`` = world + vehicle),
  :mod:`.controller`, :mod:`.teleop`.
* :mod:`.files` and :mod:`.rcl_yaml`: ROS 2 parameter files read exactly as rcl reads them,
  and the generated files of ``config/``; :mod:`.description`: the URDF.

Nothing here imports ROS: the offline tools read the files the nodes read, the same way.
"""

from .files import (
    DEFAULT_NODE,
    DEFAULT_SECTION,
    SIM_NODE_OPTIONS,
    VEHICLE_SECTION,
    ParameterFileError,
    ParameterStore,
    load_parameter_file,
    load_vehicle,
    node_fqn,
    parameters_for_node,
    read_parameter_files,
    render_parameter_file,
    section_matches,
    vehicle_from_values,
    yaml_scalar,
)
from .options import Option, Options, option
from .vehicle import SIM_NODE_OPTION_NAMES, SimNodeOptions, VehicleOptions, check_sim_node
from .world import WorldOptions

__all__ = [
    'DEFAULT_NODE',
    'DEFAULT_SECTION',
    'SIM_NODE_OPTIONS',
    'SIM_NODE_OPTION_NAMES',
    'VEHICLE_SECTION',
    'Option',
    'Options',
    'ParameterFileError',
    'ParameterStore',
    'SimNodeOptions',
    'VehicleOptions',
    'WorldOptions',
    'check_sim_node',
    'load_parameter_file',
    'load_vehicle',
    'node_fqn',
    'option',
    'parameters_for_node',
    'read_parameter_files',
    'render_parameter_file',
    'section_matches',
    'vehicle_from_values',
    'yaml_scalar',
]
