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
"""The monowheel model core: parameters, equations of motion, integrator, steady states.

Pure Python + numpy/scipy (numba compiles the batch integrator, :mod:`.batch`); never imports
ROS, so offline tools and tests use it directly.
"""

from .actuators import limit_couples
from .dynamics import VARIANTS, Mode, State, Variant
from .errors import InputError, ParameterError
from .integrator import SimulationResult, advance, simulate, step
from .monowheel import Evaluation, MonowheelModel
from .params import PARAMETER_NAMES, PARAMETER_SPECS, MonowheelParams, ParamSpec
from .steady_state import (
    ConstantSpeedLimit,
    CruiseState,
    OverturnLimit,
    constant_speed_limit,
    cruise,
    overturn_limit,
    paper_min_cruise_torque,
    top_speed,
)

__all__ = [
    'PARAMETER_NAMES',
    'PARAMETER_SPECS',
    'VARIANTS',
    'ConstantSpeedLimit',
    'CruiseState',
    'Evaluation',
    'InputError',
    'Mode',
    'MonowheelModel',
    'MonowheelParams',
    'OverturnLimit',
    'ParamSpec',
    'ParameterError',
    'SimulationResult',
    'State',
    'Variant',
    'advance',
    'constant_speed_limit',
    'cruise',
    'limit_couples',
    'overturn_limit',
    'paper_min_cruise_torque',
    'simulate',
    'step',
    'top_speed',
]
