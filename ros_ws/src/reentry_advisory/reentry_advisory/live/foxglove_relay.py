"""One WebSocket port for both names of the Foxglove protocol, no ROS import.

The Foxglove SDK's server (foxglove-sdk 0.30.3, the newest release; its sources of 2026-08)
completes the WebSocket handshake only for the subprotocol ``foxglove.sdk.v1`` and answers HTTP
400 otherwise; the @foxglove/ws-protocol client (0.8) and Lichtblick builds before the new name
offer only ``foxglove.websocket.v1``.

The two names denote one protocol, on these words: the websocket.v1 specification
(foxglove/ws-protocol docs/spec.md, last version before its removal in 2025-07) says "The
current version of this document corresponds to subprotocol `foxglove.websocket.v1`. The server
must select a subprotocol with which it is compatible"; the Lichtblick change that added the new
name (lichtblick-suite/lichtblick#819) states, after Foxglove's discussion #1131, that
foxglove.sdk.v1 "is identical to foxglove.websocket.v1" for now (not promised for the long
term). For what the suite uses, the SDK sends only messages of that specification with its
layouts (serverInfo, advertise, the binary Message Data: opcode 1, u32 subscription id, u64 log
time; Time: opcode 2, u64) and takes the client's subscribe/unsubscribe; the live test
(tests/ros/test_foxglove_websocket_v1.py) holds a websocket.v1 client to the specification's
list, so an SDK upgrade that diverges fails there.

``FoxgloveRelay`` listens on the public port with tornado (a maintained WebSocket server,
already in the environment as a dependency of Dask distributed) and accepts either name; for
each client it opens a connection to the SDK's server on a private loopback port offering
``foxglove.sdk.v1`` and relays every frame in both directions unchanged (text as text, binary as
binary). It does not read the Foxglove protocol: the SDK stays its only implementation, and
its rules (per-client queue, dropping the oldest message for a slow client) hold, since the
relay reads the next message from the SDK only once the previous one was handed to the client.
A client offering neither name gets HTTP 400, as from the SDK.
"""

from __future__ import annotations

import asyncio
import socket
import threading

from tornado.httpclient import HTTPClientError
from tornado.httpserver import HTTPServer
from tornado.netutil import bind_sockets
from tornado.web import Application
from tornado.websocket import WebSocketClosedError, WebSocketHandler, websocket_connect

SDK_SUBPROTOCOL = "foxglove.sdk.v1"
SUBPROTOCOLS = (SDK_SUBPROTOCOL, "foxglove.websocket.v1")
MAX_MESSAGE_BYTES = 1 << 30  # the SDK sets no limit; a whole-entry plan is a few MB


def offered_subprotocols(headers) -> list[str]:
    """The subprotocols a handshake request offers, in the client's order of preference."""
    return [
        p.strip()
        for value in headers.get_list("Sec-WebSocket-Protocol")
        for p in value.split(",")
        if p.strip()
    ]


class _RelayHandler(WebSocketHandler):
    """One client: its frames to the SDK connection, the SDK's frames to it."""

    def initialize(self, upstream_url: str, relay: FoxgloveRelay) -> None:
        self.upstream_url = upstream_url
        self.relay = relay
        self.upstream = None
        self._pump: asyncio.Future | None = None

    def check_origin(self, origin: str) -> bool:  # noqa: ARG002 (tornado's signature)
        return True  # the Foxglove web app connects from its own origin, as to the SDK's server

    async def get(self, *args, **kwargs) -> None:
        if not any(p in SUBPROTOCOLS for p in offered_subprotocols(self.request.headers)):
            self.set_status(400)
            self.finish(f"Missing expected sec-websocket-protocol header: one of {SUBPROTOCOLS}")
            return
        await super().get(*args, **kwargs)

    def select_subprotocol(self, subprotocols: list[str]) -> str | None:
        return next((p for p in subprotocols if p in SUBPROTOCOLS), None)

    async def open(self, *args, **kwargs) -> None:  # noqa: ARG002
        try:
            self.upstream = await websocket_connect(
                self.upstream_url,
                subprotocols=[SDK_SUBPROTOCOL],
                max_message_size=MAX_MESSAGE_BYTES,
            )
        except (OSError, HTTPClientError) as exc:
            self.close(1011, f"Foxglove server unreachable: {exc}")
            return
        self.relay.clients.add(self)
        self._pump = asyncio.ensure_future(self._downstream())

    async def _downstream(self) -> None:
        upstream = self.upstream
        while (msg := await upstream.read_message()) is not None:
            try:
                await self.write_message(msg, binary=isinstance(msg, bytes))
            except WebSocketClosedError:
                break
        upstream.close()
        self.close()

    def on_message(self, message: str | bytes) -> None:
        if self.upstream is None:
            return
        try:
            self.upstream.write_message(message, binary=isinstance(message, bytes))
        except WebSocketClosedError:
            self.close(1011, "Foxglove server closed the connection")

    def on_close(self) -> None:
        self.relay.clients.discard(self)
        if self.upstream is not None:
            self.upstream.close()


class FoxgloveRelay:
    """The public ``host:port`` (0: a free one; SO_REUSEADDR, so a port in TIME_WAIT binds)
    relaying to the SDK's server on ``host:upstream_port``, served from a thread of its own.
    ``start()`` raises OSError when the port cannot be bound."""

    def __init__(self, host: str, port: int, upstream_port: int, log=None) -> None:
        self.host = host
        self.log = log  # called with one line for each refused handshake
        self.requested_port = int(port)
        self.upstream_url = f"ws://{host}:{int(upstream_port)}/"
        self.port = 0
        self.clients: set[_RelayHandler] = set()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._server: HTTPServer | None = None

    def start(self) -> FoxgloveRelay:
        sockets = bind_sockets(self.requested_port, address=self.host, family=socket.AF_INET)
        self.port = int(sockets[0].getsockname()[1])
        app = Application(
            [(r"/.*", _RelayHandler, {"upstream_url": self.upstream_url, "relay": self})],
            websocket_max_message_size=MAX_MESSAGE_BYTES,
            log_function=self._log_request,
        )
        loop = self._loop = asyncio.new_event_loop()
        ready = threading.Event()

        def serve() -> None:
            asyncio.set_event_loop(loop)
            self._server = HTTPServer(app)
            self._server.add_sockets(sockets)
            loop.call_soon(ready.set)
            loop.run_forever()
            loop.close()

        self._thread = threading.Thread(target=serve, name="foxglove_relay", daemon=True)
        self._thread.start()
        ready.wait()
        return self

    def _log_request(self, handler) -> None:
        if handler.get_status() >= 400 and self.log is not None:
            offered = offered_subprotocols(handler.request.headers) or "none"
            self.log(
                f"refused a client ({handler.request.remote_ip}) offering subprotocols "
                f"{offered}: HTTP {handler.get_status()}"
            )

    def stop(self, timeout: float = 5.0) -> None:
        loop, self._loop = self._loop, None
        if loop is None:
            return

        async def shutdown() -> None:
            self._server.stop()
            for client in list(self.clients):
                client.close(1001, "server stopping")
            await asyncio.sleep(0.2)  # the close frames go out
            rest = [t for t in asyncio.all_tasks() if t is not asyncio.current_task()]
            for t in rest:
                t.cancel()
            await asyncio.gather(*rest, return_exceptions=True)
            loop.stop()

        asyncio.run_coroutine_threadsafe(shutdown(), loop)
        self._thread.join(timeout)
