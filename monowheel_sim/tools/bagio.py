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
  files ``_1``, ... or ``.db3``; and the ``record`` tool's ``<dir>.mcap`` / ``<dir>.db3``),
- a bag directory without ``metadata.yaml`` (a recorder that was killed, or one that never wrote
  it): every ``.mcap`` / ``.db3`` file in it, in split order,
- a single ``.mcap`` or ``.db3`` file.

An MCAP file without its summary section (the recorder died before closing it) is read by a
sequential scan that keeps every complete record and stops at the first incomplete or corrupt
one: everything up to the last complete chunk is recovered, a partly written chunk is lost. A
``.db3`` without the metadata row is read straight from its ``topics`` / ``messages`` tables
(every committed transaction is there).

Messages come back as raw CDR with the topic's type name and definition; :func:`decoder`
deserialises them with the rosbags typestore, registering types the store does not know from the
definitions stored in the bag.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import suppress
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
import re
import sqlite3
import struct
from typing import Any

__all__ = ['BagError', 'BagMessage', 'bag_files', 'decoder', 'read_messages', 'scan_mcap']

MCAP_MAGIC = b'\x89MCAP0\r\n'


class BagError(ValueError):
    """A path that is not a readable bag; the message names the path and the reason."""


@dataclass(frozen=True)
class BagMessage:
    """One message: topic, type (``pkg/msg/Name``), receive stamp [ns], CDR bytes, definition."""

    topic: str
    msgtype: str
    timestamp: int
    data: bytes
    msgdef: str = ''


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


# ---------------------------------------------------------------------------- MCAP recovery


def _string(rec: BytesIO) -> str:
    (n,) = struct.unpack('<I', rec.read(4))
    return rec.read(n).decode()


def scan_mcap(path: Path) -> Iterator[BagMessage]:
    """Yield the messages of an MCAP file by a sequential scan, tolerating a truncated end.

    Stops quietly at the first record that is incomplete (file cut short) or does not decode
    (a partly flushed chunk); every record before it is used.
    """
    from rosbags.rosbag2 import ReaderError
    from rosbags.rosbag2.storage_mcap import decompress  # zstd and lz4, with the CRC check

    data = path.read_bytes()
    if not data.startswith(MCAP_MAGIC):
        msg = f'{path}: not an MCAP file (bad magic)'
        raise BagError(msg)
    schemas: dict[int, tuple[str, str]] = {}
    channels: dict[int, tuple[str, int]] = {}

    def records(buf: bytes, pos: int, end: int) -> Iterator[tuple[int, bytes]]:
        while pos + 9 <= end:
            op = buf[pos]
            (size,) = struct.unpack_from('<Q', buf, pos + 1)
            if pos + 9 + size > end:
                return  # truncated record: the file ends inside it
            yield op, buf[pos + 9:pos + 9 + size]
            pos += 9 + size

    def handle(op: int, body: bytes) -> Iterator[BagMessage]:
        rec = BytesIO(body)
        if op == 0x03:  # schema
            (sid,) = struct.unpack('<H', rec.read(2))
            name, _encoding, text = _string(rec), _string(rec), _string(rec)
            schemas[sid] = (name, text)
        elif op == 0x04:  # channel
            cid, sid = struct.unpack('<HH', rec.read(4))
            channels[cid] = (_string(rec), sid)
        elif op == 0x05:  # message
            cid, _seq, log_time, _pub_time = struct.unpack('<HIQQ', rec.read(22))
            if cid in channels:
                topic, sid = channels[cid]
                name, text = schemas.get(sid, ('', ''))
                yield BagMessage(topic, name, log_time, body[22:], text)

    for op, body in records(data, 8, len(data)):
        if op == 0x02 or op == 0x0F:  # footer, data end: the summary follows
            return
        if op == 0x06:  # chunk
            try:
                _start, _end, usize, crc = struct.unpack_from('<QQQI', body, 0)
                rec = BytesIO(body[28:])
                compression = _string(rec)
                (csize,) = struct.unpack('<Q', rec.read(8))
                payload = rec.read(csize)
                if len(payload) != csize:
                    return
                inner = decompress(payload, compression, usize, crc)
            except (struct.error, UnicodeDecodeError, ReaderError, ValueError, RuntimeError,
                    OSError):
                return  # a corrupt chunk ends the readable part
            for iop, ibody in records(inner, 0, len(inner)):
                yield from handle(iop, ibody)
        else:
            yield from handle(op, body)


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


def _read_with_rosbags(path: Path) -> list[BagMessage]:
    from rosbags.rosbag2 import Reader
    with Reader(path) as reader:
        return [BagMessage(c.topic, c.msgtype, stamp, bytes(raw), c.msgdef.data)
                for c, stamp, raw in reader.messages()]


def read_messages(path: Path | str) -> list[BagMessage]:
    """Return every readable message of the bag at ``path``, sorted by timestamp.

    Tries the rosbags reader first (a complete bag); if that fails (no ``metadata.yaml``, an
    MCAP without summary, a database without metadata row) reads each storage file directly,
    recovering what a killed recorder left. Raises :class:`BagError` if nothing is a bag.
    """
    path = Path(path)
    files = bag_files(path)
    try:
        return _read_with_rosbags(path)
    except Exception:  # any failure: fall back to reading the files ourselves
        pass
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
