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
"""Grades, hill starts and braking with friction: closed forms against simulation.

Each closed form (steady_state.standstill_grade, climbing_grade, cruise on a grade) is checked
on both sides of its limit by the batch on a grade; the friction braking limit by the scalar
model just below and just above it; the maps' departures from rolling cell by cell against
scalar trajectories.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from monowheel_sim.model import MonowheelModel, MonowheelParams, cruise, simulate
from monowheel_sim.model.analysis import (
    brake_limits,
    brake_map,
    brake_overturn_speed,
    brake_overturn_threshold,
    climb_check,
    hill_start_window,
    hill_starts,
    manoeuvre_map,
    standstill_check,
    with_friction,
)
from monowheel_sim.model.steady_state import climbing_grade, standstill_grade

P = MonowheelParams()
M, G, R = P.total_mass, P.gravity, P.wheel_radius


def _left_rolling(state: np.ndarray) -> np.ndarray:
    """Rows of a scalar trajectory (from a rolling start) off rolling contact."""
    return np.asarray((state[:, 4:] != 0.0).any(axis=1))


def test_a_steady_climb_on_a_grade_is_the_closed_form_cruise():
    p = dataclasses.replace(P, road_grade=0.2)
    c = cruise(p, 3.0)
    # The frame balances the slope too: s Fy + R M g sin(gamma) (drag at the axle).
    frame = P.rolling_resistance_length * M * G * math.cos(0.2) + R * (
        P.air_drag_coefficient * 9.0 + M * G * math.sin(0.2))
    assert c.frame_couple == pytest.approx(frame, rel=1e-12)
    assert c.theta1 == pytest.approx(0.2 - math.asin(frame / P.pendulum_moment), rel=1e-12)
    run = simulate(MonowheelModel(p), 2.0, dt=2e-3, engine_torque=c.engine_torque,
                   initial_state=(c.theta1, 0.0, 0.0, 3.0 / R))
    assert np.abs(run.state[:, 3] * R - 3.0).max() < 1e-9
    assert np.abs(run.state[:, 0] - c.theta1).max() < 1e-9
    assert not _left_rolling(run.state).any()
    # On the flat the closed form is the one it always was.
    assert cruise(P, 3.0) == cruise(dataclasses.replace(P, road_grade=0.0), 3.0)


def test_standstill_grade_is_the_pendulum_moment_and_simulation_agrees():
    g = standstill_grade(P)
    # R M g sin - s M g cos = M1 g rho1: rolling resistance, stuck at rest, helps.
    a, b = R * M * G, -P.rolling_resistance_length * M * G
    expected = math.asin(P.pendulum_moment / math.hypot(a, b)) - math.atan2(b, a)
    assert g.mechanism == 'pendulum' and g.grade == pytest.approx(expected, rel=1e-12)
    assert math.degrees(g.grade) == pytest.approx(19.06, abs=0.01)
    assert g.friction == pytest.approx(math.atan(P.friction_coefficient))
    for holder in ('brake', 'engine'):
        check = standstill_check(P, [0.99 * g.grade, 1.01 * g.grade], holder=holder)
        assert check.stands.tolist() == [True, False], holder
        assert check.distance[1] < -0.01  # rolls back, the tyre rolling
        assert np.isnan(check.departed).all()


@pytest.mark.parametrize(('vehicle', 'mechanism'), [
    (dataclasses.replace(P, max_brake_torque=250.0), 'brake'),
    (with_friction(P, 0.25), 'friction'),
])
def test_standstill_grade_set_by_the_brake_or_friction(vehicle, mechanism):
    g = standstill_grade(vehicle)
    assert g.mechanism == mechanism
    check = standstill_check(vehicle, [0.99 * g.grade, 1.01 * g.grade])
    assert check.stands.tolist() == [True, False]
    # Past the friction limit the tyre slides down the road; past the brake's, it rolls.
    assert np.isnan(check.departed[1]) == (mechanism == 'brake')


@pytest.mark.parametrize(('vehicle', 'speed', 'mechanism'), [
    (P, 1.4, 'pendulum'),
    (P, 10.0, 'pendulum'),
    (dataclasses.replace(P, max_engine_power=2000.0), 5.0, 'engine'),
    (with_friction(P, 0.25), 1.4, 'friction'),
])
def test_climbing_grade_closed_form_against_simulation(vehicle, speed, mechanism):
    g = climbing_grade(vehicle, speed)
    assert g.mechanism == mechanism
    check = climb_check(vehicle, speed, [0.99 * g.grade, 1.01 * g.grade])
    assert check.holds.tolist() == [True, False]
    assert abs(check.speed_change[0]) < 1e-9  # the steady climb is exactly steady
    if mechanism == 'friction':
        assert not math.isnan(check.departed[1])  # the tyre slides
    else:
        assert check.speed_change[1] < -1e-3 and math.isnan(check.departed[1])


def test_walking_pace_gradeability_of_the_default_vehicle():
    # The issue's ~17.7 deg (32 %) at walking pace: 17.66 deg at 1.4 m/s, the pendulum moment.
    g = climbing_grade(P, 1.4)
    assert math.degrees(g.grade) == pytest.approx(17.66, abs=0.01)
    assert 100 * math.tan(g.grade) == pytest.approx(31.8, abs=0.1)
    # Crawling (the limit of a start) rolling resistance opposes: below the standstill grade.
    assert climbing_grade(P, 0.0).grade < g.grade + 1e-3 < standstill_grade(P).grade
    with pytest.raises(ValueError, match='above max_engine_speed'):
        climbing_grade(P, 11.0)


def test_hill_starts_say_what_happens():
    crawl = climbing_grade(P, 0.0).grade
    low, high = hill_start_window(P, crawl)
    assert low == pytest.approx(high, rel=1e-12)  # the window closes at the crawl limit
    stand = standstill_grade(P).grade
    grades = [math.radians(10.0), 0.5 * (crawl + stand), stand + 0.01]
    starts = hill_starts(P, grades)
    assert [h.outcome for h in starts[:1]] == ['starts']
    assert starts[0].can_start and starts[0].distance > 1.0 and math.isnan(starts[0].departed)
    # Held by the brake, but no couple moves it with the frame below level.
    assert starts[1].stands and not starts[1].can_start and starts[1].outcome != 'starts'
    # It cannot even stand: it goes back down the road.
    assert not starts[2].stands and starts[2].distance < -0.5
    # On a road slipperier than the grade (tan > mu_s) it slides down whatever the couple.
    icy = hill_starts(with_friction(P, 0.2), [math.radians(13.0)])[0]
    assert not icy.grips and icy.outcome == 'slides' and icy.distance < 0.0
    assert icy.departed == pytest.approx(2e-3) and icy.tyre == 'slid'
    assert starts[0].tyre == 'rolled'
    with pytest.raises(ValueError, match='uphill'):
        hill_starts(P, [-0.1])


@pytest.mark.parametrize(('mu', 'mechanism'), [(0.9, 'frame past horizontal'), (0.2, 'skid')])
def test_friction_braking_limit_is_a_threshold_of_the_scalar_model(mu, mechanism):
    road = with_friction(P, mu)
    study = brake_limits(P, [mu], [3.0], rounds=2, duration=5.0)
    below, above = study.brake_torque[0, 0], study.failed_torque[0, 0]
    assert study.mechanism[0][0] == mechanism
    assert above - below == pytest.approx(P.max_brake_torque / 11**2)
    model = MonowheelModel(road)
    start = (0.0, 0.0, 0.0, 3.0 / R)
    ok = simulate(model, 5.0, dt=2e-3, brake_torque=below, initial_state=start)
    bad = simulate(model, 5.0, dt=2e-3, brake_torque=above, initial_state=start)
    assert not _left_rolling(ok.state).any() and ok.state[:, 0].max() < 0.5 * math.pi
    assert ok.state[:, 0].max() == study.peak[0, 0]  # the batch is the scalar model
    if mechanism == 'skid':
        assert _left_rolling(bad.state).any()
    else:
        assert not _left_rolling(bad.state).any() and bad.state[:, 0].max() > 0.5 * math.pi
    # The stop of the passing run: the first instant its speed reaches 0, to within the
    # sampling interval.
    speed = R * ok.state[:, 3] + ok.state[:, 5]
    k = int(np.argmax(speed <= 0.0))
    assert abs(study.stop_time[0, 0] - ok.time[k]) <= study.every * study.dt
    assert study.deceleration[0, 0] == pytest.approx(3.0 / study.stop_time[0, 0])


def test_brake_map_cells_report_their_departure_from_rolling():
    mus, speeds = [0.9, 0.2], [1.0, 5.0, 10.0]
    got = brake_map(P, mus, speeds, duration=4.0)
    for i, mu in enumerate(mus):
        model = MonowheelModel(with_friction(P, mu))
        for j, v in enumerate(speeds):
            ref = simulate(model, 4.0, dt=2e-3, brake_torque=P.max_brake_torque,
                           initial_state=(0.0, 0.0, 0.0, v / R))
            off = np.flatnonzero(_left_rolling(ref.state))
            if off.size:
                assert got.departed[i, j] == pytest.approx(ref.time[off[0]], abs=1e-12)
            else:
                assert math.isnan(got.departed[i, j])
            assert got.lifted[i, j] == bool((ref.state[:, 6] > 0.0).any())
            assert got.slid[i, j] == (off.size > 0 and not got.lifted[i, j])
            assert got.peak[i, j] == ref.state[:, 0].max()
    labels = got.labels()
    assert labels[0][0] == 'stop' and labels[1][0] == 'S'  # dry: stops; mu 0.2: skids
    assert labels[0][1] == 'O' and labels[0][2] == 'L O'  # loops, and at 10 m/s lifts off


def test_manoeuvre_map_reports_the_launch_that_lifts_the_wheel():
    xs, ys = [0.15, 0.3], [5.0]
    got = manoeuvre_map(P, 'body_cog_distance', xs, 'gear_ratio', ys, duration=4.0,
                        launch=3.0, dt=2e-3)
    for j, x in enumerate(xs):
        model = MonowheelModel(dataclasses.replace(P, body_cog_distance=x))
        ref = simulate(model, 4.0, dt=2e-3, engine_torque=lambda t: 3.0 if t < 3.0 else 0.0,
                       brake_torque=lambda t: 0.0 if t < 3.0 else 40.0)
        off = np.flatnonzero(_left_rolling(ref.state))
        assert got.rolled[0, j] == (off.size == 0)
        if off.size:
            assert got.departed[0, j] == pytest.approx(ref.time[off[0]], abs=1e-12)
    # The short frame gerbils: it goes over in the launch and lifts the wheel.
    assert got.lifted[0, 0] and got.forward[0, 0] > math.pi and got.rolled[0, 1]


def test_the_brake_loop_limit_on_a_slippery_road_is_a_skid():
    dry = brake_overturn_threshold(P, rounds=1, max_speed=6.0)
    wet = brake_overturn_threshold(with_friction(P, 0.3), rounds=1, max_speed=6.0)
    assert dry.rolled and dry.rolled_below and dry.tyre == 'rolled'
    # A 600 N m stop needs |Fx| / Fy = 0.33 at once: on mu_s 0.3 the tyre slides at the first
    # step, in the runs on both sides of the limit.
    assert wet.tyre == 'slid' and wet.tyre_below == 'slid'
    assert wet.departed == pytest.approx(2e-3) and not wet.rolled
    # The float API is the threshold's value.
    assert brake_overturn_speed(P, rounds=1, max_speed=6.0) == dry.value
