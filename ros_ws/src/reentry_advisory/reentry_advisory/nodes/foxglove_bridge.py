"""foxglove_bridge: the suite's topics live on a Foxglove WebSocket server (foxglove-sdk).

Raw (serialized CDR) subscriptions to the suite's topics (the mcap_recorder's list, /rosout
included for the log panel); every message is forwarded byte for byte on a Foxglove channel of
the same name, message encoding ``cdr``, schema ``ros2msg`` with the full definition (the text
rosbag2 stores, ``mcap_bag.message_definition``), so the Foxglove app decodes the suite's own
types without a ROS install. The server advertises the ``time`` capability and broadcasts
mission time from /clock, and logs every message at the latest mission time (0 before the first
/clock), so a client's playhead and plots follow mission time as a replayed bag's do; a /clock
that the suite's clock check refuses (``mission_clock.MissionClock``) is counted, not used.
The server binds 127.0.0.1 only;
open Foxglove, "Open connection", ``ws://127.0.0.1:8765``, and import
``config/foxglove/reentry_advisory_layout.json``. The latched plan is sent again to each client
that subscribes to it (Foxglove channels keep no history).

Subprotocols: the port accepts ``foxglove.sdk.v1`` (current Foxglove; Lichtblick since
lichtblick#819) and ``foxglove.websocket.v1`` (@foxglove/ws-protocol 0.8, older Lichtblick). The
SDK's server accepts only the first (one constant in its handshake, in 0.30.3, the newest
release, and in its sources) and takes no option for it; the two names denote the same protocol
for all the suite uses (``foxglove_relay`` says on whose word). So the SDK serves on a private
loopback port and ``FoxgloveRelay`` (tornado) owns the public port, accepts either name and
relays the frames unchanged: one implementation of the protocol (the SDK's), one port for
every client. Not chosen: a second server for websocket.v1 on another port (foxglove-websocket
0.1.4, deprecated upstream: two implementations, a second port to tell users of), or the
protocol written here by hand.

Parameters: port (8765), topics (default: the suite's eight and /rosout).
A port that cannot be bound: one error line naming it, exit code 2 (the launcher checks the port
first and runs without the bridge when it is taken).
"""

from __future__ import annotations

import sys
import time

import foxglove
from foxglove.websocket import Capability

from reentry_advisory.bag.bag_schema import message_definition
from reentry_advisory.live.foxglove_relay import SUBPROTOCOLS, FoxgloveRelay
from reentry_advisory.live.live_view import DEFAULT_FOXGLOVE_PORT, HOST
from reentry_advisory.recorders.runtime import CHATTER, SUITE_TOPICS, recording_qos
from reentry_advisory.ros import parameters
from reentry_advisory.ros.mission_clock import MissionClock
from reentry_advisory.ros.suite_node import SuiteNode
from reentry_gms.errors import InputError

LATCHED_TOPICS = ("/reentry/plan",)


class BridgePortError(InputError):
    pass


class _Listener(foxglove.ServerListener):
    """Re-sends the last latched message when a client subscribes to its channel."""

    def __init__(self, bridge: FoxgloveBridge) -> None:
        self.bridge = bridge

    def on_subscribe(self, client, channel) -> None:  # noqa: ARG002 (protocol signature)
        last = self.bridge.latched.get(channel.topic)
        if last is not None:
            self.bridge.channels[channel.topic].log(last[0], log_time=last[1])


PARAMETERS = {
    "port": parameters.Spec(
        DEFAULT_FOXGLOVE_PORT,
        "[port number] TCP port of the WebSocket server on 127.0.0.1",
        (1, 65535),
        read_only=True,
    ),
    "topics": parameters.Spec(list(SUITE_TOPICS), "suite topics bridged", read_only=True),
}


class FoxgloveBridge(SuiteNode):
    def __init__(self) -> None:
        super().__init__("foxglove_bridge")
        # the node clock and the server's time from a validated /clock
        self.mission = MissionClock(self, on_accept=self._mission_time, polled=False)
        p = parameters.declare(self, PARAMETERS)
        port = p["port"]
        topics = SUITE_TOPICS
        self.last_rx = time.monotonic()
        self.forwarded = 0
        self.channels: dict[str, foxglove.Channel] = {}
        self.latched: dict[str, tuple[bytes, int]] = {}
        self.mission_ns = 0  # latest valid /clock [ns]: the log time of what is forwarded
        # the SDK's server on a free private port; the relay on the public one
        self.server = foxglove.start_server(
            name="reentry_advisory",
            host=HOST,
            port=0,
            capabilities=[Capability.Time],
            server_listener=_Listener(self),
        )
        self.relay = FoxgloveRelay(HOST, port, self.server.port, log=self.get_logger().warning)
        try:
            self.relay.start()
        except OSError as exc:
            self.server.stop()
            raise BridgePortError(
                f"foxglove_bridge: cannot serve on {HOST}:{port}: {exc.strerror or exc}"
            ) from None
        for topic in [str(t) for t in p["topics"]]:
            if topic not in topics:
                self.get_logger().warning(f"{topic}: not a suite topic, not bridged")
                continue
            msg_type, type_name, profile = topics[topic]
            schema = foxglove.Schema(
                name=type_name, encoding="ros2msg", data=message_definition(type_name).encode()
            )
            self.channels[topic] = foxglove.Channel(topic, schema=schema, message_encoding="cdr")
            self.create_subscription(
                msg_type,
                topic,
                lambda data, _info, t=topic: self._forward(t, data),
                recording_qos(profile),
                raw=True,
            )
        self.get_logger().info(
            f"Foxglove WebSocket server on ws://{HOST}:{self.relay.port} "
            f"({len(self.channels)} topics; subprotocols {', '.join(SUBPROTOCOLS)})"
        )

    def _mission_time(self, ns: int) -> None:
        self.mission_ns = ns
        self.server.broadcast_time(ns)

    def _forward(self, topic: str, data: bytes) -> None:
        if topic not in CHATTER:  # status and log chatter do not hold a drain up
            self.last_rx = time.monotonic()
        self.channels[topic].log(bytes(data), log_time=self.mission_ns)
        if topic in LATCHED_TOPICS:
            self.latched[topic] = (bytes(data), self.mission_ns)
        self.forwarded += 1

    def close(self) -> None:
        self.relay.stop()
        self.server.stop()
        self.get_logger().info(
            f"forwarded {self.forwarded} messages; {self.mission.rejected} invalid /clock not used"
        )


def main(args: list[str] | None = None) -> int:
    from reentry_advisory.recorders.runtime import run_recorder

    return run_recorder(FoxgloveBridge, args)


if __name__ == "__main__":
    sys.exit(main())
