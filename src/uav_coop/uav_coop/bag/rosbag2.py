"""rosbag2 directories with MCAP storage, written and read without ROS.

A bag is a directory holding ``<name>_0.mcap`` and ``metadata.yaml`` (format version 9,
Jazzy's), as ``ros2 bag record -s mcap`` leaves it: ``ros2 bag info/play``, ``rosbags``
and Foxglove read it. In the MCAP file each topic is a channel (message encoding ``cdr``,
its publishers' QoS as ``offered_qos_profiles`` so a latched topic replays latched), each
type a ``ros2msg`` schema holding its complete definition, each message its serialized CDR
with the mission's **simulated** time as log time.

The writer takes serialized CDR (what a raw subscription hands the recorder node) or, for
the in-process recording, a message as nested dicts, encoded by ``mcap-ros2-support`` from
the same definitions.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import struct
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from uav_coop import safe_yaml
from uav_coop.bag.msgdefs import complete_definition, normalize_type, type_hash
from uav_coop.outputs import FILE_MODE, OutputError, write_text

__all__ = [
    "BagError",
    "BagInfo",
    "BagMessage",
    "BagWriter",
    "Qos",
    "TopicInfo",
    "check_bag_target",
    "read_info",
    "read_messages",
]

METADATA = "metadata.yaml"
#: rosbag2's metadata format of Jazzy: QoS profiles as a YAML list, ``custom_data``, ``ros_distro``.
METADATA_VERSION = 9
ROS_DISTRO = "jazzy"


class BagError(ValueError):
    """A bag that cannot be written there or read: named, with what is wrong."""


@dataclass(frozen=True)
class Qos:
    """A publisher's offered QoS as rosbag2 records it (durations in seconds; None: infinite)."""

    reliable: bool = True
    transient_local: bool = False
    depth: int = 10
    liveliness_lease_s: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """rosbag2's version-9 form of the profile."""
        infinite = {"sec": 2147483647, "nsec": 4294967295}  # rmw's "infinite", as rosbag2 writes it
        lease = infinite
        if self.liveliness_lease_s is not None:
            sec = int(self.liveliness_lease_s)
            lease = {"sec": sec, "nsec": round((self.liveliness_lease_s - sec) * 1e9)}
        return {
            "history": "keep_last",
            "depth": self.depth,
            "reliability": "reliable" if self.reliable else "best_effort",
            "durability": "transient_local" if self.transient_local else "volatile",
            "deadline": dict(infinite),
            "lifespan": dict(infinite),
            "liveliness": "automatic",
            "liveliness_lease_duration": lease,
            "avoid_ros_namespace_conventions": False,
        }

    @staticmethod
    def from_dict(data: Mapping[str, Any]) -> Qos:
        lease = data.get("liveliness_lease_duration") or {}
        sec, nsec = int(lease.get("sec", 2147483647)), int(lease.get("nsec", 0))
        return Qos(
            reliable=str(data.get("reliability", "reliable")) == "reliable",
            transient_local=str(data.get("durability", "volatile")) == "transient_local",
            depth=int(data.get("depth", 10)),
            liveliness_lease_s=None if sec >= 2147483647 else sec + nsec / 1e9,
        )


@dataclass(frozen=True)
class TopicInfo:
    name: str
    type: str
    count: int
    qos: tuple[Qos, ...] = ()


@dataclass(frozen=True)
class BagInfo:
    path: Path
    files: tuple[str, ...]
    start_ns: int
    duration_ns: int
    message_count: int
    topics: tuple[TopicInfo, ...]
    custom_data: dict[str, str] = field(default_factory=dict)

    def topic(self, name: str) -> TopicInfo:
        for t in self.topics:
            if t.name == name:
                return t
        raise KeyError(name)

    def lines(self) -> list[str]:
        """What ``ros2 bag info`` prints, in its layout."""
        size = sum((self.path / f).stat().st_size for f in self.files if (self.path / f).is_file())
        out = [
            f"Files:             {', '.join(self.files)}",
            f"Bag size:          {size / 1024:.1f} KiB",
            "Storage id:        mcap",
            f"Duration:          {self.duration_ns / 1e9:.3f}s (simulated time)",
            f"Start:             {self.start_ns / 1e9:.3f}s",
            f"End:               {(self.start_ns + self.duration_ns) / 1e9:.3f}s",
            f"Messages:          {self.message_count}",
        ]
        width = max((len(t.name) for t in self.topics), default=0)
        for i, t in enumerate(self.topics):
            latched = " latched" if any(q.transient_local for q in t.qos) else ""
            lead = "Topic information: " if i == 0 else " " * 19
            out.append(f"{lead}Topic: {t.name:<{width}} | Type: {t.type} | Count: {t.count}{latched}")
        for key, value in sorted(self.custom_data.items()):
            out.append(f"Custom data:       {key}: {value}")
        return out


@dataclass(frozen=True)
class BagMessage:
    topic: str
    type: str
    log_time_ns: int
    data: bytes
    #: The decoded message (attribute access, as mcap-ros2-support builds it); None when
    #: read with ``decode=False``.
    message: Any = None


def check_bag_target(path: str | Path, option: str = "--record") -> Path:
    """Refuse a bag target before any work: it must not exist (a bag is never written over
    or into), and its parent must be a writable folder (made if missing)."""
    target = Path(path)
    if not str(path).strip():
        raise BagError(f"{option}: an empty path")
    if target.exists() or target.is_symlink():
        kind = "a folder" if target.is_dir() else "a file"
        raise BagError(f"{option} {target}: {kind} of that name exists; a bag is never written over, name a new one")
    parent = target.parent
    if parent.exists() and not parent.is_dir():
        raise BagError(f"{option} {target}: {parent} is not a folder")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BagError(f"{option} {target}: cannot make {parent} ({exc.strerror or exc})") from None
    # Proven by doing it (permissions alone do not tell: root, read-only mounts, /proc).
    probe = parent / f".{target.name}.probe-{os.getpid()}"
    try:
        probe.mkdir()
        probe.rmdir()
    except OSError as exc:
        raise BagError(f"{option} {target}: cannot write in {parent} ({exc.strerror or exc})") from None
    return target


class BagWriter:
    """Writes one rosbag2 (MCAP) directory. Topics are added as they appear; ``close()``
    writes the MCAP summary and then ``metadata.yaml``."""

    def __init__(self, path: str | Path, custom_data: Mapping[str, str] | None = None) -> None:
        from mcap.writer import CompressionType, Writer

        self.path = check_bag_target(path)
        try:
            self.path.mkdir()
        except OSError as exc:
            raise BagError(f"{self.path}: cannot make the bag folder ({exc.strerror or exc})") from None
        self.file_name = f"{self.path.name}_0.mcap"
        # In the folder it has just made, and created new: never through a planted link.
        flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW
        self._fh = os.fdopen(os.open(self.path / self.file_name, flags, FILE_MODE), "wb")
        self._mcap = Writer(self._fh, compression=CompressionType.ZSTD)
        self._mcap.start(profile="ros2", library="uav_coop")
        self.custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._topics: dict[str, tuple[str, tuple[Qos, ...]]] = {}
        self._counts: dict[str, int] = {}
        self._encoders: dict[str, Any] = {}
        self._min_ns: int | None = None
        self._max_ns = 0
        self._closed = self._broken = False

    def add_topic(self, name: str, type_name: str, qos: Sequence[Qos] = (Qos(),)) -> None:
        """Declare ``name`` (absolute) with its type and its publishers' QoS; once per topic."""
        if name in self._topics:
            return
        if self._broken:
            raise BagError(f"{self.path}: an earlier write failed; the bag is not whole")
        full = normalize_type(type_name)
        qos = tuple(qos)
        metadata = {
            "offered_qos_profiles": yaml.safe_dump([q.to_dict() for q in qos], sort_keys=False).strip(),
            "topic_type_hash": type_hash(full),
        }
        try:
            if full not in self._schemas:
                self._schemas[full] = self._mcap.register_schema(full, "ros2msg", complete_definition(full).encode())
            self._channels[name] = self._mcap.register_channel(name, "cdr", self._schemas[full], metadata)
        except OSError as exc:
            raise self._failed(exc) from None
        self._topics[name] = (full, qos)
        self._counts[name] = 0

    def has_topic(self, name: str) -> bool:
        return name in self._topics

    def _failed(self, exc: OSError) -> BagError:
        """A write that failed (a full disk, a file size limit): the bag is left as it is, its
        MCAP file holding what was written and no metadata.yaml, so that no reader takes it
        for whole; every later call is refused."""
        self._closed = self._broken = True
        with contextlib.suppress(OSError):
            self._fh.close()
        return BagError(
            f"{self.path}: cannot write the bag ({exc.strerror or exc}); it is not whole: "
            f"{self.file_name} holds what was written, and there is no {METADATA}"
        )

    def write(self, topic: str, log_time_ns: int, data: bytes | memoryview) -> None:
        """One serialized (CDR) message on an added topic; :class:`BagError` if it cannot be
        written (the bag is then left not whole)."""
        if self._broken:
            raise BagError(f"{self.path}: an earlier write failed; the bag is not whole")
        count = self._counts[topic]
        try:
            self._mcap.add_message(
                self._channels[topic], log_time=log_time_ns, data=bytes(data), publish_time=log_time_ns, sequence=count
            )
        except OSError as exc:
            raise self._failed(exc) from None
        self._counts[topic] = count + 1
        self._min_ns = log_time_ns if self._min_ns is None else min(self._min_ns, log_time_ns)
        self._max_ns = max(self._max_ns, log_time_ns)

    def write_dict(self, topic: str, log_time_ns: int, message: Mapping[str, Any]) -> None:
        """One message given as nested dicts (field name to value), encoded to CDR here."""
        from mcap_ros2._dynamic import serialize_dynamic

        full = self._topics[topic][0]
        encoder = self._encoders.get(full)
        if encoder is None:
            encoder = serialize_dynamic(full, complete_definition(full))[full]
            self._encoders[full] = encoder
        self.write(topic, log_time_ns, encoder(message))

    def metadata(self) -> dict[str, Any]:
        start = self._min_ns or 0
        duration = max(0, self._max_ns - start)
        total = sum(self._counts.values())
        return {
            "rosbag2_bagfile_information": {
                "version": METADATA_VERSION,
                "storage_identifier": "mcap",
                "relative_file_paths": [self.file_name],
                "duration": {"nanoseconds": duration},
                "starting_time": {"nanoseconds_since_epoch": start},
                "message_count": total,
                "topics_with_message_count": [
                    {
                        "topic_metadata": {
                            "name": name,
                            "type": type_name,
                            "serialization_format": "cdr",
                            "offered_qos_profiles": [q.to_dict() for q in qos],
                            "type_description_hash": type_hash(type_name),
                        },
                        "message_count": self._counts[name],
                    }
                    for name, (type_name, qos) in self._topics.items()
                ],
                "compression_format": "",
                "compression_mode": "",
                "files": [
                    {
                        "path": self.file_name,
                        "starting_time": {"nanoseconds_since_epoch": start},
                        "duration": {"nanoseconds": duration},
                        "message_count": total,
                    }
                ],
                "custom_data": dict(self.custom_data) or None,
                "ros_distro": ROS_DISTRO,
            }
        }

    def close(self) -> Path:
        """Finish the MCAP file and write ``metadata.yaml``; the bag's path. :class:`BagError`
        if that cannot be written: the bag is then left not whole, without metadata.yaml."""
        if self._broken:
            raise BagError(f"{self.path}: an earlier write failed; the bag is not whole")
        if self._closed:
            return self.path
        self._closed = True
        text = yaml.safe_dump(self.metadata(), sort_keys=False)
        try:
            # rosbag2 also keeps its metadata inside the MCAP file, for a bag split from its folder.
            self._mcap.add_metadata("rosbag2", {"serialized_metadata": text, "ROS_DISTRO": ROS_DISTRO})
            self._mcap.finish()  # type: ignore[no-untyped-call]
            self._fh.close()
        except OSError as exc:
            raise self._failed(exc) from None
        try:
            write_text(self.path / METADATA, text)
        except OutputError as exc:
            self._broken = True
            raise BagError(f"{exc}; the bag is not whole (no {METADATA})") from None
        return self.path


# --- reading ---------------------------------------------------------------------------------------
#: What a reader takes from a bag nobody vouches for: a metadata.yaml within the YAML limits
#: of uav_coop.safe_yaml, MCAP records (a chunk as stored) and chunks (decompressed) of at
#: most these many bytes.
MAX_METADATA_BYTES = safe_yaml.YamlLimits().max_bytes
MAX_RECORD_BYTES = 256 * 2**20
MAX_CHUNK_BYTES = 256 * 2**20
#: Chunk compressions read here: zstd decompresses to at most the size its chunk declares
#: (checked first); lz4 gives no such bound, so a small lz4 chunk could fill the memory.
READ_COMPRESSIONS = ("", "zstd")


def _open_in_bag(bag: Path, name: str) -> Any:
    """``bag/name`` opened for reading, if it is a regular file inside the bag folder: never a
    path out of it (absolute, ``..``, a link anywhere on the way), never a FIFO or a device
    (opened without blocking, then checked)."""
    rel = Path(name)
    if not name or rel.is_absolute() or ".." in rel.parts:
        raise BagError(f"{bag / METADATA}: file path {name!r} is not a file inside the bag folder")
    path = bag / rel
    try:
        inside = path.parent.resolve().is_relative_to(bag.resolve())
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOFOLLOW) if inside else -1
    except OSError as exc:
        why = "a link" if exc.errno == errno.ELOOP else (exc.strerror or str(exc))
        raise BagError(f"{path}: cannot read it ({why})") from None
    if fd < 0:
        raise BagError(f"{bag / METADATA}: file path {name!r} leads out of the bag folder")
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise BagError(f"{path}: not a regular file")
    os.set_blocking(fd, True)
    return os.fdopen(fd, "rb")


def _metadata(path: Path) -> dict[str, Any]:
    if not path.is_dir():
        raise BagError(f"{path}: not a bag folder (a rosbag2 bag is a folder holding {METADATA})")
    meta = path / METADATA
    if not os.path.lexists(meta):
        raise BagError(f"{path}: no {METADATA} (not a rosbag2 bag, or its recording never finished)")
    with _open_in_bag(path, METADATA) as fh:
        try:
            raw = fh.read(MAX_METADATA_BYTES + 1)
        except OSError as exc:
            raise BagError(f"{meta}: cannot read it ({exc.strerror or exc})") from None
    if len(raw) > MAX_METADATA_BYTES:
        raise BagError(f"{meta}: more than {MAX_METADATA_BYTES} bytes: not a bag's metadata")
    try:
        data = safe_yaml.load(raw)
    except (ValueError, yaml.YAMLError) as exc:
        raise BagError(f"{meta}: not readable YAML ({str(exc).splitlines()[0]})") from None
    info = data.get("rosbag2_bagfile_information") if isinstance(data, dict) else None
    if not isinstance(info, dict):
        raise BagError(f"{meta}: no rosbag2_bagfile_information mapping")
    if info.get("storage_identifier") != "mcap":
        raise BagError(f"{meta}: storage {info.get('storage_identifier')!r}; only mcap bags are read here")
    return info


def read_info(path: str | Path) -> BagInfo:
    """A bag's summary from its ``metadata.yaml``; :class:`BagError` naming what is wrong."""
    bag = Path(path)
    info = _metadata(bag)
    try:
        topics = []
        for entry in info.get("topics_with_message_count") or []:
            meta = entry["topic_metadata"]
            qos = meta.get("offered_qos_profiles") or []
            if isinstance(qos, str):  # versions before 9 kept the list as a YAML string
                qos = safe_yaml.load(qos) or []
            topics.append(
                TopicInfo(
                    str(meta["name"]),
                    str(meta["type"]),
                    int(entry["message_count"]),
                    tuple(Qos.from_dict(q) for q in qos),
                )
            )
        files = tuple(str(f) for f in info.get("relative_file_paths") or [])
        return BagInfo(
            path=bag,
            files=files,
            start_ns=int(info["starting_time"]["nanoseconds_since_epoch"]),
            duration_ns=int(info["duration"]["nanoseconds"]),
            message_count=int(info["message_count"]),
            topics=tuple(topics),
            custom_data={str(k): str(v) for k, v in (info.get("custom_data") or {}).items()},
        )
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise BagError(f"{bag / METADATA}: malformed ({type(exc).__name__}: {exc})") from None


_MCAP_MAGIC = b"\x89MCAP0\r\n"
_OP_FOOTER, _OP_CHUNK = 0x02, 0x06


def _chunk_offsets(file: Path, fh: Any) -> set[int]:
    """Where an MCAP file's chunks start, each checked before any is decompressed: a small
    chunk that declares gigabytes (a decompression bomb) or another compression is refused.
    Walked on the records' own framing (opcode, length), so that a chunk cannot hide inside
    another record: the summary's chunk index must point at one of these."""
    size = os.fstat(fh.fileno()).st_size
    if fh.read(8) != _MCAP_MAGIC:
        raise BagError(f"{file}: not an MCAP file (no MCAP magic)")
    offsets: set[int] = set()
    at = 8
    while at + 9 <= size:
        fh.seek(at)
        opcode, length = struct.unpack("<BQ", fh.read(9))
        if length > size - at - 9:
            raise BagError(f"{file}: not a readable MCAP file (a record at byte {at} runs past its end: truncated?)")
        if opcode == _OP_CHUNK:
            head = fh.read(min(length, 28 + 4 + 64))
            if len(head) < 32:
                raise BagError(f"{file}: a chunk at byte {at} too short for its header")
            uncompressed, name_len = struct.unpack_from("<Q4xI", head, 16)
            compression = head[32 : 32 + name_len].decode("ascii", "replace")
            if compression not in READ_COMPRESSIONS:
                raise BagError(f"{file}: a chunk compressed with {compression!r}; read here: zstd or none")
            if uncompressed > MAX_CHUNK_BYTES:
                raise BagError(f"{file}: a chunk of {uncompressed} bytes uncompressed (at most {MAX_CHUNK_BYTES})")
            offsets.add(at)
        if opcode == _OP_FOOTER:
            break
        at += 9 + length
    fh.seek(0)
    return offsets


def _check_index(file: Path, reader: Any, chunks: set[int]) -> None:
    summary = reader.get_summary()
    for index in [] if summary is None else summary.chunk_indexes:
        if index.chunk_start_offset not in chunks:
            raise BagError(f"{file}: the chunk index points at byte {index.chunk_start_offset}, where no chunk starts")


def read_messages(path: str | Path, topics: Sequence[str] | None = None, decode: bool = True) -> Iterator[BagMessage]:
    """A bag's messages in log-time order (ties in the order written), decoded from the
    bag's own definitions unless ``decode=False``. A damaged bag (truncated, corrupted, a
    schema that names itself, a decompression bomb, a file path out of the folder, a FIFO)
    is a :class:`BagError` naming the file, never another exception, a hang or a read
    outside the bag folder."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    info = read_info(path)
    bag = Path(path)
    decoders: dict[int, Any] = {}
    factory = DecoderFactory()
    for name in info.files:
        file = bag / name
        with _open_in_bag(bag, name) as fh:
            try:
                chunks = _chunk_offsets(file, fh)
                reader = make_reader(fh)
                _check_index(file, reader, chunks)
                for schema, channel, message in reader.iter_messages(topics=topics, log_time_order=True):
                    if schema is None:
                        raise BagError(f"{file}: channel {channel.topic} has no schema")
                    decoded = None
                    if decode:
                        decoder = decoders.get(schema.id)
                        if decoder is None:
                            decoder = factory.decoder_for(channel.message_encoding, schema)
                            if decoder is None:
                                raise BagError(f"{file}: cannot decode {channel.topic} ({schema.encoding})")
                            decoders[schema.id] = decoder
                        decoded = decoder(message.data)
                    yield BagMessage(channel.topic, schema.name, message.log_time, message.data, decoded)
            except BagError:
                raise
            except OSError as exc:
                raise BagError(f"{file}: cannot read it ({exc.strerror or exc})") from None
            except Exception as exc:  # the MCAP and CDR libraries on bytes nobody vouches for
                raise BagError(f"{file}: not a readable MCAP file ({type(exc).__name__}: {exc})") from None
