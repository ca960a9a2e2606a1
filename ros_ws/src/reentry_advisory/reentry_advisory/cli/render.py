"""`reentry-advisory render FILE.rrd --out PNG`: a PNG of the review's blueprint, headless.

Route (verified on the project machine, see docs/recording.md): Rerun's native viewer in
headless mode on the Vulkan software rasteriser (lavapipe, Debian package
``mesa-vulkan-drivers``; the default GL backend on llvmpipe fails to get a render context),
driven through ``rerun.experimental.ViewerClient``: open the file, screenshot until two
consecutive frames agree. (``rerun --headless --screenshot-to`` shoots the first frame, before
the chunks at the time cursor are loaded: on a full entry every view came out empty.)

Bad input (missing file, not a Rerun recording, ``--time`` outside the recorded mission-time
range): one line, exit 2. A renderer that cannot run
here (no ``rerun`` CLI, no Vulkan driver): one line naming the missing piece, exit 3.
"""

from __future__ import annotations

import argparse
import glob
import math
import os
import shutil
import socket
import sys
import tempfile
import time
from pathlib import Path

from reentry_gms.errors import InputError
from reentry_gms.io import safe_paths
from reentry_gms.review.style import SECONDS_TIMELINE

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
APT_LINE = "apt-get install -y mesa-vulkan-drivers"
VIEWER_BIND = "127.0.0.1"  # the headless viewer's gRPC server: this machine only
WINDOW_SIZE = (1600, 900)  # [logical px] the review is laid out to read at this size


class RenderError(RuntimeError):
    exit_code = 3


def rerun_cli() -> str | None:
    """The ``rerun`` CLI of this interpreter's rerun-sdk (else from PATH)."""
    here = Path(sys.executable).parent / "rerun"
    return str(here) if here.is_file() else shutil.which("rerun")


def renderer_problem() -> str:
    """Why the headless renderer cannot run on this machine ('' when it can)."""
    if rerun_cli() is None:
        return "the `rerun` CLI (rerun-sdk) is not installed"
    icds = os.environ.get("VK_ICD_FILENAMES") or os.environ.get("VK_DRIVER_FILES")
    if not icds and not glob.glob("/usr/share/vulkan/icd.d/lvp_icd*.json"):
        return f"no Vulkan software driver (lavapipe): run `{APT_LINE}`"
    return ""


def check_rrd(path: Path) -> None:
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    with open(path, "rb") as f:
        magic = f.read(4)
    if magic not in (b"RRF2", b"RRF1", b"RRF0"):
        raise InputError(f"{path}: not a Rerun recording (.rrd; magic {magic!r})")
    from rerun.chunk import RrdReader

    try:
        if not RrdReader(str(path)).recordings():
            raise InputError(f"{path}: Rerun file without a recording")
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 (rerun raises its own error types)
        raise InputError(f"{path}: unreadable Rerun recording ({exc})") from None


def mission_time_range(path: Path) -> tuple[float, float] | None:
    """[first, last] mission time [s] of the P series (``/stability/...``; any entity on the
    ``mission_time`` timeline if there is none) in a .rrd; None if it has none."""
    import numpy as np
    from rerun.chunk import RrdReader

    def span(prefix: str) -> tuple[float, float] | None:
        lo, hi = np.inf, -np.inf
        for ch in RrdReader(str(path)).stream():
            if ch.is_static or not ch.entity_path.startswith(prefix):
                continue
            if "mission_time" not in ch.timeline_names:
                continue
            col = ch.to_record_batch().column("mission_time").cast("int64")
            ns = col.to_numpy(zero_copy_only=False)
            if ns.size:
                lo, hi = min(lo, ns.min() * 1e-9), max(hi, ns.max() * 1e-9)
        return (float(lo), float(hi)) if lo <= hi else None

    return span("/stability/") or span("/")


def check_time(path: Path, at: float) -> None:
    """InputError (exit 2) unless mission time ``at`` lies in the recorded range: a cursor
    outside it renders stale or empty views."""
    rng = mission_time_range(path)
    if rng is None:
        raise InputError(f"{path}: no data on the mission_time timeline (--time {at:g})")
    lo, hi = rng
    if not lo - 1e-6 <= at <= hi + 1e-6:
        raise InputError(
            f"--time {at:g}: outside the recorded range of {path}, t = {lo:.1f} .. {hi:.1f} s"
        )


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def spawn_viewer(
    client_class, exe: str, port: int | None = None, size: tuple[int, int] = WINDOW_SIZE
):
    """A headless viewer listening on 127.0.0.1 only, and a client of it.

    ViewerClient.spawn starts ``rerun`` with its default ``--bind 0.0.0.0`` (reachable from
    every host); this is the same spawn (rerun_bindings.spawn, as ViewerClient.spawn calls it)
    with ``--bind 127.0.0.1``."""
    import rerun_bindings

    port = port or _free_port()
    pid = rerun_bindings.spawn(
        port=port,
        memory_limit="75%",
        server_memory_limit="1GiB",
        hide_welcome_screen=True,
        detach_process=False,
        executable_name="rerun",
        executable_path=exe,
        extra_args=["--bind", VIEWER_BIND, "--window-size", f"{size[0]}x{size[1]}"],
        extra_env=[("RERUN_APP_ONLY", "true")],
        headless=True,
    )
    return client_class(f"rerun+http://{VIEWER_BIND}:{port}/proxy", _pid=pid, _kill_on_exit=True)


def render(
    rrd: Path,
    out: Path,
    at: float | None = None,
    timeout: float = 120.0,
    size: tuple[int, int] = WINDOW_SIZE,
) -> Path:
    """Render the default blueprint of ``rrd`` into ``out`` (PNG of a ``size`` window, logical
    px), at mission time ``at`` [s] (None: the last instant).

    A headless viewer is spawned (rerun.experimental.ViewerClient), opens the file, and is
    screenshotted until two consecutive frames are identical (the native viewer loads an .rrd's
    chunks on demand around the time cursor, so the first frames are incomplete)."""
    safe_paths.refuse_same_file(out, [rrd])
    safe_paths.check_output(out)
    problem = renderer_problem()
    if problem:
        raise RenderError(f"cannot render here: {problem}")
    exe = rerun_cli()
    assert exe is not None
    from rerun.experimental import ViewerClient

    with tempfile.TemporaryDirectory(prefix="reentry-render-") as tmp:
        # RUST_LOG=error: the viewer turns its own log lines (INFO "Listening for gRPC ...",
        # WARN "Software rasterizer detected", ...) into toast notifications over the top-right
        # views; at level error none of them is emitted, so the PNG shows only the blueprint.
        os.environ.update(
            WGPU_BACKEND="vulkan", XDG_RUNTIME_DIR=tmp, RERUN_ANALYTICS="0", RUST_LOG="error"
        )
        try:
            viewer = spawn_viewer(ViewerClient, exe, size=size)
        except Exception as exc:  # noqa: BLE001 (rerun raises RuntimeError/its own types)
            raise RenderError(f"headless rerun viewer did not start: {exc}") from None
        try:
            viewer.open(str(rrd.resolve()))
            if at is not None:
                # the blueprint's timeline (whole seconds): the views keep their T+ [s] axes
                viewer.set_time(SECONDS_TIMELINE, sequence=math.floor(at), play_state="paused")
            deadline = time.monotonic() + timeout
            previous = b""
            while time.monotonic() < deadline:
                shot = Path(tmp) / "shot.png"
                try:
                    viewer.save_screenshot(str(shot))
                except TimeoutError:  # lavapipe on a loaded machine: the frame took too long
                    continue
                data = shot.read_bytes() if shot.is_file() else b""
                loading = viewer.get_state().loading if hasattr(viewer, "get_state") else []
                if data[:8] == PNG_MAGIC and data == previous and not loading:
                    break
                previous = data
                time.sleep(1.0)
            else:
                raise RenderError(f"no stable frame within {timeout:g} s")
            safe_paths.write_bytes(out, previous)
        finally:
            viewer.quit()
    return out


def _last_line(text: str) -> str:
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    return lines[-1][-300:] if lines else "(no output)"


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "render",
        help="render a Rerun review (.rrd) to a PNG, headless",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("rrd", type=Path, help="the .rrd (e.g. bags/reentry_advisory.rrd)")
    p.add_argument("--out", type=Path, required=True, help="PNG to write")
    p.add_argument(
        "--time",
        type=float,
        default=None,
        metavar="S",
        help="mission time [s] of the time cursor (default: the last instant)",
    )
    p.add_argument(
        "--timeout", type=float, default=120.0, help="seconds to wait for a stable frame"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_rrd(args.rrd)
    if args.time is not None:
        check_time(args.rrd, args.time)
    try:
        out = render(args.rrd, args.out, args.time, args.timeout)
    except RenderError as exc:
        print(f"reentry-advisory: render: {exc}", file=sys.stderr)
        return RenderError.exit_code
    print(f"wrote {out}")
    return 0
