"""rosbag2-compatible MCAP files without ROS: the writer the recorder uses, QoS YAML, crash recovery.

Layout written by :class:`BagWriter` (what rosbag2's MCAP storage plugin writes, docs/recording.md):

- header profile ``ros2``; one schema per type, encoding ``ros2msg``, data = the full dependency text
  (:func:`dual_grasp.recording.schemas.message_definition`), name ``pkg/msg/Type``;
- one channel per topic, message encoding ``cdr``, metadata ``offered_qos_profiles`` (YAML list of the
  publishers' QoS, rosbag2 metadata version 9 spelling) and ``topic_type_hash`` (RIHS01, when known);
- messages in zstd (or lz4) chunks with message indexes; a chunk is also closed every ``flush_period``
  seconds of wall time so that a killed recorder loses at most that much;
- on :meth:`BagWriter.close`, a metadata record ``rosbag2`` with key ``serialized_metadata`` (the
  ``BagMetadata`` YAML ``ros2 bag info`` shows), then the summary (schemas, channels, chunk indexes,
  statistics with per-channel counts) and the footer.

A file whose writer was killed has no summary and no footer; :func:`recover` copies its complete
records into a new, finalised file.
"""

from __future__ import annotations

import os
import struct
import threading
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any, BinaryIO

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from dual_grasp.errors import ConfigError
from dual_grasp.recording.schemas import message_definition

ROS_DISTRO = "jazzy"
METADATA_VERSION = 9  # rosbag2 BagMetadata version of Jazzy
INFINITE = (9223372036, 854775807)  # RMW_DURATION_INFINITE as (sec, nsec)
_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}


@dataclass(frozen=True)
class QosProfile:
    """One endpoint's QoS as rosbag2 stores it (durations in ns; None = infinite).

    history: "keep_last" | "keep_all" | "system_default" | "unknown"; reliability: "reliable" |
    "best_effort" | ...; durability: "volatile" | "transient_local" | ...; liveliness: "automatic" |
    "manual_by_topic" | ...
    """

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline_ns: int | None = None
    lifespan_ns: int | None = None
    liveliness: str = "automatic"
    liveliness_lease_ns: int | None = None
    avoid_ros_namespace_conventions: bool = False

    def to_dict(self) -> dict[str, Any]:
        """The YAML mapping of rosbag2's ``Rosbag2QoS`` encoder (metadata version 9)."""
        return {
            "history": self.history,
            "depth": self.depth,
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": _duration(self.deadline_ns),
            "lifespan": _duration(self.lifespan_ns),
            "liveliness": self.liveliness,
            "liveliness_lease_duration": _duration(self.liveliness_lease_ns),
            "avoid_ros_namespace_conventions": self.avoid_ros_namespace_conventions,
        }

    @classmethod
    def from_dict(cls, d: Any, key: str = "offered_qos_profiles") -> QosProfile:
        """Parse one entry of ``offered_qos_profiles`` (also the integer enums of version ≤ 8)."""
        if not isinstance(d, dict):
            raise ConfigError(key, "each QoS profile must be a mapping")
        enums = {
            "history": ("system_default", "keep_last", "keep_all", "unknown"),
            "reliability": ("system_default", "reliable", "best_effort", "unknown", "best_available"),
            "durability": ("system_default", "transient_local", "volatile", "unknown", "best_available"),
            "liveliness": ("system_default", "automatic", "", "manual_by_topic", "unknown", "best_available"),
        }
        vals: dict[str, Any] = {}
        for name, names in enums.items():
            v = d.get(name, cls.__dataclass_fields__[name].default)
            if isinstance(v, int) and 0 <= v < len(names):
                v = names[v]
            if v not in names:
                raise ConfigError(f"{key}.{name}", f"unknown value {v!r}")
            vals[name] = v
        try:
            depth = int(d.get("depth", 10))
        except (TypeError, ValueError):
            raise ConfigError(f"{key}.depth", f"must be an integer, got {d.get('depth')!r}") from None
        return cls(depth=depth, deadline_ns=_parse_duration(d.get("deadline"), f"{key}.deadline"),
                   lifespan_ns=_parse_duration(d.get("lifespan"), f"{key}.lifespan"),
                   liveliness_lease_ns=_parse_duration(d.get("liveliness_lease_duration"),
                                                       f"{key}.liveliness_lease_duration"),
                   avoid_ros_namespace_conventions=bool(d.get("avoid_ros_namespace_conventions", False)), **vals)


def _duration(ns: int | None) -> dict[str, int]:
    if ns is None:
        return {"sec": INFINITE[0], "nsec": INFINITE[1]}
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _parse_duration(d: Any, key: str) -> int | None:
    if d is None:
        return None
    if not isinstance(d, dict) or not all(isinstance(d.get(k), int) for k in ("sec", "nsec")):
        raise ConfigError(key, "must be a mapping {sec: int, nsec: int}")
    sec, nsec = d["sec"], d["nsec"]
    # RMW_DURATION_INFINITE and the "infinite" values older RMWs reported (rosbag2 qos.cpp)
    if (sec, nsec) in (INFINITE, (0x7FFFFFFF, 0xFFFFFFFF), (0x7FFFFFFF, 0x7FFFFFFF)) or sec * 10**9 + nsec >= 2**63 - 1:
        return None
    return sec * 1_000_000_000 + nsec


def qos_yaml(profiles: Iterable[QosProfile]) -> str:
    """``offered_qos_profiles`` channel metadata: a YAML list of QoS mappings."""
    return yaml.safe_dump([p.to_dict() for p in profiles], sort_keys=False, default_flow_style=False)


def parse_qos_yaml(text: str) -> list[QosProfile]:
    """Inverse of :func:`qos_yaml`; ``""`` gives ``[]``; raises ConfigError on malformed text."""
    if not text.strip():
        return []
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError("offered_qos_profiles", f"not YAML ({exc})") from None
    if not isinstance(data, list):
        raise ConfigError("offered_qos_profiles", "must be a YAML list of QoS profiles")
    return [QosProfile.from_dict(d) for d in data]


@dataclass
class TopicInfo:
    """A recorded topic: its channel, type, QoS and message count."""

    name: str
    type: str
    qos_yaml: str
    type_hash: str
    channel_id: int
    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None


@dataclass
class _Stats:
    start_ns: int | None = None
    end_ns: int = 0
    count: int = 0
    topics: dict[str, TopicInfo] = field(default_factory=dict)


class BagWriter:
    """Write a rosbag2-compatible MCAP file from serialized (CDR) messages; thread-safe.

    Parameters
    ----------
    file : output path (parent directories are created) or a binary stream.
    compression : "zstd" | "lz4" | "none", per chunk.
    chunk_size : bytes of uncompressed messages per chunk.
    flush_period : s of wall time after which an open chunk is closed (bounds the loss on SIGKILL).
    """

    def __init__(self, file: str | os.PathLike[str] | BinaryIO, *, compression: str = "zstd",
                 chunk_size: int = 256 * 1024, flush_period: float = 0.5) -> None:
        if compression not in _COMPRESSION:
            raise ConfigError("compression", f"must be one of {', '.join(_COMPRESSION)}, got {compression!r}")
        if isinstance(file, str | os.PathLike):
            self.path: str | None = os.fspath(file)
            os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
            self._stream: BinaryIO = _Sink(self.path)  # type: ignore[assignment]
            self._owns_stream = True
        else:
            self.path, self._stream, self._owns_stream = None, file, False
        self._writer = Writer(self._stream, chunk_size=chunk_size, compression=_COMPRESSION[compression])
        self._writer.start(profile="ros2", library="dual_grasp recorder (mcap python)")
        self._compression = "" if compression == "none" else compression
        self._schemas: dict[str, int] = {}
        self._stats = _Stats()
        self._lock = threading.Lock()
        self._flush_period = flush_period
        self._last_flush = time.monotonic()
        self._closed = False

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Recorded topics by name (counts are live)."""
        return self._stats.topics

    def counts(self) -> dict[str, int]:
        """Messages written per topic."""
        with self._lock:
            return {k: v.count for k, v in self._stats.topics.items()}

    def add_topic(self, name: str, type_name: str, qos_yaml: str = "", schema_text: str | None = None,
                  type_hash: str = "") -> None:
        """Register a topic (once); ``schema_text`` defaults to the installed definition of the type."""
        with self._lock:
            if name in self._stats.topics:
                return
            if type_name not in self._schemas:
                text = message_definition(type_name) if schema_text is None else schema_text
                self._schemas[type_name] = self._writer.register_schema(type_name, "ros2msg", text.encode())
            meta = {"offered_qos_profiles": qos_yaml, "topic_type_hash": type_hash}
            cid = self._writer.register_channel(name, "cdr", self._schemas[type_name], meta)
            self._stats.topics[name] = TopicInfo(name, type_name, qos_yaml, type_hash, cid)

    def write(self, topic: str, data: bytes, log_time_ns: int, pub_time_ns: int | None = None) -> None:
        """Append one CDR message; ``pub_time_ns`` defaults to ``log_time_ns``."""
        with self._lock:
            if self._closed:
                return
            info = self._stats.topics.get(topic)
            if info is None:
                raise ConfigError("topic", f"{topic!r} was not added with add_topic")
            self._writer.add_message(info.channel_id, log_time_ns, data,
                                     log_time_ns if pub_time_ns is None else pub_time_ns, sequence=info.count)
            info.count += 1
            info.first_ns = log_time_ns if info.first_ns is None else info.first_ns
            info.last_ns = log_time_ns
            st = self._stats
            st.count += 1
            st.start_ns = log_time_ns if st.start_ns is None else min(st.start_ns, log_time_ns)
            st.end_ns = max(st.end_ns, log_time_ns)
            self._maybe_flush_locked()

    def maybe_flush(self) -> None:
        """Close the open chunk if it is older than ``flush_period`` (call from a timer when idle)."""
        with self._lock:
            if not self._closed:
                self._maybe_flush_locked()

    def _maybe_flush_locked(self) -> None:
        now = time.monotonic()
        if now - self._last_flush >= self._flush_period:
            self._writer.flush()
            self._last_flush = now

    def bag_metadata(self) -> dict[str, Any]:
        """rosbag2 ``BagMetadata`` (version 9) of what was written so far."""
        st = self._stats
        start = st.start_ns or 0
        duration = st.end_ns - start if st.count else 0
        rel = os.path.basename(self.path) if self.path else "run.mcap"
        return {
            "version": METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": st.count,
            "topics_with_message_count": [
                {"topic_metadata": {"name": t.name, "type": t.type, "serialization_format": "cdr",
                                    "offered_qos_profiles": yaml.safe_load(t.qos_yaml) if t.qos_yaml else [],
                                    "type_description_hash": t.type_hash},
                 "message_count": t.count}
                for t in st.topics.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [rel],
            "files": [{"path": rel, "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": st.count}],
            "custom_data": {},
            "ros_distro": ROS_DISTRO,
        }

    def close(self) -> dict[str, int]:
        """Write the ``rosbag2`` metadata record, the summary and the footer; idempotent. Returns counts."""
        with self._lock:
            if not self._closed:
                self._closed = True
                meta = yaml.safe_dump(self.bag_metadata(), sort_keys=False, default_flow_style=False)
                self._writer.add_metadata("rosbag2", {"serialized_metadata": meta, "ROS_DISTRO": ROS_DISTRO})
                self._writer.finish()
                self._stream.flush()
                if self._owns_stream:
                    self._stream.close()
            return {k: v.count for k, v in self._stats.topics.items()}

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _Sink:
    """Write-through file: each record the mcap writer emits (a whole chunk) reaches the OS at once,
    so a killed process leaves every finished chunk on disk (a buffered file would hold its tail)."""

    def __init__(self, path: str) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self._pos = 0

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
        self._pos += len(data)
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        """Nothing is buffered here."""

    def close(self) -> None:
        os.fsync(self._fd)
        os.close(self._fd)


MCAP_MAGIC = b"\x89MCAP0\r\n"  # first and last 8 bytes of every MCAP file


def iter_complete_records(file: str | os.PathLike[str]) -> Iterator[Schema | Channel | Message | Metadata]:
    """Schemas, channels, messages and metadata of a possibly truncated MCAP file, in file order.

    Reads with the mcap stream reader (no summary needed) and stops silently at the first
    incomplete record: after a SIGKILL this yields everything up to the last complete chunk.
    """
    with open(file, "rb") as fh:
        reader = StreamReader(fh, skip_magic=False, emit_chunks=False)
        it = reader.records
        while True:
            try:
                rec = next(it)
            except StopIteration:
                return
            except (McapError, EOFError, ValueError, KeyError, OSError, struct.error):
                return  # truncated tail (partial chunk or record)
            if isinstance(rec, Schema | Channel | Message | Metadata):
                yield rec


def is_finalised(file: str | os.PathLike[str]) -> bool:
    """True when the file ends with an MCAP footer and magic (the writer closed it)."""
    try:
        with open(file, "rb") as fh:
            fh.seek(-37, os.SEEK_END)
            tail = fh.read()
    except OSError:
        return False
    return tail[-8:] == MCAP_MAGIC and tail[0] == 0x02


def recover(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> dict[str, int]:
    """Copy the complete records of a truncated bag into a finalised one; returns counts per topic.

    The QoS metadata, schemas and timestamps are kept; the ``rosbag2`` record is rebuilt from what
    was recovered.
    """
    if not os.path.isfile(src):
        raise ConfigError("bag", f"{os.fspath(src)!r} does not exist")
    with open(src, "rb") as fh:
        if fh.read(len(MCAP_MAGIC)) != MCAP_MAGIC:  # before the output is created: nothing is written
            raise ConfigError("bag", f"{os.fspath(src)} is not an MCAP file (no MCAP magic at its start); give the "
                                     "run.mcap a recorder wrote")
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    with BagWriter(dst) as out:
        for rec in iter_complete_records(src):
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
                s = schemas.get(rec.schema_id)
                if s is not None:
                    out.add_topic(rec.topic, s.name, rec.metadata.get("offered_qos_profiles", ""),
                                  s.data.decode(), rec.metadata.get("topic_type_hash", ""))
            elif isinstance(rec, Message):
                ch = channels.get(rec.channel_id)
                if ch is not None and ch.topic in out.topics:
                    out.write(ch.topic, rec.data, rec.log_time, rec.publish_time)
        return out.counts()


@dataclass(frozen=True)
class BagMessages:
    """Deserialized messages of the topics asked for (rosbags objects), in log-time order per topic.

    ``messages[topic]`` is a list of ``(log_time_ns, msg)``; ``types[topic]`` the type name;
    ``recovered`` is True when the file had no summary (killed writer) and was read via :func:`recover`.
    """

    messages: dict[str, list[tuple[int, Any]]]
    types: dict[str, str]
    recovered: bool


def read_bag(file: str | os.PathLike[str], topics: Iterable[str] | None = None) -> BagMessages:
    """Read a bag with rosbags (types registered from the embedded ros2msg schemas); no ROS needed.

    A file without footer (SIGKILLed recorder) is first recovered into a temporary copy.
    Raises ConfigError naming the file when it is missing or not a readable ros2 MCAP.
    """
    import tempfile
    from pathlib import Path

    from rosbags.highlevel import AnyReader, AnyReaderError

    path = Path(file)
    if not path.is_file():
        raise ConfigError("bag", f"{os.fspath(file)!r} does not exist")
    want = None if topics is None else set(topics)
    with tempfile.TemporaryDirectory() as tmp:
        recovered = not is_finalised(path)
        if recovered:
            fixed = Path(tmp) / path.name
            recover(path, fixed)
            path = fixed
        try:
            with AnyReader([path]) as reader:
                conns = [c for c in reader.connections if want is None or c.topic in want]
                out: dict[str, list[tuple[int, Any]]] = {c.topic: [] for c in conns}
                for conn, t, raw in reader.messages(connections=conns):
                    out[conn.topic].append((t, reader.deserialize(raw, conn.msgtype)))
                types = {c.topic: c.msgtype for c in conns}
        except (AnyReaderError, McapError, ValueError) as exc:
            raise ConfigError("bag", f"{os.fspath(file)!r} is not a readable ros2 MCAP bag ({exc})") from None
    return BagMessages(out, types, recovered)
