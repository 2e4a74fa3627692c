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

import math

import numpy as np
import pytest

from monowheel_sim.control import (
    CoupleBounds,
    SetpointTimeout,
    SpeedController,
    VehicleConstants,
    allocate,
    frame_bounds,
    frame_gains,
)
from monowheel_sim.control.closed_loop import run_closed_loop
from monowheel_sim.controller_options import (
    CONTROLLER_OPTIONS,
    check_controller_options,
    render_controller_file,
)
from monowheel_sim.model import (
    MonowheelModel,
    MonowheelParams,
    ParameterError,
    cruise,
    top_speed,
)

PARAMS = MonowheelParams()
MODEL = MonowheelModel(PARAMS)
VEH = VehicleConstants.from_params(PARAMS)
DEFAULTS = check_controller_options({})
LIMIT = DEFAULTS.max_frame_angle


def overturned(state: tuple[float, float, float, float]) -> bool:
    return abs(VEH.psi(state[0])) > 0.5 * math.pi


def cruise_state(speed: float) -> tuple[float, float, float, float]:
    c = cruise(PARAMS, speed)
    return (c.theta1, 0.0, 0.0, speed / PARAMS.wheel_radius)


# ------------------------------------------------------------------ the reduced frame model


@pytest.mark.parametrize('theta1', [-0.6, -0.2, 0.0, 0.3, 0.7])
@pytest.mark.parametrize('tau', [-300.0, 0.0, 150.0])
def test_reduced_pendulum_matches_the_model(theta1: float, tau: float) -> None:
    # Frame acceleration of the full model vs I_eff * a1 = -P sin(psi) + frame_couple(tau).
    # (Rolling resistance is evaluated with the static normal force in the reduced model: the
    # difference is s * M1 rho1 * ..., below 1 % of the couples here.)
    state = (theta1, 0.0, 0.4, 12.0)
    ce = tau / PARAMS.engine_ratio
    a1, _ = MODEL.accelerations(state, ce, 0.0)
    pend = VEH.pendulum(state)
    predicted = (-pend.pendulum_moment * math.sin(pend.psi) + pend.frame_couple(tau)) / \
        pend.inertia
    assert a1 == pytest.approx(predicted, rel=0.02, abs=0.05)


def test_feed_forward_agrees_with_cruise() -> None:
    for v in (2.0, 10.0, 20.0):
        c = cruise(PARAMS, v)
        assert VEH.cruise_couple(v) == pytest.approx(PARAMS.engine_ratio * c.engine_torque)
        assert VEH.quasi_static_tilt(v) == pytest.approx(c.theta1, abs=1e-12)
        a = VEH.acceleration_at_tilt(VEH.quasi_static_tilt(v, 1.2), VEH.external_couple(v))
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
    ne = PARAMS.engine_ratio
    state = (0.0, 0.0, 0.0, 2.0)  # slow: the engine's torque limit applies, not its power
    ce, cb, tau = allocate(PARAMS, 350.0, state)
    assert (ce, cb, tau) == pytest.approx((350.0 / ne, 0.0, 350.0))
    ce, cb, tau = allocate(PARAMS, -900.0, state)
    assert ce == pytest.approx(-PARAMS.max_engine_torque)
    assert cb == pytest.approx(900.0 - ne * PARAMS.max_engine_torque)
    assert tau == pytest.approx(-900.0)
    fast = (0.0, 0.0, 0.0, 30.0)  # 2800 rad/s at the engine: the power limit
    ce, cb, tau = allocate(PARAMS, -2000.0, fast)
    assert ce == pytest.approx(-PARAMS.max_engine_power / (ne * 30.0))
    assert cb == PARAMS.max_brake_torque
    assert tau == pytest.approx(ne * ce - PARAMS.max_brake_torque)


def test_setpoint_timeout() -> None:
    w = SetpointTimeout(0.5)
    assert w.setpoint(0.0) == 0.0
    w.receive(7.0, 1.0)
    assert w.setpoint(1.4) == 7.0
    assert w.setpoint(1.6) == 0.0
    assert (w.timed_out, w.timeouts) == (True, 1)
    assert w.setpoint(2.0) == 0.0 and w.timeouts == 1
    w.receive(3.0, 2.1)
    assert (w.setpoint(2.2), w.timed_out) == (3.0, False)
    off = SetpointTimeout(0.0)
    off.receive(4.0, 0.0)
    assert off.setpoint(1e6) == 4.0


# ------------------------------------------------------------------ options


def test_options_rules() -> None:
    assert DEFAULTS.max_frame_angle == pytest.approx(math.radians(45))
    with pytest.raises(ParameterError, match=r'^speed_kp: must be in'):
        check_controller_options({'speed_kp': -1.0})
    with pytest.raises(ParameterError, match=r'^spead_kp: unknown controller parameter'):
        check_controller_options({'spead_kp': 1.0})
    with pytest.raises(ParameterError, match=r'^supervisor_margin: must be < max_frame_angle'):
        check_controller_options({'max_frame_angle': 0.1, 'supervisor_margin': 0.2})
    with pytest.raises(ParameterError, match=r'^max_tilt_command: must be <='):
        check_controller_options({'max_tilt_command': 0.8})
    with pytest.raises(ParameterError, match=r'^use_stamped_cmd_vel: must be true or false'):
        check_controller_options({'use_stamped_cmd_vel': 1})


def test_controller_file_round_trips() -> None:
    import yaml
    doc = yaml.safe_load(render_controller_file(PARAMS))
    values = doc['controller_node']['ros__parameters']
    ours = {o.name: values[o.name] for o in CONTROLLER_OPTIONS}
    assert check_controller_options(ours) == DEFAULTS
    assert MonowheelParams.from_mapping(
        {k: v for k, v in values.items() if k not in ours}) == PARAMS


# ------------------------------------------------------------------ closed loop


def test_steps_are_reached_without_steady_error() -> None:
    ctl = SpeedController(PARAMS, DEFAULTS)

    def sp(t: float) -> float:
        return 6.0 if t < 12.0 else 12.0

    run = run_closed_loop(MODEL, ctl, sp, 24.0)
    for t_end, v in ((12.0, 6.0), (24.0, 12.0)):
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
    options = check_controller_options({'supervisor_enabled': False})
    ctl = SpeedController(PARAMS, options)
    run = run_closed_loop(MODEL, ctl, lambda t: 0.0, 20.0,
                          initial_state=cruise_state(0.98 * top_speed(PARAMS)),
                          stop=overturned)
    assert overturned(tuple(run.state[-1]))


def test_slosh_is_damped() -> None:
    # After reaching a set-point the frame settles: the swing 3 s after the end of the ramp
    # is small with the frame loop, and larger without its damping.
    def swing(ratio: float) -> float:
        options = check_controller_options({'slosh_damping_ratio': ratio})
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
