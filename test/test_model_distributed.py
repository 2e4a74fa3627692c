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
"""Sweeps over Dask: bit for bit the single-process batch; the Monte Carlo study.

Most tests run a LocalCluster whose workers are threads of this process (Dask's in-process
transport, no socket: it starts fast); two run worker processes as ``analyze --workers`` does,
bound to 127.0.0.1, inside the test's network namespace (the suite runs in one).
"""

from __future__ import annotations

from collections.abc import Iterator
import dataclasses
from functools import partial
import math
import subprocess
import sys
from typing import Any

import numpy as np
import pytest
from ros_helpers import ROOT

from monowheel_sim.model import MonowheelParams
from monowheel_sim.model.analysis import brake_overturn_speed, manoeuvre_map
from monowheel_sim.model.batch import BatchModel, simulate_batch
from monowheel_sim.model.distributed import (
    Distribution,
    brake_loop_probability,
    local_client,
    parse_distributions,
    simulate_distributed,
    wilson_interval,
)

P = MonowheelParams()


@pytest.fixture(scope='module')
def client() -> Iterator[Any]:
    from dask.distributed import Client, LocalCluster

    # Workers as threads of this process, over Dask's in-process transport: no socket at all.
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                           dashboard_address=None)
    with Client(cluster) as c:
        yield c
    cluster.close()


def test_distributed_is_the_batch_bit_for_bit(client: Any) -> None:
    batch = BatchModel.sweep(P, body_cog_distance=[0.2, 0.3, 0.35],
                             rolling_resistance_length=[0.0, 0.009, 0.02])
    n = batch.n
    x0 = np.zeros((n, 4))
    x0[:, 3] = np.linspace(0.0, 5.0, n)
    per_vehicle = np.linspace(1.0, 4.0, n)

    def engine(t: float) -> Any:
        return per_vehicle if t < 0.5 else 0.0

    kwargs = {'engine_torque': engine, 'brake_torque': lambda t: 0.0 if t < 0.7 else 60.0,
              'initial_state': x0, 'every': 50}
    ref = simulate_batch(batch, 1.2, **kwargs)
    for tasks in (1, 2, 4, n):
        got = simulate_distributed(batch, 1.2, client=client, tasks=tasks, **kwargs)
        assert np.array_equal(got.time, ref.time)
        assert np.array_equal(got.state, ref.state), tasks
        assert np.array_equal(got.minimum, ref.minimum)
        assert np.array_equal(got.maximum, ref.maximum)
    # Shared couples and one start for all, the default number of tasks.
    ref = simulate_batch(batch, 0.5, engine_torque=2.0)
    got = simulate_distributed(batch, 0.5, client=client, engine_torque=2.0)
    assert np.array_equal(got.state, ref.state)


def test_the_manoeuvre_map_over_a_cluster_is_the_single_process_one(client: Any) -> None:
    args = (P, 'body_cog_distance', [0.2, 0.3, 0.4], 'gear_ratio', [4.0, 5.0])
    kwargs = {'duration': 2.0, 'launch': 1.0, 'dt': 2e-3}
    ref = manoeuvre_map(*args, **kwargs)
    got = manoeuvre_map(*args, simulate=partial(simulate_distributed, client=client), **kwargs)
    assert np.array_equal(got.forward, ref.forward, equal_nan=True)
    assert np.array_equal(got.backward, ref.backward, equal_nan=True)


def test_monte_carlo_of_a_brake_from_speed(client: Any) -> None:
    # A degenerate spread: every vehicle is the default one, whose locked brake takes the frame
    # over the top from 3.35 m/s (brake_overturn_speed): all above, none below.
    v = brake_overturn_speed(P, criterion='over the top')
    same = {'body_mass': Distribution('uniform', P.body_mass, P.body_mass)}
    above = brake_loop_probability(P, same, samples=40, seed=1, speed=v + 0.05)
    below = brake_loop_probability(P, same, samples=40, seed=1, speed=v - 0.05)
    assert (above.hits, above.n, below.hits) == (40, 40, 0)
    assert above.probability == 1.0 and above.low > 0.9 and below.high < 0.1
    assert (above.left_rolling, below.left_rolling) == (0, 0)  # loops, not skids
    # On ice the locked brake skids: every stop leaves rolling, and none loops the rider.
    ice = dataclasses.replace(P, friction_coefficient=0.1, kinetic_friction_coefficient=0.05)
    skid = brake_loop_probability(ice, same, samples=8, seed=1, speed=3.0)
    assert (skid.left_rolling, skid.hits, skid.hits_left_rolling) == (8, 0, 0)
    # A real spread: seeded, so the same draw gives the same answer, with the cluster too.
    spread = parse_distributions('body_cog_distance=normal:0.3:0.05, body_mass=uniform:60:100')
    one = brake_loop_probability(P, spread, samples=64, seed=7, speed=3.0)
    two = brake_loop_probability(P, spread, samples=64, seed=7, speed=3.0, client=client,
                                 tasks=3)
    assert one == two
    assert 0 < one.hits < one.n + one.invalid  # the spread straddles the limit
    assert one.low <= one.probability <= one.high
    past = brake_loop_probability(P, spread, samples=64, seed=7, speed=3.0,
                                  criterion='past horizontal')
    assert past.hits >= one.hits  # over the top is past horizontal first


def test_invalid_draws_are_counted_and_left_out() -> None:
    # A negative mass is refused by the model: those draws are left out, counted.
    result = brake_loop_probability(P, {'body_mass': Distribution('uniform', -50.0, 50.0)},
                                    samples=50, seed=3, speed=1.0)
    assert result.invalid > 0 and result.n + result.invalid == 50


def test_wilson_interval_against_its_closed_form() -> None:
    low, high = wilson_interval(0, 100)
    assert low == 0.0 and high == pytest.approx(0.03699, abs=1e-5)  # 3.84/(100+3.84)
    low, high = wilson_interval(50, 100)
    assert (low, high) == (pytest.approx(0.40383, abs=1e-5), pytest.approx(0.59617, abs=1e-5))
    assert wilson_interval(0, 0) == (0.0, 1.0)


@pytest.mark.parametrize(('text', 'message'), [
    ('', 'no distribution given'),
    ('body_mass', 'expected NAME=KIND:A:B'),
    ('mass=normal:1:2', "'mass' is not a vehicle parameter"),
    ('body_mass=gamma:1:2', "distribution 'gamma': expected one of normal, uniform"),
    ('body_mass=normal:x:2', 'A and B must be numbers'),
    ('body_mass=normal:1:-2', 'the standard deviation must be >= 0'),
    ('body_mass=uniform:3:2', 'high must be >= low'),
    ('body_mass=normal:1:2, body_mass=normal:1:2', 'body_mass is given twice'),
    ('body_mass=normal:nan:2', 'the numbers must be finite'),
])
def test_bad_distributions_name_the_item(text: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        parse_distributions(text)


def test_a_local_cluster_of_processes_binds_to_loopback() -> None:
    with local_client(2) as c:
        info = c.scheduler_info()
        addresses = [c.scheduler.address, *info['workers']]
        assert all(a.startswith('tcp://127.0.0.1:') for a in addresses), addresses
        batch = BatchModel.sweep(P, body_cog_distance=[0.2, 0.3])
        ref = simulate_batch(batch, 0.3, engine_torque=2.0)
        assert np.array_equal(simulate_distributed(batch, 0.3, client=c,
                                                   engine_torque=2.0).state, ref.state)
        c.cluster.close()


def test_analyze_monte_carlo_on_workers_and_bad_input(tmp_path: Any) -> None:
    cmd = [sys.executable, '-m', 'monowheel_sim.tools.analyze', '--out', str(tmp_path / 'r')]
    done = subprocess.run([*cmd, '--monte-carlo', 'body_cog_distance=normal:0.3:0.05',
                           '--samples', '32', '--seed', '5', '--speed', '3.0',
                           '--workers', '2'], capture_output=True, text=True, timeout=300,
                          cwd=ROOT, check=False)
    assert done.returncode == 0, done.stderr
    expected = brake_loop_probability(
        P, parse_distributions('body_cog_distance=normal:0.3:0.05'), samples=32, seed=5,
        speed=3.0)
    assert f'{expected.hits} of {expected.n}' in done.stdout
    assert (tmp_path / 'r' / 'monte_carlo.md').read_text().count(f'{expected.hits} of') == 1
    done = subprocess.run([*cmd, '--monte-carlo', 'body_mass=normal:1:-2'], capture_output=True,
                          text=True, timeout=120, cwd=ROOT, check=False)
    assert done.returncode == 2
    lines = [ln for ln in done.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and 'the standard deviation must be >= 0' in lines[0], done.stderr
    done = subprocess.run([*cmd, '--workers', '2', '--scheduler', 'tcp://127.0.0.1:1'],
                          capture_output=True, text=True, timeout=120, cwd=ROOT, check=False)
    assert done.returncode == 2
    assert '--workers and --scheduler: give one or the other' in done.stderr


def test_distribution_draws_are_reproducible() -> None:
    rng_a, rng_b = np.random.default_rng(9), np.random.default_rng(9)
    d = Distribution('normal', 1.0, 0.5)
    assert np.array_equal(d.sample(rng_a, 10), d.sample(rng_b, 10))
    uniform = dataclasses.replace(d, kind='uniform', b=2.0)
    assert uniform.sample(np.random.default_rng(1), 5).min() >= 1.0
    assert not math.isnan(float(d.sample(np.random.default_rng(2), 1)[0]))
