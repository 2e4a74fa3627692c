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
"""A run's vehicle file as the offline tools (plot, demo, scene) read it. No ROS import.

The file a loop ran with may carry, beside the vehicle, the options of both nodes that read it
(sim_node's and controller_node's: the launch file gives it to both). Those are not the
vehicle's, and are passed over; any other unknown name is an error, as for the nodes.
"""

from __future__ import annotations

from pathlib import Path

from ..model import MonowheelParams
from .controller import CONTROLLER_OPTION_NAMES
from .files import DEFAULT_NODE, load_vehicle
from .vehicle import SIM_NODE_OPTION_NAMES

__all__ = ['RUN_FILE_OPTION_NAMES', 'load_run_vehicle']

#: The node options a run's vehicle file may carry beside the vehicle (both nodes').
RUN_FILE_OPTION_NAMES: tuple[str, ...] = CONTROLLER_OPTION_NAMES + SIM_NODE_OPTION_NAMES


def load_run_vehicle(path: str | Path, node_name: str = DEFAULT_NODE) -> MonowheelParams:
    """Return the vehicle the file at ``path`` gives ``node_name`` (rcl's rules), validated.

    Raises :class:`~monowheel_sim.config.ParameterFileError` naming the file and the parameter.
    """
    return load_vehicle(path, node_name, other_keys=RUN_FILE_OPTION_NAMES)
