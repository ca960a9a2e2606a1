"""rosbag2-compatible MCAP bags from serialized CDR bytes, without ROS: write, read, recover.

A bag is a folder ``<name>/`` holding ``<name>_0.mcap`` and ``metadata.yaml``, exactly what
``ros2 bag record -s mcap`` leaves (rosbag2_storage_mcap, Jazzy):

- MCAP header profile ``ros2``; one schema per message type, name ``pkg/msg/Type``, encoding
  ``ros2msg``, data the full concatenated definition built the way rosbag2's
  LocalMessageDefinitionSource builds it (the raw installed ``share/<pkg>/msg/<Type>.msg``, comments
  included; each dependency, sorted, depth first and once, appended as ``\\n`` + 80 ``=`` +
  ``\\nMSG: pkg/Type\\n`` + its text);
- channels with message encoding ``cdr`` and metadata ``offered_qos_profiles`` (YAML, v9 string
  enums) and ``topic_type_hash`` (RIHS01, from the installed type description
  ``share/<pkg>/msg/<Type>.json``);
- at close a Metadata record ``rosbag2`` with ``serialized_metadata`` (BagMetadata YAML v9) and the
  same metadata in ``metadata.yaml`` beside the file.

Crash safety: the writer finishes the chunk in progress and flushes the file every
``flush_interval`` seconds, so a killed writer loses at most that last interval. ``recover()``
streams every complete chunk of a truncated file into a new, finished one.
"""

from __future__ import annotations

import re
import struct
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import yaml
import zstandard
from mcap.exceptions import McapError, RecordLengthLimitExceeded
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer
from rosbags.interfaces import (
    Qos,
)
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos

from reentry_advisory.bag.bag_schema import (  # noqa: F401 (qos, message_definition: the bag API)
    DefinitionNotFoundError,
    _split_type,
    message_definition,
    qos,
    qos_yaml,
    type_hash,
)
from reentry_gms.errors import InputError
from reentry_gms.io import safe_paths

MCAP_MAGIC = b"\x89MCAP0\r\n"
ROS_DISTRO = "jazzy"
LIBRARY = "reentry-advisory mcap_bag"
# Bounds on what a recording may hold (the suite's largest message, the plan, is ~0.2 MB).
MAX_RECORD_BYTES = 256 << 20  # the length field of any record, chunks included
MAX_CHUNK_BYTES = 256 << 20  # a chunk's uncompressed size
MAX_MESSAGE_BYTES = 16 << 20  # one message's serialized data
MAX_METADATA_YAML_BYTES = 1 << 20
# A schema name a recording may use: "pkg/msg/Type" (rosbag2's form, ROS naming rules).
TYPE_NAME = re.compile(r"[a-z][a-z0-9_]*/msg/[A-Z][A-Za-z0-9_]*")


class BagError(InputError):
    """A recording that cannot be read: missing, not MCAP, truncated, damaged or crafted (a
    record over the size limits, a schema that is not a ROS message type). str() names the file
    and, for a damaged record, its offset."""


# ---- message definitions and type hashes from the installed interface packages -----------------


# ---- QoS ----------------------------------------------------------------------------------------


# ---- writing ------------------------------------------------------------------------------------


@dataclass
class TopicInfo:
    """One topic of a bag: its channel and what rosbag2 stores about it."""

    name: str
    type: str  # pkg/msg/Type
    offered_qos: list[Qos]
    type_hash: str
    definition: str
    channel_id: int = 0
    message_count: int = 0


@dataclass
class BagSummary:
    """What a closed bag holds."""

    bag_dir: Path
    mcap_path: Path
    message_count: int
    counts: dict[str, int]
    start_ns: int
    end_ns: int
    flushes: int = 0


class BagWriter:
    """Writes one rosbag2-style MCAP bag from serialized CDR messages (no ROS needed).

    ``flush_interval`` [s]: the chunk in progress is finished and the file flushed at least this
    often (checked on every write and by ``maybe_flush()``, which a caller's timer should call),
    so a killed writer loses at most the last interval. OSError (unwritable folder, full disk)
    propagates to the caller, which decides how to report it. Files are written below ``root``
    (default: the bag folder's parent) without following links (reentry_gms.io.safe_paths):
    a planted link is an UnsafeOutputError (InputError)."""

    def __init__(
        self,
        bag_dir: str | Path,
        *,
        flush_interval: float = 1.0,
        chunk_size: int = 1 << 20,
        compression: str = "zstd",
        prefixes: Sequence[str | Path] | None = None,
        overwrite: bool = True,
        library: str = LIBRARY,
        root: str | Path | None = None,
    ) -> None:
        self.bag_dir = Path(bag_dir)
        self.root = Path(root) if root is not None else self.bag_dir.parent
        self.mcap_path = self.bag_dir / f"{self.bag_dir.name}_0.mcap"
        self.flush_interval = float(flush_interval)
        self.prefixes = prefixes
        self.topics: dict[str, TopicInfo] = {}
        self._schemas: dict[str, int] = {}
        self.start_ns: int | None = None
        self.end_ns = 0
        self.flushes = 0
        self.closed = False
        safe_paths.make_dirs(self.bag_dir, root=self.root)
        if not overwrite and (self.mcap_path.exists() or (self.bag_dir / "metadata.yaml").exists()):
            raise FileExistsError(f"{self.bag_dir}: a bag already exists there")
        (self.bag_dir / "metadata.yaml").unlink(missing_ok=True)
        self._file = safe_paths.open_output(self.mcap_path, "wb", root=self.root)
        comp = {
            "zstd": CompressionType.ZSTD,
            "lz4": CompressionType.LZ4,
            "none": CompressionType.NONE,
        }
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=comp[compression])
        self._writer.start(profile="ros2", library=library)
        self._last_flush = time.monotonic()

    def add_topic(
        self,
        name: str,
        msgtype: str,
        offered_qos: Sequence[Qos] = (),
        *,
        type_hash_: str | None = None,
        definition: str | None = None,
    ) -> TopicInfo:
        """Register a topic (schema once per type, one channel per topic), like create_topic()."""
        if name in self.topics:
            return self.topics[name]
        pkg, ns, tname = _split_type(msgtype)
        msgtype = f"{pkg}/{ns}/{tname}"
        if definition is None:
            definition = message_definition(msgtype, self.prefixes)
        if type_hash_ is None:
            type_hash_ = type_hash(msgtype, self.prefixes)
        if msgtype not in self._schemas:
            self._schemas[msgtype] = self._writer.register_schema(
                msgtype, "ros2msg", definition.encode("utf-8")
            )
        info = TopicInfo(name, msgtype, list(offered_qos), type_hash_, definition)
        info.channel_id = self._writer.register_channel(
            name,
            "cdr",
            self._schemas[msgtype],
            {"offered_qos_profiles": qos_yaml(info.offered_qos), "topic_type_hash": type_hash_},
        )
        self.topics[name] = info
        return info

    def write(
        self,
        topic: str,
        data: bytes,
        log_time_ns: int,
        publish_time_ns: int | None = None,
        sequence: int = 0,
    ) -> None:
        """Append one serialized message (CDR bytes with encapsulation header) of a known topic."""
        info = self.topics[topic]
        self._writer.add_message(
            info.channel_id,
            log_time=int(log_time_ns),
            data=bytes(data),
            publish_time=int(log_time_ns if publish_time_ns is None else publish_time_ns),
            sequence=int(sequence) & 0xFFFFFFFF,
        )
        info.message_count += 1
        if self.start_ns is None or log_time_ns < self.start_ns:
            self.start_ns = int(log_time_ns)
        self.end_ns = max(self.end_ns, int(log_time_ns))
        self.maybe_flush()

    def maybe_flush(self) -> bool:
        """Flush if the last flush is ``flush_interval`` or more ago. True if it flushed."""
        if time.monotonic() - self._last_flush >= self.flush_interval:
            self.flush()
            return True
        return False

    def flush(self) -> None:
        """Finish the chunk in progress and hand everything to the OS (no fsync)."""
        self._writer.flush()
        self._last_flush = time.monotonic()
        self.flushes += 1

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self.topics.values())

    def bag_metadata(self) -> dict:
        """rosbag2 BagMetadata (v9) of what was written so far."""
        return bag_metadata(
            self.mcap_path.name, list(self.topics.values()), self.start_ns or 0, self.end_ns
        )

    def close(self) -> BagSummary:
        """Write the rosbag2 metadata record, finish the MCAP (summary, footer), metadata.yaml."""
        if not self.closed:
            meta = self.bag_metadata()
            self._writer.add_metadata(
                "rosbag2", {"serialized_metadata": yaml.safe_dump(meta, sort_keys=False)}
            )
            self._writer.finish()
            self._file.close()
            write_metadata_yaml(self.bag_dir, meta, root=self.root)
            self.closed = True
        return BagSummary(
            self.bag_dir,
            self.mcap_path,
            self.message_count,
            {t.name: t.message_count for t in self.topics.values()},
            self.start_ns or 0,
            self.end_ns,
            self.flushes,
        )

    def abort(self) -> None:
        """Close the file without finishing it (after an I/O error)."""
        self.closed = True
        try:
            self._file.close()
        except OSError:
            pass


def bag_metadata(file_name: str, topics: Sequence[TopicInfo], start_ns: int, end_ns: int) -> dict:
    """BagMetadata v9 as rosbag2 serialises it (metadata.yaml's rosbag2_bagfile_information)."""
    count = sum(t.message_count for t in topics)
    duration = max(0, end_ns - start_ns) if count else 0
    return {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start_ns},
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.type,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": dump_qos_v9(t.offered_qos),
                    "type_description_hash": t.type_hash,
                },
                "message_count": t.message_count,
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [
            {
                "path": file_name,
                "starting_time": {"nanoseconds_since_epoch": start_ns},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }
        ],
        "custom_data": {},
        "ros_distro": ROS_DISTRO,
    }


def write_metadata_yaml(bag_dir: Path, meta: dict, *, root: str | Path | None = None) -> Path:
    """``bag_dir/metadata.yaml``, written atomically without following links below ``root``."""
    return safe_paths.write_text(
        Path(bag_dir) / "metadata.yaml",
        yaml.safe_dump({"rosbag2_bagfile_information": meta}, sort_keys=False),
        root=root,
    )


# ---- reading ------------------------------------------------------------------------------------


@dataclass
class BagMessage:
    topic: str
    type: str
    data: bytes
    log_time_ns: int
    publish_time_ns: int
    sequence: int


@dataclass
class BagReader:
    """A finished MCAP recording (a bag folder or one .mcap), validated on open."""

    path: Path
    mcap_path: Path
    topics: dict[str, TopicInfo] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    start_ns: int = 0
    end_ns: int = 0

    def messages(self, topics: Sequence[str] | None = None) -> Iterator[BagMessage]:
        """Messages in log-time order (ties in file order), optionally of some topics only.
        Chunk CRCs are checked again as the chunks are read (the file was verified on open)."""
        with open(self.mcap_path, "rb") as f:
            reader = SeekingReader(f, validate_crcs=True, record_size_limit=MAX_RECORD_BYTES)
            try:
                for schema, channel, msg in reader.iter_messages(
                    topics=topics, log_time_order=True
                ):
                    yield BagMessage(
                        channel.topic,
                        schema.name if schema else "",
                        msg.data,
                        msg.log_time,
                        msg.publish_time,
                        msg.sequence,
                    )
            except (McapError, ValueError) as exc:
                raise BagError(f"{self.mcap_path}: changed or damaged while read ({exc})") from None


def check_type_name(type_name: str, where: str) -> str:
    """``type_name`` if it is a ROS message type name ``pkg/msg/Type``, else BagError."""
    if not isinstance(type_name, str) or not TYPE_NAME.fullmatch(type_name):
        raise BagError(
            f"{where}: schema name {type_name!r:.120} is not a ROS message type pkg/msg/Type"
        )
    return type_name


def resolve_mcap(path: str | Path) -> Path:
    """The .mcap of a bag folder (from metadata.yaml, else its only .mcap) or the file itself.

    The file metadata.yaml names must be a plain file name inside the folder (no ``..``, no
    absolute path, no link leading out of it): a bag never makes the reader open another file."""
    p = Path(path)
    if not p.exists():
        raise BagError(f"{p}: no such file or bag folder")
    if not p.is_dir():
        return p
    meta = p / "metadata.yaml"
    if not meta.is_file():
        files = sorted(p.glob("*.mcap"))
        if len(files) != 1:
            raise BagError(f"{p}: a bag folder needs metadata.yaml or exactly one .mcap file")
        target = files[0]
    else:
        if meta.stat().st_size > MAX_METADATA_YAML_BYTES:
            raise BagError(
                f"{meta}: over {MAX_METADATA_YAML_BYTES} bytes, not a rosbag2 metadata file"
            )
        try:
            info = yaml.safe_load(meta.read_bytes())["rosbag2_bagfile_information"]
            rel = info["relative_file_paths"][0]
        except (yaml.YAMLError, KeyError, IndexError, TypeError, RecursionError, ValueError) as exc:
            reason = type(exc).__name__ if isinstance(exc, RecursionError) else exc
            raise BagError(f"{meta}: not a rosbag2 metadata file ({reason})") from None
        if not isinstance(rel, str) or not rel or Path(rel).name != rel or rel in (".", ".."):
            raise BagError(
                f"{meta}: relative_file_paths[0] {rel!r:.120} is not a file name in the bag "
                "folder; refusing to open it"
            )
        target = p / rel
    if not target.resolve().is_relative_to(p.resolve()):
        raise BagError(f"{target}: leads out of the bag folder {p}; refusing to open it")
    return target


def check_mcap(path: Path) -> None:
    """Raise BagError unless ``path`` is a complete MCAP file (start and end magic)."""
    if not path.is_file():
        raise BagError(f"{path}: no such file")
    size = path.stat().st_size
    with open(path, "rb") as f:
        head = f.read(len(MCAP_MAGIC))
        if head != MCAP_MAGIC:
            # No bytes of it are shown: the path may name a file that is not the user's to print.
            raise BagError(f"{path}: not an MCAP file (bad magic)")
        f.seek(max(0, size - len(MCAP_MAGIC)))
        tail = f.read(len(MCAP_MAGIC))
    if size < 2 * len(MCAP_MAGIC) + 9 or tail != MCAP_MAGIC:
        raise BagError(
            f"{path}: truncated MCAP file (no footer: its writer was killed?); "
            f"repair it with `reentry-advisory mcap recover {path} --out FIXED.mcap`"
        )


def _lz4_bounded(data: bytes, size: int, where: str) -> bytes:
    """An lz4 frame decompressed to at most ``size`` bytes (what the chunk says it holds; mcap's
    own reader decompresses without a bound, so a small chunk could inflate to any size)."""
    import lz4.frame

    d = lz4.frame.LZ4FrameDecompressor()
    try:
        out = d.decompress(data, max_length=size)
    except RuntimeError as exc:  # lz4's error type for a damaged frame
        raise BagError(f"{where}: damaged (lz4: {exc})") from None
    if not d.eof:
        raise BagError(f"{where}: damaged (lz4 data inflate beyond the stated {size} B)")
    return out


def _chunk_records(chunk: Chunk, where: str) -> list:
    """The records of one chunk, after its size, compression and CRC are checked: mcap's own
    ``breakup_chunk(validate_crc=True)`` (its zstd decompression is bounded by the chunk's
    stated size); an lz4 chunk is decompressed here first, bounded the same way (mcap's lz4 path
    has no bound)."""
    if chunk.uncompressed_size > MAX_CHUNK_BYTES:
        raise BagError(
            f"{where}: uncompressed size {chunk.uncompressed_size} B over the limit "
            f"{MAX_CHUNK_BYTES} B"
        )
    if chunk.compression == "lz4":
        data = _lz4_bounded(chunk.data, chunk.uncompressed_size, where)
        chunk = Chunk(
            compression="",
            data=data,
            message_end_time=chunk.message_end_time,
            message_start_time=chunk.message_start_time,
            uncompressed_crc=chunk.uncompressed_crc,
            uncompressed_size=chunk.uncompressed_size,
        )
    elif chunk.compression not in ("zstd", ""):
        raise BagError(
            f"{where}: compression {chunk.compression!r:.40} is not supported (zstd, lz4 or none)"
        )
    if chunk.compression == "" and len(chunk.data) != chunk.uncompressed_size:
        raise BagError(
            f"{where}: damaged ({len(chunk.data)} B where the chunk says "
            f"{chunk.uncompressed_size} B)"
        )
    try:
        return breakup_chunk(chunk, validate_crc=True)
    except CRCValidationError as exc:
        raise BagError(
            f"{where}: CRC mismatch (recorded {exc.expected:#010x}, computed {exc.actual:#010x}): "
            "the chunk is damaged, nothing was replayed"
        ) from None
    except zstandard.ZstdError as exc:
        raise BagError(f"{where}: damaged (zstd: {exc})") from None
    except MemoryError:  # a damaged zstd frame header can claim terabytes, whatever the chunk says
        raise BagError(f"{where}: damaged (its zstd frame claims more than memory holds)") from None
    except (McapError, ValueError, UnicodeDecodeError, EOFError, struct.error) as exc:
        raise BagError(f"{where}: damaged records ({type(exc).__name__}: {exc})") from None


def _length_message(exc: RecordLengthLimitExceeded) -> str:
    """ "CHUNK record: length N B over the limit L B" (mcap's exception keeps no fields)."""
    m = re.match(r"(.+) record has length (\d+)", str(exc))
    kind, length = m.groups() if m else ("a", "?")
    return f"{kind} record: length {length} B over the limit {MAX_RECORD_BYTES} B"


def iter_records(f, name: str | Path) -> Iterator[object]:
    """Every record of the MCAP stream ``f`` in file order, the records of each chunk in its
    place, checked on the way: record lengths (MAX_RECORD_BYTES), chunk sizes (MAX_CHUNK_BYTES),
    compression, chunk and data-section CRCs. BagError names the file, the chunk and the offset."""
    reader = StreamReader(
        f, emit_chunks=True, validate_crcs=True, record_size_limit=MAX_RECORD_BYTES
    ).records
    offset, n_chunk = 0, 0
    while True:
        try:
            rec = next(reader)
        except StopIteration:
            return
        except RecordLengthLimitExceeded as exc:
            raise BagError(f"{name}: record at offset {offset}: {_length_message(exc)}") from None
        except CRCValidationError as exc:
            raise BagError(f"{name}: data section {exc}: the file is damaged") from None
        except (McapError, ValueError, UnicodeDecodeError, EOFError, struct.error) as exc:
            detail = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
            raise BagError(f"{name}: damaged record at offset {offset} ({detail})") from None
        if isinstance(rec, Chunk):
            yield from _chunk_records(rec, f"{name}: chunk {n_chunk} at offset {offset}")
            n_chunk += 1
        else:
            yield rec
        offset = f.tell()


def verify_records(f, name: str | Path) -> dict[int, int]:
    """Read every record (``iter_records``) and check what a replay relies on: each schema a ROS
    message type ``pkg/msg/Type`` (``ros2msg``), each channel with a known schema (``cdr``), each
    message of a known channel and at most MAX_MESSAGE_BYTES. Returns messages per channel id."""
    schemas: dict[int, str] = {}
    channels: dict[int, str] = {}
    counts: dict[int, int] = {}
    for rec in iter_records(f, name):
        if isinstance(rec, Schema):
            check_type_name(rec.name, f"{name}: schema {rec.id}")
            if rec.encoding != "ros2msg":
                raise BagError(
                    f"{name}: schema {rec.name}: encoding {rec.encoding!r:.40}, not ros2msg"
                )
            schemas[rec.id] = rec.name
        elif isinstance(rec, Channel):
            if rec.schema_id not in schemas:
                raise BagError(
                    f"{name}: channel {rec.topic!r:.120} has no schema (schema id {rec.schema_id})"
                )
            if rec.message_encoding != "cdr":
                raise BagError(
                    f"{name}: channel {rec.topic!r:.120}: message encoding "
                    f"{rec.message_encoding!r:.40}, not cdr"
                )
            channels[rec.id] = rec.topic
        elif isinstance(rec, Message):
            if rec.channel_id not in channels:
                raise BagError(f"{name}: a message of unknown channel {rec.channel_id}")
            if len(rec.data) > MAX_MESSAGE_BYTES:
                raise BagError(
                    f"{name}: a message of {len(rec.data)} B on {channels[rec.channel_id]} is over "
                    f"the limit {MAX_MESSAGE_BYTES} B"
                )
            counts[rec.channel_id] = counts.get(rec.channel_id, 0) + 1
    return counts


def open_bag(path: str | Path) -> BagReader:
    """Open a finished recording for reading, after reading all of it once (``verify_records``);
    BagError (exit 2) names what is wrong, so a replay publishes nothing from a damaged file."""
    mcap_path = resolve_mcap(path)
    check_mcap(mcap_path)
    try:
        with open(mcap_path, "rb") as f:
            summary = SeekingReader(f, record_size_limit=MAX_RECORD_BYTES).get_summary()
    except RecordLengthLimitExceeded as exc:
        raise BagError(f"{mcap_path}: summary section: {_length_message(exc)}") from None
    except (McapError, ValueError, EOFError, OSError, UnicodeDecodeError, struct.error) as exc:
        raise BagError(f"{mcap_path}: unreadable MCAP summary ({exc})") from None
    if summary is None:
        raise BagError(f"{mcap_path}: MCAP file without a summary section")
    with open(mcap_path, "rb") as f:
        counts = verify_records(f, mcap_path)
    bag = BagReader(Path(path), mcap_path)
    stats = summary.statistics
    for cid, ch in summary.channels.items():
        schema = summary.schemas.get(ch.schema_id)
        if schema is None:
            raise BagError(f"{mcap_path}: channel {ch.topic!r:.120} has no schema")
        check_type_name(schema.name, f"{mcap_path}: channel {ch.topic}")
        n = stats.channel_message_counts.get(cid, 0) if stats else counts.get(cid, 0)
        if n != counts.get(cid, 0):
            raise BagError(
                f"{mcap_path}: the summary counts {n} messages on {ch.topic}, the file holds "
                f"{counts.get(cid, 0)}"
            )
        bag.topics[ch.topic] = TopicInfo(
            ch.topic,
            schema.name,
            parse_qos(ch.metadata.get("offered_qos_profiles", "")),
            ch.metadata.get("topic_type_hash", ""),
            schema.data.decode("utf-8", "replace"),
            channel_id=cid,
            message_count=n,
        )
        bag.counts[ch.topic] = n
    if stats:
        bag.start_ns, bag.end_ns = stats.message_start_time, stats.message_end_time
    return bag
