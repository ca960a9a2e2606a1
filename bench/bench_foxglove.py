"""Foxglove bridge: what the subprotocol relay (``foxglove_relay.FoxgloveRelay``, one port for
foxglove.sdk.v1 and foxglove.websocket.v1) costs against a client connected to the SDK's
server directly, side by side in one run (the two alternated, the same payload).

1. Latency [ms]: one StabilityAdvisory-sized CDR message (3 kB) logged on the SDK's channel
   until a subscribed websocket-client has received it, one at a time.
2. Burst throughput [messages/s]: 5,000 such messages logged back to back, received by the
   client (first log to last receipt; the SDK drops the oldest for a slow client, so the count
   received is recorded with it).
"""

from __future__ import annotations

import json
import os
import struct
import sys
import time
from pathlib import Path

from run import summarize

ROOT = Path(__file__).resolve().parents[1]
HOST = "127.0.0.1"
PAYLOAD = bytes(range(256)) * 12  # 3,072 B: a StabilityAdvisory with its 91-bar window


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.1f} {five:.1f} {fifteen:.1f}"


def _subscribed(port: int, subprotocol: str):
    import websocket

    ws = websocket.create_connection(f"ws://{HOST}:{port}", subprotocols=[subprotocol])
    json.loads(ws.recv())  # serverInfo
    adv = json.loads(ws.recv())
    sub = {"id": 1, "channelId": adv["channels"][0]["id"]}
    ws.send(json.dumps({"op": "subscribe", "subscriptions": [sub]}))
    return ws


def _latency_ms(ws, channel, n: int) -> list[float]:
    import websocket

    out = []
    ws.settimeout(0.5)
    k = 0
    while len(out) < n:
        k += 1
        t0 = time.perf_counter()
        channel.log(PAYLOAD, log_time=k)
        try:
            while True:
                msg = ws.recv()
                if struct.unpack_from("<Q", msg, 5)[0] == k:
                    break
        except websocket.WebSocketTimeoutException:
            continue  # before the subscription took effect
        out.append((time.perf_counter() - t0) * 1e3)
    return out


def _burst(ws, channel, n: int) -> tuple[float, int]:
    import websocket

    t0 = time.perf_counter()
    for k in range(n):
        channel.log(PAYLOAD, log_time=10**12 + k)
    got, t_last = 0, t0
    ws.settimeout(1.0)
    try:
        while True:
            msg = ws.recv()
            if struct.unpack_from("<Q", msg, 5)[0] >= 10**12:
                got += 1
                t_last = time.perf_counter()
                if struct.unpack_from("<Q", msg, 5)[0] == 10**12 + n - 1:
                    break
    except websocket.WebSocketTimeoutException:
        pass
    return got / (t_last - t0), got


def run(ctx) -> list[dict]:
    sys.path.insert(0, str(ROOT / "ros_ws" / "src" / "reentry_advisory"))
    import foxglove
    from reentry_advisory.live.foxglove_relay import FoxgloveRelay

    rounds = 2 if ctx.quick else 6
    n_lat, n_burst = (50, 1000) if ctx.quick else (200, 5000)
    server = foxglove.start_server(name="bench", host=HOST, port=0)
    schema = foxglove.Schema(name="b/msg/B", encoding="ros2msg", data=b"uint8[] data")
    channel = foxglove.Channel("/b", schema=schema, message_encoding="cdr")
    relay = FoxgloveRelay(HOST, 0, server.port).start()
    lat = {"direct": [], "relay": []}
    rate = {"direct": [], "relay": []}
    received = {"direct": [], "relay": []}
    try:
        for _ in range(rounds):
            for kind, port, proto in (
                ("direct", server.port, "foxglove.sdk.v1"),
                ("relay", relay.port, "foxglove.websocket.v1"),
            ):
                ws = _subscribed(port, proto)
                try:
                    lat[kind] += _latency_ms(ws, channel, n_lat)
                    r, got = _burst(ws, channel, n_burst)
                    rate[kind].append(r)
                    received[kind].append(got)
                finally:
                    ws.close()
                time.sleep(0.2)
    finally:
        relay.stop()
        server.stop()
    load = _load()
    direct_lat = summarize(lat["direct"], "ms", "x")["median"]
    direct_rate = summarize(rate["direct"], "messages/s", "x")["median"]
    return [
        summarize(
            lat["relay"], "ms", "Foxglove message latency through the relay (websocket.v1)",
            reference={"name": "client on the SDK's server directly (sdk.v1)",
                       "median": direct_lat},
            ratio=direct_lat / summarize(lat["relay"], "ms", "x")["median"],
            ratio_definition="direct / relay (1: no cost)",
            notes=f"3 kB messages one at a time; {load}",
        ),
        summarize(
            rate["relay"], "messages/s", "Foxglove burst throughput through the relay",
            reference={"name": "client on the SDK's server directly", "median": direct_rate},
            ratio=summarize(rate["relay"], "messages/s", "x")["median"] / direct_rate,
            ratio_definition="relay / direct (1: no cost)",
            notes=f"{n_burst} x 3 kB logged back to back; received per burst: relay "
            f"{received['relay']}, direct {received['direct']}; {load}",
        ),
    ]  # fmt: skip
