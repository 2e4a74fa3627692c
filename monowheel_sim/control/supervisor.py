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

The frame therefore never passes ``+L`` if ``E(L, 0) >= E(psi, psi')`` (it turns back before:
``E`` is continuous and ``E(psi, 0) <= E(psi, psi')``), and never passes ``-L`` if
``E(-L, 0) >= E(psi, psi')``. Both conditions are linear in ``u``:

    u <= (cos psi - cos L - K) / (L - psi)          (K = I psi'^2 / (2 P))
    u >= -(cos psi - cos L - K) / (L + psi)

so the set of safe couples is an interval, computed in closed form every control period. A
couple that is safe now stays safe (the frame's energy about it is conserved, and bearing
damping only lowers it), so the supervisor can always keep the one it chose last: the bound is
invariant rather than a one-step check, which is what stops a step input's overshoot and a hard
stop from looping the rider. ``L`` is ``max_frame_angle - margin``; the margin covers what the
reduced model leaves out (m12 and k vary with the angle, the normal force with the frame's
acceleration, the brake's couple vanishes when it locks at a standstill).

If the interval is empty (the frame already carries too much energy), the bound that protects
the side the frame is swinging towards wins.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from .vehicle import FramePendulum

__all__ = ['CoupleBounds', 'frame_bounds', 'frame_gains']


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


def frame_bounds(pendulum: FramePendulum, limit: float) -> CoupleBounds:
    """Wheel-couple interval [N m] that keeps |psi| <= ``limit`` [rad, in (0, pi)] forever.

    The bounds on the normalised frame couple ``u`` (module docstring) are turned into wheel
    couples with ``tau = (external - P u) / k``: the lower bound of ``u`` (frame pushed
    forward) limits drive, the upper bound (pushed backward) limits braking.
    """
    if not 0.0 < limit < math.pi:
        msg = f'limit: must be in (0, pi) rad, got {limit!r}'
        raise ValueError(msg)
    psi = pendulum.psi
    P = pendulum.pendulum_moment
    kinetic = 0.5 * pendulum.inertia * pendulum.rate**2 / P
    slack = math.cos(psi) - math.cos(limit) - kinetic
    eps = 1e-6
    # Beyond a limit already: ask for the largest couple back (-inf/+inf, clipped later).
    u_high = slack / (limit - psi) if psi < limit - eps else -math.inf
    u_low = -slack / (limit + psi) if psi > -limit + eps else math.inf
    # Drive lowers u (tau = (external - P u) / k, k > 0): u_low bounds drive, u_high braking.
    tau_high = pendulum.wheel_couple(P * u_low) if math.isfinite(u_low) else -math.inf
    tau_low = pendulum.wheel_couple(P * u_high) if math.isfinite(u_high) else math.inf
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
