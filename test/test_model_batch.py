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
"""The vectorised batch integrator gives the scalar model's trajectories, vehicle by vehicle."""

from __future__ import annotations

import dataclasses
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
from monowheel_sim.model.powertrain import CUT, HOLD

P = MonowheelParams()
#: A table that bites between 60 and 200 rad/s of engine speed.
CURVE = {'engine_curve_speed_1': 0.0, 'engine_curve_speed_2': 60.0,
         'engine_curve_speed_3': 100.0, 'engine_curve_speed_4': 140.0,
         'engine_curve_speed_5': 200.0, 'engine_curve_fraction_1': 1.0,
         'engine_curve_fraction_2': 1.0, 'engine_curve_fraction_3': 0.6,
         'engine_curve_fraction_4': 0.5, 'engine_curve_fraction_5': 0.4}


def _engine(t: float) -> float:
    return 2.0 if t < 0.8 else -1.0


def _brake(t: float) -> float:
    return 0.0 if t < 1.2 else 90.0


@pytest.mark.parametrize('variant', ['full', 'paper', 'printed'])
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


def _engine_hard(t: float) -> float:
    return 6.0 if t < 0.8 else -1.0


@pytest.mark.parametrize('variant', ['full', 'paper', 'printed'])
def test_batch_equals_scalar_through_the_powertrain_events(variant):
    """Rev limiter (held and cut), the table's segments, a lossy drivetrain, drag height."""
    base = dataclasses.replace(P, **CURVE)
    batch = BatchModel.sweep(base, variant, drivetrain_efficiency=[1.0, 0.8],
                             max_engine_speed=[1e9, 150.0], drag_height=[0.0, 1.1])
    x0 = np.array([[0.0, 0.0, 0.0, 0.0], [0.1, 0.0, 0.0, 1.0], [0.0, 0.0, 0.5, 0.0],
                   [0.0, 0.0, 0.0, -1.0], [0.2, 1.0, 0.3, 0.3], [0.0, 0.0, 0.0, 2.0],
                   [0.0, 0.0, 0.0, 1.5], [0.0, 0.0, 0.0, -1.8]])
    got = simulate_batch(batch, 3.0, engine_torque=_engine_hard, brake_torque=_brake,
                         initial_state=x0)
    engine_modes: set[int] = set()
    for i, p in enumerate(batch.params):
        model = MonowheelModel(p, variant)
        ref = simulate(model, 3.0, engine_torque=_engine_hard, brake_torque=_brake,
                       initial_state=x0[i])
        assert np.array_equal(ref.state, got.state[:, i, :]), i
        engine_modes |= {abs(model.evaluate(x, ref.engine_torque[k], ref.brake_torque[k])
                             .mode[2]) for k, x in enumerate(ref.state[:-1])}
    # The scenario does exercise the engine's events: the limiter (held, or cut beyond it)
    # and the table's segments.
    assert {HOLD, CUT} & engine_modes
    assert any(3 <= m < CUT for m in engine_modes)


def test_sweep_is_a_grid_with_the_last_parameter_fastest():
    batch = BatchModel.sweep(P, body_cog_distance=[0.2, 0.3], gear_ratio=[4.0, 5.0, 6.0])
    assert batch.n == 6
    assert [(p.body_cog_distance, p.gear_ratio) for p in batch.params] == [
        (0.2, 4.0), (0.2, 5.0), (0.2, 6.0), (0.3, 4.0), (0.3, 5.0), (0.3, 6.0)]


def test_limits_match_the_scalar_function():
    batch = BatchModel.sweep(dataclasses.replace(P, **CURVE), max_engine_power=[3000.0, 6000.0],
                             max_engine_braking_torque=[4.0, 10.0])
    rng = np.random.default_rng(3)
    for _ in range(50):
        ce, cb, w = rng.uniform(-30, 30), rng.uniform(-100, 900), rng.uniform(-1200, 1200)
        got = limit_couples_batch(batch, ce, cb, w)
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


def test_sampling_chunks_and_envelope_do_not_change_the_trajectory(monkeypatch):
    batch = BatchModel.sweep(P, body_cog_distance=[0.2, 0.35], gear_ratio=[4.0, 6.0])
    full = simulate_batch(batch, 1.0, engine_torque=_engine, brake_torque=40.0)
    # Profiles are sampled in chunks of steps: make the chunks 3 steps long.
    monkeypatch.setattr('monowheel_sim.model.batch._CHUNK', 3 * batch.n)
    sparse = simulate_batch(batch, 1.0, engine_torque=_engine, brake_torque=40.0, every=7)
    assert np.array_equal(sparse.time[:-1], full.time[::7])
    assert np.array_equal(sparse.state[:-1], full.state[::7])
    assert sparse.time[-1] == full.time[-1] and np.array_equal(sparse.state[-1], full.state[-1])
    assert np.array_equal(sparse.minimum, full.state.min(axis=0))
    assert np.array_equal(sparse.maximum, full.state.max(axis=0))


def test_constant_and_array_couples_take_the_one_call_path_with_the_same_result():
    batch = BatchModel([P, P])
    held = simulate_batch(batch, 0.5, engine_torque=np.array([1.0, -1.0]), every=50)
    called = simulate_batch(batch, 0.5, engine_torque=lambda t: np.array([1.0, -1.0]),
                            every=50)
    assert np.array_equal(held.state, called.state)
    assert held.state[-1, 0, 3] > 0.0 > held.state[-1, 1, 3]
    # Mixed: a held per-vehicle array with a shared function of time.
    mixed = simulate_batch(batch, 0.5, engine_torque=np.array([1.0, -1.0]),
                           brake_torque=lambda t: 0.0, every=50)
    assert np.array_equal(held.state, mixed.state)


def test_kernels_run_compiled_and_the_python_fallback_agrees(monkeypatch):
    from monowheel_sim.model import batch as batch_module
    from monowheel_sim.model import compiled

    model = BatchModel.sweep(P, body_cog_distance=[0.2, 0.35])
    compiled_run = simulate_batch(model, 0.3, engine_torque=_engine, brake_torque=_brake)
    assert batch_module._run.compiled == compiled.AVAILABLE
    # Without numba the same function runs in CPython.
    monkeypatch.setattr(compiled, 'AVAILABLE', False)
    monkeypatch.setattr(batch_module, '_run', compiled.Kernel(batch_module._run.python))
    python_run = simulate_batch(model, 0.3, engine_torque=_engine, brake_torque=_brake)
    assert not batch_module._run.compiled
    assert np.array_equal(compiled_run.state, python_run.state)


def test_the_compiled_vehicle_row_has_every_coefficient():
    from monowheel_sim.model.dynamics import Coefficients

    p = dataclasses.replace(P, **CURVE)
    c = MonowheelModel(p).c
    batch = BatchModel([p])
    assert batch._coefficients.shape == (1, len(Coefficients._fields) - 2)
    from monowheel_sim.model.batch import _vehicle

    assert _vehicle(True, False, True, batch._coefficients[0]) == c
    assert _vehicle(True, False, False, batch._coefficients[0]) == MonowheelModel(p).free
    # The envelope's fields follow ``jump`` in the Coefficients, in the same order.
    from monowheel_sim.model.powertrain import Envelope

    first = Coefficients._fields.index('jump') + 1
    last = first + len(Envelope._fields)
    assert Coefficients._fields[first:last] == Envelope._fields
    assert tuple(c[first:last]) == tuple(p.envelope)


def test_bad_profile_values_are_rejected():
    batch = BatchModel([P, P])
    with pytest.raises(InputError, match='must be finite'):
        simulate_batch(batch, 0.1, engine_torque=lambda t: math.nan if t > 0.05 else 1.0)
    with pytest.raises(InputError, match='every: must be an integer'):
        simulate_batch(batch, 0.1, every=0)


@pytest.mark.parametrize('variant', ['full', 'paper', 'printed'])
def test_engine_speed_and_limits_match_the_scalar_model(variant):
    batch = BatchModel.sweep(P, variant, gear_ratio=[4.0, 6.0], max_engine_power=[3e3, 6e3])
    x = np.array([[0.1, 0.0, 0.5, 40.0], [0.0, 1.0, -0.3, 20.0], [0.2, 0.0, 0.0, -30.0],
                  [0.0, 0.0, 1.0, 1.0]])
    speed = batch.engine_speed(x)
    ce, cb = limit_couples_batch(batch, 9.0, 700.0, speed)
    for i, p in enumerate(batch.params):
        model = MonowheelModel(p, variant)
        assert speed[i] == model.engine_speed(x[i])
        assert (ce[i], cb[i]) == limit_couples(p, 9.0, 700.0, model.engine_speed(x[i]))


@pytest.mark.parametrize('variant', ['full', 'paper', 'printed'])
def test_the_compiled_vehicle_is_the_scalar_step_bit_for_bit(variant):
    """Stops, brake locks and the powertrain's events: CompiledVehicle.run == advance()."""
    from monowheel_sim.model import compiled
    from monowheel_sim.model.batch import CompiledVehicle, _steps_one
    from monowheel_sim.model.integrator import advance

    base = dataclasses.replace(P, **CURVE)
    for p in (P, dataclasses.replace(base, drivetrain_efficiency=0.8, max_engine_speed=150.0)):
        model = MonowheelModel(p, variant)
        vehicle = CompiledVehicle(model)
        for x0 in ((0.0, 0.0, 0.0, 0.0), (0.1, 0.0, 0.0, 1.0), (0.2, 1.0, 0.3, 0.3),
                   (0.0, 0.0, 0.0, -1.0)):
            x = model.check_state(x0)
            for k in range(30):  # 30 periods of 10 steps, the couples changing between them
                ce, cb = _engine_hard(k * 0.1), _brake(k * 0.1)
                got = vehicle.run(x, ce, cb, 0.01, 10)
                for row in got:
                    x = advance(model, x, ce, cb, 0.01)
                    assert tuple(row) == x, (variant, x0, k)
    assert _steps_one.compiled == compiled.AVAILABLE


def test_the_compiled_vehicle_refuses_bad_inputs():
    from monowheel_sim.model.batch import CompiledVehicle

    vehicle = CompiledVehicle(MonowheelModel(P))
    for args in (((0.0, 0.0, 0.0, math.nan), 1.0, 0.0, 1e-3, 1),
                 ((0.0, 0.0, 0.0, 0.0), math.inf, 0.0, 1e-3, 1),
                 ((0.0, 0.0, 0.0, 0.0), 1.0, -1.0, 1e-3, 1),
                 ((0.0, 0.0, 0.0, 0.0), 1.0, 0.0, 0.0, 1),
                 ((0.0, 0.0, 0.0, 0.0), 1.0, 0.0, 1e-3, 0),
                 ((0.0, 0.0, 0.0), 1.0, 0.0, 1e-3, 1)):
        with pytest.raises(InputError, match='steps >= 1: got'):
            vehicle.run(*args)


def test_many_steps_in_one_call_are_the_steps_one_by_one():
    batch = BatchModel.sweep(dataclasses.replace(P, **CURVE), drivetrain_efficiency=[1.0, 0.8],
                             max_engine_speed=[1e9, 150.0])
    x0 = np.array([[0.0, 0.0, 0.0, 0.0], [0.1, 0.0, 0.0, 1.0], [0.2, 1.0, 0.3, 0.3],
                   [0.0, 0.0, 0.0, -1.0]])
    ce, cb = np.array([6.0, 2.0, -1.0, 3.0]), np.array([0.0, 90.0, 0.0, 5.0])
    one = x0.copy()
    for _ in range(25):
        one = batch.step(one, ce, cb, 1e-3)
    assert np.array_equal(batch.step(x0, ce, cb, 1e-3, steps=25), one)
    with pytest.raises(InputError, match='steps: must be an integer >= 1'):
        batch.step(x0, ce, cb, 1e-3, steps=0)
