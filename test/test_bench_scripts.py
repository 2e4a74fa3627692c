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
"""The benchmark scripts still run (tiny sizes; nothing here is timed or compared)."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]


def _run(script: str, *args: str) -> str:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    result = subprocess.run([sys.executable, str(ROOT / 'bench' / script), *args], cwd=ROOT,
                            env=env, capture_output=True, text=True, timeout=600, check=False)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def test_bench_core_runs():
    out = _run('bench_core.py', '--steps', '50', '--repeats', '1', '--sides', '3',
               '--sweep-side', '3')
    assert 'scalar step, moving' in out and 'vehicle-steps/s' in out
    assert 'design sweep, 3 x 3 vehicles' in out


def test_bench_peers_runs_without_mujoco():
    out = _run('bench_peers.py', '--duration', '0.2', '--batch-sizes', '4', '--repeats', '1',
               '--skip-mujoco', '--skip-fine-rk4')
    assert 'DOP853' in out and 'no-slip drift' in out


def test_bench_envs_runs():
    out = _run('bench_envs.py', '--steps', '20', '--sizes', '4', '--repeats', '1')
    assert 'MonowheelVectorEnv, 4 vehicles' in out and 'CartPole-v1' in out


def test_bench_distributed_runs():
    # A LocalCluster of worker processes, bound to 127.0.0.1 (the suite runs in a private
    # network namespace).
    out = _run('bench_distributed.py', '--vehicles', '8', '--duration', '0.01', '--workers',
               '1', '--tasks', '4')
    assert 'LocalCluster, 1 worker process, 4 tasks' in out and 'bit for bit' in out
    assert 'overhead per task (4 tasks' in out


def test_bench_world_step_runs():
    out = _run('bench_world_step.py', '--sizes', '1', '3', '--periods', '2')
    assert '| 3 |' in out and 'bit for bit' in out and 'DIFFER' not in out


def test_bench_fleet_runs():
    from ros_helpers import domain_id_for

    out = _run('bench_fleet.py', '--vehicles', '2', '--seconds', '1.5', '--domain-id',
               str(domain_id_for(__name__)))
    assert '| 2 | CPython |' in out and '| 2 | compiled |' in out
