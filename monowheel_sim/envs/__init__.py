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
"""Gymnasium environments (``pip install ".[gym]"``): ``monowheel_sim/Monowheel-v0``.

Importing this package registers the id with Gymnasium, so::

    import gymnasium as gym
    import monowheel_sim.envs  # noqa: F401 (registers the environments)

    env = gym.make('monowheel_sim/Monowheel-v0')                       # one vehicle, compiled
    envs = gym.make_vec('monowheel_sim/Monowheel-v0', num_envs=64,
                        vectorization_mode='vector_entry_point')       # the batch integrator

(``gym.make('monowheel_sim.envs:monowheel_sim/Monowheel-v0')`` imports it itself.) Keyword
arguments are :class:`~monowheel_sim.envs.monowheel.EnvConfig` fields. See
:mod:`monowheel_sim.envs.monowheel` for the spaces, reward and termination.
"""

from __future__ import annotations

import gymnasium as gym

from .monowheel import EnvConfig, MonowheelEnv, MonowheelVectorEnv, observe

__all__ = ['ENV_ID', 'EnvConfig', 'MonowheelEnv', 'MonowheelVectorEnv', 'observe']

#: The registered id.
ENV_ID = 'monowheel_sim/Monowheel-v0'

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point='monowheel_sim.envs.monowheel:MonowheelEnv',
                 vector_entry_point='monowheel_sim.envs.monowheel:MonowheelVectorEnv')
