# Copyright 2026 monowheel_sim developers
# SPDX-License-Identifier: Apache-2.0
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
from typing import Any, Literal

from . import integrator
from .errors import InputError
from .params import MonowheelParams

__all__ = ['VARIANTS', 'Evaluation', 'Mode', 'MonowheelModel', 'State', 'Variant']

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
        self._full = full
        self._alpha = p.body_cog_angle
        self._R = R
        self._ne = ne
        self._s = p.rolling_resistance_length
        self._kS = p.air_drag_coefficient
        if full:
            # T = 1/2 M2 (R th2')^2 + 1/2 J2 th2'^2 + 1/2 M1 |v_G1|^2 + 1/2 J1 th1'^2
            #   + 1/2 J3 (th1' + n3 (th2' - th1'))^2 + 1/2 Je (th1' + ne (th2' - th1'))^2
            self._m11 = M1 * rho1**2 + p.body_inertia + J3 * (1 - n3) ** 2 + Je * (1 - ne) ** 2
            self._m12c = J3 * n3 * (1 - n3) + Je * ne * (1 - ne)
            self._m22 = (M1 + M2) * R**2 + p.wheel_inertia + J3 * n3**2 + Je * ne**2
            self._mrho = M1 * rho1  # first moment of the moving-CoG mass about O
            self._mass = M1 + M2
            self._damping = p.bearing_damping
        else:
            # Paper eq. (14): the whole mass M at the system CoG distance rho, rotors on the wheel.
            M = M1 + M2
            rho = p.system_cog_distance
            self._m11 = M * rho**2 + p.body_inertia
            self._m12c = 0.0
            self._m22 = M * R**2 + p.wheel_inertia + J3 * n3**2 + Je * ne**2
            self._mrho = M * rho  # = M1 * rho1
            self._mass = M
            self._damping = 0.0
        self._m12s = self._mrho * R  # m12 = m12c - mrho * R * sin(phi)
        self._gravity_moment = self._mrho * g  # f1 gravity term = mrho * g * cos(phi)
        self._weight = self._mass * g
        self._energy_floor = self._mrho * g  # V = mrho * g * (1 - sin(phi)) >= 0

    # ------------------------------------------------------------------ public API

    def engine_speed(self, state: Sequence[float]) -> float:
        """Engine shaft speed relative to the frame, ne * (theta2_dot - theta1_dot) [rad/s].

        In the paper variant the rotors are geared to the wheel alone: ne * theta2_dot.
        """
        if self._full:
            return self._ne * (state[3] - state[2])
        return self._ne * state[3]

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
        if self._full:
            engine_power = ce * self._ne * rel
            brake_power = -brake * rel
            damping_power = -self._damping * rel * rel
            rolling_power = -rr * w2
        else:
            # Paper variant: brake and rolling resistance are one wheel couple; split it back.
            engine_power = ce * self._ne * w2
            # (At rest the split is indeterminate but the powers are zero anyway.)
            brake_share = math.copysign(min(cb, abs(rr)), rr)
            brake_power = -brake_share * w2
            damping_power = 0.0
            rr -= brake_share
            rolling_power = -rr * w2
            brake = brake_share
        v = self._R * w2
        drag_power = -self._kS * abs(v) ** 3
        return Evaluation(a1, a2, fx, fy, rr, brake, mode, engine_power, brake_power,
                          damping_power, rolling_power, drag_power)

    def step(self, state: Sequence[float], engine_torque: float, brake_torque: float,
             dt: float) -> State:
        """Advance ``state`` by ``dt`` s with the couples held (classical RK4, exact stick/slip).

        See :func:`monowheel_sim.model.integrator.step`.
        """
        return integrator.step(self, state, engine_torque, brake_torque, dt)

    def energy(self, state: Sequence[float]) -> float:
        """Kinetic plus potential energy [J]; potential is zero with the CoG at its lowest."""
        th1, _, w1, w2 = self.check_state(state)
        phi = self._alpha + th1
        m12 = self._m12c - self._m12s * math.sin(phi)
        kinetic = 0.5 * (self._m11 * w1 * w1 + 2.0 * m12 * w1 * w2 + self._m22 * w2 * w2)
        return kinetic + self._energy_floor * (1.0 - math.sin(phi))

    def normal_force(self, state: Sequence[float], theta1_ddot: float) -> float:
        """Return the normal force Fy [N] for a frame acceleration (vertical momentum balance)."""
        phi = self._alpha + state[0]
        w1 = state[2]
        return self._weight + self._mrho * (math.sin(phi) * w1 * w1 - math.cos(phi) * theta1_ddot)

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

    def _terms(self, x: State, ce: float) -> tuple[float, float, float, float, float]:
        """Return m12, f1, f2 (without brake and rolling resistance), Fy0 and Fy1 at ``x``."""
        return terms(self, x[0], x[2], x[3], ce, math.sin, math.cos)

    def solve(self, x: State, ce: float, cb: float,
              mode: Mode) -> tuple[float, float, float, float, float]:
        """Accelerations and couples in a given contact mode (no validation; internal use).

        Returns (theta1_ddot, theta2_ddot, rolling_couple, brake_couple, rolling_limit), the
        couples with the signs documented on :class:`Evaluation`. For a stuck element the couple
        is the reaction that keeps its velocity constant; ``rolling_limit`` is the largest
        rolling couple at this instant, s * Fy (plus Cb in the paper variant).
        """
        m12, f1, f2, fy0, fy1 = terms(self, x[0], x[2], x[3], ce, math.sin, math.cos)
        sr, sb = mode
        if self._full:
            extra = 0.0
            if cb > 0.0:
                bslip = cb * sb  # 0 when stuck; the reaction is solved for below
            else:
                bslip, sb = 0.0, 1  # no brake element
        else:
            # Paper variant: the brake is merged into the wheel couple (extra limit cb).
            extra, bslip, sb = cb, 0.0, 1
        if sr != 0 and sb != 0:
            return slipping(self, m12, f1, f2, fy0, fy1, sr, bslip, extra)
        if sb != 0:
            return wheel_stuck(self, m12, f1, f2, fy0, fy1, bslip, extra)
        if sr != 0:
            return brake_stuck(self, m12, f1, f2, fy0, fy1, sr, extra)
        return both_stuck(self, f1, f2, fy0, extra)

    def mode_at(self, x: State, ce: float, cb: float) -> Mode:
        """Return the contact mode at a state: slipping where an element moves, else stick or slip.

        For an element at rest (its velocity exactly zero) the first consistent choice among
        stick, +slip and -slip is taken: stick when the reaction it needs is within its limit,
        otherwise slip in the direction the other forces drive it.
        """
        w1, w2 = x[2], x[3]
        brake_on = self._full and cb > 0.0
        if w2 != 0.0 and (w2 != w1 or not brake_on):
            # Fast path (the usual case, every step): both elements are moving.
            return (1 if w2 > 0.0 else -1), (1 if w2 > w1 else -1)
        rolling_on = self._s > 0.0 or (not self._full and cb > 0.0)
        ur = w2
        ub = w2 - w1
        cand_r: tuple[int, ...] = (_sign(ur),) if ur != 0.0 or not rolling_on else (0, 1, -1)
        if not rolling_on and ur == 0.0:
            cand_r = (1,)  # no rolling couple at all: its sign is irrelevant
        cand_b: tuple[int, ...] = (_sign(ub),) if ub != 0.0 or not brake_on else (0, 1, -1)
        if len(cand_r) == 1 and len(cand_b) == 1:
            return cand_r[0], cand_b[0]
        for sr in cand_r:
            for sb in cand_b:
                if self.mode_consistent(x, ce, cb, (sr, sb)):
                    return sr, sb
        return cand_r[0], cand_b[0]  # unreachable for physical parameters; stick preferred

    def mode_consistent(self, x: State, ce: float, cb: float, mode: Mode) -> bool:
        """Return True if ``mode`` is consistent at ``x``.

        Consistent: stuck reactions within their limits, elements slipping from rest
        accelerating in their slip direction.
        """
        a1, a2, rr, brake, limit = self.solve(x, ce, cb, mode)
        return self.guard(x, cb, mode, a1, a2, rr, brake, limit) >= 0.0

    def guard(self, x: State, cb: float, mode: Mode, a1: float, a2: float, rr: float,
              brake: float, rolling_limit: float) -> float:
        """Smallest margin of the mode's validity conditions at ``x`` (>= 0: still valid).

        Slipping element: its velocity times the slip sign (or, at rest, its acceleration).
        Stuck element: its limit minus the magnitude of its reaction.
        """
        sr, sb = mode
        margin = math.inf
        rolling_on = self._s > 0.0 or (not self._full and cb > 0.0)
        if rolling_on:
            if sr == 0:
                margin = min(margin, rolling_limit - abs(rr))
            else:
                margin = min(margin, sr * (x[3] if x[3] != 0.0 else a2))
        if self._full and cb > 0.0:
            if sb == 0:
                margin = min(margin, cb - abs(brake))
            else:
                ub = x[3] - x[2]
                margin = min(margin, sb * (ub if ub != 0.0 else a2 - a1))
        return margin

    def _contact(self, x: State, a1: float, a2: float) -> tuple[float, float]:
        """Contact forces from the momentum of the whole system (moving-CoG mass mrho)."""
        th1, _, w1, w2 = x
        phi = self._alpha + th1
        sphi, cphi = math.sin(phi), math.cos(phi)
        v = self._R * w2
        # Horizontal: Fx - drag = M2 * xO'' + M1 * xG1''  (xO = R theta2, O at constant height).
        fx = (self._mass * self._R * a2 - self._mrho * (sphi * a1 + cphi * w1 * w1)
              + self._kS * v * abs(v))
        # Vertical: Fy - (M1 + M2) g = M1 * yG1''.
        fy = self._weight + self._mrho * (sphi * w1 * w1 - cphi * a1)
        return fx, fy


# ---------------------------------------------------------------------- the equations
# Written once, for floats (MonowheelModel, with math.sin/cos) and for numpy arrays of many
# vehicles (monowheel_sim.model.batch, with np.sin/cos): ``c`` is anything with the model's
# coefficient attributes (_alpha, _m11, ...), floats or arrays alike.


def terms(c: Any, th1: Any, w1: Any, w2: Any, ce: Any, sin: Any, cos: Any) -> tuple[Any, ...]:
    """Return m12, f1, f2 (without brake and rolling resistance), Fy0 and Fy1.

    The normal force is Fy = Fy0 + Fy1 * theta1_ddot (linear in the frame acceleration). This
    runs four times per RK4 step: locals instead of attribute look-ups, on purpose.
    """
    phi = c._alpha + th1
    sphi = sin(phi)
    cphi = cos(phi)
    m12s = c._m12s
    m12 = c._m12c - m12s * sphi
    R = c._R
    v = R * w2
    # Gravity on the inner body: -dV/dtheta1 with V = mrho * g * (1 - sin(phi)).
    f1 = c._gravity_moment * cphi
    # Velocity product of Lagrange's equation for theta2: -d(m12)/dtheta1 * theta1_dot^2
    # (the theta1_dot * theta2_dot products cancel in both equations).
    # Air drag k*S*v|v| at the wheel centre, lever R about the axle's virtual displacement.
    f2 = m12s * cphi * w1 * w1 - c._kS * R * v * abs(v)
    torque = c._ne * ce
    if c._full:
        # Engine couple between frame and engine shaft: +ne*Ce on the wheel, the reaction on
        # the frame (which the paper omits).
        # Bearing damping, an internal couple: drags the frame along with the wheel.
        d = c._damping * (w2 - w1)
        mrho = c._mrho
        return (m12, f1 - torque + d, f2 + torque - d,
                c._weight + mrho * sphi * w1 * w1, -mrho * cphi)
    # Paper: engine couple on the wheel only; Crr = s * M * g, a constant normal force.
    return m12, f1, f2 + torque, c._weight + 0.0 * f1, 0.0 * f1


def slipping(c: Any, m12: Any, f1: Any, f2: Any, fy0: Any, fy1: Any, sr: Any, bslip: Any,
             extra: Any) -> tuple[Any, ...]:
    """Both elements slipping: rolling couple sr * (s * Fy + extra), Fy linear in theta1''.

    Moving the Fy term to the left gives a non-symmetric 2x2 system, solved by Cramer's rule.
    Returns (theta1'', theta2'', rolling couple, brake couple, rolling limit).
    """
    m11, m22, s = c._m11, c._m22, c._s
    a21 = m12 + sr * s * fy1
    b1 = f1 + bslip
    b2 = f2 - bslip - sr * (s * fy0 + extra)
    det = m11 * m22 - m12 * a21
    a1 = (b1 * m22 - m12 * b2) / det
    limit = s * (fy0 + fy1 * a1) + extra
    return a1, (m11 * b2 - a21 * b1) / det, sr * limit, bslip, limit


def wheel_stuck(c: Any, m12: Any, f1: Any, f2: Any, fy0: Any, fy1: Any, bslip: Any,
                extra: Any) -> tuple[Any, ...]:
    """Wheel stuck (theta2'' = 0): the rolling couple is the reaction (same returns)."""
    a1 = (f1 + bslip) / c._m11
    return a1, 0.0 * a1, f2 - bslip - m12 * a1, bslip, c._s * (fy0 + fy1 * a1) + extra


def brake_stuck(c: Any, m12: Any, f1: Any, f2: Any, fy0: Any, fy1: Any, sr: Any,
                extra: Any) -> tuple[Any, ...]:
    """Brake stuck: frame and wheel accelerate together; the sum of the rows drops B."""
    s = c._s
    a = (f1 + f2 - sr * (s * fy0 + extra)) / (c._m11 + 2.0 * m12 + c._m22 + sr * s * fy1)
    limit = s * (fy0 + fy1 * a) + extra
    return a, a, sr * limit, (c._m11 + m12) * a - f1, limit


def both_stuck(c: Any, f1: Any, f2: Any, fy0: Any, extra: Any) -> tuple[Any, ...]:
    """Both stuck: at rest relative to the ground; two reactions."""
    zero = 0.0 * f1
    return zero, zero, f1 + f2, -f1, c._s * fy0 + extra


def _sign(v: float) -> int:
    return 1 if v > 0.0 else -1
