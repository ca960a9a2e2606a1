"""`--out` that cannot be written, and two runs on one `--out`.

What was found: `launch --out` on a read-only file system or a `chattr +i` folder ended in a
traceback (mkdir in safe_paths._open_dir; "Caught exception in launch ... [Errno 30]
Read-only file system: 'logs'", exit 1); nothing stopped two runs on one `--out` from
interleaving their files. Now each is one line naming the folder and the reason, exit 2, before
any node starts; a second run on a locked `--out` refuses in one line (exit 2) and the first
is untouched; the lock (flock) goes with its holder, also on kill -9.

Read-only: a real read-only tmpfs (mount needs CAP_SYS_ADMIN); immutable: `chattr +i` (needs
CAP_LINUX_IMMUTABLE and a file system that has the flag); mode 0555: only as non-root (root
writes through mode bits). Each variant is skipped, saying why, where the machine lacks it.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from reentry_gms.io import safe_paths
from tests.ros.harness import ROOT, ros_env

CLI = ROOT / "bin" / "reentry-advisory"


@contextlib.contextmanager
def read_only_mount(path: Path):
    path.mkdir(parents=True, exist_ok=True)
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(path)],
                       capture_output=True, text=True)  # fmt: skip
    if p.returncode:
        pytest.skip(f"a read-only file system needs mount -t tmpfs (root): {p.stderr.strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], check=False)


@contextlib.contextmanager
def immutable(path: Path):
    path.mkdir(parents=True, exist_ok=True)
    p = subprocess.run(["chattr", "+i", str(path)], capture_output=True, text=True)
    if p.returncode:
        pytest.skip(f"chattr +i not available here: {p.stderr.strip()}")
    try:
        yield path
    finally:
        subprocess.run(["chattr", "-i", str(path)], check=False)


def _launch(out: Path, *extra: str, domain_id: int = 0, timeout=180):
    p = subprocess.run(
        [str(CLI), "launch", "--out", str(out), "--no-record", "--no-standby", *extra],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=ros_env(domain_id),
    )
    return p.returncode, [ln for ln in p.stderr.splitlines() if ln.strip()], p.stdout


def _refused(rc, err, out, *words) -> str:
    assert rc == 2, (rc, err, out)
    assert len(err) == 1 and "Traceback" not in err[0] and "Caught exception" not in err[0], err
    for w in words:
        assert w in err[0], (w, err[0])
    assert "ROS_DOMAIN_ID" not in out  # the launcher's first line: no node was started
    return err[0]


# ---- the helper ----------------------------------------------------------------------------------


def test_safe_paths_on_a_read_only_file_system_is_one_error(tmp_path):
    with read_only_mount(tmp_path / "ro") as ro:
        for attempt in (
            lambda: safe_paths.make_dirs(ro / "logs", root=ro),
            lambda: safe_paths.check_output(ro / "a" / "b.json", root=ro),
            lambda: safe_paths.write_text(ro / "x.json", "x", root=ro),
            lambda: safe_paths.lock_folder(ro),
        ):
            with pytest.raises(safe_paths.UnwritableOutputError, match="Read-only file system"):
                attempt()
        # also an OSError: a writer that reports a full disk and goes on treats it alike
        assert issubclass(safe_paths.UnwritableOutputError, OSError)


def test_safe_paths_in_a_mode_0555_folder(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root writes into a mode 0555 folder (the read-only mount covers root)")
    folder = tmp_path / "r_x"
    folder.mkdir(mode=0o555)
    with pytest.raises(safe_paths.UnwritableOutputError, match="Permission denied"):
        safe_paths.make_dirs(folder / "logs", root=folder)
    with pytest.raises(safe_paths.UnwritableOutputError, match="Permission denied"):
        safe_paths.lock_folder(folder)


# ---- the launcher --------------------------------------------------------------------------------


def test_launch_on_a_read_only_out_is_one_line_exit_2(tmp_path):
    with read_only_mount(tmp_path / "ro") as ro:
        lines = [
            _refused(*_launch(ro, "--end-time", "1"), str(ro), "Read-only file system"),
            _refused(*_launch(ro / "sub", "--end-time", "1"), "sub", "Read-only file system"),
        ]
    print("read-only --out:", *lines, sep="\n  ")


def test_launch_on_an_immutable_out_is_one_line_exit_2(tmp_path):
    """Empty, and with the folders and the lock file of an earlier run in it (they open; new
    files still cannot be made)."""
    earlier = tmp_path / "earlier"
    (earlier / "logs").mkdir(parents=True)
    safe_paths.lock_folder(earlier).release()
    lines = []
    with immutable(tmp_path / "imm") as imm, immutable(earlier):
        lines.append(_refused(*_launch(imm, "--end-time", "1"), str(imm), "not permitted"))
        lines.append(_refused(*_launch(imm / "sub", "--end-time", "1"), "sub", "not permitted"))
        lines.append(_refused(*_launch(earlier, "--end-time", "1"), str(earlier), "not permitted"))
    print("immutable --out:", *lines, sep="\n  ")


def _hold_lock(folder: Path) -> subprocess.Popen:
    """Another process holding the --out lock (what a running launch holds)."""
    code = (
        "import sys, time; from reentry_gms.io import safe_paths; "
        "lock = safe_paths.lock_folder(sys.argv[1]); print('locked', flush=True); time.sleep(600)"
    )
    p = subprocess.Popen([sys.executable, "-c", code, str(folder)], stdout=subprocess.PIPE,
                         text=True)  # fmt: skip
    assert p.stdout.readline().strip() == "locked"
    return p


def test_second_run_on_a_locked_out_refuses_and_kill_9_releases_the_lock(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    holder = _hold_lock(out)
    try:
        line = _refused(*_launch(out, "--end-time", "1"), str(out), "in use by another run",
                        f"pid {holder.pid}")  # fmt: skip
        with pytest.raises(safe_paths.FolderInUseError):
            safe_paths.lock_folder(out)
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    lock = safe_paths.lock_folder(out)  # the kernel released the dead holder's flock
    lock.release()
    print(f"locked --out: {line}; after kill -9 of pid {holder.pid} the lock is free")


def test_two_launches_on_one_out_do_not_interleave(tmp_path, domain_id):
    """A real run on --out, and a second `launch` on the same --out while it plays: the second
    refuses in one line (exit 2) and starts nothing; the first ends 0 and its files are its own."""
    out = tmp_path / "out"
    first = subprocess.Popen(
        [str(CLI), "launch", "--out", str(out), "--no-record", "--no-standby",
         "--start-time", "300", "--end-time", "320", "--rtf", "2", "--domain-id", str(domain_id)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=ros_env(domain_id),
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not (out / "logs" / "trajectory_player.log").exists():
            assert first.poll() is None and time.monotonic() < deadline, first.stdout.read()
            time.sleep(0.2)
        player_log = (out / "logs" / "trajectory_player.log").stat().st_ino
        rc, err, stdout = _launch(out, "--end-time", "1", domain_id=domain_id)
        line = _refused(rc, err, stdout, str(out), "in use by another run", f"pid {first.pid}")
        assert first.poll() is None  # the first run goes on
        first_out = first.communicate(timeout=240)[0]
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    assert first.returncode == 0, first_out
    assert (out / "logs" / "trajectory_player.log").stat().st_ino == player_log
    print(f"second launch on a running --out: {line}; the first ended {first.returncode}")


def test_a_planted_lock_file_link_is_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    target = tmp_path / "target"
    target.write_text("keep me\n")
    (out / safe_paths.LOCK_NAME).symlink_to(target)
    with pytest.raises(safe_paths.UnsafeOutputError, match="is a symbolic link"):
        safe_paths.lock_folder(out)
    (out / safe_paths.LOCK_NAME).unlink()
    os.link(target, out / safe_paths.LOCK_NAME)
    with pytest.raises(safe_paths.UnsafeOutputError, match="one name"):
        safe_paths.lock_folder(out)
    assert target.read_text() == "keep me\n"


def test_recover_onto_a_read_only_file_system_is_one_line_exit_2(tmp_path):
    from tests.hostile.test_replay_input import write_bag

    src = write_bag(tmp_path / "in.mcap", n=20)
    with read_only_mount(tmp_path / "ro") as ro:
        p = subprocess.run(
            [str(CLI), "mcap", "recover", str(src), "--out", str(ro / "fixed.mcap")],
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
    err = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == 2 and len(err) == 1, (p.returncode, p.stdout, err)
    assert "fixed.mcap: cannot write (Read-only file system)" in err[0], err
