"""Live viewing: the Rerun web viewer in a real (headless) Chromium, the Foxglove bridge over a
real WebSocket, the Foxglove layout, the port rules of `launch --view/--foxglove`."""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import struct
import subprocess
import threading
import time
from pathlib import Path

import pytest
from reentry_advisory.live import live_view as lv

from reentry_gms.review import columns as review_columns
from reentry_gms.review import geometry
from reentry_gms.review import recording as rv
from reentry_gms.review import steps as review_steps
from tests.ros import screen_text
from tests.ros.browser import (
    browser_problem,
    chromium,
    color_count,
    screenshot_when_stable,
    served_rrd,
    viewer_page,
)
from tests.ros.harness import ROOT, NodeProcess

# Known regions of the review blueprint (fractions of the page; rerun_review.blueprint() shares)
# and a colour each view draws with its data: the views are there and show the recording.
VIEW_CHECKS = {
    "cockpit bars, past 30 s": ((0.35, 0.07, 0.74, 0.31), review_columns.PAST_COLOR),
    "cockpit bars, next 60 s": ((0.35, 0.07, 0.74, 0.31), review_columns.AHEAD_COLOR),
    "Levels now, Level 1 label": ((0.18, 0.07, 0.34, 0.31), (46, 125, 50)),
    "Levels now, Level 3 label": ((0.18, 0.07, 0.34, 0.31), (229, 57, 53)),
    "P vs mission time, P line": ((0.0, 0.36, 0.32, 0.57), (255, 80, 0)),
    "roots, Level-1 boundary": ((0.33, 0.36, 0.67, 0.57), geometry.BOUNDARY_COLORS[1]),
    "roots, Level-2 boundary": ((0.33, 0.36, 0.67, 0.57), geometry.BOUNDARY_COLORS[2]),
    "HQ timeline, Level 1": ((0.68, 0.36, 1.0, 0.57), (46, 125, 50)),
    "altitude": ((0.0, 0.62, 0.19, 0.77), rv.FLIGHT_COLORS["altitude"]),
    "heat rate": ((0.57, 0.80, 0.75, 0.95), rv.FLIGHT_COLORS["heat_rate"]),
}


# The flight-context plots of the blueprint at 1600x900 (page fractions x0, y0, x1, y1 of each
# pane below its title bar): each must carry y tick labels.
FLIGHT_PANES = {
    name: (x0, y0, x1, y1)
    for (y0, y1), row in (
        ((0.619, 0.781), ("altitude", "speed", "flight-path angle", "Mach")),
        ((0.810, 0.964), ("dynamic pressure", "alpha, bank", "load factor", "heat rate")),
    )
    for name, (x0, x1) in zip(
        row, ((0.0, 0.1875), (0.1906, 0.376), (0.38, 0.565), (0.5688, 0.754)), strict=True
    )
}
READOUT_BOX = (0.0, 0.07, 0.18, 0.17)  # "ELAPSED TIME T+ 39.5 s" (on two lines past T+ 999)
TOP_BAR_BOX = (0.0, 0.0, 0.45, 0.04)  # the viewer's "305.1 s latency" badge
# Behind the stream by more than this [s], the live page must show its latency badge, within
# BADGE_SLACK_S of the lag read (docs/recording.md: under SwiftShader it falls minutes behind).
LIVE_LAG_BOUND_S = 10.0
BADGE_SLACK_S = 5.0  # the readout's 1 s period, the 1 s batching, the screenshot's frame time
LAG_GAP_S = 10.0  # wall seconds between the two latency readings


def _px(png: bytes, box: tuple[float, float, float, float]) -> tuple[int, int, int, int]:
    import io

    from PIL import Image

    w, h = Image.open(io.BytesIO(png)).size
    return (round(box[0] * w), round(box[1] * h), round(box[2] * w), round(box[3] * h))


def _tick_labels(png: bytes) -> dict[str, screen_text.AxisLabels]:
    return {k: screen_text.y_axis_labels(png, _px(png, b)) for k, b in FLIGHT_PANES.items()}


def _missing_views(png: bytes, min_pixels: int = 40) -> list[str]:
    return [k for k, (box, rgb) in VIEW_CHECKS.items() if color_count(png, box, rgb) < min_pixels]


def _skip_without_browser() -> None:
    reason = browser_problem()
    if reason:
        pytest.skip(f"browser test cannot run here: {reason}")


def _docs_copy(png: Path, name: str) -> None:
    """REENTRY_DOCS_SCREENSHOTS=1: keep the screenshot as docs/<name> (how docs/ got it)."""
    if os.environ.get("REENTRY_DOCS_SCREENSHOTS") == "1":
        shutil.copyfile(png, ROOT / "docs" / name)


def _page_views(browser, url: str, png: Path) -> tuple[bytes, list[str]]:
    """Screenshot url once every view of the blueprint shows its data, or fail naming those
    that do not."""
    try:
        shot, console = screenshot_when_stable(
            browser, url, png, timeout=400, ready=lambda b: not _missing_views(b)
        )
    except TimeoutError as exc:
        missing = _missing_views(png.read_bytes()) if png.is_file() else "all (no frame)"
        pytest.fail(f"{exc}; views missing in {png}: {missing}")
    print(console[-1])  # timing: page load, canvas visible, ready frame [s]
    return shot, console


class PacedStream(threading.Thread):
    """The review streamed live as the rerun_recorder does under ``launch --view``: synthetic
    advisory steps at 5 Hz of mission time, paced at real time (one mission second per wall
    second), buffered rows sent every wall second (the recorder's ``flush_interval``).
    ``sent``: the mission time [s] of the newest step sent."""

    def __init__(self, path: Path, live_url: str, steps: int = 3000, dt: float = 0.2) -> None:
        super().__init__(name="paced review stream", daemon=True)
        self.review = rv.ReviewRecording(path, live_url=live_url, compact=False)
        self.steps = review_steps.synthetic_steps(steps, dt=dt)
        self.sent = -1.0
        self.done = threading.Event()

    def run(self) -> None:
        t0 = last_flush = time.monotonic()
        for adv, modes, hq, flight in self.steps:
            if self.done.wait(max(0.0, t0 + adv.mission_time - time.monotonic())):
                break
            self.review.log_flight(flight)
            self.review.log_advisory(adv)
            self.review.log_modes(modes)
            self.review.log_hq(hq)
            if time.monotonic() - last_flush >= 1.0:
                self.review.flush()
                last_flush = time.monotonic()
            self.sent = adv.mission_time
        self.review.close()

    def stop(self) -> None:
        if self.done.is_set():
            return
        self.done.set()
        if self.ident is None:  # never started
            self.review.close()
        else:
            self.join(timeout=60)


def _live_lag(page, stream: PacedStream, out: Path | None = None) -> dict:
    """How far the live page trails the stream now: the readout's "T+ x s" read from a
    screenshot against the mission time sent just before and after it [s], and the viewer's
    own latency badge [s] (None: it shows none)."""
    before = stream.sent
    shot = page.screenshot()
    after = stream.sent
    if out is not None:
        out.write_bytes(shot)
    readout = screen_text.text(shot, _px(shot, READOUT_BOX))
    badge = screen_text.text(shot, _px(shot, TOP_BAR_BOX))
    shown, latency = screen_text.shown_time(readout), screen_text.latency_badge(badge)
    return {
        "wall_s": time.monotonic() - page.t0,
        "sent_s": (before, after),
        "shown_s": shown,
        "lag_s": None if shown is None else after - shown,
        "badge_s": latency,
        "readout": readout,
        "badge": badge,
    }


def _fail_not_ready(exc: Exception, png: Path) -> None:
    """Fail naming the views missing from the last frame and what its readout and badge say."""
    if not png.is_file():
        pytest.fail(f"{exc}; no frame")
    shot = png.read_bytes()
    said = [screen_text.text(shot, _px(shot, b)) for b in (READOUT_BOX, TOP_BAR_BOX)]
    pytest.fail(f"{exc}; views missing in {png}: {_missing_views(shot)}; the page says {said}")


def _live_ready(png: bytes) -> bool:
    """Every view drawn (the Levels-now view: a Level-1 or a Level-3 label, whichever holds now
    in the stream)."""
    missing = _missing_views(png)
    levels = [m for m in missing if m.startswith("Levels now")]
    return not [m for m in missing if m not in levels] and len(levels) < 2


def _lag_problem(lag: dict) -> str:
    """What is wrong with one reading of the live page's lag ('' if nothing): the readout's T+
    must be read, never ahead of the stream, and when the page is behind, the viewer's badge must
    say by how much (within BADGE_SLACK_S of the lag read off the readout)."""
    if lag["shown_s"] is None:
        return f"no 'T+ ... s' read in the readout: {lag['readout']!r}"
    lo, hi = (sent - lag["shown_s"] for sent in lag["sent_s"])
    if hi < -1.0:
        return f"the page shows a time not yet sent: {lag}"
    if lo > LIVE_LAG_BOUND_S:  # behind: the page must say by how much (stream at rtf 1)
        if lag["badge_s"] is None:
            return f"{lo:.0f} s behind, no latency shown: {lag}"
        if not lo - BADGE_SLACK_S <= lag["badge_s"] <= hi + BADGE_SLACK_S:
            return f"the badge says {lag['badge_s']} s, the readout {lo:.1f}-{hi:.1f} s: {lag}"
    return ""


def _read_lag(page, stream, path, tries: int = 3) -> dict:
    """One reading of the lag; a screenshot whose text Tesseract misread (the problem printed) is
    taken again, up to ``tries`` times, 1 s apart. The last reading is returned either way."""
    for k in range(tries):
        lag = _live_lag(page, stream, path)
        problem = _lag_problem(lag)
        if not problem:
            return lag
        print(f"lag reading {k + 1} of {tries}: {problem}")
        time.sleep(1.0)
    return lag


@pytest.mark.slow
@pytest.mark.alone
def test_web_viewer_shows_the_live_review_and_a_recording_file_in_chromium(tmp_path):
    """Live: a review paced at real time streams (its GrpcSink) into `rerun --serve-web` on
    127.0.0.1, as the rerun_recorder does under `launch --view`; headless Chromium opens the
    printed URL as the stream starts; once every view of the blueprint shows its data (pixel
    checks on the view regions), the page's lag behind the stream is read off the canvas
    (Tesseract: the readout's T+ against the mission time sent, and the viewer's latency badge)
    twice, LAG_GAP_S apart: a page more than LIVE_LAG_BOUND_S behind must say so, its
    latency badge within BADGE_SLACK_S of the lag read. A file: `rerun --serve-web
    FILE.rrd` (how a finished review is shared), the same views, in the same browser (one
    Chromium: the viewer's wasm is compiled once), and each flight-context plot's y-axis
    column reads as tick labels (numbers decreasing down the axis); the same reading of an
    equal strip over each plot's title, lines and legend finds none (the check can fail)."""
    _skip_without_browser()
    if reason := screen_text.ocr_problem():
        pytest.skip(f"the canvas text cannot be read here: {reason}")
    rrd = tmp_path / "r.rrd"
    rv.record_steps(rrd, review_steps.synthetic_steps(80))
    viewer = lv.RerunWebViewer(lv.free_port(), log_file=tmp_path / "web.log").start()
    stream = PacedStream(tmp_path / "live.rrd", viewer.grpc_url)
    lags = []
    try:
        assert viewer.url.startswith("http://127.0.0.1:") and "&renderer=webgl" in viewer.url
        with served_rrd(rrd) as file_url, chromium() as browser:
            live_png = tmp_path / "web_live.png"
            stream.start()
            with viewer_page(browser, viewer.url, timeout=400) as page:
                try:
                    page.wait_ready(live_png, timeout=400, ready=_live_ready)
                except TimeoutError as exc:
                    _fail_not_ready(exc, live_png)
                print(page.console[-1])  # timing: page load, canvas visible, ready frame [s]
                lags.append(_read_lag(page, stream, tmp_path / "lag1.png"))
                time.sleep(LAG_GAP_S)
                lags.append(_read_lag(page, stream, tmp_path / "lag2.png"))
                console = page.console
            stream.stop()
            file_shot, _ = _page_views(browser, file_url, tmp_path / "web_file.png")
            assert not _missing_views(file_shot)
    finally:
        stream.stop()
        viewer.stop()
    for lag in lags:
        print(
            f"live page at {lag['wall_s']:.0f} s: shows T+ {lag['shown_s']} s, stream at "
            f"{lag['sent_s'][0]:.1f}-{lag['sent_s'][1]:.1f} s: lag {lag['lag_s']} s; "
            f"the viewer's badge: {lag['badge_s']} s ({lag['badge']!r})"
        )
    for lag in lags:
        assert not _lag_problem(lag), _lag_problem(lag)
    a, b = lags
    rate = (b["shown_s"] - a["shown_s"]) / (b["wall_s"] - a["wall_s"])
    print(f"the live page drew {rate:.2f} s of mission time per wall second")
    labels = _tick_labels(file_shot)
    for name, lab in labels.items():
        print(f"y tick labels, {name}: {lab.values} (read {lab.raw})")
    assert all(lab.is_axis for lab in labels.values()), {
        k: (v.values, v.raw) for k, v in labels.items() if not v.is_axis
    }
    # the same reader on a strip of the same size over each plot's title bar, line and legend
    for name, lab in labels.items():
        x0, y0, x1, y1 = lab.strip
        pane = _px(file_shot, FLIGHT_PANES[name])
        shifted = (x1 + 20, pane[1] - 28, 2 * x1 - x0 + 20, y1)
        control = screen_text.numbers_in(file_shot, shifted)
        print(f"control strip, {name}: {control.values} (read {control.raw})")
        assert not control.is_axis, (name, shifted, control)
    offline = ("font", "ERR_NAME_NOT_RESOLVED", "ERR_INTERNET_DISCONNECTED")  # tiles, web fonts
    errors = [c for c in console if c.startswith("error") and not any(o in c for o in offline)]
    print("\n".join(errors[:20]))  # shown in the test output; harmless offline loads left out
    _docs_copy(live_png, "review_web_live.png")


def test_the_view_line_says_where_the_page_shows_its_lag(tmp_path):
    """The printed URL line says the page's latency badge tells how far behind the run it is
    (the browser test measures that it does)."""
    from types import SimpleNamespace

    opts = SimpleNamespace(view=True, view_port=lv.free_port(), foxglove=False)
    lines: list[str] = []
    params: list[str] = []
    viewer, extra = lv.start_live_views(opts, tmp_path, params, log=lines.append)
    try:
        assert viewer is not None and extra == []
        assert lines == [f"launch: Rerun web viewer (live): {viewer.url} {lv.LAG_NOTE}"]
        assert "latency" in lv.LAG_NOTE and params == [f"live_url:={viewer.grpc_url}"]
    finally:
        viewer.stop()


def _time_wait_port() -> int:
    """A port whose last connection is in TIME_WAIT, left by a listener that set SO_REUSEADDR
    as the Foxglove (tokio) and Rerun servers do; nothing listens on it any more."""
    srv = socket.socket()
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind((lv.HOST, 0))
    srv.listen()
    port = srv.getsockname()[1]
    client = socket.create_connection((lv.HOST, port))
    accepted, _ = srv.accept()
    accepted.close()  # the server side closes first: its socket goes to TIME_WAIT
    time.sleep(0.1)
    client.close()
    srv.close()
    time.sleep(0.1)
    return port


def test_a_port_in_time_wait_is_free_for_a_relaunch():
    port = _time_wait_port()
    with socket.socket() as plain, pytest.raises(OSError):
        plain.bind((lv.HOST, port))  # what the check did before: "already in use"
    assert lv.port_free(port)
    assert lv.choose_port(port, 1, "--foxglove") == port


def test_the_url_is_announced_once_the_port_listens():
    port = lv.free_port()
    lines: list[str] = []
    t = lv.announce_when_listening(port, "URL", lines.append, timeout=20, poll=0.05)
    time.sleep(0.5)
    assert lines == []  # nothing listens yet: nothing printed
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind((lv.HOST, port))
        s.listen()
        t.join(timeout=5)
    assert lines == ["URL"] and not t.is_alive()


def test_choose_port_rules():
    with socket.socket() as s:
        s.bind((lv.HOST, 0))
        s.listen()
        taken = s.getsockname()[1]
        lines: list[str] = []
        assert lv.choose_port(None, taken, "--view", lines.append) is None  # default taken
        assert len(lines) == 1 and str(taken) in lines[0] and "without" in lines[0]
        with pytest.raises(lv.LivePortError, match=str(taken)):
            lv.choose_port(taken, lv.DEFAULT_WEB_PORT, "--view", lines.append)  # asked for
    free = lv.free_port()
    assert lv.choose_port(free, 1, "--view", lines.append) == free


@pytest.mark.parametrize("flag", ["--view", "--foxglove"])
def test_launch_with_a_taken_requested_port_exits_2(flag, domain_id):
    with socket.socket() as s:
        s.bind((lv.HOST, 0))
        s.listen()
        taken = s.getsockname()[1]
        p = subprocess.run(
            [str(ROOT / "bin" / "reentry-advisory"), "launch", flag, str(taken),
             "--end-time", "5", "--domain-id", str(domain_id)],
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
    assert p.returncode == 2, p.stdout + p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and str(taken) in lines[0], p.stderr


def _ws_messages(ws, until, timeout: float = 30.0):
    """Read a Foxglove WebSocket until until(json_or_bytes) is true; returns what was read."""
    seen = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ws.settimeout(max(0.1, deadline - time.monotonic()))
        msg = ws.recv()
        seen.append(json.loads(msg) if isinstance(msg, str) else msg)
        if until(seen[-1]):
            return seen
    raise TimeoutError(f"Foxglove server: condition not met; read {seen[:5]}")


def test_foxglove_bridge_forwards_the_suite_topics_as_cdr(ros, domain_id):
    """foxglove_bridge over DDS and a real WebSocket client (the Foxglove protocol): every
    suite topic is advertised with its ros2msg schema, and a subscribed message arrives as the
    CDR bytes that were published (deserialized back: equal). The server advertises the time
    capability and broadcasts mission time from /clock (a negative /clock is not used), and
    logs messages at mission time."""
    import websocket
    from builtin_interfaces.msg import Time
    from rclpy.serialization import deserialize_message
    from reentry_advisory.recorders.runtime import SUITE_TOPICS
    from reentry_advisory.ros import qos
    from reentry_advisory.ros.conversions import header
    from reentry_msgs.msg import StabilityAdvisory
    from rosgraph_msgs.msg import Clock

    port = lv.free_port()
    node = NodeProcess("foxglove_bridge", "-p", f"port:={port}", domain_id=domain_id)
    node.wait_for_line(lambda ln: "Foxglove WebSocket server" in ln, timeout=60)
    pub = ros.node.create_publisher(StabilityAdvisory, "/reentry/stability", qos.STREAM)
    ws = websocket.create_connection(
        f"ws://{lv.HOST}:{port}", subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"]
    )
    try:
        seen = _ws_messages(
            ws,
            lambda m: (
                isinstance(m, dict)
                and m.get("op") == "advertise"
                and any(c["topic"] == "/reentry/stability" for c in m["channels"])
            ),
        )
        info = next(m for m in seen if isinstance(m, dict) and m.get("op") == "serverInfo")
        assert "time" in info["capabilities"], info
        ads = [m for m in seen if isinstance(m, dict) and m.get("op") == "advertise"]
        channels = {c["topic"]: c for m in ads for c in m["channels"]}
        assert set(SUITE_TOPICS) | {"/rosout"} <= set(channels)
        adv = channels["/reentry/stability"]
        assert adv["encoding"] == "cdr" and adv["schemaEncoding"] == "ros2msg"
        assert adv["schemaName"] == "reentry_msgs/msg/StabilityAdvisory"
        assert "float64 window_min_p" in adv["schema"]
        ws.send(json.dumps({"op": "subscribe",
                            "subscriptions": [{"id": 7, "channelId": adv["id"]}]}))  # fmt: skip
        assert ros.spin_until(lambda: pub.get_subscription_count() >= 1, 30)
        clock = ros.node.create_publisher(Clock, "/clock", qos.CLOCK)
        # the forwarding (raw) subscription and the bridge's MissionClock
        assert ros.spin_until(lambda: clock.get_subscription_count() >= 2, 30)
        times = []

        def publish_until_broadcast(sec: int, nanosec: int) -> None:
            """Publish one /clock every 0.5 s until the server broadcasts it: the bridge's clock
            subscription is best effort with depth 1, as rclpy's, so one message may be lost."""
            want = sec * 1_000_000_000 + nanosec
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline and want not in times:
                clock.publish(Clock(clock=Time(sec=sec, nanosec=nanosec)))
                ws.settimeout(0.5)
                try:
                    while True:
                        msg = ws.recv()
                        if isinstance(msg, bytes) and msg[0] == 2:  # Time
                            times.append(struct.unpack_from("<Q", msg, 1)[0])
                except websocket.WebSocketTimeoutException:
                    pass

        publish_until_broadcast(10, 0)
        for _ in range(3):  # a negative /clock: counted, not used, never broadcast
            clock.publish(Clock(clock=Time(sec=-1)))
            time.sleep(0.5)
        publish_until_broadcast(12, 500_000_000)
        assert 10_000_000_000 in times and 12_500_000_000 in times, times
        assert set(times) == {10_000_000_000, 12_500_000_000}, times
        assert times == sorted(times), times
        sent = StabilityAdvisory(
            header=header(12.5), sequence=3, mission_time=12.5, xi=99.0, valid=True, p=0.8125,
            window_time=[0.0, 1.0], window_p=[0.8125, 0.8], window_valid=[True, True],
            window_source=[1, 2],
        )  # fmt: skip
        data = None
        deadline = time.monotonic() + 30
        while data is None and time.monotonic() < deadline:
            pub.publish(sent)
            ros.spin_until(lambda: False, timeout=0.3)
            ws.settimeout(1.0)
            try:
                msg = ws.recv()
            except websocket.WebSocketTimeoutException:
                continue
            if isinstance(msg, bytes) and msg[0] == 1:  # MessageData
                sub_id, t_ns = struct.unpack_from("<IQ", msg, 1)
                assert sub_id == 7 and t_ns == 12_500_000_000  # the latest valid /clock
                data = msg[13:]
        assert data is not None, "no message data from the bridge"
        got = deserialize_message(data, StabilityAdvisory)
        assert got == sent
    finally:
        ws.close()
        node.proc.send_signal(15)
        node.proc.wait(timeout=30)
    assert node.proc.returncode == 0, node.output
    rejected = re.search(r"(\d+) invalid /clock not used", node.output)
    assert rejected and int(rejected.group(1)) >= 1, node.output[-1000:]


def test_foxglove_layout_is_the_shipped_file_and_uses_suite_topics():
    from reentry_advisory.live.foxglove_layout import layout_json
    from reentry_advisory.recorders.runtime import SUITE_TOPICS

    shipped = ROOT / "config" / "foxglove" / "reentry_advisory_layout.json"
    assert shipped.read_text() == layout_json(), (
        "regenerate: python -m reentry_advisory.live.foxglove_layout > " + str(shipped)
    )
    text = shipped.read_text()
    topics = set(re.findall(r'"(/[a-z_/]+)[.\"]', text))
    allowed = set(SUITE_TOPICS) | {"/rosout"}
    assert topics and topics <= allowed, topics - allowed
    doc = json.loads(text)

    # the map panel follows the player's sensor_msgs/NavSatFix (a topic the bag records)
    def panels(node):
        if isinstance(node, dict):
            if node.get("type") == "panel":
                yield node
            for v in node.values():
                yield from panels(v)
        elif isinstance(node, list):
            for v in node:
                yield from panels(v)

    maps = [p["config"] for p in panels(doc) if p["panelType"] == "Map"]
    assert maps and all(m["followTopic"] == "/reentry/fix" for m in maps), maps
    assert all("/reentry/fix" in m["topicConfig"] for m in maps), maps
    plots = [p["config"] for p in panels(doc) if p["panelType"] == "Plot"]
    # the cockpit window: the latest advisory's bars against their time from now
    windows = [c for c in plots if c.get("xAxisVal") == "currentCustom"]
    assert len(windows) == 1, windows
    assert windows[0]["xAxisPath"]["value"] == "/reentry/stability.window_time[:]"
    assert [s["value"] for s in windows[0]["paths"]] == ["/reentry/stability.window_p[:]"]
    # angles are read in degrees
    angle_paths = [s["value"] for c in plots for s in c["paths"] if ".alpha" in s["value"]
                   or ".bank" in s["value"]]  # fmt: skip
    assert angle_paths and all(v.endswith(".degrees()") for v in angle_paths), angle_paths
    kinds = sorted(re.findall(r'"panelType": "(\w+)"', text))
    assert doc["version"] == 1
    assert set(kinds) == {"Plot", "StateTransitions", "Map", "Log", "DiagnosticsSummary",
                          "Indicator"}, kinds  # fmt: skip
    # the Levels panel has a lane per mode and overall
    assert sum(f'name==\\"{m}\\"' in text for m in rv.MODES) == len(rv.MODES)
