"""``mcap recover``: every record of every complete chunk of a truncated bag file, copied into a
new, finished one, with a fresh rosbag2 metadata record."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml
from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema
from mcap.writer import CompressionType, Writer
from rosbags.rosbag2.metadata import parse_qos

from reentry_advisory.mcap_bag import (
    LIBRARY,
    MAX_MESSAGE_BYTES,
    MCAP_MAGIC,
    BagError,
    TopicInfo,
    bag_metadata,
    iter_records,
)
from reentry_gms.io import safe_paths


@dataclass
class RecoveryResult:
    source: Path
    out: Path
    message_count: int
    counts: dict[str, int]
    start_ns: int
    end_ns: int
    complete: bool  # the source had its footer (nothing was lost)
    stopped_by: str  # why streaming stopped ("" if at the footer)


def recover(broken: str | Path, out: str | Path) -> RecoveryResult:
    """Copy every record of every complete chunk of ``broken`` into a new, finished ``out``.

    The chunk in progress when the writer died (and anything after a corrupt record: a CRC
    mismatch, a record over the size limits) is lost; everything before it is kept, in file order,
    with its schemas, channels and metadata. A new rosbag2 metadata record is written for what was
    recovered. ``out`` must not be ``broken`` under any name (same path, hard or symbolic link)
    and is written without following links (reentry_gms.io.safe_paths)."""
    src, dst = Path(broken), Path(out)
    if not src.is_file():
        raise BagError(f"{src}: no such file")
    if dst.is_dir():
        raise BagError(f"{dst}: is a folder; --out names the .mcap file to write")
    safe_paths.refuse_same_file(dst, [src])
    with open(src, "rb") as f:
        if f.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            raise BagError(f"{src}: not an MCAP file (bad magic)")
    schemas: dict[int, int] = {}  # old schema id -> new
    schema_names: dict[int, str] = {}
    channels: dict[int, TopicInfo] = {}
    complete, stopped_by = False, ""
    start_ns, end_ns = None, 0
    with open(src, "rb") as f, safe_paths.open_output(dst, "wb") as g:
        w = Writer(g, compression=CompressionType.ZSTD)
        started = False
        try:
            for rec in iter_records(f, src):
                if isinstance(rec, Header):
                    w.start(profile=rec.profile, library=rec.library)
                    started = True
                    continue
                if not started:
                    w.start(profile="ros2", library=LIBRARY)
                    started = True
                if isinstance(rec, Schema):
                    if rec.id not in schemas:
                        schemas[rec.id] = w.register_schema(rec.name, rec.encoding, rec.data)
                        schema_names[rec.id] = rec.name
                elif isinstance(rec, Channel):
                    if rec.id not in channels and rec.schema_id in schemas:
                        info = TopicInfo(
                            rec.topic,
                            schema_names[rec.schema_id],
                            parse_qos(rec.metadata.get("offered_qos_profiles", "")),
                            rec.metadata.get("topic_type_hash", ""),
                            "",
                        )
                        info.channel_id = w.register_channel(
                            rec.topic, rec.message_encoding, schemas[rec.schema_id], rec.metadata
                        )
                        channels[rec.id] = info
                elif isinstance(rec, Message):
                    info = channels.get(rec.channel_id)
                    if info is None or len(rec.data) > MAX_MESSAGE_BYTES:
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
                    w.add_attachment(
                        rec.create_time, rec.log_time, rec.name, rec.media_type, rec.data
                    )
            complete = True
        except BagError as exc:  # EndOfFile, CRC error, over a limit, garbage: the tail is lost
            stopped_by = str(exc).removeprefix(f"{src}: ")
        if not started:
            w.start(profile="ros2", library=LIBRARY)
        topics = list(channels.values())
        meta = bag_metadata(dst.name, topics, start_ns or 0, end_ns)
        w.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(meta, sort_keys=False)})
        w.finish()
    return RecoveryResult(
        src,
        dst,
        sum(t.message_count for t in topics),
        {t.name: t.message_count for t in topics},
        start_ns or 0,
        end_ns,
        complete,
        stopped_by,
    )
