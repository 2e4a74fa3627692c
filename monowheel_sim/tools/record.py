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
r"""Record the simulator's topics into a rosbag2 bag (MCAP), crash-tolerant.

Example::

    record --out runs/bag1                     # every topic of sim_node and controller_node
    record --out runs/bag2 joint_states /clock # only these (relative names take the namespace)
    record --out runs/bag3 /foo:std_msgs/msg/String   # another topic, with the type it must have
    record --recover runs/bag1                 # after kill -9 or a full disk: complete the bag

Stop it with Ctrl-C (SIGINT) or SIGTERM: it takes what the middleware had received before the
signal, then closes the bag (MCAP summary and ``metadata.yaml``, rosbag2 format version 9).

- **Topics.** Each topic is subscribed once a publisher of its type is discovered (the graph is
  polled every 0.2 s), so starting ``record`` first is fine. This package's topics have the
  types of its interfaces (matched by the last name: ``/mw1/joint_states`` is a JointState);
  another topic takes the type of its publishers when first discovered, or the one given as
  ``TOPIC:TYPE``. A publisher of another type gets a warning and is not recorded.
- **QoS.** Adapted to the publishers, as ``ros2 bag record`` does: reliable only if every
  publisher is reliable (``/clock`` is best effort), transient-local only if every publisher
  is, keep all on our side (nothing the middleware received is dropped). The publishers'
  offered profiles are stored in the bag.
- **Stamps.** ``--clock auto`` (default): sim time as soon as a ``/clock`` publisher is
  discovered, wall time only if none is ``--clock-wait`` s after the first publisher of a
  recorded topic was discovered; messages received meanwhile are held and written once the
  time base is known. In wall time a message's bag time is the middleware's receive time
  (never before that of the topic's previous message); in sim time it is the sim time at
  which the message was sent: the latest ``/clock`` sample sent before it, both by their
  publishers' send timestamps, so delivery and processing delays do not shift it. The
  publish time of every message is its publisher's send time (wall clock), as rosbag2 stores
  it. Header stamps are never touched.
- **Crash tolerance.** The data are written through to the operating system in complete
  chunks: no message stays unwritten longer than ``--flush-period`` s of wall time after the
  recorder took it from the middleware (plus the time one callback of the recorder takes).
  After ``kill -9`` or a full disk the file has no summary and there is no
  ``metadata.yaml``; ``record --recover BAG`` rewrites the complete chunks into a complete
  file and writes ``metadata.yaml``.
"""

from __future__ import annotations

import argparse
from collections import deque
from collections.abc import Callable, Sequence
import importlib
import math
import os
from pathlib import Path
import signal
import sys
import time
from typing import Any

from .mcapbag import BagIOError, BagWriter, TopicSpec, recover

__all__ = ['PACKAGE_TOPICS', 'PACKAGE_TYPES', 'BagRecorder', 'adapted_qos', 'interface_types',
           'main', 'offered_qos_dict']

#: The interface types of this package's topics (sim_node, controller_node, teleop_node:
#: docs/ros_interfaces.md, docs/control.md). Relative names are matched by a topic's last name;
#: cmd_vel is a Twist, or a TwistStamped for a controller with use_stamped_cmd_vel.
PACKAGE_TYPES: dict[str, tuple[str, ...]] = {
    '/clock': ('rosgraph_msgs/msg/Clock',),
    'cmd_vel': ('geometry_msgs/msg/Twist', 'geometry_msgs/msg/TwistStamped'),
    'cmd_torque': ('std_msgs/msg/Float64',),
    'cmd_brake': ('std_msgs/msg/Float64',),
    'cmd_couples': ('sensor_msgs/msg/JointState',),
    'joint_states': ('sensor_msgs/msg/JointState',),
    'powertrain_states': ('sensor_msgs/msg/JointState',),
    'odom': ('nav_msgs/msg/Odometry',),
    'wheel_pose': ('geometry_msgs/msg/PoseStamped',),
    'contact_wrench': ('geometry_msgs/msg/WrenchStamped',),
    'tyre_contact': ('sensor_msgs/msg/JointState',),
    'markers': ('visualization_msgs/msg/MarkerArray',),
    '/diagnostics': ('diagnostic_msgs/msg/DiagnosticArray',),
    '/tf': ('tf2_msgs/msg/TFMessage',),
    '/tf_static': ('tf2_msgs/msg/TFMessage',),
}
#: This package's topics, relative ones in the namespace (the default selection).
PACKAGE_TOPICS: tuple[str, ...] = tuple(PACKAGE_TYPES)
GRAPH_POLL_S = 0.2
CLOCK_HISTORY = 4096  # /clock samples kept to stamp messages by their receive time
HOLD_LIMIT = 200_000  # messages held while the time base is unknown; more are dropped


def interface_types(topic: str) -> tuple[str, ...] | None:
    """Return the types this package's interfaces give ``topic`` (fully qualified), or None."""
    if topic in PACKAGE_TYPES:
        return PACKAGE_TYPES[topic]
    last = topic.rsplit('/', 1)[-1]
    if not last.startswith('/') and last in PACKAGE_TYPES:
        return PACKAGE_TYPES[last]
    return None


def normalize_type(name: str) -> str:
    """Return ``pkg/msg/Name`` for ``pkg/Name`` or ``pkg/msg/Name``; ValueError otherwise."""
    parts = name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or parts[1] != 'msg' or not all(p.isidentifier() for p in parts):
        msg = f'{name!r} is not a message type (expected pkg/msg/Name)'
        raise ValueError(msg)
    return '/'.join(parts)


def offered_qos_dict(profile: Any) -> dict[str, Any]:
    """Return an rclpy ``QoSProfile`` as a rosbag2 version-9 metadata dictionary.

    A policy that discovery reports as unknown (history is not on the wire) is stored as
    ``system_default``: some rosbag2 releases fail on ``unknown`` (ros-visualization/rqt_bag
    #146), and ``ros2 bag play`` takes only reliability and durability from the offers.
    """

    def duration(d: Any) -> dict[str, int]:
        ns = int(d.nanoseconds)
        return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}

    def policy(value: Any) -> str:
        name = str(value.name).lower()
        return 'system_default' if name == 'unknown' else name

    return {
        'history': policy(profile.history),
        'depth': int(profile.depth),
        'reliability': policy(profile.reliability),
        'durability': policy(profile.durability),
        'deadline': duration(profile.deadline),
        'lifespan': duration(profile.lifespan),
        'liveliness': policy(profile.liveliness),
        'liveliness_lease_duration': duration(profile.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions),
    }


def adapted_qos(offered: Sequence[Any]) -> Any:
    """Return a subscription QoS compatible with every offered publisher profile (keep all)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    reliable = bool(offered) and all(p.reliability == ReliabilityPolicy.RELIABLE
                                     for p in offered)
    transient = bool(offered) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                      for p in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient
                    else DurabilityPolicy.VOLATILE))


def _message_class(msgtype: str) -> Any:
    package, _, name = msgtype.rpartition('/')
    return getattr(importlib.import_module(package.replace('/', '.')), name)


def _take_all(sub: Any, handle: Callable[[Any, Any], None], until_ns: int | None,
              limit: int | None = None) -> int:
    """Take the messages queued in ``sub`` and pass each with its info to ``handle``.

    Stops when the queue is empty, after ``limit`` messages, or after the first message the
    middleware received after ``until_ns`` [ns, wall clock] (that one is handled too).
    Returns how many were taken. (rclpy's executor takes the same way, one message per
    wait; taking in a loop costs a fraction of that per message.)
    """
    n = 0
    with sub.handle:
        while limit is None or n < limit:
            taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is None:
                return n
            data, info = taken
            handle(data, info)
            n += 1
            if until_ns is not None and info['received_timestamp'] > until_ns:
                return n
    return n


class BagRecorder:
    """Records topics of ``node`` into a new rosbag2 bag; the caller spins the node's executor.

    ``topics``: names (relative ones take the node's namespace), ``TOPIC:TYPE`` to fix a
    type; ``None`` = this package's. ``clock``: ``'auto'``, ``'sim'`` or ``'wall'`` (see the
    module docstring), ``clock_wait`` [s] for ``'auto'``. ``flush_period`` [s of wall time]:
    how long a message may stay unwritten. ``enabled`` False drops messages (the demo sets it
    once its run starts). A failing write stops the recording and sets ``failed``.
    Raises :class:`~monowheel_sim.tools.mcapbag.BagIOError` if the bag cannot be created.
    """

    def __init__(self, node: Any, path: Path, *, topics: Sequence[str] | None = None,
                 clock: str = 'auto', clock_wait: float = 2.0, flush_period: float = 0.5,
                 log: Callable[[str], None] | None = None,
                 warn: Callable[[str], None] | None = None) -> None:
        """Open the bag (the directory must not exist) and start watching the graph."""
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rosbags.typesys import Stores, get_typestore
        from rosgraph_msgs.msg import Clock

        if clock not in ('auto', 'sim', 'wall'):
            msg = f'clock {clock!r}: expected auto, sim or wall'
            raise ValueError(msg)
        if not (math.isfinite(flush_period) and flush_period > 0.0):
            msg = f'flush period must be > 0 s, got {flush_period!r}'
            raise ValueError(msg)
        if not (math.isfinite(clock_wait) and clock_wait >= 0.0):
            msg = f'clock wait must be >= 0 s, got {clock_wait!r}'
            raise ValueError(msg)
        self.node = node
        self.path = Path(path)
        self.flush_period = flush_period
        self.clock_wait = clock_wait
        self.enabled = True
        self.failed: BagIOError | None = None
        self._log = log or (lambda text: node.get_logger().info(text))
        self._warn = warn or (lambda text: node.get_logger().warning(text))
        self.wanted = self._resolve(PACKAGE_TOPICS if topics is None else topics,
                                    node.get_namespace())
        self._typestore = get_typestore(Stores.ROS2_KILTED)
        for msgtype in {t for types in self.wanted.values() if types for t in types}:
            if msgtype not in self._typestore.fielddefs:
                msg = f'type {msgtype}: unknown (not a ROS 2 Kilted message type)'
                raise ValueError(msg)
        from mcap.writer import LIBRARY_IDENTIFIER

        self._writer = BagWriter(self.path, ros_distro=os.environ.get('ROS_DISTRO', ''),
                                 library=f'monowheel_sim record; {LIBRARY_IDENTIFIER}')
        self.time_base: str | None = None if clock == 'auto' else clock
        self._types: dict[str, str] = {}
        self._subscriptions: dict[str, Any] = {}
        self._skipped: set[str] = set()
        self._warned: set[tuple[str | bytes, ...]] = set()
        self._seen_gids: dict[str, set[bytes]] = {}
        self._clock_found = False
        self._first_discovery: float | None = None
        self._clock: deque[tuple[int, int]] = deque(maxlen=CLOCK_HISTORY)
        self._held: list[tuple[str, int, int, bytes]] = []
        self._last_wall: dict[str, int] = {}
        self._dropped = 0
        self._dirty_since: float | None = None
        self._last_poll = -math.inf
        self._closed = False
        self.drained = 0
        self.drain_s = 0.0
        self._clock_sub = None
        if clock != 'wall':
            qos = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                             reliability=ReliabilityPolicy.BEST_EFFORT)
            self._clock_sub = node.create_subscription(Clock, '/clock', self._on_clock, qos)
        # The timer flushes when no message comes: a tick early rather than a tick late, so
        # that nothing stays unwritten longer than the flush period (plus a callback's time).
        self._tick_s = min(GRAPH_POLL_S, flush_period / 4.0)
        self._flush_age = flush_period - self._tick_s
        self._batch = False  # taking in a batch: /clock was taken first
        self._timer = node.create_timer(self._tick_s, self._tick)

    @staticmethod
    def _resolve(topics: Sequence[str], namespace: str) -> dict[str, tuple[str, ...] | None]:
        ns = namespace.rstrip('/')
        wanted: dict[str, tuple[str, ...] | None] = {}
        for item in topics:
            name, sep, typ = item.partition(':')
            if not name or any(c.isspace() for c in name):
                msg = f'topic {item!r}: not a topic name'
                raise ValueError(msg)
            full = name if name.startswith('/') else f'{ns}/{name}'
            types = (normalize_type(typ),) if sep else interface_types(full)
            wanted[full] = types
        return wanted

    @property
    def subscribed(self) -> set[str]:
        """The topics subscribed so far (fully qualified)."""
        return set(self._subscriptions)

    def matched(self, topics: Sequence[str]) -> bool:
        """Whether the subscription of each of ``topics`` has matched a publisher.

        (Names as given to the recorder; a topic not subscribed yet is not matched.)
        """
        resolved = self._resolve(topics, self.node.get_namespace())
        return all(t in self._subscriptions
                   and self._subscriptions[t].get_publisher_count() > 0 for t in resolved)

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic so far."""
        return dict(self._writer.counts)

    # ------------------------------------------------------------------ time

    def _on_clock(self, msg: Any, info: Any) -> None:
        sent = info['source_timestamp'] or info['received_timestamp'] or time.time_ns()
        self._clock.append((sent, msg.clock.sec * 1_000_000_000 + msg.clock.nanosec))
        if self.time_base is None:
            self._decide('sim', 'a /clock sample arrived')
        elif self.time_base == 'sim' and self._held:
            self._release_held()

    def _take_clock(self) -> None:
        if self._clock_sub is not None:
            _take_all(self._clock_sub, self._on_clock, None)

    def _sim_stamp(self, sent: int) -> int | None:
        """Return the sim time [ns] at wall time ``sent``: the latest /clock sample sent before.

        Both by their publishers' send timestamps, so that neither delivery nor processing
        delays shift it. The oldest sample kept if none was sent before; None before the
        first sample.
        """
        if not self._clock:
            return None
        for clock_sent, sim in reversed(self._clock):
            if clock_sent <= sent:
                return sim
        return self._clock[0][1]

    def _decide(self, base: str, why: str) -> None:
        self.time_base = base
        self._log(f'stamps in {base} time ({why})')
        self._release_held()

    def _release_held(self) -> None:
        if self.time_base == 'sim' and not self._clock:
            return  # a /clock publisher is known, its first sample has not arrived yet
        held, self._held = self._held, []
        for topic, recv, pub, data in held:
            stamp = self._sim_stamp(pub) if self.time_base == 'sim' else self._wall(topic, recv)
            self._write(topic, recv if stamp is None else stamp, pub, data)

    def _wall(self, topic: str, recv: int) -> int:
        """Wall stamp: the receive time, never before the topic's previous message's.

        A reliable message that had to be resent is delivered after its successors arrived
        and so carries a later receive time than they do; they become available with it.
        """
        stamp = max(recv, self._last_wall.get(topic, recv))
        self._last_wall[topic] = stamp
        return stamp

    # ------------------------------------------------------------------ messages

    def _on_message(self, data: bytes, info: Any, topic: str) -> None:
        if not self.enabled or self.failed is not None or self._closed:
            return
        recv = info['received_timestamp'] or time.time_ns()
        pub = info['source_timestamp'] or recv
        if self.time_base != 'wall' and not self._batch:
            self._take_clock()  # the /clock samples sent before this message, if not yet
        stamp: int | None = None
        if self.time_base == 'sim':
            stamp = self._sim_stamp(pub)
        elif self.time_base == 'wall':
            stamp = self._wall(topic, recv)
        if stamp is None:
            if len(self._held) < HOLD_LIMIT:
                self._held.append((topic, recv, pub, bytes(data)))
            else:
                self._dropped += 1
                self._warn_once(('hold',), f'holding {HOLD_LIMIT} messages while the time '
                                'base is unknown; dropping more (is the /clock publisher '
                                'running?)')
            return
        self._write(topic, stamp, pub, data)

    def _write(self, topic: str, stamp: int, pub: int, data: bytes) -> None:
        if self.failed is not None:
            return
        try:
            self._writer.write(topic, stamp, data, pub)
            now = time.monotonic()
            if self._dirty_since is None:
                self._dirty_since = now
            elif now - self._dirty_since >= self._flush_age:
                self.flush()
        except BagIOError as exc:
            self.failed = exc

    def flush(self) -> None:
        """Write everything written so far through to the operating system."""
        self._dirty_since = None
        try:
            self._writer.flush()
        except BagIOError as exc:
            self.failed = exc

    # ------------------------------------------------------------------ graph

    def _tick(self) -> None:
        if self._closed or self.failed is not None:
            return
        now = time.monotonic()
        if now - self._last_poll >= GRAPH_POLL_S:
            self._last_poll = now
            self._poll_graph(now)
        if (self.time_base is None and self._first_discovery is not None
                and now - self._first_discovery >= self.clock_wait):
            self._decide('wall', f'no /clock publisher {self.clock_wait:g} s after the first '
                                 'publisher was discovered')
        if self._dirty_since is not None and now - self._dirty_since >= self._flush_age:
            self.flush()

    def _warn_once(self, key: tuple[str | bytes, ...], text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self._warn(text)

    def _poll_graph(self, now: float) -> None:
        if self.time_base is None and not self._clock_found:
            clocks = [i for i in self.node.get_publishers_info_by_topic('/clock')
                      if i.topic_type == 'rosgraph_msgs/msg/Clock']
            if clocks:
                self._clock_found = True
                self._decide('sim', 'a /clock publisher was discovered')
        for topic, allowed in self.wanted.items():
            if topic in self._skipped:
                continue
            infos = self.node.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            if self._first_discovery is None:
                self._first_discovery = now
            if topic in self._subscriptions:
                self._check_publishers(topic, infos)
                continue
            self._try_subscribe(topic, allowed, infos)

    def _foreign(self, topic: str, info: Any, expected: str) -> None:
        node = f'{info.node_namespace.rstrip("/")}/{info.node_name}'
        self._warn_once(('type', topic, bytes(info.endpoint_gid)),
                        f'{topic}: a publisher ({node}) offers {info.topic_type}, not '
                        f'{expected}; its messages are not recorded')

    def _check_publishers(self, topic: str, infos: Sequence[Any]) -> None:
        seen = self._seen_gids.setdefault(topic, set())
        for info in infos:
            gid = bytes(info.endpoint_gid)
            if gid in seen:
                continue
            seen.add(gid)
            if info.topic_type != self._types[topic]:
                self._foreign(topic, info, self._types[topic])

    def _try_subscribe(self, topic: str, allowed: tuple[str, ...] | None,
                       infos: Sequence[Any]) -> None:
        offered = {i.topic_type for i in infos}
        if allowed is None:
            if len(offered) > 1:
                self._skipped.add(topic)
                self._warn(f'not recording {topic}: its publishers offer '
                           f'{", ".join(sorted(offered))}; name one as {topic}:TYPE')
                return
            msgtype = offered.pop()
        else:
            chosen = [t for t in allowed if t in offered]
            if not chosen:
                for info in infos:
                    self._foreign(topic, info, ' or '.join(allowed))
                return
            msgtype = chosen[0]
        matching = [i for i in infos if i.topic_type == msgtype]
        for info in infos:
            if info.topic_type != msgtype:
                self._foreign(topic, info, msgtype)
        try:
            cls = _message_class(msgtype)
        except (ImportError, AttributeError, ValueError) as exc:
            self._skipped.add(topic)
            self._warn(f'not recording {topic} ({msgtype}): no Python message module ({exc})')
            return
        if msgtype not in self._typestore.fielddefs:
            self._skipped.add(topic)
            self._warn(f'not recording {topic} ({msgtype}): no message definition for it in '
                       'the rosbags typestore (name a known type as TOPIC:TYPE)')
            return
        msgdef, _ = self._typestore.generate_msgdef(msgtype, ros_version=2)
        ours = self._typestore.hash_rihs01(msgtype)
        theirs = {str(getattr(i, 'topic_type_hash', '')) for i in matching} - {'', 'INVALID'}
        if theirs and theirs != {ours}:
            self._warn(f'{topic}: the publishers\' type hash {", ".join(sorted(theirs))} is '
                       f'not that of the stored {msgtype} definition ({ours})')
        type_hash = sorted(theirs)[0] if len(theirs) == 1 else ours
        try:
            self._writer.add_topic(TopicSpec(
                topic, msgtype, msgdef, type_hash,
                tuple(offered_qos_dict(i.qos_profile) for i in matching)))
        except BagIOError as exc:
            self.failed = exc
            return
        self._types[topic] = msgtype
        self._seen_gids[topic] = {bytes(i.endpoint_gid) for i in infos}
        qos = adapted_qos([i.qos_profile for i in matching])
        self._subscriptions[topic] = self.node.create_subscription(
            cls, topic, lambda data, info, t=topic: self._on_message(data, info, t), qos,
            raw=True)
        self._log(f'recording {topic} ({msgtype}, {qos.reliability.name.lower()})')

    # ------------------------------------------------------------------ closing

    def take_pending(self, until_ns: int | None = None, limit: int | None = 1000) -> int:
        """Take and write what the middleware has queued: ``/clock`` first, then each topic.

        Per subscription until its queue is empty, ``limit`` messages are taken, or it
        delivers a message received after ``until_ns`` [ns, wall clock]. Call it after each
        ``spin_once`` (``record`` does): it keeps up with far more traffic than one message
        per executor wait. Returns the number taken.
        """
        if self._closed or self.failed is not None:
            return 0
        n = 0
        if self._clock_sub is not None:
            n += _take_all(self._clock_sub, self._on_clock, until_ns, limit)
        self._batch = True
        try:
            for topic, sub in self._subscriptions.items():

                def handle(data: Any, info: Any, t: str = topic) -> None:
                    self._on_message(data, info, t)

                n += _take_all(sub, handle, until_ns, limit)
        finally:
            self._batch = False
        return n

    def drain(self, until_ns: int | None = None) -> int:
        """Take what the middleware has received up to ``until_ns`` [ns, wall clock].

        Takes from every subscription (``/clock`` first) until its queue is empty or it
        delivers a message received after ``until_ns`` (default: now); returns the count.
        """
        n = self.take_pending(time.time_ns() if until_ns is None else until_ns, None)
        self.drained += n
        return n

    def close(self, until_ns: int | None = None) -> None:
        """Drain (up to ``until_ns``), then close the bag: MCAP summary and ``metadata.yaml``.

        Raises :class:`~monowheel_sim.tools.mcapbag.BagIOError` if that cannot be written
        (or a write failed before); the data flushed before stay recoverable.
        """
        if self._closed:
            return
        self._timer.cancel()
        start = time.monotonic()
        if self.failed is None:
            self.drain(until_ns)
        self.drain_s = time.monotonic() - start
        self._closed = True
        if self.time_base is None:
            self.time_base = 'sim' if self._clock or self._clock_found else 'wall'
        if self._held and self.time_base == 'sim' and not self._clock:
            self._warn(f'no /clock sample arrived: {len(self._held)} held messages are '
                       'written with their wall-clock receive time')
            self.time_base = 'wall'
        self._release_held()
        if self._dropped:
            self._warn(f'{self._dropped} messages were dropped while the time base was unknown')
        if self.failed is not None:
            self._writer.abort()
            raise self.failed
        try:
            self._writer.close()
        except BagIOError as exc:
            self.failed = exc
            self._writer.abort()
            raise

    def abort(self) -> None:
        """Stop without a summary (after a failed write): the file stays recoverable."""
        self._closed = True
        self._timer.cancel()
        self._writer.abort()


# ---------------------------------------------------------------------------- command line


def build_parser() -> argparse.ArgumentParser:
    """Build the command-line interface."""
    parser = argparse.ArgumentParser(
        prog='record', description=__doc__.split('\n\n')[0],
        epilog=__doc__.split('\n\n', 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('topics', nargs='*', metavar='TOPIC[:TYPE]',
                        help='topics to record (default: all of this package\'s: '
                             + ', '.join(PACKAGE_TOPICS) + ')')
    parser.add_argument('--out', '-o', type=Path, default=None,
                        help='bag directory to create (default: rosbag2_<local time>)')
    parser.add_argument('--storage', '-s', choices=('mcap', 'sqlite3'), default='mcap',
                        help='storage plugin: mcap, the only one written (sqlite3: convert a '
                             'recorded bag with rosbags-convert --dst-storage sqlite3)')
    parser.add_argument('--clock', choices=('auto', 'sim', 'wall'), default='auto',
                        help='time base of the bag stamps (default: %(default)s)')
    parser.add_argument('--clock-wait', type=float, default=2.0,
                        help='auto: wall time if no /clock publisher is discovered this long '
                             'after the first publisher of a recorded topic [s] '
                             '(default: %(default)s)')
    parser.add_argument('--flush-period', type=float, default=0.5,
                        help='longest time a message stays unwritten [s of wall time] '
                             '(default: %(default)s)')
    parser.add_argument('--node-name', default='record',
                        help='name of the recorder node (default: %(default)s)')
    parser.add_argument('--recover', type=Path, default=None, metavar='BAG',
                        help='complete the bag BAG left by a killed recorder or a full disk '
                             '(rewrites its MCAP file from the complete chunks, writes '
                             'metadata.yaml) and exit; no recording')
    return parser


def check_topics(items: Sequence[str]) -> None:
    """Raise ValueError (one line) for a bad ``TOPIC[:TYPE]`` or a type rosbags does not know."""
    from rosbags.typesys import Stores, get_typestore

    known = get_typestore(Stores.ROS2_KILTED).fielddefs
    for types in BagRecorder._resolve(items, '/').values():
        for msgtype in types or ():
            if msgtype not in known:
                msg = f'type {msgtype}: unknown (not a ROS 2 Kilted message type)'
                raise ValueError(msg)


def _error(text: str) -> None:
    print(f'record: error: {text}', file=sys.stderr, flush=True)


def recover_main(bag: Path) -> int:
    """``record --recover BAG``: complete the bag; 0, 1 (cannot write) or 2 (not a bag)."""
    if not bag.is_dir():
        _error(f'{bag}: not a bag directory')
        return 2
    try:
        report = recover(bag)
    except BagIOError as exc:
        _error(str(exc))
        return 1 if str(exc).startswith('cannot ') else 2
    for f in report.files:
        if f.rewritten:
            dropped = f.size - f.kept_bytes
            tail = (f'; dropped the last {dropped} bytes ({f.problem})' if dropped
                    else f' ({f.problem})')
            print(f'record: {f.path.name}: rewrote {f.messages} messages{tail}')
        else:
            print(f'record: {f.path.name}: complete, {f.messages} messages')
    print(f'record: wrote {bag / "metadata.yaml"}: {sum(report.counts.values())} messages')
    for topic, count in sorted(report.counts.items()):
        print(f'  {topic:<24} {count}')
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Record until SIGINT/SIGTERM; ``--recover BAG`` completes a bag instead.

    Returns 0, 1 (a write failed) or 2 (bad arguments, an existing or uncreatable bag).

    ROS arguments (``--ros-args -r __ns:=/mw1 ...``) after our own go to rclpy.
    """
    from rclpy.utilities import remove_ros_args

    full = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(remove_ros_args(['record', *full])[1:])
    if args.recover is not None:
        return recover_main(args.recover)
    if args.storage != 'mcap':
        _error(f'--storage {args.storage}: record writes MCAP only (the crash-tolerant '
               'layout); convert a recorded bag with rosbags-convert --src BAG --dst NEW '
               '--dst-storage sqlite3')
        return 2
    if not (math.isfinite(args.flush_period) and args.flush_period > 0.0):
        _error(f'--flush-period must be > 0 s, got {args.flush_period!r}')
        return 2
    if not (math.isfinite(args.clock_wait) and args.clock_wait >= 0.0):
        _error(f'--clock-wait must be >= 0 s, got {args.clock_wait!r}')
        return 2
    try:
        check_topics(args.topics)
    except ValueError as exc:
        _error(str(exc))
        return 2
    out = args.out or Path(time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S'))
    if out.exists():
        _error(f'{out} exists already; give a new bag directory')
        return 2
    # Loopback-only DDS before rclpy starts (docs/security.md), or one line and status 2.
    from ..ros_environment import NetworkSettingError, apply_checked_environment

    try:
        apply_checked_environment('record', os.environ)
    except NetworkSettingError as exc:
        print(f'record: error: {exc}', file=sys.stderr)
        return 2
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    stopping: list[tuple[int, int, float]] = []  # (signal, wall ns, monotonic s)

    def on_signal(signum: int, _frame: Any) -> None:
        if not stopping:
            stopping.append((signum, time.time_ns(), time.monotonic()))

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    context = rclpy.Context()
    rclpy.init(args=['record', *full], context=context,
               signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(args.node_name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    status = 0
    recorder: BagRecorder | None = None
    closed_after: float | None = None
    try:
        try:
            recorder = BagRecorder(node, out, topics=args.topics or None, clock=args.clock,
                                   clock_wait=args.clock_wait, flush_period=args.flush_period,
                                   log=lambda text: print(f'record: {text}', flush=True),
                                   warn=lambda text: print(f'record: warning: {text}',
                                                           file=sys.stderr, flush=True))
        except (BagIOError, ValueError) as exc:
            _error(str(exc))
            return 2
        print(f'record: recording into {out} (mcap; stamps in '
              f'{recorder.time_base or "sim or wall (auto)"} time)', flush=True)
        while not stopping and recorder.failed is None:
            executor.spin_once(timeout_sec=0.1)
            recorder.take_pending()
        try:
            recorder.close(stopping[0][1] if stopping else None)
            if stopping:
                closed_after = time.monotonic() - stopping[0][2]
        except BagIOError as exc:
            _error(f'{exc}; the data written before stay in the file: complete it with '
                   f'"record --recover {out}"')
            status = 1
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    counts = recorder.counts if recorder else {}
    total = sum(counts.values())
    when = (f'; closed {closed_after:.3f} s after {signal.Signals(stopping[0][0]).name} '
            f'({recorder.drained} messages taken from the middleware in '
            f'{recorder.drain_s:.3f} s)' if closed_after is not None and recorder else '')
    print(f'record: wrote {total} messages to {out}{when}', flush=True)
    for topic, count in sorted(counts.items()):
        print(f'  {topic:<24} {count}')
    return status


if __name__ == '__main__':
    sys.exit(main())
