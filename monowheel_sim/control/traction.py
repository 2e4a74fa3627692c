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
"""Traction control: the tyre's contact as the controller measures it, and what it does then.

The tyre rolls, slides or flies (``docs/model.md``). The controller tells which from what it
receives, exactly, without assuming rolling: the wheel centre's speed along the road ``v``
(odom's twist linear x, the model's ``x_dot = R theta2' + slip_speed``) against the wheel's
``R theta2'`` (joint_states), and the wheel centre's height above ``R`` (odom's pose z minus
R, the model's ``clearance``):

    slip_speed = v - R theta2'      (positive in a braking skid: the wheel turns too slowly)

A slip speed beyond ``slip_speed_threshold`` is sliding; a clearance beyond
:data:`FLIGHT_CLEARANCE` is flight. Sliding in the direction of travel (``slip_speed * v >
0``: the wheel turns slower than the road goes by) is a **skid**, against it (the wheel turns
faster) a **wheel-spin**.

The reaction, like an anti-lock brake and a traction control (:class:`TractionControl`):

* **Skid**: no couple that brakes the wheel (``tau`` of the sign opposite to the slip speed:
  the brake and engine braking are released) until the tyre rolls again. Friction at the
  contact spins the wheel back up to rolling.
* **Wheel-spin**: no couple that drives it (the drive is cut) until the tyre rolls again.
* **Flight**: zero couples. With the tyre off the road a wheel couple only spins the wheel
  against the frame, and a wheel turning at another speed than the road lands sliding.
* **Afterwards**: the couple that drove the slide is limited to ``skid_couple_ratio`` times
  the wheel couple in force when the slide began, a limit that relaxes back (its magnitude
  grows by a factor e every :data:`CAP_RELAX_S` of sim time) until it is beyond the actuators'
  range, so that the next attempt starts below what the road took and a grippier road is
  found again.

These limits act on the loops' request, **before** the frame supervisor: the supervisor still
has the last word on the couple (the brake couple acts between wheel and frame in a skid too,
so it still holds the frame; if the frame needs braking to stay within its limit, it gets it
and the tyre slides). A release to zero couples is always safe for the frame: every couple the
supervisor lets through is safe to release (``supervisor.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math

__all__ = [
    'CAP_RELAX_S',
    'FLIGHT',
    'FLIGHT_CLEARANCE',
    'ROLLING',
    'SKID',
    'SPIN',
    'TractionControl',
    'TyreReading',
    'read_tyre',
]

#: A wheel-centre height above ``R`` beyond this [m] is flight (1 mm: robust to a
#: sub-millimetre difference between the controller's wheel radius and the sim's).
FLIGHT_CLEARANCE = 1e-3
#: Time constant [s of sim time] of the relaxation of the couple limit after a slide.
CAP_RELAX_S = 2.0

#: What the tyre does, as :func:`read_tyre` measures it.
ROLLING = 'rolling'
SKID = 'skid'
SPIN = 'spin'
FLIGHT = 'flight'


@dataclass(frozen=True)
class TyreReading:
    """The tyre at one state sample, as the controller measures it (SI units, road axes).

    ``speed`` [m/s] is the wheel centre's speed along the road (odom), ``wheel_speed`` [m/s]
    ``R theta2'``, ``slip_speed`` [m/s] their difference (positive: the wheel turns slower
    than rolling), ``clearance`` [m] the wheel centre's height above ``R`` (0 in contact),
    ``clearance_rate`` [m/s] its rate. ``state`` is :data:`ROLLING`, :data:`SKID`,
    :data:`SPIN` or :data:`FLIGHT`. ``measured``: the state carried the tyre (8 values); with 4
    the tyre is taken to roll and nothing is measured.
    """

    speed: float
    wheel_speed: float
    slip_speed: float
    clearance: float
    clearance_rate: float
    state: str
    measured: bool

    @property
    def contact(self) -> str:
        """The model's name of the contact mode: ``rolling``, ``sliding`` or ``flight``."""
        return {SKID: 'sliding', SPIN: 'sliding'}.get(self.state, self.state)


def read_tyre(state: Sequence[float], radius: float, slip_threshold: float) -> TyreReading:
    """Measure the tyre at a state: 4 values (rolling taken) or the model's 8.

    The 8 values are the model's (theta1, theta2, theta1', theta2', slip, slip_speed,
    clearance, clearance_rate); controller_node builds them from joint_states and odom.
    ``radius`` [m] is R, ``slip_threshold`` [m/s] the slip speed beyond which the tyre slides.
    A negative clearance (odometry below the road) counts as 0.
    """
    wheel_speed = radius * state[3]
    if len(state) < 8:
        return TyreReading(wheel_speed, wheel_speed, 0.0, 0.0, 0.0, ROLLING, False)
    slip_speed = state[5]
    speed = wheel_speed + slip_speed
    clearance = max(state[6], 0.0)
    if clearance > FLIGHT_CLEARANCE:
        kind = FLIGHT
    elif abs(slip_speed) > slip_threshold:
        kind = SKID if slip_speed * speed > 0.0 else SPIN
    else:
        kind = ROLLING
    return TyreReading(speed, wheel_speed, slip_speed, clearance, state[7], kind, True)


class TractionControl:
    """The reaction to a tyre that does not roll (module docstring); pure, no ROS.

    Counters: ``skids``, ``spins``, ``flights`` (times the tyre left rolling that way, counted
    whether or not the reaction is on), ``interventions`` (updates in which the reaction
    changed the couple asked for).
    """

    def __init__(self) -> None:
        self.skids = 0
        self.spins = 0
        self.flights = 0
        self.interventions = 0
        self._last = ROLLING
        self._low = -math.inf  # most negative wheel couple allowed [N m]
        self._high = math.inf  # most positive [N m]
        self._time: float | None = None

    @property
    def limits(self) -> tuple[float, float]:
        """The learned wheel-couple limits (lowest, highest) [N m]; infinite: none."""
        return self._low, self._high

    def restart(self) -> None:
        """Forget the learned limits (a sim reset: another road, perhaps)."""
        self._low, self._high = -math.inf, math.inf
        self._time = None
        self._last = ROLLING

    def observe(self, time: float, tyre: TyreReading, command: float, ratio: float,
                couple_range: tuple[float, float]) -> None:
        """Take one sample: count a departure from rolling, learn and relax the limits.

        ``command`` [N m] is the wheel couple in force (the last one commanded), ``ratio`` the
        skid_couple_ratio, ``couple_range`` the actuators' widest wheel couples [N m]: a
        limit relaxed beyond them is dropped.
        """
        if self._time is not None and time > self._time:
            # (The exponent capped: a gap of 1e300 s must not overflow.)
            grow = math.exp(min((time - self._time) / CAP_RELAX_S, 100.0))
            self._low *= grow
            self._high *= grow
            if not self._low >= couple_range[0]:
                self._low = -math.inf
            if not self._high <= couple_range[1]:
                self._high = math.inf
        self._time = time
        kind = tyre.state
        if kind != self._last:
            if kind == FLIGHT:
                self.flights += 1
            elif kind in (SKID, SPIN) and self._last not in (SKID, SPIN):
                if kind == SKID:
                    self.skids += 1
                else:
                    self.spins += 1
                # The couple that drove the slide: of the sign opposite to the slip speed.
                if tyre.slip_speed > 0.0 and command < 0.0:
                    self._low = max(self._low, ratio * command)
                elif tyre.slip_speed < 0.0 and command > 0.0:
                    self._high = min(self._high, ratio * command)
        self._last = kind

    def limit(self, tyre: TyreReading, request: float) -> float:
        """Return the wheel couple [N m] the reaction lets through of ``request`` [N m].

        Within the learned limits; sliding, nothing of the sign opposite to the slip speed;
        flight, 0. Counts an intervention when the couple changes.
        """
        tau = min(max(request, self._low), self._high)
        if tyre.state == FLIGHT:
            tau = 0.0
        elif tyre.state in (SKID, SPIN):
            tau = max(tau, 0.0) if tyre.slip_speed > 0.0 else min(tau, 0.0)
        if tau != request:
            self.interventions += 1
        return tau
