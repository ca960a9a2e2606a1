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
import time
from pathlib import Path

import pytest
from reentry_advisory import live_view as lv
from reentry_advisory import rerun_review as rv
from reentry_advisory import review_columns

from reentry_gms.review import geometry
from reentry_gms.review import steps as review_steps
from tests.ros.browser import (
    browser_problem,
    chromium,
    color_count,
    screenshot_when_stable,
    served_rrd,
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


@pytest.mark.slow
def test_web_viewer_shows_the_live_review_and_a_recording_file_in_chromium(tmp_path):
    """Live: a ReviewRecording streams (its GrpcSink) into `rerun --serve-web` on 127.0.0.1, as
    the rerun_recorder does under `launch --view`; headless Chromium opens the printed URL and
    every view of the blueprint shows its data (pixel checks on the view regions). A file:
    `rerun --serve-web FILE.rrd` (how a finished review is shared), the same views, in the same
    browser (one Chromium: the viewer's wasm is compiled once)."""
    _skip_without_browser()
    rrd = tmp_path / "r.rrd"
    rv.record_steps(rrd, review_steps.synthetic_steps(80))
    viewer = lv.RerunWebViewer(lv.free_port(), log_file=tmp_path / "web.log").start()
    try:
        assert viewer.url.startswith("http://127.0.0.1:") and "&renderer=webgl" in viewer.url
        rv.record_steps(
            tmp_path / "live.rrd", review_steps.synthetic_steps(80), live_url=viewer.grpc_url
        )
        with served_rrd(rrd) as file_url, chromium() as browser:
            live_png = tmp_path / "web_live.png"
            shot, console = _page_views(browser, viewer.url, live_png)
            assert not _missing_views(shot)
            file_shot, _ = _page_views(browser, file_url, tmp_path / "web_file.png")
            assert not _missing_views(file_shot)
    finally:
        viewer.stop()
    offline = ("font", "ERR_NAME_NOT_RESOLVED", "ERR_INTERNET_DISCONNECTED")  # tiles, web fonts
    errors = [c for c in console if c.startswith("error") and not any(o in c for o in offline)]
    print("\n".join(errors[:20]))  # shown in the test output; harmless offline loads left out
    _docs_copy(live_png, "review_web_live.png")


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
    from reentry_advisory import qos
    from reentry_advisory.conversions import header
    from reentry_advisory.mcap_recorder import SUITE_TOPICS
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
    from reentry_advisory.foxglove_layout import layout_json
    from reentry_advisory.mcap_recorder import SUITE_TOPICS

    shipped = ROOT / "config" / "foxglove" / "reentry_advisory_layout.json"
    assert shipped.read_text() == layout_json(), (
        "regenerate: python -m reentry_advisory.foxglove_layout > " + str(shipped)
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
