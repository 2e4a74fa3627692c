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
"""The tyre's contact (issue 11): sliding, flight, landing and road grade, verified.

* sympy re-derives the equations of every contact mode from the energies, with the wheel
  centre's position x along the road and its height y as free coordinates (positions of the
  wheel centre and of the frame's CoG, the rotors' speeds; gravity in road axes; the virtual
  work of the friction force Fx (dx - R dtheta2), of the normal force on y, of the drivetrain
  between frame and wheel, the brake, the bearing, the drag at the wheel centre with its moment
  on the frame, and of rolling resistance in contact). Nothing reuses the model's coefficients.
* The energy balance holds in each mode (pointwise and along runs); sliding dissipates exactly
  mu_k * Fy * |slip_speed|; flight without losses conserves energy; the landing impact obeys
  its law (docs/model.md) and never adds energy.
* The integrator's error falls as dt^4 through stick-to-slip switches, lift-off and landing.
* Closed forms on a grade; the hanging frame at rest on a grade; bit-identical rolling runs;
  the gerbil (rolling, sliding, flight) through the batch integrator bit for bit.
"""

from __future__ import annotations

from collections.abc import Sequence
import dataclasses
import math
from typing import Any

from model_helpers import energy_balance, random_params
import numpy as np
import pytest
import sympy as sp

from monowheel_sim.model import MonowheelModel, MonowheelParams, dynamics, integrator, simulate
from monowheel_sim.model.batch import BatchModel, CompiledVehicle, simulate_batch
from monowheel_sim.model.dynamics import FLIGHT, ROLLING
from monowheel_sim.model.powertrain import FREE

P = MonowheelParams()

# ---------------------------------------------------------------------- symbolic derivation

t = sp.symbols('t')
NAMES = ('R', 'M1', 'M2', 'J1', 'J2', 'J3', 'Je', 'rho1', 'alpha', 'Ri', 'r', 'ie3', 's', 'kS',
         'c', 'g', 'h', 'gam', 'muk', 'Ce', 'Cb', 'fe', 'sr', 'sb', 'sv', 'sc')
SYM = dict(zip(NAMES, sp.symbols(NAMES, real=True), strict=True))
Q1, Q2, QX, QY = (sp.Function(n)(t) for n in ('q1', 'q2', 'qx', 'qy'))
th1s, w1s, w2s, xds, yds = sp.symbols('th1 w1 w2 xd yd', real=True)
a1s, a2s, axs, ays = sp.symbols('a1 a2 ax ay', real=True)
#: Contact forces (ground on tyre, forward and up), the rolling couple on the wheel (opposing
#: forward rolling) and the brake's couple on the frame (the wheel gets the opposite).
FX, FY, RR, BR = sp.symbols('Fx Fy Crr B', real=True)
ARGS = [*SYM.values(), th1s, w1s, w2s, xds, yds]
VELOCITIES = {Q1.diff(t): w1s, Q2.diff(t): w2s, QX.diff(t): xds, QY.diff(t): yds}


def _lagrangian() -> tuple[list[Any], Any]:
    """Return Lagrange's four residuals in (theta1, theta2, x, y) and the mass matrix.

    Wheel centre O = (x, y), the frame's CoG G1 = O + rho1 (cos(phi), -sin(phi)) with
    phi = alpha + theta1; the pinion turns at theta1' + n3 (theta2' - theta1') and the engine
    at theta1' + ne (theta2' - theta1'). Gravity (-g sin(gam), -g cos(gam)) in road axes.
    """
    S = SYM
    n3 = S['Ri'] / S['r']
    ne = S['ie3'] * S['Ri'] / S['r']
    phi = S['alpha'] + Q1
    xg = QX + S['rho1'] * sp.cos(phi)
    yg = QY - S['rho1'] * sp.sin(phi)
    d1, d2 = Q1.diff(t), Q2.diff(t)
    T = (S['M2'] * (QX.diff(t) ** 2 + QY.diff(t) ** 2) + S['J2'] * d2**2
         + S['M1'] * (xg.diff(t) ** 2 + yg.diff(t) ** 2) + S['J1'] * d1**2
         + S['J3'] * (d1 + n3 * (d2 - d1)) ** 2 + S['Je'] * (d1 + ne * (d2 - d1)) ** 2) / 2
    gx, gy = S['g'] * sp.sin(S['gam']), S['g'] * sp.cos(S['gam'])
    V = S['M2'] * (gx * QX + gy * QY) + S['M1'] * (gx * xg + gy * yg)
    te = S['Ce'] * ne * S['fe']  # the drivetrain's couple: +te on the wheel, -te on the frame
    damp = S['c'] * (d2 - d1)
    v = QX.diff(t)
    drag = S['kS'] * v * S['sv'] * v  # kS v|v| at the wheel centre's speed along the road
    # Virtual work: drag -D on x and its moment -D (h - R) on the frame; friction
    # Fx (dx - R dtheta2); normal force Fy dy; rolling couple -Crr dtheta2; brake and bearing
    # between frame and wheel.
    forces = [-te + BR + damp - drag * (S['h'] - S['R']),
              te - BR - damp - RR - S['R'] * FX,
              FX - drag,
              FY]
    accelerations = {Q1.diff(t, 2): a1s, Q2.diff(t, 2): a2s, QX.diff(t, 2): axs,
                     QY.diff(t, 2): ays}
    residuals = []
    for q, force in zip((Q1, Q2, QX, QY), forces, strict=True):
        qd = q.diff(t)
        r = sp.diff(T.diff(qd), t) - T.diff(q) + V.diff(q) - force
        residuals.append(sp.expand(r.subs(accelerations).subs(VELOCITIES).subs(Q1, th1s)))
    kinetic = T.subs(VELOCITIES).subs(Q1, th1s)
    mass = sp.hessian(kinetic, (w1s, w2s, xds, yds))
    return residuals, mass


class _LinearSolution:
    """The residuals, linear in the unknowns, as A u = b: lambdified, solved numerically."""

    def __init__(self, residuals: list[Any], unknowns: list[Any]) -> None:
        A, b = sp.linear_eq_to_matrix(residuals, unknowns)
        assert not (A.free_symbols | b.free_symbols) & set(unknowns)
        self.names = [str(u) for u in unknowns]
        self._A = sp.lambdify(ARGS, A.tolist(), 'math')
        self._b = sp.lambdify(ARGS, b.tolist(), 'math')

    def __call__(self, args: list[float]) -> dict[str, float]:
        A = np.array(self._A(*args), dtype=float)
        b = np.array(self._b(*args), dtype=float).ravel()
        return dict(zip(self.names, np.linalg.solve(A, b), strict=True))


def _case(residuals: list[Any], contact: str, wheel_stuck: bool = False,
          brake_stuck: bool = False) -> _LinearSolution:
    """Return the equations of one contact mode, the wheel and the brake slipping or stuck."""
    S = SYM
    rr = RR if wheel_stuck else S['sr'] * S['s'] * FY  # in contact; Fy = 0 in flight
    res = [r.subs(RR, rr) for r in residuals]
    if not brake_stuck:
        res = [r.subs(BR, S['sb'] * S['Cb']) for r in res]
    if contact == 'rolling':
        res = [r.subs({axs: S['R'] * a2s, xds: S['R'] * w2s, ays: 0, yds: 0}) for r in res]
        unknowns = [a1s, a2s, FX, FY]
    elif contact == 'sliding':
        res = [r.subs({ays: 0, yds: 0, FX: -S['muk'] * S['sc'] * FY}) for r in res]
        unknowns = [a1s, a2s, axs, FY]
    else:
        res = [r.subs({FX: 0, FY: 0}) for r in res]
        unknowns = [a1s, a2s, axs, ays]
    if wheel_stuck:
        res = [r.subs(a2s, 0) for r in res]
        unknowns = [u for u in unknowns if u != a2s] + [RR]
    if brake_stuck:
        res = [r.subs(a1s, 0 if wheel_stuck else a2s) for r in res]
        unknowns = [u for u in unknowns if u != a1s] + [BR]
    return _LinearSolution(res, unknowns)


@pytest.fixture(scope='module')
def derivation() -> dict[str, Any]:
    residuals, mass = _lagrangian()
    return {
        'rolling': _case(residuals, 'rolling'),
        'sliding': _case(residuals, 'sliding'),
        'flight': _case(residuals, 'flight'),
        'sliding, wheel stuck': _case(residuals, 'sliding', wheel_stuck=True),
        'sliding, brake locked': _case(residuals, 'sliding', brake_stuck=True),
        'sliding, both stuck': _case(residuals, 'sliding', True, True),
        'mass': sp.lambdify(ARGS, mass.tolist(), 'math'),
    }





def _args(p: MonowheelParams, x: Sequence[float], ce: float, cb: float, fe: float, sr: float,
          sb: float, sc: float) -> list[float]:
    """Return the lambdified functions' arguments: parameters, couples, signs, velocities."""
    R = p.wheel_radius
    xd = R * x[3] + x[5]
    return [R, p.body_mass, p.wheel_mass, p.body_inertia, p.wheel_inertia, p.pinion_inertia,
            p.engine_inertia, p.body_cog_distance, p.body_cog_angle, p.rim_drive_radius,
            p.pinion_radius, p.gear_ratio, p.rolling_resistance_length,
            p.air_drag_coefficient, p.bearing_damping, p.gravity, p.effective_drag_height,
            p.road_grade, p.kinetic_friction_coefficient, ce, cb, fe, sr, sb,
            1.0 if xd > 0.0 else -1.0, sc, x[0], x[2], x[3], xd, x[7]]


def _factor(p: MonowheelParams, ce: float, side: float) -> float:
    """Return the efficiency factor: eta in drive (Ce turns the engine its way), else 1/eta."""
    eta = p.drivetrain_efficiency
    return eta if ce * side > 0 else 1.0 / eta


def _rel(a: float, b: float) -> float:
    return abs(a - b) / max(1.0, abs(b))


def _random_state(rng: np.random.Generator, contact: str) -> tuple[float, ...]:
    """Return a state, both elements slipping; sliding: slip speed != 0; flight: in the air."""
    th1 = rng.uniform(-math.pi, math.pi)
    w1, w2 = rng.uniform(-6, 6, size=2)
    u = rng.uniform(-3, 3) if contact != 'rolling' else 0.0
    z, zd = (rng.uniform(0.01, 0.5), rng.uniform(-3, 3)) if contact == 'flight' else (0.0, 0.0)
    return (th1, 0.0, w1, w2, 0.0, u, z, zd)


@pytest.mark.parametrize('contact', ['sliding', 'flight'])
def test_loose_tyre_accelerations_match_symbolic_derivation(contact, derivation):
    """dynamics.solve and MonowheelModel.evaluate in sliding and flight, against sympy."""
    fn = derivation[contact]
    rng = np.random.default_rng(20261222)
    worst = 0.0
    evaluated = 0
    for _ in range(200):
        p = random_params(rng, contact=True)
        model = MonowheelModel(p)
        x = _random_state(rng, contact)
        ce = rng.uniform(-20, 20)
        cb = rng.uniform(0, 300) if rng.random() < 0.7 else 0.0
        sr = 1 if x[3] > 0 else -1
        sb = 1 if x[3] > x[2] else -1
        sc = FLIGHT if contact == 'flight' else (1 if x[5] > 0 else -1)
        want = fn(_args(p, x, ce, cb, _factor(p, ce, sb), sr, sb, 0 if sc == FLIGHT else sc))
        mode = (sr, sb, FREE, sc)
        a1, a2, _, _, _, _, udd, zdd, fy, _ = dynamics.solve(model.free, x, ce, cb, mode)
        R = p.wheel_radius
        slip_acceleration = want['ax'] - R * want['a2']
        worst = max(worst, _rel(a1, want['a1']), _rel(a2, want['a2']),
                    _rel(udd, slip_acceleration))
        if contact == 'flight':
            worst = max(worst, _rel(zdd, want['ay']))
            assert fy == 0.0
        else:
            worst = max(worst, _rel(fy, want['Fy']))
            assert zdd == 0.0
        e = model.evaluate(x, ce, cb, apply_limits=False)
        if e.mode == mode:  # the decided mode (a sliding tyre with Fy < 0 lifts off)
            evaluated += 1
            assert e.contact == contact
            assert (e.theta1_ddot, e.theta2_ddot) == (a1, a2)
            assert (e.slip_acceleration, e.clearance_acceleration) == (udd, zdd)
            mu_k = p.kinetic_friction_coefficient
            if contact == 'sliding':
                assert e.fy == fy and e.fx == -mu_k * sc * fy
                assert e.friction_power == -mu_k * e.fy * abs(x[5])  # exactly
            else:
                assert e.fx == e.fy == e.friction_power == e.rolling_couple == 0.0
    assert worst < 1e-9, worst
    assert evaluated > 100


def test_rolling_on_a_grade_matches_symbolic_derivation(derivation):
    """Rolling: accelerations and both contact forces, road_grade != 0 (and ideal rolling)."""
    fn = derivation['rolling']
    rng = np.random.default_rng(15)
    worst = 0.0
    for _ in range(200):
        p = random_params(rng, contact=True)
        assert p.road_grade != 0.0
        model = MonowheelModel(p)
        x = _random_state(rng, 'rolling')
        ce = rng.uniform(-20, 20)
        cb = rng.uniform(0, 300) if rng.random() < 0.7 else 0.0
        sr = 1 if x[3] > 0 else -1
        sb = 1 if x[3] > x[2] else -1
        want = fn(_args(p, x, ce, cb, _factor(p, ce, sb), sr, sb, 0))
        a1, a2, _, _, _, _, udd, zdd, fy, _ = dynamics.solve(model.free, x, ce, cb,
                                                          (sr, sb, FREE, ROLLING))
        fx, fy2 = dynamics.rolling_forces(model.free, x, a1, a2)
        assert udd == zdd == 0.0
        worst = max(worst, _rel(a1, want['a1']), _rel(a2, want['a2']), _rel(fy, want['Fy']),
                    _rel(fx, want['Fx']), _rel(fy2, want['Fy']))
        # The classical model (ideal rolling) has the grade too.
        e = MonowheelModel(p, ideal_rolling=True).evaluate(x[:4], ce, cb, apply_limits=False)
        assert e.contact == 'rolling'
        worst = max(worst, _rel(e.theta1_ddot, want['a1']), _rel(e.theta2_ddot, want['a2']),
                    _rel(e.fx, want['Fx']), _rel(e.fy, want['Fy']))
    assert worst < 1e-9, worst


@pytest.mark.parametrize('stuck', ['wheel stuck', 'brake locked', 'both stuck'])
def test_sliding_with_stuck_elements_matches_symbolic_derivation(stuck, derivation):
    """A sliding tyre with the wheel at rest, the brake locked, or both: the reactions."""
    fn = derivation['sliding, ' + stuck]
    rng = np.random.default_rng(8)
    worst = 0.0
    for _ in range(100):
        p = random_params(rng, contact=True)
        model = MonowheelModel(p)
        th1, _, w1, w2, _, u, _, _ = _random_state(rng, 'sliding')
        if stuck != 'brake locked':
            w2 = 0.0
        if stuck != 'wheel stuck':
            w1 = w2
        x = (th1, 0.0, w1, w2, 0.0, u, 0.0, 0.0)
        ce = rng.uniform(-20, 20)
        cb = rng.uniform(1, 300)
        sr = 0 if w2 == 0.0 else (1 if w2 > 0 else -1)
        sb = 0 if w1 == w2 else (1 if w2 > w1 else -1)
        sc = 1 if u > 0 else -1
        # A locked brake: the drivetrain's couple at its forward value (dynamics.solve).
        want = fn(_args(p, x, ce, cb, _factor(p, ce, sb if sb != 0 else 1), sr, sb, sc))
        a1, a2, rr, brake, _, _, udd, _, fy, _ = dynamics.solve(model.free, x, ce, cb,
                                                             (sr, sb, FREE, sc))
        R = p.wheel_radius
        a2_want = want.get('a2', 0.0)
        a1_want = want.get('a1', a2_want)
        worst = max(worst, _rel(a1, a1_want), _rel(a2, a2_want), _rel(fy, want['Fy']),
                    _rel(udd, want['ax'] - R * a2_want))
        if sr == 0:
            assert a2 == 0.0
            worst = max(worst, _rel(rr, want['Crr']))
        if sb == 0:
            assert a1 == a2
            worst = max(worst, _rel(brake, want['B']))
    assert worst < 1e-9, worst


# ---------------------------------------------------------------------- energy


KEYS = ('engine_power', 'drivetrain_power', 'brake_power', 'damping_power', 'rolling_power',
        'drag_power', 'friction_power')


def _rate(model: MonowheelModel, x: Sequence[float], xdot: Sequence[float]) -> float:
    """d(energy)/dt along the state derivative: a five-point central difference [W]."""
    h = 1e-5
    xs, vs = np.asarray(x, dtype=float), np.asarray(xdot, dtype=float)

    def energy(k: float) -> float:
        return model.energy(xs + k * h * vs)

    return (8.0 * (energy(1) - energy(-1)) - (energy(2) - energy(-2))) / (12.0 * h)


def _derivative(x: Sequence[float], e: Any) -> tuple[float, ...]:
    """Return the state's rate from an Evaluation (slip and clearance accelerations too)."""
    return (x[2], x[3], e.theta1_ddot, e.theta2_ddot, x[5], e.slip_acceleration, x[7],
            e.clearance_acceleration)


@pytest.mark.parametrize('contact', ['rolling', 'sliding', 'flight'])
def test_energy_rate_is_the_total_power_in_each_mode(contact):
    """d(energy)/dt == total_power at random states, vehicles and couples (a grade included).

    The mode is the one evaluate decides (a rolling tyre beyond the friction cone slides, one
    with Fy < 0 lifts off): the balance holds in each; each mode is hit many times.
    """
    rng = np.random.default_rng({'rolling': 1, 'sliding': 2, 'flight': 3}[contact])
    worst = 0.0
    hits = 0
    for _ in range(150):
        p = random_params(rng, contact=True)
        if contact == 'rolling':  # more grip, so that most random states roll
            p = dataclasses.replace(p, friction_coefficient=4.0)
        model = MonowheelModel(p)
        x = _random_state(rng, contact)
        ce = rng.uniform(-8, 8)
        cb = rng.uniform(0, 300) if rng.random() < 0.5 else 0.0
        e = model.evaluate(x, ce, cb)
        hits += e.contact == contact
        scale = sum(abs(getattr(e, k)) for k in KEYS)
        rate = _rate(model, x, _derivative(x, e))
        worst = max(worst, abs(rate - e.total_power) / (1.0 + scale))
        if e.contact == 'sliding':
            mu_k = p.kinetic_friction_coefficient
            assert e.friction_power == -mu_k * e.fy * abs(x[5]) <= 0.0
        else:
            assert e.friction_power == 0.0
    assert hits > 100
    assert worst < 1e-7, worst


def _contact(x: Sequence[float]) -> str:
    """Return the contact mode a state implies (as dynamics.contact_of; rolling: u = 0)."""
    if x[6] > 0.0 or x[7] > 0.0:
        return 'flight'
    return 'sliding' if x[5] != 0.0 else 'rolling'


def _phases(states: np.ndarray) -> list[str]:
    """Return the sequence of contact modes along a trajectory, each change once."""
    out: list[str] = []
    for x in states:
        c = _contact(x)
        if not out or out[-1] != c:
            out.append(c)
    return out





LOSSY = MonowheelParams(drag_height=1.1, drivetrain_efficiency=0.85, bearing_damping=2.0)


@pytest.mark.parametrize(('contact', 'params', 'duration', 'couples', 'x0'), [
    # Uphill, engine driving: smooth rolling.
    ('rolling', dataclasses.replace(LOSSY, road_grade=0.08), 2.0, (3.0, 0.0),
     (0.0, 0.0, 0.0, 4.0)),
    # A braking skid on a wet road, slightly downhill, the brake slipping.
    ('sliding', dataclasses.replace(LOSSY, friction_coefficient=0.3,
                                    kinetic_friction_coefficient=0.25, road_grade=-0.05),
     1.0, (0.0, 300.0), (0.0, 0.0, 0.0, 4.0, 0.0, 3.0, 0.0, 0.0)),
    # Thrown up, engine driving and the brake slipping, on a grade.
    ('flight', dataclasses.replace(LOSSY, road_grade=0.1), 0.4, (3.0, 20.0),
     (0.3, 0.0, 1.0, 5.0, 0.0, 0.5, 0.2, 2.0)),
])
def test_energy_balance_along_a_run_in_each_mode(contact, params, duration, couples, x0):
    """E(T) - E(0) == the work of every agent, the tyre's friction included."""
    model = MonowheelModel(params)
    result = simulate(model, duration, dt=2e-4, engine_torque=couples[0],
                      brake_torque=couples[1], initial_state=x0)
    assert _phases(result.state) == [contact]  # the whole run in the one mode
    delta, work = energy_balance(model, result, KEYS)
    scale = sum(abs(w) for w in work.values())
    assert work['drag_power'] < 0.0 and work['damping_power'] < 0.0
    if contact == 'sliding':
        assert work['friction_power'] < -0.3 * scale
        for x in result.state[::100]:
            e = model.evaluate(x, *couples)
            assert e.friction_power == -params.kinetic_friction_coefficient * e.fy * abs(x[5])
    else:
        assert work['friction_power'] == 0.0
    if contact == 'rolling':
        assert work['rolling_power'] < 0.0
    if contact == 'flight':
        assert work['rolling_power'] == 0.0  # no rolling resistance off the road
    assert abs(delta - sum(work.values())) < 1e-8 * scale, (delta, work)


LOSSLESS = dataclasses.replace(P, rolling_resistance_length=0.0, air_drag_coefficient=0.0,
                               bearing_damping=0.0, drivetrain_efficiency=1.0)


@pytest.mark.parametrize('grade', [0.0, 0.2])
def test_flight_without_losses_conserves_energy_and_momentum(grade):
    """Energy constant; the momenta along and normal to the road change by gravity's impulse.

    p_x = M x' - mrho sin(phi) theta1', p_y = M y' - mrho cos(phi) theta1' (from T).
    """
    p = dataclasses.replace(LOSSLESS, road_grade=grade)
    model = MonowheelModel(p)
    result = simulate(model, 0.4, initial_state=(0.5, 0.0, 3.0, 6.0, 0.0, 0.5, 0.2, 2.0))
    assert _phases(result.state) == ['flight']
    energies = np.array([model.energy(x) for x in result.state])
    drift = np.max(np.abs(energies - energies[0])) / energies[0]
    assert drift < 1e-10, drift
    c = model.c
    S = result.state
    phi = c.alpha + S[:, 0]
    px = c.mass * (c.R * S[:, 3] + S[:, 5]) - c.mrho * np.sin(phi) * S[:, 2]
    py = c.mass * S[:, 7] - c.mrho * np.cos(phi) * S[:, 2]
    weight = c.mass * p.gravity
    assert np.max(np.abs(px - (px[0] - weight * math.sin(grade) * result.time))) < 1e-9
    assert np.max(np.abs(py - (py[0] - weight * math.cos(grade) * result.time))) < 1e-9


def test_landing_impact_obeys_its_law_and_never_adds_energy(derivation):
    """integrator.landing at random approach states: a plastic, frictional impulse at the tyre.

    Independently of the code: the velocity jump is M^-1 J^T P (M the mass matrix of the free
    coordinates from T, J the contact's normal and tangential rows) with no impulse on the frame
    and the tangential one at the contact point; Pn >= 0, |Pt| <= mu_s Pn; it is the sticking
    impulse where that lies in the cone, otherwise the tyre slides with Pt = -mu_k sign Pn (or
    stops sliding during the impact); the clearance rate after is 0; energy never grows.
    """
    rng = np.random.default_rng(11)
    kinds = dict.fromkeys(('stick', 'slide', 'reverse'), 0)
    worst_gain = -math.inf
    for _ in range(400):
        p = random_params(rng, contact=True)
        model = MonowheelModel(p)
        th1 = rng.uniform(-math.pi, math.pi)
        w1, w2 = rng.uniform(-6, 6, size=2)
        x = (th1, 0.0, w1, w2, 0.0, rng.uniform(-4, 4), 0.0, -rng.uniform(0.01, 4))
        y = integrator.landing(model.c, x)
        assert y[6] == 0.0 and y[7] == 0.0
        assert (y[0], y[1], y[4]) == (x[0], x[1], x[4])  # positions do not jump
        R = p.wheel_radius
        mass = np.array(derivation['mass'](*_args(p, x, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0)))
        dv = np.array([y[2] - x[2], y[3] - x[3], (R * y[3] + y[5]) - (R * x[3] + x[5]),
                       y[7] - x[7]])
        impulse = mass @ dv  # generalised impulse on (theta1, theta2, x, y)
        pt, pn = impulse[2], impulse[3]
        size = abs(pn) + abs(pt) + 1e-3
        assert abs(impulse[0]) < 1e-9 * size
        assert abs(impulse[1] + R * pt) < 1e-9 * size
        mu_s, mu_k = p.friction_coefficient, p.kinetic_friction_coefficient
        assert pn > 0.0 and abs(pt) <= mu_s * pn * (1 + 1e-12)
        # The sticking impulse: J M^-1 J^T P = -J v with J = [[0, -R, 1, 0], [0, 0, 0, 1]].
        J = np.array([[0.0, -R, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
        G = J @ np.linalg.solve(mass, J.T)
        stick = -np.linalg.solve(G, [x[5], x[7]])
        if stick[1] >= 0.0 and abs(stick[0]) <= mu_s * stick[1]:
            kinds['stick'] += 1
            assert y[5] == 0.0
            assert abs(pt - stick[0]) < 1e-9 * size and abs(pn - stick[1]) < 1e-9 * size
        elif y[5] * x[5] > 0.0:
            kinds['slide'] += 1
            assert abs(pt + mu_k * math.copysign(pn, x[5])) < 1e-9 * size
        else:
            kinds['reverse'] += 1  # the slip stopped during the impact
        gain = (model.energy(y) - model.energy(x)) / model.energy(x)
        worst_gain = max(worst_gain, gain)
    assert worst_gain <= 1e-12, worst_gain
    assert kinds['stick'] > 100 and kinds['slide'] > 50, kinds


# ---------------------------------------------------------------------- event location


@pytest.mark.parametrize(('params', 'duration', 'kw', 'phases'), [
    # A hard brake at speed on a wet road: rolling, sliding from ~1.0 s, rolling from ~1.11 s.
    (dataclasses.replace(P, friction_coefficient=0.5, kinetic_friction_coefficient=0.4), 1.3,
     {'brake_torque': 600.0, 'initial_state': (0.0, 0.0, 0.0, 8.0 / P.wheel_radius),
      'apply_limits': False},
     ['rolling', 'sliding', 'rolling']),
    # The gerbil (6 N m engine step from rest, default vehicle, no limits): slides, rolls,
    # slides, lifts off at ~1.95 s.
    (P, 2.3, {'engine_torque': 6.0, 'apply_limits': False},
     ['rolling', 'sliding', 'rolling', 'sliding', 'flight']),
    # The same with the vehicle's limits (the rev limiter holds and cuts): lands at ~2.50 s.
    (P, 2.6, {'engine_torque': 6.0},
     ['rolling', 'sliding', 'rolling', 'sliding', 'flight', 'rolling']),
], ids=['brake skid', 'lift-off', 'landing'])
def test_error_falls_as_dt_to_the_fourth_through_contact_events(params, duration, kw, phases):
    """As test_model_integrator's order test, through stick-to-slip, lift-off and landing.

    The events are located inside the steps (none falls on a step's end for these dt), so the
    error at a fixed time stays that of RK4. Reference: dt = 1.25e-4 s.
    """
    model = MonowheelModel(params)
    reference = simulate(model, duration, dt=1.25e-4, **kw).state
    assert _phases(reference) == phases
    errors = [np.max(np.abs(simulate(model, duration, dt=dt, **kw).state[-1] - reference[-1]))
              for dt in (4e-3, 2e-3, 1e-3)]
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    assert all(3.5 < o < 4.5 for o in orders), (errors, orders)


def test_lift_off_is_found_whatever_the_step():
    """The gerbil without limits lifts off at ~1.953 s with fine steps as with coarse ones.

    (Just past the located lift-off Fy is -6e-14 N and the flight's clearance acceleration
    from rest rounds to -4e-16 m/s^2: the contact decision must still leave the road.)
    """
    model = MonowheelModel(P)
    fine = simulate(model, 1.96, dt=6.25e-5, engine_torque=6.0, apply_limits=False).state
    coarse = simulate(model, 1.96, dt=1e-3, engine_torque=6.0, apply_limits=False).state
    assert _phases(fine) == _phases(coarse) == ['rolling', 'sliding', 'rolling', 'sliding',
                                                'flight']
    assert np.max(np.abs(fine[-1] - coarse[-1])) < 1e-8


#: A random vehicle (test/test_model_contact.py's generator) whose looping frame pulls the
#: tyre off the road right after each landing: landings and lift-offs ever sooner, more events
#: than a step handles.
BOUNCING = MonowheelParams(
    wheel_radius=0.8993674580499471, wheel_mass=11.290260355730947,
    wheel_inertia=11.00782726726516, body_mass=166.13976951467077,
    body_cog_distance=0.396377560856777, body_cog_angle=2.0879042990816847,
    body_inertia=17.39266603233722, rim_drive_radius=0.8774427219230237,
    pinion_radius=0.13747311106013374, gear_ratio=1.0952773566400458,
    pinion_inertia=0.004351367560088843, engine_inertia=0.008627189961473635,
    drivetrain_efficiency=0.722779331643012, rolling_resistance_length=0.001756831022851436,
    air_drag_coefficient=0.5250920769538492, drag_height=0.2264848976556568,
    bearing_damping=2.8521232446353104, friction_coefficient=0.9844276835775788,
    kinetic_friction_coefficient=0.5880328655034008, road_grade=0.4816878437234131,
    gravity=10.444010525929631)


def test_a_cascade_of_landings_never_leaves_the_tyre_below_the_road():
    model = MonowheelModel(BOUNCING)
    result = simulate(model, 1.0, engine_torque=17.90393842380503,
                      brake_torque=231.79361319387903, apply_limits=False,
                      initial_state=(0.35020685802962603, 0.0, -1.8999285223264115,
                                     -5.33143953890224))
    phases = _phases(result.state)
    assert phases.count('flight') >= 2
    assert np.all(result.state[:, 6] >= 0.0)


# ---------------------------------------------------------------------- closed forms, grade


@pytest.mark.parametrize('grade', [0.15, -0.15])
def test_locked_body_slides_at_the_closed_form_deceleration(grade):
    """Brake locked and frame held: the body slides at a = mu_k g cos(grade) + g sin(grade).

    Exact in the model where both rotations stick: theta1' = theta2' = 0 with the brake locked
    (the relative element stuck, its reaction within Cb) and the wheel held by rolling
    resistance (stuck while the moment on it stays within s * Fy; the friction's moment
    R mu_k Fy needs s of the order of mu_k R, hence s = 0.5 m). Then theta1'' = theta2'' = 0
    exactly, the frame is held at its angle, and the free coordinate x obeys
    M x'' = -mu_k Fy - M g sin(grade) - D with Fy = M g cos(grade) (theta1' = 0): without drag
    a constant deceleration, uphill (grade > 0) and downhill, whatever the frame's angle. The
    slip speed is linear and the slip quadratic in time, which RK4 integrates exactly: the
    trajectory is the closed form to rounding, the stop is located inside its step and the
    tyre then rests for good (tan|grade| < mu_s).
    """
    p = dataclasses.replace(P, rolling_resistance_length=0.5, air_drag_coefficient=0.0,
                            friction_coefficient=0.4, kinetic_friction_coefficient=0.3,
                            road_grade=grade)
    model = MonowheelModel(p)
    g, mu_k = p.gravity, p.kinetic_friction_coefficient
    a = mu_k * g * math.cos(grade) + g * math.sin(grade)
    v0 = 5.0
    x0 = (grade + 0.2, 0.0, 0.0, 0.0, 0.0, v0, 0.0, 0.0)  # the frame 0.2 rad off hanging
    e = model.evaluate(x0, 0.0, 600.0)
    assert e.mode == (0, 0, FREE, 1)  # both rotations stuck, the tyre sliding forward
    assert e.theta1_ddot == e.theta2_ddot == 0.0
    assert e.slip_acceleration == pytest.approx(-a, rel=1e-14)
    assert e.fy == pytest.approx(p.total_mass * g * math.cos(grade), rel=1e-14)
    result = simulate(model, 4.0, brake_torque=600.0, initial_state=x0)
    S, time = result.state, result.time
    assert np.all(S[:, :4] == S[0, :4])  # frame and wheel held
    moving = time < v0 / a
    assert np.max(np.abs(S[moving, 5] - (v0 - a * time[moving]))) < 1e-12
    assert np.max(np.abs(S[moving, 4] - (v0 * time[moving] - 0.5 * a * time[moving] ** 2))) \
        < 1e-11
    assert np.all(S[~moving, 5] == 0.0)  # stopped, then rolling (at rest) for good
    assert np.all(S[~moving, 4] == S[-1, 4])
    assert S[-1, 4] == pytest.approx(v0**2 / (2.0 * a), abs=1e-11)
    assert moving.sum() < len(time) - 100  # the stop happened well inside the run


@pytest.mark.parametrize('grade', [0.1, -0.1, 0.3])
def test_hanging_frame_at_rest_on_a_grade_reads_the_grade_and_stays(grade):
    """theta1 = road_grade hangs the frame's CoG straight down; the tyre holds the vehicle.

    The wheel is held by rolling resistance (s = 0.25 m >= R tan(grade)) and the tyre by static
    friction (tan(grade) < mu_s): at rest for good, Fx = M g sin(grade) up the road.
    """
    p = dataclasses.replace(P, rolling_resistance_length=0.25, road_grade=grade)
    model = MonowheelModel(p)
    x0 = (grade, 0.0, 0.0, 0.0)
    assert model.energy(x0) == pytest.approx(0.0, abs=1e-12)  # the CoG at its lowest
    assert model.energy((grade + 0.1, 0.0, 0.0, 0.0)) > 1.0
    assert model.energy((grade - 0.1, 0.0, 0.0, 0.0)) > 1.0
    e = model.evaluate(x0, 0.0, 0.0)
    assert e.contact == 'rolling' and e.mode[0] == 0  # the wheel stuck
    assert e.theta2_ddot == 0.0 and abs(e.theta1_ddot) < 1e-14
    weight = p.total_mass * p.gravity
    assert e.fx == pytest.approx(weight * math.sin(grade), rel=1e-12)
    assert e.fy == pytest.approx(weight * math.cos(grade), rel=1e-12)
    for d in (0.01, -0.01):  # a pendulum about the road's vertical
        assert model.evaluate((grade + d, 0.0, 0.0, 0.0), 0.0, 0.0).theta1_ddot * d < 0.0
    result = simulate(model, 5.0, initial_state=x0)
    assert np.max(np.abs(result.state - result.state[0])) < 1e-13
    assert _phases(result.state) == ['rolling']


@pytest.mark.parametrize('grade', [0.4, -0.4])
def test_vehicle_on_a_grade_beyond_friction_slides_down(grade):
    """tan|grade| = 0.42 > mu_s = 0.3: a parked vehicle slides down, at once and for good.

    Parked: brake locked, wheel held by rolling resistance (s = 0.6 m), frame hanging; both
    rotations stay stuck, so the slide starts at -sign(grade) g (sin|grade| - mu_k cos(grade)).
    On a grade of 0.25 rad (tan 0.26 < mu_s) the same vehicle stays parked. The default vehicle
    (free to roll) with its brake locked rolls down and then skids, downhill too.
    """
    base = dataclasses.replace(P, friction_coefficient=0.3, kinetic_friction_coefficient=0.25)
    g, mu_k = base.gravity, base.kinetic_friction_coefficient
    down = -1.0 if grade > 0 else 1.0
    parked = MonowheelModel(dataclasses.replace(base, rolling_resistance_length=0.6,
                                                road_grade=grade))
    e = parked.evaluate((grade, 0.0, 0.0, 0.0), 0.0, 600.0)
    assert e.contact == 'sliding' and e.mode == (0, 0, FREE, int(down))
    assert e.slip_acceleration == pytest.approx(
        down * g * (abs(math.sin(grade)) - mu_k * math.cos(grade)), rel=1e-14)
    result = simulate(parked, 2.0, brake_torque=600.0, initial_state=(grade, 0.0, 0.0, 0.0))
    S = result.state
    assert _phases(S) == ['rolling', 'sliding']  # (the initial state is given rolling)
    assert np.all(down * S[1:, 5] > 0.0) and np.all(down * np.diff(S[:, 5]) > 0.0)
    assert down * S[-1, 4] > 2.0  # metres down the road
    hold = MonowheelModel(dataclasses.replace(base, rolling_resistance_length=0.6,
                                              road_grade=0.25))
    held = simulate(hold, 2.0, brake_torque=600.0, initial_state=(0.25, 0.0, 0.0, 0.0))
    assert np.all(held.state == held.state[0])
    free = MonowheelModel(dataclasses.replace(base, road_grade=grade))
    rolled = simulate(free, 2.0, brake_torque=600.0, initial_state=(grade, 0.0, 0.0, 0.0))
    assert 'sliding' in _phases(rolled.state)
    assert down * rolled.state[-1, 4] > 0.0 and down * rolled.state[-1, 1] > 0.0


# ---------------------------------------------------------------------- bit for bit


def _engine(t: float) -> float:
    return 2.0 if t < 1.5 else (-1.5 if t < 3.0 else 1.0)


def _brake(t: float) -> float:
    return 0.0 if t < 3.0 else 40.0


@pytest.mark.parametrize(('params', 'duration', 'kw'), [
    (P, 3.0, {'engine_torque': 2.0, 'initial_state': (0.3, 0.0, -0.5, 4.0)}),
    (P, 4.0, {'engine_torque': _engine, 'brake_torque': _brake,
              'initial_state': (0.0, 0.0, 0.0, 4.0)}),
    # A stop: brake, the wheel stuck by rolling resistance, the brake locked.
    (P, 5.0, {'brake_torque': lambda t: 0.0 if t < 0.5 else 120.0,
              'initial_state': (0.0, 0.0, 0.0, 2.0)}),
    (P, 2.0, {'brake_torque': 600.0, 'initial_state': (0.0, 0.0, 0.0, 4.0)}),
    # Through the rev limiter (held and cut).
    (dataclasses.replace(P, max_engine_speed=300.0, bearing_damping=3.0), 3.0,
     {'engine_torque': 3.0, 'initial_state': (0.0, 0.0, 0.0, 0.95 * 300.0 / P.engine_ratio)}),
], ids=['drive', 'drive-overrun-brake', 'stop', 'brake lock', 'rev limiter'])
def test_rolling_runs_are_bit_identical_to_ideal_rolling(params, duration, kw):
    contact = simulate(MonowheelModel(params), duration, **kw)
    ideal = simulate(MonowheelModel(params, ideal_rolling=True), duration, **kw)
    assert np.all(contact.state[:, 4:] == 0.0)  # rolled throughout
    assert np.array_equal(contact.state, ideal.state)


def _first_departure(states: np.ndarray) -> int:
    """Index of the first state after which the tyre no longer rolled (as the batch says)."""
    for k in range(1, len(states)):
        if states[k, 4] != states[k - 1, 4] or np.any(states[k, 5:] != 0.0):
            return k
    return -1


@pytest.fixture(scope='module')
def gerbil() -> Any:
    """Simulate the default vehicle, a 6 N m engine step from rest, 3 s at the default 1 ms."""
    return simulate(MonowheelModel(P), 3.0, engine_torque=6.0)


def test_gerbil_slides_then_flies_then_lands(gerbil):
    """The frame loops; the friction cone closes first (sliding), then Fy reaches 0 (flight)."""
    S = gerbil.state
    assert np.all(S[:, 6] >= 0.0)  # never below the road (landings located and applied)
    phases = _phases(S)
    assert phases[:2] == ['rolling', 'sliding']
    assert 'flight' in phases
    first = phases.index('flight')
    assert phases[first - 1] == 'sliding'  # lift-off from sliding
    assert phases[first + 1] in ('rolling', 'sliding')  # landed
    k = _first_departure(S)
    assert S[k, 0] < -math.pi  # the frame has looped over forwards
    model = MonowheelModel(P)
    flying = [x for x in S if _contact(x) == 'flight']
    assert len(flying) > 100
    for x in flying[::20]:
        e = model.evaluate(x, 6.0, 0.0)
        assert e.contact == 'flight' and e.fx == e.fy == e.rolling_couple == 0.0
        assert x[6] >= 0.0
    for x in S[::20]:  # in contact, never a pulling normal force
        e = model.evaluate(x, 6.0, 0.0)
        assert e.fy >= 0.0


def test_batch_and_compiled_vehicle_follow_the_gerbil_bit_for_bit(gerbil):
    """simulate_batch and CompiledVehicle: the scalar model's trajectory, through every mode."""
    batch = BatchModel([P, P])
    got = simulate_batch(batch, 3.0, engine_torque=np.array([6.0, 1.0]))
    assert np.array_equal(got.state[:, 0, :], gerbil.state)
    gentle = simulate(MonowheelModel(P), 3.0, engine_torque=1.0)
    assert np.array_equal(got.state[:, 1, :], gentle.state)
    k = _first_departure(gerbil.state)
    assert got.departed[0] == k * 1e-3
    assert math.isnan(got.departed[1])
    assert got.rolled.tolist() == [False, True]
    assert np.array_equal(got.minimum[0], gerbil.state.min(axis=0))
    assert np.array_equal(got.maximum[0], gerbil.state.max(axis=0))
    steps = CompiledVehicle(MonowheelModel(P)).run((0.0, 0.0, 0.0, 0.0), 6.0, 0.0, 1e-3, 3000)
    assert np.array_equal(steps, gerbil.state[1:])
