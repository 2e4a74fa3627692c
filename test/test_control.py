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
"""The controller logic without ROS: the reduced frame model, the supervisor, the closed loop.

The closed-loop checks run the model and :class:`SpeedController` in one process
(:func:`run_closed_loop`), the same arrangement as sim_node + controller_node, in a few seconds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
import math
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

from monowheel_sim.config.controller import (
    CONTROLLER_OPTIONS,
    ControllerOptions,
    render_controller_file,
)
from monowheel_sim.control import (
    ControlOutput,
    CoupleBounds,
    SetpointTimeout,
    SpeedController,
    VehicleConstants,
    allocate,
    coast_tilt_limits,
    frame_bounds,
    frame_gains,
)
from monowheel_sim.control.closed_loop import run_closed_loop
from monowheel_sim.control.controller import (
    HARD_FACTOR,
    MAX_STATE_RATE,
    MODE_CONTROL,
    MODE_FLIGHT,
    MODE_HOLDING,
    MODE_INVALID,
    MODE_OUTPACED,
    MODE_SKID,
    MODE_SPIN,
    PERSISTENCE_S,
    RECOVERY_S,
    engine_wheel_couple,
)
from monowheel_sim.control.timing import MISS_LIMIT, CommandLag, LoopDelayMeter
from monowheel_sim.control.traction import (
    CAP_RELAX_S,
    FLIGHT,
    FLIGHT_CLEARANCE,
    ROLLING,
    SKID,
    SPIN,
    TractionControl,
    read_tyre,
)
from monowheel_sim.model import (
    MonowheelModel,
    MonowheelParams,
    ParameterError,
    cruise,
    limit_couples,
    simulate,
    top_speed,
)

PARAMS = MonowheelParams()
MODEL = MonowheelModel(PARAMS)
VEH = VehicleConstants.from_params(PARAMS)
#: The default vehicle without its rev limiter: drag-limited, at 24 m/s, where drag holds a
#: coasting frame forward (the default vehicle's rev limiter caps it at 10.1 m/s).
FAST = replace(PARAMS, max_engine_speed=1e9)
FAST_MODEL = MonowheelModel(FAST)
FAST_VEH = VehicleConstants.from_params(FAST)
DEFAULTS = ControllerOptions.from_mapping({})
LIMIT = DEFAULTS.max_frame_angle


def overturned(state: tuple[float, float, float, float]) -> bool:
    return abs(VEH.psi(state[0])) > 0.5 * math.pi


def cruise_state(speed: float) -> tuple[float, float, float, float]:
    c = cruise(PARAMS, speed)
    return (c.theta1, 0.0, 0.0, speed / PARAMS.wheel_radius)


# ------------------------------------------------------------------ the reduced frame model


@pytest.mark.parametrize('drag_height', [0.0, 1.4])
@pytest.mark.parametrize('theta1', [-0.6, -0.2, 0.0, 0.3, 0.7])
@pytest.mark.parametrize('tau', [-300.0, 0.0, 150.0])
def test_reduced_pendulum_matches_the_model(theta1: float, tau: float, drag_height: float
                                            ) -> None:
    # Frame acceleration of the full model vs I_eff * a1 = -P sin(psi) + frame_couple(tau),
    # tau the drivetrain's couple on the wheel (after its losses), with drag at the wheel
    # centre and above it. (Rolling resistance is evaluated with the static normal force in
    # the reduced model: the difference is s * M1 rho1 * ..., below 1 % of the couples here.)
    params = replace(PARAMS, drag_height=drag_height)
    model, veh = MonowheelModel(params), VehicleConstants.from_params(params)
    state = (theta1, 0.0, 0.4, 12.0)
    ce = tau / params.engine_ratio
    ev = model.evaluate(state, ce, 0.0)
    assert ev.engine_torque == ce  # inside the envelope
    assert ev.drive_couple == engine_wheel_couple(veh, ce, 11.6)  # the model's own law
    pend = veh.pendulum(state)
    predicted = (-pend.pendulum_moment * math.sin(pend.psi) + pend.frame_couple(
        ev.drive_couple)) / pend.inertia
    assert ev.theta1_ddot == pytest.approx(predicted, rel=0.02, abs=0.05)


def test_feed_forward_agrees_with_cruise() -> None:
    for v in (2.0, 10.0, 20.0):
        c = cruise(PARAMS, v)
        assert VEH.cruise_couple(v) == pytest.approx(
            PARAMS.drivetrain_efficiency * PARAMS.engine_ratio * c.engine_torque)
        assert VEH.quasi_static_tilt(v) == pytest.approx(c.theta1, abs=1e-12)
        a = VEH.acceleration_at_tilt(VEH.quasi_static_tilt(v, 1.2), VEH.frame_external(v))
        assert a == pytest.approx(1.2)
    assert VEH.cruise_couple(-5.0) == pytest.approx(-VEH.cruise_couple(5.0))


# ------------------------------------------------------------------ the supervisor's bound


def _swing(pend_state: tuple[float, float], inertia: float, P: float, u: float,
           duration: float = 6.0, dt: float = 1e-3) -> float:
    """Largest |psi| of the normalised pendulum I psi'' = P (-sin psi + u), RK4."""
    psi, w = pend_state

    def f(p: float, q: float) -> tuple[float, float]:
        return q, P * (-math.sin(p) + u) / inertia

    peak = abs(psi)
    for _ in range(round(duration / dt)):
        k1 = f(psi, w)
        k2 = f(psi + 0.5 * dt * k1[0], w + 0.5 * dt * k1[1])
        k3 = f(psi + 0.5 * dt * k2[0], w + 0.5 * dt * k2[1])
        k4 = f(psi + dt * k3[0], w + dt * k3[1])
        psi += dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        w += dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        peak = max(peak, abs(psi))
    return peak


def test_bound_is_invariant_and_tight() -> None:
    # Holding either end of the interval keeps the reduced pendulum within the limit, and a
    # couple 5 % beyond it (in frame units) does not.
    rng = np.random.default_rng(4)
    limit = 0.7
    checked = 0
    for _ in range(30):
        state = (rng.uniform(-0.6, 0.6), 0.0, rng.uniform(-1.0, 1.0), rng.uniform(0, 25))
        pend = VEH.pendulum(state)
        bounds = frame_bounds(pend, limit)
        if bounds.empty:
            continue
        checked += 1
        for tau, beyond in ((bounds.low, bounds.low - 0.05 * PARAMS.pendulum_moment),
                            (bounds.high, bounds.high + 0.05 * PARAMS.pendulum_moment)):
            for t, safe in ((tau, True), (beyond, False)):
                u = pend.frame_couple(t) / pend.pendulum_moment
                peak = _swing((pend.psi, pend.rate), pend.inertia, pend.pendulum_moment, u)
                assert (peak <= limit + 1e-6) == safe, (state, t, peak)
    assert checked >= 20


def test_bound_at_rest_allows_a_step_of_the_energy_limit() -> None:
    # From rest at hanging, the largest constant frame couple that stays within L is
    # P (1 - cos L) / L (the step response overshoots to twice the static tilt, roughly).
    pend = VEH.pendulum((0.0, 0.0, 0.0, 0.0))
    bounds = frame_bounds(pend, LIMIT)
    u = (1 - math.cos(LIMIT)) / LIMIT
    assert pend.frame_couple(bounds.high) == pytest.approx(-u * PARAMS.pendulum_moment)
    assert pend.frame_couple(bounds.low) == pytest.approx(u * PARAMS.pendulum_moment)
    assert bounds.high < PARAMS.pendulum_moment  # less than the quasi-static 382.6 N m


def test_empty_bound_protects_the_side_the_frame_swings_to() -> None:
    pend = VEH.pendulum((0.6, 0.0, 4.0, 10.0))  # tilted back and swinging back fast
    bounds = frame_bounds(pend, LIMIT)
    assert bounds.empty
    assert bounds.low == bounds.high > 0.0  # drive, to push the frame forward


def test_bound_rejects_bad_limit() -> None:
    with pytest.raises(ValueError, match=r'limit: must be in \(0, pi\) rad, got 4.0'):
        frame_bounds(VEH.pendulum((0.0, 0.0, 0.0, 0.0)), 4.0)


def test_frame_gains_set_stiffness_and_damping() -> None:
    pend = VEH.pendulum((0.0, 0.0, 0.0, 5.0))
    k_tilt, k_rate = frame_gains(pend, 1.0, 0.7)
    stiffness = pend.pendulum_moment + pend.gain * k_tilt
    assert stiffness == pytest.approx(2 * pend.pendulum_moment)
    assert pend.gain * k_rate / (2 * math.sqrt(stiffness * pend.inertia)) == pytest.approx(0.7)
    assert CoupleBounds(-1.0, 2.0).clip(5.0) == 2.0


# ------------------------------------------------------------------ allocation, watchdog


def test_allocate_engine_first_then_brake() -> None:
    ne, eta = PARAMS.engine_ratio, PARAMS.drivetrain_efficiency
    state = (0.0, 0.0, 0.0, 2.0)  # slow: the engine's torque limit applies, not its power
    ce, cb, tau = allocate(VEH, 350.0, state)  # drive: the wheel gets eta * ne * Ce
    assert (ce, cb, tau) == pytest.approx((350.0 / (eta * ne), 0.0, 350.0))
    ce, cb, tau = allocate(VEH, -100.0, state)  # overrun: the wheel gets ne * Ce / eta
    assert (ce, cb, tau) == pytest.approx((-100.0 * eta / ne, 0.0, -100.0))
    ce, cb, tau = allocate(VEH, -900.0, state)
    assert ce == pytest.approx(-PARAMS.max_engine_braking_torque)
    assert cb == pytest.approx(900.0 - ne * PARAMS.max_engine_braking_torque / eta)
    assert tau == pytest.approx(-900.0)
    fast = (0.0, 0.0, 0.0, 30.0)  # 2100 rad/s at the engine: beyond the rev limiter
    ce, cb, tau = allocate(VEH, -2000.0, fast)  # engine braking is limited by its power
    assert ce == pytest.approx(-PARAMS.max_engine_braking_power / (ne * 30.0))
    assert cb == PARAMS.max_brake_torque
    assert tau == pytest.approx(ne * ce / eta - PARAMS.max_brake_torque)
    assert allocate(VEH, 200.0, fast) == (0.0, 0.0, 0.0)  # no drive beyond the limiter
    # Every split is one the model applies: the wheel couple is the model's drive couple.
    for state in ((0.0, 0.0, 0.0, 2.0), (0.2, 0.0, -1.0, 8.0), (0.0, 0.0, 0.5, -3.0)):
        for request in (-5000.0, -700.0, -30.0, 0.0, 40.0, 400.0, 5000.0):
            ce, cb, tau = allocate(VEH, request, state)
            ev = MODEL.evaluate(state, ce, cb)
            assert (ev.engine_torque, ev.brake_torque) == (ce, cb)
            assert ev.drive_couple - ev.brake_couple == pytest.approx(tau, rel=1e-12,
                                                                      abs=1e-12)


def test_setpoint_timeout() -> None:
    # Same time in both clocks: the watchdog of a sim at real time.
    w = SetpointTimeout(0.5)
    assert w.setpoint(0.0, 0.0) == 0.0
    w.receive(7.0, 1.0, 1.0)
    assert w.setpoint(1.4, 1.4) == 7.0
    assert w.setpoint(1.6, 1.6) == 0.0
    assert (w.timed_out, w.timeouts) == (True, 1)
    assert w.setpoint(2.0, 2.0) == 0.0 and w.timeouts == 1
    w.receive(3.0, 2.1, 2.1)
    assert (w.setpoint(2.2, 2.2), w.timed_out) == (3.0, False)
    off = SetpointTimeout(0.0)
    off.receive(4.0, 0.0, 0.0)
    assert off.setpoint(1e6, 1e6) == 4.0


def test_setpoint_timeout_needs_both_clocks() -> None:
    # A producer paced by either clock never trips the watchdog while it keeps publishing;
    # a producer that stops trips it once the timeout has passed in both.
    timeout = DEFAULTS.cmd_timeout
    wall_paced = SetpointTimeout(timeout)  # `ros2 topic pub -r 1` with the sim at 64x
    sim_paced = SetpointTimeout(timeout)   # a use_sim_time node at 10 Hz, the sim paused often
    for k in range(200):
        wall = 1.0 * k
        wall_paced.receive(5.0, 64.0 * wall, wall)
        assert wall_paced.setpoint(64.0 * wall + 63.9, wall + 0.999) == 5.0
        sim = 0.1 * k
        sim_paced.receive(5.0, sim, 30.0 * k)  # 30 s of wall time between two messages
        assert sim_paced.setpoint(sim + 0.099, 30.0 * k + 29.9) == 5.0
    assert wall_paced.timeouts == sim_paced.timeouts == 0
    stopped = SetpointTimeout(timeout)
    stopped.receive(5.0, 0.0, 0.0)
    assert stopped.setpoint(64.0 * timeout, 0.99 * timeout) == 5.0  # sim time passed, not wall
    assert stopped.setpoint(0.99 * timeout, 64.0 * timeout) == 5.0  # wall time passed, not sim
    assert stopped.setpoint(1.01 * timeout, 1.01 * timeout) == 0.0
    assert stopped.timeouts == 1


def test_default_setpoint_timeout_keeps_a_1_hz_publisher() -> None:
    # `ros2 topic pub` publishes at 1 Hz; one message up to a second late (a loaded machine),
    # or one lost, must not stop the vehicle. The old default (1 s, sim time) tripped here.
    w = SetpointTimeout(DEFAULTS.cmd_timeout)
    t = 0.0
    for k in range(60):
        late = 0.999 if k % 7 == 3 else 0.05
        w.receive(8.0, t, t)
        step = 2.0 if k % 11 == 5 else 1.0  # every 11th message lost
        for tick in range(1, 101):  # the control updates until the next message arrives
            now = t + (step + late) * tick / 100
            assert w.setpoint(now, now) == 8.0, (k, now)
        t += step + late
    assert w.timeouts == 0


# ------------------------------------------------------------------ options


def test_options_rules() -> None:
    assert DEFAULTS.max_frame_angle == pytest.approx(math.radians(45))
    with pytest.raises(ParameterError, match=r'^speed_kp: must be in'):
        ControllerOptions.from_mapping({'speed_kp': -1.0})
    with pytest.raises(ParameterError, match=r'^spead_kp: unknown controller parameter'):
        ControllerOptions.from_mapping({'spead_kp': 1.0})
    with pytest.raises(ParameterError, match=r'^supervisor_margin: must be < max_frame_angle'):
        ControllerOptions.from_mapping({'max_frame_angle': 0.1, 'supervisor_margin': 0.2})
    with pytest.raises(ParameterError, match=r'^max_tilt_command: must be <='):
        ControllerOptions.from_mapping({'max_tilt_command': 0.8})
    with pytest.raises(ParameterError, match=r'^use_stamped_cmd_vel: must be true or false'):
        ControllerOptions.from_mapping({'use_stamped_cmd_vel': 1})
    with pytest.raises(ParameterError, match=r'^setpoint_sync: needs use_stamped_cmd_vel'):
        ControllerOptions.from_mapping({'setpoint_sync': True})
    assert ControllerOptions.from_mapping({'setpoint_sync': True,
                                           'use_stamped_cmd_vel': True}).setpoint_sync


def test_controller_file_round_trips() -> None:
    import yaml
    doc = yaml.safe_load(render_controller_file(PARAMS))
    values = doc['controller_node']['ros__parameters']
    ours = {o.name: values[o.name] for o in CONTROLLER_OPTIONS}
    assert ControllerOptions.from_mapping(ours) == DEFAULTS
    assert MonowheelParams.from_mapping(
        {k: v for k, v in values.items() if k not in ours}) == PARAMS


# ------------------------------------------------------------------ closed loop


def test_steps_are_reached_without_steady_error() -> None:
    ctl = SpeedController(PARAMS, DEFAULTS)

    def sp(t: float) -> float:
        return 4.0 if t < 12.0 else 8.0

    run = run_closed_loop(MODEL, ctl, sp, 24.0)
    for t_end, v in ((12.0, 4.0), (24.0, 8.0)):
        window = (run.time > t_end - 2.0) & (run.time <= t_end)
        assert np.all(np.abs(run.speed[window] - v) < 0.05), run.speed[window]
    assert np.max(np.abs(run.frame_angle)) < LIMIT


def test_hard_stop_from_top_speed_stays_within_the_limit() -> None:
    v0 = 0.98 * top_speed(PARAMS)
    ctl = SpeedController(PARAMS, DEFAULTS)
    run = run_closed_loop(MODEL, ctl, lambda t: 0.0, 20.0, initial_state=cruise_state(v0))
    assert np.max(np.abs(run.frame_angle)) <= LIMIT
    assert abs(run.speed[-1]) < 0.05
    assert ctl.supervisor_interventions > 0


def test_hard_stop_without_supervisor_overturns() -> None:
    # The same manoeuvre with the supervisor off loops the rider: the test above can fail.
    options = ControllerOptions.from_mapping({'supervisor_enabled': False})
    ctl = SpeedController(PARAMS, options)
    run = run_closed_loop(MODEL, ctl, lambda t: 0.0, 20.0,
                          initial_state=cruise_state(0.98 * top_speed(PARAMS)),
                          stop=overturned)
    assert overturned(tuple(run.state[-1]))


def test_slosh_is_damped() -> None:
    # After reaching a set-point the frame settles: the swing 3 s after the end of the ramp
    # is small with the frame loop, and larger without its damping.
    def swing(ratio: float) -> float:
        options = ControllerOptions.from_mapping({'slosh_damping_ratio': ratio})
        run = run_closed_loop(MODEL, SpeedController(PARAMS, options), lambda t: 5.0, 10.0)
        late = run.time > 7.0
        return float(np.ptp(run.frame_angle[late]))

    damped, undamped = swing(0.7), swing(0.0)
    assert damped < math.radians(0.5)
    assert undamped > 3 * damped


def test_state_jump_restarts_without_windup() -> None:
    ctl = SpeedController(PARAMS, DEFAULTS)
    state = cruise_state(15.0)
    for k in range(300):  # cruising at 15 m/s with a set-point of 15
        out = ctl.update(k * 0.01, state, 15.0)
    # The sim resets to rest: without the restart the error of 15 m/s would ask for full drive.
    out = ctl.update(3.0, (0.0, 0.0, 0.0, 0.0), 15.0)
    assert out.reset and ctl.resets == 1
    assert out.reference == pytest.approx(0.0, abs=0.05)
    # Exactly what a fresh controller does there (the pull-away), nothing wound up before.
    fresh = SpeedController(PARAMS, DEFAULTS).update(3.0, (0.0, 0.0, 0.0, 0.0), 15.0)
    assert out.tau_request == pytest.approx(fresh.tau_request)
    assert out.tau_command == pytest.approx(fresh.tau_command)
    # Time going back (a restarted sim) also restarts.
    assert ctl.update(0.0, (0.0, 0.0, 0.0, 0.0), 0.0).reset


# ------------------------------------------------------------------ no input makes it raise


def _assert_within_limits(out: ControlOutput, state: tuple[float, ...],
                          params: MonowheelParams = PARAMS) -> None:
    """Every couple of ``out`` is finite and the engine and brake are within the limits."""
    couples = (out.feed_forward, out.feedback, out.slosh, out.tau_request, out.bounds.low,
               out.bounds.high, out.tau_command, out.engine_torque, out.brake_torque)
    assert all(math.isfinite(x) for x in couples), (state, out)
    speed = 0.0
    if all(math.isfinite(x) for x in state):
        speed = min(max(params.engine_ratio * (state[3] - state[2]), -1e300), 1e300)
    # limit_couples leaves couples that are within the limits unchanged.
    assert limit_couples(params, out.engine_torque, out.brake_torque, speed) == (
        out.engine_torque, out.brake_torque), (state, out)


EXTREMES = (-1e308, -1e6, -1.0, 0.0, 1.0, 1e6, 1e308, math.nan, math.inf, -math.inf)


def test_update_never_raises_on_a_grid_of_states() -> None:
    # Frame angles all round and beyond, rates and speeds far beyond anything physical, every
    # set-point: no exception, finite couples within the actuator limits. (The old code raised
    # "brake_torque: must be finite, got inf" for frame angles beyond the limit.)
    theta1s = [*np.linspace(-3 * math.pi, 3 * math.pi, 37), *EXTREMES]
    rates = [-1e4, -50.0, -3.0, -0.5, 0.0, 0.5, 3.0, 50.0, 1e4, *EXTREMES]
    wheel_rates = [-1e4, -40.0, -4.0, 0.0, 4.0, 13.3, 32.0, 1e4, *EXTREMES]
    checked = invalid = 0
    for theta1 in theta1s:
        for rate in rates:
            for wheel_rate in wheel_rates:
                ctl = SpeedController(PARAMS, DEFAULTS)
                ctl.update(0.0, (0.0, 0.0, 0.0, 0.0), 0.0)
                for k, setpoint in enumerate((30.0, math.nan, -1e300)):
                    state = (theta1, 1.0 + k * 0.01 * wheel_rate, rate, wheel_rate)
                    out = ctl.update(0.01 * (k + 1), state, setpoint)
                    _assert_within_limits(out, state)
                    checked += 1
                    physical = all(math.isfinite(x) for x in state) and max(
                        abs(rate), abs(wheel_rate)) <= MAX_STATE_RATE
                    assert (out.mode == MODE_INVALID) == (not physical), (state, out.mode)
                    invalid += out.mode == MODE_INVALID
    assert checked == 3 * len(theta1s) * len(rates) * len(wheel_rates)
    assert 0 < invalid < checked


def test_update_never_raises_on_random_inputs_and_timing() -> None:
    # Random states (4 values, or 8 with the tyre), set-points, loop delays and time steps
    # (time going back, standing still, tiny, huge and non-finite steps), one controller
    # through all of them.
    rng = np.random.default_rng(11)
    ctl = SpeedController(PARAMS, DEFAULTS)
    t = 0.0
    steps = (0.01, 0.01, 0.01, 0.0, -0.5, 5e-324, 0.3, 2.0, 1e300, math.nan)
    scales = (1.0, 1e3, 1e6)
    for _ in range(20_000):
        if rng.random() < 0.25:
            t += steps[rng.integers(len(steps))]
        else:
            t += 0.01
        scale = scales[rng.integers(len(scales))]
        state: tuple[float, ...] = (
            rng.normal(0.0, 2.0) * scale, rng.normal(0.0, 100.0) * scale,
            rng.normal(0.0, 3.0) * scale, rng.normal(0.0, 15.0) * scale)
        if rng.random() < 0.3:  # with the tyre: sliding, flying, or below the road
            state = (*state, rng.normal(0.0, 5.0) * scale, rng.normal(0.0, 2.0) * scale,
                     rng.normal(0.0, 0.05) * scale, rng.normal(0.0, 1.0) * scale)
        if rng.random() < 0.02:
            i = int(rng.integers(len(state)))
            state = tuple(EXTREMES[rng.integers(len(EXTREMES))] if j == i else x
                          for j, x in enumerate(state))
        setpoint = (rng.normal(0.0, 20.0) if rng.random() < 0.8
                    else EXTREMES[rng.integers(len(EXTREMES))])
        delays = (None, 0.0, 0.01, 0.2, 30.0, -1.0, math.nan, math.inf)
        out = ctl.update(t, state, setpoint, delays[rng.integers(len(delays))])
        _assert_within_limits(out, state)
        if not math.isfinite(t):
            t = 0.0
    assert ctl.invalid_inputs > 0 and ctl.resets > 0 and ctl.outpaced > 0
    t = ctl.traction
    assert t.skids > 0 and t.spins > 0 and t.flights > 0 and t.interventions > 0


@pytest.mark.parametrize('speed', [0.0, 10.0, 24.0, -3.0])
@pytest.mark.parametrize('psi', [0.75, 0.9, 1.2, 1.6, 2.5, 3.1])
def test_beyond_the_limit_the_frame_gets_the_largest_couple_back(psi: float,
                                                                  speed: float) -> None:
    # The probe: a frame beyond the planning angle, at rest or still swinging
    # outwards, gets the largest couple the actuators give towards hanging (drive when it is
    # tilted back, braking when it is tilted forward), finite. The old code raised for these.
    # 24 m/s is beyond the default vehicle's rev limiter: there it is the vehicle without one
    # that drives; the default vehicle has only its brake and engine braking (checked below).
    params = FAST if speed > 20.0 else PARAMS
    for sign in (1.0, -1.0):
        for rate in (0.0, 0.5, 3.0):
            state = (sign * psi, 0.0, sign * rate, speed / params.wheel_radius)
            out = SpeedController(params, DEFAULTS).update(0.0, state, 0.0)
            _assert_within_limits(out, state, params)
            best = allocate(VehicleConstants.from_params(params), sign * math.inf, state)[2]
            assert out.tau_command == pytest.approx(best), (state, out)
            assert sign * out.tau_command > 0.0
    state = (psi, 0.0, 0.0, 24.0 / PARAMS.wheel_radius)  # tilted back beyond the rev limiter
    assert allocate(VEH, math.inf, state) == (0.0, 0.0, 0.0)
    assert SpeedController(PARAMS, DEFAULTS).update(0.0, state, 0.0).tau_command == 0.0


# ------------------------------------------------------------------ coast safety


def test_coast_tilt_limits() -> None:
    # At rest the coasting frame swings symmetrically: every tilt within the limit is
    # coast-safe. At top speed (of the vehicle without a rev limiter) drag holds the coasting
    # frame forward, so the braking tilt that is coast-safe is smaller, and the released frame
    # reaches the limit, not beyond.
    limit = DEFAULTS.planning_angle
    rest = FAST_VEH.pendulum((0.0, 0.0, 0.0, 0.0))
    low, high = coast_tilt_limits(rest, limit)
    assert (low, high) == pytest.approx((-limit, limit), abs=0.02)
    v = top_speed(FAST)
    fast = FAST_VEH.pendulum((0.3, 0.0, 0.0, v / FAST.wheel_radius))
    low, high = coast_tilt_limits(fast, limit)
    assert low == -limit and 0.3 < high < limit - 0.15
    run = simulate(FAST_MODEL, 4.0, initial_state=(high, 0.0, 0.0, v / FAST.wheel_radius))
    reach = np.max(np.abs(run.state[:, 0]))
    assert limit - 0.04 < reach <= limit + 0.01  # the reduced model predicts the swing
    reverse = FAST_VEH.pendulum((0.3, 0.0, 0.0, -5.0 / FAST.wheel_radius))
    low, high = coast_tilt_limits(reverse, limit)
    assert high == limit and -limit < low  # backwards, drag holds the frame back


def _swing_released(psi: float, rate: float, inertia: float, P: float, u: float, u0: float,
                    release: float, duration: float = 6.0, dt: float = 1e-3) -> float:
    """Largest |psi| of I psi'' = P (-sin psi + u), u switched to u0 at ``release`` [s]."""
    def f(p: float, q: float, c: float) -> tuple[float, float]:
        return q, P * (-math.sin(p) + c) / inertia

    peak = abs(psi)
    for k in range(round(duration / dt)):
        c = u if k * dt < release else u0
        k1 = f(psi, rate, c)
        k2 = f(psi + 0.5 * dt * k1[0], rate + 0.5 * dt * k1[1], c)
        k3 = f(psi + 0.5 * dt * k2[0], rate + 0.5 * dt * k2[1], c)
        k4 = f(psi + dt * k3[0], rate + dt * k3[1], c)
        psi += dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        rate += dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        peak = max(peak, abs(psi))
    return peak


def test_bound_is_safe_to_release_at_any_moment() -> None:
    # Either end of the interval, held on the reduced pendulum and released to coast at any
    # moment of the hold, keeps the frame within the coast limit; held, within the limit.
    rng = np.random.default_rng(8)
    limit, coast = DEFAULTS.planning_angle, DEFAULTS.max_frame_angle
    checked = 0
    for _ in range(25):
        state = (rng.uniform(-0.5, 0.5), 0.0, rng.uniform(-1.0, 1.0), rng.uniform(0.0, 32.0))
        pend = FAST_VEH.pendulum(state)
        bounds = frame_bounds(pend, limit, coast_limit=coast)
        if bounds.empty:
            continue
        checked += 1
        P = pend.pendulum_moment
        for tau in (bounds.low, bounds.high):
            u = pend.frame_couple(tau) / P
            held = _swing((pend.psi, pend.rate), pend.inertia, P, u)
            assert held <= limit + 1e-6, (state, tau, held)
            for release in np.linspace(0.0, 2.0, 9):
                peak = _swing_released(pend.psi, pend.rate, pend.inertia, P, u,
                                       pend.coast / P, release, duration=4.0, dt=2e-3)
                assert peak <= coast + 1e-6, (state, tau, release, peak)
    assert checked >= 15
    # Without the release condition the braking end at top speed is not safe to release.
    v = top_speed(FAST) / FAST.wheel_radius
    pend = FAST_VEH.pendulum((0.3, 0.0, 0.5, v))
    plain = frame_bounds(pend, limit).low
    P = pend.pendulum_moment
    peak = max(_swing_released(pend.psi, pend.rate, pend.inertia, P,
                               pend.frame_couple(plain) / P, pend.coast / P, r,
                               duration=4.0, dt=2e-3) for r in np.linspace(0.0, 2.0, 9))
    assert peak > coast


def _release_peak(model: MonowheelModel, state: tuple[float, ...]) -> float:
    """Largest |frame angle| [rad] over 3 s of coasting (zero couples) from ``state``."""
    run = simulate(model, 3.0, initial_state=state, dt=2e-3)
    return float(np.max(np.abs(run.state[:, 0])))


@pytest.mark.parametrize('drag', [PARAMS.air_drag_coefficient, 1.0])
def test_release_from_any_controlled_state_stays_within_max_frame_angle(drag: float) -> None:
    # The supervisor keeps every state coast-safe: released (zero couples: the sim's command
    # timeout, a dead controller, the loop delay guard) at any moment of a hard stop from top
    # speed, the frame stays within max_frame_angle. With drag 1 kg/m the old supervisor
    # braked at a tilt whose release reached 47.7 deg.
    params = replace(PARAMS, air_drag_coefficient=drag)
    model = MonowheelModel(params)
    v = 0.99 * top_speed(params)
    c = cruise(params, v)
    ctl = SpeedController(params, DEFAULTS)
    run = run_closed_loop(model, ctl, lambda t: 0.0, 6.0,
                          initial_state=(c.theta1, 0.0, 0.0, v / params.wheel_radius))
    assert run.peak_frame_angle > math.radians(25)  # it did brake hard
    peaks = [_release_peak(model, tuple(x)) for x in run.state[::10]]
    assert max(peaks) <= DEFAULTS.max_frame_angle, math.degrees(max(peaks))


# ------------------------------------------------------------------ the loop delay guard


def test_guard_coasts_while_outpaced_and_resumes() -> None:
    ctl = SpeedController(PARAMS, DEFAULTS)
    state = cruise_state(8.0)
    limit = DEFAULTS.max_loop_delay
    t = 0.0
    for _ in range(300):
        out = ctl.update(t, state, 8.0, 0.2 * limit)
        t += 0.01
    assert out.mode == MODE_CONTROL and out.engine_torque > 0.0
    integral = ctl._integral
    # Late for less than PERSISTENCE_S (a stall, as the controller works through its queue):
    # no new couple from stale states, whatever they say; the last fresh one, held.
    fresh = (out.engine_torque, out.brake_torque)
    stale = cruise_state(9.0)  # (within reset_speed_jump: no restart)
    for _ in range(10):
        t += 0.01
        held = ctl.update(t, stale, 8.0, 1.5 * limit)
        assert held.mode == MODE_HOLDING
        assert (held.engine_torque, held.brake_torque) == fresh
    assert ctl.holds == 10 and ctl.outpaced == 0
    t += 0.01
    out = ctl.update(t, state, 8.0, 0.5 * limit)
    assert out.mode == MODE_CONTROL
    # Late for PERSISTENCE_S of sim time: holding, then coasting, zero couples.
    start = t
    while out.mode != MODE_OUTPACED:
        t += 0.01
        out = ctl.update(t, state, 8.0, 1.5 * limit)
        assert out.mode in (MODE_HOLDING, MODE_OUTPACED)
    assert PERSISTENCE_S - 0.005 <= t - start - 0.01 <= PERSISTENCE_S + 0.015
    assert ctl.outpaced == 1
    assert (out.engine_torque, out.brake_torque, out.tau_command) == (0.0, 0.0, 0.0)
    # Fresh again, but a delay beyond HARD_FACTOR times the threshold came recently: still
    # coasting.
    for _ in range(50):
        t += 0.01
        out = ctl.update(t, state, 8.0, 0.1 * limit, (HARD_FACTOR + 0.5) * limit)
        assert out.mode == MODE_OUTPACED
    # Fresh for RECOVERY_S: control resumes, the reference from the measured speed, the
    # integral kept (it did not integrate meanwhile).
    start = t
    while out.mode == MODE_OUTPACED:
        t += 0.01
        out = ctl.update(t, state, 8.0, 0.4 * limit, 2.0 * limit)
        assert out.mode == MODE_CONTROL or (out.engine_torque, out.brake_torque) == (0.0, 0.0)
    assert RECOVERY_S - 0.015 <= t - start <= RECOVERY_S + 0.025
    assert out.reference == pytest.approx(8.0, abs=0.05) and ctl._integral == integral
    # Beyond HARD_FACTOR times the threshold coasting starts at once, and one fresh update
    # does not end it.
    assert ctl.update(t + 0.01, state, 8.0, 0.9 * limit).mode == MODE_CONTROL
    hard = (HARD_FACTOR + 0.1) * limit
    assert ctl.update(t + 0.02, state, 8.0, hard).mode == MODE_OUTPACED
    assert ctl.update(t + 0.03, state, 8.0, 0.9 * limit).mode == MODE_OUTPACED
    assert ctl.outpaced == 2
    # After a reset the sim holds nothing: late then, the controller holds zero.
    late = SpeedController(PARAMS, DEFAULTS)
    late.update(0.0, state, 8.0, 0.0)
    out = late.update(0.01, (0.0, 0.0, 0.0, 0.0), 8.0, 1.5 * limit)  # a sim reset, late
    assert out.reset and out.mode == MODE_HOLDING
    assert (out.engine_torque, out.brake_torque) == (0.0, 0.0)
    # max_loop_delay 0 disables the guard.
    off = SpeedController(PARAMS, ControllerOptions.from_mapping({'max_loop_delay': 0.0}))
    assert off.update(0.0, state, 8.0, 100.0).mode == MODE_CONTROL


def _random_delay(t_from: float, low: float, high: float, seed: int) -> Callable[[int], int]:
    """Delay in physics steps (1 ms): 2 until ``t_from`` [s], then uniform in [low, high] s."""
    rng = np.random.default_rng(seed)

    def delay(k: int) -> int:
        if k * 1e-3 < t_from:
            return 2
        return int(rng.integers(round(low * 1e3), round(high * 1e3) + 1))

    return delay


WORST_STEPS = {
    'rest to max_speed': ((0.0, 0.0, 0.0, 0.0), DEFAULTS.max_speed),
    'top speed to 0': (cruise_state(0.98 * top_speed(PARAMS)), 0.0),
    'top speed to full reverse': (cruise_state(0.98 * top_speed(PARAMS)),
                                  -DEFAULTS.max_reverse_speed),
}


@pytest.mark.parametrize('t_from', [0.0, 1.5, 3.0])
@pytest.mark.parametrize('step', sorted(WORST_STEPS))
def test_outpaced_loop_stays_within_max_frame_angle(step: str, t_from: float) -> None:
    # The sim outpaces the controller from t_from on: every command takes effect 0.2 to 1.5 s
    # of sim time after its state (in order, as on a reliable stream), and the sim's own
    # command timeout (0.5 s) zeroes the couples in the gaps. The controller measures the
    # delay, coasts, and the frame stays within max_frame_angle from hanging.
    initial, setpoint = WORST_STEPS[step]
    ctl = SpeedController(PARAMS, DEFAULTS)
    run = run_closed_loop(MODEL, ctl, lambda t: setpoint, 15.0, initial_state=initial,
                          delay_steps=_random_delay(t_from, 0.2, 1.5, 5), cmd_timeout=0.5,
                          report_delay=True, stop=overturned)
    assert ctl.outpaced >= 1
    assert run.peak_frame_angle <= DEFAULTS.max_frame_angle, math.degrees(run.peak_frame_angle)


def test_outpaced_loop_without_the_guard_overturns() -> None:
    # The same delays with the guard off (max_loop_delay 0): switching couples on stale
    # states loops the rider, so the test above can fail.
    initial, setpoint = WORST_STEPS['rest to max_speed']
    ctl = SpeedController(PARAMS, ControllerOptions.from_mapping({'max_loop_delay': 0.0}))
    run = run_closed_loop(MODEL, ctl, lambda t: setpoint, 15.0, initial_state=initial,
                          delay_steps=_random_delay(1.5, 0.2, 1.5, 5), cmd_timeout=0.5,
                          report_delay=True, stop=overturned)
    assert ctl.outpaced == 0
    assert overturned(tuple(run.state[-1]))


def _stall(t_at: float, hold: float) -> Callable[[int], int]:
    """Delay in physics steps: the sample at ``t_at`` [s] waits ``hold`` [s], others 2 ms."""
    def delay(k: int) -> int:
        return round(hold * 1e3) if abs(k * 1e-3 - t_at) < 0.5e-3 else 2

    return delay


@pytest.mark.parametrize('step', sorted(WORST_STEPS))
def test_a_stalled_loop_holds_then_releases_within_max_frame_angle(step: str) -> None:
    # The controller stalls (a loaded machine, the sim at factor 10): the sim holds its last
    # command for up to its 0.5 s command timeout, then zeroes it; the controller, seeing the
    # delay, coasts. At any moment of the manoeuvre the frame stays within max_frame_angle:
    # the held couple was safe to hold and to release. (The old code's supervisor let the
    # frame past the limit and then raised.)
    initial, setpoint = WORST_STEPS[step]
    worst = 0.0
    for t_at in (0.1, 0.2, 0.4, 0.7, 1.0, 1.5, 2.0, 2.5):  # the transient, then steady
        for hold in (0.3, 0.8):
            ctl = SpeedController(PARAMS, DEFAULTS)
            run = run_closed_loop(MODEL, ctl, lambda t: setpoint, 6.0, initial_state=initial,
                                  delay_steps=_stall(round(t_at, 3), hold), cmd_timeout=0.5,
                                  report_delay=True)
            worst = max(worst, run.peak_frame_angle)
    assert worst <= DEFAULTS.max_frame_angle, math.degrees(worst)


def test_slosh_is_damped_at_the_largest_tolerated_delay() -> None:
    # max_loop_delay (plus the 10 ms the measurement leaves out) keeps the frame loop damped;
    # at HARD_FACTOR times it, where the guard coasts at once, the loop rings.
    def late_swing(delay: float) -> float:
        c = cruise(PARAMS, 10.0)
        run = run_closed_loop(MODEL, SpeedController(PARAMS, DEFAULTS), lambda t: 10.0, 9.0,
                              initial_state=(c.theta1 + 0.1, 0.0, 0.0, 10.0 / PARAMS.wheel_radius),
                              delay_steps=round(delay * 1e3))
        return float(np.ptp(run.frame_angle[run.time > 6.0]))

    assert late_swing(DEFAULTS.max_loop_delay + 0.01) < math.radians(0.2)
    assert late_swing(HARD_FACTOR * DEFAULTS.max_loop_delay) > math.radians(2.0)


# ------------------------------------------------------------------ wheel re-mapping


def _cruise_at(ctl: SpeedController, speed: float, x: float, t0: float = 0.0,
               n: int = 200, radius: float = PARAMS.wheel_radius) -> float:
    """Cruise ``n`` updates at ``speed`` [m/s] from distance ``x`` [m]; return the time."""
    c = cruise(PARAMS, speed)
    t = t0
    for k in range(n):
        t = t0 + 0.01 * k
        ctl.update(t, (c.theta1, (x + speed * 0.01 * k) / radius, 0.0, speed / radius), speed)
    return t


def test_wheel_remap_at_speed_is_not_a_reset() -> None:
    # The sim changes wheel_radius 0.75 -> 0.8 m and re-maps theta2 := x / R', theta2' :=
    # v / R' (odometry continuous): the controller takes the new radius and carries on. The
    # old code took the wheel angle's jump for a sim reset.
    speed, x0 = 15.0, 100.0
    for event_first in (False, True):
        ctl = SpeedController(PARAMS, DEFAULTS)
        t = _cruise_at(ctl, speed, x0)
        x = x0 + speed * (t + 0.01)
        new = replace(PARAMS, wheel_radius=0.8)
        if event_first:  # the parameter event reaches the controller before the state
            ctl.configure(new, DEFAULTS)
        c = cruise(PARAMS, speed)
        out = ctl.update(t + 0.01, (c.theta1, x / 0.8, 0.0, speed / 0.8), speed)
        assert not out.reset and ctl.resets == 0
        assert out.remapped and ctl.remaps == 1
        assert out.speed == pytest.approx(speed, rel=1e-9)
        assert ctl.params.wheel_radius == pytest.approx(0.8, rel=1e-9)
        out = ctl.update(t + 0.02, (c.theta1, (x + 0.15) / 0.8, 0.0, speed / 0.8), speed)
        assert not (out.reset or out.remapped) and out.speed == pytest.approx(speed)


def test_sim_reset_is_still_a_reset() -> None:
    # A reset to theta2 = 0 at the same speed, and any jump of the wheel angle at rest (where
    # a re-mapping and a reset look the same), restart the controller.
    speed = 15.0
    ctl = SpeedController(PARAMS, DEFAULTS)
    t = _cruise_at(ctl, speed, 100.0)
    c = cruise(PARAMS, speed)
    out = ctl.update(t + 0.01, (c.theta1, 0.0, 0.0, speed / PARAMS.wheel_radius), speed)
    assert out.reset and not out.remapped and ctl.params == PARAMS
    rest = SpeedController(PARAMS, DEFAULTS)
    rest.update(0.0, (0.0, 100.0, 0.0, 0.0), 0.0)
    out = rest.update(0.01, (0.0, 100.0 * 0.75 / 0.8, 0.0, 0.0), 0.0)
    assert out.reset and not out.remapped
    # A speed jump with a continuous wheel angle is a jump of the state, not a re-mapping.
    ctl = SpeedController(PARAMS, DEFAULTS)
    t = _cruise_at(ctl, speed, 100.0)
    x = 100.0 + speed * (t + 0.01)
    out = ctl.update(t + 0.01, (c.theta1, x / PARAMS.wheel_radius, 0.0, 25.0 / 0.75), speed)
    assert out.reset and not out.remapped


# ------------------------------------------------------------------ loop delay measurement


def test_loop_delay_meter() -> None:
    meter = LoopDelayMeter()
    assert meter.delay(5.0, 0.0) == 0.0  # nothing seen yet
    # A sim at 64x real time publishing every 10 ms of sim time; the controller reads a state
    # from a backlog 0.1 s of sim time old, 2 ms of wall time after the newest stamp arrived.
    for k in range(2000):  # 20 s of sim time in 0.31 s of wall time
        meter.observe(0.01 * k, 0.01 * k / 64.0)
    newest, wall = 19.99, 19.99 / 64.0
    assert meter.rate == pytest.approx(64.0, rel=1e-6)
    assert meter.delay(newest - 0.1, wall + 0.002) == pytest.approx(0.1 + 64 * 0.002)
    meter.observe(0.5, wall)  # an older stamp changes nothing
    assert meter.newest == pytest.approx(newest)
    # Paused: no stamps for longer than the window, no extrapolation.
    assert meter.delay(newest, wall + 5.0) == pytest.approx(0.0, abs=1e-9)
    # At real time, a fresh state has (almost) no delay; a stall of 30 ms is 30 ms.
    real = LoopDelayMeter()
    for k in range(100):
        real.observe(0.01 * k, 0.01 * k)
    assert real.delay(0.99, 0.99) == pytest.approx(0.0, abs=1e-9)
    assert real.delay(0.99, 0.99 + 0.03) == pytest.approx(0.03)
    real.reset()
    assert real.newest is None and real.delay(0.0, 10.0) == 0.0


def test_loop_delay_meter_holds_the_worst_delay_for_a_second_of_wall_time() -> None:
    meter = LoopDelayMeter()
    assert meter.worst(0.0, 0.99) == 0.0
    assert meter.worst(0.3, 0.99) == 0.3  # a stale state
    assert meter.worst(0.1, 1.2) == 0.3
    # Fresh again: the stale one still counts until a second of wall time has passed.
    for k in range(100, 300):
        worst = meter.worst(0.01, 0.01 * k)
        assert worst == (0.3 if 0.01 * k - 0.99 <= 1.0 else 0.1 if 0.01 * k - 1.2 <= 1.0
                         else 0.01), k


def test_command_lag_from_the_applied_couple() -> None:
    lag = CommandLag()
    assert lag.lag(1.0, 50.0) is None  # nothing sent yet
    for k in range(300):  # a sawtooth, 10 N m a step: no two commands of 0.5 s alike
        lag.sent(0.01 * k, 10.0 * (k % 50))
    # The sim applied the command computed at 2.79 s: the one computed at 2.80 s had been
    # waiting for 0.19 s by 2.99 s.
    assert lag.lag(2.99, 10.0 * (279 % 50)) == pytest.approx(0.19)
    # Within the tolerance (2 N m + 2 %) of the couple applied; the newest command sent
    # before the state: nothing waiting.
    assert lag.lag(2.99, 10.0 * (298 % 50) + 4.0) == pytest.approx(0.0)
    assert lag.lag(2.99, 0.0, informative=False) is None
    # A couple no command had: once is no lag (engine and brake are two streams); MISS_LIMIT
    # times in a row, the sim applies what the controller did not send lately.
    for _ in range(MISS_LIMIT - 1):
        assert lag.lag(2.99, 800.0) is None
    assert lag.lag(2.99, 800.0) == math.inf
    assert lag.lag(2.99, 10.0 * (279 % 50)) == pytest.approx(0.19)  # a match: misses reset
    assert lag.lag(2.99, 800.0) is None
    # A stall: the controller sent nothing after the command the sim holds, so no lag.
    stalled = CommandLag()
    stalled.sent(0.0, 100.0)
    assert stalled.lag(0.8, 100.0) == 0.0
    stalled.sent(0.8, 120.0)  # after the stall, from a state of 0.8 s
    assert stalled.lag(0.81, 100.0) == pytest.approx(0.01)
    # Only the last LAG_HISTORY_S of commands are kept.
    old = CommandLag()
    old.sent(0.0, 777.0)
    old.sent(1.0, 5.0)
    assert old.lag(1.5, 777.0) == pytest.approx(0.5)
    old.sent(2.5, 5.0)
    assert old.lag(2.6, 777.0) is None
    fresh = CommandLag()
    fresh.sent(0.0, 10.0)
    fresh.sent(-1.0, 10.0)  # time went back: the history restarts
    assert fresh.lag(-0.5, 10.0) == 0.0
    assert fresh.lag(-0.5, 20.0) is None


# ------------------------------------------------------------------ the tyre: traction control

#: Ice: the default vehicle on a road of mu_s 0.15, mu_k 0.12. (On mu_s 0.3 the controller's
#: own hard stop does not skid: test_hard_stop_at_mu_0_3_stays_rolling.)
ICE = replace(PARAMS, friction_coefficient=0.15, kinetic_friction_coefficient=0.12)
ICE_MODEL = MonowheelModel(ICE)
NO_TRACTION = ControllerOptions.from_mapping({'traction_control': False})
R = PARAMS.wheel_radius


def _tyre_state(theta1: float, speed: float, slip_speed: float = 0.0, clearance: float = 0.0,
                clearance_rate: float = 0.0, theta1_dot: float = 0.0) -> tuple[float, ...]:
    """Return the model's 8 values with the wheel centre at ``speed`` [m/s] along the road."""
    return (theta1, 3.0, theta1_dot, (speed - slip_speed) / R, 0.0, slip_speed, clearance,
            clearance_rate)


def test_read_tyre_tells_rolling_skid_spin_and_flight() -> None:
    thr = DEFAULTS.slip_speed_threshold
    four = read_tyre((0.1, 2.0, 0.0, 8.0), R, thr)
    assert (four.state, four.measured, four.speed, four.slip_speed) == (ROLLING, False, 6.0, 0.0)
    for state, kind, contact in (
            (_tyre_state(0.1, 6.0), ROLLING, 'rolling'),
            (_tyre_state(0.1, 6.0, 0.5 * thr), ROLLING, 'rolling'),  # within the threshold
            (_tyre_state(0.1, 6.0, 0.8), SKID, 'sliding'),  # braking: the wheel too slow
            (_tyre_state(0.1, 6.0, -0.8), SPIN, 'sliding'),  # driving: the wheel too fast
            (_tyre_state(0.1, -2.0, -0.5), SKID, 'sliding'),  # braking in reverse
            (_tyre_state(0.1, -2.0, 0.5), SPIN, 'sliding'),  # spinning in reverse
            (_tyre_state(0.1, 6.0, 0.0, 0.02, 0.3), FLIGHT, 'flight'),
            (_tyre_state(0.1, 6.0, 0.8, 0.02), FLIGHT, 'flight'),  # flight wins
            (_tyre_state(0.1, 6.0, 0.0, 0.5 * FLIGHT_CLEARANCE), ROLLING, 'rolling'),
            (_tyre_state(0.1, 6.0, 0.0, -0.01), ROLLING, 'rolling')):  # below the road: 0
        tyre = read_tyre(state, R, thr)
        assert (tyre.state, tyre.contact, tyre.measured) == (kind, contact, True), state
        assert tyre.speed == pytest.approx(R * state[3] + state[5])
        assert tyre.clearance == max(state[6], 0.0)


def test_a_rolling_tyre_of_8_values_controls_as_4_bit_for_bit() -> None:
    # The model's state of a rolling tyre (slip, slip speed, clearance and its rate 0) gives
    # every output exactly as the 4 joint values do (the node without odom, the old loop).
    a, b = SpeedController(PARAMS, DEFAULTS), SpeedController(PARAMS, DEFAULTS)
    run = run_closed_loop(MODEL, SpeedController(PARAMS, DEFAULTS), lambda t: 0.0, 1.0,
                          initial_state=cruise_state(9.0))
    assert np.all(run.state[:, 4:] == 0.0)
    for t, x in zip(run.time, run.state, strict=True):
        assert a.update(t, tuple(x[:4]), 0.0) == b.update(t, tuple(x), 0.0)


def test_the_speed_loop_measures_the_speed_along_the_road() -> None:
    # A braking skid: the wheel turns at 5 m/s, the vehicle goes at 8 m/s. The speed loop and
    # the output use 8 m/s (odom's), the wheel's is reported beside it.
    ctl = SpeedController(PARAMS, DEFAULTS)
    out = ctl.update(0.0, _tyre_state(0.3, 8.0, 3.0), 8.0)
    assert out.speed == pytest.approx(8.0) and out.wheel_speed == pytest.approx(5.0)
    assert out.slip_speed == 3.0 and out.reference == pytest.approx(8.0)


@pytest.mark.parametrize('traction', [True, False])
def test_a_braking_skid_releases_the_brake(traction: bool) -> None:
    # Frame tilted back 20 deg braking hard from 8 m/s to a stop, the tyre skidding (the wheel
    # at 6 m/s): with traction control no braking couple at all (brake and engine braking
    # released), mode skid, counted; without it the loop brakes on.
    options = DEFAULTS if traction else NO_TRACTION
    ctl = SpeedController(PARAMS, options)
    rolling = ctl.update(0.0, _tyre_state(0.35, 8.0), 0.0)
    assert rolling.mode == MODE_CONTROL and rolling.tau_command < -100.0  # braking
    out = ctl.update(0.01, _tyre_state(0.35, 7.96, 2.0), 0.0)
    assert out.tyre == SKID and ctl.traction.skids == 1  # seen either way
    if traction:
        assert out.mode == MODE_SKID and out.traction_limited
        assert out.tau_command >= 0.0 and out.brake_torque == 0.0 and out.engine_torque >= 0.0
        assert ctl.traction.interventions == 1
        # Rolling again: braking is limited to skid_couple_ratio of the couple it skidded at
        # (relaxed a little over the 10 ms since).
        again = ctl.update(0.02, _tyre_state(0.35, 7.92), 0.0)
        low = ctl.traction.limits[0]
        assert again.mode == MODE_CONTROL and again.tau_command >= low
        assert low == pytest.approx(DEFAULTS.skid_couple_ratio * rolling.tau_command
                                    * math.exp(0.01 / CAP_RELAX_S))
    else:
        assert out.mode == MODE_CONTROL and not out.traction_limited
        assert out.tau_command < -100.0


def test_a_wheel_spin_cuts_the_drive_and_flight_gets_zero_couples() -> None:
    ctl = SpeedController(PARAMS, DEFAULTS)
    pull = ctl.update(0.0, _tyre_state(-0.3, 2.0), 8.0)
    assert pull.tau_command > 50.0  # driving
    spin = ctl.update(0.01, _tyre_state(-0.3, 2.0, -1.5), 8.0)
    assert spin.mode == MODE_SPIN and spin.tyre == SPIN and ctl.traction.spins == 1
    assert spin.tau_command <= 0.0 and spin.brake_torque >= 0.0
    assert ctl.traction.limits[1] == pytest.approx(DEFAULTS.skid_couple_ratio
                                                   * pull.tau_command)
    integral = ctl._integral
    fly = ctl.update(0.02, _tyre_state(-0.3, 2.0, 0.0, 0.05, 0.4), 8.0)
    assert fly.mode == MODE_FLIGHT and ctl.traction.flights == 1
    assert (fly.engine_torque, fly.brake_torque, fly.tau_command) == (0.0, 0.0, 0.0)
    assert ctl._integral == integral  # the speed loop does not wind up meanwhile
    # Late (a stale sample) and not rolling: zero couples too, never the held ones.
    late = ctl.update(0.03, _tyre_state(-0.3, 2.0, 0.0, 0.05, 0.4), 8.0,
                      2.0 * DEFAULTS.max_loop_delay)
    assert late.mode == MODE_FLIGHT and (late.engine_torque, late.brake_torque) == (0.0, 0.0)


def test_learned_limits_relax_back() -> None:
    tc = TractionControl()
    span = (-1300.0, 1300.0)
    tc.observe(0.0, read_tyre(_tyre_state(0.3, 8.0), R, 0.01), -400.0, 0.9, span)
    tc.observe(0.01, read_tyre(_tyre_state(0.3, 8.0, 1.0), R, 0.01), -400.0, 0.9, span)
    assert tc.limits == (-360.0, math.inf) and tc.skids == 1
    rolling = read_tyre(_tyre_state(0.3, 8.0), R, 0.01)
    tc.observe(0.01 + CAP_RELAX_S, rolling, -300.0, 0.9, span)
    assert tc.limits[0] == pytest.approx(-360.0 * math.e)
    assert tc.limit(rolling, -2000.0) == pytest.approx(-360.0 * math.e)
    tc.observe(0.01 + 2.0 * CAP_RELAX_S, rolling, -300.0, 0.9, span)  # beyond the range
    assert tc.limits == (-math.inf, math.inf) and tc.limit(rolling, -2000.0) == -2000.0
    # A sliding episode is counted once, however long; flight and a new slide count again.
    for k in range(5):
        tc.observe(10.0 + 0.01 * k, read_tyre(_tyre_state(0.3, 8.0, 1.0), R, 0.01), 0.0, 0.9,
                   span)
    tc.observe(10.1, read_tyre(_tyre_state(0.3, 8.0, 0.0, 0.1), R, 0.01), 0.0, 0.9, span)
    tc.observe(10.2, read_tyre(_tyre_state(0.3, 8.0, -1.0), R, 0.01), 0.0, 0.9, span)
    assert (tc.skids, tc.spins, tc.flights) == (2, 1, 1)


def _stop(params: MonowheelParams, options: ControllerOptions, *, measured: bool = True,
          duration: float = 10.0) -> tuple[Any, SpeedController]:
    """Run a hard stop (set-point 0) from 98 % of top speed; return the run, the controller."""
    v0 = 0.98 * top_speed(params)
    ctl = SpeedController(params, options)
    run = run_closed_loop(MonowheelModel(params), ctl, lambda t: 0.0, duration,
                          initial_state=(cruise(params, v0).theta1, 0.0, 0.0,
                                         v0 / params.wheel_radius), tyre_measured=measured)
    return run, ctl


def _road_speed(run: Any, params: MonowheelParams) -> npt.NDArray[np.float64]:
    """Return the wheel centre's speed along the road [m/s] at the samples (model's state)."""
    return np.asarray(params.wheel_radius * run.state[:, 3] + run.state[:, 5])


def _stopping_distance(run: Any, params: MonowheelParams) -> float:
    """Return how far forward of its start [m] the wheel centre got (sampled)."""
    x = params.wheel_radius * run.state[:, 1] + run.state[:, 4]
    return float(np.max(x) - x[0])


def test_hard_stop_on_ice_skids_without_traction_control_and_rolls_with_it() -> None:
    # Measured (2026-12-22; 98 % of top speed, 9.9 m/s, to 0 on mu_s 0.15 / mu_k 0.12;
    # stopping distance: the wheel centre's furthest point along the road):
    #   assuming rolling (the 4 joint values): slides 6.5 s, slip speed up to 3.95 m/s; it
    #     takes its slowed wheel's R theta2' for the speed and brakes too little: 42.2 m,
    #     stopped at 9.4 s;
    #   the model's 8 values, traction_control off: slides 11.7 of 15 s, slip speed up to
    #     12.3 m/s: engine braking drives the sliding wheel backwards (to -10 m/s at its rim)
    #     and, once the vehicle has stopped at 39.7 m (8.0 s), drives it 6.0 m backwards (at
    #     up to 2.7 m/s);
    #   traction control: 24 skids caught at 0.01 m/s of slip speed, 0.34 s sliding in all,
    #     slip speed up to 0.02 m/s: 35.4 m, stopped (below 0.05 m/s from then on) at 7.6 s.
    old, _ = _stop(ICE, DEFAULTS, measured=False)
    off, off_ctl = _stop(ICE, NO_TRACTION)
    on, on_ctl = _stop(ICE, DEFAULTS)
    for run in (old, off, on):
        assert run.departed < 1.0  # the skid begins within the first second either way
        assert run.peak_frame_angle <= LIMIT
    for run in (old, on):
        assert np.all(np.abs(_road_speed(run, ICE)[run.time > 9.5]) < 0.05)  # stopped
    assert off.sliding_time > 8.0 and off.peak_slip_speed > 10.0
    assert np.min(_road_speed(off, ICE)) < -1.5  # slides backwards after it stopped
    assert old.sliding_time > 5.0 and old.peak_slip_speed > 2.0
    assert on.sliding_time < 0.05 * off.sliding_time
    assert on.peak_slip_speed < 0.05
    assert on_ctl.traction.skids >= 5 and on_ctl.traction.interventions > 100
    assert off_ctl.traction.skids >= 1 and off_ctl.traction.interventions == 0
    assert sum(o.mode == MODE_SKID for o in on.outputs) == on_ctl.traction.skids
    assert all(o.mode == MODE_CONTROL for o in off.outputs)
    # The stopping distances: traction control's the shortest, the rolling-assuming loop's
    # the longest.
    stops = {name: _stopping_distance(run, ICE) for name, run in
             (('old', old), ('off', off), ('on', on))}
    assert stops['on'] < 0.95 * stops['off'] < 0.95 * stops['old'], stops


def test_hard_stop_at_mu_0_3_stays_rolling() -> None:
    # On mu_s 0.3 / mu_k 0.25 the default controller's hard stop never reaches the friction
    # limit: the frame's tilt (max_tilt_command 30 deg) caps braking at about 1.8 m/s^2
    # (mu_s g is 2.9); the tyre rolls throughout, 28.6 m, and traction control never acts.
    params = replace(PARAMS, friction_coefficient=0.3, kinetic_friction_coefficient=0.25)
    run, ctl = _stop(params, DEFAULTS, duration=7.0)
    assert math.isnan(run.departed) and run.sliding_time == 0.0
    assert ctl.traction.interventions == 0 and ctl.traction.skids == 0
    assert run.distance == pytest.approx(28.6, abs=0.1)


def test_pull_away_on_ice_cuts_the_wheel_spin() -> None:
    # Rest to 8 m/s on mu_s 0.15: without traction control the wheel spins up to 5.6 m/s
    # faster than the vehicle goes and slides 6.6 of the first 10 s; with it, 16 wheel-spins
    # caught, 0.22 s sliding, and 95 % of the set-point 0.8 s sooner (5.95 s, 2026-12-22).
    runs = {}
    for traction, options in ((True, DEFAULTS), (False, NO_TRACTION)):
        ctl = SpeedController(ICE, options)
        run = run_closed_loop(ICE_MODEL, ctl, lambda t: 8.0, 10.0)
        reached = run.time[np.argmax(_road_speed(run, ICE) > 0.95 * 8.0)]
        runs[traction] = (run, ctl, reached)
    (on, on_ctl, on_t), (off, off_ctl, off_t) = runs[True], runs[False]
    assert off.peak_slip_speed > 2.0 and off.sliding_time > 3.0
    assert on.peak_slip_speed < 0.1 and on.sliding_time < 0.1 * off.sliding_time
    assert on_ctl.traction.spins >= 5 and off_ctl.traction.interventions == 0
    assert 0.0 < on_t < off_t - 0.3
    assert on.peak_frame_angle <= LIMIT


def test_flight_gets_zero_couples_and_the_loop_resumes_on_landing() -> None:
    # Dropped from 0.1 m at 6 m/s, rolling speed on the wheel, set-point 6: zero couples
    # throughout the flight (about 0.14 s), one flight counted; it lands and rolls on.
    ctl = SpeedController(PARAMS, DEFAULTS)
    start = (cruise(PARAMS, 6.0).theta1, 0.0, 0.0, 6.0 / R, 0.0, 0.0, 0.1, 0.0)
    run = run_closed_loop(MODEL, ctl, lambda t: 6.0, 1.5, initial_state=start)
    flying = [o for o, x in zip(run.outputs, run.state, strict=True)
              if x[6] > FLIGHT_CLEARANCE]
    assert flying and all(o.mode == MODE_FLIGHT and o.engine_torque == 0.0
                          and o.brake_torque == 0.0 for o in flying)
    assert 0.1 < run.flight_time < 0.2 and ctl.traction.flights == 1
    landed = run.state[run.time > 0.5]
    assert np.all(landed[:, 6] == 0.0) and np.all(np.abs(landed[:, 5]) < 0.01)
    assert run.outputs[-1].mode == MODE_CONTROL
    assert abs(run.speed[-1] - 6.0) < 0.2 and run.peak_frame_angle <= LIMIT
