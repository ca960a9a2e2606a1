"""`reentry-advisory render FILE.rrd --out PNG`: a PNG of the review's blueprint, headless.

Route (verified on the project machine, see docs/recording.md): Rerun's native viewer in
``--headless`` mode with ``--screenshot-to``, on the Vulkan software rasteriser (lavapipe, Debian
package ``mesa-vulkan-drivers``; the default GL backend on llvmpipe fails to get a render
context). The recording is first compacted with ``rerun rrd optimize``: with the many small
chunks a live recorder writes, the screenshot is taken before the chunks at the time cursor are
loaded and the latest-at views (bars, readout) come out empty.

Bad input (missing file, not a Rerun recording): one line, exit 2. A renderer that cannot run
here (no ``rerun`` CLI, no Vulkan driver): one line naming the missing piece, exit 3.
"""

from __future__ import annotations

import argparse
import glob
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from reentry_gms.errors import InputError

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
APT_LINE = "apt-get install -y mesa-vulkan-drivers"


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


def render(rrd: Path, out: Path, size: str = "1600x1000", timeout: float = 120.0) -> Path:
    """Render the default blueprint of ``rrd`` at its last instant into ``out`` (PNG, 2x scale)."""
    problem = renderer_problem()
    if problem:
        raise RenderError(f"cannot render here: {problem}")
    exe = rerun_cli()
    assert exe is not None
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="reentry-render-") as tmp:
        compact = Path(tmp) / "compact.rrd"
        env = dict(os.environ, WGPU_BACKEND="vulkan", XDG_RUNTIME_DIR=tmp, RERUN_ANALYTICS="0")
        p = subprocess.run(
            [exe, "rrd", "optimize", str(rrd), "-o", str(compact)],
            capture_output=True, text=True, timeout=timeout, env=env,
        )  # fmt: skip
        if p.returncode != 0 or not compact.is_file():
            raise RenderError(f"rerun rrd optimize failed: {_last_line(p.stderr)}")
        tmp_png = Path(tmp) / "shot.png"
        p = subprocess.run(
            [exe, "--headless", "--port", "auto", "--window-size", size,
             "--screenshot-to", str(tmp_png), str(compact)],
            capture_output=True, text=True, timeout=timeout, env=env,
        )  # fmt: skip
        if p.returncode != 0 or not tmp_png.is_file():
            raise RenderError(f"headless rerun viewer failed: {_last_line(p.stderr)}")
        if tmp_png.read_bytes()[:8] != PNG_MAGIC:
            raise RenderError("headless rerun viewer wrote no PNG")
        shutil.move(str(tmp_png), out)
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
    p.add_argument("--size", default="1600x1000", help="window size in points (PNG is 2x)")
    p.add_argument("--timeout", type=float, default=120.0, help="seconds per rerun step")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_rrd(args.rrd)
    try:
        out = render(args.rrd, args.out, args.size, args.timeout)
    except (RenderError, subprocess.TimeoutExpired) as exc:
        print(f"reentry-advisory: render: {exc}", file=sys.stderr)
        return RenderError.exit_code
    print(f"wrote {out}")
    return 0
