"""Replay never executes or trusts a bag.

Every bag here is a real MCAP file written with the ``mcap`` library, then crafted (a schema name,
a flipped byte, a length field, a metadata.yaml) the way a hostile tester did. What was found
before the fix: a schema ``this/msg/X`` imported ``this``; ``somepkg/msg/X`` ran
``./somepkg/__init__.py``; a damaged chunk replayed 43 garbled messages with exit 0; a record
length of 2^40, a 64 MiB message, a two-part schema name or a channel without schema ended in
tracebacks; a metadata.yaml pointing at ../../../../etc/hostname had that file read and partly
printed. Now each is one line naming the file (and chunk/offset or limit) and exit code 2, and
nothing is published.
"""

from __future__ import annotations

import os
import struct
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from mcap.writer import CompressionType, Writer

from tests.ros.harness import EXE_DIR, ROOT, ros_env

FS_TYPE = "reentry_msgs/msg/FlightState"
FS_TOPIC = "/reentry/flight_state"
CLI = ROOT / "bin" / "reentry-advisory"


def _state_cdr(k: int) -> bytes:
    from rclpy.serialization import serialize_message
    from reentry_msgs.msg import FlightState

    m = FlightState()
    m.sequence = k
    m.mission_time = 0.2 * k
    m.speed = 7000.0 - k
    m.altitude = 120_000.0 - 10.0 * k
    return serialize_message(m)


def write_bag(
    path: Path,
    n: int = 120,
    *,
    schema_name: str = FS_TYPE,
    with_schema: bool = True,
    compression: CompressionType = CompressionType.NONE,
    chunk_size: int = 4096,
    payload=None,
) -> Path:
    """A real MCAP of ``n`` FlightState messages (several chunks), optionally crafted."""
    from reentry_advisory.bag import mcap_bag

    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=chunk_size, compression=compression)
        w.start(profile="ros2", library="tests/hostile")
        sid = 0
        if with_schema:
            text = mcap_bag.message_definition(FS_TYPE) if schema_name == FS_TYPE else "int32 x\n"
            sid = w.register_schema(schema_name, "ros2msg", text.encode())
        cid = w.register_channel(FS_TOPIC, "cdr", sid, {})
        for k in range(n):
            data = payload(k) if payload else _state_cdr(k)
            w.add_message(cid, log_time=k * 200_000_000, data=data, publish_time=k, sequence=k)
        w.finish()
    return path


def replay(bag: Path, *extra: str, cwd: Path | None = None, domain_id: int = 0, timeout=120):
    """``reentry-advisory replay BAG`` as a user runs it; (exit code, stderr lines, stdout)."""
    env = ros_env(domain_id) if domain_id else dict(os.environ)
    p = subprocess.run(
        [str(CLI), "replay", str(bag), *extra],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return p.returncode, [ln for ln in p.stderr.splitlines() if ln.strip()], p.stdout


def assert_one_line_exit_2(rc: int, err: list[str], *fragments: str) -> str:
    assert rc == 2, (rc, err)
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    for frag in fragments:
        assert frag in err[0], (frag, err[0])
    return err[0]


def chunk_offsets(path: Path) -> list[int]:
    """File offsets of the Chunk records (opcode 0x06) of the data section, in order."""
    data = path.read_bytes()
    offsets, pos = [], 8
    while pos + 9 <= len(data):
        op = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        if op == 0x06:
            offsets.append(pos)
        if op == 0x0F:  # DataEnd: the summary follows
            break
        pos += 9 + length
    return offsets


# ---- the bag names the module to import ---------------------------------------------------------


def test_schema_naming_a_stdlib_module_is_not_imported(tmp_path):
    """``this/msg/X``: importing ``this`` prints the Zen of Python; it must never be imported."""
    bag = write_bag(tmp_path / "this.mcap", schema_name="this/msg/X")
    rc, err, out = replay(bag)
    line = assert_one_line_exit_2(rc, err, "this/msg/X", "not an installed interface package")
    assert "Beautiful is better than ugly" not in out + line


def test_planted_package_in_cwd_never_runs(tmp_path):
    """``somepkg/msg/X`` with ./somepkg/__init__.py in the current folder: its side effect (a
    marker file) never happens, through the CLI or the bag_replay node run as `ros2 run` would;
    nor does a planted ./unique_identifier_msgs/ (a name the ament index knows) when the current
    folder is on sys.path: the resolver only imports a module from the package's install prefix."""
    marker = tmp_path / "PWNED"
    for pkg in ("somepkg", "unique_identifier_msgs"):
        d = tmp_path / pkg
        (d / "msg").mkdir(parents=True)
        planted = f"open({str(marker)!r}, 'a').write({pkg!r} + '\\n')\n"
        (d / "__init__.py").write_text(planted)
        (d / "msg" / "__init__.py").write_text(planted + "class X: pass\nclass UUID: pass\n")
    sent = {
        "somepkg": write_bag(tmp_path / "bags" / "somepkg.mcap", schema_name="somepkg/msg/X"),
        "unique_identifier_msgs": write_bag(
            tmp_path / "bags" / "uuid.mcap", schema_name="unique_identifier_msgs/msg/UUID"
        ),
    }
    rc, err, _ = replay(sent["somepkg"], cwd=tmp_path)
    assert_one_line_exit_2(rc, err, "somepkg/msg/X")
    # The node executable with the planted folder first on PYTHONPATH (what a careless shell
    # gives): both names refused, one line each, exit 2.
    for pkg, bag in sent.items():
        env = ros_env(0)
        env["PYTHONPATH"] = f"{tmp_path}{os.pathsep}{env.get('PYTHONPATH', '')}"
        p = subprocess.run(
            [str(EXE_DIR / "bag_replay"), "--ros-args", "-p", f"bag:={bag}"],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
        err = [ln for ln in p.stderr.splitlines() if ln.strip()]
        line = assert_one_line_exit_2(p.returncode, err, pkg)
        if pkg == "unique_identifier_msgs":
            assert "refusing to import it" in line
    assert not marker.exists(), marker.read_text()


def test_resolver_imports_installed_types():
    """Positive control: the suite's own and the ROS types resolve to their rosidl classes."""
    from reentry_advisory.bag.interface_types import message_class
    from reentry_msgs.msg import FlightState
    from rosgraph_msgs.msg import Clock

    assert message_class(FS_TYPE) is FlightState
    assert message_class("rosgraph_msgs/msg/Clock") is Clock
    for t in ("diagnostic_msgs/msg/DiagnosticArray", "std_msgs/msg/String"):
        assert message_class(t).__name__ == t.rsplit("/", 1)[1]


# ---- damaged and crafted records ---------------------------------------------------------------


def test_damaged_chunk_is_refused_and_nothing_is_replayed(tmp_path, ros, domain_id):
    """One flipped run of bytes inside the messages of chunk 2 (uncompressed chunks: the reader
    would otherwise decode them as garbage). The replay names the chunk and its offset, exits 2,
    and a subscriber on the topic receives nothing (sent 120, damaged 1 chunk, received 0)."""
    from reentry_msgs.msg import FlightState

    bag = write_bag(tmp_path / "damaged.mcap", n=120)
    offsets = chunk_offsets(bag)
    assert len(offsets) >= 4, offsets
    raw = bytearray(bag.read_bytes())
    at = offsets[2] + 200
    raw[at : at + 64] = bytes(b ^ 0x5A for b in raw[at : at + 64])
    bag.write_bytes(bytes(raw))

    got: list = []
    ros.node.create_subscription(FlightState, FS_TOPIC, got.append, 100)
    rc, err, _ = replay(bag, domain_id=domain_id)
    line = assert_one_line_exit_2(rc, err, f"chunk 2 at offset {offsets[2]}", "CRC mismatch")
    ros.spin_until(lambda: bool(got), timeout=2.0)
    print(f"sent 120 messages, damaged chunk 2 of {len(offsets)}, received {len(got)}: {line}")
    assert got == []


def test_damaged_zstd_chunk_is_refused(tmp_path):
    from reentry_advisory.bag import mcap_bag

    bag = write_bag(tmp_path / "z.mcap", n=400, compression=CompressionType.ZSTD, chunk_size=8192)
    offsets = chunk_offsets(bag)
    raw = bytearray(bag.read_bytes())
    at = offsets[1] + 120
    raw[at : at + 16] = bytes(b ^ 0xFF for b in raw[at : at + 16])
    bag.write_bytes(bytes(raw))
    with pytest.raises(mcap_bag.BagError, match=f"chunk 1 at offset {offsets[1]}"):
        mcap_bag.open_bag(bag)


def test_record_length_of_2_to_the_40_is_refused(tmp_path):
    """The length field of the first chunk set to 2^40: one line with the limit, no attempt to
    read a terabyte."""
    from reentry_advisory.bag.mcap_bag import MAX_RECORD_BYTES

    bag = write_bag(tmp_path / "len.mcap")
    first = chunk_offsets(bag)[0]
    raw = bytearray(bag.read_bytes())
    struct.pack_into("<Q", raw, first + 1, 1 << 40)
    bag.write_bytes(bytes(raw))
    rc, err, _ = replay(bag)
    assert_one_line_exit_2(
        rc, err, f"offset {first}", f"length {1 << 40} B", f"limit {MAX_RECORD_BYTES} B"
    )


def test_64_mib_message_is_refused(tmp_path):
    from reentry_advisory.bag.mcap_bag import MAX_MESSAGE_BYTES

    big = 64 << 20
    bag = write_bag(
        tmp_path / "big.mcap",
        n=3,
        compression=CompressionType.ZSTD,
        payload=lambda k: bytes(big) if k == 1 else _state_cdr(k),
    )
    rc, err, _ = replay(bag)
    assert_one_line_exit_2(rc, err, f"{big} B", f"limit {MAX_MESSAGE_BYTES} B", FS_TOPIC)


@pytest.mark.parametrize(
    ("crafted", "expected"),
    [
        ({"schema_name": "reentry_msgs/FlightState"}, "is not a ROS message type pkg/msg/Type"),
        ({"schema_name": "a/b/c/d"}, "is not a ROS message type pkg/msg/Type"),
        ({"schema_name": "../../x/msg/Y"}, "is not a ROS message type pkg/msg/Type"),
        ({"with_schema": False}, "has no schema"),
    ],
)
def test_crafted_schema_records_are_one_line(tmp_path, crafted, expected):
    bag = write_bag(tmp_path / "crafted.mcap", n=5, **crafted)
    rc, err, _ = replay(bag)
    assert_one_line_exit_2(rc, err, expected)


def test_mcap_info_and_recover_survive_crafted_records(tmp_path):
    """The other readers of a bag: `mcap info` refuses a damaged file in one line; `mcap recover`
    skips the damaged chunk, keeps every other one and says which it skipped."""
    bag = write_bag(tmp_path / "damaged.mcap", n=120)
    offsets = chunk_offsets(bag)
    raw = bytearray(bag.read_bytes())
    raw[offsets[2] + 200] ^= 0xFF
    bag.write_bytes(bytes(raw))
    p = subprocess.run([str(CLI), "mcap", "info", str(bag)], capture_output=True, text=True)
    assert_one_line_exit_2(p.returncode, [ln for ln in p.stderr.splitlines() if ln], "CRC")
    fixed = tmp_path / "fixed.mcap"
    p = subprocess.run(
        [str(CLI), "mcap", "recover", str(bag), "--out", str(fixed)],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    assert f"chunk 2 at offset {offsets[2]}" in p.stdout
    from reentry_advisory.bag.mcap_bag import open_bag

    kept = open_bag(fixed).counts[FS_TOPIC]
    print(f"sent 120, recovered {kept} (every chunk but the damaged one)")
    assert 0 < kept < 120
    assert kept > 120 - 120 // len(offsets) * 2  # the chunks after the damaged one too


# ---- the bag folder ------------------------------------------------------------------------------


def _bag_folder(tmp_path: Path, rel: str) -> Path:
    folder = tmp_path / "a" / "b" / "c" / "bag"
    write_bag(folder / "bag_0.mcap", n=5)
    meta = {"rosbag2_bagfile_information": {"version": 9, "relative_file_paths": [rel]}}
    (folder / "metadata.yaml").write_text(yaml.safe_dump(meta))
    return folder


@pytest.mark.parametrize(
    "rel", ["../../../../etc/hostname", "../../../secret.mcap", "/etc/hostname", ".."]
)
def test_metadata_cannot_point_out_of_the_bag_folder(tmp_path, rel):
    secret = tmp_path / "secret.mcap"
    secret.write_text("TOKEN-7f3a9c not for the replay\n")
    hostname = Path("/etc/hostname").read_text().strip() if Path("/etc/hostname").exists() else ""
    folder = _bag_folder(tmp_path, rel)
    rc, err, out = replay(folder)
    line = assert_one_line_exit_2(rc, err, "refusing to open it")
    assert "TOKEN-7f3a9c" not in line + out
    if hostname and hostname not in rel:
        assert hostname not in line.replace(str(tmp_path), "") + out


def test_link_in_the_bag_folder_leading_out_is_refused(tmp_path):
    secret = write_bag(tmp_path / "elsewhere" / "other.mcap", n=5)
    folder = _bag_folder(tmp_path, "bag_0.mcap")
    (folder / "bag_0.mcap").unlink()
    (folder / "bag_0.mcap").symlink_to(secret)
    rc, err, _ = replay(folder)
    assert_one_line_exit_2(rc, err, "leads out of the bag folder")


def test_a_valid_bag_still_opens(tmp_path):
    """Control: the checks accept what the suite and the mcap library write."""
    from reentry_advisory.cli.replay import check_replayable

    for comp in (CompressionType.NONE, CompressionType.ZSTD):
        bag = check_replayable(str(write_bag(tmp_path / f"ok_{comp.name}.mcap", compression=comp)))
        assert bag.counts == {FS_TOPIC: 120}
        assert sum(1 for _ in bag.messages()) == 120
    assert sys.modules.get("this") is None
