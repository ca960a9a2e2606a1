"""``mcap recover``: every intact chunk of a truncated or damaged bag file, copied once into a
new, finished one, with a fresh rosbag2 metadata record.

The data section is walked record by record (opcode, length, body). A chunk is intact when its
record parses and mcap's ``breakup_chunk(validate_crc=True)`` accepts it (``mcap_bag``'s limits
on sizes and compression apply). A damaged chunk is skipped and the walk resumes at the next
chunk that parses with a matching CRC (found by the chunk indexes of the summary section, if the
file has one, else by scanning forward), so one flipped byte loses one chunk, not the rest of the
file. A record's length is not taken on trust where it would carry the walk over a chunk the
summary section knows, onto a data-end or footer record of the wrong length, or onto bytes that
are no record: the record is damaged, and the search for the next intact chunk starts right after
the last record the walk trusted (a flipped bit in a message index's length once jumped into the
next chunk and onto bytes that read as the end: the rest of the file was lost, nothing said). A
chunk whose bytes equal an earlier chunk's is a duplicate and dropped. Schemas and
channels come from the intact chunks and, where a damaged chunk held them (the writer puts them
in the chunk where they were registered: chunk 0), from the summary section.
"""

from __future__ import annotations

import bisect
import hashlib
import io
import mmap
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Attachment, Channel, Chunk, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from rosbags.rosbag2.metadata import parse_qos

from reentry_advisory.bag.mcap_bag import (
    LIBRARY,
    MAX_MESSAGE_BYTES,
    MAX_RECORD_BYTES,
    MCAP_MAGIC,
    BagError,
    TopicInfo,
    _chunk_records,
    bag_metadata,
)
from reentry_gms.io import safe_paths

_OPCODES = {int(o) for o in Opcode}
_RECORD_HEAD = 9  # opcode (1 B) + length (8 B)
_CHUNK_FIXED = 8 + 8 + 8 + 4 + 4  # start, end, uncompressed size, CRC, compression length
_KEPT = (Header, Schema, Channel, Message, Metadata, Attachment)
_END_LENGTHS = {Opcode.DATA_END: 4, Opcode.FOOTER: 8 + 8 + 4}  # their fixed record lengths


@dataclass
class RecoveryResult:
    source: Path
    out: Path
    message_count: int  # written into ``out``
    counts: dict[str, int]
    start_ns: int
    end_ns: int
    complete: bool  # the source was whole: footer reached, nothing damaged or duplicated
    stopped_by: str  # why the walk ended before the data section's end ("" if it did not)
    intact: int = 0  # messages in the intact, distinct chunks (and outside chunks)
    chunks_intact: int = 0
    damaged: list[str] = field(default_factory=list)  # one line per damaged stretch
    duplicate_chunks: int = 0  # chunks dropped as byte-for-byte copies of an earlier one
    duplicate_messages: int = 0  # the messages they held
    unknown_channel: int = 0  # intact messages whose channel no intact record names

    @property
    def lost_intact(self) -> int:
        """Intact messages that could not be written (channel unknown, over the size limit)."""
        return self.intact - self.message_count


@dataclass
class _Piece:
    """One stretch of the data section: intact records, a damaged stretch or a duplicate."""

    offset: int
    records: list = field(default_factory=list)
    chunk: bool = False
    damaged: str = ""
    duplicate: bool = False


def _plausible_chunk(mm, pos: int) -> int | None:
    """The end offset of a chunk record at ``pos`` whose lengths agree with each other, or None
    (a cheap filter before the CRC check; random bytes almost never pass it)."""
    size = len(mm)
    if pos + _RECORD_HEAD + _CHUNK_FIXED > size or mm[pos] != Opcode.CHUNK:
        return None
    (length,) = struct.unpack_from("<Q", mm, pos + 1)
    end = pos + _RECORD_HEAD + length
    if length > MAX_RECORD_BYTES or end > size:
        return None
    (comp_len,) = struct.unpack_from("<I", mm, pos + _RECORD_HEAD + _CHUNK_FIXED - 4)
    if comp_len > 16:
        return None
    data_len_at = pos + _RECORD_HEAD + _CHUNK_FIXED + comp_len
    if data_len_at + 8 > end:
        return None
    (data_len,) = struct.unpack_from("<Q", mm, data_len_at)
    return end if data_len_at + 8 + data_len == end else None


def _read_chunk(mm, pos: int, end: int, where: str) -> list:
    """The records of the chunk record mm[pos:end]; BagError if it is damaged."""
    body = io.BytesIO(mm[pos:end])
    try:
        rec = next(
            StreamReader(
                body, skip_magic=True, emit_chunks=True, record_size_limit=MAX_RECORD_BYTES
            ).records
        )
    except (McapError, ValueError, UnicodeDecodeError, EOFError, struct.error) as exc:
        raise BagError(f"{where}: damaged record ({type(exc).__name__})") from None
    if not isinstance(rec, Chunk):
        raise BagError(f"{where}: not a chunk")
    return _chunk_records(rec, where)


def _read_record(mm, pos: int, end: int):
    """The (non-chunk) record mm[pos:end], parsed by mcap; None for index and other records."""
    rec = next(
        StreamReader(
            io.BytesIO(mm[pos:end]), skip_magic=True, record_size_limit=MAX_RECORD_BYTES
        ).records
    )
    return rec if isinstance(rec, _KEPT) else None


class _Walk:
    """The data section of one file, walked as described in the module docstring."""

    def __init__(self, mm, name: Path, chunk_offsets: list[int]):
        self.mm, self.name = mm, name
        self.known_chunks = sorted(chunk_offsets)
        self.stopped_by = ""
        self.reached_end = False

    def _next_chunk(self, after: int) -> int | None:
        """The offset of the next intact chunk after ``after`` (summary index first, else a
        forward scan for a chunk record whose lengths agree and whose CRC matches)."""
        candidates = [o for o in self.known_chunks if o > after]
        pos = after + 1
        while True:
            if candidates:
                o = candidates.pop(0)
            else:
                o = self.mm.find(b"\x06", pos)
                if o < 0:
                    return None
                pos = o + 1
            end = _plausible_chunk(self.mm, o)
            if end is None:
                continue
            try:
                _read_chunk(self.mm, o, end, "")
            except BagError:
                continue
            return o

    def _known_between(self, lo: int, hi: int) -> bool:
        """A chunk of the summary's index starts in (lo, hi)."""
        k = bisect.bisect_right(self.known_chunks, lo)
        return k < len(self.known_chunks) and self.known_chunks[k] < hi

    def pieces(self) -> Iterator[_Piece]:
        mm, size = self.mm, len(self.mm)
        seen: set[bytes] = set()
        pos, n_chunk = len(MCAP_MAGIC), 0
        trusted = pos  # where the last record the walk trusted began (a resync starts there)
        while True:
            if pos + _RECORD_HEAD > size:
                self.stopped_by = f"the file ends at offset {size} inside a record"
                return
            op = mm[pos]
            (length,) = struct.unpack_from("<Q", mm, pos + 1)
            end = pos + _RECORD_HEAD + length
            if op in _END_LENGTHS:
                if length == _END_LENGTHS[op] and not self._known_between(pos, size):
                    self.reached_end = True
                    return
                reason = f"damaged record at offset {pos} (an end record out of place)"
            elif op == Opcode.CHUNK:
                where = f"chunk {n_chunk} at offset {pos}"
                n_chunk += 1
                if _plausible_chunk(mm, pos) is None:
                    reason = f"{where}: lengths do not agree or run past the end of the file"
                    records = None
                else:
                    try:
                        records = _read_chunk(mm, pos, end, where)
                    except BagError as exc:
                        reason, records = str(exc), None
                if records is not None:
                    key = hashlib.sha256(mm[pos:end]).digest()
                    if key in seen:
                        yield _Piece(pos, records, chunk=True, duplicate=True)
                    else:
                        seen.add(key)
                        yield _Piece(pos, records, chunk=True)
                    trusted, pos = pos, end
                    continue
            elif (
                op in _OPCODES
                and length <= MAX_RECORD_BYTES
                and end <= size
                and not self._known_between(pos, end)
            ):
                try:
                    rec = _read_record(mm, pos, end)
                except (McapError, ValueError, UnicodeDecodeError, EOFError, struct.error):
                    reason = f"damaged record at offset {pos}"
                else:
                    yield _Piece(pos, [rec] if rec is not None else [])
                    trusted, pos = pos, end
                    continue
            else:
                reason = f"damaged record at offset {pos} (opcode {op:#04x}, length {length})"
            # the damage may be the trusted record's length that brought the walk here
            nxt = self._next_chunk(trusted)
            if nxt is None and end > size:
                self.stopped_by = f"the file ends inside the record at offset {pos}"
                return
            if nxt is None:
                self.stopped_by = f"{reason}; no intact chunk after it"
                yield _Piece(pos, damaged=f"{reason}: skipped to the end ({size - pos} B)")
                return
            if nxt < pos:  # the trusted record's length had carried the walk over this chunk
                yield _Piece(
                    trusted,
                    damaged=f"{reason}: the record at offset {trusted} ran over the intact chunk "
                    f"at offset {nxt}; resumed there",
                )
            else:
                yield _Piece(
                    pos, damaged=f"{reason}: skipped {nxt - pos} B to the next intact chunk"
                )
            pos = nxt


def _summary_intact(path: Path) -> bool:
    """The footer's summary CRC matches the summary section (the MCAP spec: CRC32 of the summary
    section and the footer's fields before the CRC); a writer that left it 0 is trusted. A
    damaged summary would name schemas with flipped bytes and chunks where there are none."""
    foot = _RECORD_HEAD + 8 + 8 + 4
    with open(path, "rb") as f:
        size = f.seek(0, 2)
        if size < len(MCAP_MAGIC) * 2 + foot:
            return False
        f.seek(size - len(MCAP_MAGIC) - foot)
        tail = f.read(foot)
        if tail[0] != Opcode.FOOTER:
            return False
        summary_start, _, crc = struct.unpack_from("<QQI", tail, _RECORD_HEAD)
        if crc == 0:
            return True
        if not len(MCAP_MAGIC) <= summary_start <= size - len(MCAP_MAGIC) - foot:
            return False
        f.seek(summary_start)
        return zlib.crc32(f.read(size - len(MCAP_MAGIC) - 4 - summary_start)) == crc


def _summary_records(path: Path) -> tuple[list, list[int]]:
    """(schemas and channels, chunk offsets) of the file's summary section; empty if it has
    none, is unreadable or fails its CRC."""
    if not _summary_intact(path):
        return [], []
    try:
        with open(path, "rb") as f:
            summary = SeekingReader(f, record_size_limit=MAX_RECORD_BYTES).get_summary()
    except (McapError, ValueError, EOFError, OSError, UnicodeDecodeError, struct.error):
        return [], []
    if summary is None:
        return [], []
    records = [*summary.schemas.values(), *summary.channels.values()]
    return records, [c.chunk_start_offset for c in summary.chunk_indexes]


def recover(broken: str | Path, out: str | Path) -> RecoveryResult:
    """Copy every intact, distinct chunk of ``broken`` (and the records outside chunks) into a
    new, finished ``out``, as the module docstring describes; what was damaged, duplicated or
    could not be written is counted in the result. ``out`` must not be ``broken`` under any name
    (same path, hard or symbolic link) and is written without following links (safe_paths)."""
    src, dst = Path(broken), Path(out)
    if not src.is_file():
        raise BagError(f"{src}: no such file")
    if dst.is_dir():
        raise BagError(f"{dst}: is a folder; --out names the .mcap file to write")
    safe_paths.refuse_same_file(dst, [src])
    with open(src, "rb") as f:
        if f.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            raise BagError(f"{src}: not an MCAP file (bad magic)")
        f.seek(-len(MCAP_MAGIC), 2)
        whole = f.read() == MCAP_MAGIC  # its writer finished it
    summary_records, chunk_offsets = _summary_records(src)
    with open(src, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
        header = None
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        for piece in _Walk(mm, src, chunk_offsets).pieces():  # pass 1: who is who
            for rec in piece.records:
                if isinstance(rec, Header) and header is None:
                    header = rec
                elif isinstance(rec, Schema):
                    schemas.setdefault(rec.id, rec)
                elif isinstance(rec, Channel):
                    channels.setdefault(rec.id, rec)
        for rec in summary_records:
            (schemas if isinstance(rec, Schema) else channels).setdefault(rec.id, rec)
        with safe_paths.open_output(dst, "wb") as g:
            r = _write(src, dst, g, mm, chunk_offsets, header, schemas, channels)
    r.complete = r.complete and whole
    if not whole and not r.stopped_by:
        r.stopped_by = "no footer"
    return r


def _write(src, dst, g, mm, chunk_offsets, header, schemas, channels) -> RecoveryResult:
    """Pass 2: the messages, metadata and attachments of every intact piece into ``g``."""
    w = Writer(g, compression=CompressionType.ZSTD)
    w.start(
        profile=header.profile if header else "ros2", library=header.library if header else LIBRARY
    )
    new_schema = {sid: w.register_schema(s.name, s.encoding, s.data) for sid, s in schemas.items()}
    topics: dict[int, TopicInfo] = {}
    for cid, ch in channels.items():
        if ch.schema_id not in new_schema:
            continue
        info = TopicInfo(
            ch.topic,
            schemas[ch.schema_id].name,
            parse_qos(ch.metadata.get("offered_qos_profiles", "")),
            ch.metadata.get("topic_type_hash", ""),
            "",
        )
        info.channel_id = w.register_channel(
            ch.topic, ch.message_encoding, new_schema[ch.schema_id], ch.metadata
        )
        topics[cid] = info
    r = RecoveryResult(src, dst, 0, {}, 0, 0, False, "")
    start_ns, end_ns = None, 0
    walk = _Walk(mm, src, chunk_offsets)
    for piece in walk.pieces():
        if piece.damaged:
            r.damaged.append(piece.damaged)
            continue
        messages = [rec for rec in piece.records if isinstance(rec, Message)]
        if piece.duplicate:
            r.duplicate_chunks += 1
            r.duplicate_messages += len(messages)
            continue
        r.chunks_intact += piece.chunk
        r.intact += len(messages)
        for rec in piece.records:
            if isinstance(rec, Message):
                info = topics.get(rec.channel_id)
                if info is None:
                    r.unknown_channel += 1
                    continue
                if len(rec.data) > MAX_MESSAGE_BYTES:
                    continue
                w.add_message(
                    info.channel_id,
                    log_time=rec.log_time,
                    data=rec.data,
                    publish_time=rec.publish_time,
                    sequence=rec.sequence,
                )
                info.message_count += 1
                start_ns = rec.log_time if start_ns is None else min(start_ns, rec.log_time)
                end_ns = max(end_ns, rec.log_time)
            elif isinstance(rec, Metadata) and rec.name != "rosbag2":
                w.add_metadata(rec.name, rec.metadata)
            elif isinstance(rec, Attachment):
                w.add_attachment(rec.create_time, rec.log_time, rec.name, rec.media_type, rec.data)
    listed = list(topics.values())
    meta = bag_metadata(dst.name, listed, start_ns or 0, end_ns)
    w.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(meta, sort_keys=False)})
    w.finish()
    r.message_count = sum(t.message_count for t in listed)
    r.counts = {t.name: t.message_count for t in listed}
    r.start_ns, r.end_ns = start_ns or 0, end_ns
    r.stopped_by = walk.stopped_by
    r.complete = walk.reached_end and not r.damaged and not r.duplicate_chunks
    return r
