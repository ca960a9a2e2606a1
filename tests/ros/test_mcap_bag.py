"""mcap_bag: rosbag2-style MCAP writing, reading, recovery (no DDS; needs the sourced workspace
for the installed .msg files and generated message classes)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml
from reentry_advisory.bag import mcap_bag as mb
from reentry_advisory.bag.bag_recover import recover
from reentry_advisory.bag.bag_schema import interface_file

from reentry_gms.stability.modes import MODE_NAMES
from tests.ros.harness import ROOT

ADV = "reentry_msgs/msg/StabilityAdvisory"
HQ = "reentry_msgs/msg/HandlingQualities"


def _installed_msg(type_name: str) -> str:
    return interface_file(type_name, ".msg").read_text()


def _advisory(k: int):
    from reentry_advisory.ros.conversions import stamp
    from reentry_msgs.msg import StabilityAdvisory

    m = StabilityAdvisory()
    m.header.stamp = stamp(0.1 * k)
    m.sequence = k
    m.mission_time = 0.1 * k
    m.xi = 10.0 * k
    m.valid = k % 7 != 3
    m.invalid_reason = "" if m.valid else "speed <= 0"
    m.p = 1.5 - 0.01 * k
    m.window_time = np.arange(-30.0, 61.0)
    m.window_p = np.linspace(-1.0, 1.0, 91) + k
    m.window_valid = [True] * 91
    m.window_source = [0] * 30 + [1] + [2] * 60
    m.look_ahead = "plan"
    # as gms_analyzer publishes without a dispersion: never empty float64[] (rmw_fastrtps adds 8
    # junk bytes to such a message; rosbags refuses it as a size mismatch)
    m.window_p_low = m.window_p_high = m.window_level3_probability = [0.0] * 91
    m.window_band_valid = [False] * 91
    if k % 2:  # as with a dispersion: the per-mode look-ahead (fixed float64[5]/bool[5])
        m.has_dispersion, m.dispersion_draws = True, 200
        m.level3_probability_ahead_mode, m.level3_probability_ahead_mode_time = _per_mode(k)
        m.level3_probability_ahead_mode_valid = [True, True, True, k % 3 != 0, True]
    return m


def _per_mode(k: int) -> tuple[list[float], list[float]]:
    """Distinct per-mode probabilities [-] and times [s] of message k (MODE_NAMES order)."""
    return [(k + j) % 11 / 10.0 for j in range(5)], [0.1 * k + 2.0 * j for j in range(5)]


def _hq(k: int):
    from reentry_msgs.msg import HandlingQualities, HqRegion, ModeLevel

    m = HandlingQualities()
    m.sequence = k
    m.mission_time = 0.1 * k
    m.modes = [ModeLevel(name="phugoid", level=3, level3_or_worse=True, reason="zeta < 0")]
    m.overall_level = 3
    m.predicted = [HqRegion(mode="roll", level=4, start_time=1.0, end_time=2.0, predicted=True)]
    m.has_dispersion = True
    m.level3_probability_ahead_mode, m.level3_probability_ahead_mode_time = _per_mode(k + 1)
    m.level3_probability_ahead_mode_valid = [True] * 5
    return m


PER_MODE = (
    "level3_probability_ahead_mode",
    "level3_probability_ahead_mode_time",
    "level3_probability_ahead_mode_valid",
)


def _per_mode_fields(m) -> list[list]:
    return [[x.item() if hasattr(x, "item") else x for x in getattr(m, f)] for f in PER_MODE]


def test_schema_text_is_rosbag2_concatenation_and_hash_matches_rosbags():
    """The schema is the raw .msg (comments kept) + each dependency once, sorted, with rosbag2's
    separator; rosbags, parsing that text independently, computes the installed RIHS01 hash."""
    from rosbags.typesys import Stores, get_typestore
    from rosbags.typesys.msg import get_types_from_msg

    text = mb.message_definition(HQ)
    top = _installed_msg(HQ)
    assert text.startswith(top) and top.lstrip().startswith("#")
    headers = [ln for ln in text.splitlines() if ln.startswith("MSG: ")]
    assert headers == [  # depth first, sorted per level: Header brings its Time
        "MSG: reentry_msgs/HqRegion",
        "MSG: reentry_msgs/ModeLevel",
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
    ]
    sep = "\n" + "=" * 80 + "\nMSG: reentry_msgs/HqRegion\n"
    assert sep + _installed_msg("reentry_msgs/msg/HqRegion") in text
    ts = get_typestore(Stores.ROS2_JAZZY)
    for name in (HQ, ADV, "reentry_msgs/msg/ModalState", "reentry_msgs/msg/TrajectoryPlan"):
        ts.register(get_types_from_msg(mb.message_definition(name), name))
        assert ts.hash_rihs01(name) == mb.type_hash(name)
    for name in (
        "rosgraph_msgs/msg/Clock",
        "diagnostic_msgs/msg/DiagnosticArray",
        "sensor_msgs/msg/NavSatFix",
    ):
        assert ts.hash_rihs01(name) == mb.type_hash(name)


def _write_bag(bag_dir: Path, n: int, **kw) -> list:
    from rclpy.serialization import serialize_message

    w = mb.BagWriter(bag_dir, **kw)
    w.add_topic("/reentry/stability", ADV, [mb.qos(depth=1000)])
    w.add_topic("/reentry/handling_qualities", HQ, [mb.qos(depth=1000)])
    sent = []
    for k in range(n):
        a, h = _advisory(k), _hq(k)
        w.write("/reentry/stability", serialize_message(a), 1_000_000_000 + k * 10_000_000)
        w.write("/reentry/handling_qualities", serialize_message(h), 1_000_000_001 + k * 10_000_000)
        sent.append((a, h))
    w.close()
    return sent


def test_bag_opens_with_mcap_ros2_and_rosbags_with_counts_and_values(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    bag = tmp_path / "bag"
    sent = _write_bag(bag, 200)
    mcap = bag / "bag_0.mcap"

    # reader 1: mcap_ros2 (decodes from the embedded ros2msg schemas)
    with open(mcap, "rb") as f:
        got = list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    adv = [m for _, ch, _, m in got if ch.topic == "/reentry/stability"]
    hq = [m for _, ch, _, m in got if ch.topic == "/reentry/handling_qualities"]
    assert len(adv) == len(hq) == 200
    for (a, h), ra, rh in zip(sent, adv, hq, strict=True):
        assert (ra.sequence, ra.valid, ra.invalid_reason, ra.p) == (
            a.sequence,
            a.valid,
            a.invalid_reason,
            a.p,
        )
        assert list(ra.window_p) == list(a.window_p) and bytes(ra.window_source) == bytes(
            a.window_source
        )
        assert rh.modes[0].reason == "zeta < 0" and rh.predicted[0].level == 4
        assert _per_mode_fields(ra) == _per_mode_fields(a)
        assert _per_mode_fields(rh) == _per_mode_fields(h)

    # reader 2: rosbags on the bag folder (metadata.yaml, hashes checked against the schemas)
    with AnyReader([bag]) as r:
        counts = {c.topic: c.msgcount for c in r.connections}
        assert counts == {"/reentry/stability": 200, "/reentry/handling_qualities": 200}
        conn = {c.topic: c for c in r.connections}
        assert conn["/reentry/stability"].digest == mb.type_hash(ADV)
        assert conn["/reentry/stability"].ext.offered_qos_profiles[0].depth == 1000
        vals = [
            r.deserialize(raw, c.msgtype) for c, _, raw in r.messages([conn["/reentry/stability"]])
        ]
        hq_vals = [
            r.deserialize(raw, c.msgtype)
            for c, _, raw in r.messages([conn["/reentry/handling_qualities"]])
        ]
    assert [v.p for v in vals] == [a.p for a, _ in sent]
    np.testing.assert_array_equal(vals[17].window_p, sent[17][0].window_p)
    for (a, h), ra, rh in zip(sent, vals, hq_vals, strict=True):
        assert _per_mode_fields(ra) == _per_mode_fields(a)
        assert _per_mode_fields(rh) == _per_mode_fields(h)
        assert ra.MODE_NAMES.split() == list(MODE_NAMES) == a.MODE_NAMES.split()

    # reader 3: rclpy on the bag's bytes (the generated classes)
    from rclpy.serialization import deserialize_message
    from reentry_msgs.msg import StabilityAdvisory

    with open(mcap, "rb") as f:
        raws = [m.data for _, ch, m in make_reader(f).iter_messages(topics=["/reentry/stability"])]
    got = [deserialize_message(raw, StabilityAdvisory) for raw in raws]
    assert [_per_mode_fields(g) for g in got] == [_per_mode_fields(a) for a, _ in sent]

    # the rosbag2 metadata record and metadata.yaml agree, and match the summary statistics
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    with open(mcap, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        records = {m.name: m.metadata for m in reader.iter_metadata()}
        stats = reader.get_summary().statistics
        channels = reader.get_summary().channels
    assert header.profile == "ros2"
    assert yaml.safe_load(records["rosbag2"]["serialized_metadata"]) == meta
    assert (
        meta["version"] == 9
        and meta["storage_identifier"] == "mcap"
        and meta["message_count"] == 400
    )
    assert meta["relative_file_paths"] == ["bag_0.mcap"]
    assert stats.message_count == 400
    for ch in channels.values():
        assert ch.message_encoding == "cdr"
        assert ch.metadata["topic_type_hash"].startswith("RIHS01_")
        assert yaml.safe_load(ch.metadata["offered_qos_profiles"])[0]["reliability"] == "reliable"


def _truncate(src: Path, dst: Path, size: int) -> Path:
    with open(src, "rb") as f:
        dst.write_bytes(f.read(size))
    return dst


def test_recover_gets_every_complete_chunk_back(tmp_path):
    """Truncations at many byte offsets: every message of every chunk that ended before the cut
    is recovered, nothing else, and the output opens with both readers."""
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    bag = tmp_path / "bag"
    _write_bag(bag, 300, chunk_size=16 << 10)
    mcap = bag / "bag_0.mcap"
    with open(mcap, "rb") as f:
        chunks = list(make_reader(f).get_summary().chunk_indexes)
    assert len(chunks) > 5
    size = mcap.stat().st_size
    for cut in np.linspace(100, size - 1, 9).astype(int):
        expected = sum(
            _chunk_message_count(mcap, ci)
            for ci in chunks
            if ci.chunk_start_offset + ci.chunk_length <= cut
        )
        broken = _truncate(mcap, tmp_path / f"cut{cut}.mcap", int(cut))
        out = tmp_path / f"fixed{cut}.mcap"
        r = recover(broken, out)
        assert not r.complete
        assert r.message_count == expected, (cut, r)
        with AnyReader([out]) as ar:
            assert sum(c.msgcount for c in ar.connections) == expected
    # a complete file is copied whole
    r = recover(mcap, tmp_path / "whole.mcap")
    assert r.complete and r.message_count == 600


def _chunk_message_count(path: Path, ci) -> int:
    from mcap.records import Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk

    with open(path, "rb") as f:
        f.seek(ci.chunk_start_offset)
        rec = next(iter(StreamReader(f, skip_magic=True, emit_chunks=True).records))
    assert isinstance(rec, Chunk)
    return sum(isinstance(x, Message) for x in breakup_chunk(rec))


def test_open_bag_rejects_missing_non_mcap_and_truncated(tmp_path):
    bag = tmp_path / "bag"
    _write_bag(bag, 50)
    with pytest.raises(mb.BagError, match="no such file"):
        mb.open_bag(tmp_path / "missing.mcap")
    junk = tmp_path / "junk.mcap"
    junk.write_text("t,xi\n0,0\n")
    with pytest.raises(mb.BagError, match="not an MCAP file"):
        mb.open_bag(junk)
    cut = _truncate(
        bag / "bag_0.mcap", tmp_path / "cut.mcap", (bag / "bag_0.mcap").stat().st_size // 2
    )
    with pytest.raises(mb.BagError, match="truncated MCAP.*mcap recover"):
        mb.open_bag(cut)
    assert mb.open_bag(bag).counts == {"/reentry/stability": 50, "/reentry/handling_qualities": 50}


CLI = [str(ROOT / "bin" / "reentry-advisory")]


# recover accepts truncated files (that is its job, tested above), so that pair is not here.
@pytest.mark.parametrize(
    ("command", "kind"),
    [
        ("replay", "missing"),
        ("replay", "truncated"),
        ("replay", "not_mcap"),
        ("recover", "missing"),
        ("recover", "not_mcap"),
    ],
)
def test_cli_bad_recording_is_one_line_and_exit_2(tmp_path, command, kind):
    bag = tmp_path / "bag"
    _write_bag(bag, 20)
    path = {
        "missing": tmp_path / "nope.mcap",
        "truncated": _truncate(bag / "bag_0.mcap", tmp_path / "cut.mcap", 7),
        "not_mcap": shutil.copy(ROOT / "pyproject.toml", tmp_path / "x.mcap"),
    }[kind]
    args = (
        ["replay", str(path)]
        if command == "replay"
        else ["mcap", "recover", str(path), "--out", str(tmp_path / "o.mcap")]
    )
    p = subprocess.run(CLI + args, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and str(path) in lines[0] and "error" in lines[0].lower(), p.stderr
    assert "Traceback" not in p.stderr


def test_cli_recover_and_info(tmp_path):
    bag = tmp_path / "bag"
    _write_bag(bag, 100, chunk_size=8 << 10)
    mcap = bag / "bag_0.mcap"
    broken = _truncate(mcap, tmp_path / "broken.mcap", int(mcap.stat().st_size * 0.6))
    p = subprocess.run(
        CLI + ["mcap", "recover", str(broken), "--out", str(tmp_path / "fixed.mcap")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 0, p.stderr
    assert "truncated" in p.stdout and "recovered" in p.stdout
    p = subprocess.run(
        CLI + ["mcap", "info", str(tmp_path / "fixed.mcap")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 0 and "/reentry/stability" in p.stdout, p.stderr


def test_a_bag_written_with_lz4_is_read_and_replayed(tmp_path):
    """BagWriter offers lz4 (mcap_recorder's compression: lz4): the project's own reader, which
    the replay and recover use, reads it back (it refused lz4 chunks before), bounded like zstd."""
    from rclpy.serialization import deserialize_message
    from reentry_msgs.msg import StabilityAdvisory

    bag = tmp_path / "bag"
    sent = _write_bag(bag, 120, compression="lz4", chunk_size=4096)
    with open(bag / "bag_0.mcap", "rb") as f:
        chunks = [r for r in mb.iter_records(f, "bag") if type(r).__name__ == "Message"]
    assert len(chunks) == 240  # every record of every lz4 chunk, CRCs checked
    opened = mb.open_bag(bag)
    assert opened.counts == {"/reentry/stability": 120, "/reentry/handling_qualities": 120}
    got = [deserialize_message(m.data, StabilityAdvisory)
           for m in opened.messages(["/reentry/stability"])]  # fmt: skip
    assert [g.p for g in got] == [a.p for a, _ in sent]


def test_an_lz4_chunk_that_inflates_beyond_its_stated_size_is_refused(tmp_path):
    """An lz4 chunk whose data decompress to more than its uncompressed_size says: one BagError
    naming the chunk, the decompression stopped at the stated size."""
    import lz4.frame
    from mcap.records import Chunk

    big = lz4.frame.compress(b"\0" * (1 << 20))
    chunk = Chunk(compression="lz4", data=big, message_start_time=0, message_end_time=0,
                  uncompressed_crc=0, uncompressed_size=1000)  # fmt: skip
    with pytest.raises(mb.BagError, match="chunk 1"):
        mb._chunk_records(chunk, "bag: chunk 1")


@pytest.mark.parametrize("dispersion", [False, True], ids=["no-dispersion", "dispersion"])
def test_the_nodes_advisories_serialized_by_rclpy_have_the_exact_cdr_length(dispersion):
    """rclpy's serialize_message sizes its buffer with rosidl_typesupport_fastrtps' estimate,
    which counts the element alignment of an empty float64[] that Fast CDR does not write: a
    message whose trailing float64[] is empty ends in uninitialised bytes and rosbags refuses
    it (the per-mode string[]/float64[] fields tried before did). StabilityAdvisory and
    HandlingQualities as the nodes build them (conversions), for a rejected state, with and
    without a dispersion, are exactly as long as rosbags' own serialization and read the same."""
    import array

    from rclpy.serialization import deserialize_message, serialize_message
    from reentry_advisory.ros import conversions
    from reentry_msgs.msg import FlightState, HandlingQualities, ModalState, StabilityAdvisory
    from rosbags.typesys import Stores, get_typestore
    from rosbags.typesys.msg import get_types_from_msg

    from reentry_gms.advisory.dispersion_band import ModePeaks
    from reentry_gms.advisory.hq_regions import RegionTracker
    from reentry_gms.advisory.window import Bars

    ts = get_typestore(Stores.ROS2_JAZZY)
    for name in (ADV, HQ):
        ts.register(get_types_from_msg(mb.message_definition(name), name))
    n = 91
    state = FlightState(mission_time=812.5, sequence=7, run_id="r", plan_digest="d" * 64)
    bars = Bars(np.zeros(n), np.zeros(n, bool), np.zeros(n, np.uint8), 0.0, 0.0)
    peaks = ModePeaks.from_peaks({"phugoid": (0.25, 840.0), "roll": (1.0, 812.5)})
    band = conversions.BandAtBars(
        8, np.zeros(n), np.zeros(n), np.zeros(n, bool), np.zeros(n), 1.0, 812.5, peaks
    )
    adv = conversions.stability_advisory_msg(
        state, None, "speed <= 0", "plan", array.array("d", np.arange(-30.0, 61.0)), bars,
        band if dispersion else None,
    )  # fmt: skip
    hq = conversions.handling_qualities_msg(
        ModalState(mission_time=812.5), [], 0, RegionTracker("overall", 1.0), None,
        (8, 1.0, 812.5, peaks) if dispersion else None,
    )  # fmt: skip
    for msg, cls, name in ((adv, StabilityAdvisory, ADV), (hq, HandlingQualities, HQ)):
        raw = serialize_message(msg)
        got = ts.deserialize_cdr(raw, name)
        assert len(ts.serialize_cdr(got, name)) == len(raw), name
        assert _per_mode_fields(got) == _per_mode_fields(deserialize_message(raw, cls))
        want = peaks if dispersion else ModePeaks.from_peaks({})
        assert _per_mode_fields(got) == [a.tolist() for a in (want.prob, want.time, want.valid)]
