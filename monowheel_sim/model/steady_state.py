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
"""Closed-form steady states: cruise couple, frame tilt, the paper's eq. (24), top speed.

Steady cruise means theta1 constant and theta2_dot = omega constant (v = R * omega > 0). Then
all accelerations and the velocity product vanish and the equations of motion reduce to

* wheel:  ne * Ce = c * omega + C_ext                          (full)
* frame:  M1 * g * rho1 * cos(phi) = ne * Ce - c * omega = C_ext (full)

with the external resisting couple C_ext = s * Fy + R * k*S * v^2 and Fy = (M1 + M2) * g. The
bearing damping is internal: it costs engine couple but cancels out of the frame's balance,
so the frame tilts forward by asin(C_ext / (M1 g rho1)) (theta1 < 0 for alpha = pi/2). In the
paper variant the frame feels no reaction and eq. (23) gives cos(phi) = 0: the CoG stays
straight below O, an artefact of the missing reaction couple.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from scipy.optimize import brentq

from .dynamics import MonowheelModel, Variant
from .params import MonowheelParams

__all__ = ['CruiseState', 'OverturnLimit', 'cruise', 'overturn_limit', 'paper_min_cruise_torque',
           'top_speed']


def paper_min_cruise_torque(params: MonowheelParams) -> float:
    """Return the paper's eq. (24): Ce = Crr * r / (ie3 * Ri) with Crr = s * M * g [N m]."""
    crr = params.rolling_resistance_length * params.total_mass * params.gravity
    return crr * params.pinion_radius / (params.gear_ratio * params.rim_drive_radius)


@dataclass(frozen=True)
class CruiseState:
    """A steady cruise.

    Speed [m/s], engine couple [N m], frame angle theta1 [rad], external resisting couple
    C_ext [N m], normal force [N], engine speed [rad/s] and engine power [W].
    """

    speed: float
    engine_torque: float
    theta1: float
    external_couple: float
    normal_force: float
    engine_speed: float
    engine_power: float


def cruise(params: MonowheelParams, speed: float, variant: Variant = 'full') -> CruiseState:
    """Steady cruise at ``speed`` [m/s] (>= 0). Raises ValueError if the frame cannot hold it.

    The frame can balance at most C_ext = M1 g rho1 (CoG level with O); beyond that no steady
    cruise exists (the frame swings over the top).
    """
    if not (math.isfinite(speed) and speed >= 0.0):
        msg = f'speed: must be finite and >= 0 m/s, got {speed!r}'
        raise ValueError(msg)
    p = params
    omega = speed / p.wheel_radius
    fy = p.total_mass * p.gravity
    drag = p.air_drag_coefficient * speed * speed
    c_ext = p.rolling_resistance_length * fy + p.wheel_radius * drag
    ne = p.engine_ratio
    if variant == 'full':
        if c_ext > p.pendulum_moment:
            msg = (f'speed: {speed!r} m/s needs an external couple {c_ext:.6g} N m above the '
                   f'frame\'s pendulum moment M1*g*rho1 = {p.pendulum_moment:.6g} N m')
            raise ValueError(msg)
        ce = (c_ext + p.bearing_damping * omega) / ne
        phi = math.acos(c_ext / p.pendulum_moment)
    elif variant == 'paper':
        ce = c_ext / ne
        phi = 0.5 * math.pi
    else:
        msg = f'variant: must be full or paper, got {variant!r}'
        raise ValueError(msg)
    theta1 = phi - p.body_cog_angle
    engine_speed = ne * omega
    return CruiseState(speed, ce, theta1, c_ext, fy, engine_speed, ce * engine_speed)


def top_speed(params: MonowheelParams, variant: Variant = 'full') -> float:
    """Return the highest steady speed [m/s] within the engine's limits.

    The limits are the engine's torque and power and, in the full model, the frame's pendulum
    moment.
    """

    def margin(v: float) -> float:
        try:
            c = cruise(params, v, variant)
        except ValueError:
            return -1.0
        return min(params.max_engine_torque - c.engine_torque,
                   params.max_engine_power - c.engine_power)

    if margin(0.0) < 0.0:
        return 0.0
    hi = 1.0
    while margin(hi) >= 0.0:
        hi *= 2.0
        if hi > 1e4:
            return math.inf
    return float(brentq(margin, 0.0, hi, xtol=1e-12, rtol=1e-14))


@dataclass(frozen=True)
class OverturnLimit:
    """Largest quasi-static couples before the frame swings over the top (full model).

    ``wheel_couple`` [N m] is the drive (or brake) couple between frame and wheel; the
    engine's share is ``engine_torque = wheel_couple / ne`` [N m]. ``tilt`` [rad] is the frame
    angle from hanging at which the equilibrium is lost. ``textbook_couple`` is the form
    M1*g*rho1 / sqrt(1 - c^2), c = M1*rho1*R / I_w, which ignores the drivetrain rotors.
    """

    wheel_couple: float
    engine_torque: float
    tilt: float
    textbook_couple: float


def overturn_limit(params: MonowheelParams) -> OverturnLimit:
    """Quasi-static overturn limit of a drive (or, by symmetry, brake) couple; no losses.

    With the frame quasi-static (theta1' = theta1'' = 0) and a couple tau between frame and
    wheel, the wheel equation gives theta2'' = tau / m22 and the frame equation
    M1 g rho1 sin(beta) = tau (A - B cos(beta)), beta the tilt from hanging (alpha = pi/2),
    A = 1 + m12c / m22 (the rotors' coupling) and B = M1 R rho1 / m22. The right side grows
    faster than the left beyond cos(beta*) = B / A, where tau reaches its largest value
    tau_max = M1 g rho1 / sqrt(A^2 - B^2). Rolling resistance, drag and bearing damping are
    left out (they shift the limit by a couple of the order of s * M * g).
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
    return OverturnLimit(tau, tau / params.engine_ratio, math.acos(b / a),
                         k / math.sqrt(1.0 - c * c))
