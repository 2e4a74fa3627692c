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
"""Closed-form steady states: cruise couple, frame tilt, the paper's eq. (24), top speed, limits.

Steady cruise means theta1 constant and theta2_dot = omega constant (v = R * omega > 0). Then
all accelerations and the velocity product vanish and the equations of motion reduce to

* wheel:  te = c * omega + C_ext,        C_ext = s * Fy + R * D + R * M * g * sin(gamma)
* frame:  M1 * g * rho1 * cos(phi - gamma) = te - c * omega + D * (h - R)
                                           = s * Fy + h * D + R * M * g * sin(gamma)

(full model) with the drivetrain's couple te = eta * ne * Ce (forward drive), the drag
D = k*S * v^2 acting at height h (``drag_height``), the road grade gamma (``road_grade``,
rising forward) and Fy = (M1 + M2) * g * cos(gamma). The bearing damping is internal: it costs
engine couple but cancels out of the frame's balance. So the cruise couple does not depend on
h, and the tilt does: the frame tilts forward from hanging by asin((s Fy + h D + R M g
sin(gamma)) / (M1 g rho1)) (theta1 < gamma for alpha = pi/2). In the paper variants the frame
feels no reaction and eq. (23) gives cos(phi - gamma) = 0: the CoG stays straight below O, an
artefact of the missing reaction couple.

The frame can give at most M1 g rho1, with its CoG level with the axle: that caps the grade a
monowheel climbs (:func:`climbing_grade`) or stands on (:func:`standstill_grade`), together
with the engine's envelope, the brake and the tyre's friction.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Literal

from scipy.optimize import brentq

from .dynamics import VARIANTS, Variant
from .monowheel import MonowheelModel
from .params import MonowheelParams
from .powertrain import braking_bound, curve_value, drive_bound

__all__ = ['ConstantSpeedLimit', 'CruiseState', 'Gradeability', 'Holder', 'OverturnLimit',
           'climbing_grade', 'constant_speed_limit', 'cruise', 'overturn_limit',
           'paper_min_cruise_torque', 'standstill_grade', 'top_speed']


def paper_min_cruise_torque(params: MonowheelParams) -> float:
    """Return the paper's eq. (24): Ce = Crr * r / (ie3 * Ri) with Crr = s * M * g [N m]."""
    crr = params.rolling_resistance_length * params.total_mass * params.gravity
    return crr * params.pinion_radius / (params.gear_ratio * params.rim_drive_radius)


@dataclass(frozen=True)
class CruiseState:
    """A steady cruise (on the vehicle's ``road_grade`` gamma: a steady climb if gamma > 0).

    Speed [m/s], engine couple [N m], frame angle theta1 [rad] (from the road normal), the
    external resisting couple on the wheel C_ext = s Fy + R D + R M g sin(gamma) [N m], normal
    force Fy = M g cos(gamma) [N], engine speed [rad/s] and engine power [W], and
    ``frame_couple`` = s Fy + h D + R M g sin(gamma) [N m], what the frame's tilt balances.
    """

    speed: float
    engine_torque: float
    theta1: float
    external_couple: float
    normal_force: float
    engine_speed: float
    engine_power: float
    frame_couple: float


def cruise(params: MonowheelParams, speed: float, variant: Variant = 'full') -> CruiseState:
    """Steady cruise at ``speed`` [m/s] (>= 0). Raises ValueError if the frame cannot hold it.

    On the vehicle's ``road_grade`` (a steady climb up a positive grade, a steady descent with
    drive down a negative one, as long as the frame balances a couple >= 0 forward). The frame
    can balance at most s Fy + h D + R M g sin(gamma) = M1 g rho1 (CoG level with O); beyond
    that no steady cruise exists (the frame swings over the top). The engine's limits and the
    tyre's friction are not checked here (:func:`top_speed` checks the engine's,
    :func:`climbing_grade` both). The ``printed`` variant's errors vanish at steady state: its
    cruise is the ``paper`` variant's.
    """
    if not (math.isfinite(speed) and speed >= 0.0):
        msg = f'speed: must be finite and >= 0 m/s, got {speed!r}'
        raise ValueError(msg)
    if variant not in VARIANTS:
        msg = f'variant: must be one of {", ".join(VARIANTS)}, got {variant!r}'
        raise ValueError(msg)
    p = params
    omega = speed / p.wheel_radius
    fy = p.total_mass * p.gravity
    drag = p.air_drag_coefficient * speed * speed
    c_ext = p.rolling_resistance_length * fy + p.wheel_radius * drag
    slope = 0.0
    if p.road_grade != 0.0:  # (on the flat: the very operations of the flat formulas)
        fy = p.total_mass * p.gravity * math.cos(p.road_grade)
        slope = p.wheel_radius * p.total_mass * p.gravity * math.sin(p.road_grade)
        c_ext = p.rolling_resistance_length * fy + p.wheel_radius * drag + slope
    ne = p.engine_ratio
    if variant == 'full':
        frame = p.rolling_resistance_length * fy + p.effective_drag_height * drag + slope
        if frame < -p.pendulum_moment:
            msg = (f'speed: {speed!r} m/s on road_grade {p.road_grade!r} rad needs the frame to '
                   f'balance {frame:.6g} N m, beyond its pendulum moment M1*g*rho1 = '
                   f'{p.pendulum_moment:.6g} N m backward')
            raise ValueError(msg)
        if frame > p.pendulum_moment:
            msg = (f'speed: {speed!r} m/s needs the frame to balance {frame:.6g} N m, above its '
                   f'pendulum moment M1*g*rho1 = {p.pendulum_moment:.6g} N m')
            raise ValueError(msg)
        # Forward drive: the wheel gets eta * ne * Ce; engine braking down a grade (the wheel
        # drives the engine): ne * Ce / eta.
        te = c_ext + p.bearing_damping * omega
        ce = (te / (ne * p.drivetrain_efficiency) if te >= 0.0
              else te * p.drivetrain_efficiency / ne)
        phi = math.acos(frame / p.pendulum_moment)
    else:
        frame = c_ext
        ce = c_ext / ne
        phi = 0.5 * math.pi
    theta1 = phi - p.body_cog_angle
    if p.road_grade != 0.0:
        theta1 += p.road_grade  # phi - gamma from the road normal
    engine_speed = ne * omega
    return CruiseState(speed, ce, theta1, c_ext, fy, engine_speed, ce * engine_speed, frame)


def top_speed(params: MonowheelParams, variant: Variant = 'full') -> float:
    """Return the highest steady speed [m/s] within the engine's envelope.

    The limits are the engine's torque, power and torque-speed table, the rev limiter
    (max_engine_speed: the top speed is at most max_engine_speed * R / ne) and, in the full
    model, the frame's pendulum moment; on the vehicle's ``road_grade`` (:func:`cruise`). Down
    a grade, where a slow steady descent takes engine braking, only the drive limits are
    checked.
    """
    e = params.envelope
    v_rev = e.wmax * params.wheel_radius / params.engine_ratio

    def margin(v: float) -> float:
        try:
            c = cruise(params, v, variant)
        except ValueError:
            return -1.0
        m = min(e.tmax - c.engine_torque, e.pmax - c.engine_power)
        if e.curve:
            m = min(m, curve_value(e, c.engine_speed) - c.engine_torque)
        return m

    if margin(0.0) < 0.0:
        return 0.0
    hi = 1.0
    while margin(min(hi, v_rev)) >= 0.0:
        if hi >= v_rev:
            return v_rev  # the rev limiter holds the engine at max_engine_speed
        hi *= 2.0
        if hi > 1e4 and v_rev > 1e4:
            return math.inf
    return float(brentq(margin, 0.0, min(hi, v_rev), xtol=1e-12, rtol=1e-14))


@dataclass(frozen=True)
class OverturnLimit:
    """The saddle-node limit: the largest couple for which the frame has an equilibrium.

    For a lossless vehicle accelerating freely under a couple between frame and wheel (full
    model). ``wheel_couple`` [N m] is the drive (or brake) couple between frame and wheel; the
    engine's share is ``engine_torque = wheel_couple / (eta * ne)`` [N m] in forward drive.
    ``tilt`` [rad] is the frame angle from hanging at which the equilibrium is lost.
    ``textbook_couple`` is the form M1*g*rho1 / sqrt(1 - c^2), c = M1*rho1*R / I_w, which
    ignores the drivetrain rotors. The vehicle keeps accelerating all the while: it reaches
    this couple only at a speed and power no engine envelope allows (see docs/model.md).
    """

    wheel_couple: float
    engine_torque: float
    tilt: float
    textbook_couple: float


def overturn_limit(params: MonowheelParams) -> OverturnLimit:
    """Saddle-node limit of a drive (or, by symmetry, brake) couple; no losses.

    With the frame quasi-static (theta1' = theta1'' = 0) and a couple tau between frame and
    wheel, the wheel equation gives theta2'' = tau / m22 and the frame equation
    M1 g rho1 sin(beta) = tau (A - B cos(beta)), beta the tilt from hanging (alpha = pi/2),
    A = 1 + m12c / m22 (the rotors' coupling) and B = M1 R rho1 / m22. The right side grows
    faster than the left beyond cos(beta*) = B / A, where tau reaches its largest value
    tau_max = M1 g rho1 / sqrt(A^2 - B^2): there the equilibrium branch folds (a saddle-node
    bifurcation). Rolling resistance, drag and bearing damping are left out (they shift the
    limit by a couple of the order of s * M * g).
    """
    model = MonowheelModel(params)
    m22 = model.c.m22
    a = 1.0 + model.c.m12c / m22
    b = model.c.m12s / m22
    if not a > b:
        msg = 'the rotors couple frame and wheel so strongly that no quasi-static limit exists'
        raise ValueError(msg)
    k = params.pendulum_moment
    tau = k / math.sqrt(a * a - b * b)
    c = params.body_mass * params.body_cog_distance * params.wheel_radius / (
        params.total_mass * params.wheel_radius**2 + params.wheel_inertia)
    share = params.engine_ratio * params.drivetrain_efficiency
    return OverturnLimit(tau, tau / share, math.acos(b / a), k / math.sqrt(1.0 - c * c))


@dataclass(frozen=True)
class ConstantSpeedLimit:
    """The largest engine couple the frame can react while the speed stays constant.

    At ``speed`` [m/s]: ``engine_torque`` [N m] of forward drive, ``wheel_couple`` [N m] the
    drivetrain's couple on the wheel. Beyond it the frame has no equilibrium at any tilt: its
    CoG level with the axle is the most it can give, M1 g rho1. Holding the speed constant at a
    couple above the cruise couple takes an external resistance (a slope, a towed load).
    """

    speed: float
    engine_torque: float
    wheel_couple: float


def constant_speed_limit(params: MonowheelParams, speed: float = 0.0) -> ConstantSpeedLimit:
    """:class:`ConstantSpeedLimit` at ``speed`` [m/s] (full model).

    The frame's balance at constant speed, M1 g rho1 cos(phi) = te - c omega + D (h - R),
    with cos(phi) = 1: te = M1 g rho1 + c omega - D (h - R), and Ce = te / (eta ne). At rest
    Ce = M1 g rho1 / (eta ne).
    """
    if not (math.isfinite(speed) and speed >= 0.0):
        msg = f'speed: must be finite and >= 0 m/s, got {speed!r}'
        raise ValueError(msg)
    p = params
    drag = p.air_drag_coefficient * speed * speed
    te = (p.pendulum_moment + p.bearing_damping * speed / p.wheel_radius
          - drag * (p.effective_drag_height - p.wheel_radius))
    return ConstantSpeedLimit(speed, te / (p.engine_ratio * p.drivetrain_efficiency), te)


#: What holds frame and wheel together at standstill: the brake, or the engine (its couple
#: and the drivetrain's friction, relative rotation stopped).
Holder = Literal['brake', 'engine']
#: What sets a grade limit (see :class:`Gradeability`).
Mechanism = Literal['pendulum', 'engine', 'brake', 'friction']


@dataclass(frozen=True)
class Gradeability:
    """The steepest road grade on which the vehicle stands still, or climbs at a steady speed.

    ``speed`` [m/s] and ``moving``: standing still (speed 0, ``moving`` false) or a steady climb
    at ``speed`` (0 with ``moving`` true: the limit of a crawl, rolling resistance against the
    motion). ``grade`` [rad] is the least of three limits, each the grade at which one
    mechanism is used up; ``mechanism`` names it:

    * ``pendulum`` [rad]: the frame's balance needs its whole pendulum moment M1 g rho1, its
      CoG level with the axle;
    * ``actuator`` [rad]: the couple between frame and wheel needs all that ``actuator_name``
      gives: ``'engine'`` climbing, its envelope at this engine speed (torque, power, table)
      through the drivetrain (eta * ne); standing still, ``'brake'`` (max_brake_torque) or
      ``'engine'`` (the largest couple its drivetrain's friction holds back, ne * B(0) / eta);
    * ``friction`` [rad]: the tyre needs |Fx| = mu_s * Fy.

    ``math.inf``: that mechanism sets no limit short of a vertical road; a negative value: it
    needs a downhill grade. Grades are in rad, positive rising forward, as ``road_grade``
    (whose range, [-1, 1] rad, is the model's).
    """

    speed: float
    moving: bool
    grade: float
    mechanism: Mechanism
    pendulum: float
    actuator: float
    friction: float
    actuator_name: Holder


def _steepest(a: float, b: float, c0: float, k: float) -> float:
    """Return the grade gamma [rad] at which a sin(gamma) + b cos(gamma) + c0 reaches k.

    ``a`` > 0: the root on the rising branch, gamma = asin((k - c0) / r) - atan2(b, a) with
    r = hypot(a, b); ``math.inf`` if the left side stays below k up to a vertical road,
    ``-math.inf`` if it exceeds k even down a vertical one.
    """
    r = math.hypot(a, b)
    q = (k - c0) / r
    if q <= -1.0:
        return -math.inf
    gamma = math.inf if q >= 1.0 else math.asin(q) - math.atan2(b, a)
    if gamma >= 0.5 * math.pi:
        return math.inf
    return max(gamma, -0.5 * math.pi)


def _least(pendulum: float, actuator: float, friction: float,
           actuator_name: Holder) -> tuple[float, Mechanism]:
    grade = pendulum
    mechanism: Mechanism = 'pendulum'
    if actuator < grade:
        grade, mechanism = actuator, actuator_name
    if friction < grade:
        grade, mechanism = friction, 'friction'
    return grade, mechanism


def standstill_grade(params: MonowheelParams, holder: Holder = 'brake') -> Gradeability:
    """Return the steepest grade on which the vehicle stands still, held by ``holder``.

    A closed form.

    At rest frame and wheel are held together (brake, or engine couple and drivetrain
    friction), the vehicle is a rigid body, and rolling resistance is a stuck reaction of up
    to s * Fy (:mod:`.dynamics`). The wheel balances when the frame's moment, M1 g rho1
    cos(phi - gamma), lies within R M g sin(gamma) +- s M g cos(gamma); the holder carries that
    moment, the tyre Fx = M g sin(gamma) with Fy = M g cos(gamma). So:

    * pendulum: R M g sin(gamma) - s M g cos(gamma) = M1 g rho1 (the frame level);
    * holder: the same with max_brake_torque, or ne * B(0) / eta for the engine (B(0) the
      engine-braking bound at rest: the drivetrain's friction holds the engine back up to
      ne * Ce / eta);
    * friction: tan(gamma) = mu_s.

    The equilibrium at the limit is the frame level: marginal (a saddle-node). Reaching it
    needs a gentle approach; a vehicle arriving with speed swings past it.
    """
    p = params
    weight = p.total_mass * p.gravity
    a, b = p.wheel_radius * weight, -p.rolling_resistance_length * weight
    pendulum = _steepest(a, b, 0.0, p.pendulum_moment)
    if holder == 'brake':
        capacity = p.max_brake_torque
    elif holder == 'engine':
        capacity = p.engine_ratio * braking_bound(p.envelope, 0.0) / p.drivetrain_efficiency
    else:
        msg = f"holder: must be 'brake' or 'engine', got {holder!r}"
        raise ValueError(msg)
    actuator = _steepest(a, b, 0.0, capacity)
    friction = _steepest(weight, -p.friction_coefficient * weight, 0.0, 0.0)
    grade, mechanism = _least(pendulum, actuator, friction, holder)
    return Gradeability(0.0, False, grade, mechanism, pendulum, actuator, friction, holder)


def climbing_grade(params: MonowheelParams, speed: float) -> Gradeability:
    """Return the steepest grade the vehicle climbs at a steady ``speed`` [m/s] (closed form).

    With v = ``speed``, omega = v / R, drag D = k*S v^2 at height h and Fy = M g cos(gamma),
    the steady climb (:func:`cruise`) needs

    * pendulum: s Fy + h D + R M g sin(gamma) = M1 g rho1 (the frame level);
    * engine: s Fy + R D + R M g sin(gamma) + c omega = eta ne D_e(ne omega), D_e the drive
      bound of the envelope (torque, power, table) at the engine speed;
    * friction: M g sin(gamma) + D = mu_s Fy.

    Speed 0 is the limit of a crawl: rolling resistance opposes the motion (a start from rest
    needs as much). Raises ValueError above the rev limiter's speed, where the engine gives
    no drive.
    """
    p = params
    if not (math.isfinite(speed) and speed >= 0.0):
        msg = f'speed: must be finite and >= 0 m/s, got {speed!r}'
        raise ValueError(msg)
    omega = speed / p.wheel_radius
    w = p.engine_ratio * omega
    if w > p.max_engine_speed:
        msg = (f'speed: {speed!r} m/s turns the engine at {w:.6g} rad/s, above max_engine_speed '
               f'({p.max_engine_speed:.6g} rad/s): no drive there')
        raise ValueError(msg)
    weight = p.total_mass * p.gravity
    drag = p.air_drag_coefficient * speed * speed
    a, b = p.wheel_radius * weight, p.rolling_resistance_length * weight
    pendulum = _steepest(a, b, p.effective_drag_height * drag, p.pendulum_moment)
    drive = p.drivetrain_efficiency * p.engine_ratio * drive_bound(p.envelope, w)
    actuator = _steepest(a, b, p.wheel_radius * drag + p.bearing_damping * omega, drive)
    friction = _steepest(weight, -p.friction_coefficient * weight, drag, 0.0)
    grade, mechanism = _least(pendulum, actuator, friction, 'engine')
    return Gradeability(speed, True, grade, mechanism, pendulum, actuator, friction, 'engine')
