"""The test browser never waits on the network: the Rerun web viewer's index.html links a Google
Fonts stylesheet, and Playwright's screenshot awaits ``document.fonts.ready``. In CI (a network
that drops rather than refuses) the live-view test's screenshot hung on "waiting for fonts to
load..." past its 60 s timeout. Reproduced here with a font host that accepts connections and
never answers (a page on 127.0.0.1 linking it, as the viewer's page does)."""

from __future__ import annotations

import http.server
import socket
import threading
from contextlib import contextmanager

import pytest

from tests.ros.browser import FLAGS, browser_problem, chromium

FONT_HOST = "fonts.googleapis.com"


@contextmanager
def _silent_listener():
    """A TCP port that accepts connections (the kernel's backlog) and never answers."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(16)
    try:
        yield srv.getsockname()[1]
    finally:
        srv.close()


@contextmanager
def _page_linking_the_font_host():
    """http://127.0.0.1:PORT/: a page with the viewer's stylesheet link and a canvas."""
    body = (
        f'<html><head><link href="https://{FONT_HOST}/css2?family=Inter:wght@100;500'
        '&display=swap" rel="stylesheet"></head><body style="font-family: Inter">'
        "<canvas width=200 height=100></canvas>text</body></html>"
    ).encode()

    class Page(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args):
            pass

    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Page)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    try:
        yield f"http://127.0.0.1:{srv.server_address[1]}/"
    finally:
        srv.shutdown()


def _screenshot(flags: list[str], url: str) -> bytes:
    with chromium(size=(400, 300), flags=flags) as browser:
        page = browser.new_page()
        page.goto(url, wait_until="domcontentloaded", timeout=30_000)
        return page.screenshot(timeout=8_000)


@pytest.mark.alone
def test_a_font_host_that_never_answers_does_not_stall_a_screenshot():
    if reason := browser_problem():
        pytest.skip(f"browser test cannot run here: {reason}")
    from playwright.sync_api import TimeoutError as ScreenshotTimeout

    own_rules = [f for f in FLAGS if f.startswith("--host-resolver-rules=")]
    assert own_rules, "the test browser's flags keep every other host unresolved"
    without = [f for f in FLAGS if f not in own_rules]
    with _silent_listener() as port, _page_linking_the_font_host() as url:
        # the defect: the font host resolves (here: to the silent port) and never answers
        hang = f"--host-resolver-rules=MAP {FONT_HOST} 127.0.0.1:{port}"
        with pytest.raises(ScreenshotTimeout, match="fonts"):
            _screenshot([*without, hang], url)
        # the suite's flags: the host does not resolve, fonts are ready, the screenshot is taken
        assert _screenshot(FLAGS, url).startswith(b"\x89PNG")
