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
"""Environment steps per second: MonowheelEnv, MonowheelVectorEnv and Gymnasium's CartPole-v1.

Run: ``.venv/bin/python bench/bench_envs.py`` (needs the [gym] extra). One process, the cases
measured in turn, best of ``--repeats``. A monowheel env step is one control period (10
physics steps of 1 ms, RK4 with events); a CartPole step is one Euler step of 20 ms. So the
table gives env steps/s and, for the monowheel, physics steps/s as well. Random actions
(seeded), episodes reset as they end (the vector env autoresets).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

from monowheel_sim.envs import EnvConfig, MonowheelEnv, MonowheelVectorEnv


def _single(env: gym.Env, steps: int) -> float:
    env.reset(seed=0)
    env.action_space.seed(0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def _vector(env: MonowheelVectorEnv, steps: int) -> float:
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    low, high = env.action_space.low, env.action_space.high
    start = time.perf_counter()
    for _ in range(steps):
        env.step(rng.uniform(low, high))
    return steps * env.num_envs / (time.perf_counter() - start)


def main() -> int:
    """Run the benchmark and print the numbers."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--steps', type=int, default=2000, help='env steps per case')
    parser.add_argument('--sizes', type=int, nargs='+', default=[64, 1024],
                        help='vector env sizes (default: %(default)s)')
    parser.add_argument('--repeats', type=int, default=3, help='best of (default: 3)')
    args = parser.parse_args()
    cfg = EnvConfig()
    per = cfg.steps_per_period
    best: dict[str, float] = {}
    cases = {'CartPole-v1 (gym.make)': lambda: _single(gym.make('CartPole-v1'), args.steps),
             'MonowheelEnv': lambda: _single(MonowheelEnv(cfg), args.steps)}
    for n in args.sizes:
        env = MonowheelVectorEnv(n, cfg)
        env.reset(seed=0)
        env.step(np.zeros((n, 2)))  # compile or load the batch kernel first
        cases[f'MonowheelVectorEnv, {n} vehicles'] = (
            lambda e=env: _vector(e, max(1, args.steps // max(1, e.num_envs // 64))))
    for _ in range(args.repeats):
        for name, case in cases.items():
            best[name] = max(best.get(name, 0.0), case())
    print(f'{"case":<40} {"env steps/s":>14} {"physics steps/s":>16}')
    for name, rate in best.items():
        physics = rate if name.startswith('CartPole') else rate * per
        print(f'{name:<40} {rate:>14.4g} {physics:>16.4g}')
    print(f'(best of {args.repeats}; monowheel: {per} RK4 steps of {cfg.dt:g} s per env step; '
          'CartPole: 1 Euler step of 0.02 s)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
