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
"""Model quantities the controller needs: mass matrix, frame pendulum, cruise and feed-forward.

Everything here follows ``docs/model.md`` (full variant) and the signs of
:mod:`monowheel_sim.model.dynamics`:

* ``tau`` is the **wheel couple** [N m] of the drivetrain on the wheel, forward positive: the
  engine gives ``eta * ne * Ce`` in drive and ``ne * Ce / eta`` in overrun (``eta`` the
  drivetrain's efficiency), the brake ``-Cb`` while the wheel turns forward relative to the
  frame. The frame receives ``-tau`` (a drive couple tilts it forward, theta1 < 0; braking
  tilts it backward, theta1 > 0).
* ``psi`` is the frame's angle from hanging, ``psi = alpha + theta1 - pi/2`` wrapped to
  (-pi, pi] (equal to theta1 for the default alpha = pi/2); gravity gives the frame the couple
  ``-P * sin(psi)`` with the pendulum moment ``P = M1 * g * rho1``.

Eliminating the wheel's acceleration from the two equations of motion (paper eq. 18,
corrected) leaves the frame as a pendulum driven by the wheel couple::

    I_eff * theta1'' = -P sin(psi) - k * tau + k * D + (m12 / m22) * (C_ext - V) - H

    I_eff = det(M) / m22,   k = (m22 + m12) / m22,   D = c * (theta2' - theta1'),
    C_ext = s * (M1 + M2) * g * sign(v) + R * kS * v |v|,   V = M1 R rho1 cos(phi) theta1'^2,
    H = (h - R) * kS * v |v|

(``D`` the bearing damping, ``C_ext`` the external resisting couple with the static normal
force, ``V`` the velocity product of the wheel equation, ``H`` the moment about the axle of the
air drag acting at the height ``h`` above the road, ``effective_drag_height``, on the frame).
The controller's supervisor works on that reduced pendulum, with its coefficients evaluated at
the current state.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math

from ..model import MonowheelModel, MonowheelParams, cruise
from ..model.dynamics import Coefficients, engine_speed
from ..model.measures import frame_angle, wrap_angle

__all__ = ['FramePendulum', 'VehicleConstants', 'wrap_angle']


@dataclass(frozen=True)
class FramePendulum:
    """The frame's reduced pendulum at one state (SI units; see the module docstring).

    ``external`` is the couple on the frame [N m] that does not depend on ``tau``:
    ``k * D + (m12 / m22) * (C_ext - V) - H``. The frame's total non-gravity couple is
    ``external - k * tau``. ``coast`` [N m] is the part of ``external`` that a coasting vehicle
    (tau = 0) holds for many swings: ``k * c * theta2' + (m12 / m22) * C_ext - H``, without the
    frame rate's share of the bearing damping (it only takes energy out) and without the
    velocity product ``V`` (the wheel's reaction to the swing, which averages out over it).
    """

    psi: float
    rate: float
    inertia: float
    gain: float
    external: float
    pendulum_moment: float
    coast: float = 0.0

    def frame_couple(self, tau: float) -> float:
        """Non-gravity couple on the frame [N m] (positive tilts backward) for wheel couple tau."""
        return self.external - self.gain * tau

    def wheel_couple(self, frame_couple: float) -> float:
        """Inverse of :meth:`frame_couple`: the wheel couple [N m] that gives it."""
        return (self.external - frame_couple) / self.gain


@dataclass(frozen=True)
class VehicleConstants:
    """Constant coefficients of the full model that the controller uses.

    ``c`` is the model's own :class:`~monowheel_sim.model.dynamics.Coefficients` of the
    vehicle (``MonowheelModel(params).c``, full variant): the mass matrix (``docs/model.md``)
    has ``m11``, ``m22`` [kg m^2] constant and ``m12 = m12c - m12s * sin(alpha + theta1)``.
    ``ne`` is the engine-to-wheel ratio, ``pendulum_moment`` P = M1 g rho1 [N m]. Every
    coefficient below is read from ``c``, none is derived again here; ``params`` serves the
    model's own functions (:func:`~monowheel_sim.model.cruise`, the envelope).
    """

    params: MonowheelParams
    c: Coefficients

    @classmethod
    def from_params(cls, params: MonowheelParams) -> VehicleConstants:
        """Take the coefficients of the model of ``params`` (full variant)."""
        return cls(params, MonowheelModel(params, 'full').c)

    @property
    def m11(self) -> float:
        """Frame-row inertia [kg m^2]."""
        return self.c.m11

    @property
    def m12c(self) -> float:
        """Constant part of m12 (the drivetrain rotors) [kg m^2]."""
        return self.c.m12c

    @property
    def m12s(self) -> float:
        """M1 rho1 R, the amplitude of m12's angle-dependent part [kg m^2]."""
        return self.c.m12s

    @property
    def m22(self) -> float:
        """Wheel-row inertia [kg m^2]."""
        return self.c.m22

    def engine_speed(self, state: Sequence[float]) -> float:
        """Engine speed relative to the frame [rad/s], finite for any finite rates.

        The model's :func:`~monowheel_sim.model.dynamics.engine_speed`, clamped to +-1e300:
        a product of huge finite rates can overflow, and at such a speed the power limit leaves
        no engine couple anyway.
        """
        return min(max(engine_speed(self.c, state), -1e300), 1e300)

    @property
    def ne(self) -> float:
        """Engine turns per wheel turn relative to the frame, ne = ie3 * Ri / r [1]."""
        return self.c.ne

    @property
    def pendulum_moment(self) -> float:
        """P = M1 * g * rho1 [N m] (the coefficients' ``gravity_moment``)."""
        return self.c.gravity_moment

    def m12(self, theta1: float) -> float:
        """Off-diagonal mass-matrix term at frame angle theta1 [kg m^2]."""
        return self.c.m12c - self.c.m12s * math.sin(self.c.alpha + theta1)

    def psi(self, theta1: float) -> float:
        """Frame angle from hanging [rad], wrapped to (-pi, pi] (:func:`frame_angle`)."""
        return frame_angle(self.c.alpha, theta1)

    def external_couple(self, speed: float) -> float:
        """Resisting couple on the wheel at ``speed`` [m/s] (static normal force) [N m].

        Rolling resistance ``s * (M1 + M2) * g`` opposing the motion (0 at rest, where it is
        static) plus air drag ``R * kS * v |v|`` (the coefficients' ``s``, ``weight``, ``R``
        and ``drag``).
        """
        c = self.c
        return self.rolling_couple(speed) + c.R * c.drag * speed * abs(speed)

    def rolling_couple(self, wheel_rate: float) -> float:
        """Return rolling resistance ``s * (M1 + M2) * g`` [N m] opposing theta2' (0 at rest)."""
        rolling = self.c.s * self.c.weight
        return math.copysign(rolling, wheel_rate) if wheel_rate != 0.0 else 0.0

    def frame_external(self, speed: float) -> float:
        """C_ext + H [N m]: what the frame balances against gravity in a steady state."""
        return self.external_couple(speed) + self.drag_moment(speed)

    def drag_moment(self, speed: float) -> float:
        """H = (h - R) * kS * v |v| [N m]: the air drag's moment about the axle on the frame.

        ``h`` is the drag height (``effective_drag_height``); 0 when drag acts at the wheel
        centre. A positive H tilts the frame forward, like a drive couple. ``h - R`` is the
        coefficients' ``drag_arm``.
        """
        return self.c.drag_arm * self.c.drag * speed * abs(speed)

    def pendulum(self, state: Sequence[float]) -> FramePendulum:
        """Return the frame's reduced pendulum at a state (theta1, theta2, theta1', theta2').

        Or the model's 8 values with the tyre: the air drag then acts at the wheel centre's
        speed along the road ``R theta2' + slip_speed``, rolling resistance opposes theta2'.
        The pendulum is the rolling tyre's (a sliding or flying tyre changes the frame's
        coupling to the road; the supervisor's margin does not cover that, see docs/control.md).
        """
        th1, w1, w2 = state[0], state[2], state[3]
        c = self.c
        speed = c.R * w2 + (state[5] if len(state) >= 8 else 0.0)
        phi = c.alpha + th1
        m12 = c.m12c - c.m12s * math.sin(phi)
        det = c.m11 * c.m22 - m12 * m12
        k = (c.m22 + m12) / c.m22
        damping = c.damping * (w2 - w1)
        c_ext = self.rolling_couple(w2) + c.R * c.drag * speed * abs(speed)
        velocity_product = c.m12s * math.cos(phi) * w1 * w1
        drag_moment = self.drag_moment(speed)
        external = k * damping + (m12 / c.m22) * (c_ext - velocity_product) - drag_moment
        coast = k * c.damping * w2 + (m12 / c.m22) * c_ext - drag_moment
        return FramePendulum(self.psi(th1), w1, det / self.m22, k, external,
                             self.pendulum_moment, coast)

    # ------------------------------------------------------------------ feed-forward

    def cruise_couple(self, speed: float) -> float:
        """Wheel couple [N m] that holds ``speed`` [m/s] steady (``model.cruise``), signed.

        What the drivetrain gives the wheel in :func:`monowheel_sim.model.cruise`, ``eta * ne *
        Ce``: rolling resistance, air drag and the bearing loss. Beyond the frame's pendulum
        moment (no steady cruise) it is capped there.
        """
        p = self.params
        v = abs(speed)
        try:
            tau = self.c.eta * self.ne * cruise(p, v).engine_torque
        except ValueError:
            tau = self.pendulum_moment + self.c.damping * v / self.c.R
        return math.copysign(tau, speed)

    def acceleration_couple(self, acceleration: float) -> float:
        """Extra wheel couple [N m] for a steady acceleration [m/s^2] (frame at rest relative).

        With theta1'' = 0 the wheel equation gives ``tau = m22 * theta2'' + C_ext + D``.
        """
        return self.m22 * acceleration / self.c.R

    @property
    def tilt_inertia(self) -> float:
        """m12 (at hanging) + m22 [kg m^2]: what the frame's tilt accelerates, see below."""
        return self.m12(0.5 * math.pi - self.c.alpha) + self.m22

    def quasi_static_tilt(self, speed: float, acceleration: float = 0.0,
                          external: float | None = None) -> float:
        """Frame angle from hanging [rad] at ``speed`` [m/s] and steady ``acceleration``.

        With theta1'' = 0 the frame balances gravity against the external couple, the drag's
        moment and the vehicle's acceleration: ``-P sin(psi) = C_ext + H + (m12 + m22) * a / R``
        (erratum 3 of docs/model.md for a = 0; m12 at hanging). ``external`` replaces
        C_ext(speed) + H(speed) [N m] (:meth:`frame_external`). Beyond the pendulum moment it
        returns -+pi/2 (no steady state exists).
        """
        c_ext = self.frame_external(speed) if external is None else external
        couple = c_ext + self.tilt_inertia * acceleration / self.c.R
        ratio = max(-1.0, min(1.0, couple / self.pendulum_moment))
        return -math.asin(ratio)

    def acceleration_at_tilt(self, psi: float, external: float) -> float:
        """Inverse of :meth:`quasi_static_tilt`: the steady acceleration [m/s^2] at tilt psi.

        ``external`` is the frame's external couple C_ext + H [N m] (:meth:`frame_external`);
        ``psi`` in [-pi/2, pi/2] [rad].
        """
        couple = -self.pendulum_moment * math.sin(psi) - external
        return couple * self.c.R / self.tilt_inertia
