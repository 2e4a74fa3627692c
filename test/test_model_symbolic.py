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
"""Independent symbolic derivation (sympy) of the variants, compared with the code.

Nothing here reuses the model's coefficients: positions, energies and virtual work are written
from the problem statement and Lagrange's equations are formed and solved by sympy; the
``printed`` variant is compared with eqs. (20) and (21) typed from the paper.
"""

from __future__ import annotations

import math

from model_helpers import random_params
import numpy as np
import pytest
import sympy as sp

from monowheel_sim.model import MonowheelModel, MonowheelParams
from monowheel_sim.model.dynamics import ROLLING
from monowheel_sim.model.powertrain import HOLD

t = sp.symbols('t')
NAMES = ('R', 'M1', 'M2', 'J1', 'J2', 'J3', 'Je', 'rho1', 'alpha', 'Ri', 'r', 'ie3', 's', 'kS',
         'c', 'g', 'Ce', 'Cb', 'sr', 'sb', 'h', 'fe')
SYM = dict(zip(NAMES, sp.symbols(NAMES, real=True), strict=True))
q1, q2 = sp.Function('q1')(t), sp.Function('q2')(t)
w1s, w2s, a1s, a2s, th1s = sp.symbols('w1 w2 a1 a2 th1', real=True)
LAM = sp.symbols('lam', real=True)


def _lagrange(T, V, Q1, Q2):
    """Return the two residuals  d/dt dT/dq' - dT/dq + dV/dq - Q  with derivatives as symbols."""
    res = []
    for q, Q in ((q1, Q1), (q2, Q2)):
        qd = q.diff(t)
        res.append(sp.diff(T.diff(qd), t) - T.diff(q) + V.diff(q) - Q)
    subs = {q1.diff(t, 2): a1s, q2.diff(t, 2): a2s, q1.diff(t): w1s, q2.diff(t): w2s}
    return [sp.expand(r.subs(subs).subs(q1, th1s)) for r in res]


def _full_residuals(stick_rolling: bool, stick_brake: bool, engine_reaction: bool = False):
    """Lagrange's equations of the full model; ``engine_reaction``: Ce is the unknown LAM."""
    S = SYM
    n3 = S['Ri'] / S['r']
    ne = S['ie3'] * S['Ri'] / S['r']
    phi = S['alpha'] + q1
    xo = S['R'] * q2
    xg = xo + S['rho1'] * sp.cos(phi)
    yg = S['R'] - S['rho1'] * sp.sin(phi)
    d1, d2 = q1.diff(t), q2.diff(t)
    T = (S['M2'] * xo.diff(t) ** 2 + S['J2'] * d2**2
         + S['M1'] * (xg.diff(t) ** 2 + yg.diff(t) ** 2) + S['J1'] * d1**2
         + S['J3'] * (d1 + n3 * (d2 - d1)) ** 2 + S['Je'] * (d1 + ne * (d2 - d1)) ** 2) / 2
    V = S['M1'] * S['g'] * yg
    # Normal force from the vertical momentum of the whole system (O stays at height R).
    fy = (S['M1'] + S['M2']) * S['g'] + S['M1'] * yg.diff(t, 2)
    rr = LAM if stick_rolling else S['sr'] * S['s'] * fy
    brake = LAM if stick_brake else S['sb'] * S['Cb']
    v = S['R'] * d2
    drag = S['kS'] * v * S['sr'] * v  # k S v |v|, with |v| = sr * v
    damp = S['c'] * (d2 - d1)
    # The drivetrain's couple between frame and wheel: ne * Ce times fe (eta in drive, 1/eta
    # in overrun).
    engine = (LAM if engine_reaction else S['Ce']) * ne * S['fe']
    # Virtual work: drivetrain between frame and shaft, brake and bearing between frame and
    # wheel, rolling couple on the wheel; drag -D along x at height h: delta x of a frame point
    # at height h is R delta theta2 + (h - R) delta theta1.
    Q1 = -engine + brake + damp - drag * (S['h'] - S['R'])
    Q2 = engine - brake - damp - rr - drag * S['R']
    res = _lagrange(T, V, Q1, Q2)
    subs = {q1.diff(t, 2): a1s, q2.diff(t, 2): a2s, q1.diff(t): w1s, q2.diff(t): w2s}
    fy_expr = sp.expand(fy.subs(subs).subs(q1, th1s))
    return res, fy_expr


def _paper_residuals(stick_rolling: bool, engine_reaction: bool = False):
    S = SYM
    M = S['M1'] + S['M2']
    rho = S['M1'] * S['rho1'] / M
    phi = S['alpha'] + q1
    d1, d2 = q1.diff(t), q2.diff(t)
    # Paper eq. (14).
    T = (M * (S['R'] ** 2 * d2**2 + d1**2 * rho**2 - 2 * d1 * S['R'] * d2 * rho * sp.sin(phi))
         + S['J1'] * d1**2 + S['J2'] * d2**2 + S['J3'] * (S['Ri'] / S['r']) ** 2 * d2**2
         + S['Je'] * (S['ie3'] * S['Ri'] / S['r']) ** 2 * d2**2) / 2
    # Paper eq. (17): W = Ce ie3 Ri/r th2 - Crr th2 - M g rho (1 - sin(phi)), Crr = s M g;
    # plus drag (25) and the brake, both on the wheel only (the paper's manner).
    W = -M * S['g'] * rho * (1 - sp.sin(phi))
    crr = LAM if stick_rolling else S['sr'] * (S['s'] * M * S['g'] + S['Cb'])
    v = S['R'] * d2
    engine = LAM if engine_reaction else S['Ce']
    Q1 = 0
    Q2 = engine * S['ie3'] * S['Ri'] / S['r'] - crr - S['kS'] * v * S['sr'] * v * S['R']
    res = _lagrange(T, -W, Q1, Q2)
    return res


def _printed_equations():
    """Eqs. (20) and (21) as printed (OCR text in /work/shared/paper), as residuals.

    (20): (M rho^2 + J1) th1'' - 2 M rho R th1' th2' cos(phi) - M rho R th2'' sin(phi)
          = M g rho cos(phi)
    (21): M rho R th1'' sin(phi) + th2'' (M R^2 + J2 + J3 (Ri/r)^2 + Je ie3^2 (Ri/r)^2)
          = Ce ie3 Ri/r - Crr
    with Crr = s M g (the paper's), the brake merged into it and drag (25) added as in the
    ``paper`` variant.
    """
    S = SYM
    M = S['M1'] + S['M2']
    rho = S['M1'] * S['rho1'] / M
    phi = S['alpha'] + th1s
    R = S['R']
    eq20 = ((M * rho**2 + S['J1']) * a1s - 2 * M * rho * R * w1s * w2s * sp.cos(phi)
            - M * rho * R * a2s * sp.sin(phi) - M * S['g'] * rho * sp.cos(phi))
    crr = S['sr'] * (S['s'] * M * S['g'] + S['Cb'])
    v = R * w2s
    eq21 = (M * rho * R * a1s * sp.sin(phi)
            + a2s * (M * R**2 + S['J2'] + S['J3'] * (S['Ri'] / S['r']) ** 2
                     + S['Je'] * S['ie3'] ** 2 * (S['Ri'] / S['r']) ** 2)
            - S['Ce'] * S['ie3'] * S['Ri'] / S['r'] + crr + S['kS'] * v * S['sr'] * v * R)
    return [eq20, eq21]


class _LinearSolution:
    """Solve Lagrange's equations, linear in the unknowns, as A u = b.

    A and b are lambdified and solved numerically (a symbolic solve of the full model would
    take minutes).
    """

    def __init__(self, res, unknowns):
        A, b = sp.linear_eq_to_matrix(res, unknowns)
        # Linear means the unknowns do not appear in A or b any more.
        assert not (A.free_symbols | b.free_symbols) & set(unknowns)
        args = [*SYM.values(), th1s, w1s, w2s]
        self._A = sp.lambdify(args, A.tolist(), 'math')
        self._b = sp.lambdify(args, b.tolist(), 'math')

    def __call__(self, *args):
        A = np.array(self._A(*args), dtype=float)
        b = np.array(self._b(*args), dtype=float).ravel()
        return tuple(np.linalg.solve(A, b))



def _values(p: MonowheelParams, ce: float, cb: float, sr: float, sb: float,
            fe: float = 1.0) -> dict:
    S = SYM
    return {S['R']: p.wheel_radius, S['M1']: p.body_mass, S['M2']: p.wheel_mass,
            S['J1']: p.body_inertia, S['J2']: p.wheel_inertia, S['J3']: p.pinion_inertia,
            S['Je']: p.engine_inertia, S['rho1']: p.body_cog_distance,
            S['alpha']: p.body_cog_angle, S['Ri']: p.rim_drive_radius, S['r']: p.pinion_radius,
            S['ie3']: p.gear_ratio, S['s']: p.rolling_resistance_length,
            S['kS']: p.air_drag_coefficient, S['c']: p.bearing_damping, S['g']: p.gravity,
            S['Ce']: ce, S['Cb']: cb, S['sr']: sr, S['sb']: sb,
            S['h']: p.effective_drag_height, S['fe']: fe}


def _call(fn, p, ce, cb, sr, sb, th1, w1, w2, fe=1.0):
    vals = _values(p, ce, cb, sr, sb, fe)
    return fn(*[vals[s] for s in SYM.values()], th1, w1, w2)


def _factor(p: MonowheelParams, ce: float, side: float) -> float:
    """Return the efficiency factor: eta in drive (Ce turns the engine its way), else 1/eta."""
    eta = p.drivetrain_efficiency
    return eta if ce * side > 0 else 1.0 / eta


@pytest.fixture(scope='module')
def full_slip():
    res, _ = _full_residuals(False, False)
    return _LinearSolution(res, [a1s, a2s])


@pytest.fixture(scope='module')
def paper_slip():
    return _LinearSolution(_paper_residuals(False), [a1s, a2s])


def _rel(a: float, b: float) -> float:
    return abs(a - b) / max(1.0, abs(b))


@pytest.mark.parametrize('variant', ['full', 'paper'])
def test_slip_accelerations_match_symbolic_derivation(variant, full_slip, paper_slip):
    """Drivetrain losses and the drag's moment on the frame included (full variant)."""
    fn = full_slip if variant == 'full' else paper_slip
    rng = np.random.default_rng(20091127)
    worst = 0.0
    for _ in range(200):
        p = random_params(rng)
        model = MonowheelModel(p, variant, ideal_rolling=True)
        th1 = rng.uniform(-math.pi, math.pi)
        th2 = rng.uniform(-10, 10)
        w1, w2 = rng.uniform(-6, 6, size=2)
        ce = rng.uniform(-20, 20)
        cb = rng.uniform(0, 300) if rng.random() < 0.7 else 0.0
        sr = 1.0 if w2 > 0 else -1.0
        sb = 1.0 if w2 - w1 > 0 else -1.0
        fe = _factor(p, ce, sb) if variant == 'full' else 1.0
        want = _call(fn, p, ce, cb, sr, sb, th1, w1, w2, fe)
        got = model.accelerations((th1, th2, w1, w2), ce, cb, apply_limits=False)
        worst = max(worst, _rel(got[0], want[0]), _rel(got[1], want[1]))
    assert worst < 1e-9


def test_full_normal_and_tangential_forces_match_momentum_balance():
    _, fy_expr = _full_residuals(False, False)
    fy_fn = sp.lambdify([*SYM.values(), th1s, w1s, w2s, a1s], fy_expr, 'math')
    rng = np.random.default_rng(7)
    for _ in range(50):
        p = random_params(rng)
        model = MonowheelModel(p, ideal_rolling=True)
        x = (rng.uniform(-3, 3), 0.0, *rng.uniform(0.5, 5, size=2))
        e = model.evaluate(x, 3.0, 0.0, apply_limits=False)
        # Fy depends on the frame acceleration: substitute the model's value into the formula.
        vals = _values(p, 3.0, 0.0, 1.0, 1.0)
        fy = fy_fn(*[vals[s] for s in SYM.values()], x[0], x[2], x[3], e.theta1_ddot)
        assert _rel(e.fy, fy) < 1e-12
        # Rolling couple = s * Fy in slip; horizontal momentum gives Fx.
        assert _rel(e.rolling_couple, p.rolling_resistance_length * e.fy) < 1e-12
        phi = p.body_cog_angle + x[0]
        xg_dd = (p.wheel_radius * e.theta2_ddot - p.body_cog_distance * (
            math.sin(phi) * e.theta1_ddot + math.cos(phi) * x[2] ** 2))
        fx = (p.wheel_mass * p.wheel_radius * e.theta2_ddot + p.body_mass * xg_dd
              + p.air_drag_coefficient * (p.wheel_radius * x[3]) ** 2)
        assert _rel(e.fx, fx) < 1e-12


def test_wheel_stuck_reaction_matches_symbolic_derivation():
    res, _ = _full_residuals(True, False)
    res = [r.subs(a2s, 0) for r in res]
    fn = _LinearSolution(res, [a1s, LAM])
    p = MonowheelParams()
    model = MonowheelModel(p, ideal_rolling=True)
    for th1, w1, ce in ((0.0, 0.0, 0.05), (0.01, 0.05, -0.05), (-0.01, -0.05, 0.02)):
        x = (th1, 1.0, w1, 0.0)
        e = model.evaluate(x, ce, 0.0)
        assert e.mode[0] == 0  # stuck: well below breakaway
        # The relative rotation -w1 (at rest: the couple's own direction) sets drive/overrun.
        side = -w1 if w1 != 0.0 else 1.0
        a1, lam = _call(fn, p, ce, 0.0, 1.0, 1.0, th1, w1, 0.0, _factor(p, ce, side))
        assert e.theta2_ddot == 0.0
        assert _rel(e.theta1_ddot, a1) < 1e-9
        assert _rel(e.rolling_couple, lam) < 1e-9


def test_brake_stuck_reaction_matches_symbolic_derivation():
    """The stuck pair's reaction, with the drivetrain's couple at its forward value."""
    res, _ = _full_residuals(False, True)
    res = [r.subs(a2s, a1s) for r in res]
    fn = _LinearSolution(res, [a1s, LAM])
    p = MonowheelParams()
    model = MonowheelModel(p, ideal_rolling=True)
    for th1, w, ce in ((0.0, 3.0, 0.0), (0.4, 1.0, 2.0), (-0.3, -2.0, -1.0)):
        x = (th1, 0.0, w, w)
        e = model.evaluate(x, ce, 600.0)
        assert e.mode[1] == 0
        sr = 1.0 if w > 0 else -1.0
        a, lam = _call(fn, p, ce, 600.0, sr, 1.0, th1, w, w, _factor(p, ce, 1.0))
        assert e.theta1_ddot == e.theta2_ddot
        assert _rel(e.theta1_ddot, a) < 1e-9
        assert _rel(e.brake_couple, lam) < 1e-9


@pytest.mark.parametrize('variant', ['full', 'paper'])
def test_held_engine_couple_matches_symbolic_derivation(variant):
    """At the rev limiter the engine couple is the reaction that holds the engine speed.

    Full model: theta1'' = theta2'' with Ce unknown (the brake slipping); paper variant:
    theta2'' = 0.
    """
    rng = np.random.default_rng(5)
    if variant == 'full':
        res, _ = _full_residuals(False, False, engine_reaction=True)
        res = [r.subs(a2s, a1s) for r in res]
    else:
        res = [r.subs(a2s, 0) for r in _paper_residuals(False, engine_reaction=True)]
    fn = _LinearSolution(res, [a1s, LAM])
    for _ in range(40):
        p = random_params(rng)
        model = MonowheelModel(p, variant, ideal_rolling=True)
        th1 = rng.uniform(-0.5, 0.5)
        w1 = rng.uniform(-0.5, 0.5)
        w2 = p.max_engine_speed / p.engine_ratio + (w1 if variant == 'full' else 0.0)
        x = model.check_state((th1, 0.0, w1, w2))
        cb = rng.uniform(0.0, 30.0)
        mode = (1, 1, HOLD, ROLLING)
        a1, a2, _, _, _, couple, _, _, _, _ = model.solve(x, 50.0, cb, mode)
        want_a1, want_ce = _call(fn, p, 0.0, cb, 1.0, 1.0, th1, w1, w2,
                                 _factor(p, couple, 1.0) if variant == 'full' else 1.0)
        assert _rel(a1, want_a1) < 1e-9
        assert (a2 == a1) if variant == 'full' else (a2 == 0.0)
        assert _rel(couple, want_ce) < 1e-9


def test_paper_errata_velocity_products():
    """The printed eq. (20) has a spurious theta1_dot*theta2_dot term; (21) lacks theta1_dot^2."""
    res = _paper_residuals(False)
    S = SYM
    M = S['M1'] + S['M2']
    rho = S['M1'] * S['rho1'] / M
    phi = S['alpha'] + th1s
    eq20, eq21 = (sp.expand(r) for r in res)
    # No velocity product in the theta1 equation at all: the two products cancel.
    assert sp.simplify(eq20.coeff(w1s).coeff(w2s)) == 0
    assert sp.simplify(eq20.coeff(w1s, 2)) == 0
    # The theta2 equation carries -M rho R cos(phi) theta1_dot^2.
    assert sp.simplify(eq21.coeff(w1s, 2) + M * rho * S['R'] * sp.cos(phi)) == 0


def test_printed_variant_is_eqs_20_and_21_as_printed():
    fn = _LinearSolution(_printed_equations(), [a1s, a2s])
    rng = np.random.default_rng(2009)
    worst = 0.0
    for _ in range(200):
        p = random_params(rng)
        model = MonowheelModel(p, 'printed', ideal_rolling=True)
        th1 = rng.uniform(-math.pi, math.pi)
        w1, w2 = rng.uniform(-6, 6, size=2)
        ce = rng.uniform(-20, 20)
        cb = rng.uniform(0, 300) if rng.random() < 0.5 else 0.0
        want = _call(fn, p, ce, cb, 1.0 if w2 > 0 else -1.0, 1.0, th1, w1, w2)
        got = model.accelerations((th1, 0.0, w1, w2), ce, cb, apply_limits=False)
        worst = max(worst, _rel(got[0], want[0]), _rel(got[1], want[1]))
    assert worst < 1e-9


def test_printed_equations_differ_from_the_lagrangian_by_the_errata_only():
    """(20) printed - (20) of Lagrange: the spurious term; (21): sign and missing term."""
    lag20, lag21 = _paper_residuals(False)
    pr20, pr21 = _printed_equations()
    S = SYM
    M = S['M1'] + S['M2']
    rho = S['M1'] * S['rho1'] / M
    phi = S['alpha'] + th1s
    zero = {S['Ce']: S['Ce']}  # same symbols on both sides
    d20 = sp.simplify(sp.expand(pr20 - lag20).subs(zero))
    assert sp.simplify(d20 + 2 * M * rho * S['R'] * w1s * w2s * sp.cos(phi)) == 0
    d21 = sp.simplify(sp.expand(pr21 - lag21))
    # Printed: +M rho R sin(phi) th1'' and no -M rho R cos(phi) th1'^2.
    assert sp.simplify(d21 - (2 * M * rho * S['R'] * sp.sin(phi) * a1s
                              + M * rho * S['R'] * sp.cos(phi) * w1s**2)) == 0
