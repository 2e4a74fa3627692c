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
r"""Plot a run: a rosbag2 bag (``record``, ``demo``, ``ros2 bag record``) or a ``simulate`` CSV.

Example::

    plot runs/bag1 --params config/monowheel.yaml          # writes runs/bag1.png
    plot run.csv --out run.png
    plot run.csv --animate --speedup 2 --out run.gif       # the vehicle moving, to scale

One PNG with five panels over time: speed (and the ``cmd_vel`` set-point if recorded), frame
angle, engine and brake couples, contact forces with the slip margin |Fx|/(mu_s Fy), and energy
(the vehicle's mechanical energy and the work the engine delivered); with the tyre's contact
known, a sixth panel (the slip speed and the clearance), and every panel shaded where the tyre
slides or flies. From a bag the state comes from ``joint_states``, the forces from
``contact_wrench``, the engine's couple and speed from ``powertrain_states`` (what the sim
applied: after its envelope, the command timeout and in any variant) and the brake's limit from
``cmd_brake`` held and clamped to its range; the vehicle (``--params``, default: the built-in
one) gives mu, R and the energy. A bag without ``powertrain_states`` (recorded without it, or
before sim_node published it) gets the engine couple from the frame joint's effort through the
drivetrain of ``--params``; the couples panel names the source. (A sim_node from before the
powertrain had no drivetrain losses: give its bags a vehicle file with
``drivetrain_efficiency: 1.0``.) The tyre's contact (mode, slip, slip speed, clearance) comes
from ``tyre_contact``; in a bag without it, from ``odom``: the slip speed is its twist.x - R *
theta2_dot (``wheel_joint``), exact, the clearance its pose.z - R, and the mode flight where the
clearance is above 0 or ``contact_wrench`` is zero, sliding where the slip speed is not 0, else
rolling. The wheel centre's position and speed are then R * theta2 + slip and R * theta2_dot +
slip_speed. Time is sim time from the messages: the header stamps of stamped topics, and for the
unstamped commands the sim time at which they were published (see :func:`read_bag`), not the
bag's receive times.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import csv
from dataclasses import dataclass, field
import math
from pathlib import Path
import sys
from typing import Any

import numpy as np
import numpy.typing as npt

from ..config.description import FRAME_JOINT, TYRE_CONTACT_NAMES, TYRE_CONTACT_TOPIC, WHEEL_JOINT
from ..config.run_files import load_run_vehicle
from ..model import MonowheelModel, MonowheelParams, ParameterError, limit_couples
from ..model.dynamics import CONTACT_NAMES
from ..model.measures import slip_margin
from .bagio import BagError, BagMessage, decoder, read_messages

__all__ = ['RunData', 'main', 'plot_run', 'read_bag', 'read_csv']

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class RunData:
    """A run as arrays over time [s] (since ``t0``).

    ``state`` rows are (theta1, theta2, theta1', theta2') [rad, rad/s]; ``engine_torque`` /
    ``brake_torque`` [N m] the couples applied over the step ending at each sample;
    ``fx``/``fy`` [N] and ``slip_margin`` [1] on their own times ``force_t``; ``energy`` [J]
    the mechanical energy, ``work`` [J] the engine's work since the start; ``setpoint`` [m/s]
    NaN where none was recorded; ``diagnostics`` the last key/values of each status name;
    ``engine_source`` where the engine couple comes from (``powertrain_states``; in a bag of
    an older sim_node the frame joint's effort or the commands through the limits; the CSV's
    ``engine_torque`` column). ``missing`` counts, per stamped state topic of the bag, the
    publish stamps that another state topic has and it lacks (the sim publishes all state
    topics at each publish boundary with one stamp, so each is a sample lost between the sim
    and the bag: a subscriber that fell more than the publisher's depth behind); the series
    hold their previous sample over such a stamp.

    The tyre's contact, on the times ``t``, where the source has it (else None): ``slip_speed``
    [m/s] (x' - R theta2', 0 while rolling), ``clearance`` [m] (0 in contact) and ``contact``
    (an array of ``'rolling'``, ``'sliding'``, ``'flight'``). ``x`` and ``speed`` are the wheel
    centre's position along the road and its rate dx/dt. ``slip_margin`` is NaN where the tyre
    does not roll.
    """

    t: Array
    state: Array
    speed: Array
    x: Array
    setpoint: Array
    engine_torque: Array
    brake_torque: Array
    force_t: Array
    fx: Array
    fy: Array
    slip_margin: Array
    energy: Array
    work: Array
    counts: dict[str, int] = field(default_factory=dict)
    diagnostics: dict[str, dict[str, str]] = field(default_factory=dict)
    engine_source: str = "simulate's CSV"
    missing: dict[str, int] = field(default_factory=dict)
    slip_speed: Array | None = None
    clearance: Array | None = None
    contact: npt.NDArray[np.str_] | None = None

    @property
    def slip_t(self) -> Array:
        """Times of ``slip_margin`` (= ``force_t``)."""
        return self.force_t


#: The tyre's contact modes, as simulate's CSV writes them (dynamics.CONTACT_NAMES).
CONTACT_MODES = ('rolling', 'sliding', 'flight')


def contact_intervals(t: Array, contact: npt.NDArray[np.str_]) -> dict[str, list[tuple[float,
                                                                                      float]]]:
    """Return, for ``'sliding'`` and ``'flight'``, the intervals [s] the tyre spent in them.

    A mode holds from the first sample in it to the next sample in another mode (the switch
    lies between them), or to the last sample.
    """
    out: dict[str, list[tuple[float, float]]] = {'sliding': [], 'flight': []}
    n = len(t)
    i = 0
    while i < n:
        j = i
        while j + 1 < n and contact[j + 1] == contact[i]:
            j += 1
        mode = str(contact[i])
        if mode in out:
            out[mode].append((float(t[i]), float(t[min(j + 1, n - 1)])))
        i = j + 1
    return out


#: The state topics sim_node publishes at each publish boundary, all with the boundary's stamp.
STAMPED_STATE = ('joint_states', 'powertrain_states', 'contact_wrench', TYRE_CONTACT_TOPIC)


def _missing_stamps(messages: dict[str, list[Any]]) -> dict[str, int]:
    """Per topic, the header stamps of the other topics in ``messages`` that it lacks.

    Only between the latest first stamp and the earliest last stamp of the topics: a
    recorder subscribes to each topic when it discovers it, and stops them one by one.
    """
    stamps = {name: {m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                     for m in items} for name, items in messages.items() if items}
    if not stamps:
        return {}
    lo = max(min(s) for s in stamps.values())
    hi = min(max(s) for s in stamps.values())
    every = {s for have in stamps.values() for s in have if lo <= s <= hi}
    return {name: len(every - have) for name, have in stamps.items()}


def _held(times: list[float], values: list[float], at: Array) -> Array:
    """Zero-order hold of (times, values) onto ``at`` (0 before the first value)."""
    if not times:
        return np.zeros_like(at)
    idx = np.searchsorted(np.array(times), at, side='right') - 1
    out = np.array(values, dtype=float)[np.clip(idx, 0, None)]
    out[idx < 0] = 0.0
    return out


def _energy_and_work(model: MonowheelModel, t: Array, state: Array, ce: Array, cb: Array,
                     power: Array | None = None) -> tuple[Array, Array]:
    """Return the mechanical energy [J] and the engine's work [J] at each sample.

    The work by the trapezoid rule over ``power`` [W], else over the engine power the model
    gives for the couples ``ce``, ``cb``.
    """
    energy = np.array([model.energy(tuple(row)) for row in state])
    if power is None:
        power = np.array([model.evaluate(tuple(row), float(a), float(b)).engine_power
                          for row, a, b in zip(state, ce, cb, strict=True)])
    work = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(t) * (power[1:] + power[:-1]))])
    return energy, work


def _engine_from_efforts(model: MonowheelModel, state: Array, frame_effort: Array,
                         ce_cmd: Array, cb_cmd: Array) -> Array:
    """Return the engine couple Ce [N m] the sim applied, from its frame joint efforts.

    For bags without ``powertrain_states``. sim_node's frame effort is ``-(T - B - c (w2 -
    w1))`` (``full`` model; T the drivetrain's couple on the wheel, B the brake's couple on the
    frame, c the bearing damping), computed from the couples it applied over the step ending
    at each sample: so ``T = c (w2 - w1) - effort + B``, whatever the commands' delivery
    (late, lost, or timed out in the sim), and Ce = T / (eta ne) in drive, T eta / ne in
    overrun. B is 0 where no brake is commanded; elsewhere the commanded brake's couple at
    that state is used.
    """
    p = model.params
    rel = state[:, 3] - state[:, 2]
    wheel_couple = p.bearing_damping * rel - frame_effort
    brake = np.array([model.evaluate(tuple(row), float(a), float(b)).brake_couple if b > 0.0
                      else 0.0 for row, a, b in zip(state, ce_cmd, cb_cmd, strict=True)])
    drive = wheel_couple + brake
    side = np.where(rel < 0.0, -1.0, 1.0)
    eta, ne = p.drivetrain_efficiency, p.engine_ratio
    return np.asarray(np.where(drive * side > 0.0, drive / (eta * ne), drive * eta / ne),
                      dtype=float)


def _header_ns(msg: Any) -> int | None:
    """Return the header stamp [ns] of a stamped message, None for an unstamped type."""
    header = getattr(msg, 'header', None)
    if header is None:
        return None
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _sim_times(items: list[tuple[BagMessage, Any]], reference: list[tuple[BagMessage, int]]
               ) -> list[int]:
    """Sim times [ns] of messages: header stamps, else placed by the reference's stamps.

    A stamped series whose stamps are not all zero uses them. An unstamped message (a
    Float64 command, a Twist) gets the sim time at which it was published: its publish time
    (the publisher's send time, wall clock) interpolated in the reference series' publish
    times and header stamps (``joint_states``: when the sim sent which state). Where the bag
    has no separate publish times (they equal the bag times), its bag time is interpolated in
    the reference's bag times instead. Without a reference the bag time is used.
    """
    stamps = [_header_ns(msg) for _, msg in items]
    if items and all(s is not None for s in stamps) and any(stamps):
        return [int(s or 0) for s in stamps]
    own = [m for m, _ in items]
    if not reference:
        return [m.timestamp for m in own]
    separate = any(m.publish_time != m.timestamp for m, _ in reference)
    ref = sorted(((m.publish_time if separate else m.timestamp), h) for m, h in reference)
    x = np.array([r[0] for r in ref], dtype=float)
    y = np.array([r[1] for r in ref], dtype=float)
    at = np.array([(m.publish_time if separate else m.timestamp) for m in own], dtype=float)
    return [round(float(v)) for v in np.interp(at, x, y)]


def read_bag(path: Path, params: MonowheelParams, t0_ns: int | None = None,
             t1_ns: int | None = None) -> RunData:
    """Read a bag (any layout :mod:`.bagio` reads) into :class:`RunData`.

    Times are sim times from the messages (:func:`_sim_times`: header stamps for stamped
    topics, unstamped commands placed at the sim time they were published) minus ``t0_ns``
    (default: the first ``joint_states`` stamp); with ``t1_ns`` [ns of sim time] messages
    after it are left out. Topics are matched by their last name component, so a namespaced
    bag (``/mw1/joint_states``) works.
    """
    messages = read_messages(path)
    decode = decoder(messages)
    raw: dict[str, list[tuple[BagMessage, Any]]] = {}
    counts: dict[str, int] = {}
    diagnostics: dict[str, dict[str, str]] = {}
    wanted = {'joint_states', 'powertrain_states', 'cmd_vel', 'cmd_torque', 'cmd_brake',
              'contact_wrench', 'odom', TYRE_CONTACT_TOPIC, 'diagnostics'}
    for m in messages:
        counts[m.topic] = counts.get(m.topic, 0) + 1
        name = m.topic.rsplit('/', 1)[-1]
        if name not in wanted:
            continue
        msg = decode(m)
        if name == 'diagnostics':
            for status in msg.status:
                diagnostics[status.name] = {kv.key: kv.value for kv in status.values}
        raw.setdefault(name, []).append((m, msg))
    joints = raw.get('joint_states', [])
    if not joints:
        msg_text = f'{path}: no joint_states in the bag'
        raise BagError(msg_text)
    joint_ns = _sim_times(joints, [])
    reference = list(zip([m for m, _ in joints], joint_ns, strict=True))
    if t0_ns is None:
        t0_ns = min(joint_ns)
    series: dict[str, list[tuple[float, Any]]] = {}
    for name, items in raw.items():
        ns = joint_ns if name == 'joint_states' else _sim_times(items, reference)
        series[name] = sorted((((t - t0_ns) * 1e-9, msg) for t, (_, msg)
                               in zip(ns, items, strict=True)
                               if t1_ns is None or t <= t1_ns), key=lambda item: item[0])
    joints_t = series['joint_states']
    missing = _missing_stamps({name: [m for _, m in series[name]] for name in STAMPED_STATE
                               if name in series})
    if not joints_t:
        msg_text = f'{path}: no joint_states up to {t1_ns} ns of sim time'
        raise BagError(msg_text)
    t = np.array([s for s, _ in joints_t])
    rows = []
    frame_effort = []
    for _, m in joints_t:
        i, j = list(m.name).index(FRAME_JOINT), list(m.name).index(WHEEL_JOINT)
        rows.append((m.position[i], m.position[j], m.velocity[i], m.velocity[j]))
        frame_effort.append(float(m.effort[i]) if len(m.effort) == len(m.name) else 0.0)
    state = np.array(rows, dtype=float)
    r = params.wheel_radius
    wrench = series.get('contact_wrench', [])
    tyre = _tyre(t, state, series.get(TYRE_CONTACT_TOPIC, []), series.get('odom', []), wrench,
                 r)
    # The whole state (rolling, slip 0, without odom) for the model's energy and couples.
    full = state if tyre is None else np.column_stack([state, tyre.loose])

    def held(name: str, get: Any) -> Array:
        items = series.get(name, [])
        return _held([s for s, _ in items], [get(m) for _, m in items], t)

    if series.get('cmd_vel'):
        setpoint = held('cmd_vel', lambda m: (m.twist if hasattr(m, 'twist') else m).linear.x)
    else:
        setpoint = np.full_like(t, math.nan)
    ce = held('cmd_torque', lambda m: m.data)
    cb = held('cmd_brake', lambda m: m.data)
    # The brake's limit: the held command clamped to [0, max_brake_torque], as the sim does.
    cb = np.clip(cb, 0.0, params.max_brake_torque)
    model = MonowheelModel(params)
    power: Array | None = None
    if series.get('powertrain_states'):
        # What the sim applied, stamped like joint_states: the engine's couple and speed.
        def engine(m: Any, field_name: str) -> float:
            names = list(m.name)
            values = getattr(m, field_name)
            if 'engine' not in names or len(values) != len(names):
                return math.nan
            return float(values[names.index('engine')])

        ce = held('powertrain_states', lambda m: engine(m, 'effort'))
        power = ce * held('powertrain_states', lambda m: engine(m, 'velocity'))
        source = 'powertrain_states'
    else:
        # A bag of an older sim_node. The commands through the actuator limits at each state,
        # then, if the frame joint has efforts, the couple they say the sim applied.
        applied = [limit_couples(params, float(a), float(b), model.engine_speed(row))
                   for a, b, row in zip(ce, cb, state, strict=True)]
        ce = np.array([a for a, _ in applied], dtype=float)
        source = 'cmd_torque through the limits'
        if any(frame_effort):
            ce = _engine_from_efforts(model, full, np.array(frame_effort), ce, cb)
            source = "the frame joint's effort"
        power = ce * np.array([model.engine_speed(tuple(row)) for row in state])
    force_t = np.array([s for s, _ in wrench], dtype=float)
    fx = np.array([m.wrench.force.x for _, m in wrench], dtype=float)
    fy = np.array([m.wrench.force.z for _, m in wrench], dtype=float)
    slip = slip_margin(params.friction_coefficient, fx, fy)
    energy, work = _energy_and_work(model, t, full, ce, cb, power)
    if tyre is None:
        return RunData(t, state, r * state[:, 3], r * state[:, 1], setpoint, ce, cb, force_t,
                       fx, fy, slip, energy, work, counts, diagnostics, source, missing)
    # The rolling tyre's share of static friction: undefined where it slides or flies.
    at = np.clip(np.searchsorted(t, force_t, side='right') - 1, 0, len(t) - 1)
    slip = np.where(tyre.contact[at] == 'rolling', slip, math.nan)
    return RunData(t, state, r * state[:, 3] + tyre.loose[:, 1],
                   r * state[:, 1] + tyre.loose[:, 0], setpoint, ce, cb, force_t, fx, fy, slip,
                   energy, work, counts, diagnostics, source, missing, tyre.loose[:, 1],
                   tyre.loose[:, 2], tyre.contact)


@dataclass(frozen=True)
class _Tyre:
    """The tyre's contact from a bag: ``loose`` (n, 4) and ``contact`` (n,) on the times t.

    ``loose`` rows are (slip [m], slip_speed [m/s], clearance [m], clearance_rate [m/s]), the
    last four values of the model's state.
    """

    loose: Array
    contact: npt.NDArray[np.str_]


def _from_tyre_contact(msg: Any) -> tuple[tuple[float, float, float, float], str] | None:
    """Return ((slip, slip_speed, clearance, clearance_rate), mode) of a ``tyre_contact``.

    None if an entry is missing or the mode's code is not one of the model's.
    """
    try:
        names = list(msg.name)
        i, j, k = (names.index(n) for n in TYRE_CONTACT_NAMES)
        code = float(msg.position[k])
        mode = CONTACT_NAMES.get(int(code)) if code.is_integer() else None
        if mode is None:
            return None
        return ((float(msg.position[i]), float(msg.velocity[i]), float(msg.position[j]),
                 float(msg.velocity[j])), mode)
    except (ValueError, IndexError, OverflowError):
        return None


def _from_odom(msg: Any, theta2: float, theta2_dot: float, wrench: Any, r: float
               ) -> tuple[tuple[float, float, float, float], str]:
    """Return ((slip, slip_speed, clearance, clearance_rate), mode) from an ``odom``.

    slip = pose.x - R theta2, slip_speed = twist.x - R theta2_dot (exact: 0 while rolling),
    clearance = pose.z - R (0 if below) and its rate twist.z. Mode: flight where the clearance
    or its rate is above 0 or the contact wrench at the stamp is zero, sliding where the slip
    speed is not 0, else rolling.
    """
    pos, vel = msg.pose.pose.position, msg.twist.twist.linear
    loose = (float(pos.x) - r * theta2, float(vel.x) - r * theta2_dot,
             max(float(pos.z) - r, 0.0), float(vel.z))
    free = wrench is not None and wrench.wrench.force.x == 0.0 and wrench.wrench.force.z == 0.0
    if loose[2] > 0.0 or loose[3] > 0.0 or free:
        return loose, 'flight'
    return loose, ('sliding' if loose[1] != 0.0 else 'rolling')


def _tyre(t: Array, state: Array, contact: list[tuple[float, Any]],
          odom: list[tuple[float, Any]], wrench: list[tuple[float, Any]],
          r: float) -> _Tyre | None:
    """Return the tyre's contact at the times ``t`` of the states, None if the bag has none.

    From the ``tyre_contact`` message at each state's stamp (sim_node's own state and mode),
    else from the ``odom`` message at it (:func:`_from_odom`). A state with neither at its
    stamp (the recording's edges, a lost sample) holds the values before it (rolling, slip 0,
    before the first).
    """
    if not contact and not odom:
        return None
    contact_at, odom_at, wrench_at = dict(contact), dict(odom), dict(wrench)  # by time [s]
    loose = np.zeros((len(t), 4))
    modes = np.empty(len(t), dtype='<U7')
    last: tuple[tuple[float, float, float, float], str] = ((0.0, 0.0, 0.0, 0.0), 'rolling')
    for k, tk in enumerate(t):
        msg = contact_at.get(float(tk))
        got = _from_tyre_contact(msg) if msg is not None else None
        if got is None and float(tk) in odom_at:
            got = _from_odom(odom_at[float(tk)], state[k, 1], state[k, 3],
                             wrench_at.get(float(tk)), r)
        if got is not None:
            last = got
        loose[k], modes[k] = last
    return _Tyre(loose, modes)


def read_csv(path: Path) -> RunData:
    """Read the offline CSV of ``simulate`` (columns ``simulate.COLUMNS``).

    The tyre's columns (``simulate.CONTACT_COLUMNS``: slip_speed, clearance, contact) are read
    where present; a CSV of a simulate from before them has the others only (a rolling tyre).
    """
    from .simulate import BASE_COLUMNS, CONTACT_COLUMNS

    try:
        with path.open(encoding='utf-8') as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if header is None or any(c not in header for c in BASE_COLUMNS):
                msg = (f'{path}: not a simulate CSV (expected the columns '
                       f'{", ".join(BASE_COLUMNS)})')
                raise BagError(msg)
            rows = [row for row in reader if row]
        numeric = [c for c in header if c != 'contact']
        index = [header.index(c) for c in numeric]
        data = np.array([[float(row[i]) for i in index] for row in rows], dtype=float)
        contact = (np.array([row[header.index('contact')] for row in rows], dtype='<U7')
                   if 'contact' in header else None)
    except (OSError, UnicodeDecodeError) as exc:
        msg = f'{path}: cannot read ({exc})'
        raise BagError(msg) from None
    except IndexError:
        msg = f'{path}: a row of the CSV has fewer values than its header'
        raise BagError(msg) from None
    except ValueError as exc:
        if isinstance(exc, BagError):
            raise
        msg = f'{path}: non-numeric value in the CSV ({exc})'
        raise BagError(msg) from None
    if data.size == 0:
        msg = f'{path}: the CSV has no rows'
        raise BagError(msg)
    if contact is not None:
        unknown = sorted(set(contact.tolist()) - set(CONTACT_MODES))
        if unknown:
            msg = (f'{path}: unknown contact mode {unknown[0]!r} in the CSV (expected '
                   f'{", ".join(CONTACT_MODES)})')
            raise BagError(msg)
    col = {name: data[:, numeric.index(name)] for name in numeric}
    t = col['time']
    state = np.column_stack([col['theta1'], col['theta2'], col['theta1_dot'],
                             col['theta2_dot']])
    tyre = {name: col.get(name) for name in CONTACT_COLUMNS if name != 'contact'}
    return RunData(t, state, col['speed'], col['x'], np.full_like(t, math.nan),
                   col['engine_torque'], col['brake_torque'], t, col['fx'], col['fy'],
                   col['slip_margin'], col['energy'], col['work'], {'csv rows': len(t)},
                   slip_speed=tyre['slip_speed'], clearance=tyre['clearance'], contact=contact)


#: Shading of the contact modes in every panel: (colour, opacity, legend label).
SHADES = {'sliding': ('C1', 0.18, 'tyre sliding'), 'flight': ('C4', 0.25, 'tyre in flight')}


def _shade(ax: Any, intervals: dict[str, list[tuple[float, float]]]) -> None:
    """Shade the sliding and flight intervals [s] of ``ax`` (labelled once per mode)."""
    for mode, spans in intervals.items():
        colour, alpha, label = SHADES[mode]
        for k, (a, b) in enumerate(spans):
            ax.axvspan(a, b, color=colour, alpha=alpha, lw=0, label=label if k == 0 else None)


def _tyre_panel(ax: Any, data: RunData, intervals: dict[str, list[tuple[float, float]]]
                ) -> None:
    """Draw the slip speed [m/s] and the clearance [mm] with the contact modes shaded."""
    if data.slip_speed is not None:
        ax.plot(data.t, data.slip_speed, color='C0', label="slip speed x' - R*theta2'")
    ax.axhline(0.0, color='0.6', lw=0.5)
    ax.set_ylabel('slip speed [m/s]\n(> 0: skidding)')
    lines = ax.get_lines()[:1] if data.slip_speed is not None else []
    if data.clearance is not None:
        ax2 = ax.twinx()
        ax2.plot(data.t, 1e3 * data.clearance, color='C3', label='clearance')
        ax2.set_ylabel('clearance [mm]')
        ax2.set_ylim(bottom=0.0)
        lines = lines + ax2.get_lines()
    handles = lines + [h for h in ax.patches if h.get_label() and
                       not str(h.get_label()).startswith('_')]
    if data.contact is not None and not any(intervals.values()):
        ax.set_title('the tyre rolled throughout', fontsize='small', loc='right')
    ax.legend(handles, [str(h.get_label()) for h in handles], loc='upper left')


def plot_run(data: RunData, path: Path, title: str, *,
             max_frame_angle: float | None = None) -> None:
    """Write the figure (speed, frame angle, couples, forces, [tyre,] energy) to ``path``.

    With the tyre's contact known (``data.contact``, ``slip_speed`` or ``clearance``), a panel
    of the slip speed and the clearance comes before the energy, and every panel is shaded
    where the tyre slides or flies.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    tyre = data.contact is not None or data.slip_speed is not None or data.clearance is not None
    intervals = (contact_intervals(data.t, data.contact) if data.contact is not None
                 else {'sliding': [], 'flight': []})
    n = 6 if tyre else 5
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.5 * n), sharex=True, constrained_layout=True)
    ax = axes[0]
    if np.any(np.isfinite(data.setpoint)):
        ax.plot(data.t, data.setpoint, color='0.5', ls='--', label='set-point (cmd_vel)')
    ax.plot(data.t, data.speed, color='C0', label="speed dx/dt")
    if data.slip_speed is not None and np.any(data.slip_speed != 0.0):
        ax.plot(data.t, data.speed - data.slip_speed, color='C9', ls=':', lw=1.0,
                label="rim speed R*theta2'")
    ax.set_ylabel('speed [m/s]')
    ax.legend(loc='upper left')
    ax.set_title(title)

    ax = axes[1]
    ax.plot(data.t, np.degrees(data.state[:, 0]), color='C1', label='frame angle theta1')
    if max_frame_angle is not None:
        limit = math.degrees(max_frame_angle)
        for sign in (1, -1):
            ax.axhline(sign * limit, color='C3', ls=':',
                       label='max_frame_angle' if sign > 0 else None)
    ax.set_ylabel('frame angle [deg]\n(< 0: tilted forward)')
    ax.legend(loc='upper left')

    ax = axes[2]
    ax.plot(data.t, data.engine_torque, color='C2', label=f'engine Ce ({data.engine_source})')
    ax.set_ylabel('engine couple [N m]')
    ax2 = ax.twinx()
    ax2.plot(data.t, data.brake_torque, color='C4', label='brake limit Cb')
    ax2.set_ylabel('brake couple [N m]')
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [str(ln.get_label()) for ln in lines], loc='upper left')

    ax = axes[3]
    ax.plot(data.force_t, data.fx, color='C0', label='tangential Fx')
    ax.plot(data.force_t, data.fy, color='C1', label='normal Fy')
    ax.set_ylabel('contact force [N]')
    ax2 = ax.twinx()
    slip = np.where(np.isfinite(data.slip_margin), data.slip_margin, np.nan)
    ax2.plot(data.force_t, slip, color='C5', label='slip margin |Fx|/(mu_s Fy)'
             + (', rolling' if tyre else ''))
    ax2.axhline(1.0, color='C3', ls=':', label='tyre slides')
    ax2.set_ylabel('slip margin [1]')
    ax2.set_ylim(bottom=0.0)
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [str(ln.get_label()) for ln in lines], loc='upper left')

    ax = axes[-1]
    ax.plot(data.t, data.energy / 1e3, color='C0', label='mechanical energy')
    ax.plot(data.t, data.work / 1e3, color='C2', ls='--', label='engine work')
    ax.set_ylabel('energy [kJ]')
    ax.set_xlabel('time [s]')
    ax.legend(loc='upper left')

    if tyre:
        _shade(axes[4], intervals)
        _tyre_panel(axes[4], data, intervals)
    for other in axes:
        if not tyre or other is not axes[4]:
            _shade(other, intervals)  # after their legends: the tyre panel's names the shades
    fig.savefig(path, dpi=100)
    plt.close(fig)


def build_parser() -> argparse.ArgumentParser:
    """Build the command-line interface."""
    parser = argparse.ArgumentParser(
        prog='plot', description=__doc__.split('\n\n')[0],
        epilog=__doc__.split('\n\n', 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('input', type=Path,
                        help='bag directory, .mcap or .db3 file, or a simulate CSV (.csv)')
    parser.add_argument('--params', type=Path, default=None,
                        help='vehicle parameter file (ROS 2 YAML; default: the built-in '
                             'vehicle); names the vehicle in the title')
    parser.add_argument('--node-name', default='sim_node',
                        help='node section to read in the parameter file (default: %(default)s)')
    parser.add_argument('--out', '-o', type=Path, default=None,
                        help='PNG to write (default: the input path with .png)')
    parser.add_argument('--title', default=None, help='figure title (default: names the '
                                                      'vehicle and the input)')
    anim = parser.add_argument_group(
        'animation', 'with --animate: an animation of the vehicle to scale, in sim time, '
        'instead of the figure (default --out: the input path with .gif)')
    anim.add_argument('--animate', action='store_true',
                      help='write an animation (.gif, or .mp4 where ffmpeg is installed)')
    anim.add_argument('--fps', type=int, default=20,
                      help='frames per second of the animation (default: %(default)s)')
    anim.add_argument('--speedup', type=float, default=1.0,
                      help='sim seconds per second of animation (default: %(default)s, '
                           'real time)')
    anim.add_argument('--from', dest='start', type=float, default=None, metavar='T',
                      help='first sim time [s] to animate, on the plot\'s time axis '
                           '(default: the start)')
    anim.add_argument('--to', dest='end', type=float, default=None, metavar='T',
                      help='last sim time [s] to animate (default: the end)')
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns 0, or 2 for a bad input path, input, parameter file or output."""
    args = build_parser().parse_args(argv)
    try:
        if args.params is not None:
            params = load_run_vehicle(args.params, args.node_name)
            vehicle = f'vehicle {args.params.stem}'
        else:
            params, vehicle = MonowheelParams(), 'default vehicle'
        if not args.input.exists():
            msg = f'{args.input}: no such file or directory'
            raise BagError(msg)
        if args.input.is_file() and args.input.suffix == '.csv':
            data = read_csv(args.input)
        else:
            data = read_bag(args.input, params)
    except (BagError, ParameterError, ValueError) as exc:
        print(f'plot: error: {exc}', file=sys.stderr)
        return 2
    suffix = '.gif' if args.animate else '.png'
    out = args.out or args.input.with_name(args.input.name + suffix if args.input.is_dir()
                                           else args.input.stem + suffix)
    title = args.title or f'{vehicle}: {args.input.name}'
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except FileExistsError:  # a file where a directory of the path should be
        print(f'plot: error: cannot write {out}: {out.parent} is not a directory',
              file=sys.stderr)
        return 2
    except OSError as exc:
        print(f'plot: error: cannot write {out}: {exc.strerror or exc}', file=sys.stderr)
        return 2
    if args.animate:
        return _animate(args, data, params, out, title)
    try:
        plot_run(data, out, title)
    except OSError as exc:
        print(f'plot: error: cannot write {out}: {exc.strerror or exc}', file=sys.stderr)
        return 2
    except ValueError as exc:  # matplotlib: an output format it does not know
        print(f'plot: error: cannot write {out}: {exc}', file=sys.stderr)
        return 2
    print(f'plot: {args.input} ({len(data.t)} samples, {data.t[-1] - data.t[0]:.1f} s) '
          f'-> {out} ("{title}")')
    return 0


def _animate(args: argparse.Namespace, data: RunData, params: MonowheelParams, out: Path,
             title: str) -> int:
    from .animate import AnimationError, animate_run

    try:
        n = animate_run(data, params, out, title, fps=args.fps, speedup=args.speedup,
                        start=args.start, end=args.end)
    except AnimationError as exc:
        print(f'plot: error: {exc}', file=sys.stderr)
        return 2
    except OSError as exc:
        print(f'plot: error: cannot write {out}: {exc.strerror or exc}', file=sys.stderr)
        return 2
    print(f'plot: {args.input} -> {out} ({n} frames at {args.fps:g} fps, speedup '
          f'{args.speedup:g}, "{title}")')
    return 0


if __name__ == '__main__':
    sys.exit(main())
