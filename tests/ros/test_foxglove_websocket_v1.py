"""`launch --foxglove` seen by a client that offers only the subprotocol `foxglove.websocket.v1`
(the default of @foxglove/ws-protocol 0.8 and of Lichtblick builds before lichtblick#819): a real
WebSocket client (websocket-client) on a live run, every message it receives decoded as the
websocket.v1 protocol describes it and every message payload with the channel's advertised
`ros2msg` schema (mcap_ros2's dynamic decoder, which knows nothing of the suite's Python types)."""

from __future__ import annotations

import json
import math
import socket
import struct
import subprocess
import sys
import threading
import time
from collections import defaultdict

import pytest
from reentry_advisory.live import live_view as lv

from tests.ros.harness import ROOT

WEBSOCKET_V1 = "foxglove.websocket.v1"
# The messages a foxglove.websocket.v1 server sends (the protocol's spec, "Sent by server");
# the suite's server needs these JSON ops and binary opcodes only.
SPEC_JSON_OPS = {"serverInfo", "status", "removeStatus", "advertise", "unadvertise"}
MESSAGE_DATA, TIME = 0x01, 0x02
# topics whose messages carry a mission_time [s] (a scalar, or the plan's array)
TIMED = (
    "/reentry/flight_state",
    "/reentry/stability",
    "/reentry/modes",
    "/reentry/handling_qualities",
)


def _lines(proc: subprocess.Popen) -> list[str]:
    """The process' output lines, read as they come (a daemon thread)."""
    lines: list[str] = []

    def read() -> None:
        for line in proc.stdout:
            lines.append(line.rstrip("\n"))

    threading.Thread(target=read, daemon=True).start()
    return lines


def _wait_line(lines: list[str], text: str, proc: subprocess.Popen, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if any(text in ln for ln in lines):
            return
        if proc.poll() is not None:
            time.sleep(0.5)  # the reader's last lines
            pytest.fail(f"launch exited ({proc.returncode}) before printing {text!r}: {lines}")
        time.sleep(0.05)
    pytest.fail(f"launch did not print {text!r} within {timeout} s: {lines}")


def test_a_websocket_v1_client_decodes_every_suite_topic_of_a_live_run(tmp_path, domain_id):
    import websocket
    from mcap_ros2._dynamic import generate_dynamic
    from reentry_advisory.recorders.runtime import SUITE_TOPICS

    port = lv.free_port()
    launch = subprocess.Popen(
        [sys.executable, "-m", "reentry_advisory.cli", "launch", "--start-time", "1000",
         "--end-time", "1060", "--rtf", "5", "--no-record", "--no-standby",
         "--foxglove", str(port), "--out", str(tmp_path / "run"), "--domain-id", str(domain_id)],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    lines = _lines(launch)
    try:
        url = f"ws://{lv.HOST}:{port}"
        _wait_line(lines, f"Foxglove WebSocket server (live): {url}", launch, timeout=90)
        # the URL is printed once the server listens: the first connection attempt succeeds
        ws = websocket.create_connection(url, subprotocols=[WEBSOCKET_V1], timeout=30)
        assert ws.getsubprotocol() == WEBSOCKET_V1
        channels: dict[int, dict] = {}  # advertised channel id -> channel
        subs: dict[int, dict] = {}  # our subscription id -> channel
        decoders: dict[int, object] = {}
        info = None
        times: list[int] = []
        got: dict[str, list] = defaultdict(list)  # topic -> (log time [ns], decoded message)
        other_ops: list[str] = []
        while True:
            try:
                msg = ws.recv()
            except (websocket.WebSocketConnectionClosedException, ConnectionError):
                break
            except websocket.WebSocketTimeoutException:
                pytest.fail("the server sent nothing for 30 s during the run")
            if msg in ("", b""):  # the close frame
                break
            if isinstance(msg, str):
                m = json.loads(msg)
                if m["op"] not in SPEC_JSON_OPS:
                    other_ops.append(m["op"])
                if m["op"] == "serverInfo":
                    info = m
                elif m["op"] == "advertise":
                    new = []
                    for c in m["channels"]:
                        assert c["encoding"] == "cdr" and c["schemaEncoding"] == "ros2msg", c
                        channels[c["id"]] = c
                        sub_id = 100 + c["id"]
                        subs[sub_id] = c
                        decoders[sub_id] = generate_dynamic(c["schemaName"], c["schema"])[
                            c["schemaName"]
                        ]
                        new.append({"id": sub_id, "channelId": c["id"]})
                    ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                continue
            opcode = msg[0]
            if opcode == TIME:
                (t_ns,) = struct.unpack_from("<Q", msg, 1)
                times.append(t_ns)
            elif opcode == MESSAGE_DATA:
                sub_id, t_ns = struct.unpack_from("<IQ", msg, 1)
                assert sub_id in subs, sub_id
                got[subs[sub_id]["topic"]].append((t_ns, decoders[sub_id](msg[13:])))
            else:
                other_ops.append(f"binary opcode {opcode}")
        ws.close()
        launch.wait(timeout=120)
    finally:
        if launch.poll() is None:
            launch.terminate()
            launch.wait(timeout=60)
    assert launch.returncode == 0, "\n".join(lines)
    assert info is not None and "time" in info["capabilities"], info
    assert not other_ops, other_ops  # every message was one the websocket.v1 spec describes
    topics = {c["topic"] for c in channels.values()}
    assert set(SUITE_TOPICS) <= topics, set(SUITE_TOPICS) - topics
    counts = {t: len(got[t]) for t in SUITE_TOPICS}
    assert all(n > 0 for n in counts.values()), counts  # the plan: re-sent on subscribe

    # mission time: the server's time messages follow /clock, within the window, never back
    assert len(times) > 10 and times == sorted(times), times[:20]
    assert 1000e9 <= times[0] and times[-1] <= 1060e9 + 1, (times[0], times[-1])
    clocks = [m.clock.sec * 10**9 + m.clock.nanosec for _, m in got["/clock"]]
    assert clocks == sorted(clocks) and set(times) <= set(clocks)
    for topic in TIMED:
        mt = [m.mission_time for _, m in got[topic]]
        assert all(math.isfinite(t) and 999.0 <= t <= 1061.0 for t in mt), (topic, mt[:5])
        assert all(b > a for a, b in zip(mt, mt[1:], strict=False)), (topic, mt[:20])
        # logged at the bridge's latest /clock when it arrived (0 before the first): never
        # earlier than its own mission time less one player step (a state may overtake its
        # /clock, another topic), never past the last time broadcast
        logged = [(t_ns, m.mission_time) for t_ns, m in got[topic]]
        zeros = [k for k, (t_ns, _) in enumerate(logged) if t_ns == 0]
        assert zeros == list(range(len(zeros))), (topic, zeros)
        late = [
            (t_ns, t) for t_ns, t in logged if t_ns and not t - 0.5 <= t_ns / 1e9 <= times[-1] / 1e9
        ]
        assert not late, (topic, late[:5])
    stab = got["/reentry/stability"][-1][1]
    assert len(stab.window_p) == len(stab.window_time) > 0
    assert all(math.isfinite(p) for p, v in zip(stab.window_p, stab.window_valid, strict=True) if v)
    plan = got["/reentry/plan"][0][1]
    assert len(plan.mission_time) == len(plan.altitude) > 1 and plan.run_id
    fix = got["/reentry/fix"][-1][1]
    assert -90.0 <= fix.latitude <= 90.0 and -180.0 <= fix.longitude <= 180.0
    assert any(s.name for _, m in got["/diagnostics"] for s in m.status)
    assert any(m.name for _, m in got["/rosout"])
    print("websocket.v1 client:", counts, f"{len(times)} time messages")


@pytest.fixture
def sdk_and_relay():
    """The SDK's server on a free port with one channel, and the relay in front of it."""
    import foxglove
    from foxglove.websocket import Capability
    from reentry_advisory.live.foxglove_relay import FoxgloveRelay

    refused: list[str] = []
    server = foxglove.start_server(name="t", port=0, capabilities=[Capability.Time])
    schema = foxglove.Schema(name="t/msg/T", encoding="ros2msg", data=b"uint8[] data")
    channel = foxglove.Channel("/t", schema=schema, message_encoding="cdr")
    relay = FoxgloveRelay(lv.HOST, 0, server.port, log=refused.append).start()
    try:
        yield server, channel, relay, refused
    finally:
        relay.stop()
        server.stop()


def _connect(port: int, subprotocols):
    import websocket

    return websocket.create_connection(
        f"ws://{lv.HOST}:{port}", subprotocols=subprotocols, timeout=10
    )


@pytest.mark.parametrize(
    ("offered", "chosen"),
    [
        (["foxglove.websocket.v1"], "foxglove.websocket.v1"),
        (["foxglove.sdk.v1"], "foxglove.sdk.v1"),
        (["foxglove.websocket.v1", "foxglove.sdk.v1"], "foxglove.websocket.v1"),
        (["x.v2", "foxglove.sdk.v1"], "foxglove.sdk.v1"),
    ],
)
def test_the_relay_negotiates_either_name_and_relays_frames_unchanged(
    sdk_and_relay, offered, chosen
):
    """Either name, the client's preference first; the SDK's frames arrive byte for byte (a
    5 MB message, as a whole-entry plan), the client's subscribe reaches the SDK."""
    server, channel, relay, _ = sdk_and_relay
    ws = _connect(relay.port, offered)
    try:
        assert ws.getsubprotocol() == chosen
        info = json.loads(ws.recv())
        assert info["op"] == "serverInfo" and info["capabilities"] == ["time"], info
        adv = json.loads(ws.recv())
        assert adv["op"] == "advertise" and adv["channels"][0]["topic"] == "/t", adv
        sub = {"id": 3, "channelId": adv["channels"][0]["id"]}
        ws.send(json.dumps({"op": "subscribe", "subscriptions": [sub]}))
        payload = bytes(range(256)) * 20_000
        deadline = time.monotonic() + 10
        msg = b""
        while time.monotonic() < deadline:  # until the SDK has seen the subscription
            channel.log(payload, log_time=42)
            ws.settimeout(0.5)
            try:
                msg = ws.recv()
                break
            except Exception:  # noqa: BLE001 (websocket-client's timeout)
                continue
        assert msg[:13] == struct.pack("<BIQ", MESSAGE_DATA, 3, 42) and msg[13:] == payload
        server.broadcast_time(7_000_000_000)
        ws.settimeout(10)
        while (msg := ws.recv())[0] != TIME:
            pass  # more copies of the payload logged while waiting for the subscription
        assert msg == struct.pack("<BQ", TIME, 7_000_000_000)
    finally:
        ws.close()


@pytest.mark.parametrize("offered", [None, ["x.v2"]])
def test_the_relay_refuses_a_client_offering_neither_name(sdk_and_relay, offered):
    import websocket

    *_, relay, refused = sdk_and_relay
    with pytest.raises(websocket.WebSocketBadStatusException) as exc:
        _connect(relay.port, offered)
    assert exc.value.status_code == 400
    deadline = time.monotonic() + 5
    while not refused and time.monotonic() < deadline:  # logged once the response is out
        time.sleep(0.05)
    assert len(refused) == 1 and "HTTP 400" in refused[0], refused


def test_the_relay_binds_a_port_in_time_wait_and_refuses_a_taken_one(sdk_and_relay):
    from reentry_advisory.live.foxglove_relay import FoxgloveRelay

    from tests.ros.test_live_view import _time_wait_port

    server, *_ = sdk_and_relay
    port = _time_wait_port()
    relay = FoxgloveRelay(lv.HOST, port, server.port).start()
    try:
        assert relay.port == port
        ws = _connect(port, ["foxglove.websocket.v1"])
        assert json.loads(ws.recv())["op"] == "serverInfo"
        ws.close()
        with pytest.raises(OSError):
            FoxgloveRelay(lv.HOST, port, server.port).start()  # taken: listening
    finally:
        relay.stop()


def test_stopping_the_relay_closes_its_clients(sdk_and_relay):
    import websocket

    server, _, relay, _ = sdk_and_relay
    ws = _connect(relay.port, ["foxglove.websocket.v1"])
    json.loads(ws.recv())
    relay.stop()
    ws.settimeout(5)
    with pytest.raises((websocket.WebSocketConnectionClosedException, ConnectionError)):
        while ws.recv() not in ("", b""):
            pass
        raise ConnectionError("closed")
    with socket.socket() as s:
        assert s.connect_ex((lv.HOST, relay.port)) != 0  # nothing listens any more


def test_the_bridge_on_a_taken_port_is_one_line_exit_2(domain_id):
    from tests.ros.harness import EXE_DIR, ros_env

    with socket.socket() as s:
        s.bind((lv.HOST, 0))
        s.listen()
        port = s.getsockname()[1]
        p = subprocess.run(
            [str(EXE_DIR / "foxglove_bridge"), "--ros-args", "-p", f"port:={port}"],
            env=ros_env(domain_id), capture_output=True, text=True, timeout=60,
        )  # fmt: skip
    lines = [ln for ln in (p.stdout + p.stderr).splitlines() if ln.strip()]
    assert p.returncode == 2 and len(lines) == 1, p.stdout + p.stderr
    assert f"127.0.0.1:{port}" in lines[0] and "Traceback" not in p.stderr


def test_the_relay_accepts_a_browser_client_of_another_origin(sdk_and_relay):
    """The Foxglove web app connects from its own origin, as the SDK's server allows."""
    import websocket

    *_, relay, _ = sdk_and_relay
    ws = websocket.create_connection(
        f"ws://{lv.HOST}:{relay.port}",
        subprotocols=["foxglove.websocket.v1"],
        origin="https://app.foxglove.dev",
        timeout=10,
    )
    try:
        assert json.loads(ws.recv())["op"] == "serverInfo"
    finally:
        ws.close()


def test_a_client_is_closed_with_a_reason_when_the_sdk_server_is_gone():
    import websocket
    from reentry_advisory.live.foxglove_relay import FoxgloveRelay

    relay = FoxgloveRelay(lv.HOST, 0, lv.free_port()).start()  # nothing listens upstream
    try:
        ws = _connect(relay.port, ["foxglove.websocket.v1"])
        ws.settimeout(10)
        opcode, frame = ws.recv_data(control_frame=True)
        assert opcode == websocket.ABNF.OPCODE_CLOSE
        assert struct.unpack("!H", frame[:2])[0] == 1011 and b"unreachable" in frame[2:]
        ws.close()
    finally:
        relay.stop()
