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
"""Rider-safety supervisor: bounds on the wheel couple that keep the frame near hanging.

The frame hangs from the axle as a pendulum (:class:`~monowheel_sim.control.vehicle.
FramePendulum`). Normalised by its pendulum moment P, with ``u`` the frame's non-gravity couple
over P and ``I`` its effective inertia, a couple ``u`` held constant from now on conserves

    E(psi, psi') = I psi'^2 / (2 P) + (1 - cos psi) - u psi.

The frame therefore never passes ``hi`` if ``E(hi, 0) >= E(psi, psi')`` (it turns back before:
``E`` is continuous and ``E(psi, 0) <= E(psi, psi')``), and never passes ``lo`` if
``E(lo, 0) >= E(psi, psi')``. Both conditions are linear in ``u``:

    u <= (cos psi - cos hi - K) / (hi - psi)          (K = I psi'^2 / (2 P))
    u >= (cos lo - cos psi + K) / (psi - lo)

so the set of safe couples is an interval, computed in closed form every control period. A
couple that is safe now stays safe (the frame's energy about it is conserved, and bearing
damping only lowers it), so the supervisor can always keep the one it chose last: the bound is
invariant rather than a one-step check, which is what stops a step input's overshoot and a hard
stop from looping the rider. With ``lo = -L``, ``hi = L``, ``L = max_frame_angle - margin``;
the margin covers what the reduced model leaves out (m12 and k vary with the angle, the normal
force with the frame's acceleration, the brake's couple vanishes when it locks at a standstill).

If the interval is empty (the frame already carries too much energy), the bound that protects
the side the frame is swinging towards wins. Beyond a limit already, the bound that would keep
it from passing that limit does not exist: the supervisor asks for the largest couple back, the
end of the actuators' range ``couple_range`` (so every bound is finite when the range is).

**Safe to release.** That guarantee lasts while the couple is held. When the controller's
couples stop arriving (the sim outpaces the controller, the controller dies, the sim's command
timeout zeroes them), the frame coasts: zero wheel couple, and a frame couple ``u0 = coast / P``
that varies only with the speed (drag and rolling resistance through m12 / m22, the bearing).
Coasting conserves

    E0(psi, psi') = I psi'^2 / (2 P) + (1 - cos psi) - u0 psi,

so the coasting frame stays within ``A`` if ``E0 <= e0(A) = 1 - cos A - |u0| A`` (the lower of
``E0(A, 0)`` and ``E0(-A, 0)``). At rest that holds at every angle within ``A``; at speed drag
holds the coasting frame forward, so a frame tilted back (braking) swings further forward when
released than it was back: the angles at rest from which a release is safe are
``[a_lo, a_hi]`` (:func:`coast_tilt_limits`), narrower than ``[-A, A]`` on the braking side.

Along the orbit of a held couple ``E0 = E + (u - u0) psi`` is linear in ``psi``, so it is
largest at a turning point of the orbit, where the frame is at rest. A held couple whose orbit
stays within ``[a_lo, a_hi]`` can therefore be released at any moment of the hold, however
long the hold and however late the release, and the frame stays within ``A``. That is the
interval above with ``lo = max(-L, a_lo)``, ``hi = min(L, a_hi)`` and ``A = max_frame_angle``
(``coast_limit`` of :func:`frame_bounds`): one closed form covers holding and releasing.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from .vehicle import FramePendulum

__all__ = ['CoupleBounds', 'coast_energy', 'coast_level', 'coast_tilt_limits', 'frame_bounds',
           'frame_gains']


@dataclass(frozen=True)
class CoupleBounds:
    """Safe interval of the wheel couple [N m]: ``low <= tau <= high``.

    ``empty`` is True when no constant couple keeps the frame within the limit (then
    ``low == high`` is the best one, protecting the side the frame swings towards).
    """

    low: float
    high: float
    empty: bool = False

    def clip(self, tau: float) -> float:
        """Return ``tau`` [N m] limited to the interval."""
        return min(max(tau, self.low), self.high)


def coast_energy(pendulum: FramePendulum) -> float:
    """Return the coasting frame's energy ``E0`` [1: in units of P * 1 rad] (module docstring)."""
    P = pendulum.pendulum_moment
    u0 = pendulum.coast / P
    kinetic = 0.5 * pendulum.inertia * (pendulum.rate * pendulum.rate) / P
    return kinetic + 1.0 - math.cos(pendulum.psi) - u0 * pendulum.psi


def coast_level(pendulum: FramePendulum, limit: float) -> float:
    """``e0(limit)`` [1]: the coasting frame stays within ``limit`` [rad] if ``E0 <= e0``."""
    return 1.0 - math.cos(limit) - abs(pendulum.coast / pendulum.pendulum_moment) * limit


def coast_tilt_limits(pendulum: FramePendulum, limit: float) -> tuple[float, float]:
    """Return the frame angles (lowest, highest) [rad] that are coast-safe at rest.

    From any angle in the range the frame, released at rest to coast, stays within ``limit``
    [rad, in (0, pi/2]]. On the side drag holds the coasting frame towards (forward at forward
    speed) it is ``limit`` itself; on the other it is the angle ``a`` with ``E0(a, 0) =
    e0(limit)``, by bisection. If even hanging is not coast-safe (the coasting frame's own
    equilibrium is beyond ``limit``), there is no such angle and the range is (0, 0).
    """
    P = pendulum.pendulum_moment
    u0 = pendulum.coast / P
    level = coast_level(pendulum, limit)
    if level <= 0.0:
        return 0.0, 0.0
    drag = abs(u0)
    lo, hi = 0.0, limit  # 1 - cos a + drag * a is increasing on [0, limit]
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if 1.0 - math.cos(mid) + drag * mid <= level:
            lo = mid
        else:
            hi = mid
    # u0 < 0 (forward speed): the coasting frame hangs forward, the backward tilt is limited.
    return (-limit, lo) if u0 <= 0.0 else (-lo, limit)


def frame_bounds(pendulum: FramePendulum, limit: float,
                 couple_range: tuple[float, float] = (-math.inf, math.inf),
                 coast_limit: float | None = None) -> CoupleBounds:
    """Wheel-couple interval [N m] that keeps |psi| <= ``limit`` [rad, in (0, pi)] forever.

    The bounds on the normalised frame couple ``u`` (module docstring) are turned into wheel
    couples with ``tau = (external - P u) / k``: the lower bound of ``u`` (frame pushed
    forward) limits drive, the upper bound (pushed backward) limits braking.

    ``coast_limit`` [rad, in (0, pi/2]], if given: the held couple's orbit also stays within
    the angles from which a release to coast keeps the frame within ``coast_limit``
    (:func:`coast_tilt_limits`), so that the couple is safe to release at any moment while it
    is held. (Ignored when no angle is coast-safe, far beyond any steady speed.)

    ``couple_range`` = (lowest, highest) wheel couple [N m] the actuators can give, at most
    (the controller passes its finite actuator range; the default is unbounded). The interval
    is limited to it: beyond a limit the protecting bound is the range end that pushes the
    frame back, and an interval outside the range collapses to the range end nearest to it
    (the best the actuators can do). The result is finite whenever the range and the pendulum's
    coefficients are.
    """
    if not 0.0 < limit < math.pi:
        msg = f'limit: must be in (0, pi) rad, got {limit!r}'
        raise ValueError(msg)
    lowest, highest = couple_range
    if not lowest <= highest:
        msg = (f'couple_range: must be (lowest, highest) with lowest <= highest, '
               f'got {couple_range!r}')
        raise ValueError(msg)
    lo_angle, hi_angle = -limit, limit
    if coast_limit is not None:
        a_lo, a_hi = coast_tilt_limits(pendulum, coast_limit)
        if a_lo < a_hi:
            lo_angle, hi_angle = max(lo_angle, a_lo), min(hi_angle, a_hi)
    psi = pendulum.psi
    P = pendulum.pendulum_moment
    # rate * rate, not rate**2: a float power raises OverflowError where a product gives inf.
    kinetic = 0.5 * pendulum.inertia * (pendulum.rate * pendulum.rate) / P
    eps = 1e-6
    # Beyond a limit already: ask for the largest couple back (the end of the range).
    u_high = ((math.cos(psi) - math.cos(hi_angle) - kinetic) / (hi_angle - psi)
              if psi < hi_angle - eps else -math.inf)
    u_low = ((math.cos(lo_angle) - math.cos(psi) + kinetic) / (psi - lo_angle)
             if psi > lo_angle + eps else math.inf)
    # Drive lowers u (tau = (external - P u) / k, k > 0): u_low bounds drive, u_high braking.
    tau_high = pendulum.wheel_couple(P * u_low) if math.isfinite(u_low) else lowest
    tau_low = pendulum.wheel_couple(P * u_high) if math.isfinite(u_high) else highest
    tau_low = min(max(tau_low, lowest), highest)
    tau_high = min(max(tau_high, lowest), highest)
    if tau_low <= tau_high:
        return CoupleBounds(tau_low, tau_high)
    # Empty: protect the side the frame swings towards (its rate's sign; at rest, its side).
    towards_back = pendulum.rate > 0.0 or (pendulum.rate == 0.0 and psi > 0.0)
    best = tau_low if towards_back else tau_high
    return CoupleBounds(best, best, empty=True)


def frame_gains(pendulum: FramePendulum, stiffness_ratio: float,
                damping_ratio: float) -> tuple[float, float]:
    """Gains of the frame loop ``tau = K_tilt * (psi - psi_cmd) + K_rate * psi'``.

    Returns (K_tilt [N m/rad], K_rate [N m s/rad]). Linearised about hanging the frame obeys
    ``I psi'' = -(P + k K_tilt) psi - k K_rate psi'``: ``K_tilt = stiffness_ratio * P / k``
    adds ``stiffness_ratio`` times the gravity stiffness P, and ``K_rate`` gives the swing
    (the slosh after a speed change) the damping ratio ``damping_ratio``. A frame tilted or
    swinging backward (psi, psi' > 0) gets drive, which pushes it forward.
    """
    k = pendulum.gain
    k_tilt = stiffness_ratio * pendulum.pendulum_moment / k
    stiffness = pendulum.pendulum_moment + k * k_tilt
    k_rate = 2.0 * damping_ratio * math.sqrt(stiffness * pendulum.inertia) / k
    return k_tilt, k_rate
