"""Live viewing of a run (``reentry-advisory launch --view`` / ``--foxglove``), no ROS import.

- ``RerunWebViewer``: the ``rerun`` CLI of this interpreter's rerun-sdk started as
  ``rerun --serve-web --bind 127.0.0.1``: a gRPC proxy that the rerun_recorder streams the review
  into (its ``live_url`` parameter; the same recording and blueprint as the .rrd) and the web
  viewer over HTTP. ``url`` is the page to open: ``http://127.0.0.1:W/?url=rerun+http://...&renderer=webgl``.
  (``rr.serve_grpc``/``rr.serve_web_viewer`` of the SDK bind 0.0.0.0 and take no address.)
- ``choose_port``: a port already taken is one line naming it and the run goes on without that
  live view, unless the user asked for that specific port (then ``LivePortError``, exit 2).
- ``announce_when_listening``: the Foxglove server's URL is printed once its port accepts
  connections (the bridge node listens seconds after the launch is planned).
Everything binds 127.0.0.1 only.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from urllib.parse import quote

from reentry_advisory.ros.processes import stop_process_group
from reentry_gms.errors import InputError
from reentry_gms.io import safe_paths

HOST = "127.0.0.1"
DEFAULT_WEB_PORT = 9090  # Rerun's default web-viewer port
DEFAULT_FOXGLOVE_PORT = 8765  # Foxglove's default WebSocket port
# The page cannot keep up in software rendering (0.18-0.92 mission s per wall s measured); the
# viewer's top bar shows by how much, which the browser test checks against the readout.
LAG_NOTE = '(its top bar shows how far it trails the run: "N s latency")'


class LivePortError(InputError):
    """A live-view port the user asked for is taken (exit code 2)."""


def port_free(port: int, host: str = HOST) -> bool:
    """True when a server can listen on ``host:port`` now (TCP). SO_REUSEADDR, as the servers
    themselves bind (tokio, Rerun): a port whose last connections are in TIME_WAIT is free, one
    that something listens on is not."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, int(port)))
        except OSError:
            return False
    return True


def free_port(host: str = HOST) -> int:
    with socket.socket() as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def choose_port(requested: int | None, default: int, what: str, log=print) -> int | None:
    """The port to serve ``what`` on: ``requested`` (taken: LivePortError) or ``default``
    (taken: one line, None: the run goes on without it)."""
    port = default if requested is None else int(requested)
    if port_free(port):
        return port
    if requested is not None:
        raise LivePortError(f"{what}: port {port} on {HOST} is already in use")
    log(f"launch: {what}: port {port} on {HOST} is already in use; running without it")
    return None


def rerun_cli() -> str:
    here = Path(sys.executable).parent / "rerun"
    return str(here) if here.is_file() else "rerun"


def _wait_listening(port: int, proc: subprocess.Popen, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"rerun --serve-web exited with code {proc.returncode}")
        with socket.socket() as s:
            s.settimeout(0.5)
            if s.connect_ex((HOST, port)) == 0:
                return
        time.sleep(0.2)
    raise RuntimeError(f"rerun --serve-web: nothing listening on {HOST}:{port} after {timeout} s")


def viewer_page(web_port: int, grpc_url: str) -> str:
    """The web viewer's URL on ``web_port`` showing the stream or file served at ``grpc_url``
    (WebGL renderer: works without a GPU)."""
    return f"http://{HOST}:{int(web_port)}/?url={quote(grpc_url, safe='')}&renderer=webgl"


class RerunWebViewer:
    """``rerun --serve-web`` on 127.0.0.1: web viewer on ``web_port``, gRPC proxy on
    ``grpc_port`` (a free one by default). ``stop()`` ends its whole process group (the
    ``rerun`` wrapper starts the real binary as a child)."""

    def __init__(
        self, web_port: int, grpc_port: int | None = None, log_file: Path | None = None
    ) -> None:
        self.web_port = int(web_port)
        self.grpc_port = int(grpc_port or free_port())
        self.log_file = log_file
        self.proc: subprocess.Popen | None = None

    @property
    def grpc_url(self) -> str:
        return f"rerun+http://{HOST}:{self.grpc_port}/proxy"

    @property
    def url(self) -> str:
        """The page to open; ``renderer=webgl``: with a software renderer (no GPU) the web
        viewer's default WebGPU path crashes ("Rerun has crashed": createBuffer of 32 MiB too
        large), its WebGL path draws."""
        return viewer_page(self.web_port, self.grpc_url)

    def start(self, timeout: float = 60.0) -> RerunWebViewer:
        cmd = [
            rerun_cli(), "--serve-web", "--bind", HOST, "--port", str(self.grpc_port),
            "--web-viewer-port", str(self.web_port), "--hide-welcome-screen",
        ]  # fmt: skip
        env = dict(os.environ, RERUN_ANALYTICS="0", RUST_LOG=os.environ.get("RUST_LOG", "warn"))
        out = safe_paths.open_output(self.log_file, "wb") if self.log_file else subprocess.DEVNULL
        try:
            self.proc = subprocess.Popen(
                cmd, stdout=out, stderr=subprocess.STDOUT, env=env, start_new_session=True
            )
        finally:
            if out is not subprocess.DEVNULL:
                out.close()
        try:
            _wait_listening(self.grpc_port, self.proc, timeout)
            _wait_listening(self.web_port, self.proc, timeout)
        except RuntimeError:
            self.stop()
            raise
        return self

    def stop(self) -> None:
        p, self.proc = self.proc, None
        if p is not None:
            stop_process_group(p, 5.0, (signal.SIGTERM, signal.SIGKILL))


def start_live_views(opts, out: Path, rerun_params: list[str] | None, log=print):
    """--view: start the Rerun web viewer and stream the review into it (``rerun_params``: the
    rerun_recorder's parameters, given its live_url; None: not installed); --foxglove: the
    bridge node (stopped with the recorders), its URL printed once it listens. A default port
    that is taken: one line, no live view; a port the user asked for that is taken:
    LivePortError (exit 2). Returns (the viewer or None, [("foxglove_bridge", parameters)] or
    [])."""
    viewer, extra = None, []
    if opts.view and rerun_params is None:
        log("launch: --view: the rerun_recorder is not installed; running without it")
    elif opts.view and (port := choose_port(opts.view_port, DEFAULT_WEB_PORT, "--view", log)):
        out.joinpath("logs").mkdir(parents=True, exist_ok=True)
        viewer = RerunWebViewer(port, log_file=out / "logs" / "rerun_web.log")
        try:
            viewer.start()
        except RuntimeError as exc:
            log(f"launch: --view: {exc}; running without it")
            viewer = None
        else:
            rerun_params.append(f"live_url:={viewer.grpc_url}")
            log(f"launch: Rerun web viewer (live): {viewer.url} {LAG_NOTE}")
    if opts.foxglove and (
        port := choose_port(opts.foxglove_port, DEFAULT_FOXGLOVE_PORT, "--foxglove", log)
    ):
        extra.append(("foxglove_bridge", [f"port:={port}"]))
        announce_when_listening(
            port, f"launch: Foxglove WebSocket server (live): ws://{HOST}:{port}", log
        )
    return viewer, extra


def announce_when_listening(
    port: int, line: str, log=print, timeout: float = 120.0, poll: float = 0.1
) -> threading.Thread:
    """Log ``line`` once something accepts connections on ``HOST:port`` (the bridge starts
    seconds after the launch plan is made: a URL printed then was refused), from a daemon
    thread; after ``timeout`` [s wall] nothing (the launcher reports a live view that died)."""

    def wait() -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with socket.socket() as s:
                s.settimeout(1.0)
                if s.connect_ex((HOST, int(port))) == 0:
                    log(line)
                    return
            time.sleep(poll)

    t = threading.Thread(target=wait, name=f"announce {port}", daemon=True)
    t.start()
    return t
