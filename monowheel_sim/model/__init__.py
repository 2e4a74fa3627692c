# Copyright 2026 monowheel_sim developers
# SPDX-License-Identifier: Apache-2.0
"""The monowheel model core: parameters, equations of motion, integrator, steady states.

Pure Python + numpy/scipy; never imports ROS, so offline tools and tests use it directly.
"""

from .actuators import limit_couples
from .dynamics import VARIANTS, Evaluation, Mode, MonowheelModel, State, Variant
from .errors import InputError, ParameterError
from .integrator import SimulationResult, advance, simulate, step
from .params import PARAMETER_NAMES, PARAMETER_SPECS, MonowheelParams, ParamSpec
from .steady_state import (
    CruiseState,
    OverturnLimit,
    cruise,
    overturn_limit,
    paper_min_cruise_torque,
    top_speed,
)

__all__ = [
    'PARAMETER_NAMES',
    'PARAMETER_SPECS',
    'VARIANTS',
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
    'cruise',
    'limit_couples',
    'overturn_limit',
    'paper_min_cruise_torque',
    'simulate',
    'step',
    'top_speed',
]
