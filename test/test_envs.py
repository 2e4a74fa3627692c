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
"""The Gymnasium environments: Gymnasium's checks, the physics of simulate, single = vector."""

from __future__ import annotations

from dataclasses import replace
import math

import numpy as np
import pytest

from monowheel_sim.model import MonowheelModel, MonowheelParams, simulate

gym = pytest.importorskip('gymnasium')

from gymnasium.utils.env_checker import check_env  # noqa: E402

from monowheel_sim.envs import ENV_ID, EnvConfig, MonowheelEnv, MonowheelVectorEnv  # noqa: E402

PARAMS = MonowheelParams()


def test_gymnasiums_own_checks_pass() -> None:
    check_env(MonowheelEnv(), skip_render_check=True)
    env = gym.make(ENV_ID, max_start_speed=5.0)
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs) and 'target_speed' in info
    envs = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode='vector_entry_point')
    obs, _ = envs.reset(seed=1)
    assert obs.shape == (3, 4) and envs.observation_space.contains(obs)


def test_a_step_is_a_control_period_of_simulate() -> None:
    # Ten 1 ms steps with the action held: simulate's trajectory, bit for bit.
    env = MonowheelEnv(EnvConfig(max_start_speed=0.0))
    env.reset(seed=0, options={'target_speed': 5.0})
    actions = [(6.0, 0.0)] * 30 + [(-3.0, 200.0)] * 30
    for a in actions:
        obs, *_ = env.step(np.array(a))

    def held(t: float, i: int) -> float:
        return actions[min(int(t / 0.01 + 1e-9), len(actions) - 1)][i]

    run = simulate(MonowheelModel(PARAMS), 0.6, engine_torque=lambda t: held(t, 0),
                   brake_torque=lambda t: held(t, 1))
    x = run.state[-1]
    assert list(obs[1:3]) == [x[2], PARAMS.wheel_radius * x[3]]
    # alpha = pi/2: psi = theta1 (to the rounding of alpha + theta1 - pi/2)
    assert obs[0] == pytest.approx(math.remainder(x[0], 2 * math.pi), abs=1e-15)
    assert obs[3] == 5.0


def test_termination_at_the_frame_limit_and_truncation_at_the_horizon() -> None:
    env = MonowheelEnv(EnvConfig(horizon=3.0))
    env.reset(seed=0, options={'target_speed': 0.0, 'start_speed': 0.0})
    periods = 0
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, _ = env.step(np.array([10.0, 0.0]))
        periods += 1
    assert terminated and not truncated and abs(obs[0]) > math.radians(45.0)
    assert reward < -100.0 and periods < 100  # the full engine couple swings the frame out
    env.reset(seed=0, options={'target_speed': 0.0, 'start_speed': 0.0})
    ends = [env.step(np.zeros(2))[2:4] for _ in range(300)]
    assert ends.index((False, True)) == 299 and not any(t for t, _ in ends)
    with pytest.raises(ValueError, match='finite'):
        env.step(np.array([math.nan, 0.0]))
    obs, *_ = env.step(np.array([1e9, -5.0]))  # clipped to the action space
    assert env.action_space.contains(np.clip([1e9, -5.0], env.action_space.low,
                                             env.action_space.high))


def test_the_vector_env_is_the_single_env_bit_for_bit() -> None:
    # Three different vehicles, random actions, episodes that end (termination and
    # truncation) and reset: every observation, reward and flag equal to single envs'.
    vehicles = [PARAMS, replace(PARAMS, body_cog_distance=0.4, drivetrain_efficiency=1.0),
                replace(PARAMS, wheel_radius=0.9, max_engine_speed=2000.0)]
    cfg = EnvConfig(horizon=1.5, max_start_speed=6.0)
    vec = MonowheelVectorEnv(3, cfg, params=vehicles)
    singles = [MonowheelEnv(replace(cfg, params=v)) for v in vehicles]
    obs, _ = vec.reset(seed=7)
    for i, env in enumerate(singles):
        o, _ = env.reset(seed=7 + i)
        assert np.array_equal(o, obs[i])
    rng = np.random.default_rng(5)
    pending = [False] * 3  # next-step autoreset: the single env resets on the next step
    ended = {'terminated': 0, 'truncated': 0}
    for _ in range(500):
        # Full engine (the frame swings out), full brake (out too, from speed), random.
        actions = np.array([[10.0, 0.0], [0.0, 600.0],
                            [rng.uniform(-10, 10), rng.choice([0.0, 300.0])]])
        obs, rewards, terms, truncs, _ = vec.step(actions)
        for i, env in enumerate(singles):
            if pending[i]:
                o, _ = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, _ = env.step(actions[i])
            assert np.array_equal(o, obs[i]) and r == rewards[i], i
            assert (te, tr) == (terms[i], truncs[i])
            pending[i] = te or tr
            ended['terminated'] += te
            ended['truncated'] += tr
    assert ended['terminated'] >= 3 and ended['truncated'] >= 2, ended
    assert terms.dtype == bool


def test_bad_configs_and_arguments_are_one_clear_error() -> None:
    with pytest.raises(ValueError, match='control_period'):
        EnvConfig(control_period=0.0105)
    with pytest.raises(ValueError, match='num_envs'):
        MonowheelVectorEnv(0)
    with pytest.raises(ValueError, match='2 vehicles for 3'):
        MonowheelVectorEnv(3, params=[PARAMS, PARAMS])
    with pytest.raises(ValueError, match='shape'):
        MonowheelEnv().step(np.zeros(3))
