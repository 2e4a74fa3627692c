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
"""The engine's envelope: which couple it can give at which speed, in drive and in braking.

The engine speed omega [rad/s] is the engine shaft's speed relative to the frame,
``ne * (theta2_dot - theta1_dot)`` (paper variants: ``ne * theta2_dot``), positive when the
wheel turns forward relative to the frame. A couple Ce [N m] with ``Ce * omega > 0`` (or any
couple at omega = 0) is **drive**: it is limited to

    D(w) = min(max_engine_torque, max_engine_power / w, curve(w)),   w = |omega| < max_engine_speed

and to nothing above ``max_engine_speed`` (the rev limiter). A couple with ``Ce * omega < 0``
is **engine braking** (regeneration for an electric drive), limited to

    B(w) = min(max_engine_braking_torque, max_engine_braking_power / w)

at any speed: braking never drives the speed up. ``curve(w)`` is the torque-speed table of the
parameters (``engine_curve_speed_k``, ``engine_curve_fraction_k`` times max_engine_torque),
linear between its points and flat beyond its ends.

Each bound is a minimum of smooth *pieces* (the torque limit, the power hyperbola, one segment
of the table, or zero above the limit). The integrator keeps the piece fixed within a step, so
that it integrates a smooth ODE, and locates the instant at which the active piece changes, as
it does for stick and slip (:mod:`.integrator`). At the rev limiter the engine speed is held
(mode :data:`HOLD`) while the couple that holds it lies within what is available there.

These are plain functions of an :class:`Envelope` (or of the model's ``Coefficients``, which
carry the same fields) and floats: the batch integrator compiles them with numba.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

if TYPE_CHECKING:
    from typing import TypeAlias

    from .dynamics import Coefficients
    from .params import MonowheelParams

    #: What the functions below read: an Envelope, or a model's Coefficients (same fields).
    Limits: TypeAlias = 'Envelope | Coefficients'

__all__ = ['CURVE', 'CURVE_POINTS', 'CUT', 'FREE', 'HOLD', 'POWER', 'REV_TOL', 'TORQUE',
           'Envelope', 'braking_bound', 'build_envelope', 'curve_value', 'drive_bound',
           'drive_piece', 'envelope_couple', 'piece_value']

#: Points of the torque-speed table.
CURVE_POINTS = 5

# Engine modes (the third entry of a contact mode). FREE: the requested couple is applied.
# +piece / -piece: the couple is the upper / lower bound of the envelope, on that piece.
FREE = 0
TORQUE = 1  #: the torque limit (drive or braking)
POWER = 2  #: the power limit, P / w
CURVE = 3  #: CURVE + j: segment j of the table (0: below point 1, CURVE_POINTS: beyond the last)
CUT = CURVE + CURVE_POINTS + 1  #: above max_engine_speed: no drive couple
HOLD = CUT + 1  #: engine speed held at max_engine_speed; the couple is the reaction that holds it

#: Relative distance from max_engine_speed within which the engine speed is at the limit
#: (the state is put exactly on it when it reaches it; rounding then moves it by ~1e-16).
REV_TOL = 1e-12


class Envelope(NamedTuple):
    """The engine's and the brake's limits as numbers (SI units; see the module docstring).

    ``limited`` false means no limits at all (``simulate(..., apply_limits=False)``).
    ``cw1..cw5`` are the table's speeds [rad/s], ``cc1..cc5`` its couples [N m] and
    ``ck1..ck4`` the slopes between them [N m s/rad]; ``curve`` says whether the table limits
    anywhere (a couple below max_engine_torque). ``dzero``, ``bzero`` and ``dlim`` are the
    drive and braking bounds at zero speed and the drive bound at max_engine_speed [N m].
    A request of magnitude below ``tsafe`` [N m] at a speed below ``wsafe`` [rad/s] whose
    product with the speed is below ``psafe`` [W] is inside every bound (a shortcut).
    """

    limited: bool
    tmax: float
    pmax: float
    wmax: float
    tbrk: float
    pbrk: float
    bmax: float
    curve: bool
    cw1: float
    cw2: float
    cw3: float
    cw4: float
    cw5: float
    cc1: float
    cc2: float
    cc3: float
    cc4: float
    cc5: float
    ck1: float
    ck2: float
    ck3: float
    ck4: float
    dzero: float
    bzero: float
    dlim: float
    tsafe: float
    psafe: float
    wsafe: float


def build_envelope(p: MonowheelParams, limited: bool = True) -> Envelope:
    """Return the :class:`Envelope` of vehicle ``p`` (``limited`` false: no limits)."""
    speeds = [getattr(p, f'engine_curve_speed_{k}') for k in range(1, CURVE_POINTS + 1)]
    fractions = [getattr(p, f'engine_curve_fraction_{k}') for k in range(1, CURVE_POINTS + 1)]
    couples = [f * p.max_engine_torque for f in fractions]
    slopes = [(couples[k + 1] - couples[k]) / (speeds[k + 1] - speeds[k])
              for k in range(CURVE_POINTS - 1)]
    e = Envelope._make([
        limited, p.max_engine_torque, p.max_engine_power, p.max_engine_speed,
        p.max_engine_braking_torque, p.max_engine_braking_power, p.max_brake_torque,
        min(fractions) < 1.0, *speeds, *couples, *slopes, 0.0, 0.0, 0.0,
        min(p.max_engine_torque, p.max_engine_braking_torque, *couples),
        min(p.max_engine_power, p.max_engine_braking_power),
        p.max_engine_speed * (1.0 - REV_TOL)])
    return e._replace(dzero=drive_bound(e, 0.0), bzero=braking_bound(e, 0.0),
                      dlim=drive_bound(e, e.wmax))


def curve_segment(e: Limits, w: float) -> int:
    """Return the table segment that holds speed ``w`` >= 0 (see :data:`CURVE`)."""
    if w <= e.cw1:
        return 0
    if w <= e.cw2:
        return 1
    if w <= e.cw3:
        return 2
    if w <= e.cw4:
        return 3
    if w <= e.cw5:
        return 4
    return 5


def curve_piece(e: Limits, j: int, w: float) -> float:
    """Segment ``j`` of the table at speed ``w`` [N m] (extended beyond its own points)."""
    if j == 0:
        return e.cc1
    if j == 1:
        return e.cc1 + e.ck1 * (w - e.cw1)
    if j == 2:
        return e.cc2 + e.ck2 * (w - e.cw2)
    if j == 3:
        return e.cc3 + e.ck3 * (w - e.cw3)
    if j == 4:
        return e.cc4 + e.ck4 * (w - e.cw4)
    return e.cc5


def curve_value(e: Limits, w: float) -> float:
    """Return the table at speed ``w`` >= 0 [N m]: linear between points, flat beyond its ends."""
    return curve_piece(e, curve_segment(e, w), w)


def drive_bound(e: Limits, w: float) -> float:
    """Largest drive couple at engine speed ``w`` >= 0 below the rev limiter [N m]."""
    limit = e.tmax
    if w * limit > e.pmax:
        limit = e.pmax / w
    if e.curve:
        t = curve_value(e, w)
        if t < limit:
            limit = t
    return limit


def braking_bound(e: Limits, w: float) -> float:
    """Largest engine-braking couple at engine speed ``w`` >= 0 [N m]."""
    limit = e.tbrk
    if w * limit > e.pbrk:
        limit = e.pbrk / w
    return limit


def drive_piece(e: Limits, drive: bool, w: float) -> tuple[int, float]:
    """Return the active piece of the drive (or braking) bound at ``w`` >= 0 and its value."""
    if not drive:
        if w * e.tbrk > e.pbrk:
            return POWER, e.pbrk / w
        return TORQUE, e.tbrk
    piece, limit = TORQUE, e.tmax
    if w * limit > e.pmax:
        piece, limit = POWER, e.pmax / w
    if e.curve:
        j = curve_segment(e, w)
        t = curve_piece(e, j, w)
        if t < limit:
            piece, limit = CURVE + j, t
    return piece, limit


def piece_value(e: Limits, drive: bool, piece: int, w: float) -> float:
    """Value of ``piece`` of the drive (or braking) bound at speed ``w`` > 0 [N m]."""
    if piece == TORQUE:
        return e.tmax if drive else e.tbrk
    if piece == POWER:
        return (e.pmax if drive else e.pbrk) / w
    if piece == CUT:
        return 0.0
    return curve_piece(e, piece - CURVE, w)


def piece_margin(e: Limits, drive: bool, piece: int, w: float, value: float) -> float:
    """How far ``piece`` (of value ``value`` at ``w``) stays the smallest one (>= 0: it is).

    The margins are continuous functions of ``w`` that change sign where another piece takes
    over (a kink of the bound), which is all the integrator's event location needs.
    """
    if not drive:
        if piece == TORQUE:
            return e.pbrk - w * value
        return e.tbrk - value
    margin = math.inf
    if piece != TORQUE:
        margin = e.tmax - value
    if piece != POWER:
        margin = min(margin, e.pmax - w * value)
    if e.curve:
        if piece < CURVE:
            margin = min(margin, curve_value(e, w) - value)
        else:
            j = piece - CURVE
            if j == 1:
                margin = min(margin, w - e.cw1, e.cw2 - w)
            elif j == 2:
                margin = min(margin, w - e.cw2, e.cw3 - w)
            elif j == 3:
                margin = min(margin, w - e.cw3, e.cw4 - w)
            elif j == 4:
                margin = min(margin, w - e.cw4, e.cw5 - w)
            elif j == 0:
                margin = min(margin, e.cw1 - w)
            else:
                margin = min(margin, w - e.cw5)
    return margin


def envelope_couple(e: Limits, ce: float, omega: float) -> float:
    """Return the requested couple ``ce`` [N m] clamped to the envelope at speed ``omega``.

    At omega = 0 either sign is drive. Within :data:`REV_TOL` of max_engine_speed the drive
    bound just below the limit applies (the integrator's hold then cuts what would pass it);
    above, no drive couple.
    """
    if not e.limited:
        return ce
    w = abs(omega)
    if ce * omega >= 0.0:
        if w > e.wmax * (1.0 + REV_TOL):
            return 0.0
        limit = drive_bound(e, min(w, e.wmax))
    else:
        limit = braking_bound(e, w)
    return min(max(ce, -limit), limit)
