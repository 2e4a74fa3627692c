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
"""One policy, two worlds: MonowheelEnv offline and sim_node in lockstep give the same run.

    .venv/bin/python examples/lockstep_policy.py [--periods N] [--target V]

A policy (here a fixed one, a speed loop with frame damping; a trained one plugs in the same
way) drives the Gymnasium environment for N control periods, and then sim_node, started as a
child process with ``lockstep:=true`` at real-time factor 0: this script answers each of its
``joint_states`` with ``cmd_couples`` from the same policy, fed the same observation
(:func:`monowheel_sim.envs.observe`). Both worlds hold an action over one control period
(10 physics steps of 1 ms) from the state that it answers, so the runs agree bit for bit; the
script prints the largest difference and exits 1 if there is any.

ROS traffic stays on this machine: the script applies the package's loopback-only DDS settings
(refusing an inherited setting that would reach further) and uses the environment's
``ROS_DOMAIN_ID`` (one derived from its process id if unset).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import subprocess
import sys
import threading
import time
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from monowheel_sim.envs import MonowheelEnv, observe  # noqa: E402
from monowheel_sim.model import MonowheelParams  # noqa: E402

State = tuple[float, float, float, float]


def policy(obs: np.ndarray) -> np.ndarray:
    """(Ce, Cb) [N m] from (psi, theta1_dot, v, v_ref): speed loop, frame damping, brake."""
    psi, w1, v, v_ref = obs
    ce = float(np.clip(1.0 * (v_ref - v) + 5.0 * w1 - 3.0 * psi, -2.0, 3.0))
    cb = 8.0 if v > v_ref + 0.3 else 0.0
    return np.array([ce, cb])


def offline(periods: int, target: float) -> list[State]:
    """Return the states of the environment's episode: at reset, then after each step."""
    env = MonowheelEnv()
    obs, _ = env.reset(options={'target_speed': target, 'start_speed': 0.0})
    # The model's state is 8 values; joint_states carries the rolling tyre's first four (the
    # episode's tyre rolls throughout: its slip, slip speed and clearance stay 0).
    states = [env.state[:4]]
    for _ in range(periods):
        obs, _, terminated, _, _ = env.step(policy(obs))
        states.append(env.state[:4])
        if terminated:
            break
    return states


def in_lockstep(periods: int, target: float, initial: State, timeout: float = 120.0
                ) -> list[State]:
    """Return the states sim_node publishes in lockstep while this answers ``periods``."""
    from monowheel_sim.ros_environment import apply_checked_environment

    apply_checked_environment('lockstep_policy')
    os.environ.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 101 + 1))
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState

    from monowheel_sim.nodes.interfaces import joint_state

    params = MonowheelParams()
    sim = subprocess.Popen(
        [sys.executable, '-m', 'monowheel_sim.nodes.sim_node', '--ros-args',
         '-p', 'lockstep:=true', '-p', 'real_time_factor:=0.0', '-p', 'cmd_timeout:=0.0',
         '-p', 'lockstep_timeout_s:=60.0', '-p', 'publish_markers:=false',
         *(arg for name, value in zip(('initial_theta1', 'initial_theta2',
                                       'initial_theta1_dot', 'initial_theta2_dot'),
                                      initial, strict=True)
           for arg in ('-p', f'{name}:={value!r}'))],
        cwd=ROOT, stderr=subprocess.DEVNULL)
    rclpy.init()
    node = rclpy.create_node('lockstep_policy')
    states: list[State] = []
    done = threading.Event()
    pub = node.create_publisher(JointState, 'cmd_couples', 10)

    def on_state(msg: Any) -> None:
        state = joint_state(msg)  # by name: frame_joint, wheel_joint
        if state is None:
            return
        states.append(state)
        if len(states) > periods:
            done.set()
            return
        ce, cb = policy(observe(params, state, target))
        pub.publish(JointState(name=['engine', 'brake'], effort=[float(ce), float(cb)]))

    node.create_subscription(JointState, 'joint_states', on_state, QoSProfile(depth=1000))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    end = time.monotonic() + timeout
    try:
        while not done.is_set():
            if time.monotonic() > end or sim.poll() is not None:
                msg = f'sim_node did not run {periods} periods (exit {sim.poll()})'
                raise RuntimeError(msg)
            executor.spin_once(timeout_sec=0.05)
    finally:
        sim.terminate()
        sim.wait(30)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return states[:periods + 1]


def main(argv: list[str] | None = None) -> int:
    """Run both worlds; 0 if they agree bit for bit."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--periods', type=int, default=800, help='control periods (10 ms)')
    parser.add_argument('--target', type=float, default=3.0, help='target speed [m/s]')
    args = parser.parse_args(argv)
    env_states = offline(args.periods, args.target)
    sim_states = in_lockstep(len(env_states) - 1, args.target, env_states[0])
    diff = np.abs(np.array(env_states) - np.array(sim_states))
    n = len(env_states) - 1
    r = MonowheelParams().wheel_radius
    print(f'{n} periods ({n * 0.01:g} s): final speed {env_states[-1][3] * r:.3f} m/s '
          f'(MonowheelEnv) and {sim_states[-1][3] * r:.3f} m/s (sim_node in lockstep); '
          f'largest state difference {diff.max():.3g}')
    identical = env_states == sim_states
    print('bit-identical' if identical else 'the runs differ')
    return 0 if identical else 1


if __name__ == '__main__':
    sys.exit(main())
