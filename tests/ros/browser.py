"""Headless Chromium (Debian's, driven by Playwright; never `playwright install`) on the Rerun
web viewer: open a page, wait until the canvas has rendered a stable frame, screenshot it."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--enable-unsafe-swiftshader", "--use-gl=angle", "--use-angle=swiftshader",
    "--ignore-gpu-blocklist", "--enable-unsafe-webgpu",
    # the viewer's index.html links Google Fonts; a network that drops rather than refuses kept
    # `document.fonts.ready`, which every Playwright screenshot awaits, pending past a 60 s
    # timeout in CI. Every host but this one fails to resolve at once: nothing leaves localhost.
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
]  # fmt: skip


def browser_problem() -> str:
    """Why the browser tests cannot run here ('' when they can)."""
    if not Path(CHROMIUM).is_file():
        return f"no {CHROMIUM} (apt-get install -y chromium chromium-driver; make setup does)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip, requirements/lock.txt)"
    return ""


@contextmanager
def chromium(size=(1600, 900), flags: list[str] = FLAGS):
    """One headless Chromium for several pages (the viewer's wasm is compiled once: the second
    page loads from the code cache); a throw-away profile."""
    from playwright.sync_api import sync_playwright

    workers = os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")
    if workers != "1":  # beside another worker its software rendering slowed 2-5x (Makefile)
        raise RuntimeError(
            f"a browser test in one of {workers} pytest workers: mark it `alone` (make test "
            "runs those after the others, with nothing beside them)"
        )
    profile = tempfile.mkdtemp(prefix="reentry-chromium-")
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch_persistent_context(
                profile, executable_path=CHROMIUM, headless=True, args=flags,
                viewport={"width": size[0], "height": size[1]},
            )  # fmt: skip
            try:
                yield browser
            finally:
                browser.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)


@contextmanager
def served_rrd(path: Path):
    """``rerun --serve-web FILE`` on 127.0.0.1 (how a finished review is shared): yields the web
    viewer's URL for it once the page's port listens; the server is stopped after."""
    from reentry_advisory.live import live_view as lv

    web, grpc = lv.free_port(), lv.free_port()
    served = subprocess.Popen(
        [lv.rerun_cli(), "--serve-web", "--bind", lv.HOST, "--port", str(grpc),
         "--web-viewer-port", str(web), str(path)],
        stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT, start_new_session=True,
        env=dict(os.environ, RERUN_ANALYTICS="0"),
    )  # fmt: skip
    try:
        lv._wait_listening(web, served, 60)
        yield lv.viewer_page(web, f"rerun+http://{lv.HOST}:{grpc}/proxy")
    finally:
        os.killpg(served.pid, 15)
        served.wait(timeout=10)


def screenshot_when_stable(
    browser, url: str, out: Path, *, timeout: float = 240.0, ready=None
) -> tuple[bytes, list[str]]:
    """Open url in a new page of ``browser`` (``viewer_page``), screenshot it once ``ready``
    (``ViewerPage.wait_ready``) and close the page; returns (png, console messages; the last one:
    'timing: ...', seconds to the page's load event, to the visible canvas and to the ready
    frame)."""
    with viewer_page(browser, url, timeout=timeout) as page:
        shot = page.wait_ready(out, timeout=timeout, ready=ready)
        return shot, page.console


class ViewerPage:
    """A page of the web viewer kept open: its console, the times of its start, screenshots.

    What takes the time: the viewer's index.html keeps its canvas hidden (``visibility:
    hidden``) until the 43 MB ``re_viewer_bg.wasm`` is fetched, compiled, instantiated and the
    app started; meanwhile ``#center_text`` says "Loading Application Bundle... NN%". A canvas
    still hidden at the timeout raises TimeoutError quoting that text."""

    def __init__(self, page, url: str, timeout: float) -> None:
        self.page = page
        self.console: list[str] = []
        self.t0 = time.monotonic()
        page.on("console", lambda m: self.console.append(f"{m.type}: {m.text}"))
        page.goto(url, wait_until="load", timeout=timeout * 1000)
        self.t_load = time.monotonic() - self.t0
        _wait_for_visible_canvas(page, self.t0 + timeout)
        self.t_canvas = time.monotonic() - self.t0

    def screenshot(self, timeout: float = 60.0) -> bytes:
        # a software-rendered frame of the whole page can take long on a busy machine
        return self.page.screenshot(timeout=max(1.0, timeout) * 1000)

    def wait_ready(self, out: Path, *, timeout: float = 240.0, ready=None) -> bytes:
        """Screenshot every 2 s until ``ready(png_bytes)`` holds for two consecutive frames
        (default: two identical frames; the live viewer repaints while it follows the time
        cursor, so its frames need not be identical), counted from the page's opening; the
        frame is written to ``out`` and a 'timing: ...' line appended to the console. No such
        frame by then: TimeoutError (the last frame is written to ``out``)."""
        from playwright.sync_api import TimeoutError as ScreenshotTimeout

        deadline = self.t0 + timeout
        previous = b""
        shots, stalled = 0, ""
        while time.monotonic() < deadline:
            time.sleep(2.0)
            try:
                shot = self.screenshot(deadline - time.monotonic())
            except ScreenshotTimeout as exc:
                stalled = f"; the screenshot stalled: {exc}"  # Playwright's log: which step
                break  # the deadline passed while the frame was drawn
            shots += 1
            ok = ready(shot) if ready is not None else shot == previous
            if ok and previous and (ready is None or ready(previous)):
                out.write_bytes(shot)
                self.console.append(
                    f"timing: load {self.t_load:.0f} s, canvas visible {self.t_canvas:.0f} s, "
                    f"ready frame {time.monotonic() - self.t0:.0f} s"
                )
                return shot
            previous = shot
        if previous:
            out.write_bytes(previous)
        raise TimeoutError(
            f"no stable, ready frame within {timeout:g} s (page load {self.t_load:.0f} s, canvas"
            f" visible {self.t_canvas:.0f} s, {shots} screenshots){stalled}"
        )


@contextmanager
def viewer_page(browser, url: str, *, timeout: float = 240.0):
    """A ``ViewerPage`` of ``url`` in a new page of ``browser`` (once its canvas is visible),
    closed after."""
    page = browser.new_page()
    try:
        yield ViewerPage(page, url, timeout)
    finally:
        page.close()


def _wait_for_visible_canvas(page, deadline: float) -> None:
    """Until the viewer shows its canvas; TimeoutError with what the page says instead."""
    said = ""
    while time.monotonic() < deadline:
        state = page.evaluate(
            """() => { const c = document.querySelector('canvas');
                       const t = document.getElementById('center_text');
                       return [c !== null && getComputedStyle(c).visibility === 'visible',
                               t ? t.innerText.replace(/\\s+/g, ' ').trim() : '']; }"""
        )
        if state[0]:
            return
        said = state[1]
        time.sleep(2.0)
    raise TimeoutError(f"the viewer's canvas is still hidden; the page says: {said!r}")


def color_count(png: bytes, box: tuple[float, float, float, float], rgb, tol: int = 30) -> int:
    """Pixels inside box (fractions x0, y0, x1, y1 of the image) within tol of rgb or of rgb
    blended 60-80 % over a white background (the web viewer's light theme draws fills so)."""
    import io

    import numpy as np
    from PIL import Image

    im = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    h, w, _ = im.shape
    x0, y0, x1, y1 = box
    sub = im[int(y0 * h) : int(y1 * h), int(x0 * w) : int(x1 * w)].reshape(-1, 3)
    hit = np.zeros(len(sub), dtype=bool)
    for a in (1.0, 0.8, 0.7, 0.6):
        c = a * np.asarray(rgb, float) + (1 - a) * 255.0
        hit |= np.abs(sub - c).max(axis=1) <= tol
    return int(hit.sum())
