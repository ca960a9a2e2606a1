"""Output paths. What was found: symlinks inside ``--out`` were followed (5 of 5
planted links overwrote their targets outside ``--out``); ``mcap recover --out`` onto a hard link
of its input destroyed the input.

Each test plants links the way a hostile tester did (real files, real links), runs the writer,
and counts what was planted, refused and changed. Outside targets hold a token; after the run
every one still holds it, byte for byte.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from reentry_gms.io import safe_paths
from tests.ros.harness import EXE_DIR, ROOT, ros_env

TOKEN = "TARGET-OUTSIDE-OUT keep me\n"
CLI = ROOT / "bin" / "reentry-advisory"


def _targets(tmp_path: Path, n: int) -> list[Path]:
    outside = tmp_path / "outside"
    outside.mkdir(exist_ok=True)
    files = []
    for k in range(n):
        f = outside / f"target_{k}"
        f.write_text(TOKEN)
        files.append(f)
    return files


def _untouched(targets: list[Path]) -> int:
    return sum(1 for t in targets if t.read_text() == TOKEN)


def _one_line(p: subprocess.CompletedProcess) -> str:
    err = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


# ---- the helper itself ---------------------------------------------------------------------------


def test_safe_paths_refuses_links_and_writes_plain_files(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (t_file, t_dir_file, t_hard, t_tmp) = _targets(tmp_path, 4)
    (out / "file.json").symlink_to(t_file)  # final component a symlink
    (out / "sub").symlink_to(t_dir_file.parent)  # a folder on the way a symlink
    os.link(t_hard, out / "hard.csv")  # a hard link to a file outside
    (out / f".atomic.json.tmp{os.getpid()}").symlink_to(t_tmp)  # the temporary name, planted
    planted = 4
    attempts = [
        lambda: safe_paths.write_text(out / "file.json", "x", root=out),
        lambda: safe_paths.open_output(out / "sub" / "target_1", "w", root=out),
        lambda: safe_paths.open_output(out / "hard.csv", "w", root=out),
        lambda: safe_paths.write_text(out / "atomic.json", "x", root=out),
        lambda: safe_paths.check_output(out / "file.json", root=out),
        lambda: safe_paths.make_dirs(out / "sub" / "deeper", root=out),
    ]
    refused = 0
    for attempt in attempts:
        with pytest.raises(safe_paths.UnsafeOutputError):
            attempt()
        refused += 1
    targets = [t_file, t_dir_file, t_hard, t_tmp]
    print(f"planted {planted} links, {refused} of {len(attempts)} writes refused, "
          f"{_untouched(targets)} of {len(targets)} targets unchanged")  # fmt: skip
    assert _untouched(targets) == len(targets)
    # Plain files: created, overwritten (a fresh inode), folders made on the way.
    p = safe_paths.write_text(out / "a" / "b" / "plain.json", "one", root=out)
    with safe_paths.open_output(p, "w", root=out) as f:
        f.write("two")
    assert p.read_text() == "two" and p.stat().st_nlink == 1
    with safe_paths.open_output(out / "bin.dat", "wb") as f:
        f.write(b"\x00\x01")
    assert (out / "bin.dat").read_bytes() == b"\x00\x01"
    # --out itself may be a link the user chose.
    user_link = tmp_path / "mine"
    user_link.symlink_to(out)
    safe_paths.write_text(user_link / "ok.txt", "fine", root=user_link)
    assert (out / "ok.txt").read_text() == "fine"


def test_refuse_same_file_compares_device_and_inode(tmp_path):
    src = tmp_path / "input.mcap"
    src.write_bytes(b"input")
    os.link(src, tmp_path / "hard.mcap")
    (tmp_path / "sym.mcap").symlink_to(src)
    for name in ("input.mcap", "hard.mcap", "sym.mcap"):
        with pytest.raises(safe_paths.UnsafeOutputError, match="is the input"):
            safe_paths.refuse_same_file(tmp_path / name, [src])
    safe_paths.refuse_same_file(tmp_path / "other.mcap", [src])  # no error
    assert src.read_bytes() == b"input"


# ---- the suite's writers -------------------------------------------------------------------------


def test_analyze_refuses_planted_links(tmp_path, synthetic_trajectory_csv):
    out = tmp_path / "out"
    out.mkdir()
    targets = _targets(tmp_path, 2)
    (out / "stability.csv").symlink_to(targets[0])
    (out / "summary.json").symlink_to(targets[1])
    p = subprocess.run(
        [sys.executable, "-P", "-m", "reentry_gms.cli", "analyze", str(synthetic_trajectory_csv),
         "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    line = _one_line(p)
    assert "is a symbolic link" in line and "stability.csv" in line
    assert _untouched(targets) == 2
    # The input itself as an output (a hard link of the trajectory named stability.csv).
    (out / "stability.csv").unlink()
    os.link(synthetic_trajectory_csv, out / "stability.csv")
    before = synthetic_trajectory_csv.read_bytes()
    p = subprocess.run(
        [sys.executable, "-P", "-m", "reentry_gms.cli", "analyze", str(synthetic_trajectory_csv),
         "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert "is the input" in _one_line(p)
    assert synthetic_trajectory_csv.read_bytes() == before


def test_recover_onto_a_link_of_its_input_keeps_the_input(tmp_path):
    """`mcap recover BROKEN --out X` with X the input itself, a hard link or a symlink of it:
    refused in one line, the input byte for byte as before (it used to be destroyed)."""
    from tests.hostile.test_replay_input import write_bag

    src = write_bag(tmp_path / "in.mcap", n=50)
    before = src.read_bytes()
    os.link(src, tmp_path / "hard.mcap")
    (tmp_path / "sym.mcap").symlink_to(src)
    refused = 0
    for out in ("in.mcap", "hard.mcap", "sym.mcap"):
        p = subprocess.run(
            [str(CLI), "mcap", "recover", str(src), "--out", str(tmp_path / out)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert "is the input" in _one_line(p)
        refused += 1
        assert src.read_bytes() == before
    # A symlink to some other file outside: refused as a link, that file unchanged.
    (target,) = _targets(tmp_path, 1)
    (tmp_path / "fixed.mcap").symlink_to(target)
    p = subprocess.run(
        [str(CLI), "mcap", "recover", str(src), "--out", str(tmp_path / "fixed.mcap")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert "is a symbolic link" in _one_line(p)
    print(f"recover: 4 unsafe --out refused, input intact ({len(before)} B), target intact")
    assert _untouched([target]) == 1


def test_bag_writer_and_node_summary_refuse_planted_links(tmp_path):
    from reentry_advisory.bag import mcap_bag
    from reentry_advisory.ros.diagnostics import write_json

    targets = _targets(tmp_path, 3)
    bag = tmp_path / "out" / "bag"
    bag.mkdir(parents=True)
    (bag / "bag_0.mcap").symlink_to(targets[0])
    with pytest.raises(safe_paths.UnsafeOutputError, match="symbolic link"):
        mcap_bag.BagWriter(bag)
    (bag / "bag_0.mcap").unlink()
    w = mcap_bag.BagWriter(bag)
    w.add_topic("/clock", "rosgraph_msgs/msg/Clock", [mcap_bag.qos(depth=10)])
    (bag / "metadata.yaml").symlink_to(targets[1])  # planted while recording
    with pytest.raises(safe_paths.UnsafeOutputError, match="metadata.yaml"):
        w.close()
    (tmp_path / "out" / "hq_summary.json").symlink_to(targets[2])
    with pytest.raises(safe_paths.UnsafeOutputError):
        write_json(tmp_path / "out" / "hq_summary.json", {"a": 1})
    assert _untouched(targets) == 3


def test_rerun_review_refuses_a_planted_rrd_link(tmp_path):
    from reentry_gms.review.recording import ReviewRecording

    (target,) = _targets(tmp_path, 1)
    rrd = tmp_path / "out" / "reentry_advisory.rrd"
    rrd.parent.mkdir()
    rrd.symlink_to(target)
    with pytest.raises(safe_paths.UnsafeOutputError, match="symbolic link"):
        ReviewRecording(rrd)
    assert _untouched([target]) == 1


def test_mcap_recorder_node_reports_a_planted_link_and_keeps_running(tmp_path, domain_id):
    """The recorder as the launcher starts it: the bag file planted as a link. It logs the
    refusal ("not recording"), keeps running, and the target is unchanged."""
    from tests.ros.harness import NodeProcess

    (target,) = _targets(tmp_path, 1)
    bag = tmp_path / "out" / "bag"
    bag.mkdir(parents=True)
    (bag / "bag_0.mcap").symlink_to(target)
    rec = NodeProcess("mcap_recorder", "-p", f"output_path:={bag}", domain_id=domain_id)
    try:
        line = rec.wait_for_line(lambda ln: "not recording" in ln, timeout=60)
        assert rec.proc.poll() is None
    finally:
        rec.stop()
    assert "symbolic link" in rec.output, rec.output
    print(f"mcap_recorder: {line}")
    assert _untouched([target]) == 1


def test_launch_refuses_planted_links_before_any_node_starts(tmp_path):
    """`reentry-advisory launch --out DIR` with the log folder, the bag folder, the .rrd and the
    summary planted as links: one line, exit 2, no node started, every target unchanged."""
    targets = _targets(tmp_path, 4)
    outside_dir = tmp_path / "outside_dir"
    outside_dir.mkdir()
    plants = {
        "logs": outside_dir,
        "reentry_advisory": outside_dir,
        "reentry_advisory.rrd": targets[0],
        "hq_summary.json": targets[1],
    }
    refused = 0
    for name, target in plants.items():
        out = tmp_path / f"out_{name}"
        out.mkdir()
        (out / name).symlink_to(target)
        p = subprocess.run(
            [str(CLI), "launch", "--out", str(out), "--end-time", "1"],
            capture_output=True,
            text=True,
            timeout=120,
            env=ros_env(0),
        )
        line = _one_line(p)
        assert "is a symbolic link" in line and name in line, line
        refused += 1
    print(f"launch: planted {len(plants)} links, refused {refused}, "
          f"{_untouched(targets)} of {len(targets)} targets unchanged, "
          f"{len(list(outside_dir.iterdir()))} files written into the linked folder")  # fmt: skip
    assert refused == len(plants)
    assert _untouched(targets) == len(targets)
    assert list(outside_dir.iterdir()) == []


def test_render_refuses_its_input_and_planted_links(tmp_path):
    import rerun as rr

    rrd = tmp_path / "review.rrd"
    rec = rr.RecordingStream("hostile", recording_id="hostile")
    rec.save(rrd)
    rec.log("x", rr.Scalars(1.0))
    rec.flush()
    rec.disconnect()
    before = rrd.read_bytes()
    (target,) = _targets(tmp_path, 1)
    (tmp_path / "shot.png").symlink_to(target)
    for out, expected in ((rrd, "is the input"), (tmp_path / "shot.png", "symbolic link")):
        p = subprocess.run(
            [str(CLI), "render", str(rrd), "--out", str(out)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert expected in _one_line(p)
    assert rrd.read_bytes() == before and _untouched([target]) == 1
    assert EXE_DIR.is_dir()
