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
   supervisor on, ``a`` is limited to what a quasi-static tilt of max_tilt_command gives, and
   braking at speed to a tilt whose coasting swing stays within max_frame_angle -
   supervisor_margin (:func:`~monowheel_sim.control.supervisor.coast_tilt_limits`).
3. **Model feed-forward**: the quasi-static tilt ``psi_cmd`` at which the frame balances the
   external couple (rolling resistance, drag) and the acceleration ``a``, and the wheel couple
   that holds it: the cruise couple (:func:`monowheel_sim.model.cruise`) plus ``m22 a / R``.
4. **Frame loop** (inner): ``tau += K_tilt (psi - psi_cmd) + K_rate theta1'`` stiffens the
   frame's pendulum and damps its swing (the slosh after a speed change),
   :func:`~monowheel_sim.control.supervisor.frame_gains`.
5. **Traction** (:mod:`~monowheel_sim.control.traction`, with traction_control): with the
   tyre measured (the model's 8-value state: controller_node pairs joint_states with odom), no
   braking couple in a skid, no drive in a wheel-spin, zero in flight, and afterwards the
   couple that drove the slide limited to skid_couple_ratio of the one it slid at. The speed
   loop measures the speed along the road (odom's), not ``R theta2'``.
6. **Supervisor** (:func:`~monowheel_sim.control.supervisor.frame_bounds`): clip tau to the
   interval that keeps the frame within max_frame_angle - supervisor_margin for as long as
   the couple is held, and safe to release at any moment of the hold (a coasting frame then
   stays within max_frame_angle), within the actuators' range.
7. **Allocation** (:func:`allocate`): the engine first (drive and engine braking), the
   friction brake for the braking it cannot give; both through
   :func:`monowheel_sim.model.limit_couples`.

**Outpaced** (the loop delay guard): the supervisor's bound holds for a couple applied at the
state it was computed from. ``update`` takes the measured loop delay, the sim time between the
state and the moment its command is sent (or takes effect). Above max_loop_delay the
controller stops switching couples on stale states: it holds the last couple it computed from
a fresh state (mode ``holding``). Once the delay has stayed above max_loop_delay for
:data:`PERSISTENCE_S` of sim time, or at once beyond :data:`HARD_FACTOR` times it, it coasts:
zero couples, the sim's own fallback, which no further delay or command timeout can change.
Every couple the supervisor lets through is safe to hold and to release at any moment of the
hold (a released frame stays within max_frame_angle, :mod:`~monowheel_sim.control.supervisor`),
so holding, a stall, and the release are safe whenever they come. Control resumes, its
reference restarted from the measured speed, once the delay has stayed at or below the
threshold for :data:`RECOVERY_S` of sim time (the node: and no delay beyond HARD_FACTOR times
it came in the last second of wall time). ``docs/control.md`` gives the physics of that
choice.

**Robustness**: no input makes ``update`` raise, and every couple it returns is finite and
within :func:`~monowheel_sim.model.limit_couples`. A non-finite time or state, or a rate beyond
:data:`MAX_STATE_RATE`, is not a state of the vehicle: the controller commands zero couples
(mode ``invalid``) and restarts. A non-finite set-point counts as 0.

A state sample that jumps (time going back, a gap of more than 1 s, a speed change above
reset_speed_jump, or a wheel angle inconsistent with the wheel rate) is a reset or restart of
the simulation: the controller restarts from the measured state (integral cleared, reference =
measured speed) instead of reacting to a huge error. The exception is a wheel angle and rate
that one common factor makes continuous at speed: the sim re-mapped them after a change of its
wheel radius (theta2 := x / R_new, theta2' := v / R_new); the controller takes the implied
radius and carries on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
import math

from ..config.controller import ControllerOptions
from ..model import MonowheelParams, ParameterError, limit_couples
from ..model.dynamics import transmitted
from .supervisor import CoupleBounds, coast_tilt_limits, frame_bounds, frame_gains
from .traction import FLIGHT, ROLLING, SKID, SPIN, TractionControl, TyreReading, read_tyre
from .vehicle import VehicleConstants

__all__ = [
    'HARD_FACTOR',
    'MAX_STATE_RATE',
    'MODE_CONTROL',
    'MODE_FLIGHT',
    'MODE_HOLDING',
    'MODE_INVALID',
    'MODE_OUTPACED',
    'MODE_SKID',
    'MODE_SPIN',
    'PERSISTENCE_S',
    'RECOVERY_S',
    'TRACTION_MODES',
    'ControlOutput',
    'SetpointTimeout',
    'SpeedController',
    'allocate',
    'couple_range',
    'engine_wheel_couple',
]

#: A gap between two state samples longer than this [s] restarts the controller.
MAX_GAP_S = 1.0
#: A wheel angle this far [rad] from what its rate predicts between two samples is a jump.
MAX_ANGLE_JUMP = 1.0
#: Below this speed [m/s] the external-couple feed-forward fades out (rolling resistance is
#: static at a standstill: a feed-forward there would only push the vehicle away).
FEED_FORWARD_FADE_SPEED = 0.5
#: A frame or wheel rate beyond this [rad/s] is not a state of any vehicle the parameters
#: allow (10^4 rad/s of the wheel is 7.5 km/s at the default radius): the controller coasts.
MAX_STATE_RATE = 1e4
#: Sim time [s] the loop delay must stay at or below max_loop_delay before control resumes.
RECOVERY_S = 0.25
#: Sim time [s] the loop delay must stay above max_loop_delay before the controller coasts,
#: unless it exceeds HARD_FACTOR times max_loop_delay. After a stall of the controller its
#: state queue (10 samples, 0.1 s of sim time) is worked through within that; the couple the
#: sim held during the stall was safe to hold and to release. A sim that outpaces the
#: controller keeps it late.
PERSISTENCE_S = 0.2
HARD_FACTOR = 3.0
#: A wheel re-mapping is recognised only at speed [m/s]: at rest a re-mapped wheel angle and a
#: reset to another angle look the same (a restart there costs nothing).
REMAP_MIN_SPEED = 1.0
#: Speed change [m/s per s of gap, plus a fixed 0.05 m/s] a re-mapped sample may show: twice
#: g, beyond what the tyre can transmit.
REMAP_ACCELERATION = 2.0 * 9.81

#: Modes of :class:`ControlOutput`: closing the loop; late (holding the last couple computed
#: from a fresh state); outpaced by the sim (coasting); an input that is not a state (zero
#: couples).
MODE_CONTROL = 'control'
MODE_HOLDING = 'holding'
MODE_OUTPACED = 'outpaced'
MODE_INVALID = 'invalid'
#: Modes of the traction reaction (:mod:`~monowheel_sim.control.traction`, with
#: traction_control): a braking skid (brake released), a wheel-spin (drive cut), flight
#: (zero couples). The loop is closed otherwise as in :data:`MODE_CONTROL`.
MODE_SKID = SKID
MODE_SPIN = SPIN
MODE_FLIGHT = FLIGHT
TRACTION_MODES = (MODE_SKID, MODE_SPIN, MODE_FLIGHT)


@dataclass(frozen=True)
class ControlOutput:
    """One control update. Couples [N m]: wheel couples unless named engine/brake.

    ``feed_forward`` is the model's wheel couple, ``feedback`` the frame loop's tilt term,
    ``slosh`` its rate term; ``tau_request`` is their sum, ``bounds`` the supervisor's interval
    (the actuators' range, :func:`couple_range`, when the supervisor is off or the controller
    is not closing the loop), ``tau_command`` the couple after the supervisor and the
    actuators. Every couple is finite. ``supervisor_limited``: the supervisor changed the
    request; ``saturated``: the actuators could not give what was left.

    ``mode`` is :data:`MODE_CONTROL`, :data:`MODE_HOLDING` (the loop delay is beyond
    max_loop_delay: the last couple computed from a fresh state, again), :data:`MODE_OUTPACED`
    (coasting: it stayed beyond) or :data:`MODE_INVALID` (zero couples for an input that is
    no state), or, with traction_control and a tyre that does not roll, :data:`MODE_SKID`,
    :data:`MODE_SPIN` or :data:`MODE_FLIGHT` (the traction reaction is acting); ``loop_delay``
    the delay [s of sim time] passed to the update (None: not measured). ``reset``: the
    controller restarted; ``remapped``: the sim re-mapped the wheel angle (a new wheel radius,
    taken).

    The tyre (:func:`~monowheel_sim.control.traction.read_tyre`): ``speed`` [m/s] is the wheel
    centre's speed along the road (odom's; ``R theta2'`` when the state has no tyre),
    ``wheel_speed`` [m/s] ``R theta2'``, ``slip_speed`` [m/s] their difference, ``clearance``
    [m] the wheel centre's height above R, ``tyre`` what it does (``rolling``, ``skid``,
    ``spin``, ``flight``), ``traction_limited``: the traction reaction changed the request.
    Speeds, ``frame_angle`` and the tyre's values are NaN (``tyre`` ``unknown``) for an invalid
    state.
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
    mode: str = MODE_CONTROL
    loop_delay: float | None = None
    remapped: bool = False
    wheel_speed: float = 0.0
    slip_speed: float = 0.0
    clearance: float = 0.0
    tyre: str = ROLLING
    traction_limited: bool = False


def couple_range(params: MonowheelParams) -> tuple[float, float]:
    """Return the widest wheel couple the actuators can give [N m], (lowest, highest).

    The larger of the engine's widest wheel couples, ``eta * ne * max_engine_torque`` in drive
    and ``ne * max_engine_braking_torque / eta`` in engine braking (the drivetrain's losses,
    ``eta`` = ``drivetrain_efficiency``), plus ``max_brake_torque``, either way (the engine at
    a standstill, the brake in whichever direction the wheel turns relative to the frame);
    :func:`allocate` gives what the state allows of it.
    """
    p = params
    eta, ne = p.drivetrain_efficiency, p.engine_ratio
    engine = max(eta * ne * p.max_engine_torque, ne * p.max_engine_braking_torque / eta)
    top = engine + p.max_brake_torque
    return -top, top


def engine_wheel_couple(vehicle: VehicleConstants, engine_torque: float, relative: float
                        ) -> float:
    """Return the drivetrain's couple on the wheel [N m] for the engine couple Ce [N m].

    ``relative`` [rad/s] is theta2' - theta1'. The model's own law,
    :func:`~monowheel_sim.model.dynamics.transmitted` (``docs/model.md``): ``eta * ne * Ce`` in
    drive (Ce turns the engine the way it goes; at ``relative`` = 0 a forward Ce) and
    ``ne * Ce / eta`` in overrun (the wheel drives the engine against its couple).
    """
    return transmitted(vehicle.c, engine_torque, -1 if relative < 0.0 else 1)


def allocate(vehicle: VehicleConstants, tau: float, state: Sequence[float]
             ) -> tuple[float, float, float]:
    """Split a wheel couple ``tau`` [N m] into engine Ce and brake Cb [N m]; return the couple.

    The engine gives what it can of ``tau`` (drive, and engine braking or regeneration) within
    its envelope at the current engine speed ``ne * (theta2' - theta1')``
    (:func:`~monowheel_sim.model.limit_couples`: torque, power, torque-speed table, rev
    limiter, braking limits) through the drivetrain's losses (:func:`engine_wheel_couple`); the
    brake gives the braking beyond that, ``-Cb`` while the wheel turns forward relative to the
    frame (``+Cb`` backwards; at zero relative speed it holds). Returns (Ce, Cb, the wheel
    couple they give), finite and within :func:`~monowheel_sim.model.limit_couples` for any
    ``tau`` (infinite ones too) and any finite rates; a NaN ``tau`` gives zero couples.
    """
    p = vehicle.params
    ne, eta = p.engine_ratio, p.drivetrain_efficiency
    relative = state[3] - state[2]
    engine_speed = vehicle.engine_speed(state)
    if math.isnan(tau):
        tau = 0.0
    direction = -1.0 if relative < 0.0 else 1.0  # brake couple on the wheel is -direction*Cb
    # The engine couple that would give tau through the drivetrain, held within the largest
    # couple of either kind (so that the envelope gets a finite request), then the envelope.
    wanted = tau / (eta * ne) if tau * direction > 0.0 else tau * eta / ne
    largest = max(p.max_engine_torque, p.max_engine_braking_torque)
    wanted = min(max(wanted, -largest), largest)
    ce, _ = limit_couples(p, wanted, 0.0, engine_speed)
    rest = tau - engine_wheel_couple(vehicle, ce, relative)
    cb = min(-rest * direction, p.max_brake_torque) if rest * direction < 0.0 else 0.0
    ce, cb = limit_couples(p, ce, cb, engine_speed)
    return ce, cb, engine_wheel_couple(vehicle, ce, relative) - direction * cb


class SetpointTimeout:
    """Set-point watchdog: the last set-point, or 0 once none came for ``timeout`` [s].

    The set-point times out only when ``timeout`` has passed in **both** clocks: sim time
    ``now`` and wall time ``wall`` [s] (any monotonic clock). A producer paced by either clock
    (``ros2 topic pub`` and teleop by the wall clock, a node with use_sim_time by sim time)
    therefore never trips it while it publishes at least once per ``timeout`` of its own
    clock, at any real-time factor and while the sim is paused; a producer that stops trips
    it once ``timeout`` has passed in both (at real-time factor r: after ``timeout`` of wall
    time for r >= 1, ``timeout`` of sim time for r <= 1). ``timeout`` 0 disables.
    ``timeouts`` counts the times the set-point timed out.
    """

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout
        self.value = 0.0
        self._last: float | None = None
        self._last_wall = 0.0
        self.timed_out = False
        self.timeouts = 0

    def receive(self, value: float, now: float, wall: float) -> None:
        """Record a set-point received at sim time ``now`` and wall time ``wall`` [s]."""
        self.value = value
        self._last = now
        self._last_wall = wall
        self.timed_out = False

    def restart(self, now: float) -> None:
        """Restart the sim-time count from ``now`` (after a clock jump), keeping the set-point."""
        if self._last is not None:
            self._last = now

    def setpoint(self, now: float, wall: float) -> float:
        """Return the set-point in force at sim time ``now``, wall time ``wall`` [s].

        0 before the first set-point and after a timeout.
        """
        if self._last is None:
            return 0.0
        if (self.timeout > 0.0 and now - self._last > self.timeout
                and wall - self._last_wall > self.timeout):
            if not self.timed_out:
                self.timed_out = True
                self.timeouts += 1
            return 0.0
        return self.value


def _finite_state(time: float, state: Sequence[float]) -> bool:
    """Tell whether time and state are finite and the rates within :data:`MAX_STATE_RATE`.

    A state is 4 values or 8 (with the tyre: slip, slip speed, clearance and its rate, whose
    rates count as rates too, in m/s).
    """
    if len(state) not in (4, 8) or not math.isfinite(time):
        return False
    if not all(math.isfinite(x) for x in state):
        return False
    rates = (state[2], state[3], *state[5:8:2])
    return all(abs(r) <= MAX_STATE_RATE for r in rates)


class SpeedController:
    """Speed tracking with the rider-safety supervisor (pure Python; see the module docstring).

    ``options`` are the controller parameters, ``params`` the vehicle (the full model's
    equations are assumed). Counters: ``supervisor_interventions`` and ``saturations``
    (control periods), ``resets`` (state jumps), ``holds`` (updates that held a couple while
    late), ``outpaced`` (times the loop delay guard took over), ``invalid_inputs`` (updates
    with an input that is no state), ``remaps`` (wheel re-mappings recognised); the tyre's
    (``traction``, :class:`~monowheel_sim.control.traction.TractionControl`): skids,
    wheel-spins and flights seen, and the updates in which the traction reaction acted.
    """

    def __init__(self, params: MonowheelParams, options: ControllerOptions) -> None:
        self.params = params
        self.options = options
        self.vehicle = VehicleConstants.from_params(params)
        self.supervisor_interventions = 0
        self.saturations = 0
        self.resets = 0
        self.outpaced = 0
        self.invalid_inputs = 0
        self.remaps = 0
        self._integral = 0.0
        self._reference: float | None = None
        self._last_time: float | None = None
        self._last_speed = 0.0
        self._last_theta2 = 0.0
        self._last_rate = 0.0
        self._last_radius = params.wheel_radius
        self._coast_start: float | None = None  # sim time the guard took over [s]
        self._late = False  # the last loop delay was beyond max_loop_delay
        self._held = (0.0, 0.0)  # (Ce, Cb) [N m] of the last update from a fresh state
        self.holds = 0
        self._fresh_since: float | None = None  # sim time the delay went back below half
        self._late_since: float | None = None  # sim time the delay went above the threshold
        self.traction = TractionControl()
        self._last_tau = 0.0  # the wheel couple last commanded [N m]

    def configure(self, params: MonowheelParams, options: ControllerOptions) -> None:
        """Take new vehicle parameters or options; the controller state carries on."""
        self.params = params
        self.options = options
        self.vehicle = VehicleConstants.from_params(params)
        if self._coast_start is not None and options.max_loop_delay <= 0.0:
            self._leave_coast()  # the guard was switched off: control from the next update

    def restart(self) -> None:
        """Forget the controller state: the next update starts from the measured state."""
        self._integral = 0.0
        self._reference = None
        self._last_time = None

    @property
    def reference(self) -> float | None:
        """The current speed reference [m/s] (None before the first update)."""
        return self._reference

    @property
    def coasting(self) -> bool:
        """True while the loop delay guard has the couples at zero (:data:`MODE_OUTPACED`)."""
        return self._coast_start is not None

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

    # ------------------------------------------------------------------ continuity

    def _remap_radius(self, state: Sequence[float], gap: float) -> float | None:
        """Return the wheel radius [m] of a sim that re-mapped the wheel, or None if it did not.

        A change of the sim's wheel radius R -> R' that keeps the odometry continuous maps
        theta2 := theta2 R / R' and theta2' := theta2' R / R': one factor scales both. In the
        old mapping the new sample is (theta2, theta2') * R' / R, and continuity (trapezoid
        over the gap) gives ``R' / R = (theta2_last + theta2'_last gap / 2) / (theta2 -
        theta2' gap / 2)``. The sample is a re-mapping if the speed it implies is continuous
        too and R' is a valid radius.
        """
        v_last = self._last_radius * self._last_rate
        if abs(v_last) < REMAP_MIN_SPEED or state[3] * self._last_rate <= 0.0:
            return None
        denominator = state[1] - 0.5 * state[3] * gap
        if denominator == 0.0:
            return None
        ratio = (self._last_theta2 + 0.5 * self._last_rate * gap) / denominator
        if not (math.isfinite(ratio) and ratio > 0.0):
            return None
        radius = self._last_radius * ratio
        if not math.isfinite(radius):
            return None
        if abs(radius * state[3] - v_last) > 0.05 + REMAP_ACCELERATION * gap:
            return None
        try:
            replace(self.params, wheel_radius=radius)
        except ParameterError:
            return None
        return radius

    def _check_continuity(self, time: float, state: Sequence[float]) -> tuple[bool, bool]:
        """Compare a sample with the last one: (reset, remapped); take a remapped radius."""
        if self._last_time is None:
            return False, False
        o = self.options
        gap = time - self._last_time
        if gap <= 0.0 or gap > MAX_GAP_S:
            return True, False
        speed = self.params.wheel_radius * state[3]
        v_last = self._last_radius * self._last_rate
        # The wheel angle must move by about its rate times the gap (1 rad of slack).
        rolled = state[1] - self._last_theta2 - 0.5 * (state[3] + self._last_rate) * gap
        jumped = not abs(rolled) <= MAX_ANGLE_JUMP
        if not jumped and abs(speed - v_last) <= o.reset_speed_jump:
            return False, False
        # Only a wheel angle that jumped can be a re-mapping (which scales it); a speed jump
        # with a continuous angle is a jump of the sim's state.
        radius = self._remap_radius(state, gap) if jumped else None
        if radius is None:
            return True, False
        if abs(radius / self.params.wheel_radius - 1.0) > 1e-6:
            self.configure(replace(self.params, wheel_radius=radius), o)
        return False, True

    # ------------------------------------------------------------------ the loop delay guard

    def _leave_coast(self) -> None:
        """End coasting: the reference restarts from the measured speed.

        The integral stays: it did not integrate while coasting, and what it holds (the model's
        error at this speed) is still true.
        """
        self._coast_start = None
        self._fresh_since = None
        self._reference = None

    def _guard(self, time: float, loop_delay: float | None, recent: float | None,
               reset: bool) -> None:
        """Start or end coasting for the measured loop delay [s of sim time].

        Coasting starts when ``loop_delay`` stays above max_loop_delay for
        :data:`PERSISTENCE_S` of sim time, or exceeds :data:`HARD_FACTOR` times it (or is not
        finite). It ends when ``loop_delay`` has stayed at or below max_loop_delay for
        :data:`RECOVERY_S` of sim time, with ``recent`` (the largest delay of a recent window,
        ignored if None) at or below HARD_FACTOR times it.
        """
        if reset:
            self._fresh_since = None  # the sim's clock may have gone back
            self._late_since = None
        limit = self.options.max_loop_delay
        self._late = False
        if limit <= 0.0 or loop_delay is None:
            if self._coast_start is not None:
                self._leave_coast()
            self._late_since = None
            return
        if not math.isfinite(loop_delay) or loop_delay > limit:
            self._late = True
            self._fresh_since = None
            if self._late_since is None:
                self._late_since = time
            if self._coast_start is None and (
                    not loop_delay <= HARD_FACTOR * limit
                    or time - self._late_since >= PERSISTENCE_S):
                self._coast_start = time
                self.outpaced += 1
            return
        self._late_since = None
        if self._coast_start is None:
            return
        if recent is not None and not recent <= HARD_FACTOR * limit:
            self._fresh_since = None
        elif self._fresh_since is None:
            self._fresh_since = time
        elif time - self._fresh_since >= RECOVERY_S:
            self._leave_coast()

    # ------------------------------------------------------------------ the update

    def _output(self, time: float, setpoint: float, tyre: TyreReading | None, psi: float,
                ce: float, cb: float, tau: float, mode: str, reset: bool,
                loop_delay: float | None, remapped: bool) -> ControlOutput:
        """Build an output without the loop's terms (coasting, holding or an invalid input)."""
        nan = math.nan
        speed = tyre.speed if tyre is not None else nan
        ref = self._reference if self._reference is not None else speed
        low, high = couple_range(self.params)
        return ControlOutput(time, setpoint, ref, 0.0, speed, psi, 0.0, 0.0, 0.0, tau,
                             CoupleBounds(low, high), tau, ce, cb, False, False, reset, mode,
                             loop_delay, remapped, *_tyre_fields(tyre), False)

    def update(self, time: float, state: Sequence[float], setpoint: float,
               loop_delay: float | None = None,
               recent_delay: float | None = None) -> ControlOutput:
        """One control period at ``time`` [s] for a state sample; return the couples.

        ``state`` is (theta1, theta2, theta1', theta2'), or the model's 8 values with the tyre
        (and slip, slip_speed, clearance, clearance_rate; controller_node builds them from
        joint_states and odom): with 4 the tyre is taken to roll. ``setpoint`` [m/s];
        ``loop_delay`` [s of sim time] is how far the sim has run past ``time`` when this
        update's command is sent (None: not measured, the guard is idle); ``recent_delay``
        [s], if given, the largest delay of a recent window (the node: the last second of wall
        time), which must be within HARD_FACTOR times max_loop_delay before coasting ends.
        Never raises; every couple of the output is finite and within the actuator limits.
        """
        o = self.options
        if not math.isfinite(setpoint):
            setpoint = 0.0
        if not _finite_state(time, state):
            self.invalid_inputs += 1
            self.restart()
            self._last_tau = 0.0
            return self._output(time, setpoint, None, math.nan, 0.0, 0.0, 0.0,
                                MODE_INVALID, False, loop_delay, False)
        reset, remapped = self._check_continuity(time, state)
        dt = o.period
        if reset:
            self.resets += 1
            self._integral = 0.0
            self._reference = None
            self.traction.restart()  # the sim's state jumped: its road may be another
            self._last_tau = 0.0
        elif self._last_time is not None:
            dt = time - self._last_time
        if remapped:
            self.remaps += 1
        self._last_time = time
        self._last_theta2 = state[1]
        self._last_rate = state[3]
        self._last_radius = self.params.wheel_radius
        p, veh = self.params, self.vehicle
        tyre = read_tyre(state, p.wheel_radius, o.slip_speed_threshold)
        speed = tyre.speed  # along the road: the speed loop's measure, not R theta2'
        self._last_speed = speed
        low, high = couple_range(p)
        self.traction.observe(time, tyre, self._last_tau, o.skid_couple_ratio, (low, high))
        # The traction reaction's mode, if it acts at this sample.
        traction = (tyre.state if o.traction_control and tyre.state != ROLLING else '')

        self._guard(time, loop_delay, recent_delay, reset)
        if reset:
            self._held = (0.0, 0.0)  # the sim cleared its commands
        if self._coast_start is not None:
            self._last_tau = 0.0
            return self._output(time, setpoint, tyre, veh.psi(state[0]), 0.0, 0.0, 0.0,
                                MODE_OUTPACED, reset, loop_delay, remapped)
        if self._late:
            if traction:
                # A tyre that does not roll gets no couple, late or not: zero is safe to
                # apply at any state the sample may be stale for (the supervisor's release).
                self._last_tau = 0.0
                return self._output(time, setpoint, tyre, veh.psi(state[0]), 0.0, 0.0, 0.0,
                                    traction, reset, loop_delay, remapped)
            # Late: a couple computed now, from a stale state, would take effect at a state it
            # was not chosen for. The last one computed from a fresh state was safe to hold.
            self.holds += 1
            relative = state[3] - state[2]
            ce, cb = limit_couples(p, *self._held, veh.engine_speed(state))
            tau = engine_wheel_couple(veh, ce, relative) - (-1.0 if relative < 0.0 else 1.0) * cb
            self._last_tau = tau
            return self._output(time, setpoint, tyre, veh.psi(state[0]), ce, cb, tau,
                                MODE_HOLDING, reset, loop_delay, remapped)

        pendulum = veh.pendulum(state)
        fade = min(1.0, abs(speed) / FEED_FORWARD_FADE_SPEED)
        external = fade * veh.frame_external(speed)
        a_low, a_high = -math.inf, math.inf
        if o.supervisor_enabled:
            # Quasi-static tilts within max_tilt_command whose coasting swing stays within
            # the planning angle (the release of a braking tilt at speed swings further).
            forward, back = coast_tilt_limits(pendulum, o.planning_angle)
            a_high = veh.acceleration_at_tilt(max(forward, -o.max_tilt_command), external)
            a_low = veh.acceleration_at_tilt(min(back, o.max_tilt_command), external)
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
        tilt = veh.quasi_static_tilt(speed, accel, external)
        ff = 0.0
        if o.feed_forward:
            ff = fade * veh.cruise_couple(speed) + veh.acceleration_couple(accel)
        k_tilt, k_rate = frame_gains(pendulum, o.frame_stiffness_ratio, o.slosh_damping_ratio)
        feedback = k_tilt * (pendulum.psi - tilt)
        slosh = k_rate * pendulum.rate
        request = ff + feedback + slosh

        # The tyre: in a skid no braking, in a wheel-spin no drive, in flight nothing; after a
        # slide, the couple that drove it limited. Before the supervisor, which has the last
        # word on the frame.
        wanted = self.traction.limit(tyre, request) if o.traction_control else request
        traction_limited = wanted != request
        if o.supervisor_enabled and traction != FLIGHT:
            # Within L for a couple held from now, and safe to release (to coast within
            # max_frame_angle) at any moment of the hold.
            bounds = frame_bounds(pendulum, o.planning_angle, (low, high),
                                  coast_limit=o.max_frame_angle)
        else:
            # (In flight the frame is no pendulum: gravity pulls frame and wheel alike, and a
            # couple only trades the frame's rate against the wheel's. Zero is the release.)
            bounds = CoupleBounds(low, high)
        supervised = bounds.clip(wanted)
        limited = supervised != wanted
        ce, cb, command = allocate(veh, supervised, state)
        saturated = abs(command - supervised) > 1e-9 * max(1.0, abs(supervised))
        self.supervisor_interventions += limited or clamp != 0
        self.saturations += saturated
        self._held = (ce, cb)
        self._last_tau = command

        # Anti-windup (conditional integration): no integration in the direction a limit
        # (acceleration clamp, traction, supervisor or actuator) stops; the integral stays
        # bounded. None while the traction reaction acts (the loop is not in charge).
        stop = clamp or (1 if command < request - 1e-9 else -1 if command > request + 1e-9
                         else 0)
        if not traction and not (stop > 0 and error > 0.0) and not (stop < 0 and error < 0.0):
            self._integral += o.speed_ki * error * dt
        self._integral = min(max(self._integral, -o.integral_limit), o.integral_limit)

        return ControlOutput(time, setpoint, reference, ref_accel, speed, pendulum.psi, ff,
                             feedback, slosh, request, bounds, command, ce, cb,
                             limited or clamp != 0, saturated, reset, traction or MODE_CONTROL,
                             loop_delay, remapped, *_tyre_fields(tyre), traction_limited)


def _tyre_fields(tyre: TyreReading | None) -> tuple[float, float, float, str]:
    """ControlOutput's (wheel_speed, slip_speed, clearance, tyre) of a reading (None: NaN)."""
    if tyre is None:
        return math.nan, math.nan, math.nan, 'unknown'
    return tyre.wheel_speed, tyre.slip_speed, tyre.clearance, tyre.state
