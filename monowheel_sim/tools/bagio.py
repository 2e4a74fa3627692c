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
"""Read rosbag2 bags, whatever wrote them, including a bag whose recorder was killed.

:func:`read_messages` accepts

- a bag directory with ``metadata.yaml`` (``ros2 bag record``'s layout, ``<dir>_0.mcap``, split
  files ``_1``, ... or ``.db3``; the ``record`` tool writes the same),
- a bag directory without ``metadata.yaml`` (a recorder that was killed, or one that never wrote
  it): every ``.mcap`` / ``.db3`` file in it, in split order,
- a single ``.mcap`` or ``.db3`` file.

MCAP files are read with the ``mcap`` library's stream reader, record by record
(:class:`~monowheel_sim.tools.mcapbag.McapScan`): a file without its summary section (the
recorder died before closing it) yields every complete record and stops at the first
incomplete or corrupt one, so everything up to the last complete chunk is read and a partly
written chunk is lost. A ``.db3`` without the metadata row is read straight from its
``topics`` / ``messages`` tables (every committed transaction is there). A bag whose
``metadata.yaml`` names a compression mode (``ros2 bag record --compression-mode``) is read
with the ``rosbags`` reader.

Messages come back as raw CDR with the topic's type name and definition; :func:`decoder`
deserialises them with the rosbags typestore, registering types the store does not know from the
definitions stored in the bag.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import suppress
from dataclasses import dataclass
from pathlib import Path
import re
import sqlite3
from typing import Any

import yaml

from .mcapbag import BagIOError, McapScan

__all__ = ['BagError', 'BagMessage', 'bag_files', 'decoder', 'read_messages', 'scan_mcap']


class BagError(ValueError):
    """A path that is not a readable bag; the message names the path and the reason."""


@dataclass(frozen=True)
class BagMessage:
    """One message: topic, type (``pkg/msg/Name``), bag time [ns], CDR bytes, definition.

    ``timestamp`` is the bag (log) time, the recorder's receive time; ``publish_time`` [ns]
    the publisher's send time where the bag stores one (MCAP written by ``ros2 bag record``
    of Jazzy or later or by ``record``), else equal to ``timestamp``.
    """

    topic: str
    msgtype: str
    timestamp: int
    data: bytes
    msgdef: str = ''
    publish_time: int = -1

    def __post_init__(self) -> None:
        if self.publish_time < 0:
            object.__setattr__(self, 'publish_time', self.timestamp)


def _split_index(path: Path) -> tuple[int, str]:
    match = re.search(r'_(\d+)$', path.stem)
    return (int(match.group(1)) if match else -1, path.name)


def bag_files(path: Path) -> list[Path]:
    """Return the storage files of a bag directory (split order) or ``[path]`` for a file."""
    if path.is_file():
        if path.suffix not in ('.mcap', '.db3'):
            msg = f'{path}: not a bag (expected a .mcap or .db3 file or a bag directory)'
            raise BagError(msg)
        return [path]
    if not path.is_dir():
        msg = f'{path}: no such file or directory'
        raise BagError(msg)
    files = sorted((p for p in path.iterdir() if p.suffix in ('.mcap', '.db3')),
                   key=_split_index)
    if not files:
        msg = f'{path}: no .mcap or .db3 file in the bag directory'
        raise BagError(msg)
    return files


# ---------------------------------------------------------------------------- MCAP


def scan_mcap(path: Path) -> Iterator[BagMessage]:
    """Yield the messages of an MCAP file in file order, tolerating a truncated end.

    Stops quietly at the first record that is incomplete (file cut short) or does not decode
    (a partly flushed chunk); every record before it is used.
    """
    try:
        scan = McapScan(path)
        for channel, schema, message in scan.messages():
            name = schema.name if schema is not None else ''
            text = schema.data.decode(errors='replace') if schema is not None else ''
            yield BagMessage(channel.topic, name, message.log_time, message.data, text,
                             message.publish_time)
    except BagIOError as exc:
        raise BagError(str(exc)) from None


# ---------------------------------------------------------------------------- sqlite3


def _read_db3(path: Path) -> Iterator[BagMessage]:
    try:
        conn = sqlite3.connect(f'file:{path}?mode=ro', uri=True)
        try:
            topics = {tid: (name, typ) for tid, name, typ in
                      conn.execute('SELECT id, name, type FROM topics')}
            defs: dict[str, str] = {}
            with suppress(sqlite3.DatabaseError):  # format < 8 has no definitions
                defs = dict(conn.execute('SELECT topic_type, encoded_message_definition '
                                         'FROM message_definitions'))
            rows = conn.execute('SELECT topic_id, timestamp, data FROM messages '
                                'ORDER BY timestamp, id').fetchall()
        finally:
            conn.close()
    except sqlite3.DatabaseError as exc:
        msg = f'{path}: not a readable rosbag2 sqlite3 file ({exc})'
        raise BagError(msg) from None
    for tid, stamp, raw in rows:
        if tid in topics:
            name, typ = topics[tid]
            yield BagMessage(name, typ, stamp, bytes(raw), defs.get(typ, ''))


# ---------------------------------------------------------------------------- entry points


def _compressed(path: Path) -> bool:
    """Return True if the bag directory's metadata.yaml names a compression mode."""
    meta = path / 'metadata.yaml'
    if not path.is_dir() or not meta.is_file():
        return False
    try:
        info = yaml.safe_load(meta.read_text(encoding='utf-8'))['rosbag2_bagfile_information']
        mode = str(info.get('compression_mode') or '').lower()
    except (OSError, yaml.YAMLError, KeyError, TypeError, AttributeError, UnicodeDecodeError):
        return False
    return mode not in ('', 'none')


def _read_with_rosbags(path: Path) -> list[BagMessage]:
    from rosbags.rosbag2 import Reader, ReaderError

    try:
        with Reader(path) as reader:
            return [BagMessage(c.topic, c.msgtype, stamp, bytes(raw), c.msgdef.data)
                    for c, stamp, raw in reader.messages()]
    except (ReaderError, OSError) as exc:
        msg = f'{path}: not a readable compressed bag ({exc})'
        raise BagError(msg) from None


def read_messages(path: Path | str) -> list[BagMessage]:
    """Return every readable message of the bag at ``path``, sorted by bag time.

    Reads each storage file directly (MCAP with the ``mcap`` library, tolerating a missing
    summary and a truncated end; sqlite3 from its tables), so a killed recorder's bag reads
    as far as it was written. Raises :class:`BagError` if nothing is a bag.
    """
    path = Path(path)
    if _compressed(path):
        return _read_with_rosbags(path)
    files = bag_files(path)
    out: list[BagMessage] = []
    for file in files:
        out.extend(scan_mcap(file) if file.suffix == '.mcap' else _read_db3(file))
    out.sort(key=lambda m: m.timestamp)
    return out


def decoder(messages: list[BagMessage]) -> Callable[[BagMessage], Any]:
    """Return ``decode(message)`` for these messages (rosbags typestore, ROS 2 Kilted types).

    Types the store does not know are registered from the bag's ``ros2msg`` definitions.
    """
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    typestore = get_typestore(Stores.ROS2_KILTED)
    seen: set[str] = set()
    for m in messages:
        if m.msgtype in seen:
            continue
        seen.add(m.msgtype)
        if m.msgtype not in typestore.fielddefs and m.msgdef and not m.msgdef.startswith('='):
            with suppress(Exception):  # an unparsable definition: decoding it fails later
                typestore.register(_msg_types(m.msgtype, m.msgdef, get_types_from_msg))

    def decode(message: BagMessage) -> Any:
        return typestore.deserialize_cdr(message.data, message.msgtype)

    return decode


def _msg_types(msgtype: str, msgdef: str, parse: Any) -> dict[str, Any]:
    """Parse a ``ros2msg`` definition with its ``MSG: pkg/Name`` dependencies."""
    types: dict[str, Any] = {}
    parts = re.split(r'^=+\n', msgdef, flags=re.MULTILINE)
    types.update(parse(parts[0], msgtype))
    for part in parts[1:]:
        header, _, body = part.partition('\n')
        name = header.removeprefix('MSG: ').strip()
        if '/msg/' not in name:
            name = name.replace('/', '/msg/')
        types.update(parse(body, name))
    return types
