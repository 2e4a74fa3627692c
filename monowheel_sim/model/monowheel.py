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
"""The facade of one vehicle's model: :class:`MonowheelModel` and its :class:`Evaluation`.

Above both the equations (:mod:`.dynamics`, functions of the coefficients) and the integrator
(:mod:`.integrator`, which works on the coefficients and never imports this module): the
model computes the coefficients ``c`` from the parameters once, checks states and inputs, and
evaluates, steps and measures through those two. The equations, the variants and the sign
conventions are documented in :mod:`.dynamics`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math

from . import integrator
from .dynamics import (
    CONTACT_NAMES,
    FLIGHT,
    ROLLING,
    VARIANTS,
    Coefficients,
    Mode,
    State,
    Variant,
    brake_limit,
    engine_side,
    engine_speed,
    mode_at,
    mode_consistent,
    mode_decided,
    rolling_forces,
    solve,
    transmitted,
)
from .errors import InputError
from .params import MonowheelParams
from .powertrain import CURVE, CUT, FREE, HOLD, POWER, TORQUE

__all__ = ['Evaluation', 'MonowheelModel']

#: Names of the engine modes in :attr:`Evaluation.engine_limit`.
_LIMIT_NAMES = {TORQUE: 'torque', POWER: 'power', CUT: 'speed', HOLD: 'speed'}


@dataclass(frozen=True)
class Evaluation:
    """Everything the model knows at one state and input (SI units, signs as documented).

    ``rolling_couple`` is the rolling-resistance couple of the ground on the wheel, positive
    when it opposes forward rolling (its generalised force on theta2 is ``-rolling_couple``).
    ``brake_couple`` is the couple of the brake on the frame (the wheel gets the opposite); it
    is positive when the wheel turns forward relative to the frame (while the relative element
    is stuck it is the whole reaction between frame and wheel beyond the drivetrain's couple).
    ``fx`` is the tangential force of the ground on the tyre (positive forward), ``fy`` the
    normal force (positive up).

    The couples applied at this state: ``engine_torque`` Ce [N m], the engine's couple on its
    shaft after the envelope (forward positive), and ``brake_torque`` Cb [N m], the brake's
    limit after clamping. ``engine_speed`` [rad/s] is the engine's speed relative to the frame
    (:meth:`MonowheelModel.engine_speed`); ``drive_couple`` [N m] the drivetrain's couple on
    the wheel (the frame gets the opposite; ``paper``: on the wheel only): ne * Ce, times the
    efficiency in drive and divided by it in overrun. ``engine_limit`` says which limit shapes
    Ce: ``'none'``, ``'torque'``, ``'power'``, ``'curve'`` (the table), ``'braking torque'``,
    ``'braking power'`` or ``'speed'`` (the rev limiter).

    The powers are those of each agent on the system, in W (dissipation is negative):
    ``engine_power`` = Ce * engine_speed, ``drivetrain_power`` the drivetrain's loss,
    ``friction_power`` = Fx * slip_speed the sliding tyre's (-mu_k * Fy * |slip_speed|).

    ``contact`` is the tyre's contact mode, ``'rolling'``, ``'sliding'`` or ``'flight'``;
    ``slip_acceleration`` and ``clearance_acceleration`` [m/s^2] the rates of the slip speed
    and the clearance rate (0 while rolling). In flight ``fx`` and ``fy`` are 0.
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
    drivetrain_power: float
    engine_torque: float
    brake_torque: float
    engine_speed: float
    drive_couple: float
    engine_limit: str
    contact: str
    slip_acceleration: float
    clearance_acceleration: float
    friction_power: float

    @property
    def total_power(self) -> float:
        """Sum of all powers: the rate of change of :meth:`MonowheelModel.energy` [W]."""
        return (self.engine_power + self.drivetrain_power + self.brake_power
                + self.damping_power + self.rolling_power + self.drag_power
                + self.friction_power)


class MonowheelModel:
    """The monowheel's dynamics for one vehicle and one variant.

    The model is immutable: it precomputes the constant coefficients of the mass matrix and
    force terms from ``params``. Build a new model for new parameters. ``c`` are the
    coefficients with the vehicle's limits, ``free`` the same without any (``limited`` false).
    """

    def __init__(self, params: MonowheelParams | None = None, variant: Variant = 'full', *,
                 ideal_rolling: bool = False) -> None:
        """Create the model; ``variant`` is ``"full"`` (default), ``"paper"`` or ``"printed"``.

        The full variant's tyre is a unilateral contact with Coulomb friction (it rolls,
        slides or lifts off); ``ideal_rolling`` keeps it rolling whatever the forces, as the
        paper's variants always do (the classical model, to compare with).
        """
        if variant not in VARIANTS:
            msg = f'variant: must be one of {", ".join(VARIANTS)}, got {variant!r}'
            raise ValueError(msg)
        p = params if params is not None else MonowheelParams()
        self.params = p
        self.variant: Variant = variant
        self.ideal_rolling = ideal_rolling or variant != 'full'
        """Whether the tyre always rolls (``ideal_rolling``, or a paper variant)."""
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
            m22w = p.wheel_inertia + J3 * n3**2 + Je * ne**2  # without the translation
            mrho = M1 * rho1  # first moment of the moving-CoG mass about O
            mass = M1 + M2
            damping = p.bearing_damping
            eta = p.drivetrain_efficiency
            drag_arm = p.effective_drag_height - R
        else:
            # Paper eq. (14): the whole mass M at the system CoG distance rho, rotors on the wheel.
            mass = M1 + M2
            rho = p.system_cog_distance
            m11 = mass * rho**2 + p.body_inertia
            m12c = 0.0
            m22 = mass * R**2 + p.wheel_inertia + J3 * n3**2 + Je * ne**2
            m22w = m22 - mass * R**2  # unused: the paper's tyre always rolls
            mrho = mass * rho  # = M1 * rho1
            damping = 0.0
            eta = 1.0
            drag_arm = 0.0
        e = p.envelope
        grade = p.road_grade
        gsin, gcos = math.sin(grade), math.cos(grade)
        #: The coefficients of the equations with the vehicle's limits (see :class:`Coefficients`).
        self.c = Coefficients(
            full, variant == 'printed', p.body_cog_angle, R, ne, s, kS, m11, m12c, m22, mrho,
            mass, damping,
            mrho * R,  # m12s: m12 = m12c - m12s * sin(phi)
            mrho * g,  # gravity_moment: f1 gravity term; V = mrho * g * (1 - sin(phi)) >= 0
            mass * g * gcos,  # weight: its normal component
            2.0 * mrho * R if variant == 'printed' else 0.0,  # spurious: eq. (20) as printed
            drag_arm, eta < 1.0, eta, 1.0 / eta,
            full and (eta < 1.0 or e.bzero != e.dzero),  # jump (see relative_on)
            *e,
            full and not ideal_rolling,  # contact: unilateral, with Coulomb friction
            p.friction_coefficient, p.kinetic_friction_coefficient,
            m22w,
            grade != 0.0, gsin, gcos, mass * g * gsin)
        #: The same without any limit (the couples act as requested).
        self.free = self.c._replace(limited=False)

    # ------------------------------------------------------------------ public API

    def engine_speed(self, state: Sequence[float]) -> float:
        """Engine shaft speed relative to the frame, ne * (theta2_dot - theta1_dot) [rad/s].

        Positive when the wheel turns forward relative to the frame. In the paper variants the
        rotors are geared to the wheel alone: ne * theta2_dot.
        """
        return engine_speed(self.c, state)

    def _at(self, c: Coefficients, state: Sequence[float], engine_torque: float,
            brake_torque: float) -> tuple[State, float, float, Mode]:
        """Return the checked state and couples (brake clamped as in the integrator), the mode."""
        x = self.check_state(state)
        ce, cb = self.check_inputs(engine_torque, brake_torque)
        cb = brake_limit(c, cb)
        return x, ce, cb, mode_decided(c, x, ce, cb)

    def accelerations(self, state: Sequence[float], engine_torque: float,
                      brake_torque: float = 0.0, *,
                      apply_limits: bool = True) -> tuple[float, float]:
        """Return (theta1_ddot, theta2_ddot) in rad/s^2 for requested couples Ce and Cb >= 0.

        The couples [N m] pass the vehicle's limits at this state, as in the integrator
        (``apply_limits`` false: they act as requested). Raises
        :class:`~monowheel_sim.model.errors.InputError` for a non-finite state or input.
        """
        c = self.c if apply_limits else self.free
        x, ce, cb, mode = self._at(c, state, engine_torque, brake_torque)
        a1, a2 = solve(c, x, ce, cb, mode)[:2]
        return a1, a2

    def contact_forces(self, state: Sequence[float], engine_torque: float,
                       brake_torque: float = 0.0) -> tuple[float, float]:
        """Return (Fx, Fy) in N: ground on tyre, tangential (forward +) and normal (up +)."""
        e = self.evaluate(state, engine_torque, brake_torque)
        return e.fx, e.fy

    def applied_couples(self, state: Sequence[float], engine_torque: float,
                        brake_torque: float = 0.0) -> tuple[float, float]:
        """Return the couples (Ce, Cb) [N m] that act at ``state`` for the requested ones.

        What :func:`~monowheel_sim.model.integrator.advance` applies: Ce after the engine's
        envelope (at the rev limiter, the couple that holds the speed), Cb clamped to
        [0, max_brake_torque]. See :meth:`evaluate` for everything else at the state.
        """
        x, ce, cb, mode = self._at(self.c, state, engine_torque, brake_torque)
        return solve(self.c, x, ce, cb, mode)[5], cb

    def evaluate(self, state: Sequence[float], engine_torque: float,
                 brake_torque: float = 0.0, *, apply_limits: bool = True) -> Evaluation:
        """Accelerations, contact forces, couples and powers at one state and requested input.

        ``apply_limits`` false: the couples act as requested (the coefficients ``free``).
        """
        c = self.c if apply_limits else self.free
        x, ce, cb, mode = self._at(c, state, engine_torque, brake_torque)
        a1, a2, rr, brake, _, couple, udd, zdd, fy, _ = solve(c, x, ce, cb, mode)
        w1, w2 = x[2], x[3]
        fx, fy = self._contact(x, mode[3], a1, a2, fy)
        omega = engine_speed(c, x)
        side = engine_side(c, mode, couple)
        drive = transmitted(c, couple, side)
        if c.full:
            rel = w2 - w1
            engine_power = couple * omega
            drivetrain_power = drive * rel - engine_power
            brake_power = -brake * rel
            damping_power = -c.damping * rel * rel
            rolling_power = -rr * w2
        else:
            # Paper variants: brake and rolling resistance are one wheel couple; split it back.
            engine_power = couple * omega
            drivetrain_power = 0.0
            # (At rest the split is indeterminate but the powers are zero anyway.)
            brake_share = math.copysign(min(cb, abs(rr)), rr)
            brake_power = -brake_share * w2
            damping_power = 0.0
            rr -= brake_share
            rolling_power = -rr * w2
            brake = brake_share
        v = c.R * w2 + x[5]  # the wheel centre's velocity along the road
        # Drag: the force -kS v|v| at height h does work on the wheel centre and, through its
        # moment about the axle, on the frame's rotation.
        drag_power = -c.drag * abs(v) ** 3 - c.drag * v * abs(v) * c.drag_arm * w1
        return Evaluation(a1, a2, fx, fy, rr, brake, mode, engine_power, brake_power,
                          damping_power, rolling_power, drag_power, drivetrain_power, couple,
                          cb, omega, drive, _limit_name(mode[2], side),
                          CONTACT_NAMES[mode[3]], udd, zdd, fx * x[5])

    def step(self, state: Sequence[float], engine_torque: float, brake_torque: float,
             dt: float) -> State:
        """Advance ``state`` by ``dt`` s with the requested couples held (RK4, exact events).

        See :func:`monowheel_sim.model.integrator.step`.
        """
        return integrator.step(self, state, engine_torque, brake_torque, dt)

    def energy(self, state: Sequence[float]) -> float:
        """Kinetic plus potential energy [J]; potential is zero with the CoG at its lowest.

        On a grade the potential also holds M g (x sin(grade) + clearance cos(grade)), x the
        wheel centre's position along the road. (The ``printed`` equations conserve no energy;
        this is the paper's T + V for them.)
        """
        x = self.check_state(state)
        c = self.c
        th1, th2, w1, w2, slip, u, z, zd = x
        phi = c.alpha + th1
        if u == 0.0 and zd == 0.0:
            m12 = c.m12c - c.m12s * math.sin(phi)
            kinetic = 0.5 * (c.m11 * w1 * w1 + 2.0 * m12 * w1 * w2 + c.m22 * w2 * w2)
        else:
            # The free coordinates: x' = R theta2' + slip_speed, y' = clearance_rate.
            xd = c.R * w2 + u
            kinetic = (0.5 * c.mass * (xd * xd + zd * zd)
                       - c.mrho * w1 * (math.sin(phi) * xd + math.cos(phi) * zd)
                       + 0.5 * c.m11 * w1 * w1 + c.m12c * w1 * w2 + 0.5 * c.m22w * w2 * w2)
        grade = self.params.road_grade
        potential = c.gravity_moment * (1.0 - math.sin(phi - grade))
        if grade != 0.0 or z != 0.0:
            along = c.R * th2 + slip
            potential += c.mass * self.params.gravity * (along * c.gsin + z * c.gcos)
        return kinetic + potential

    def normal_force(self, state: Sequence[float], theta1_ddot: float) -> float:
        """Return the normal force Fy [N] of a rolling tyre for a frame acceleration [rad/s^2].

        The momentum balance normal to the road.
        """
        phi = self.c.alpha + state[0]
        w1 = state[2]
        c = self.c
        return c.weight + c.mrho * (math.sin(phi) * w1 * w1 - math.cos(phi) * theta1_ddot)

    # ------------------------------------------------------------------ validation

    def check_state(self, state: Sequence[float]) -> State:
        """Return the state as a tuple of 8 floats or raise :class:`InputError`.

        ``state`` is the 8 values of :data:`~.dynamics.State`, or 4 (theta1, theta2,
        theta1_dot, theta2_dot) for a tyre rolling on the road: slip 0, wheel centre at
        x = R * theta2. The clearance must be >= 0; the paper variants' tyre always rolls.
        """
        try:
            values = tuple(float(v) for v in state)
        except (TypeError, ValueError) as exc:
            msg = (f'state: must be 4 numbers (theta1, theta2, theta1_dot, theta2_dot) or 8 '
                   f'(and slip, slip_speed, clearance, clearance_rate), got {state!r}')
            raise InputError(msg) from exc
        if len(values) == 4:
            values = (*values, 0.0, 0.0, 0.0, 0.0)
        if len(values) != 8:
            msg = (f'state: must be 4 numbers (theta1, theta2, theta1_dot, theta2_dot) or 8 '
                   f'(and slip, slip_speed, clearance, clearance_rate), got {state!r}')
            raise InputError(msg)
        if not all(math.isfinite(v) for v in values):
            msg = f'state: must be finite, got {values!r}'
            raise InputError(msg)
        th1, th2, w1, w2, slip, u, z, zd = values
        if z < 0.0:
            msg = f'state: the clearance must be >= 0 m (the tyre above the road), got {z!r}'
            raise InputError(msg)
        if not self.c.contact and (u != 0.0 or z != 0.0 or zd != 0.0):
            msg = (f'state: this model\'s tyre always rolls (variant {self.variant}, or '
                   f'ideal_rolling): slip_speed, clearance and clearance_rate must be 0, got '
                   f'{(u, z, zd)!r}')
            raise InputError(msg)
        return th1, th2, w1, w2, slip, u, z, zd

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

    def solve(self, x: State, ce: float, cb: float, mode: Mode) -> tuple[
            float, float, float, float, float, float, float, float, float, float]:
        """Accelerations and couples in a given mode (no validation; see :func:`solve`)."""
        return solve(self.c, x, ce, cb, mode)

    def mode_at(self, x: State, ce: float, cb: float) -> Mode:
        """Return the mode at a state (see :func:`mode_at`)."""
        return mode_at(self.c, x, ce, cb)

    def mode_consistent(self, x: State, ce: float, cb: float, mode: Mode) -> bool:
        """Return True if ``mode`` is consistent at ``x`` (see :func:`mode_consistent`)."""
        return mode_consistent(self.c, x, ce, cb, mode)

    def _contact(self, x: State, sc: int, a1: float, a2: float,
                 fy: float) -> tuple[float, float]:
        """Contact forces (Fx, Fy) [N] in contact mode ``sc``, Fy as the solver gives it."""
        if sc == ROLLING:
            return rolling_forces(self.c, x, a1, a2)
        if sc == FLIGHT:
            return 0.0, 0.0
        return -self.c.mu_k * sc * fy, fy


def _limit_name(se: int, side: int) -> str:
    """Name of engine mode ``se`` for an engine turning ``side`` (Evaluation.engine_limit)."""
    piece = abs(se)
    if se == FREE:
        return 'none'
    if piece >= CURVE and piece < CUT:
        return 'curve'
    name = _LIMIT_NAMES[piece]
    if piece in (TORQUE, POWER) and se * side < 0:
        return 'braking ' + name
    return name


