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
"""Gymnasium environments on the model core: speed tracking within the rider-safety limit.

``MonowheelEnv`` (one vehicle, the scalar model's step compiled:
:class:`~monowheel_sim.model.batch.CompiledVehicle`) and ``MonowheelVectorEnv`` (N vehicles,
any mix of parameters, the compiled batch integrator) run the same physics: a step of either is one
control period of ``control_period`` [s], the action held over it as the request, integrated in
``control_period / dt`` fixed RK4 steps with the vehicle's limits and its stick/slip and envelope
events inside each step, exactly as :func:`~monowheel_sim.model.simulate` does (the
equivalence is tested bit for bit). That is the semantics of a lockstep world: the command for
a period, then the state at its end.

* **Action** (Box, float64, N m): (Ce, Cb), the requested engine couple in
  [-max_engine_braking_torque, max_engine_torque] (forward positive) and the brake couple in
  [0, max_brake_torque]. Actions outside the box are clipped to it; a non-finite action raises
  ValueError.
* **Observation** (Box, float64): (psi [rad], theta1_dot [rad/s], v [m/s], v_ref [m/s]): the
  frame's angle from hanging (alpha + theta1 - pi/2 wrapped to (-pi, pi]; negative tilted
  forward), the frame's rate, the speed R * theta2_dot and the target speed.
* **Reward** per step: ``-(control_period) * ((v - v_ref)^2 + effort_weight * (Ce/Ce_max)^2
  + brake_weight * (Cb/Cb_max)^2)``, and ``-termination_penalty`` on the step that
  terminates: the integral of the speed error squared [m^2/s] and of the normalised couples.
* **Termination** when the frame passes ``max_frame_angle`` from hanging (default 45 deg, the
  controller's supervisor limit), checked at the end of every physics step of the period;
  **truncation** after ``horizon`` [s].
* **Reset**: the target speed is drawn uniformly from ``[0, max_target_speed]`` and the start
  speed from ``[0, max_start_speed]`` (the frame at its cruise tilt), both from the
  environment's seeded generator; ``options`` ``{'target_speed': v, 'start_speed': v}`` fix
  them.

This module imports Gymnasium (``pip install ".[gym]"``); the model core does not.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
import math
from typing import Any

import gymnasium as gym
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
import numpy as np
import numpy.typing as npt

from ..model import MonowheelModel, MonowheelParams, State, cruise
from ..model.batch import BatchModel, CompiledVehicle, simulate_batch

__all__ = ['EnvConfig', 'MonowheelEnv', 'MonowheelVectorEnv', 'observe']

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class EnvConfig:
    """The task: timing [s], target and start speeds [m/s], limit [rad], reward weights [1]."""

    dt: float = 1e-3
    control_period: float = 0.01
    horizon: float = 20.0
    max_target_speed: float = 8.0
    max_start_speed: float = 0.0
    max_frame_angle: float = math.radians(45.0)
    effort_weight: float = 0.01
    brake_weight: float = 0.01
    termination_penalty: float = 100.0
    params: MonowheelParams = field(default_factory=MonowheelParams)

    def __post_init__(self) -> None:
        """Check the fields (one ValueError naming the first bad one)."""
        steps = self.control_period / self.dt
        checks = (
            ('dt', 0.0 < self.dt <= 0.01),
            ('control_period', self.control_period > 0.0 and abs(steps - round(steps)) < 1e-9
             and round(steps) >= 1),
            ('horizon', self.horizon >= self.control_period),
            ('max_target_speed', self.max_target_speed >= 0.0),
            ('max_start_speed', self.max_start_speed >= 0.0),
            ('max_frame_angle', 0.0 < self.max_frame_angle <= math.pi),
            ('effort_weight', self.effort_weight >= 0.0),
            ('brake_weight', self.brake_weight >= 0.0),
            ('termination_penalty', self.termination_penalty >= 0.0),
        )
        for name, ok in checks:
            value = getattr(self, name)
            if not (math.isfinite(value) and ok):
                hint = ' (a whole number of dt)' if name == 'control_period' else ''
                msg = f'{name}: invalid value {value!r}{hint}'
                raise ValueError(msg)

    @property
    def steps_per_period(self) -> int:
        """Physics steps per control period."""
        return round(self.control_period / self.dt)

    @property
    def max_periods(self) -> int:
        """Control periods before truncation."""
        return math.floor(self.horizon / self.control_period + 1e-9)


def _action_space(p: MonowheelParams) -> spaces.Box:
    return spaces.Box(np.array([-p.max_engine_braking_torque, 0.0]),
                      np.array([p.max_engine_torque, p.max_brake_torque]), dtype=np.float64)


def _observation_space(cfg: EnvConfig) -> spaces.Box:
    inf = np.inf
    return spaces.Box(np.array([-math.pi, -inf, -inf, 0.0]),
                      np.array([math.pi, inf, inf, cfg.max_target_speed]), dtype=np.float64)


def _frame_angle(p: MonowheelParams, theta1: float) -> float:
    """Frame angle from hanging [rad], wrapped to [-pi, pi).

    Python's float ``%`` is numpy's ``remainder`` (fmod, then the divisor's sign), so this is
    bit for bit the vector environment's array expression, at a fraction of the cost.
    """
    return (p.body_cog_angle + theta1 - 0.5 * math.pi + math.pi) % (2.0 * math.pi) - math.pi


def _frame_angles(alpha: Any, theta1: Array) -> Array:
    """:func:`_frame_angle` of arrays (``alpha`` [rad] broadcast against ``theta1`` [rad])."""
    return np.remainder(alpha + theta1 - 0.5 * math.pi + math.pi, 2.0 * math.pi) - math.pi


def _clip(action: Any, low: npt.NDArray[Any], high: npt.NDArray[Any], n: int | None = None
          ) -> Array:
    a = np.asarray(action, dtype=np.float64)
    shape = (2,) if n is None else (n, 2)
    if a.shape != shape:
        msg = f'action: must have shape {shape} (Ce, Cb in N m), got {a.shape}'
        raise ValueError(msg)
    if not np.all(np.isfinite(a)):
        msg = f'action: must be finite, got {a.tolist()!r}'
        raise ValueError(msg)
    return np.clip(a, low, high)


def _reward(cfg: EnvConfig, v: Any, target: Any, ce: Any, cb: Any, ce_max: Any, cb_max: Any
            ) -> Any:
    """One period's reward (floats or arrays: the same operations, so the same bits)."""
    e = v - target
    u = ce / ce_max
    b = cb / cb_max
    return -cfg.control_period * (e * e + cfg.effort_weight * (u * u)
                                  + cfg.brake_weight * (b * b))


def observe(params: MonowheelParams, state: Sequence[float], target: float) -> Array:
    """Return the observation (psi, theta1_dot, v, v_ref) of a state, as a step returns it.

    ``state`` is the model's 8 values, or (theta1, theta2, theta1_dot, theta2_dot) [rad,
    rad/s] of a rolling tyre; ``target`` the target speed [m/s]. v is the wheel centre's speed
    along the road, R * theta2_dot plus the slip speed. Also for a state that came from
    elsewhere, e.g. sim_node's ``joint_states`` in lockstep, so that a policy sees the same
    observation in both worlds.
    """
    th1, w1, w2 = state[0], state[2], state[3]
    v = params.wheel_radius * w2 + (state[5] if len(state) > 4 else 0.0)
    return np.array([_frame_angle(params, th1), w1, v, target])


def _start(p: MonowheelParams, speed: float) -> State:
    theta1 = cruise(p, speed).theta1 if speed > 0.0 else 0.5 * math.pi - p.body_cog_angle
    return (theta1, 0.0, 0.0, speed / p.wheel_radius, 0.0, 0.0, 0.0, 0.0)


def _draw(rng: np.random.Generator, cfg: EnvConfig, options: dict[str, Any] | None
          ) -> tuple[float, float]:
    """Target and start speed [m/s]: two uniform draws (always both, for reproducibility)."""
    target = float(rng.uniform(0.0, cfg.max_target_speed))
    start = float(rng.uniform(0.0, cfg.max_start_speed))
    options = options or {}
    target = float(options.get('target_speed', target))
    start = float(options.get('start_speed', start))
    if not (math.isfinite(target) and math.isfinite(start) and start >= 0.0):
        msg = f'options: target_speed and start_speed must be finite, start >= 0: {options!r}'
        raise ValueError(msg)
    return target, start


class MonowheelEnv(gym.Env[Any, Any]):
    """One monowheel, the scalar model's step compiled (see the module docstring)."""

    metadata: dict[str, Any] = {'render_modes': []}  # noqa: RUF012 (gymnasium's convention)

    def __init__(self, config: EnvConfig | None = None, **overrides: Any) -> None:
        """Take an :class:`EnvConfig`, or its fields as keywords (``gymnasium.make`` kwargs)."""
        cfg = config if config is not None else EnvConfig(**overrides)
        self.config = cfg
        self.model = MonowheelModel(cfg.params)
        self._vehicle = CompiledVehicle(self.model)  # the scalar step, compiled
        actions = _action_space(cfg.params)
        self._low, self._high = actions.low, actions.high
        self.action_space = actions
        self.observation_space = _observation_space(cfg)
        self._state = _start(cfg.params, 0.0)
        self._target = 0.0
        self._periods = 0

    def _observe(self) -> Array:
        return observe(self.config.params, self._state, self._target)

    @property
    def state(self) -> State:
        """The vehicle's state now (the model's 8 values: :data:`~monowheel_sim.model.State`)."""
        return self._state

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[Array, dict[str, Any]]:
        """Start an episode: target and start speed drawn (or from ``options``)."""
        super().reset(seed=seed)
        self._target, start = _draw(self.np_random, self.config, options)
        self._state = self.model.check_state(_start(self.config.params, start))
        self._periods = 0
        return self._observe(), {'target_speed': self._target}

    def step(self, action: Any) -> tuple[Array, float, bool, bool, dict[str, Any]]:
        """Hold ``action`` (Ce, Cb) [N m] for one control period."""
        cfg, p = self.config, self.config.params
        ce, cb = _clip(action, self._low, self._high)
        ce, cb = float(ce), float(cb)
        states = self._vehicle.run(self._state, ce, cb, cfg.dt, cfg.steps_per_period)
        # The frame angle after every physics step, as the vector environment computes it.
        psi = _frame_angles(p.body_cog_angle, states[:, 0])
        terminated = bool(np.any(np.abs(psi) > cfg.max_frame_angle))
        x = (float(states[-1, 0]), float(states[-1, 1]), float(states[-1, 2]),
             float(states[-1, 3]), float(states[-1, 4]), float(states[-1, 5]),
             float(states[-1, 6]), float(states[-1, 7]))
        self._state = x
        self._periods += 1
        v = p.wheel_radius * x[3] + x[5]  # the wheel centre's speed along the road
        reward = float(_reward(cfg, v, self._target, ce, cb, p.max_engine_torque,
                               p.max_brake_torque))
        if terminated:
            reward -= cfg.termination_penalty
        truncated = not terminated and self._periods >= cfg.max_periods
        return self._observe(), reward, terminated, truncated, {'time': self._periods *
                                                                cfg.control_period}


class MonowheelVectorEnv(VectorEnv[Any, Any, Any]):
    """N monowheels on the compiled batch integrator, next-step autoreset.

    ``params``: one vehicle for all, or one per sub-environment (any mix). Sub-environment i
    is seeded with ``seed + i`` on ``reset(seed=seed)`` and then runs bit for bit as a
    :class:`MonowheelEnv` of its vehicle reset with that seed, given the same actions.
    """

    metadata: dict[str, Any] = {'autoreset_mode': AutoresetMode.NEXT_STEP}  # noqa: RUF012

    def __init__(self, num_envs: int, config: EnvConfig | None = None,
                 params: MonowheelParams | Sequence[MonowheelParams] | None = None,
                 **overrides: Any) -> None:
        """Make ``num_envs`` vehicles (the config's, or ``params``)."""
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            msg = f'num_envs: must be an integer >= 1, got {num_envs!r}'
            raise ValueError(msg)
        cfg = config if config is not None else EnvConfig(**overrides)
        if params is None:
            vehicles = [cfg.params] * num_envs
        elif isinstance(params, MonowheelParams):
            vehicles = [params] * num_envs
        else:
            vehicles = list(params)
            if len(vehicles) != num_envs:
                msg = f'params: {len(vehicles)} vehicles for {num_envs} environments'
                raise ValueError(msg)
        self.config = cfg
        self.num_envs = num_envs
        self.vehicles = vehicles
        self.batch = BatchModel(vehicles)
        self._configs = [EnvConfig(**{**cfg.__dict__, 'params': v}) for v in vehicles]
        self.single_observation_space = _observation_space(cfg)
        single_actions = [_action_space(v) for v in vehicles]
        # Each vehicle's own bounds; the single action space is the first vehicle's.
        self._low = np.array([s.low for s in single_actions])
        self._high = np.array([s.high for s in single_actions])
        self.single_action_space = single_actions[0]
        self.observation_space = spaces.Box(
            np.tile(self.single_observation_space.low, (num_envs, 1)),
            np.tile(self.single_observation_space.high, (num_envs, 1)), dtype=np.float64)
        self.action_space = spaces.Box(self._low, self._high, dtype=np.float64)
        self._radius = np.array([v.wheel_radius for v in vehicles])
        self._alpha = np.array([v.body_cog_angle for v in vehicles])
        self._ce_max = np.array([v.max_engine_torque for v in vehicles])
        self._cb_max = np.array([v.max_brake_torque for v in vehicles])
        self._state = np.zeros((num_envs, 8))
        self._target = np.zeros(num_envs)
        self._periods = np.zeros(num_envs, dtype=np.int64)
        self._autoreset = np.zeros(num_envs, dtype=bool)
        self._rngs = [seeding.np_random(None)[0] for _ in range(num_envs)]

    def _reset_one(self, i: int, options: dict[str, Any] | None) -> None:
        target, start = _draw(self._rngs[i], self.config, options)
        self._target[i] = target
        self._state[i] = _start(self.vehicles[i], start)
        self._periods[i] = 0

    def _observe(self) -> Array:
        psi = _frame_angles(self._alpha, self._state[:, 0])
        return np.column_stack([psi, self._state[:, 2],
                                self._radius * self._state[:, 3] + self._state[:, 5],
                                self._target])

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[Array, dict[str, Any]]:
        """Reset every sub-environment (seeds ``seed + i``, or one per sub-environment)."""
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else seed
            if len(seeds) != self.num_envs:
                msg = f'seed: {len(seeds)} seeds for {self.num_envs} environments'
                raise ValueError(msg)
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        for i in range(self.num_envs):
            self._reset_one(i, options)
        self._autoreset[:] = False
        return self._observe(), {'target_speed': self._target.copy()}

    def step(self, actions: Any) -> tuple[Array, Array, Array, Array, dict[str, Any]]:
        """Hold each action for one control period; sub-environments that ended reset."""
        cfg = self.config
        a = _clip(actions, self._low, self._high, self.num_envs)
        run = simulate_batch(self.batch, cfg.control_period, dt=cfg.dt, engine_torque=a[:, 0],
                             brake_torque=a[:, 1], initial_state=self._state, every=1)
        psi = _frame_angles(self._alpha[None, :], run.state[1:, :, 0])
        terminated = np.any(np.abs(psi) > cfg.max_frame_angle, axis=0)
        moving = ~self._autoreset
        self._state[moving] = run.state[-1][moving]
        self._periods[moving] += 1
        v = self._radius * self._state[:, 3] + self._state[:, 5]  # along the road
        reward = _reward(cfg, v, self._target, a[:, 0], a[:, 1], self._ce_max, self._cb_max)
        reward = np.where(terminated, reward - cfg.termination_penalty, reward)
        truncated = ~terminated & (self._periods >= cfg.max_periods)
        # Next-step autoreset: a sub-environment that ended on the previous step resets now
        # (reward 0, not terminated or truncated) and ignores its action.
        for i in np.flatnonzero(self._autoreset):
            self._reset_one(int(i), None)
        reward[self._autoreset] = 0.0
        terminated[self._autoreset] = False
        truncated[self._autoreset] = False
        self._autoreset = terminated | truncated
        return (self._observe(), reward, terminated, truncated,
                {'time': self._periods * cfg.control_period})
