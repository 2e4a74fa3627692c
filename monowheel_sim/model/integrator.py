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
"""Fixed-step integration: classical RK4 with exact events (stick/slip, the engine's limits).

The requested couples are held constant over a step. Within a step the mode (which Coulomb
elements stick, which way the others slip, and which piece of the engine's envelope acts) is
fixed, so RK4 integrates a smooth ODE. When a mode stops being valid inside the step (a
slipping element's velocity reaches zero, a stuck element's reaction reaches its limit, the
engine's couple reaches a bound of its envelope or another piece of it takes over, the engine
speed reaches max_engine_speed), the instant is located by root finding on the step length,
the state is advanced to it, a velocity that reached zero is set exactly to zero (an engine
speed that reached its limit exactly to the limit), and the rest of the step is integrated in
the new mode. A stuck element's velocity therefore stays exactly zero, and an engine held at
its limit stays exactly there: no chatter and no creep.

The integrator works on the coefficients (:class:`~.dynamics.Coefficients`); the functions
that take a model need only what :class:`Vehicle` names, which
:class:`~monowheel_sim.model.MonowheelModel` (the facade, in :mod:`.monowheel`, above this
module) provides. This module never imports the facade.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
import math
from typing import Protocol

import numpy as np
import numpy.typing as npt

from .dynamics import (
    FLIGHT,
    ROLLING,
    Coefficients,
    Mode,
    State,
    accelerations,
    engine_side,
    guard,
    mode_at,
    mode_decided,
    relative_couples,
    solve,
    transmitted,
)
from .errors import InputError
from .powertrain import CUT, FREE, HOLD, REV_TOL

__all__ = [
    'MAX_STEP',
    'MIN_STEP',
    'Sample',
    'SimulationResult',
    'Vehicle',
    'advance',
    'advance_vehicle',
    'simulate',
    'step',
    'trajectory',
]


class Vehicle(Protocol):
    """What the integrator needs of a model (:class:`~monowheel_sim.model.MonowheelModel`)."""

    @property
    def c(self) -> Coefficients:
        """The coefficients with the vehicle's limits."""

    @property
    def free(self) -> Coefficients:
        """The same coefficients without any limit (``limited`` false)."""

    def check_state(self, state: Sequence[float]) -> State:
        """Return the state as 4 floats or raise :class:`~monowheel_sim.model.InputError`."""

    def check_inputs(self, engine_torque: float, brake_torque: float) -> tuple[float, float]:
        """Return (Ce, Cb) [N m] as floats or raise :class:`~monowheel_sim.model.InputError`."""


#: Largest time step [s] the tools and the node accept. Measured on the default vehicle and the
#: default couple profile of ``simulate`` (30 s, against a 0.1 ms reference): 1 ms keeps the
#: angles within 5e-11 rad, 10 ms within 4.3e-7 rad, 20 ms 6.4e-6 rad, 100 ms 3e-3 rad, and at
#: 200 ms the wheel angle is 4 rad off. The frame swings at about 4 rad/s; 10 ms is 0.04 rad of
#: that swing per step.
MAX_STEP = 0.01
#: Smallest time step [s] they accept (a million steps per second of sim time).
MIN_STEP = 1e-6

#: Most mode changes handled inside one step; beyond it the step finishes in the current mode
#: (guards against an endless stick-slip cycle at a degenerate state).
MAX_EVENTS_PER_STEP = 8

Profile = float | Callable[[float], float]


#: A rolling step's friction cone is checked at its end unless its fourth RK4 stage, at the
#: same instant, finds the tangential force more than this fraction of mu_s * Fy inside the
#: cone (the stage's state differs from the step's end by O(h^2); the check it spares is a
#: full solve, a quarter of the step's cost).
CONE_SCREEN = 0.05


def _rk4(c: Coefficients, x: State, ce: float, cb: float, mode: Mode, h: float) -> State:
    """One classical RK4 step of length h in a fixed mode."""
    if mode[3] != ROLLING:
        return _rk4_loose(c, x, ce, cb, mode, h)
    return _rk4_rolling(c, x, ce, cb, mode, h)[0]


def _rk4_rolling(c: Coefficients, x: State, ce: float, cb: float, mode: Mode,
                 h: float) -> tuple[State, float]:
    """:func:`_rk4` while the tyre rolls; also the friction cone's screen (>= 0: inside).

    The screen is mu_s Fy - |Fx| - CONE_SCREEN mu_s Fy at the fourth stage where the
    requested couple acts (FREE), else -1 (the step's end is checked).
    """
    th1, th2, w1, w2 = x[0], x[1], x[2], x[3]
    screen = -1.0
    if mode[2] == FREE:
        # The requested couple acts: the drivetrain's and the brake's couples are the same at
        # every stage.
        te = c.ne * ce if not c.lossy else transmitted(c, ce, engine_side(c, mode, ce))
        sr, bslip, extra, sb = relative_couples(c, ce, cb, mode)
        a1, b1, _, _, _, _, _, _, _ = accelerations(c, x, te, sr, bslip, extra, sb, ROLLING)
        hh = 0.5 * h
        x2 = (th1 + hh * w1, th2 + hh * w2, w1 + hh * a1, w2 + hh * b1,
              x[4], 0.0, 0.0, 0.0)
        a2, b2, _, _, _, _, _, _, _ = accelerations(c, x2, te, sr, bslip, extra, sb, ROLLING)
        x3 = (th1 + hh * x2[2], th2 + hh * x2[3], w1 + hh * a2, w2 + hh * b2,
              x[4], 0.0, 0.0, 0.0)
        a3, b3, _, _, _, _, _, _, _ = accelerations(c, x3, te, sr, bslip, extra, sb, ROLLING)
        x4 = (th1 + h * x3[2], th2 + h * x3[3], w1 + h * a3, w2 + h * b3,
              x[4], 0.0, 0.0, 0.0)
        a4, b4, _, _, _, _, _, fy4, fx4 = accelerations(c, x4, te, sr, bslip, extra, sb,
                                                        ROLLING)
        cone = c.mu_s * fy4
        screen = cone - abs(fx4) - CONE_SCREEN * cone
    else:
        a1, b1, _, _, _, _, _, _, _, _ = solve(c, x, ce, cb, mode)
        hh = 0.5 * h
        x2 = (th1 + hh * w1, th2 + hh * w2, w1 + hh * a1, w2 + hh * b1,
              x[4], 0.0, 0.0, 0.0)
        a2, b2, _, _, _, _, _, _, _, _ = solve(c, x2, ce, cb, mode)
        x3 = (th1 + hh * x2[2], th2 + hh * x2[3], w1 + hh * a2, w2 + hh * b2,
              x[4], 0.0, 0.0, 0.0)
        a3, b3, _, _, _, _, _, _, _, _ = solve(c, x3, ce, cb, mode)
        x4 = (th1 + h * x3[2], th2 + h * x3[3], w1 + h * a3, w2 + h * b3,
              x[4], 0.0, 0.0, 0.0)
        a4, b4, _, _, _, _, _, _, _, _ = solve(c, x4, ce, cb, mode)
    h6 = h / 6.0
    # Rolling: the slip stays what it was, the slip speed and the clearance zero.
    return ((th1 + h6 * (w1 + 2.0 * x2[2] + 2.0 * x3[2] + x4[2]),
             th2 + h6 * (w2 + 2.0 * x2[3] + 2.0 * x3[3] + x4[3]),
             w1 + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
             w2 + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4), x[4], x[5], x[6], x[7]), screen)


def _rk4_loose(c: Coefficients, x: State, ce: float, cb: float, mode: Mode,
               h: float) -> State:
    """One RK4 step of length h in a fixed mode with the tyre sliding or in flight.

    The state's derivative is (theta1', theta2', theta1'', theta2'', slip_speed,
    slip_speed', clearance_rate, clearance''); while sliding the clearance stays 0.
    """
    th1, th2, w1, w2, d, u, z, zd = x
    a1, b1, _, _, _, _, p1, q1, _, _ = solve(c, x, ce, cb, mode)
    hh = 0.5 * h
    x2 = (th1 + hh * w1, th2 + hh * w2, w1 + hh * a1, w2 + hh * b1, d + hh * u, u + hh * p1,
          z + hh * zd, zd + hh * q1)
    a2, b2, _, _, _, _, p2, q2, _, _ = solve(c, x2, ce, cb, mode)
    x3 = (th1 + hh * x2[2], th2 + hh * x2[3], w1 + hh * a2, w2 + hh * b2, d + hh * x2[5],
          u + hh * p2, z + hh * x2[7], zd + hh * q2)
    a3, b3, _, _, _, _, p3, q3, _, _ = solve(c, x3, ce, cb, mode)
    x4 = (th1 + h * x3[2], th2 + h * x3[3], w1 + h * a3, w2 + h * b3, d + h * x3[5],
          u + h * p3, z + h * x3[7], zd + h * q3)
    a4, b4, _, _, _, _, p4, q4, _, _ = solve(c, x4, ce, cb, mode)
    h6 = h / 6.0
    return (th1 + h6 * (w1 + 2.0 * x2[2] + 2.0 * x3[2] + x4[2]),
            th2 + h6 * (w2 + 2.0 * x2[3] + 2.0 * x3[3] + x4[3]),
            w1 + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            w2 + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
            d + h6 * (u + 2.0 * x2[5] + 2.0 * x3[5] + x4[5]),
            u + h6 * (p1 + 2.0 * p2 + 2.0 * p3 + p4),
            z + h6 * (zd + 2.0 * x2[7] + 2.0 * x3[7] + x4[7]),
            zd + h6 * (q1 + 2.0 * q2 + 2.0 * q3 + q4))


def _margin(c: Coefficients, x: State, ce: float, cb: float, mode: Mode,
            screened: bool) -> float:
    """Return the mode's margin at ``x`` (:func:`~.dynamics.guard`); ``screened``: cone holds."""
    if (mode[0] != 0 and mode[1] != 0 and mode[2] != HOLD and x[3] != 0.0
            and x[3] != x[2] and (not c.contact or screened
                                  or (mode[3] == FLIGHT and x[6] != 0.0))):
        # Only slipping elements away from rest, an engine mode that needs no reaction and no
        # contact condition that needs the forces: the margins are velocities and distances,
        # except within REV_TOL of max_engine_speed, where the engine's is its acceleration
        # (engine_margin; with zeros there, the margin would differ from the solved one).
        w = abs(c.ne * (x[3] - x[2]) if c.full else c.ne * x[3])
        if not c.limited or ce == 0.0 or abs(c.wmax - w) > REV_TOL * c.wmax:
            return guard(c, x, ce, cb, mode, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    a1, a2, rr, brake, limit, couple, udd, zdd, fy, fx = solve(c, x, ce, cb, mode)
    return guard(c, x, ce, cb, mode, a1, a2, rr, brake, limit, couple, udd, zdd, fy, fx)


def _locate(c: Coefficients, x: State, ce: float, cb: float, mode: Mode, g_lo: float,
            hi: float, g_hi: float) -> float:
    """Return h in (0, hi] just past the first zero of the margin after an RK4 step of h.

    Given the margin g(0) = g_lo >= 0 > g_hi = g(hi). Illinois regula falsi keeping the
    bracket, so the result is always on the violated side.
    """
    lo = 0.0
    tol = max(1e-13 * hi, 1e-16)
    side = 0
    for _ in range(100):
        if hi - lo <= tol:
            break
        denom = g_lo - g_hi
        mid = lo + (hi - lo) * (g_lo / denom) if denom > 0.0 else 0.5 * (lo + hi)
        if not lo < mid < hi:
            mid = 0.5 * (lo + hi)
        g_mid = _margin(c, _rk4(c, x, ce, cb, mode, mid), ce, cb, mode, False)
        if g_mid >= 0.0:
            lo, g_lo = mid, g_mid
            if side == -1:
                g_hi *= 0.5
            side = -1
        else:
            hi, g_hi = mid, g_mid
            if side == 1:
                g_lo *= 0.5
            side = 1
    return hi


def _at_limit(c: Coefficients, x: State, side: int) -> State:
    """``x`` with the engine speed put exactly on max_engine_speed, turning ``side``."""
    th1, th2, w1, w2 = x[0], x[1], x[2], x[3]
    if c.full:
        return th1, th2, w2 - side * (c.wmax / c.ne), w2, x[4], x[5], x[6], x[7]
    return th1, th2, w1, side * (c.wmax / c.ne), x[4], x[5], x[6], x[7]


def _snap(c: Coefficients, x: State, ce: float, mode: Mode) -> State:
    """Put exactly on their stop the velocities that have just crossed it.

    Slipping elements whose velocity crossed zero: that velocity is zero. The engine speed,
    if it crossed max_engine_speed under a drive request: exactly max_engine_speed. A sliding
    tyre whose slip speed crossed zero: zero. A tyre in flight that reached the road: the
    landing impact (:func:`landing`).
    """
    th1, th2, w1, w2, d, u, z, zd = x
    sr, sb, se, sc = mode
    if c.contact and sc != ROLLING:
        if sc == FLIGHT:
            if z < 0.0 or (z == 0.0 and zd < 0.0):
                # (The located instant can put the clearance exactly on 0 while it falls:
                # the flight's margin is then the rate, and the tyre has reached the road.)
                return landing(c, (th1, th2, w1, w2, d, u, 0.0, zd))
        elif sc * u < 0.0:
            u = 0.0
    stop_r = sr != 0 and sr * w2 < 0.0 and sc != FLIGHT
    stop_b = sb != 0 and sb * (w2 - w1) < 0.0
    if stop_r:
        w2 = 0.0
        if sb == 0 or stop_b:
            w1 = 0.0  # the brake holds frame and wheel together: both stop
    if stop_b:
        w1 = w2
    if c.limited and ce != 0.0 and se != HOLD and not (stop_r or stop_b):
        side = sb if c.full else sr
        if side != 0 and ce * side > 0.0:
            w = abs(c.ne * (w2 - w1) if c.full else c.ne * w2)
            if (w < c.wmax) if abs(se) == CUT else (w > c.wmax):
                return _at_limit(c, (th1, th2, w1, w2, d, u, z, zd), side)
    return th1, th2, w1, w2, d, u, z, zd


def _response(c: Coefficients, sphi: float, cphi: float, b2: float, b3: float,
              b4: float) -> tuple[float, float, float, float]:
    """Velocity jumps (theta1', theta2', x', y') for a generalised impulse (0, b2, b3, b4).

    Solves M dv = b with the mass matrix of the free coordinates (theta1, theta2, x, y):
    [[m11, m12c, -mrho sin(phi), -mrho cos(phi)], [m12c, m22w, 0, 0],
    [-mrho sin(phi), 0, M, 0], [-mrho cos(phi), 0, 0, M]].
    """
    mrho, mass = c.mrho, c.mass
    a11 = c.m11 - mrho * mrho / mass
    r1 = mrho * (sphi * b3 + cphi * b4) / mass
    det = a11 * c.m22w - c.m12c * c.m12c
    dw1 = (r1 * c.m22w - c.m12c * b2) / det
    dw2 = (a11 * b2 - c.m12c * r1) / det
    return dw1, dw2, (b3 + mrho * sphi * dw1) / mass, (b4 + mrho * cphi * dw1) / mass


def _kick(x: State, rn: tuple[float, float, float, float],
          rt: tuple[float, float, float, float], pn: float, pt: float,
          R: float) -> State:
    """``x`` after the normal impulse pn and the tangential impulse pt [N s] at the tyre."""
    dw1 = pn * rn[0] + pt * rt[0]
    dw2 = pn * rn[1] + pt * rt[1]
    dx = pn * rn[2] + pt * rt[2]
    dy = pn * rn[3] + pt * rt[3]
    return (x[0], x[1], x[2] + dw1, x[3] + dw2, x[4], x[5] + (dx - R * dw2), x[6],
            x[7] + dy)


def landing(c: Coefficients, x: State) -> State:
    """Return the state after the landing impact of a tyre reaching the road (x[7] < 0).

    Perfectly plastic in the normal direction: the normal impulse Pn >= 0 brings the
    clearance rate to 0. Tangentially, the impulse Pt that also brings the slip speed to 0 is
    taken if |Pt| <= mu_s * Pn (the tyre sticks); otherwise the tyre slides through the
    impact, Pt = -mu_k * sign * Pn with the sign of the slip speed; if the slip speed reaches
    zero during the impact, the rest of the impulse sticks (or slides the other way if that
    needs more than mu_s). The brake, the drivetrain's friction and rolling resistance are
    finite couples and carry no impulse. Returns the state after the impact, clearance 0.
    """
    phi = c.alpha + x[0]
    sphi = math.sin(phi)
    cphi = math.cos(phi)
    R = c.R
    rn = _response(c, sphi, cphi, 0.0, 0.0, 1.0)
    rt = _response(c, sphi, cphi, -R, 1.0, 0.0)
    gnn, gtn = rn[3], rn[2] - R * rn[1]  # normal and slip velocity per unit Pn
    gnt, gtt = rt[3], rt[2] - R * rt[1]  # per unit Pt
    det = gnn * gtt - gnt * gtn
    vn, vt = x[7], x[5]
    # Stick: gnn Pn + gnt Pt = -vn, gtn Pn + gtt Pt = -vt.
    pn = (-vn * gtt + gnt * vt) / det
    pt = (-vt * gnn + gtn * vn) / det
    if pn >= 0.0 and abs(pt) <= c.mu_s * pn:
        y = _kick(x, rn, rt, pn, pt, R)
        return y[0], y[1], y[2], y[3], y[4], 0.0, 0.0, 0.0
    sign = (1.0 if vt > 0.0 else -1.0) if vt != 0.0 else (-1.0 if pt > 0.0 else 1.0)
    k = c.mu_k * sign
    pn = -vn / (gnn - k * gnt)
    after = vt + (gtn - k * gtt) * pn
    if vt != 0.0 and after * sign < 0.0:
        # The slip stops during the impact: first the impulse that stops it...
        p1 = -vt / (gtn - k * gtt)
        y = _kick(x, rn, rt, p1, -k * p1, R)
        vn = y[7]
        # ... then the rest, sticking if it can.
        pn = -vn * gtt / det
        pt = gtn * vn / det
        if pn >= 0.0 and abs(pt) <= c.mu_s * pn:
            y = _kick(y, rn, rt, pn, pt, R)
            return y[0], y[1], y[2], y[3], y[4], 0.0, 0.0, 0.0
        k = -k
        pn = -vn / (gnn - k * gnt)
        y = _kick(y, rn, rt, pn, -k * pn, R)
        return y[0], y[1], y[2], y[3], y[4], y[5], 0.0, 0.0
    y = _kick(x, rn, rt, pn, -k * pn, R)
    return y[0], y[1], y[2], y[3], y[4], y[5], 0.0, 0.0


def _check_dt(dt: float) -> None:
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (
            math.isfinite(dt) and dt > 0.0):
        msg = f'dt: must be a finite number > 0 s, got {dt!r}'
        raise InputError(msg)


def step(model: Vehicle, state: Sequence[float], engine_torque: float,
         brake_torque: float, dt: float) -> State:
    """Advance ``state`` by ``dt`` seconds with the requested couples held (RK4 + events).

    ``engine_torque`` Ce [N m] and ``brake_torque`` Cb >= 0 [N m] are the requests: the
    vehicle's limits act on them inside the step, at every instant (``model.c``). Clamping them
    first with :func:`~monowheel_sim.model.actuators.limit_couples` at the step's start is
    harmless, but where a bound grows within the step it caps the couple at the start's value.
    """
    x = model.check_state(state)
    ce, cb = model.check_inputs(engine_torque, brake_torque)
    _check_dt(dt)
    return advance_vehicle(model.c, x, ce, cb, float(dt), True)


def advance(model: Vehicle, x: State, ce: float, cb: float, dt: float,
            decide: bool = True) -> State:
    """:func:`step` without the input checks, for callers that have validated the inputs.

    ``x`` must be a tuple of 8 finite floats (:meth:`Vehicle.check_state`), ``ce`` and
    ``cb >= 0`` finite floats and ``dt > 0`` (the sim node's stepper, which validates every
    command once on arrival, runs a thousand of these per sim second). ``decide`` false: the
    step before ended at ``x`` with the same couples (:func:`advance_vehicle`).
    """
    return advance_vehicle(model.c, x, ce, cb, dt, decide)


def advance_vehicle(c: Coefficients, x: State, ce: float, cb: float, dt: float,
                    decide: bool) -> State:
    """:func:`advance` for the coefficients ``c`` of a model (``model.c`` or ``model.free``).

    The one implementation of the step, run by CPython for the scalar model and compiled by
    numba for the batch integrator. ``decide``: check the contact mode at the start
    (:func:`~.dynamics.mode_decided`); needed at the first step and whenever the couples
    changed, since the step before checked it at its end for its own couples only.
    """
    if c.limited and cb > c.bmax:
        cb = c.bmax  # brake_limit, inlined
    if c.contact and x[6] <= 0.0 and x[7] < 0.0:
        x = landing(c, (x[0], x[1], x[2], x[3], x[4], x[5], 0.0, x[7]))
        decide = True
    left = dt
    for _ in range(MAX_EVENTS_PER_STEP):
        decided = decide
        mode = mode_decided(c, x, ce, cb) if decide else mode_at(c, x, ce, cb)
        decide = True  # after an event, every mode is decided again
        if mode[3] == ROLLING:
            x_end, screen = _rk4_rolling(c, x, ce, cb, mode, left)
        else:
            x_end, screen = _rk4_loose(c, x, ce, cb, mode, left), -1.0
        if mode[2] == HOLD and c.full:
            # Held: the relative rotation is constant; remove the rounding of the sum.
            x_end = _at_limit(c, x_end, mode[1])
        g_end = _margin(c, x_end, ce, cb, mode, screen >= 0.0)
        if g_end >= 0.0:
            return x_end
        g_start = _margin(c, x, ce, cb, mode, False)
        if g_start < 0.0:
            if not decided:
                continue  # the step before ended on an event: decide the mode, then step
            return x_end  # no consistent mode at the start (degenerate): nothing to locate
        h = _locate(c, x, ce, cb, mode, g_start, left, g_end)
        x = _snap(c, _rk4(c, x, ce, cb, mode, h), ce, mode)
        left -= h
        if left <= 1e-15 * dt:
            return x
    x = _rk4(c, x, ce, cb, mode_decided(c, x, ce, cb), left)
    if x[6] < 0.0:
        # The rest of the step went unchecked (a cascade of events: a tyre landing and lifting
        # off ever sooner, say) and took the tyre below the road: it is on the road, landing
        # (the next step's start).
        return x[0], x[1], x[2], x[3], x[4], x[5], 0.0, x[7]
    return x


@dataclass(frozen=True)
class SimulationResult:
    """Sampled trajectory of :func:`simulate`.

    ``time`` (n+1,) in s, ``state`` (n+1, 8) in the model's state order, and the couples
    requested over each step, ``engine_torque`` and ``brake_torque`` (n+1,) in N m (the last
    sample repeats the final step's value). The limits act on them inside the step: the couples
    applied at a state are :meth:`MonowheelModel.applied_couples` (or ``evaluate``) of the state
    and the step's request.
    """

    time: npt.NDArray[np.float64]
    state: npt.NDArray[np.float64]
    engine_torque: npt.NDArray[np.float64]
    brake_torque: npt.NDArray[np.float64]


def _as_profile(value: Profile, name: str) -> Callable[[float], float]:
    if callable(value):
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        msg = f'{name}: must be a number or a function of time, got {value!r}'
        raise InputError(msg)
    constant = float(value)
    return lambda _t: constant


@dataclass(frozen=True)
class Sample:
    """One point of a :func:`trajectory`: step ``k`` at time ``t`` = k * dt [s].

    ``state`` is the state at ``t``; ``engine_torque`` and ``brake_torque`` [N m] are the
    couples requested over the step that starts at ``t`` (for the last sample, those of the
    step before it, as :func:`simulate` reports them); the limits act on them within the step.
    """

    k: int
    t: float
    state: State
    engine_torque: float
    brake_torque: float


def _steps(duration: float, dt: float) -> int:
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not (
            math.isfinite(duration) and duration >= 0.0):
        msg = f'duration: must be a finite number >= 0 s, got {duration!r}'
        raise InputError(msg)
    _check_dt(dt)
    return max(0, math.ceil(duration / dt - 1e-9))


def trajectory(model: Vehicle, duration: float, *, dt: float = 1e-3,
               engine_torque: Profile = 0.0, brake_torque: Profile = 0.0,
               initial_state: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
               apply_limits: bool = True) -> Iterator[Sample]:
    """Yield the samples of :func:`simulate` one by one, in constant memory.

    The same steps, times and couples as :func:`simulate` (which is built on this), so a
    trajectory written as it is computed is bit-identical to the one kept in memory.
    """
    n = _steps(duration, dt)
    ce_of, cb_of = _as_profile(engine_torque, 'engine_torque'), _as_profile(
        brake_torque, 'brake_torque')
    x = model.check_state(initial_state)
    c = model.c if apply_limits else model.free

    def couples(t: float) -> tuple[float, float]:
        ce, cb = float(ce_of(t)), float(cb_of(t))
        if apply_limits and cb < 0.0:
            cb = 0.0  # the brake's range is [0, max_brake_torque]
        return model.check_inputs(ce, cb)

    ce = cb = 0.0
    for k in range(n):
        t = k * dt
        before = (ce, cb)
        ce, cb = couples(t)
        yield Sample(k, t, x, ce, cb)
        x = advance_vehicle(c, x, ce, cb, dt, k == 0 or (ce, cb) != before)
    if n == 0:
        ce, cb = couples(0.0)
    yield Sample(n, n * dt, x, ce, cb)


def simulate(model: Vehicle, duration: float, *, dt: float = 1e-3,
             engine_torque: Profile = 0.0, brake_torque: Profile = 0.0,
             initial_state: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
             apply_limits: bool = True) -> SimulationResult:
    """Simulate ``duration`` seconds in fixed steps of ``dt``.

    The couples are constants or functions of time t [s], sampled at the start of each step and
    held over it as the request. With ``apply_limits`` (the default) the vehicle's limits act
    on the request at every instant of the step (the engine's envelope, the rev limiter, the
    brake's maximum); without, the couples act as requested. Time is ``t_k = k * dt`` for the
    integer step ``k`` (never an accumulated sum).
    """
    n = _steps(duration, dt)
    time = np.empty(n + 1)
    states = np.empty((n + 1, 8))
    ces = np.empty(n + 1)
    cbs = np.empty(n + 1)
    for s in trajectory(model, duration, dt=dt, engine_torque=engine_torque,
                        brake_torque=brake_torque, initial_state=initial_state,
                        apply_limits=apply_limits):
        time[s.k] = s.t
        states[s.k] = s.state
        ces[s.k], cbs[s.k] = s.engine_torque, s.brake_torque
    return SimulationResult(time, states, ces, cbs)
