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
"""rosbag2 bags in MCAP, with the ``mcap`` library: a crash-tolerant writer, a scan, recovery.

The layout is what ``ros2 bag record -s mcap`` (``rosbag2_storage_mcap``) writes and reads:

- a bag directory ``<dir>/`` with ``<dir>_0.mcap`` (the name ``ros2 bag reindex`` looks for)
  and, once the bag is closed, ``metadata.yaml`` (rosbag2 format version 9);
- the MCAP file has the ``ros2`` profile; one schema per message type (encoding ``ros2msg``,
  the ``.msg`` text with its dependencies); one channel per topic (message encoding ``cdr``)
  with the metadata ``offered_qos_profiles`` (a YAML list, version-9 spelling) and
  ``topic_type_hash`` (RIHS01); message log time = the bag time, publish time = the
  publisher's send time; on close a metadata record ``rosbag2`` whose ``serialized_metadata``
  is the bag's metadata, then the summary and footer.

**Crash tolerance.** Messages collect in an open chunk in memory; :meth:`BagWriter.flush`
closes the chunk, writes it (with its message indexes) and hands it to the operating system. A
process that dies therefore leaves a file of complete chunks, possibly followed by part of
one, and no summary. :class:`McapScan` reads such a file record by record with the ``mcap``
library's stream reader and stops at the first incomplete or corrupt record;
:func:`recover` rewrites the complete records into a complete MCAP file (summary, indexes,
``rosbag2`` metadata) and writes ``metadata.yaml``, like ``ros2 bag reindex`` plus ``mcap
recover``, so that every standard reader opens the bag.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import suppress
from dataclasses import dataclass, field
import os
from pathlib import Path
import re
from typing import Any, BinaryIO

from mcap.reader import make_reader
from mcap.records import Attachment, Channel, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, IndexType, Writer
import yaml

__all__ = [
    'FORMAT_VERSION', 'BagIOError', 'BagWriter', 'McapScan', 'RecoveryReport', 'TopicSpec',
    'bag_metadata', 'qos_profiles_text', 'recover', 'storage_file', 'write_metadata_yaml',
]

FORMAT_VERSION = 9
PROFILE = 'ros2'
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
METADATA_RECORD = 'rosbag2'
#: A metadata record written when recording starts: the ROS distribution, for recovery.
RECORDING_RECORD = 'monowheel_sim'
#: Uncompressed bytes after which the open chunk is written even before the next flush.
CHUNK_SIZE = 4 * 1024 * 1024



class BagIOError(Exception):
    """Writing or reading a bag failed; the message is one line naming the path and reason."""


def storage_file(bag: Path) -> Path:
    """Return the MCAP file of the bag directory ``bag``: ``<bag>/<name>_0.mcap``."""
    return bag / f'{bag.name}_0.mcap'


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


@dataclass(frozen=True)
class TopicSpec:
    """A topic of the bag: its name, type (``pkg/msg/Name``), definition and offered QoS.

    ``msgdef`` is the ``ros2msg`` text (with ``MSG:`` sections for dependencies),
    ``type_hash`` the RIHS01 hash, ``offered_qos`` the publishers' profiles as version-9
    metadata dictionaries (history, depth, reliability, ... as rosbag2 spells them).
    """

    name: str
    msgtype: str
    msgdef: str
    type_hash: str
    offered_qos: tuple[Mapping[str, Any], ...] = ()


def qos_profiles_text(profiles: Sequence[Mapping[str, Any]]) -> str:
    """Return the ``offered_qos_profiles`` channel metadata: a YAML list as rosbag2 writes it."""
    return str(yaml.safe_dump([dict(p) for p in profiles], sort_keys=False,
                              default_flow_style=False)).strip()


# ---------------------------------------------------------------------------- writing


class BagWriter:
    """Writes a new bag directory: ``<bag>/<name>_0.mcap``, and ``metadata.yaml`` on close.

    Every method that writes raises :class:`BagIOError` on a failing write (disk full, a
    file system gone read-only, ...); after that the writer accepts nothing more, and what
    earlier flushes wrote stays recoverable with :func:`recover`.
    """

    def __init__(self, bag: Path, *, ros_distro: str = '', library: str = 'monowheel_sim'
                 ) -> None:
        """Create ``bag`` (it must not exist; missing parents are created) and the MCAP file."""
        self.bag = Path(bag)
        self.file = storage_file(self.bag)
        self.ros_distro = ros_distro
        if self.bag.exists():
            msg = f'{self.bag} exists already; give a new bag directory'
            raise BagIOError(msg)
        try:
            self.bag.mkdir(parents=True)
        except OSError as exc:
            msg = f'cannot create {self.bag}: {_reason(exc)}'
            raise BagIOError(msg) from None
        try:
            self._stream: BinaryIO = self.file.open('xb')
        except OSError as exc:
            msg = f'cannot create {self.file}: {_reason(exc)}'
            raise BagIOError(msg) from None
        self._mcap = Writer(self._stream, chunk_size=CHUNK_SIZE,
                            compression=CompressionType.NONE, index_types=IndexType.ALL,
                            use_chunking=True, use_statistics=True, use_summary_offsets=True,
                            enable_crcs=True)
        self.topics: dict[str, TopicSpec] = {}
        self.counts: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.failed: BagIOError | None = None
        self.closed = False

        def start() -> None:
            self._mcap.start(profile=PROFILE, library=library)
            self._mcap.add_metadata(RECORDING_RECORD, {'ros_distro': ros_distro})
            self._stream.flush()

        self._guard(start)

    def _guard(self, action: Any) -> Any:
        if self.failed is not None:
            raise self.failed
        if self.closed:
            msg = f'{self.file}: the bag is closed'
            raise BagIOError(msg)
        try:
            return action()
        except OSError as exc:
            self.failed = BagIOError(f'cannot write {self.file}: {_reason(exc)}')
            raise self.failed from None

    def add_topic(self, spec: TopicSpec) -> None:
        """Register a topic (its schema once per type); ``write`` takes its name afterwards."""
        if spec.name in self._channels:
            msg = f'topic {spec.name} is in the bag already'
            raise ValueError(msg)

        def register() -> None:
            schema = self._schemas.get(spec.msgtype)
            if schema is None:
                schema = self._mcap.register_schema(spec.msgtype, SCHEMA_ENCODING,
                                                    spec.msgdef.encode())
                self._schemas[spec.msgtype] = schema
            self._channels[spec.name] = self._mcap.register_channel(
                spec.name, MESSAGE_ENCODING, schema,
                {'offered_qos_profiles': qos_profiles_text(spec.offered_qos),
                 'topic_type_hash': spec.type_hash})

        self._guard(register)
        self.topics[spec.name] = spec
        self.counts[spec.name] = 0

    def write(self, topic: str, log_time: int, data: bytes, publish_time: int | None = None
              ) -> None:
        """Add one message (CDR ``data``) at bag time ``log_time`` [ns].

        ``publish_time`` [ns]: when the publisher sent it (default: ``log_time``).
        """
        channel = self._channels[topic]
        publish = log_time if publish_time is None else publish_time
        self._guard(lambda: self._mcap.add_message(channel, log_time, data, publish))
        self.counts[topic] += 1
        self.start_ns = log_time if self.start_ns is None else min(self.start_ns, log_time)
        self.end_ns = log_time if self.end_ns is None else max(self.end_ns, log_time)

    def flush(self) -> None:
        """Write the open chunk through to the operating system (a complete chunk record)."""
        self._guard(self._mcap.flush)

    def metadata(self) -> dict[str, Any]:
        """Return the rosbag2 metadata so far (the content of ``rosbag2_bagfile_information``)."""
        stats = FileStats(self.file.name, dict(self.counts), self.start_ns, self.end_ns)
        return bag_metadata([stats], list(self.topics.values()), self.ros_distro)

    def close(self) -> None:
        """Finish the MCAP file (rosbag2 metadata record, summary, footer), write metadata.yaml."""
        info = self.metadata()

        def finish() -> None:
            self._mcap.add_metadata(METADATA_RECORD, {'serialized_metadata': _yaml(info)})
            self._mcap.finish()
            self._stream.flush()
            os.fsync(self._stream.fileno())
            self._stream.close()

        self._guard(finish)
        self.closed = True
        try:
            write_metadata_yaml(self.bag, info)
        except OSError as exc:
            msg = f'cannot write {self.bag / "metadata.yaml"}: {_reason(exc)}'
            raise BagIOError(msg) from None

    def abort(self) -> None:
        """Close the file without a summary (after a failure): it stays recoverable."""
        if self.closed:
            return
        self.closed = True
        with suppress(OSError):  # the buffered tail cannot be written either: recovery drops it
            self._stream.close()


@dataclass
class FileStats:
    """Per-file facts for metadata.yaml: name, message counts per topic, first/last time [ns]."""

    path: str
    counts: dict[str, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None


def _yaml(data: Any) -> str:
    return str(yaml.safe_dump(data, sort_keys=False, default_flow_style=False))


def bag_metadata(files: Sequence[FileStats], topics: Sequence[TopicSpec], ros_distro: str
                 ) -> dict[str, Any]:
    """rosbag2 format-9 metadata for MCAP ``files`` holding ``topics`` (the inner mapping)."""

    def span(start: int | None, end: int | None) -> tuple[int, int]:
        return (0, 0) if start is None or end is None else (start, end - start)

    starts = [f.start_ns for f in files if f.start_ns is not None]
    ends = [f.end_ns for f in files if f.end_ns is not None]
    start, duration = span(min(starts) if starts else None, max(ends) if ends else None)
    total: dict[str, int] = {}
    for f in files:
        for name, n in f.counts.items():
            total[name] = total.get(name, 0) + n
    entries = []
    for f in files:
        f_start, f_duration = span(f.start_ns, f.end_ns)
        entries.append({'path': f.path,
                        'starting_time': {'nanoseconds_since_epoch': f_start},
                        'duration': {'nanoseconds': f_duration},
                        'message_count': sum(f.counts.values())})
    return {
        'version': FORMAT_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(total.values()),
        'topics_with_message_count': [
            {'topic_metadata': {'name': t.name, 'type': t.msgtype,
                                'serialization_format': MESSAGE_ENCODING,
                                'offered_qos_profiles': [dict(p) for p in t.offered_qos],
                                'type_description_hash': t.type_hash},
             'message_count': total.get(t.name, 0)}
            for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [f.path for f in files],
        'files': entries,
        'custom_data': {},
        'ros_distro': ros_distro,
    }


def write_metadata_yaml(bag: Path, info: Mapping[str, Any]) -> None:
    """Write ``<bag>/metadata.yaml`` atomically (a temporary file renamed over it)."""
    path = bag / 'metadata.yaml'
    tmp = bag / '.metadata.yaml.tmp'
    try:
        with tmp.open('w', encoding='utf-8') as f:
            f.write(_yaml({'rosbag2_bagfile_information': dict(info)}))
            f.flush()
            os.fsync(f.fileno())
        tmp.replace(path)
    except OSError:
        tmp.unlink(missing_ok=True)
        raise


# ---------------------------------------------------------------------------- reading


class _TruncatedError(Exception):
    """The file ends inside a record."""


class _ExactReader:
    """A binary stream whose ``read(n)`` returns exactly n bytes or raises ``_TruncatedError``.

    The ``mcap`` stream reader accepts a short read at the end of a file; this makes the
    first incomplete record an error, so that a scan keeps only complete records.
    """

    def __init__(self, raw: BinaryIO) -> None:
        self._raw = raw
        self.position = 0

    def read(self, n: int = -1) -> bytes:
        data = self._raw.read(n)
        if n >= 0 and len(data) < n:
            raise _TruncatedError
        self.position += len(data)
        return data


class McapScan:
    """The records of one MCAP file in file order, tolerating a truncated or damaged end.

    Iterate :meth:`records` (data-section records: Header, Schema, Channel, Message,
    Metadata, Attachment, ...). Afterwards ``complete`` says whether the footer was reached,
    ``valid_bytes`` how many bytes from the start held complete records, ``size`` the file
    size and ``problem`` why the scan stopped early (``''`` if it did not).
    """

    def __init__(self, path: Path) -> None:
        """Check the magic; raises :class:`BagIOError` if ``path`` is not an MCAP file."""
        self.path = Path(path)
        try:
            self.size = self.path.stat().st_size
            with self.path.open('rb') as f:
                magic = f.read(8)
        except OSError as exc:
            msg = f'{self.path}: cannot read ({_reason(exc)})'
            raise BagIOError(msg) from None
        if magic != b'\x89MCAP0\r\n':
            msg = f'{self.path}: not an MCAP file (bad magic)'
            raise BagIOError(msg)
        self.complete = False
        self.valid_bytes = 0
        self.problem = ''
        self.header: Header | None = None

    def records(self) -> Iterator[Any]:
        """Yield every complete record up to the footer or the first bad record."""
        try:
            raw = self.path.open('rb')
        except OSError as exc:
            msg = f'{self.path}: cannot read ({_reason(exc)})'
            raise BagIOError(msg) from None
        with raw:
            stream = _ExactReader(raw)
            reader = StreamReader(stream,  # type: ignore[arg-type]  # only read() is used
                                  validate_crcs=True, record_size_limit=self.size)
            it = iter(reader.records)
            while True:
                try:
                    record = next(it)
                except StopIteration:
                    self.complete = True
                    self.valid_bytes = self.size
                    return
                except _TruncatedError:
                    self.problem = ('the file ends after its last complete record, without a '
                                    'summary' if stream.position == self.valid_bytes
                                    else 'the file ends inside a record')
                    return
                except Exception as exc:  # a damaged record: the readable part ends here
                    # (mcap's errors, struct and CRC errors, lz4's RuntimeError, zstandard's
                    # ZstdError: whatever decoding a damaged record raises)
                    self.problem = f'a record does not decode ({exc.__class__.__name__}: {exc})'
                    return
                self.valid_bytes = stream.position
                if isinstance(record, Header):
                    self.header = record
                if isinstance(record, Footer):
                    self.complete = True
                    self.valid_bytes = self.size
                yield record

    def messages(self) -> Iterator[tuple[Channel, Schema | None, Message]]:
        """Yield (channel, schema, message) for every complete message, in file order."""
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        for record in self.records():
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is not None:
                    yield channel, schemas.get(channel.schema_id), record


def _has_summary(path: Path) -> bool:
    """Return True if ``path`` is a complete MCAP file whose summary ``mcap`` reads."""
    try:
        with path.open('rb') as f:
            return make_reader(f).get_summary() is not None
    except Exception:  # unreadable, no summary, a damaged footer or summary
        return False


# ---------------------------------------------------------------------------- recovery


@dataclass
class FileRecovery:
    """What recovery did with one MCAP file.

    ``rewritten``: the file had no summary and was rewritten from its complete records;
    ``kept_bytes`` of the ``size`` bytes held them; ``problem`` says where the scan stopped.
    """

    path: Path
    rewritten: bool
    messages: int
    kept_bytes: int
    size: int
    problem: str


@dataclass
class RecoveryReport:
    """What :func:`recover` did: per file, and the message count of each topic."""

    bag: Path
    files: list[FileRecovery]
    counts: dict[str, int]


def _split_index(path: Path) -> tuple[int, str]:
    match = re.search(r'_(\d+)$', path.stem)
    return (int(match.group(1)) if match else -1, path.name)


def topic_spec(channel: Channel, schema: Schema | None) -> TopicSpec:
    qos: list[Mapping[str, Any]] = []
    text = channel.metadata.get('offered_qos_profiles', '')
    if text:
        try:
            loaded = yaml.safe_load(text)
        except yaml.YAMLError:
            loaded = None
        if isinstance(loaded, list):
            qos = [p for p in loaded if isinstance(p, dict)]
    name = schema.name if schema is not None else ''
    msgdef = schema.data.decode(errors='replace') if schema is not None else ''
    return TopicSpec(channel.topic, name, msgdef, channel.metadata.get('topic_type_hash', ''),
                     tuple(qos))


def _add_time(stats: FileStats, t: int) -> None:
    stats.start_ns = t if stats.start_ns is None else min(stats.start_ns, t)
    stats.end_ns = t if stats.end_ns is None else max(stats.end_ns, t)


def _distro(record: Metadata) -> str:
    if record.name == RECORDING_RECORD:
        return record.metadata.get('ros_distro', '')
    if record.name == METADATA_RECORD:
        with_info = _safe_yaml(record.metadata.get('serialized_metadata', ''))
        if isinstance(with_info, dict):
            return str(with_info.get('ros_distro', '') or '')
    return ''


def _safe_yaml(text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return None


def _stats_of_complete(path: Path, topics: dict[str, TopicSpec]) -> tuple[FileStats, str]:
    """Return counts, times, distribution of a complete MCAP file (its summary or a scan)."""
    stats = FileStats(path.name)
    distro = ''
    with path.open('rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        for channel in summary.channels.values():
            topics.setdefault(channel.topic,
                              topic_spec(channel, summary.schemas.get(channel.schema_id)))
            stats.counts.setdefault(channel.topic, 0)
        for record in reader.iter_metadata():
            distro = distro or _distro(record)
        if summary.statistics is not None:
            st = summary.statistics
            for cid, n in st.channel_message_counts.items():
                if cid in summary.channels:
                    topic = summary.channels[cid].topic
                    stats.counts[topic] = stats.counts.get(topic, 0) + n
            if st.message_count:
                stats.start_ns, stats.end_ns = st.message_start_time, st.message_end_time
            return stats, distro
    for channel, _schema, message in McapScan(path).messages():
        stats.counts[channel.topic] = stats.counts.get(channel.topic, 0) + 1
        _add_time(stats, message.log_time)
    return stats, distro


def _rewrite(scan: McapScan, topics: dict[str, TopicSpec]) -> tuple[FileStats, str, int]:
    """Copy the complete records of ``scan`` into a new, complete MCAP file that replaces it.

    Returns the file's statistics, the ROS distribution it names and its message count. The
    new file is written next to the old one and renamed over it only once it is complete.
    """
    stats = FileStats(scan.path.name)
    tmp = scan.path.with_name(f'.{scan.path.name}.recovering')
    try:
        tmp.unlink(missing_ok=True)
        out = tmp.open('xb')
    except OSError as exc:
        msg = f'cannot create {tmp}: {_reason(exc)} ({scan.path} is unchanged)'
        raise BagIOError(msg) from None
    writer = Writer(out, chunk_size=CHUNK_SIZE, compression=CompressionType.NONE,
                    index_types=IndexType.ALL)
    schema_ids: dict[int, int] = {}
    schemas: dict[int, Schema] = {}
    channel_ids: dict[int, tuple[int, str]] = {}
    distro = ''
    n = 0
    started = False
    try:
        for record in scan.records():
            if not started:
                library = record.library if isinstance(record, Header) else ''
                profile = record.profile if isinstance(record, Header) else PROFILE
                writer.start(profile=profile, library=f'{library or "unknown"}; recovered')
                started = True
            if isinstance(record, Schema) and record.id not in schema_ids:
                schemas[record.id] = record
                schema_ids[record.id] = writer.register_schema(record.name, record.encoding,
                                                               record.data)
            elif isinstance(record, Channel) and record.id not in channel_ids:
                new = writer.register_channel(record.topic, record.message_encoding,
                                              schema_ids.get(record.schema_id, 0),
                                              dict(record.metadata))
                channel_ids[record.id] = (new, record.topic)
                topics.setdefault(record.topic,
                                  topic_spec(record, schemas.get(record.schema_id)))
                stats.counts.setdefault(record.topic, 0)
            elif isinstance(record, Message) and record.channel_id in channel_ids:
                new, topic = channel_ids[record.channel_id]
                writer.add_message(new, record.log_time, record.data, record.publish_time,
                                   record.sequence)
                stats.counts[topic] += 1
                _add_time(stats, record.log_time)
                n += 1
            elif isinstance(record, Metadata):
                distro = distro or _distro(record)
                if record.name != METADATA_RECORD:
                    writer.add_metadata(record.name, dict(record.metadata))
            elif isinstance(record, Attachment):
                writer.add_attachment(record.create_time, record.log_time, record.name,
                                      record.media_type, record.data)
        if not started:
            writer.start(profile=PROFILE, library='recovered')
        info = bag_metadata([stats], [topics[t] for t in stats.counts], distro)
        writer.add_metadata(METADATA_RECORD, {'serialized_metadata': _yaml(info)})
        writer.finish()
        out.flush()
        os.fsync(out.fileno())
        out.close()
        tmp.replace(scan.path)
    except OSError as exc:
        with suppress(OSError):
            out.close()
        tmp.unlink(missing_ok=True)
        msg = f'cannot write {tmp}: {_reason(exc)} ({scan.path} is unchanged)'
        raise BagIOError(msg) from None
    return stats, distro, n


def recover(bag: Path) -> RecoveryReport:
    """Make the bag directory ``bag`` complete, as a recorder that closed cleanly leaves it.

    Every MCAP file without a readable summary (a killed recorder's, or one cut short by a
    full disk) is rewritten from its complete records: a partly written chunk at its end is
    dropped, everything before it is kept. Then ``metadata.yaml`` is written from the files'
    contents (topics, QoS, type hashes, counts, times), as ``ros2 bag reindex`` does.
    Raises :class:`BagIOError` if ``bag`` is not a bag directory with MCAP files or a file
    cannot be written (a file is replaced only by its complete rewrite).
    """
    bag = Path(bag)
    if not bag.is_dir():
        msg = f'{bag}: not a bag directory'
        raise BagIOError(msg)
    files = sorted((p for p in bag.iterdir() if p.suffix == '.mcap' and p.is_file()),
                   key=_split_index)
    if not files:
        msg = f'{bag}: no .mcap file in the bag directory'
        raise BagIOError(msg)
    topics: dict[str, TopicSpec] = {}
    all_stats: list[FileStats] = []
    done: list[FileRecovery] = []
    distro = ''
    for file in files:
        scan = McapScan(file)
        if _has_summary(file):
            stats, file_distro = _stats_of_complete(file, topics)
            n = sum(stats.counts.values())
            done.append(FileRecovery(file, False, n, scan.size, scan.size, ''))
        else:
            stats, file_distro, n = _rewrite(scan, topics)
            done.append(FileRecovery(file, True, n, scan.valid_bytes, scan.size,
                                     scan.problem or 'no summary'))
        distro = distro or file_distro
        all_stats.append(stats)
    counts: dict[str, int] = {}
    for stats in all_stats:
        for name, k in stats.counts.items():
            counts[name] = counts.get(name, 0) + k
    try:
        write_metadata_yaml(bag, bag_metadata(all_stats, list(topics.values()), distro))
    except OSError as exc:
        msg = f'cannot write {bag / "metadata.yaml"}: {_reason(exc)}'
        raise BagIOError(msg) from None
    return RecoveryReport(bag, done, counts)
