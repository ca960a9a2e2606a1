"""The Rerun web viewer in headless Chromium (software rendering, as on a machine without GPU):
how long a whole-entry review takes to load, beside a small one in the same run.

1. ``web_viewer_whole_entry_load_s``: a review of a whole entry (10,168 advisory steps: the
   default plan at 5 Hz, from ``reentry_gms.review.steps.synthetic_steps``, logged by
   ``rerun_review.ReviewRecording`` and compacted as the rerun_recorder finishes its file) served
   by ``rerun --serve-web FILE``; seconds from opening the printed URL to a frame in which every
   view of the blueprint shows its data (the browser test's pixel checks, but for the Levels-now
   labels, which depend on the state at the file's end). The issue's target:
   under a minute (it took 461 s before the compaction). Reference, measured in the same run and
   the same browser: an 80-step review (``ratio`` = whole entry / small), which is what the
   viewer's start (the 43 MB wasm, compiled once per browser) costs by itself.

A review that shows no such frame within ``READY_TIMEOUT_S`` is measured as that timeout with
``ready: false`` and the views still missing (the last screenshot is kept in
``bench/out/web_viewer/``, as are the ready ones). Needs Debian's Chromium and playwright
(``tests/ros/browser.py``); without them the module reports why and gives no entry.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from run import summarize

ROOT = Path(__file__).resolve().parents[1]
WHOLE_ENTRY_STEPS = 10168  # the default plan, 0..2033.6 s at 5 Hz
SMALL_STEPS = 80
READY_TIMEOUT_S = 600.0
SHOTS = ROOT / "bench" / "out" / "web_viewer"


def _review(path: Path, n: int) -> dict:
    from reentry_gms.review import recording as rv
    from reentry_gms.review import steps as review_steps

    t0 = time.monotonic()
    rv.record_steps(path, review_steps.synthetic_steps(n, dt=0.2))
    logged_s = time.monotonic() - t0
    compact = rv.compact_rrd(path)
    return {"steps": n, "bytes": path.stat().st_size, "log_s": logged_s, "compact": compact}


def _load_s(browser, rrd: Path, png: Path) -> tuple[float, list[str]]:
    """Seconds from opening the served file's URL to a frame with every view drawn, and the
    views missing from the last frame (none: ready; else the time is the timeout)."""
    from tests.ros.browser import screenshot_when_stable, served_rrd
    from tests.ros.test_live_view import _missing_views

    def missing(png_bytes: bytes) -> list[str]:
        # the Levels-now labels depend on the state at the end of the file, not on loading
        return [v for v in _missing_views(png_bytes) if not v.startswith("Levels now")]

    with served_rrd(rrd) as url:
        t0 = time.monotonic()
        try:
            screenshot_when_stable(
                browser, url, png, timeout=READY_TIMEOUT_S, ready=lambda b: not missing(b)
            )
        except TimeoutError:
            return READY_TIMEOUT_S, missing(png.read_bytes()) if png.is_file() else ["all"]
        return time.monotonic() - t0, []


def run(ctx) -> list[dict]:
    sys.path.insert(0, str(ROOT))
    from tests.ros.browser import browser_problem, chromium

    problem = browser_problem()
    if problem:
        print(f"   bench_web_viewer: skipped: {problem}")
        return []
    rounds = 1 if ctx.quick else 3
    SHOTS.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="bench_web_") as tmp:
        tmp = Path(tmp)
        whole, small = tmp / "whole.rrd", tmp / "small.rrd"
        info = {"whole": _review(whole, WHOLE_ENTRY_STEPS), "small": _review(small, SMALL_STEPS)}
        big, ref, missing = [], [], []
        with chromium() as browser:
            _load_s(browser, small, SHOTS / "warm.png")  # the wasm compiled once, as in the test
            for k in range(rounds):  # alternated: both see the same machine
                ref.append(_load_s(browser, small, SHOTS / f"small{k}.png")[0])
                s, miss = _load_s(browser, whole, SHOTS / f"whole{k}.png")
                big.append(s)
                missing.append(miss)
    ratios = sorted(b / r for b, r in zip(big, ref, strict=True))
    return [
        summarize(
            big,
            "s",
            "web_viewer_whole_entry_load_s",
            ratio=ratios[len(ratios) // 2],
            ready=[not m for m in missing],
            views_missing=missing,
            reference=summarize(ref, "s", "web_viewer_small_review_load_s"),
            files=info,
            target_s=60.0,
            notes="headless Chromium, software rendering (SwiftShader); time from opening the "
            "URL of `rerun --serve-web FILE` to a frame with every blueprint view drawn "
            f"(not ready: {READY_TIMEOUT_S:g} s); ratio: whole entry / an 80-step review, "
            "alternated in one browser; screenshots in bench/out/web_viewer/",
        )
    ]
