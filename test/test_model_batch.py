# Copyright 2026 monowheel_sim developers
# SPDX-License-Identifier: Apache-2.0
"""The vectorised batch integrator gives the scalar model's trajectories, vehicle by vehicle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from monowheel_sim.model import (
    InputError,
    MonowheelModel,
    MonowheelParams,
    limit_couples,
    simulate,
)
from monowheel_sim.model.batch import BatchModel, limit_couples_batch, simulate_batch

P = MonowheelParams()


def _engine(t: float) -> float:
    return 2.0 if t < 0.8 else -1.0


def _brake(t: float) -> float:
    return 0.0 if t < 1.2 else 90.0


@pytest.mark.parametrize('variant', ['full', 'paper'])
def test_batch_equals_scalar_through_stops_and_brake_locks(variant):
    batch = BatchModel.sweep(P, variant, body_cog_distance=[0.2, 0.35],
                             rolling_resistance_length=[0.0, 0.009, 0.03])
    x0 = np.array([[0.0, 0.0, 0.0, 0.0], [0.1, 0.0, 0.0, 1.0], [0.0, 0.0, 0.5, 0.0],
                   [0.0, 0.0, 0.0, -1.0], [0.2, 1.0, 0.3, 0.3], [0.0, 0.0, 0.0, 2.0]])
    got = simulate_batch(batch, 3.0, engine_torque=_engine, brake_torque=_brake,
                         initial_state=x0)
    for i, p in enumerate(batch.params):
        ref = simulate(MonowheelModel(p, variant), 3.0, engine_torque=_engine,
                       brake_torque=_brake, initial_state=x0[i])
        # The same equations in the same order: identical, not merely close.
        assert np.array_equal(ref.state, got.state[:, i, :]), i
    # The scenario does exercise the stick phases it is meant to: a stopped wheel and (in the
    # full model, where the brake acts between frame and wheel) a locked brake, frame and
    # wheel turning together, at some time after the start.
    later = got.state[1:]
    assert np.any(later[:, :, 3] == 0.0)
    if variant == 'full':
        assert np.any((later[:, :, 2] == later[:, :, 3]) & (later[:, :, 3] != 0.0))


def test_sweep_is_a_grid_with_the_last_parameter_fastest():
    batch = BatchModel.sweep(P, body_cog_distance=[0.2, 0.3], gear_ratio=[4.0, 5.0, 6.0])
    assert batch.n == 6
    assert [(p.body_cog_distance, p.gear_ratio) for p in batch.params] == [
        (0.2, 4.0), (0.2, 5.0), (0.2, 6.0), (0.3, 4.0), (0.3, 5.0), (0.3, 6.0)]


def test_limits_match_the_scalar_function():
    batch = BatchModel.sweep(P, max_engine_power=[3000.0, 6000.0])
    rng = np.random.default_rng(3)
    for _ in range(50):
        ce, cb, w = rng.uniform(-30, 30), rng.uniform(-100, 900), rng.uniform(-2000, 2000)
        got = limit_couples_batch(batch, [ce, ce], [cb, cb], [w, w])
        for i, p in enumerate(batch.params):
            assert (got[0][i], got[1][i]) == pytest.approx(limit_couples(p, ce, cb, w),
                                                           rel=1e-15)


def test_bad_inputs():
    batch = BatchModel([P, P])
    with pytest.raises(InputError, match=r'state: must be a finite array of shape \(2, 4\)'):
        batch.step(np.zeros((3, 4)), 0.0, 0.0, 1e-3)
    with pytest.raises(InputError, match='state: must be a finite'):
        batch.step(np.full((2, 4), math.nan), 0.0, 0.0, 1e-3)
    with pytest.raises(InputError, match='brake_torque >= 0'):
        batch.step(np.zeros((2, 4)), 0.0, -1.0, 1e-3)
    with pytest.raises(InputError, match='dt: must be'):
        batch.step(np.zeros((2, 4)), 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match='at least one vehicle'):
        BatchModel([])
