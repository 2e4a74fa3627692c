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
"""Vehicle parameters: the one place where each parameter's name, unit, default and rule live.

:class:`MonowheelParams` is a frozen dataclass; every field carries a :class:`ParamSpec` in its
metadata. The ROS node's parameter descriptors, ``config/monowheel.yaml`` and the parameter table
in ``docs/model.md`` are all generated from (or checked against) :data:`PARAMETER_SPECS`, so a
name, unit or range is never written twice.

The default vehicle is of the WarHorse / McLean single-seat class. ``basis`` says which numbers
are typical published figures of that class (overall size, masses, power) and which are
engineering estimates (CoG position, inertias, drivetrain, losses).

Symbols follow Deliu & Deliu, "Monowheel Dynamics", RECENT 10(3), 2009 (the "paper").
"""

from __future__ import annotations

from collections.abc import Mapping
import dataclasses
from dataclasses import dataclass, field
import functools
import math
from typing import Any, Literal

from .errors import ParameterError
from .powertrain import CURVE_POINTS, Envelope, build_envelope

__all__ = ['INERTIA_FLOOR', 'LENGTH_FLOOR', 'MASS_FLOOR', 'PARAMETER_NAMES', 'PARAMETER_SPECS',
           'MonowheelParams', 'ParamSpec', 'finite_real']

#: Physical floors [kg], [kg m^2], [m] of the masses, inertias and lengths that must be > 0.
MASS_FLOOR = 0.1
INERTIA_FLOOR = 1e-4
LENGTH_FLOOR = 1e-3

Rule = Literal['positive', 'nonnegative', 'range']
Basis = Literal['published', 'estimate', 'standard']


@dataclass(frozen=True)
class ParamSpec:
    """Declaration of one vehicle parameter.

    ``rule`` is ``'positive'`` (>= ``low``, a physical floor > 0), ``'nonnegative'`` (>= 0) or
    ``'range'`` (finite and within ``[low, high]``). ``high`` is an upper sanity bound for every
    rule (inclusive); it keeps typos such as a mass in grams from producing a plausible-looking
    but absurd vehicle. The floors of the masses (:data:`MASS_FLOOR`), inertias
    (:data:`INERTIA_FLOOR`) and lengths (:data:`LENGTH_FLOOR`) keep a vehicle out of the range
    where it is no longer a vehicle and the mass matrix loses its precision (a mass of 1e-300
    kg is a typo, not a design).
    """

    name: str
    default: float
    unit: str
    symbol: str
    description: str
    rule: Rule
    high: float
    basis: Basis
    low: float = 0.0

    def check(self, value: object) -> float:
        """Return ``value`` as a float, or raise :class:`ParameterError` naming the rule."""
        x = finite_real(self.name, value)
        if self.rule == 'positive' and not (x > 0.0 and x >= self.low):
            floor = f'>= {self.low:g}' if self.low > 0.0 else '> 0'
            msg = f'{self.name}: must be {floor} {self.unit}, got {x!r}'
            raise ParameterError(msg)
        if self.rule == 'nonnegative' and not x >= 0.0:
            msg = f'{self.name}: must be >= 0 {self.unit}, got {x!r}'
            raise ParameterError(msg)
        if self.rule == 'range' and not self.low <= x:
            msg = f'{self.name}: must be in [{self.low}, {self.high}] {self.unit}, got {x!r}'
            raise ParameterError(msg)
        if x > self.high:
            msg = f'{self.name}: must be <= {self.high} {self.unit}, got {x!r}'
            raise ParameterError(msg)
        return x

    @property
    def rule_text(self) -> str:
        """Human-readable rule, for error messages and the docs table."""
        if self.rule == 'positive':
            return f'>= {self.low:g}, <= {self.high:g}' if self.low > 0.0 else \
                f'> 0, <= {self.high:g}'
        if self.rule == 'nonnegative':
            return f'>= 0, <= {self.high:g}'
        return f'[{self.low:g}, {self.high:g}]'


def finite_real(name: str, value: object) -> float:
    """Return ``value`` as a float if it is a finite int or float (not a bool).

    Otherwise raise :class:`ParameterError` naming ``name``; shared by every parameter
    declaration (vehicle, node and controller options) so the rule is written once.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        msg = f'{name}: must be a real number, got {type(value).__name__} {value!r}'
        raise ParameterError(msg)
    x = float(value)
    if not math.isfinite(x):
        msg = f'{name}: must be finite, got {x!r}'
        raise ParameterError(msg)
    return x


def _p(default: float, unit: str, symbol: str, description: str, rule: Rule, high: float,
       basis: Basis, low: float = 0.0) -> Any:
    # The field name is filled in from the dataclass below, so it is written once.
    spec = ParamSpec('', default, unit, symbol, description, rule, high, basis, low)
    return field(default=default, metadata={'spec': spec})


@dataclass(frozen=True)
class MonowheelParams:
    """Physical parameters of a monowheel (SI units, radians).

    Construct with keywords (``MonowheelParams(wheel_radius=0.8)``) or from a mapping with
    :meth:`from_mapping`, which also rejects unknown keys. Every value is validated in
    ``__post_init__``; an invalid one raises :class:`ParameterError` (a ``ValueError``) whose
    message starts with the parameter's name. Derived quantities are properties, so they can
    never go stale when a field is replaced with :func:`dataclasses.replace`.
    """

    wheel_radius: float = _p(
        0.75, 'm', 'R', 'rolling radius of the tyre (wheel centre height)',
        'positive', 10.0, 'published', low=LENGTH_FLOOR)
    wheel_mass: float = _p(
        35.0, 'kg', 'M2', 'mass of the outer wheel: rim, tyre, rim gear',
        'positive', 1e4, 'published', low=MASS_FLOOR)
    wheel_inertia: float = _p(
        17.7, 'kg m^2', 'J2', 'moment of inertia of the outer wheel about its axle',
        'positive', 1e5, 'estimate', low=INERTIA_FLOOR)
    body_mass: float = _p(
        130.0, 'kg', 'M1', 'mass of everything on the inner frame: frame, engine, 80 kg rider',
        'positive', 1e4, 'published', low=MASS_FLOOR)
    body_cog_distance: float = _p(
        0.30, 'm', 'rho1', 'distance |O G1| from the wheel centre to the inner body CoG',
        'positive', 10.0, 'estimate', low=LENGTH_FLOOR)
    body_cog_angle: float = _p(
        math.pi / 2, 'rad', 'alpha', 'angle of O G1 in the frame axes; pi/2 puts G1 below O '
        'at theta1 = 0', 'range', 2 * math.pi, 'estimate', low=-2 * math.pi)
    body_inertia: float = _p(
        12.0, 'kg m^2', 'J1', 'moment of inertia of the inner body about its CoG G1',
        'positive', 1e5, 'estimate', low=INERTIA_FLOOR)
    rim_drive_radius: float = _p(
        0.70, 'm', 'Ri', 'pitch radius of the internal gear on the rim',
        'positive', 10.0, 'estimate', low=LENGTH_FLOOR)
    pinion_radius: float = _p(
        0.05, 'm', 'r', 'pitch radius of the driving pinion (must be < Ri)',
        'positive', 10.0, 'estimate', low=LENGTH_FLOOR)
    gear_ratio: float = _p(
        5.0, '1', 'ie3', 'reduction from engine shaft to pinion (engine turns ie3 times faster)',
        'positive', 1e3, 'estimate')
    pinion_inertia: float = _p(
        0.002, 'kg m^2', 'J3', 'moment of inertia of the pinion about its axis (0 = massless)',
        'nonnegative', 1e3, 'estimate')
    engine_inertia: float = _p(
        0.003, 'kg m^2', 'Je', 'moment of inertia of the engine rotor and clutch (0 = massless)',
        'nonnegative', 1e3, 'estimate')
    drivetrain_efficiency: float = _p(
        0.95, '1', 'eta', 'drivetrain efficiency, engine shaft to rim: the wheel gets eta * ne * '
        'Ce in drive, the engine eta times the power it absorbs in overrun; 1 = lossless',
        'range', 1.0, 'estimate', low=0.5)
    rolling_resistance_length: float = _p(
        0.009, 'm', 's', 'rolling resistance arm: couple Crr = s * Fy opposing the rolling',
        'nonnegative', 1.0, 'estimate')
    air_drag_coefficient: float = _p(
        0.35, 'kg/m', 'k*S', 'air drag F = k*S*v^2 (k aerodynamic coefficient, S frontal area)',
        'nonnegative', 100.0, 'estimate')
    drag_height: float = _p(
        0.0, 'm', 'h', 'height above the road at which air drag acts on the frame and rider; '
        '0 = at the wheel centre (the vehicle\'s own wheel_radius)', 'nonnegative', 10.0,
        'estimate')
    bearing_damping: float = _p(
        0.5, 'N m s/rad', 'c', 'viscous damping of the frame-to-wheel rollers',
        'nonnegative', 1e4, 'estimate')
    friction_coefficient: float = _p(
        0.9, '1', 'mu_s', 'static tyre-road friction coefficient: the tyre rolls without slip '
        'while |Fx| <= mu_s * Fy (dry asphalt, peak: Wong, Theory of Ground Vehicles, '
        'table 1.3)', 'positive', 5.0, 'published')
    kinetic_friction_coefficient: float = _p(
        0.75, '1', 'mu_k', 'kinetic (sliding) tyre-road friction coefficient, 0 < mu_k <= mu_s: '
        'a sliding tyre gets Fx = -mu_k * Fy * sign(slip_speed) (dry asphalt, sliding: Wong, '
        'table 1.3)', 'positive', 5.0, 'published')
    road_grade: float = _p(
        0.0, 'rad', 'gamma', 'grade of the road under the vehicle, positive when it rises '
        'forward (+x); x is measured along the road, theta1 from its normal', 'range', 1.0,
        'standard', low=-1.0)
    gravity: float = _p(
        9.81, 'm/s^2', 'g', 'gravitational acceleration',
        'positive', 100.0, 'standard')
    max_engine_torque: float = _p(
        10.0, 'N m', 'Ce_max', 'largest drive couple magnitude of the engine',
        'positive', 1e5, 'estimate')
    max_engine_power: float = _p(
        6000.0, 'W', 'Pe_max', 'largest drive power of the engine, Ce * omega_engine',
        'positive', 1e7, 'published')
    max_engine_speed: float = _p(
        300.0 * math.pi, 'rad/s', 'we_max', 'rev limiter: no drive couple beyond this engine '
        'speed (relative to the frame); 9000 rpm, a small motorcycle traction motor; 1e9 = '
        'no limit', 'positive', 1e9, 'published')
    max_engine_braking_torque: float = _p(
        10.0, 'N m', 'Cr_max', 'largest engine-braking (regeneration) couple magnitude, '
        'Ce * omega_engine < 0', 'positive', 1e5, 'estimate')
    max_engine_braking_power: float = _p(
        6000.0, 'W', 'Pr_max', 'largest engine-braking (regeneration) power magnitude',
        'positive', 1e7, 'estimate')
    engine_curve_speed_1: float = _p(
        0.0, 'rad/s', 'we_1', 'torque-speed table, point 1: engine speed',
        'nonnegative', 1e9, 'estimate')
    engine_curve_fraction_1: float = _p(
        1.0, '1', 'f_1', 'torque-speed table, point 1: largest drive couple / max_engine_torque',
        'range', 1.0, 'estimate')
    engine_curve_speed_2: float = _p(
        75.0 * math.pi, 'rad/s', 'we_2', 'torque-speed table, point 2: engine speed',
        'nonnegative', 1e9, 'estimate')
    engine_curve_fraction_2: float = _p(
        1.0, '1', 'f_2', 'torque-speed table, point 2: largest drive couple / max_engine_torque',
        'range', 1.0, 'estimate')
    engine_curve_speed_3: float = _p(
        150.0 * math.pi, 'rad/s', 'we_3', 'torque-speed table, point 3: engine speed',
        'nonnegative', 1e9, 'estimate')
    engine_curve_fraction_3: float = _p(
        1.0, '1', 'f_3', 'torque-speed table, point 3: largest drive couple / max_engine_torque',
        'range', 1.0, 'estimate')
    engine_curve_speed_4: float = _p(
        225.0 * math.pi, 'rad/s', 'we_4', 'torque-speed table, point 4: engine speed',
        'nonnegative', 1e9, 'estimate')
    engine_curve_fraction_4: float = _p(
        1.0, '1', 'f_4', 'torque-speed table, point 4: largest drive couple / max_engine_torque',
        'range', 1.0, 'estimate')
    engine_curve_speed_5: float = _p(
        300.0 * math.pi, 'rad/s', 'we_5', 'torque-speed table, point 5: engine speed',
        'nonnegative', 1e9, 'estimate')
    engine_curve_fraction_5: float = _p(
        1.0, '1', 'f_5', 'torque-speed table, point 5: largest drive couple / max_engine_torque',
        'range', 1.0, 'estimate')
    max_brake_torque: float = _p(
        600.0, 'N m', 'Cb_max', 'largest brake couple of the frame on the wheel',
        'positive', 1e6, 'estimate')

    def __post_init__(self) -> None:
        """Validate every field and the cross-field rules."""
        for spec in PARAMETER_SPECS:
            # object.__setattr__ because the dataclass is frozen; this normalises ints to float.
            object.__setattr__(self, spec.name, spec.check(getattr(self, spec.name)))
        if not self.pinion_radius < self.rim_drive_radius:
            msg = (f'pinion_radius: must be < rim_drive_radius ({self.rim_drive_radius!r} m), '
                   f'got {self.pinion_radius!r}')
            raise ParameterError(msg)
        if not self.rim_drive_radius < self.wheel_radius:
            msg = (f'rim_drive_radius: must be < wheel_radius ({self.wheel_radius!r} m): the '
                   f'gear is inside the wheel, got {self.rim_drive_radius!r}')
            raise ParameterError(msg)
        if not self.body_cog_distance < self.rim_drive_radius:
            msg = (f'body_cog_distance: must be < rim_drive_radius ({self.rim_drive_radius!r} '
                   f'm): the inner body lies inside the rim and its gear, got '
                   f'{self.body_cog_distance!r}')
            raise ParameterError(msg)
        if not self.kinetic_friction_coefficient <= self.friction_coefficient:
            msg = (f'kinetic_friction_coefficient: must be <= friction_coefficient '
                   f'({self.friction_coefficient!r}, the static one), got '
                   f'{self.kinetic_friction_coefficient!r}')
            raise ParameterError(msg)
        for k in range(2, CURVE_POINTS + 1):
            before = getattr(self, f'engine_curve_speed_{k - 1}')
            speed = getattr(self, f'engine_curve_speed_{k}')
            if not speed > before:
                msg = (f'engine_curve_speed_{k}: must be > engine_curve_speed_{k - 1} '
                       f'({before!r} rad/s): the table\'s speeds increase, got {speed!r}')
                raise ParameterError(msg)

    @classmethod
    def from_mapping(cls, values: Mapping[str, object]) -> MonowheelParams:
        """Build from a mapping of parameter names to values; missing keys take the defaults.

        Raises :class:`ParameterError` for an unknown key (a typo must never silently fall back
        to the default) and for any invalid value.
        """
        unknown = sorted(set(values) - set(PARAMETER_NAMES))
        if unknown:
            msg = (f'{unknown[0]}: unknown vehicle parameter (known: '
                   f'{", ".join(PARAMETER_NAMES)})')
            raise ParameterError(msg)
        # The names were checked against the fields above; mypy cannot tie a dict's keys to
        # the dataclass's keyword parameters.
        return cls(**values)  # type: ignore[arg-type]

    def to_dict(self) -> dict[str, float]:
        """Return the parameters as a plain ``{name: value}`` dict, in declaration order."""
        return {spec.name: getattr(self, spec.name) for spec in PARAMETER_SPECS}

    # Derived quantities (paper symbols in brackets).

    @property
    def total_mass(self) -> float:
        """Total mass M = M1 + M2 [kg]."""
        return self.body_mass + self.wheel_mass

    @property
    def system_cog_distance(self) -> float:
        """Distance rho of the whole vehicle's CoG from O, M*rho = M1*rho1 [m] (paper's rho)."""
        return self.body_mass * self.body_cog_distance / self.total_mass

    @property
    def pinion_ratio(self) -> float:
        """n3 = Ri / r: pinion turns per wheel turn, both relative to the frame [1]."""
        return self.rim_drive_radius / self.pinion_radius

    @property
    def engine_ratio(self) -> float:
        """Ne = ie3 * Ri / r: engine turns per wheel turn, both relative to the frame [1]."""
        return self.gear_ratio * self.rim_drive_radius / self.pinion_radius

    @property
    def pendulum_moment(self) -> float:
        """M1 * g * rho1: the largest gravity couple the inner body can resist [N m]."""
        return self.body_mass * self.gravity * self.body_cog_distance

    @property
    def effective_drag_height(self) -> float:
        """Height above the road at which air drag acts [m]: ``drag_height``, or 0 -> R."""
        return self.drag_height if self.drag_height > 0.0 else self.wheel_radius

    @functools.cached_property
    def envelope(self) -> Envelope:
        """The engine's and the brake's limits as numbers (:class:`.powertrain.Envelope`)."""
        return build_envelope(self)


def _collect_specs() -> tuple[ParamSpec, ...]:
    specs = []
    for f in dataclasses.fields(MonowheelParams):
        spec = dataclasses.replace(f.metadata['spec'], name=f.name)
        specs.append(spec)
    return tuple(specs)


#: Every vehicle parameter, in declaration order.
PARAMETER_SPECS: tuple[ParamSpec, ...] = _collect_specs()
PARAMETER_NAMES: tuple[str, ...] = tuple(s.name for s in PARAMETER_SPECS)
