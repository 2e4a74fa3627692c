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

from .dynamics import Variant
from .params import MonowheelParams

__all__ = ['CruiseState', 'cruise', 'paper_min_cruise_torque', 'top_speed']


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
