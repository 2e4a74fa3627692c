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
"""Equations of motion of the planar monowheel (Deliu & Deliu 2009, corrected and completed).

State and sign conventions (REP 103: x forward, z up, axle along +y):

=====  ==========  =======  ===========================================================
index  symbol      unit     meaning
=====  ==========  =======  ===========================================================
0      theta1      rad      inner body (frame + engine + rider) angle; 0 = CoG below O
1      theta2      rad      wheel angle; the wheel centre is at xi = R * theta2
2      theta1_dot  rad/s    inner body rate
3      theta2_dot  rad/s    wheel rate; forward speed v = R * theta2_dot
=====  ==========  =======  ===========================================================

Both angles are positive in the forward-rolling sense (a positive rotation about +y). With
phi = alpha + theta1 the wheel centre is O = (xi, R) and the inner body's CoG is
G1 = (xi + rho1 cos(phi), R - rho1 sin(phi)). A forward drive couple pushes the frame to
negative theta1 (its CoG swings forward).

The equations are Lagrange's (paper eq. 18) for the kinetic energy T and the generalised
forces Q, written as

    m11 * theta1_ddot + m12 * theta2_ddot = f1
    m21 * theta1_ddot + m22 * theta2_ddot = f2 - C_rr

(m21 = m12 except in the ``printed`` variant) where f1, f2 hold gravity, velocity products,
the drivetrain, the bearing, the brake and drag, and C_rr is the rolling-resistance couple on
the wheel. Three elements are handled exactly (a mode fixed within a step, the instant it
changes located; never a smoothed sign): rolling resistance (velocity theta2_dot, limit s * Fy),
the relative element between frame and wheel (velocity theta2_dot - theta1_dot: the brake, up
to Cb, and the drivetrain's friction, whose efficiency makes the couple on the wheel jump from
eta * ne * Ce to ne * Ce / eta where the relative rotation reverses), and the engine's envelope
(which piece of its torque, power, table and speed limits acts; :mod:`.powertrain`).
``docs/model.md`` derives every term; the test suite re-derives them with sympy.

Variants:

* ``"full"``: complete model. Drivetrain rotors spin relative to the frame; the engine couple
  reacts on the frame; Crr = s * Fy with the instantaneous normal force Fy, solved together
  with the accelerations; brake, bearing damping and drivetrain losses act between frame and
  wheel; air drag acts at ``drag_height``, its moment D * (h - R) about the axle on the frame.
* ``"paper"``: the paper's T (eq. 14, M = M1 + M2 at the system CoG distance rho) and work
  (eq. 17: engine couple on the wheel only, Crr = s * M * g) put through Lagrange's equations,
  so errata 1 and 2 of eqs. (20)-(21) are corrected; plus drag (eq. 25) at the wheel centre.
  The paper has no brake, no bearing and an ideal drivetrain; in this variant the brake acts, in
  the paper's own manner, on the wheel only (merged with rolling resistance), and bearing
  damping, drivetrain losses and drag_height are ignored.
* ``"printed"``: eqs. (20) and (21) exactly as printed, errors included (the spurious
  -2 M rho R theta1' theta2' cos(phi) of eq. 20, no -M rho R cos(phi) theta1'^2 in eq. 21,
  +M rho R sin(phi) theta1'' in eq. 21), with the additions of the ``paper`` variant.

The engine's limits (torque, power, table, rev limiter, engine braking) and the brake's apply
inside the integrator, to the couples requested for the step, unless the coefficients say
``limited`` false.
"""

from __future__ import annotations

from collections.abc import Sequence
import math
from typing import Literal, NamedTuple

from .powertrain import (
    CURVE,
    CURVE_POINTS,
    CUT,
    FREE,
    HOLD,
    POWER,
    REV_TOL,
    braking_bound,
    drive_bound,
    drive_piece,
    piece_margin,
    piece_value,
)

__all__ = ['CONTACT_NAMES', 'FLIGHT', 'ROLLING', 'VARIANTS', 'Coefficients', 'Mode', 'State',
           'Variant']

Variant = Literal['full', 'paper', 'printed']
VARIANTS: tuple[Variant, ...] = ('full', 'paper', 'printed')

#: (theta1, theta2, theta1_dot, theta2_dot, slip, slip_speed, clearance, clearance_rate) in
#: rad, rad/s, m and m/s. ``slip`` = x - R * theta2 is the distance the tyre has slid (the
#: wheel centre is at x = R * theta2 + slip along the road), ``slip_speed`` its rate (the
#: velocity of the tyre's lowest point along the road), ``clearance`` the height of the tyre's
#: lowest point above the road, ``clearance_rate`` its rate. Rolling: slip constant, the other
#: three zero.
State = tuple[float, float, float, float, float, float, float, float]

#: Mode of the four exact elements: (rolling, relative, engine, contact). Rolling and relative:
#: +1 or -1 (slipping in that direction: the couple opposes it) or 0 (stuck: the couple is a
#: reaction within its limits). Engine (:mod:`.powertrain`): FREE (the requested couple acts),
#: +piece / -piece (the upper / lower bound of the envelope acts, on that piece), HOLD (the
#: engine speed is held at max_engine_speed by a reaction couple). Contact: ROLLING (0, the
#: tyre rolls without slip), +1 / -1 (sliding with that sign of the slip speed: friction
#: -mu_k * Fy * sign), FLIGHT (2, the tyre off the road).
Mode = tuple[int, int, int, int]

#: Contact modes (the fourth element of a :data:`Mode`; +1 and -1 are sliding).
ROLLING = 0
FLIGHT = 2
#: Names of the contact modes, as the CSV column ``contact`` and the node's topics write them.
CONTACT_NAMES = {ROLLING: 'rolling', 1: 'sliding', -1: 'sliding', FLIGHT: 'flight'}


# ---------------------------------------------------------------------- the equations
# Plain functions of the coefficients ``c`` and floats, written once for two callers: the
# scalar model (CPython; its facade is .monowheel.MonowheelModel) and the batch integrator
# (monowheel_sim.model.batch), which compiles these very functions with numba. Hence only
# floats, ints, tuples and math here; each function runs four or more times per RK4 step:
# locals over attribute look-ups, on purpose.


class Coefficients(NamedTuple):
    """Constant coefficients of one vehicle's equations of motion (SI units).

    Computed from the parameters by :class:`MonowheelModel` (``model.c``); every symbol is
    derived in ``docs/model.md``. The mass matrix is [[m11, m12], [m21, m22]] with
    m12 = m12c - m12s * sin(phi), phi = alpha + theta1, and m21 = m12 (``printed``: -m12).
    The fields from ``limited`` on are those of :class:`.powertrain.Envelope`.
    """

    full: bool  #: True for the "full" variant, False for "paper" and "printed"
    printed: bool  #: True for the "printed" variant
    alpha: float  #: body_cog_angle [rad]
    R: float  #: wheel radius [m]
    ne: float  #: engine-to-wheel gear ratio [-]
    s: float  #: rolling-resistance length [m]
    drag: float  #: air_drag_coefficient, k * S [kg/m]
    m11: float  #: frame-row inertia [kg m^2]
    m12c: float  #: constant part of m12 (drivetrain rotors) [kg m^2]
    m22: float  #: wheel-row inertia [kg m^2]
    mrho: float  #: first moment of the moving-CoG mass about the wheel centre [kg m]
    mass: float  #: total mass [kg]
    damping: float  #: bearing damping [N m s/rad]
    m12s: float  #: mrho * R [kg m^2]
    gravity_moment: float  #: mrho * g [N m]
    weight: float  #: mass * g * cos(road_grade), gravity's normal component [N]
    spurious: float  #: coefficient of the printed eq. (20)'s spurious term, 2 M rho R [kg m^2]
    drag_arm: float  #: drag height above the axle, h - R (full variant) [m]
    lossy: bool  #: drivetrain efficiency below 1 (full variant)
    eta: float  #: drivetrain efficiency [-]
    inv_eta: float  #: 1 / eta [-]
    jump: bool  #: the drivetrain's couple may jump where the relative rotation reverses
    limited: bool  #: the engine's and the brake's limits apply
    tmax: float  #: max_engine_torque [N m]
    pmax: float  #: max_engine_power [W]
    wmax: float  #: max_engine_speed [rad/s]
    tbrk: float  #: max_engine_braking_torque [N m]
    pbrk: float  #: max_engine_braking_power [W]
    bmax: float  #: max_brake_torque [N m]
    curve: bool  #: the torque-speed table limits somewhere
    cw1: float  #: table speeds [rad/s]
    cw2: float
    cw3: float
    cw4: float
    cw5: float
    cc1: float  #: table couples [N m]
    cc2: float
    cc3: float
    cc4: float
    cc5: float
    ck1: float  #: table slopes [N m s/rad]
    ck2: float
    ck3: float
    ck4: float
    dzero: float  #: drive bound at zero engine speed [N m]
    bzero: float  #: braking bound at zero engine speed [N m]
    dlim: float  #: drive bound at max_engine_speed [N m]
    tsafe: float  #: couple below every torque bound [N m]
    psafe: float  #: power below every power bound [W]
    wsafe: float  #: speed below the rev limiter's band [rad/s]
    contact: bool  #: unilateral tyre contact with Coulomb friction (full variant)
    mu_s: float  #: static friction coefficient [-]
    mu_k: float  #: kinetic friction coefficient [-]
    m22w: float  #: the wheel row's inertia without the translating mass, m22 - M R^2 [kg m^2]
    graded: bool  #: road_grade differs from 0
    gsin: float  #: sin(road_grade) [-]
    gcos: float  #: cos(road_grade) [-]
    slope_force: float  #: M g sin(road_grade), gravity's pull down the road [N]


def brake_limit(c: Coefficients, cb: float) -> float:
    """Return the brake couple ``cb`` >= 0 [N m] clamped to max_brake_torque (if limited)."""
    if c.limited and cb > c.bmax:
        return c.bmax
    return cb


def engine_speed(c: Coefficients, x: Sequence[float]) -> float:
    """Engine shaft speed relative to the frame [rad/s] (see MonowheelModel.engine_speed)."""
    if c.full:
        return c.ne * (x[3] - x[2])
    return c.ne * x[3]


def engine_side(c: Coefficients, mode: Mode, couple: float) -> int:
    """Direction of the engine's rotation in ``mode`` (+1 or -1; at rest: the couple's)."""
    side = mode[1] if c.full else mode[0]
    if side == 0:
        # Frame and wheel stuck together (full): the couple of forward relative rotation;
        # the wheel at rest (paper variants): either sign is drive.
        return 1 if c.full or couple >= 0.0 else -1
    return side


def transmitted(c: Coefficients, couple: float, side: int) -> float:
    """Return the drivetrain's couple on the wheel [N m] for engine couple ``couple``.

    ``side`` is the direction in which the engine turns (+1 or -1). The result is ne * Ce,
    times eta in drive (the couple turns the engine the way it goes) and divided by eta in
    overrun (the wheel drives the engine against its couple).
    """
    if c.lossy:
        if couple * side > 0.0:
            return c.ne * (couple * c.eta)
        return c.ne * (couple * c.inv_eta)
    return c.ne * couple


def relative_on(c: Coefficients, ce: float, cb: float) -> bool:
    """Whether frame and wheel can stick together (a relative element exists).

    Full variant only: with a brake couple, or a drivetrain couple that differs with the
    direction of the relative rotation (losses, or an envelope with different drive and
    braking bounds at zero speed).
    """
    if not c.full:
        return False
    if cb > 0.0:
        return True
    if ce == 0.0:
        return False
    if c.lossy:
        return True
    return c.limited and c.bzero != c.dzero and abs(ce) > min(c.bzero, c.dzero)


def terms(c: Coefficients, th1: float, w1: float, w2: float,
          te: float) -> tuple[float, float, float, float, float, float, float, float]:
    """Return m12, m21, f1, f2 (without brake and rolling resistance), Fy0, Fy1, sin, cos(phi).

    ``te`` [N m] is the drivetrain's couple on the wheel (:func:`transmitted`). The normal
    force is Fy = Fy0 + Fy1 * theta1_ddot (linear in the frame acceleration).
    """
    phi = c.alpha + th1
    sphi = math.sin(phi)
    cphi = math.cos(phi)
    m12s = c.m12s
    m12 = c.m12c - m12s * sphi
    R = c.R
    v = R * w2
    # Gravity on the inner body: -dV/dtheta1 with V = mrho * g * (1 - sin(phi)).
    f1 = c.gravity_moment * cphi
    if c.graded:
        # On a grade: -dV/dtheta1 with V = -mrho * g * sin(phi - grade).
        f1 = c.gravity_moment * (cphi * c.gcos + sphi * c.gsin)
    if c.full:
        # Velocity product of Lagrange's equation for theta2: -d(m12)/dtheta1 * theta1_dot^2
        # (the theta1_dot * theta2_dot products cancel in both equations).
        # Air drag k*S*v|v| at the wheel centre's speed, lever R about the axle's virtual
        # displacement.
        f2 = m12s * cphi * w1 * w1 - c.drag * R * v * abs(v)
        if c.graded:
            f2 -= R * c.slope_force  # gravity's pull down the road, on x = R * theta2
        # Drivetrain couple between frame and wheel: +te on the wheel, the reaction on the
        # frame (which the paper omits). Bearing damping, an internal couple: drags the frame
        # along with the wheel.
        d = c.damping * (w2 - w1)
        mrho = c.mrho
        f1 = f1 - te + d
        if c.drag_arm != 0.0:
            # Drag acts on the frame at height h: its moment about the axle, D * (h - R).
            f1 -= c.drag * c.drag_arm * v * abs(v)
        return (m12, m12, f1, f2 + te - d,
                c.weight + mrho * sphi * w1 * w1, -mrho * cphi, sphi, cphi)
    if c.printed:
        # Eq. (20) as printed: its spurious -2 M rho R theta1' theta2' cos(phi), on the right.
        # Eq. (21) as printed: +M rho R sin(phi) theta1'' and no theta1'^2 term.
        return (m12, -m12, f1 + c.spurious * cphi * w1 * w2,
                te - c.drag * R * v * abs(v) - R * c.slope_force, c.weight, 0.0, sphi, cphi)
    f2 = m12s * cphi * w1 * w1 - c.drag * R * v * abs(v)
    if c.graded:
        f2 -= R * c.slope_force
    # Paper: engine couple on the wheel only; Crr = s * M * g, a constant normal force.
    return m12, m12, f1, f2 + te, c.weight, 0.0, sphi, cphi


def loose_terms(c: Coefficients, x: State, te: float, sc: int) -> tuple[
        float, float, float, float, float, float, float, float, float, float, float, float]:
    """Return the full variant's equations with the tyre sliding (``sc`` +1 or -1) or flying.

    The wheel centre's position x along the road (and in flight its height y) are free
    coordinates. Their equations,

        M x'' - mrho sin(phi) theta1'' = Fx - M g sin(grade) - D + mrho cos(phi) theta1'^2
        M y'' - mrho cos(phi) theta1'' = Fy - M g cos(grade) - mrho sin(phi) theta1'^2,

    with Fx = -mu_k * sc * Fy (sliding; Fy from the second with y'' = 0) or Fx = Fy = 0
    (flight), give x'' = x0 + x1 * theta1'' and y'' = y0 + y1 * theta1''; put into the
    equations of theta1 and theta2 they leave the 2x2 system of the rolling case, with its
    rows changed. Returns (m11, m12, m21, m22, f1, f2, fy0, fy1, x0, x1, y0, y1) for
    :func:`solved` and the accelerations of x and y; D = k*S * x'|x'| is the drag.
    """
    phi = c.alpha + x[0]
    sphi = math.sin(phi)
    cphi = math.cos(phi)
    w1, w2 = x[2], x[3]
    R = c.R
    mrho = c.mrho
    v = R * w2 + x[5]  # the wheel centre's velocity along the road
    dv = c.drag * v * abs(v)
    f1 = c.gravity_moment * cphi
    if c.graded:
        f1 = c.gravity_moment * (cphi * c.gcos + sphi * c.gsin)
    d = c.damping * (w2 - w1)
    f1 = f1 - te + d
    if c.drag_arm != 0.0:
        f1 -= c.drag_arm * dv
    f2 = te - d
    inv = 1.0 / c.mass
    along = mrho * cphi * w1 * w1 - c.slope_force - dv
    if sc == FLIGHT:
        x0 = along * inv
        x1 = mrho * sphi * inv
        y0 = (-c.weight - mrho * sphi * w1 * w1) * inv
        y1 = mrho * cphi * inv
        return (c.m11 - mrho * (sphi * x1 + cphi * y1), c.m12c, c.m12c, c.m22w,
                f1 + mrho * (sphi * x0 + cphi * y0), f2, 0.0, 0.0, x0, x1, y0, y1)
    k = c.mu_k * sc  # Fx = -k * Fy
    fy0 = c.weight + mrho * sphi * w1 * w1
    fy1 = -mrho * cphi
    x0 = (along - k * fy0) * inv
    x1 = (mrho * sphi - k * fy1) * inv
    # theta2's row gets the friction's moment -R * Fx = R * k * (fy0 + fy1 * theta1'').
    return (c.m11 - mrho * sphi * x1, c.m12c, c.m12c - R * k * fy1, c.m22w,
            f1 + mrho * sphi * x0, f2 + R * k * fy0, fy0, fy1, x0, x1, 0.0, 0.0)


def rolling_forces(c: Coefficients, x: State, a1: float, a2: float) -> tuple[float, float]:
    """Return (Fx, Fy) [N] of the road on a rolling tyre (forward and up positive).

    From the momentum of the whole vehicle (moving-CoG mass mrho), in road axes:
    Fx - M g sin(grade) - D = M R theta2'' - mrho (sin(phi) theta1'' + cos(phi) theta1'^2) and
    Fy - M g cos(grade) = mrho (sin(phi) theta1'^2 - cos(phi) theta1'').
    """
    phi = c.alpha + x[0]
    sphi = math.sin(phi)
    cphi = math.cos(phi)
    w1 = x[2]
    v = c.R * x[3]
    fx = (c.mass * c.R * a2 - c.mrho * (sphi * a1 + cphi * w1 * w1) + c.drag * v * abs(v)
          + c.slope_force)
    return fx, c.weight + c.mrho * (sphi * w1 * w1 - cphi * a1)


def slipping(c: Coefficients, m11: float, m12: float, m21: float, m22: float, f1: float,
             f2: float, fy0: float, fy1: float, sr: int, bslip: float,
             extra: float) -> tuple[float, float, float, float, float]:
    """Both elements slipping: rolling couple sr * (s * Fy + extra), Fy linear in theta1''.

    Moving the Fy term to the left gives a non-symmetric 2x2 system, solved by Cramer's rule.
    Returns (theta1'', theta2'', rolling couple, brake couple, rolling limit).
    """
    s = c.s
    a21 = m21 + sr * s * fy1
    b1 = f1 + bslip
    b2 = f2 - bslip - sr * (s * fy0 + extra)
    det = m11 * m22 - m12 * a21
    a1 = (b1 * m22 - m12 * b2) / det
    limit = s * (fy0 + fy1 * a1) + extra
    return a1, (m11 * b2 - a21 * b1) / det, sr * limit, bslip, limit


def wheel_stuck(c: Coefficients, m11: float, m21: float, f1: float, f2: float, fy0: float,
                fy1: float, bslip: float,
                extra: float) -> tuple[float, float, float, float, float]:
    """Wheel stuck (theta2'' = 0): the rolling couple is the reaction (same returns)."""
    a1 = (f1 + bslip) / m11
    return a1, 0.0, f2 - bslip - m21 * a1, bslip, c.s * (fy0 + fy1 * a1) + extra


def brake_stuck(c: Coefficients, m11: float, m12: float, m21: float, m22: float, f1: float,
                f2: float, fy0: float, fy1: float, sr: int,
                extra: float) -> tuple[float, float, float, float, float]:
    """Relative element stuck: frame and wheel accelerate together; the sum of rows drops B."""
    s = c.s
    # (m12 + m21 is 2 * m12 exactly where they are equal: the rolling case's rounding.)
    a = (f1 + f2 - sr * (s * fy0 + extra)) / (m11 + (m12 + m21) + m22 + sr * s * fy1)
    limit = s * (fy0 + fy1 * a) + extra
    return a, a, sr * limit, (m11 + m12) * a - f1, limit


def both_stuck(c: Coefficients, f1: float, f2: float, fy0: float,
               extra: float) -> tuple[float, float, float, float, float]:
    """Both stuck: at rest relative to the ground; two reactions."""
    return 0.0, 0.0, f1 + f2, -f1, c.s * fy0 + extra


def engine_couple(c: Coefficients, x: Sequence[float], ce: float, mode: Mode) -> float:
    """Return the engine couple Ce [N m] that acts in ``mode`` (not HOLD: a reaction there)."""
    se = mode[2]
    if se == FREE:
        return ce
    side = mode[1] if c.full else mode[0]
    if side == 0:
        side = 1 if c.full or ce >= 0.0 else -1
    w = abs(engine_speed(c, x))
    value = piece_value(c, se * side > 0, abs(se), w)
    return value if se > 0 else -value


def held(c: Coefficients, x: State, cb: float, mode: Mode) -> tuple[
        float, float, float, float, float, float, float, float, float, float]:
    """Engine speed held at max_engine_speed: the engine couple is the reaction.

    Full variant: theta1'' = theta2'' (the relative rotation is constant), the brake slipping;
    paper variants: theta2'' = 0. Returns :func:`solve`'s values.
    """
    sr, sb, sc = mode[0], mode[1], mode[3]
    x0 = x1 = y0 = y1 = 0.0
    if sc == ROLLING:
        m12, m21, f1, f2, fy0, fy1, _, _ = terms(c, x[0], x[2], x[3], 0.0)
        m11, m22 = c.m11, c.m22
    else:
        m11, m12, m21, m22, f1, f2, fy0, fy1, x0, x1, y0, y1 = loose_terms(c, x, 0.0, sc)
    if c.full:
        bslip = cb * sb if cb > 0.0 else 0.0
        if sr != 0:
            a, _, rr, reaction, limit = brake_stuck(c, m11, m12, m21, m22, f1, f2, fy0, fy1,
                                                    sr, 0.0)
        else:
            a, _, rr, reaction, limit = both_stuck(c, f1, f2, fy0, 0.0)
        # Frame: (m11 + m12) a = f1 - te + bslip, and the solver's reaction is bslip - te.
        te = bslip - reaction
        if c.lossy:
            couple = te / (c.ne * c.eta) if te * sb > 0.0 else te / (c.ne * c.inv_eta)
        else:
            couple = te / c.ne
        fy = fy0 + fy1 * a
        if sc == ROLLING:
            fx, _ = rolling_forces(c, x, a, a)
            return a, a, rr, bslip, limit, couple, 0.0, 0.0, fy, fx
        return (a, a, rr, bslip, limit, couple, x0 + x1 * a - c.R * a, y0 + y1 * a, fy,
                _loose_fx(c, sc, fy))
    # Wheel: m21 a1 = f2 + te - rr with the rolling element slipping (sr != 0 at speed).
    a1, _, needed, _, limit = wheel_stuck(c, m11, m21, f1, f2, fy0, fy1, 0.0, cb)
    rr = sr * limit
    fx = rolling_forces(c, x, a1, 0.0)[0]
    return a1, 0.0, rr, 0.0, limit, (rr - needed) / c.ne, 0.0, 0.0, fy0 + fy1 * a1, fx


def solve(c: Coefficients, x: State, ce: float, cb: float, mode: Mode) -> tuple[
        float, float, float, float, float, float, float, float, float, float]:
    """Accelerations, couples and forces in a given mode (no validation; internal use).

    ``ce`` is the requested engine couple and ``cb`` the brake couple after its clamp [N m].
    Returns (theta1_ddot, theta2_ddot, rolling_couple, brake_couple, rolling_limit,
    engine_couple, slip_acceleration, clearance_acceleration, fy, fx), the couples with the signs
    documented on :class:`Evaluation`. For a stuck element the couple is the reaction that
    keeps its velocity constant; ``rolling_limit`` is the largest rolling couple at this
    instant, s * Fy (plus Cb in the paper variants); ``engine_couple`` is the engine's couple
    Ce after its envelope (in HOLD, the reaction); the slip and clearance accelerations
    [m/s^2] are 0 while rolling; ``fy`` and ``fx`` [N] are the normal and the tangential force
    of the road on the tyre (0 in flight).
    """
    se = mode[2]
    if se == HOLD:
        return held(c, x, cb, mode)
    if se == FREE and not c.lossy:
        couple = ce
        te = c.ne * ce
    else:
        couple = engine_couple(c, x, ce, mode)
        te = transmitted(c, couple, engine_side(c, mode, couple))
    sr, bslip, extra, sb = relative_couples(c, ce, cb, mode)
    a1, a2, rr, brake, limit, udd, zdd, fy, fx = accelerations(c, x, te, sr, bslip, extra, sb,
                                                               mode[3])
    return a1, a2, rr, brake, limit, couple, udd, zdd, fy, fx


def relative_couples(c: Coefficients, ce: float, cb: float,
                     mode: Mode) -> tuple[int, float, float, int]:
    """Return what the solvers need of the brake in ``mode``: (sr, bslip, extra, sb).

    ``bslip`` [N m] is the slipping brake couple on the frame (0 when stuck: the reaction is
    solved for), ``extra`` [N m] the brake merged into the rolling element (paper variants),
    ``sb`` the relative element's mode as the solvers take it (1 where there is none).
    """
    sr, sb = mode[0], mode[1]
    if c.full:
        if sb != 0 or relative_on(c, ce, cb):
            return sr, cb * sb, 0.0, sb  # 0 when stuck; the reaction is solved for below
        return sr, 0.0, 0.0, 1  # no relative element
    # Paper variants: the brake is merged into the wheel couple (extra limit cb).
    return sr, 0.0, cb, 1


def solved(c: Coefficients, m11: float, m12: float, m21: float, m22: float, f1: float,
           f2: float, fy0: float, fy1: float, sr: int, bslip: float, extra: float,
           sb: int) -> tuple[float, float, float, float, float]:
    """Solve the system for the rolling and relative modes ``sr`` and ``sb``."""
    if sr != 0 and sb != 0:
        return slipping(c, m11, m12, m21, m22, f1, f2, fy0, fy1, sr, bslip, extra)
    if sb != 0:
        return wheel_stuck(c, m11, m21, f1, f2, fy0, fy1, bslip, extra)
    if sr != 0:
        return brake_stuck(c, m11, m12, m21, m22, f1, f2, fy0, fy1, sr, extra)
    return both_stuck(c, f1, f2, fy0, extra)


def _loose_fx(c: Coefficients, sc: int, fy: float) -> float:
    """Return the road's tangential force on a sliding (``sc`` +1 or -1) or flying tyre [N]."""
    return 0.0 if sc == FLIGHT else -c.mu_k * sc * fy


def accelerations(c: Coefficients, x: State, te: float, sr: int, bslip: float, extra: float,
                  sb: int, sc: int) -> tuple[float, float, float, float, float, float, float,
                                             float, float]:
    """:func:`solve` for a known drivetrain couple ``te`` on the wheel [N m] (not HOLD).

    ``sr``, ``bslip``, ``extra``, ``sb``: :func:`relative_couples`; ``sc`` the contact mode.
    Returns (theta1_ddot, theta2_ddot, rolling_couple, brake_couple, rolling_limit,
    slip_acceleration, clearance_acceleration, fy, fx).
    """
    if sc == ROLLING:
        m12, m21, f1, f2, fy0, fy1, sphi, cphi = terms(c, x[0], x[2], x[3], te)
        a1, a2, rr, brake, limit = solved(c, c.m11, m12, m21, c.m22, f1, f2, fy0, fy1, sr,
                                          bslip, extra, sb)
        # rolling_forces' Fx, from the same sine and cosine (the same expression, bit for bit).
        w1 = x[2]
        v = c.R * x[3]
        fx = (c.mass * c.R * a2 - c.mrho * (sphi * a1 + cphi * w1 * w1) + c.drag * v * abs(v)
              + c.slope_force)
        return a1, a2, rr, brake, limit, 0.0, 0.0, fy0 + fy1 * a1, fx
    m11, m12, m21, m22, f1, f2, fy0, fy1, x0, x1, y0, y1 = loose_terms(c, x, te, sc)
    a1, a2, rr, brake, limit = solved(c, m11, m12, m21, m22, f1, f2, fy0, fy1, sr, bslip,
                                      extra, sb)
    fy = fy0 + fy1 * a1
    return (a1, a2, rr, brake, limit, x0 + x1 * a1 - c.R * a2, y0 + y1 * a1, fy,
            _loose_fx(c, sc, fy))


def _candidate(k: int) -> int:
    """Return the k-th mode tried for an element at rest: stick, +slip, -slip."""
    return 0 if k == 0 else (1 if k == 1 else -1)


def engine_inside(c: Coefficients, x: State, ce: float) -> bool:
    """Whether request ``ce`` is inside every bound of the envelope at ``x`` (a shortcut).

    True without limits or without a request, or when ``|ce|`` is below every torque bound,
    the engine speed below the rev limiter's band and their product below every power bound
    (the table's couples count among the torque bounds). mode_at and guard inline this test.
    """
    if not c.limited or ce == 0.0:
        return True
    a = abs(ce)
    w = abs(c.ne * (x[3] - x[2]) if c.full else c.ne * x[3])
    return a < c.tsafe and w < c.wsafe and w * a < c.psafe


def engine_mode(c: Coefficients, x: State, ce: float, sr: int, sb: int) -> tuple[int, int]:
    """Return the engine's mode for rolling and relative modes ``sr``, ``sb`` and alternatives.

    Away from the rev limiter the mode follows from the envelope at the state (the second
    value is 0). At the limit with a drive request, three modes are possible and the caller
    tries them in turn: HOLD, the mode just below the limit, CUT (the second value is 3).
    """
    if engine_inside(c, x, ce):
        return FREE, 0  # inside every bound (the usual case)
    w = abs(c.ne * (x[3] - x[2]) if c.full else c.ne * x[3])
    side = sb if c.full else sr
    if side == 0:
        # Frame and wheel stuck together: the nominal couple is that of forward rotation.
        side = 1 if c.full or ce > 0.0 else -1
    drive = ce * side > 0.0
    if drive and w >= c.wmax * (1.0 - REV_TOL):
        if w <= c.wmax * (1.0 + REV_TOL):
            return HOLD, 3
        return (CUT if ce > 0.0 else -CUT), 0
    piece, limit = drive_piece(c, drive, w)
    if abs(ce) < limit:
        return FREE, 0
    return (piece if ce > 0.0 else -piece), 0


def _below(c: Coefficients, ce: float) -> int:
    """Return the engine mode just below max_engine_speed for a drive request ``ce``."""
    piece, limit = drive_piece(c, True, c.wmax)
    if abs(ce) < limit:
        return FREE
    return piece if ce > 0.0 else -piece


def _engine_candidate(c: Coefficients, ce: float, k: int) -> int:
    """Return the k-th engine mode tried at the rev limiter: HOLD, just below, CUT."""
    if k == 0:
        return HOLD
    if k == 1:
        return _below(c, ce)
    return CUT if ce > 0.0 else -CUT


def _engine_at(c: Coefficients, x: State, ce: float, cb: float, sr: int, sb: int,
               sc: int) -> int:
    """Return the engine mode, for rolling and relative modes ``sr`` and ``sb``, valid at ``x``."""
    se, alternatives = engine_mode(c, x, ce, sr, sb)
    for k in range(alternatives):
        se = _engine_candidate(c, ce, k)
        if mode_consistent(c, x, ce, cb, (sr, sb, se, sc)):
            return se
    return se


def _first_consistent(c: Coefficients, x: State, ce: float, cb: float, sr: int,
                      sb: int, sc: int) -> tuple[bool, int]:
    """(found, engine mode): the first engine mode consistent with ``sr``, ``sb``, ``sc``."""
    if engine_inside(c, x, ce):
        return mode_consistent(c, x, ce, cb, (sr, sb, FREE, sc)), FREE
    se, alternatives = engine_mode(c, x, ce, sr, sb)
    if alternatives == 0:
        return mode_consistent(c, x, ce, cb, (sr, sb, se, sc)), se
    for k in range(alternatives):
        se = _engine_candidate(c, ce, k)
        if mode_consistent(c, x, ce, cb, (sr, sb, se, sc)):
            return True, se
    return False, HOLD


def contact_of(c: Coefficients, x: State) -> int:
    """Return the contact mode that the state implies (its velocities, as for the elements).

    Flight while the tyre is above the road or leaving it; sliding while the slip speed is not
    zero; otherwise rolling, which :func:`mode_decided` checks against the friction cone.
    """
    if not c.contact:
        return ROLLING
    if x[6] > 0.0 or x[7] > 0.0:
        return FLIGHT
    u = x[5]
    if u > 0.0:
        return 1
    if u < 0.0:
        return -1
    return ROLLING


def mode_at(c: Coefficients, x: State, ce: float, cb: float) -> Mode:
    """Return the mode at a state: slipping where an element moves, else stick or slip.

    For an element at rest (its velocity exactly zero; the engine: at max_engine_speed) the
    first consistent choice among stick, +slip and -slip is taken (the engine: hold, below,
    above): stick when the reaction it needs is within its limits, otherwise slip in the
    direction the other forces drive it. The contact mode is the one the state implies
    (:func:`contact_of`); :func:`mode_decided` also checks it.
    """
    return mode_with(c, x, ce, cb, contact_of(c, x))


def mode_with(c: Coefficients, x: State, ce: float, cb: float, sc: int) -> Mode:
    """:func:`mode_at` for a given contact mode ``sc``."""
    w1, w2 = x[2], x[3]
    sr0 = 1 if w2 > 0.0 else -1
    sb0 = 1 if w2 > w1 else -1
    rel_on = w2 == w1 and relative_on(c, ce, cb)
    if w2 != 0.0 and not rel_on:
        # Fast path (the usual case, every step): both elements are moving.
        if not c.limited or ce == 0.0:
            return sr0, sb0, FREE, sc
        a = abs(ce)
        w = abs(c.ne * (w2 - w1) if c.full else c.ne * w2)
        if a < c.tsafe and w < c.wsafe and w * a < c.psafe:
            return sr0, sb0, FREE, sc  # engine_inside, inlined: this runs at every step
        se, alternatives = engine_mode(c, x, ce, sr0, sb0)
        if alternatives == 0:
            return sr0, sb0, se, sc
        return sr0, sb0, _engine_at(c, x, ce, cb, sr0, sb0, sc), sc
    rolling_on = (c.s > 0.0 or (not c.full and cb > 0.0)) and sc != FLIGHT
    if not rolling_on and w2 == 0.0:
        sr0 = 1  # no rolling couple at all: its sign is irrelevant
    rest_r = rolling_on and w2 == 0.0
    rest_b = rel_on
    if not (rest_r or rest_b):
        return sr0, sb0, _engine_at(c, x, ce, cb, sr0, sb0, sc), sc
    for i in range(3 if rest_r else 1):
        sr = _candidate(i) if rest_r else sr0
        for j in range(3 if rest_b else 1):
            sb = _candidate(j) if rest_b else sb0
            found, se = _first_consistent(c, x, ce, cb, sr, sb, sc)
            if found:
                return sr, sb, se, sc
    # Unreachable for physical parameters (or a contact mode that does not hold): stick
    # preferred.
    sr, sb = (0 if rest_r else sr0), (0 if rest_b else sb0)
    return sr, sb, _engine_at(c, x, ce, cb, sr, sb, sc), sc


def _contact_candidate(k: int) -> int:
    """Return the k-th contact mode tried for a tyre on the road: roll, slide -, slide +, fly."""
    if k == 0:
        return ROLLING
    if k == 1:
        return -1
    if k == 2:
        return 1
    return FLIGHT


def mode_decided(c: Coefficients, x: State, ce: float, cb: float) -> Mode:
    """:func:`mode_at` with the contact mode checked: the first consistent one is taken.

    A tyre on the road with zero slip speed rolls if the friction it needs lies within
    mu_s * Fy, otherwise it slides in the direction the forces drive it, or leaves the road
    if Fy would be negative; a sliding tyre stays on the road while Fy >= 0. Called at the
    start of a step whose input changed and after every event.
    """
    mode = mode_at(c, x, ce, cb)
    sc0 = mode[3]
    if not c.contact or (sc0 == FLIGHT and (x[6] > 0.0 or x[7] > 0.0)):
        return mode
    if mode_consistent(c, x, ce, cb, mode):
        return mode
    for k in range(4):
        sc = _contact_candidate(k)
        if sc == sc0 or (sc0 != ROLLING and sc != FLIGHT):
            continue  # a sliding tyre can only leave the road
        m = mode_with(c, x, ce, cb, sc)
        if mode_consistent(c, x, ce, cb, m):
            return m
    # No consistent mode. Just past a located contact event, the contact's own condition is
    # violated by a hair (Fy = -6e-14 N, say) and the other modes' conditions, accelerations
    # from rest of order 1e-16 m/s^2, can all fail by rounding: leave the contact as its
    # forces say (Fy < 0: flight; beyond the friction cone: slide against the friction that
    # rolling needs). Otherwise (degenerate): the state's own mode.
    fy, fx = solve(c, x, ce, cb, mode)[8:]
    if sc0 == ROLLING:
        if fy < 0.0:
            return mode_with(c, x, ce, cb, FLIGHT)
        if c.mu_s * fy - abs(fx) < 0.0:
            return mode_with(c, x, ce, cb, -1 if fx > 0.0 else 1)
    elif sc0 != FLIGHT and fy < 0.0:
        return mode_with(c, x, ce, cb, FLIGHT)
    return mode


def mode_consistent(c: Coefficients, x: State, ce: float, cb: float, mode: Mode) -> bool:
    """Return True if ``mode`` is consistent at ``x``.

    Consistent: stuck reactions within their limits, elements slipping from rest
    accelerating in their slip direction, the contact within its conditions.
    """
    a1, a2, rr, brake, limit, couple, udd, zdd, fy, fx = solve(c, x, ce, cb, mode)
    return guard(c, x, ce, cb, mode, a1, a2, rr, brake, limit, couple, udd, zdd, fy,
                 fx) >= 0.0


def relative_window(c: Coefficients, ce: float, cb: float) -> tuple[float, float]:
    """Bounds [N m] of the stuck relative element's reaction (the ``brake_couple``).

    The drivetrain's couple is taken at its forward value te+ (:func:`solve`); turning back,
    it would be te-. The pair sticks while the reaction lies in [te+ - te- - Cb, Cb].
    """
    rest = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    plus = engine_couple(c, rest, ce, (0, 1, engine_mode(c, rest, ce, 0, 1)[0], ROLLING))
    minus = engine_couple(c, rest, ce, (0, -1, engine_mode(c, rest, ce, 0, -1)[0], ROLLING))
    return (transmitted(c, plus, 1) - transmitted(c, minus, -1)) - cb, cb


def engine_margin(c: Coefficients, x: State, ce: float, mode: Mode, a1: float, a2: float,
                  couple: float) -> float:
    """Smallest margin of the engine mode's validity conditions (>= 0: still valid).

    (:func:`guard` calls it where :func:`engine_inside` does not already settle FREE.)
    """
    se = mode[2]
    if not c.limited or ce == 0.0:
        return math.inf
    side = mode[1] if c.full else mode[0]
    if side == 0:
        return math.inf  # at zero engine speed: the stuck element's window holds the couple
    w = abs(c.ne * (x[3] - x[2]) if c.full else c.ne * x[3])
    if se == HOLD:
        sc = side * couple
        return min(sc, min(abs(ce), c.dlim) - sc)
    accel = c.ne * ((a2 - a1) if c.full else a2) * side  # d|omega|/dt
    tol = REV_TOL * c.wmax
    piece = abs(se)
    if piece == CUT:
        d = w - c.wmax
        return d if abs(d) > tol else accel
    if se == FREE:
        drive = ce * side > 0.0
        margin = (drive_bound(c, w) if drive else braking_bound(c, w)) - abs(ce)
    else:
        drive = se * side > 0
        value = piece_value(c, drive, piece, w)
        margin = piece_margin(c, drive, piece, w, value)
        if piece == POWER or CURVE < piece < CURVE + CURVE_POINTS:
            # Still beyond the bound. (A piece of constant value, the torque limit or a flat
            # end of the table, gives a constant margin that the mode's choice made >= 0: left
            # out, so that a request beyond the bound and one on it locate events alike.)
            margin = min(margin, abs(ce) - value)
    if drive:
        d = c.wmax - w
        margin = min(margin, d if abs(d) > tol else -accel)
    return margin


def guard(c: Coefficients, x: State, ce: float, cb: float, mode: Mode, a1: float, a2: float,
          rr: float, brake: float, rolling_limit: float, couple: float, udd: float,
          zdd: float, fy: float, fx: float) -> float:
    """Smallest margin of the mode's validity conditions at ``x`` (>= 0: still valid).

    Slipping element: its velocity times the slip sign (or, at rest, its acceleration).
    Stuck element: the distance of its reaction to the nearer end of its window. Engine:
    :func:`engine_margin`. Contact: rolling, mu_s * Fy - |Fx| [N]; sliding, the slip speed
    times its sign and Fy; flight, the clearance (or its rate, or its acceleration, at 0).
    """
    sr, sb, se, sc = mode
    margin = math.inf
    if c.contact:
        if sc == ROLLING:
            margin = c.mu_s * fy - abs(fx)
        elif sc == FLIGHT:
            z = x[6]
            margin = z if z != 0.0 else (x[7] if x[7] != 0.0 else zdd)
        else:
            u = x[5]
            margin = min(sc * (u if u != 0.0 else udd), fy)
    if (c.s > 0.0 or (not c.full and cb > 0.0)) and sc != FLIGHT:  # a rolling element
        if sr == 0:
            margin = min(margin, rolling_limit - abs(rr))
        else:
            margin = min(margin, sr * (x[3] if x[3] != 0.0 else a2))
    # A relative element (the flag ``jump`` spares the call where there can be none).
    if c.full and (sb == 0 or cb > 0.0 or (c.jump and ce != 0.0 and (
            c.lossy or relative_on(c, ce, cb)))):
        if sb == 0:
            if cb > 0.0 and not c.lossy and (not c.limited or c.bzero == c.dzero):
                margin = min(margin, cb - abs(brake))
            else:
                lo, hi = relative_window(c, ce, cb)
                margin = min(margin, brake - lo, hi - brake)
        else:
            ub = x[3] - x[2]
            margin = min(margin, sb * (ub if ub != 0.0 else a2 - a1))
    if c.limited and ce != 0.0:
        if se == FREE:
            a = abs(ce)
            w = abs(c.ne * (x[3] - x[2]) if c.full else c.ne * x[3])
            if a < c.tsafe and w < c.wsafe and w * a < c.psafe:
                # engine_inside, inlined (this runs at the end of every step): inside every
                # bound, a positive margin (the exact one where it matters).
                return min(margin, c.wsafe - w)
        margin = min(margin, engine_margin(c, x, ce, mode, a1, a2, couple))
    return margin

