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
"""The speed controller: a speed loop over a frame-tilt loop, with the safety supervisor.

One :meth:`SpeedController.update` per control period turns a speed set-point [m/s] and the
measured state into the couples to command (engine Ce [N m], forward positive; brake
Cb >= 0 [N m]). The vehicle accelerates by tilting its frame: the wheel couple ``tau`` (forward
positive, :mod:`monowheel_sim.control.vehicle`) tilts the frame, and gravity on the tilted frame
drives the wheel. Hence a cascade:

1. **Reference**: the set-point, clamped to [-max_reverse_speed, max_speed], is rate limited
   (max_acceleration while |v_ref| grows, max_deceleration while it shrinks, and never more
   than the frame can carry) and kept within max_tracking_error of the measured speed (a
   reference governor: it waits for the vehicle instead of winding up the loop).
2. **Speed loop** (outer): acceleration command ``a = a_ref + Kp e + Ki integral(e)``
   [m/s^2], with conditional integration as anti-windup and a clamp on the integral. With the
   supervisor on, ``a`` is limited to what a quasi-static tilt of max_tilt_command gives.
3. **Model feed-forward**: the quasi-static tilt ``psi_cmd`` at which the frame balances the
   external couple (rolling resistance, drag) and the acceleration ``a``, and the wheel couple
   that holds it: the cruise couple (:func:`monowheel_sim.model.cruise`) plus ``m22 a / R``.
4. **Frame loop** (inner): ``tau += K_tilt (psi - psi_cmd) + K_rate theta1'`` stiffens the
   frame's pendulum and damps its swing (the slosh after a speed change),
   :func:`~monowheel_sim.control.supervisor.frame_gains`.
5. **Supervisor** (:func:`~monowheel_sim.control.supervisor.frame_bounds`): clip tau to the
   interval that keeps the frame within max_frame_angle - supervisor_margin for good.
6. **Allocation** (:func:`allocate`): the engine first (drive and engine braking), the
   friction brake for the braking it cannot give; both through
   :func:`monowheel_sim.model.limit_couples`.

A state sample that jumps (time going back, a gap of more than 1 s, a speed change above
reset_speed_jump, or a wheel angle inconsistent with the wheel rate) is a reset or restart of
the simulation: the controller restarts from the measured state (integral cleared, reference =
measured speed) instead of reacting to a huge error.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math

from ..controller_options import ControllerOptions
from ..model import MonowheelParams, limit_couples
from .supervisor import CoupleBounds, frame_bounds, frame_gains
from .vehicle import VehicleConstants

__all__ = ['ControlOutput', 'SetpointTimeout', 'SpeedController', 'allocate']

#: A gap between two state samples longer than this [s] restarts the controller.
MAX_GAP_S = 1.0
#: A wheel angle this far [rad] from what its rate predicts between two samples is a jump.
MAX_ANGLE_JUMP = 1.0
#: Below this speed [m/s] the external-couple feed-forward fades out (rolling resistance is
#: static at a standstill: a feed-forward there would only push the vehicle away).
FEED_FORWARD_FADE_SPEED = 0.5


@dataclass(frozen=True)
class ControlOutput:
    """One control update. Couples [N m]: wheel couples unless named engine/brake.

    ``feed_forward`` is the model's wheel couple, ``feedback`` the frame loop's tilt term,
    ``slosh`` its rate term; ``tau_request`` is their sum, ``bounds`` the
    supervisor's interval (infinite when it is off), ``tau_command`` the couple after the
    supervisor and the actuators. ``supervisor_limited``: the supervisor changed the request;
    ``saturated``: the actuators could not give what was left.
    """

    time: float
    setpoint: float
    reference: float
    reference_acceleration: float
    speed: float
    frame_angle: float
    feed_forward: float
    feedback: float
    slosh: float
    tau_request: float
    bounds: CoupleBounds
    tau_command: float
    engine_torque: float
    brake_torque: float
    supervisor_limited: bool
    saturated: bool
    reset: bool


def allocate(params: MonowheelParams, tau: float, state: Sequence[float]
             ) -> tuple[float, float, float]:
    """Split a wheel couple ``tau`` [N m] into engine Ce and brake Cb [N m]; return the couple.

    The engine gives ``ne * Ce`` either way (engine braking included) within its torque and
    power limits at the current engine speed ``ne * (theta2' - theta1')``; the brake gives the
    braking beyond that, ``-Cb`` while the wheel turns forward relative to the frame (``+Cb``
    backwards; at zero relative speed it holds). Returns (Ce, Cb, ne * Ce -+ Cb).
    """
    ne = params.engine_ratio
    relative = state[3] - state[2]
    engine_speed = ne * relative
    ce_max, _ = limit_couples(params, params.max_engine_torque, 0.0, engine_speed)
    ce = min(max(tau / ne, -ce_max), ce_max)
    rest = tau - ne * ce
    direction = -1.0 if relative < 0.0 else 1.0  # brake couple on the wheel is -direction*Cb
    cb = -rest * direction if rest * direction < 0.0 else 0.0
    ce, cb = limit_couples(params, ce, cb, engine_speed)
    return ce, cb, ne * ce - direction * cb


class SetpointTimeout:
    """Set-point watchdog: the last set-point, or 0 once none came for ``timeout`` [s].

    Times are whatever clock the caller uses consistently (the controller node: sim time).
    ``timeout`` 0 disables. ``timeouts`` counts the times the set-point timed out.
    """

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout
        self.value = 0.0
        self._last: float | None = None
        self.timed_out = False
        self.timeouts = 0

    def receive(self, value: float, now: float) -> None:
        """Record a set-point received at time ``now``."""
        self.value = value
        self._last = now
        self.timed_out = False

    def restart(self, now: float) -> None:
        """Restart the timeout from ``now`` (after a clock jump), keeping the set-point."""
        if self._last is not None:
            self._last = now

    def setpoint(self, now: float) -> float:
        """Return the set-point in force at ``now``: 0 before the first one and after a timeout."""
        if self._last is None:
            return 0.0
        if self.timeout > 0.0 and now - self._last > self.timeout:
            if not self.timed_out:
                self.timed_out = True
                self.timeouts += 1
            return 0.0
        return self.value


class SpeedController:
    """Speed tracking with the rider-safety supervisor (pure Python; see the module docstring).

    ``options`` are the controller parameters, ``params`` the vehicle (the full model's
    equations are assumed). Counters: ``supervisor_interventions`` and ``saturations``
    (control periods), ``resets`` (state jumps).
    """

    def __init__(self, params: MonowheelParams, options: ControllerOptions) -> None:
        self.params = params
        self.options = options
        self.vehicle = VehicleConstants.from_params(params)
        self.supervisor_interventions = 0
        self.saturations = 0
        self.resets = 0
        self._integral = 0.0
        self._reference: float | None = None
        self._last_time: float | None = None
        self._last_speed = 0.0
        self._last_theta2 = 0.0
        self._last_rate = 0.0

    def configure(self, params: MonowheelParams, options: ControllerOptions) -> None:
        """Take new vehicle parameters or options; the controller state carries on."""
        self.params = params
        self.options = options
        self.vehicle = VehicleConstants.from_params(params)

    def restart(self) -> None:
        """Forget the controller state: the next update starts from the measured state."""
        self._integral = 0.0
        self._reference = None
        self._last_time = None

    @property
    def reference(self) -> float | None:
        """The current speed reference [m/s] (None before the first update)."""
        return self._reference

    def _next_reference(self, setpoint: float, speed: float, dt: float,
                        feasible: tuple[float, float]) -> tuple[float, float]:
        """Rate-limited, governed reference [m/s] and its acceleration [m/s^2].

        ``feasible`` is the (lowest, highest) acceleration [m/s^2] the frame allows.
        """
        o = self.options
        ref = self._reference if self._reference is not None else speed
        target = min(max(setpoint, -o.max_reverse_speed), o.max_speed)
        growing = abs(target) > abs(ref) and target * ref >= 0.0
        rate = o.max_acceleration if growing else o.max_deceleration
        up = min(rate, max(feasible[1], 0.0))
        down = min(rate, max(-feasible[0], 0.0))
        new = ref + min(max(target - ref, -down * dt), up * dt)
        lead = o.max_tracking_error
        new = min(max(new, speed - lead), speed + lead)
        if (target - ref) * (target - new) < 0.0:
            new = target  # the governor never carries the reference past the set-point
        accel = min(max((new - ref) / dt, -o.max_deceleration), o.max_acceleration)
        return new, accel

    def update(self, time: float, state: Sequence[float], setpoint: float) -> ControlOutput:
        """One control period at ``time`` [s]: state (theta1, theta2, theta1', theta2')."""
        o, p, veh = self.options, self.params, self.vehicle
        speed = p.wheel_radius * state[3]
        dt = o.period
        reset = False
        if self._last_time is not None:
            gap = time - self._last_time
            # The wheel angle must move by about its rate times the gap (1 rad of slack).
            rolled = state[1] - self._last_theta2 - 0.5 * (state[3] + self._last_rate) * gap
            if (gap <= 0.0 or gap > MAX_GAP_S or abs(rolled) > MAX_ANGLE_JUMP
                    or abs(speed - self._last_speed) > o.reset_speed_jump):
                reset = True
                self.resets += 1
                self._integral = 0.0
                self._reference = None
            else:
                dt = gap
        self._last_time = time
        self._last_speed = speed
        self._last_theta2 = state[1]
        self._last_rate = state[3]
        fade = min(1.0, abs(speed) / FEED_FORWARD_FADE_SPEED)
        external = fade * veh.external_couple(speed)
        a_low, a_high = -math.inf, math.inf
        if o.supervisor_enabled:
            a_high = veh.acceleration_at_tilt(-o.max_tilt_command, external)
            a_low = veh.acceleration_at_tilt(o.max_tilt_command, external)
        reference, ref_accel = self._next_reference(setpoint, speed, dt, (a_low, a_high))
        self._reference = reference

        # Outer loop: the acceleration to ask for, limited to what the frame can carry.
        error = reference - speed
        accel = (ref_accel if o.feed_forward else 0.0) + o.speed_kp * error + self._integral
        clamp = 0
        if o.supervisor_enabled:
            if accel > a_high:
                accel, clamp = a_high, 1
            elif accel < a_low:
                accel, clamp = a_low, -1

        # Inner loop: hold the frame at the tilt that gives that acceleration, damp its swing.
        pendulum = veh.pendulum(state)
        tilt = veh.quasi_static_tilt(speed, accel, external)
        ff = 0.0
        if o.feed_forward:
            ff = fade * veh.cruise_couple(speed) + veh.acceleration_couple(accel)
        k_tilt, k_rate = frame_gains(pendulum, o.frame_stiffness_ratio, o.slosh_damping_ratio)
        feedback = k_tilt * (pendulum.psi - tilt)
        slosh = k_rate * pendulum.rate
        request = ff + feedback + slosh

        if o.supervisor_enabled:
            bounds = frame_bounds(pendulum, o.planning_angle)
        else:
            bounds = CoupleBounds(-math.inf, math.inf)
        supervised = bounds.clip(request)
        limited = supervised != request
        ce, cb, command = allocate(p, supervised, state)
        saturated = abs(command - supervised) > 1e-9 * max(1.0, abs(supervised))
        self.supervisor_interventions += limited or clamp != 0
        self.saturations += saturated

        # Anti-windup (conditional integration): no integration in the direction a limit
        # (acceleration clamp, supervisor or actuator) stops; the integral stays bounded.
        held = clamp or (1 if command < request - 1e-9 else -1 if command > request + 1e-9
                         else 0)
        if not (held > 0 and error > 0.0) and not (held < 0 and error < 0.0):
            self._integral += o.speed_ki * error * dt
        self._integral = min(max(self._integral, -o.integral_limit), o.integral_limit)

        return ControlOutput(time, setpoint, reference, ref_accel, speed, pendulum.psi, ff,
                             feedback, slosh, request, bounds, command, ce, cb,
                             limited or clamp != 0, saturated, reset)
