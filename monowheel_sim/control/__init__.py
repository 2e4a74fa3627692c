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
"""Closed-loop control of the monowheel, without ROS: speed tracking and rider safety.

:class:`SpeedController` (reference shaping, model feed-forward, PI with anti-windup, slosh
damping, the frame supervisor, allocation to engine and brake) is what ``controller_node``
runs each control period; :func:`frame_bounds` is the supervisor's invariant bound on the wheel
couple (kept safe to release at any moment of the hold), :func:`coast_tilt_limits` the angles
a released frame may start from,
:class:`LoopDelayMeter` measures how far the sim has run ahead of a command;
:func:`read_tyre` tells from a state whether the tyre rolls, skids, spins or flies, and
:class:`TractionControl` is the controller's reaction to it
(:mod:`monowheel_sim.control.traction`). Sign conventions and the reduced frame pendulum:
:mod:`monowheel_sim.control.vehicle`.
"""

from .controller import ControlOutput, SetpointTimeout, SpeedController, allocate, couple_range
from .supervisor import (
    CoupleBounds,
    coast_energy,
    coast_level,
    coast_tilt_limits,
    frame_bounds,
    frame_gains,
)
from .timing import LoopDelayMeter
from .traction import TractionControl, TyreReading, read_tyre
from .vehicle import FramePendulum, VehicleConstants, wrap_angle

__all__ = [
    'ControlOutput',
    'CoupleBounds',
    'FramePendulum',
    'LoopDelayMeter',
    'SetpointTimeout',
    'SpeedController',
    'TractionControl',
    'TyreReading',
    'VehicleConstants',
    'allocate',
    'coast_energy',
    'coast_level',
    'coast_tilt_limits',
    'couple_range',
    'frame_bounds',
    'frame_gains',
    'read_tyre',
    'wrap_angle',
]
