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
import time
from collections import defaultdict

import pytest
from reentry_advisory import live_view as lv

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


def _wait_port(port: int, proc: subprocess.Popen, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"launch exited ({proc.returncode}) before the server listened: {out}{err}")
        with socket.socket() as s:
            if s.connect_ex((lv.HOST, port)) == 0:
                return
        time.sleep(0.2)
    pytest.fail(f"nothing listened on {lv.HOST}:{port} within {timeout} s")


def test_a_websocket_v1_client_decodes_every_suite_topic_of_a_live_run(tmp_path, domain_id):
    import websocket
    from mcap_ros2._dynamic import generate_dynamic
    from reentry_advisory.mcap_recorder import SUITE_TOPICS

    port = lv.free_port()
    launch = subprocess.Popen(
        [sys.executable, "-m", "reentry_advisory.cli", "launch", "--start-time", "1000",
         "--end-time", "1060", "--rtf", "5", "--no-record", "--no-standby",
         "--foxglove", str(port), "--out", str(tmp_path / "run"), "--domain-id", str(domain_id)],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        _wait_port(port, launch, timeout=90)
        ws = websocket.create_connection(
            f"ws://{lv.HOST}:{port}", subprotocols=[WEBSOCKET_V1], timeout=30
        )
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
        out, err = launch.communicate(timeout=120)
    finally:
        if launch.poll() is None:
            launch.terminate()
            launch.communicate(timeout=60)
    assert launch.returncode == 0, out + err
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
        # each is logged at the mission time the bridge had when it arrived (the latest /clock)
        assert all(t_ns >= times[0] for t_ns, _ in got[topic][1:]), topic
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
