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
    m12 * theta1_ddot + m22 * theta2_ddot = f2 - C_rr

where f1, f2 hold gravity, velocity products, the engine, the bearing, the brake and drag, and
C_rr is the rolling-resistance couple on the wheel. Two Coulomb-like elements are handled
exactly (stick or slip, never a smoothed sign): rolling resistance (velocity theta2_dot, limit
s * Fy) and the brake (velocity theta2_dot - theta1_dot, limit Cb). ``docs/model.md`` derives
every term; the test suite re-derives them with sympy.

Variants:

* ``"full"``: complete model. Drivetrain rotors spin relative to the frame; the engine couple
  reacts on the frame; Crr = s * Fy with the instantaneous normal force Fy, solved together
  with the accelerations; brake and bearing damping act between frame and wheel.
* ``"paper"``: exactly the paper's T (eq. 14, M = M1 + M2 at the system CoG distance rho) and
  work (eq. 17: engine couple on the wheel only, Crr = s * M * g), plus drag (eq. 25). The
  paper has no brake and no bearing; in this variant the brake acts, in the paper's own manner,
  on the wheel only (merged with rolling resistance), and bearing damping is ignored.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math
from typing import Literal, NamedTuple

from .errors import InputError
from .params import MonowheelParams

__all__ = ['VARIANTS', 'Coefficients', 'Evaluation', 'Mode', 'MonowheelModel', 'State', 'Variant']

Variant = Literal['full', 'paper']
VARIANTS: tuple[Variant, ...] = ('full', 'paper')

#: (theta1, theta2, theta1_dot, theta2_dot) in rad and rad/s.
State = tuple[float, float, float, float]

#: Contact mode of the two Coulomb elements: (rolling, brake), each +1 or -1 (slipping in that
#: direction: the couple opposes it) or 0 (stuck: the couple is a reaction within its limit).
Mode = tuple[int, int]


@dataclass(frozen=True)
class Evaluation:
    """Everything the model knows at one state and input (SI units, signs as documented).

    ``rolling_couple`` is the rolling-resistance couple of the ground on the wheel, positive
    when it opposes forward rolling (its generalised force on theta2 is ``-rolling_couple``).
    ``brake_couple`` is the couple of the brake on the frame (the wheel gets the opposite); it
    is positive when the wheel turns forward relative to the frame. ``fx`` is the tangential
    force of the ground on the tyre (positive forward), ``fy`` the normal force (positive up).
    The powers are those of each agent on the system, in W (dissipation is negative).
    """

    theta1_ddot: float
    theta2_ddot: float
    fx: float
    fy: float
    rolling_couple: float
    brake_couple: float
    mode: Mode
    engine_power: float
    brake_power: float
    damping_power: float
    rolling_power: float
    drag_power: float

    @property
    def total_power(self) -> float:
        """Sum of all powers: the rate of change of :meth:`MonowheelModel.energy` [W]."""
        return (self.engine_power + self.brake_power + self.damping_power
                + self.rolling_power + self.drag_power)


class MonowheelModel:
    """The monowheel's dynamics for one vehicle and one variant.

    The model is immutable: it precomputes the constant coefficients of the mass matrix and
    force terms from ``params``. Build a new model for new parameters.
    """

    def __init__(self, params: MonowheelParams | None = None, variant: Variant = 'full') -> None:
        """Create the model; ``variant`` is ``"full"`` (default) or ``"paper"``."""
        if variant not in VARIANTS:
            msg = f'variant: must be one of {", ".join(VARIANTS)}, got {variant!r}'
            raise ValueError(msg)
        p = params if params is not None else MonowheelParams()
        self.params = p
        self.variant: Variant = variant
        full = variant == 'full'
        R, M1, M2 = p.wheel_radius, p.body_mass, p.wheel_mass
        rho1, g = p.body_cog_distance, p.gravity
        n3, ne = p.pinion_ratio, p.engine_ratio
        J3, Je = p.pinion_inertia, p.engine_inertia
        s, kS = p.rolling_resistance_length, p.air_drag_coefficient
        if full:
            # T = 1/2 M2 (R th2')^2 + 1/2 J2 th2'^2 + 1/2 M1 |v_G1|^2 + 1/2 J1 th1'^2
            #   + 1/2 J3 (th1' + n3 (th2' - th1'))^2 + 1/2 Je (th1' + ne (th2' - th1'))^2
            m11 = M1 * rho1**2 + p.body_inertia + J3 * (1 - n3) ** 2 + Je * (1 - ne) ** 2
            m12c = J3 * n3 * (1 - n3) + Je * ne * (1 - ne)
            m22 = (M1 + M2) * R**2 + p.wheel_inertia + J3 * n3**2 + Je * ne**2
            mrho = M1 * rho1  # first moment of the moving-CoG mass about O
            mass = M1 + M2
            damping = p.bearing_damping
        else:
            # Paper eq. (14): the whole mass M at the system CoG distance rho, rotors on the wheel.
            mass = M1 + M2
            rho = p.system_cog_distance
            m11 = mass * rho**2 + p.body_inertia
            m12c = 0.0
            m22 = mass * R**2 + p.wheel_inertia + J3 * n3**2 + Je * ne**2
            mrho = mass * rho  # = M1 * rho1
            damping = 0.0
        #: The coefficients of the equations (see :class:`Coefficients`).
        self.c = Coefficients(
            full=full, alpha=p.body_cog_angle, R=R, ne=ne, s=s, drag=kS, m11=m11, m12c=m12c,
            m22=m22, mrho=mrho, mass=mass, damping=damping,
            m12s=mrho * R,  # m12 = m12c - mrho * R * sin(phi)
            gravity_moment=mrho * g,  # f1 gravity term; V = mrho * g * (1 - sin(phi)) >= 0
            weight=mass * g)

    # ------------------------------------------------------------------ public API

    def engine_speed(self, state: Sequence[float]) -> float:
        """Engine shaft speed relative to the frame, ne * (theta2_dot - theta1_dot) [rad/s].

        In the paper variant the rotors are geared to the wheel alone: ne * theta2_dot.
        """
        return engine_speed(self.c, state)

    def accelerations(self, state: Sequence[float], engine_torque: float,
                      brake_torque: float = 0.0) -> tuple[float, float]:
        """Return (theta1_ddot, theta2_ddot) in rad/s^2 for couples Ce (N m) and Cb >= 0 (N m).

        Raises :class:`~monowheel_sim.model.errors.InputError` for a non-finite state or input.
        """
        x = self.check_state(state)
        ce, cb = self.check_inputs(engine_torque, brake_torque)
        mode = self.mode_at(x, ce, cb)
        a1, a2, _, _, _ = self.solve(x, ce, cb, mode)
        return a1, a2

    def contact_forces(self, state: Sequence[float], engine_torque: float,
                       brake_torque: float = 0.0) -> tuple[float, float]:
        """Return (Fx, Fy) in N: ground on tyre, tangential (forward +) and normal (up +)."""
        e = self.evaluate(state, engine_torque, brake_torque)
        return e.fx, e.fy

    def evaluate(self, state: Sequence[float], engine_torque: float,
                 brake_torque: float = 0.0) -> Evaluation:
        """Return accelerations, contact forces, couples and powers at one state and input."""
        x = self.check_state(state)
        ce, cb = self.check_inputs(engine_torque, brake_torque)
        mode = self.mode_at(x, ce, cb)
        a1, a2, rr, brake, _ = self.solve(x, ce, cb, mode)
        w1, w2 = x[2], x[3]
        fx, fy = self._contact(x, a1, a2)
        rel = w2 - w1
        if self.c.full:
            engine_power = ce * self.c.ne * rel
            brake_power = -brake * rel
            damping_power = -self.c.damping * rel * rel
            rolling_power = -rr * w2
        else:
            # Paper variant: brake and rolling resistance are one wheel couple; split it back.
            engine_power = ce * self.c.ne * w2
            # (At rest the split is indeterminate but the powers are zero anyway.)
            brake_share = math.copysign(min(cb, abs(rr)), rr)
            brake_power = -brake_share * w2
            damping_power = 0.0
            rr -= brake_share
            rolling_power = -rr * w2
            brake = brake_share
        v = self.c.R * w2
        drag_power = -self.c.drag * abs(v) ** 3
        return Evaluation(a1, a2, fx, fy, rr, brake, mode, engine_power, brake_power,
                          damping_power, rolling_power, drag_power)

    def step(self, state: Sequence[float], engine_torque: float, brake_torque: float,
             dt: float) -> State:
        """Advance ``state`` by ``dt`` s with the couples held (classical RK4, exact stick/slip).

        See :func:`monowheel_sim.model.integrator.step`.
        """
        from .integrator import step  # at call time: no import cycle with the integrator

        return step(self, state, engine_torque, brake_torque, dt)

    def energy(self, state: Sequence[float]) -> float:
        """Kinetic plus potential energy [J]; potential is zero with the CoG at its lowest."""
        th1, _, w1, w2 = self.check_state(state)
        phi = self.c.alpha + th1
        m12 = self.c.m12c - self.c.m12s * math.sin(phi)
        kinetic = 0.5 * (self.c.m11 * w1 * w1 + 2.0 * m12 * w1 * w2 + self.c.m22 * w2 * w2)
        return kinetic + self.c.gravity_moment * (1.0 - math.sin(phi))

    def normal_force(self, state: Sequence[float], theta1_ddot: float) -> float:
        """Return the normal force Fy [N] for a frame acceleration (vertical momentum balance)."""
        phi = self.c.alpha + state[0]
        w1 = state[2]
        c = self.c
        return c.weight + c.mrho * (math.sin(phi) * w1 * w1 - math.cos(phi) * theta1_ddot)

    # ------------------------------------------------------------------ validation

    @staticmethod
    def check_state(state: Sequence[float]) -> State:
        """Return the state as a tuple of 4 floats or raise :class:`InputError`."""
        try:
            a, b, c, d = state
            th1, th2, w1, w2 = float(a), float(b), float(c), float(d)
        except (TypeError, ValueError) as exc:
            msg = (f'state: must be 4 numbers (theta1, theta2, theta1_dot, theta2_dot), '
                   f'got {state!r}')
            raise InputError(msg) from exc
        if not (math.isfinite(th1) and math.isfinite(th2)
                and math.isfinite(w1) and math.isfinite(w2)):
            msg = f'state: must be finite, got {(th1, th2, w1, w2)!r}'
            raise InputError(msg)
        return th1, th2, w1, w2

    @staticmethod
    def check_inputs(engine_torque: float, brake_torque: float) -> tuple[float, float]:
        """Return (Ce, Cb) as floats or raise :class:`InputError` (non-finite, or Cb < 0)."""
        if type(engine_torque) is not float or type(brake_torque) is not float or not (
                math.isfinite(engine_torque) and math.isfinite(brake_torque)):
            # Slow path only for unusual types or values (the check runs every step).
            for name, value in (('engine_torque', engine_torque),
                                ('brake_torque', brake_torque)):
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    msg = (f'{name}: must be a real number, got {type(value).__name__} '
                           f'{value!r}')
                    raise InputError(msg)
                if not math.isfinite(value):
                    msg = f'{name}: must be finite, got {value!r}'
                    raise InputError(msg)
        if brake_torque < 0.0:
            msg = f'brake_torque: must be >= 0 N m, got {brake_torque!r}'
            raise InputError(msg)
        return float(engine_torque), float(brake_torque)

    # ------------------------------------------------------------------ the equations

    def solve(self, x: State, ce: float, cb: float,
              mode: Mode) -> tuple[float, float, float, float, float]:
        """Accelerations and couples in a given contact mode (no validation; see :func:`solve`)."""
        return solve(self.c, x, ce, cb, mode)

    def mode_at(self, x: State, ce: float, cb: float) -> Mode:
        """Return the contact mode at a state (see :func:`mode_at`)."""
        return mode_at(self.c, x, ce, cb)

    def mode_consistent(self, x: State, ce: float, cb: float, mode: Mode) -> bool:
        """Return True if ``mode`` is consistent at ``x`` (see :func:`mode_consistent`)."""
        return mode_consistent(self.c, x, ce, cb, mode)

    def guard(self, x: State, cb: float, mode: Mode, a1: float, a2: float, rr: float,
              brake: float, rolling_limit: float) -> float:
        """Smallest margin of the mode's validity conditions at ``x`` (see :func:`guard`)."""
        return guard(self.c, x, cb, mode, a1, a2, rr, brake, rolling_limit)

    def _contact(self, x: State, a1: float, a2: float) -> tuple[float, float]:
        """Contact forces from the momentum of the whole system (moving-CoG mass mrho)."""
        th1, _, w1, w2 = x
        phi = self.c.alpha + th1
        sphi, cphi = math.sin(phi), math.cos(phi)
        v = self.c.R * w2
        # Horizontal: Fx - drag = M2 * xO'' + M1 * xG1''  (xO = R theta2, O at constant height).
        fx = (self.c.mass * self.c.R * a2 - self.c.mrho * (sphi * a1 + cphi * w1 * w1)
              + self.c.drag * v * abs(v))
        # Vertical: Fy - (M1 + M2) g = M1 * yG1''.
        fy = self.c.weight + self.c.mrho * (sphi * w1 * w1 - cphi * a1)
        return fx, fy


# ---------------------------------------------------------------------- the equations
# Plain functions of the coefficients ``c`` and floats, written once for two callers: the
# scalar model above (CPython) and the batch integrator (monowheel_sim.model.batch), which
# compiles these very functions with numba. Hence only floats, ints, tuples and math here;
# each function runs four or more times per RK4 step: locals over attribute look-ups, on purpose.


class Coefficients(NamedTuple):
    """Constant coefficients of one vehicle's equations of motion (SI units).

    Computed from the parameters by :class:`MonowheelModel` (``model.c``); every symbol is
    derived in ``docs/model.md``. The mass matrix is [[m11, m12], [m12, m22]] with
    m12 = m12c - m12s * sin(phi), phi = alpha + theta1.
    """

    full: bool  #: True for the "full" variant, False for "paper"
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
    weight: float  #: mass * g [N]


def terms(c: Coefficients, th1: float, w1: float, w2: float,
          ce: float) -> tuple[float, float, float, float, float]:
    """Return m12, f1, f2 (without brake and rolling resistance), Fy0 and Fy1.

    The normal force is Fy = Fy0 + Fy1 * theta1_ddot (linear in the frame acceleration).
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
    # Velocity product of Lagrange's equation for theta2: -d(m12)/dtheta1 * theta1_dot^2
    # (the theta1_dot * theta2_dot products cancel in both equations).
    # Air drag k*S*v|v| at the wheel centre, lever R about the axle's virtual displacement.
    f2 = m12s * cphi * w1 * w1 - c.drag * R * v * abs(v)
    torque = c.ne * ce
    if c.full:
        # Engine couple between frame and engine shaft: +ne*Ce on the wheel, the reaction on
        # the frame (which the paper omits).
        # Bearing damping, an internal couple: drags the frame along with the wheel.
        d = c.damping * (w2 - w1)
        mrho = c.mrho
        return (m12, f1 - torque + d, f2 + torque - d,
                c.weight + mrho * sphi * w1 * w1, -mrho * cphi)
    # Paper: engine couple on the wheel only; Crr = s * M * g, a constant normal force.
    return m12, f1, f2 + torque, c.weight, 0.0


def slipping(c: Coefficients, m12: float, f1: float, f2: float, fy0: float, fy1: float,
             sr: int, bslip: float, extra: float) -> tuple[float, float, float, float, float]:
    """Both elements slipping: rolling couple sr * (s * Fy + extra), Fy linear in theta1''.

    Moving the Fy term to the left gives a non-symmetric 2x2 system, solved by Cramer's rule.
    Returns (theta1'', theta2'', rolling couple, brake couple, rolling limit).
    """
    m11, m22, s = c.m11, c.m22, c.s
    a21 = m12 + sr * s * fy1
    b1 = f1 + bslip
    b2 = f2 - bslip - sr * (s * fy0 + extra)
    det = m11 * m22 - m12 * a21
    a1 = (b1 * m22 - m12 * b2) / det
    limit = s * (fy0 + fy1 * a1) + extra
    return a1, (m11 * b2 - a21 * b1) / det, sr * limit, bslip, limit


def wheel_stuck(c: Coefficients, m12: float, f1: float, f2: float, fy0: float, fy1: float,
                bslip: float, extra: float) -> tuple[float, float, float, float, float]:
    """Wheel stuck (theta2'' = 0): the rolling couple is the reaction (same returns)."""
    a1 = (f1 + bslip) / c.m11
    return a1, 0.0, f2 - bslip - m12 * a1, bslip, c.s * (fy0 + fy1 * a1) + extra


def brake_stuck(c: Coefficients, m12: float, f1: float, f2: float, fy0: float, fy1: float,
                sr: int, extra: float) -> tuple[float, float, float, float, float]:
    """Brake stuck: frame and wheel accelerate together; the sum of the rows drops B."""
    s = c.s
    a = (f1 + f2 - sr * (s * fy0 + extra)) / (c.m11 + 2.0 * m12 + c.m22 + sr * s * fy1)
    limit = s * (fy0 + fy1 * a) + extra
    return a, a, sr * limit, (c.m11 + m12) * a - f1, limit


def both_stuck(c: Coefficients, f1: float, f2: float, fy0: float,
               extra: float) -> tuple[float, float, float, float, float]:
    """Both stuck: at rest relative to the ground; two reactions."""
    return 0.0, 0.0, f1 + f2, -f1, c.s * fy0 + extra


def solve(c: Coefficients, x: State, ce: float, cb: float,
          mode: Mode) -> tuple[float, float, float, float, float]:
    """Accelerations and couples in a given contact mode (no validation; internal use).

    Returns (theta1_ddot, theta2_ddot, rolling_couple, brake_couple, rolling_limit), the
    couples with the signs documented on :class:`Evaluation`. For a stuck element the couple
    is the reaction that keeps its velocity constant; ``rolling_limit`` is the largest
    rolling couple at this instant, s * Fy (plus Cb in the paper variant).
    """
    m12, f1, f2, fy0, fy1 = terms(c, x[0], x[2], x[3], ce)
    sr, sb = mode
    if c.full:
        extra = 0.0
        if cb > 0.0:
            bslip = cb * sb  # 0 when stuck; the reaction is solved for below
        else:
            bslip, sb = 0.0, 1  # no brake element
    else:
        # Paper variant: the brake is merged into the wheel couple (extra limit cb).
        extra, bslip, sb = cb, 0.0, 1
    if sr != 0 and sb != 0:
        return slipping(c, m12, f1, f2, fy0, fy1, sr, bslip, extra)
    if sb != 0:
        return wheel_stuck(c, m12, f1, f2, fy0, fy1, bslip, extra)
    if sr != 0:
        return brake_stuck(c, m12, f1, f2, fy0, fy1, sr, extra)
    return both_stuck(c, f1, f2, fy0, extra)


def engine_speed(c: Coefficients, x: Sequence[float]) -> float:
    """Engine shaft speed relative to the frame [rad/s] (see MonowheelModel.engine_speed)."""
    if c.full:
        return c.ne * (x[3] - x[2])
    return c.ne * x[3]


def _candidate(k: int) -> int:
    """Return the k-th mode tried for an element at rest: stick, +slip, -slip."""
    return 0 if k == 0 else (1 if k == 1 else -1)


def mode_at(c: Coefficients, x: State, ce: float, cb: float) -> Mode:
    """Return the contact mode at a state: slipping where an element moves, else stick or slip.

    For an element at rest (its velocity exactly zero) the first consistent choice among
    stick, +slip and -slip is taken: stick when the reaction it needs is within its limit,
    otherwise slip in the direction the other forces drive it.
    """
    w1, w2 = x[2], x[3]
    brake_on = c.full and cb > 0.0
    sr0 = 1 if w2 > 0.0 else -1
    sb0 = 1 if w2 > w1 else -1
    if w2 != 0.0 and (w2 != w1 or not brake_on):
        return sr0, sb0  # fast path (the usual case, every step): both elements are moving
    rolling_on = c.s > 0.0 or (not c.full and cb > 0.0)
    if not rolling_on and w2 == 0.0:
        sr0 = 1  # no rolling couple at all: its sign is irrelevant
    rest_r = rolling_on and w2 == 0.0
    rest_b = brake_on and w2 == w1
    if not (rest_r or rest_b):
        return sr0, sb0
    for i in range(3 if rest_r else 1):
        sr = _candidate(i) if rest_r else sr0
        for j in range(3 if rest_b else 1):
            sb = _candidate(j) if rest_b else sb0
            if mode_consistent(c, x, ce, cb, (sr, sb)):
                return sr, sb
    # Unreachable for physical parameters: stick preferred.
    return (0 if rest_r else sr0), (0 if rest_b else sb0)


def mode_consistent(c: Coefficients, x: State, ce: float, cb: float, mode: Mode) -> bool:
    """Return True if ``mode`` is consistent at ``x``.

    Consistent: stuck reactions within their limits, elements slipping from rest
    accelerating in their slip direction.
    """
    a1, a2, rr, brake, limit = solve(c, x, ce, cb, mode)
    return guard(c, x, cb, mode, a1, a2, rr, brake, limit) >= 0.0


def guard(c: Coefficients, x: State, cb: float, mode: Mode, a1: float, a2: float, rr: float,
          brake: float, rolling_limit: float) -> float:
    """Smallest margin of the mode's validity conditions at ``x`` (>= 0: still valid).

    Slipping element: its velocity times the slip sign (or, at rest, its acceleration).
    Stuck element: its limit minus the magnitude of its reaction.
    """
    sr, sb = mode
    margin = math.inf
    if c.s > 0.0 or (not c.full and cb > 0.0):  # a rolling element
        if sr == 0:
            margin = min(margin, rolling_limit - abs(rr))
        else:
            margin = min(margin, sr * (x[3] if x[3] != 0.0 else a2))
    if c.full and cb > 0.0:  # a brake element
        if sb == 0:
            margin = min(margin, cb - abs(brake))
        else:
            ub = x[3] - x[2]
            margin = min(margin, sb * (ub if ub != 0.0 else a2 - a1))
    return margin

