"""The suite's launcher: every node executable as its own OS process, as ``ros2 launch`` would.

Order of events (``reentry-advisory launch``):

1. Start gms_analyzer, hq_monitor, the recorders (mcap_recorder, rerun_recorder; skipped with a
   warning when their module is not installed, or with --no-record) and trajectory_player
   (``start_paused``, ``exit_at_end``), all with ``--params-file config/advisory.yaml`` and
   ``use_sim_time``, on one ROS domain with discovery kept on localhost. Each child dies with
   the launcher (its own process group, and PR_SET_PDEATHSIG set by the child: see lifeline.py).
2. Wait until the analyzer and the monitor have analysed the plan (their "plan analysed" log line)
   and the graph shows the analyzer subscribed to /reentry/flight_state and the monitor to
   /reentry/modes (recorders: subscribed to something), then call ``/trajectory_player/resume``.
3. Wait for the player to finish the entry (it exits 0 after "end of trajectory ... (N states)"),
   then until the analyzer and the monitor have published N messages (drained). Meanwhile a
   crashed analyzer or monitor is restarted (back-off, counted); a recorder that dies is
   reported and the run goes on (it ends failed, with what was lost).
4. Shut down the producers first (player, analyzer, monitor: each prints its final counts), then
   wait until each recorder has received what was published on its topics (``record_timeout_s``,
   a reported failure when it runs out), then stop the recorders (they drain and finish files).
5. Accounting: per topic, published / received by the analyzer and the monitor / in the bag /
   in the .rrd, read back from the files; every shortfall is a LOSS line and exit 1. The table
   goes to ``<out>/run_summary.json`` too.

A first Ctrl-C (SIGINT, SIGTERM, SIGHUP) stops the run this way; a second one during the
shutdown stops the recorders at once (files still finished) and the summary says what is missing.
A node that exits with a non-zero code is reported by name with its last log lines (2 for bad
input, else 1).
"""

from __future__ import annotations

import collections
import importlib.util
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from reentry_advisory.lifeline import LIFELINE_ENV
from reentry_advisory.standby import GO_LINE, READY_TEXT, STANDBY_ENV
from reentry_gms.errors import InputError
from reentry_gms.io import safe_paths
from reentry_gms.paths import config_dir

PACKAGE = "reentry_advisory"
RECORDERS = ("mcap_recorder", "rerun_recorder")
PRODUCERS = ("trajectory_player", "gms_analyzer", "hq_monitor")
RESTARTABLE = ("gms_analyzer", "hq_monitor")
END_LINE = re.compile(r"end of trajectory at t = ([-\d.]+) s \((\d+) states\)")
# A node's final counts, logged "[INFO] [time] [name]: summary: {json}" (diagnostics.report_summary;
# the name with its namespace, dotted, when namespaced). RCUTILS_CONSOLE_OUTPUT_FORMAT is fixed
# for the children (node_env), so a user's own format cannot hide it.
SUMMARY_LINE = re.compile(r"\[(?:\w+\.)*(\w+)\]: summary: (\{.*\})\s*$")
CONSOLE_FORMAT = "[{severity}] [{time}] [{name}]: {message}"
STOP_SIGNAL_WAIT_S = 3.0
PRODUCER_STOP_WAIT_S = 10.0
# [s] no published state for this long is a stalled player (at its end it waits up to 30 s for
# its readers' acknowledgements, publishing nothing: longer than that).
PLAYER_STALL_S = 45.0
# [s] no recorder received anything new for this long while behind: what is missing is lost.
RECORDER_STALL_S = 60.0
# [s] delay before a restart after 0, 1, 2, ... earlier deaths in a row, each within
# STABLE_RUN_S of its process' start (a crash loop); a node that ran longer restarts at once.
RESTART_BACKOFF_S = (0.0, 1.0, 2.0, 4.0, 8.0)
STABLE_RUN_S = 30.0
# [s wall] after a standby was promoted, its successor starts this much later: its imports and
# model build must not take the CPU from the promoted node while it catches up.
NEXT_STANDBY_DELAY_S = 5.0
SPARE_RETIRE_WAIT_S = 2.0  # [s] for a retired standby to exit on end of stdin, then SIGINT

# Which recorder takes which topic (the launcher waits for these counts before stopping it).
RECORDER_TOPICS = {
    "mcap_recorder": (
        "/reentry/plan",
        "/clock",
        "/reentry/flight_state",
        "/reentry/fix",
        "/reentry/stability",
        "/reentry/modes",
        "/reentry/handling_qualities",
    ),
    "rerun_recorder": (
        "/reentry/flight_state",
        "/reentry/stability",
        "/reentry/modes",
        "/reentry/handling_qualities",
    ),
}
RECORDER_STATUS = {r: f"reentry_advisory: {r}" for r in RECORDERS}


class LaunchError(Exception):
    """A node failed; str() names it and shows its last log lines."""

    def __init__(self, message: str, exit_code: int = 1):
        super().__init__(message)
        self.exit_code = exit_code


def exe_dir() -> Path:
    """install/reentry_advisory/lib/reentry_advisory (what `ros2 run` looks in)."""
    from ament_index_python.packages import get_package_prefix

    return Path(get_package_prefix(PACKAGE)) / "lib" / PACKAGE


def default_params_file() -> Path:
    """share/reentry_advisory/config/advisory.yaml through the ament index (the installed copy
    of config/advisory.yaml); the repository's config/ where the package is not installed."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        installed = Path(get_package_share_directory(PACKAGE)) / "config" / "advisory.yaml"
    except PackageNotFoundError:
        installed = None
    return (
        installed
        if installed is not None and installed.is_file()
        else config_dir() / "advisory.yaml"
    )


def own_domain_id() -> int:
    """A domain of its own where ROS_DOMAIN_ID is not set: 43..101 (inside the 0..101 the ROS 2
    docs recommend, away from 0 and env.sh's default 42)."""
    return 43 + os.getpid() % 59


def domain_id_from_env() -> int | None:
    """An exported ROS_DOMAIN_ID (None if unset or empty); not an integer in 0..232: InputError."""
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return None
    if not text.isdigit() or int(text) > 232:
        raise InputError(f"ROS_DOMAIN_ID={text!r}: must be an integer in 0..232")
    return int(text)


def dds_env(network: bool = False) -> dict[str, str | None]:
    """The DDS variables of a run (None: removed from the environment).

    Localhost (the default): config/fastdds_localhost.xml (shared memory and loopback UDP only,
    initial peers 127.0.0.1, no multicast), and no ROS_STATIC_PEERS, discovery server or
    ROS_LOCALHOST_ONLY, whatever the calling shell says. The discovery range is SYSTEM_DEFAULT
    (the profile decides): rmw_fastrtps' LOCALHOST range adds a UDP transport of its own on every
    interface (sockets on 0.0.0.0 and the eth0 address, measured), which the profile's loopback
    allowlist would not cover. Network (``--network``): discovery range SUBNET, the caller's
    FASTRTPS_DEFAULT_PROFILES_FILE or config/fastdds_network.xml (the builtin transports on
    every interface), ROS_STATIC_PEERS as the caller set it."""
    if network:
        profile = os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE") or str(
            config_dir() / "fastdds_network.xml"
        )
        return {
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
            "FASTRTPS_DEFAULT_PROFILES_FILE": profile,
        }
    return {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT",
        "FASTRTPS_DEFAULT_PROFILES_FILE": str(config_dir() / "fastdds_localhost.xml"),
        "ROS_LOCALHOST_ONLY": None,
        "FASTDDS_DEFAULT_PROFILES_FILE": None,
        "ROS_STATIC_PEERS": None,
        "ROS_DISCOVERY_SERVER": None,
        "ROS_SUPER_CLIENT": None,
    }


def apply_env(env: dict | os._Environ, changes: dict[str, str | None]) -> None:
    for key, value in changes.items():
        if value is None:
            env.pop(key, None)
        else:
            env[key] = value


def node_env(domain_id: int, network: bool = False) -> dict[str, str]:
    env = dict(os.environ)  # keeps the ROS wheels' bootstrap variables (see notes)
    env.update(
        ROS_DOMAIN_ID=str(domain_id),
        PYTHONUNBUFFERED="1",
        RCUTILS_LOGGING_BUFFERED_STREAM="0",
        RCUTILS_CONSOLE_OUTPUT_FORMAT=CONSOLE_FORMAT,
    )
    env[LIFELINE_ENV] = str(os.getpid())  # the child dies with this process (lifeline.py)
    apply_env(env, dds_env(network))
    return env


def stop_process_group(proc: subprocess.Popen, wait_s: float = STOP_SIGNAL_WAIT_S) -> int | None:
    """Stop a process started with ``start_new_session``: SIGINT to its group, again after
    ``wait_s`` (Jazzy sometimes ignores the first), then SIGKILL. Returns its exit code."""
    for sig in (signal.SIGINT, signal.SIGINT, signal.SIGKILL):
        if proc.poll() is not None:
            break
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=wait_s)
        except subprocess.TimeoutExpired:
            continue
    return proc.returncode


@dataclass
class Child:
    """One node process; its output goes to a log file and a ring buffer of the last lines."""

    name: str
    cmd: list[str]
    env: dict[str, str]
    log_path: Path
    echo: bool = False
    stdin_pipe: bool = False  # a warm standby waits for a line on it (standby.py)
    proc: subprocess.Popen | None = None
    tail: collections.deque = field(default_factory=lambda: collections.deque(maxlen=400))
    log_error: str = ""
    _reader: threading.Thread | None = None

    def start(self) -> None:
        try:
            self.log_path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            self.log_error = f"{self.log_path.parent}: {exc.strerror or exc}"
        self.proc = subprocess.Popen(
            self.cmd,
            env=self.env,
            stdin=subprocess.PIPE if self.stdin_pipe else None,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            errors="replace",
            start_new_session=True,  # a Ctrl-C at the terminal reaches the launcher only
        )
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        """Every line into the ring buffer (always) and the log file (while it can be written:
        a full disk must not stop the reading, or the child would block on its stdout)."""
        assert self.proc is not None and self.proc.stdout is not None
        log = None
        if not self.log_error:
            try:
                log = safe_paths.open_output(self.log_path, "w")
            except OSError as exc:
                self.log_error = f"{self.log_path}: {exc.strerror or exc}"
        for line in self.proc.stdout:
            line = line.rstrip("\n")
            self.tail.append(line)
            if log is not None:
                try:
                    log.write(line + "\n")
                    log.flush()
                except OSError as exc:
                    self.log_error = f"{self.log_path}: {exc.strerror or exc}"
                    log = None
            if self.echo:
                print(f"[{self.name}] {line}", flush=True)
        if log is not None:
            try:
                log.close()
            except OSError:
                pass

    def lines(self) -> list[str]:
        return list(self.tail)

    def find(self, pattern: re.Pattern | str) -> re.Match | None:
        rx = re.compile(pattern) if isinstance(pattern, str) else pattern
        for line in self.lines():
            m = rx.search(line)
            if m:
                return m
        return None

    def summary(self) -> dict | None:
        """The node's final counts: its last ``[name] summary: {json}`` line."""
        if self._reader is not None and self.returncode is not None:
            self._reader.join(timeout=5)
        for line in reversed(self.lines()):
            m = SUMMARY_LINE.search(line)
            if m and m.group(1) == self.name:
                try:
                    return json.loads(m.group(2))
                except json.JSONDecodeError:
                    return None
        return None

    @property
    def returncode(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    def cpu_s(self) -> float | None:
        """The running process' CPU time so far (user + system) [s], from /proc; None if gone."""
        if self.proc is None or self.proc.poll() is not None:
            return None
        try:
            fields = Path(f"/proc/{self.proc.pid}/stat").read_text().rpartition(")")[2].split()
        except OSError:
            return None
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    def last_lines(self, n: int = 15) -> str:
        if self._reader is not None and self.returncode is not None:
            self._reader.join(timeout=2)
        return "\n".join(f"    {line}" for line in self.lines()[-n:])

    def send_line(self, text: str) -> bool:
        """One line to the child's stdin pipe; False if it cannot take it (exited)."""
        if self.proc is None or self.proc.stdin is None or self.returncode is not None:
            return False
        try:
            self.proc.stdin.write(text + "\n")
            self.proc.stdin.flush()
        except (OSError, ValueError):
            return False
        return True

    def close_stdin(self) -> None:
        if self.proc is not None and self.proc.stdin is not None:
            try:
                self.proc.stdin.close()
            except OSError:
                pass

    def signal(self, sig: int) -> None:
        if self.proc is not None and self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                pass

    def stop(self, wait_s: float = STOP_SIGNAL_WAIT_S) -> int | None:
        """SIGINT, again after ``wait_s`` (Jazzy sometimes ignores the first), then SIGKILL."""
        if self.proc is None:
            return None
        stop_process_group(self.proc, wait_s)
        self.close_stdin()
        if self._reader is not None:
            self._reader.join(timeout=5)
        return self.proc.returncode


@dataclass
class LaunchOptions:
    trajectory: str = ""
    rate_hz: float | None = None
    rtf: float | None = None
    out: Path = Path("bags")
    record: bool = True
    domain_id: int | None = None
    params_file: Path | None = None
    start_time: float | None = None
    end_time: float | None = None
    # summary.json of `reentry-gms dispersion` of the trajectory: the analyzer's and monitor's
    # dispersion_summary (checked against the trajectory and the model before any node starts)
    dispersion_summary: Path | None = None
    verbose: bool = False
    network: bool = False  # discovery beyond localhost (dds_env)
    view: bool = False  # serve the Rerun web viewer live (live_view.RerunWebViewer)
    view_port: int | None = None  # its HTTP port (None: live_view.DEFAULT_WEB_PORT)
    foxglove: bool = False  # start foxglove_bridge (Foxglove WebSocket server)
    foxglove_port: int | None = None  # None: live_view.DEFAULT_FOXGLOVE_PORT
    ready_timeout_s: float = 120.0
    drain_timeout_s: float = 10.0
    # [s] most the recorders may take, after the producers stopped, to receive everything
    # published; running out of it is a reported failure (LOSS lines, exit 1).
    record_timeout_s: float = 300.0
    # Extra -p NAME:=VALUE per node (tests: e.g. a recorder made slow with test_delay_s).
    node_params: dict[str, list[str]] = field(default_factory=dict)
    # Extra topics for the bag (--record-topic), besides the suite's and /rosout.
    record_topics: list[str] = field(default_factory=list)
    max_restarts: int = len(RESTART_BACKOFF_S)
    standby: bool = True  # keep a warm spare of the analyzer and the monitor (standby.py)
    strict: bool = False  # unknown params-file keys are errors (exit 2), not warnings


@dataclass
class Incarnation:
    """What a crashed process of a restarted node had done (its last /diagnostics counters)."""

    counters: dict[str, str]
    exit_code: int | None


class Launcher:
    def __init__(self, opts: LaunchOptions, log=print):
        self.opts = opts
        self.log = log
        self.domain_id = next(
            d for d in (opts.domain_id, domain_id_from_env(), own_domain_id()) if d is not None
        )
        self.params = Path(opts.params_file or default_params_file())
        self.out = Path(opts.out)
        self.summary_path = self.out / "hq_summary.json"
        self.analyzer_summary_path = self.out / "analyzer_summary.json"
        self.run_summary_path = self.out / "run_summary.json"
        self.children: dict[str, Child] = {}
        self.params_of: dict[str, list[str]] = {}
        self.diag: dict[str, dict[str, str]] = {}
        self.ros = None
        self.failures: list[str] = []  # what went wrong, for the summary (besides LOSS)
        self.restarts: dict[str, int] = collections.Counter()
        self.past: dict[str, list[Incarnation]] = collections.defaultdict(list)
        self._pending_restart: dict[str, float] = {}  # name -> monotonic time to restart at
        self.spares: dict[str, Child] = {}  # name -> its warm standby process (standby.py)
        self._spare_due: dict[str, float] = {}  # name -> monotonic time to start a new standby
        self.spares_lost: dict[str, int] = collections.Counter()  # standbys that died waiting
        self.promoted: dict[str, int] = collections.Counter()  # restarts by promotion
        self.processes: dict[str, int] = collections.Counter()  # processes started per node
        self.played = False  # the player was resumed
        self.started_at: dict[str, float] = {}  # name -> monotonic start of its current process
        self.crash_streak: dict[str, int] = collections.Counter()  # deaths in a row (back-off)
        self.announced: set[int] = set()  # pids of standbys whose readiness was logged
        self.recorders_dead: dict[str, int | None] = {}
        self.stopping = False
        self.hurry = False
        self.interrupted = False
        self.signals = 0
        self.n_states: int | None = None
        self.play_s = self.drain_s = self.record_s = self.effective_rtf = 0.0
        self.cpu_at_play: dict[str, float | None] = {}
        self.report: dict = {}
        self.viewer = None  # live_view.RerunWebViewer while --view serves
        self.live_nodes: list[tuple[str, list[str]]] = []  # --foxglove: the bridge
        self.dispersion: list[str] = []  # dispersion_summary:=F of analyzer and monitor

    # ---- processes ----------------------------------------------------------------------------
    def _cmd(self, exe: str, *params: str) -> list[str]:
        cmd = [str(exe_dir() / exe), "--ros-args", "--params-file", str(self.params)]
        cmd += ["-p", "use_sim_time:=true"]  # every node runs on the player's /clock
        if self.opts.strict:
            cmd += ["-p", "strict_parameters:=true"]  # unknown keys: exit 2 (run.py)
        for p in (*params, *self.opts.node_params.get(exe, [])):
            cmd += ["-p", p]
        return cmd

    def _out_file(self, name: str) -> str:
        return str((self.out / name).resolve())

    def _player_params(self) -> list[str]:
        o = self.opts
        p = ["start_paused:=true", "exit_at_end:=true", "loop:=false"]
        p.append(f"end_ack_timeout_s:={float(o.record_timeout_s)!r}")
        p.append(f"summary_file:={self._out_file('logs/trajectory_player_summary.json')}")
        if o.trajectory:
            p.append(f"trajectory_file:={Path(o.trajectory).resolve()}")
        if o.rate_hz is not None:
            p.append(f"rate_hz:={float(o.rate_hz)!r}")
        if o.rtf is not None:
            p.append(f"real_time_factor:={float(o.rtf)!r}")
        if o.start_time is not None:
            p.append(f"start_time:={float(o.start_time)!r}")
        if o.end_time is not None:
            p.append(f"end_time:={float(o.end_time)!r}")
        return p

    def _recorders(self) -> list[tuple[str, list[str]]]:
        if not self.opts.record:
            return []
        out = []
        common = ["diagnostics_period_s:=0.5"]
        wanted = {
            "mcap_recorder": [
                f"output_path:={self._out_file('reentry_advisory')}",
                f"summary_file:={self._out_file('logs/mcap_recorder_summary.json')}",
            ],
            "rerun_recorder": [
                f"output_path:={self._out_file('reentry_advisory.rrd')}",
                f"summary_file:={self._out_file('logs/rerun_recorder_summary.json')}",
            ],
        }
        for name in RECORDERS:
            if importlib.util.find_spec(f"{PACKAGE}.{name}") is None:
                self.log(
                    f"launch: warning: {name} is not installed (module {PACKAGE}.{name}); "
                    "not recording with it"
                )
                continue
            extra = self._bag_topics() if name == "mcap_recorder" else []
            out.append((name, wanted[name] + extra + common))
        self.live_nodes = self._live_views(out)
        return out

    def _bag_topics(self) -> list[str]:
        """The mcap_recorder's ``topics`` parameter when extra topics are asked for."""
        if not self.opts.record_topics:
            return []
        from reentry_advisory.mcap_recorder import SUITE_TOPICS

        names = dict.fromkeys([*SUITE_TOPICS, *self.opts.record_topics])
        return [f"topics:=[{','.join(names)}]"]

    def _live_views(self, recorders: list[tuple[str, list[str]]]) -> list[tuple[str, list[str]]]:
        """--view: start the Rerun web viewer, stream the review into it; --foxglove: the bridge
        node (stopped with the recorders). A default port that is taken: one line, no live view;
        a port the user asked for that is taken: LivePortError (exit 2)."""
        from reentry_advisory import live_view as lv

        o, extra = self.opts, []
        rerun = next((p for n, p in recorders if n == "rerun_recorder"), None)
        if o.view and rerun is None:
            self.log("launch: --view needs the rerun_recorder (not with --no-record)")
        elif o.view and (
            port := lv.choose_port(o.view_port, lv.DEFAULT_WEB_PORT, "--view", self.log)
        ):
            self.out.joinpath("logs").mkdir(parents=True, exist_ok=True)
            self.viewer = lv.RerunWebViewer(port, log_file=self.out / "logs" / "rerun_web.log")
            try:
                self.viewer.start()
            except RuntimeError as exc:
                self.log(f"launch: --view: {exc}; running without it")
                self.viewer = None
            else:
                rerun.append(f"live_url:={self.viewer.grpc_url}")
                self.log(f"launch: Rerun web viewer (live): {self.viewer.url}")
        if o.foxglove and (
            port := lv.choose_port(
                o.foxglove_port, lv.DEFAULT_FOXGLOVE_PORT, "--foxglove", self.log
            )
        ):
            extra.append(("foxglove_bridge", [f"port:={port}"]))
            self.log(f"launch: Foxglove WebSocket server (live): ws://{lv.HOST}:{port}")
        return extra

    def _start(self, name: str, params: list[str], spare: bool = False) -> Child:
        """Start a node process (``spare``: as its warm standby, kept in ``self.spares``). The
        first process of a node logs to logs/<name>.log, a later one to logs/<name>.<k>.log."""
        env = node_env(self.domain_id, self.opts.network)
        if spare:
            env[STANDBY_ENV] = "1"
        self.processes[name] += 1
        k = self.processes[name]
        child = Child(
            name,
            self._cmd(name, *params),
            env,
            self.out / "logs" / (f"{name}.log" if k == 1 else f"{name}.{k}.log"),
            self.opts.verbose,
            stdin_pipe=spare,
        )
        child.start()
        if spare:
            self.spares[name] = child
        else:
            self.children[name] = child
            self.started_at[name] = time.monotonic()
        self.params_of[name] = params
        return child

    def _failed(self, name: str, rc: int | None) -> LaunchError:
        child = self.children[name]
        if child._reader is not None:
            child._reader.join(timeout=2)  # its last lines
        # print()ed before rclpy is up ("[name] error: ..."), or the logger's "[ERROR] [t] [name]:"
        error = child.find(r"\berror: (.*)") or child.find(r"\[ERROR\] \[[\d.]+\] \[[^\]]+\]: (.*)")
        if rc == 2 and not self.played and error is not None:  # bad input at start: one line
            return LaunchError(f"launch: {name} failed (exit code 2): error: {error.group(1)}", 2)
        return LaunchError(
            f"launch: {name} failed (exit code {rc}); its last log lines:\n"
            f"{self.children[name].last_lines()}",
            exit_code=2 if rc == 2 else 1,
        )

    def _check_alive(self, allow_exit: tuple[str, ...] = ()) -> None:
        for name, c in self.children.items():
            rc = c.returncode
            if rc is None or (name in allow_exit and rc == 0):
                continue
            raise self._failed(name, rc)

    def _supervise(self) -> None:
        """During the run: restart a crashed analyzer/monitor (back-off), note a dead recorder
        (the run goes on), fail on anything else (the player)."""
        now = time.monotonic()
        for name, c in list(self.children.items()):
            rc = c.returncode
            if name in self._pending_restart:
                if now >= self._pending_restart[name]:
                    del self._pending_restart[name]
                    self._restart(name, now)
                continue
            if rc is None:
                continue
            if name in RECORDERS:
                if name not in self.recorders_dead:
                    self.recorders_dead[name] = rc
                    msg = f"{name} died (exit code {rc}); the advisory keeps running"
                    self.failures.append(msg)
                    self.log(f"launch: {msg}; its last log lines:\n{c.last_lines()}")
                continue
            if name == "trajectory_player" and rc == 0:
                continue
            if name in dict(self.live_nodes):  # a live view that died: the run goes on
                if name not in self.recorders_dead:
                    self.recorders_dead[name] = rc
                    self.log(f"launch: {name} died (exit code {rc}); running without it")
                continue
            if name in RESTARTABLE and rc != 2 and self.restarts[name] < self.opts.max_restarts:
                if rc == 0 and self.n_states is not None:
                    continue  # drained and stopped on purpose
                self.past[name].append(Incarnation(dict(self.diag.get(name, {})), rc))
                self.diag.pop(name, None)
                quick = now - self.started_at.get(name, now) < STABLE_RUN_S
                streak = self.crash_streak[name] if quick else 0
                self.crash_streak[name] = streak + 1
                delay = RESTART_BACKOFF_S[min(streak, len(RESTART_BACKOFF_S) - 1)]
                self.failures.append(f"{name} died (exit code {rc}) and was restarted")
                self.log(
                    f"launch: {name} died (exit code {rc}); restarting in {delay:g} s; "
                    f"its last log lines:\n{c.last_lines(5)}"
                )
                self._pending_restart[name] = now + delay
                continue
            raise self._failed(name, rc)
        self._supervise_spares(now)

    def _restart(self, name: str, now: float) -> None:
        """Promote the node's warm standby (its go line; it is prepared and already in the DDS
        graph), or start a fresh process where there is none; a new standby follows later."""
        self.restarts[name] += 1
        spare = self.spares.pop(name, None)
        if spare is not None and spare.send_line(GO_LINE):
            self.children[name] = spare
            self.started_at[name] = now
            self.promoted[name] += 1
            self.log(
                f"launch: restarting {name} (restart {self.restarts[name]}): promoted its warm "
                f"standby (pid {spare.proc.pid})"
            )
        else:
            if spare is not None:
                spare.stop(wait_s=1.0)
            self.log(f"launch: restarting {name} (restart {self.restarts[name]})")
            self._start(name, self.params_of[name])
        if self.opts.standby and self.restarts[name] < self.opts.max_restarts:
            self._spare_due[name] = now + NEXT_STANDBY_DELAY_S

    def _supervise_spares(self, now: float) -> None:
        """Start the standbys that are due; replace one that died while waiting (at most
        max_restarts times per node; not after exit code 2: bad input, the node would fail too)."""
        if self.stopping:
            return
        for name, due in list(self._spare_due.items()):
            if now >= due and name not in self.spares:
                del self._spare_due[name]
                self._start(name, self.params_of[name], spare=True)
        for name, spare in list(self.spares.items()):
            rc = spare.returncode
            if rc is None:
                if spare.proc.pid not in self.announced and spare.find(READY_TEXT):
                    self.announced.add(spare.proc.pid)
                    self.log(f"launch: warm standby of {name} ready (pid {spare.proc.pid})")
                continue
            del self.spares[name]
            self.spares_lost[name] += 1
            again = rc != 2 and self.spares_lost[name] <= self.opts.max_restarts
            self.log(
                f"launch: warning: the warm standby of {name} died (exit code {rc}); "
                + ("starting another" if again else "none any more")
                + f"; its last log lines:\n{spare.last_lines(5)}"
            )
            if again:
                self._spare_due[name] = now + NEXT_STANDBY_DELAY_S

    def _retire_spares(self) -> None:
        """End of stdin: each standby exits 0 without having created its node; SIGINT (then
        SIGKILL) for one that does not within SPARE_RETIRE_WAIT_S."""
        spares, self.spares = list(self.spares.values()), {}
        self._spare_due.clear()
        for c in spares:
            c.close_stdin()
        deadline = time.monotonic() + SPARE_RETIRE_WAIT_S
        for c in spares:
            try:
                c.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
            c.stop(wait_s=1.0)

    # ---- ROS side of the launcher -------------------------------------------------------------
    def _ros_init(self) -> None:
        apply_env(os.environ, dds_env(self.opts.network))  # before this process' participant
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from reentry_advisory import qos

        ctx = rclpy.Context()
        rclpy.init(
            context=ctx,
            domain_id=self.domain_id,
            args=["--ros-args", "--disable-rosout-logs"],
            signal_handler_options=SignalHandlerOptions.NO,  # the launcher's own handlers
        )
        node = rclpy.create_node("advisory_launcher", context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, qos.DIAGNOSTICS)
        self.ros = (rclpy, ctx, node, ex)

    def _on_diag(self, msg) -> None:
        for s in msg.status:
            self.diag[s.name] = {kv.key: kv.value for kv in s.values}

    def _spin(self, seconds: float) -> None:
        if self.ros is None:
            time.sleep(seconds)
            return
        _, _, _, ex = self.ros
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            ex.spin_once(timeout_sec=max(0.0, min(0.05, deadline - time.monotonic())))

    def _subscribed(self, node_name: str, topic: str | None) -> bool:
        _, _, node, _ = self.ros
        try:
            subs = node.get_subscriber_names_and_types_by_node(node_name, "/")
        except Exception:  # node not (yet) in the graph
            return False
        return bool(subs) if topic is None else any(t == topic for t, _ in subs)

    def _wait_ready(self, recorders: list[str]) -> None:
        deadline = time.monotonic() + self.opts.ready_timeout_s
        need = {
            "gms_analyzer": "/reentry/flight_state",
            "hq_monitor": "/reentry/modes",
            **dict.fromkeys(recorders),
        }
        while True:
            self._check_alive()
            pending = [n for n, topic in need.items() if not self._subscribed(n, topic)]
            pending += [
                f"{n} (plan analysis)"
                for n in ("gms_analyzer", "hq_monitor")
                if self.children[n].find("plan analysed") is None
            ]
            self._supervise_spares(time.monotonic())
            pending += [
                f"{n} (warm standby)" for n, c in self.spares.items() if c.find(READY_TEXT) is None
            ]
            if not pending:
                return
            if time.monotonic() > deadline:
                raise LaunchError(
                    f"launch: not ready after {self.opts.ready_timeout_s:.0f} s: "
                    f"waiting for {', '.join(pending)}"
                )
            self._spin(0.2)

    def _declared_parameters(self, name: str) -> set[str] | None:
        """The parameter names node ``name`` declared (its list_parameters service), or None
        if it does not answer within 10 s."""
        from rcl_interfaces.srv import ListParameters

        _, _, node, ex = self.ros
        client = node.create_client(ListParameters, f"/{name}/list_parameters")
        try:
            if not client.wait_for_service(timeout_sec=10.0):
                return None
            future = client.call_async(ListParameters.Request(depth=0))  # 0: recursive
            deadline = time.monotonic() + 10.0
            while not future.done() and time.monotonic() < deadline:
                ex.spin_once(timeout_sec=0.1)
            return set(future.result().result.names) if future.done() else None
        finally:
            node.destroy_client(client)

    def _check_wildcard_keys(self) -> None:
        """The params file's ``/**`` keys that no node of the run declared: one warning line
        naming file and keys; with --strict a LaunchError (exit 2) before the entry is played.
        (Each node checks the sections with its own name itself: run.check_unknown_parameters.)"""
        from reentry_advisory.parameters import WILDCARD, unknown_keys
        from reentry_advisory.run import check_params_file

        doc = check_params_file(str(self.params))
        if WILDCARD not in doc:
            return
        declared: set[str] = set()
        for name in self.children:
            names = self._declared_parameters(name)
            if names is None:
                self.log(f"launch: warning: {name} did not list its parameters; {WILDCARD} of "
                         f"{self.params} not checked")  # fmt: skip
                return
            declared |= names
        unknown = [k.split(": ", 1)[1] for k in unknown_keys(doc, None, declared)]
        if not unknown:
            return
        text = (
            f"{self.params}: unknown parameter(s) in {WILDCARD} (no node declares them): "
            + ", ".join(unknown)
        )
        if self.opts.strict:
            raise LaunchError(f"launch: error: {text}", exit_code=2)
        self.log(f"launch: warning: {text} (ignored; --strict makes this an error)")

    def _resume_player(self) -> None:
        from std_srvs.srv import Trigger

        rclpy, _, node, ex = self.ros
        client = node.create_client(Trigger, "/trajectory_player/resume")
        deadline = time.monotonic() + 30.0
        while not client.wait_for_service(timeout_sec=0.5):
            self._check_alive()
            if time.monotonic() > deadline:
                raise LaunchError("launch: trajectory_player's resume service did not appear")
        future = client.call_async(Trigger.Request())
        while not future.done():
            self._check_alive()
            ex.spin_once(timeout_sec=0.1)
        if not future.result().success:
            raise LaunchError(f"launch: resume refused: {future.result().message}")

    def _published(self, name: str) -> int:
        """Messages published by the analyzer / monitor so far, over all its processes."""
        return _count(self.diag.get(name, {}), "published") + sum(
            _count(i.counters, "published") for i in self.past[name]
        )

    def _drain(self, n_states: int) -> None:
        """Until analyzer and monitor have published n_states messages (or stop progressing)."""
        last, last_change = None, time.monotonic()
        while True:
            counts = (self._published("gms_analyzer"), self._published("hq_monitor"))
            if min(counts) >= n_states:
                return
            if counts != last:
                last, last_change = counts, time.monotonic()
            elif time.monotonic() - last_change > self.opts.drain_timeout_s:
                self.log(
                    f"launch: warning: drain stalled: analyzer {counts[0]}, monitor {counts[1]} "
                    f"of {n_states} states"
                )
                return
            self._supervise()
            self._spin(0.2)

    def output_files(self) -> list[Path]:
        """Every file a run writes below --out."""
        names = ("gms_analyzer", "hq_monitor", "trajectory_player", *RECORDERS)
        files = [self.summary_path, self.analyzer_summary_path, self.run_summary_path]
        files += [self.out / "logs" / f"{n}.log" for n in names]
        for n in RESTARTABLE:  # later processes: restarts and warm standbys (each may die once)
            n_max = 2 + 2 * self.opts.max_restarts
            files += [self.out / "logs" / f"{n}.{k}.log" for k in range(2, n_max + 1)]
        files += [
            self.out / "logs" / f"{n}_summary.json" for n in (*RECORDERS, "trajectory_player")
        ]
        if self.opts.record:
            bag = self.out / "reentry_advisory"
            files += [bag / f"{bag.name}_0.mcap", bag / "metadata.yaml"]
            files.append(self.out / "reentry_advisory.rrd")
        return files

    def _check_outputs(self) -> None:
        """Before any node starts: no output below --out is reached through a link or is an
        input (the nodes are given resolved paths, so a planted link would be followed there)."""
        inputs = [self.params] + ([Path(self.opts.trajectory)] if self.opts.trajectory else [])
        inputs += [self.opts.dispersion_summary] if self.opts.dispersion_summary else []
        for f in self.output_files():
            safe_paths.refuse_same_file(f, inputs)
            safe_paths.check_output(f, root=self.out)

    def _check_dispersion(self, params_doc: dict) -> list[str]:
        """The analyzer's and monitor's dispersion_summary (--dispersion-summary, else the params
        file's or --node-param's), checked before any node starts: a summary that is malformed,
        of another trajectory or of another model is one InputError line naming the file and the
        key (exit 2). Returns the node parameter for --dispersion-summary ([] without)."""
        from reentry_gms.advisory.dispersion_band import DispersionBand
        from reentry_gms.io.trajectory_file import load_trajectory
        from reentry_gms.paths import default_trajectory

        given = self.opts.dispersion_summary
        files = {}
        for node in ("gms_analyzer", "hq_monitor"):
            value = (
                str(given.resolve())
                if given
                else self._param(params_doc, node, "dispersion_summary")
            )
            if value:
                files[node] = value
        if not files:
            return []
        traj_path = Path(self.opts.trajectory) if self.opts.trajectory else default_trajectory()
        traj = load_trajectory(traj_path)
        for node, value in files.items():
            model = self._param(params_doc, node, "model") or "sixdof"
            band = DispersionBand.for_model(value, model)
            band.check_plan(traj, f"the trajectory {traj_path}")
        return [f"dispersion_summary:={given.resolve()}"] if given else []

    def _param(self, params_doc: dict, node: str, name: str) -> str:
        """A node's parameter as the launch gives it: --node-param, else the params file's
        sections for the node (``/**``, ``/**/node``, ``node``, ``/node``; later wins)."""
        for item in reversed(self.opts.node_params.get(node, [])):
            key, _, value = item.partition(":=")
            if key == name:
                return value
        value = ""
        for section in ("/**", f"/**/{node}", node, f"/{node}"):
            got = (params_doc.get(section) or {}).get("ros__parameters", {}).get(name)
            if got is not None:
                value = str(got)
        return value

    # ---- signals ------------------------------------------------------------------------------
    def _on_signal(self, signum, _frame) -> None:
        """First stop signal: stop the run in order (producers, then drained recorders);
        second: stop the recorders at once."""
        self.signals += 1
        if self.signals == 1:
            self.interrupted = True
            if not self.stopping:
                raise KeyboardInterrupt(f"signal {signum}")
            self.log("launch: stop signal: letting the recorders finish (again to stop now)")
            self.failures.append("interrupted by the user")
        elif not self.hurry:
            self.hurry = True
            self.log("launch: second stop signal: stopping the recorders now")

    # ---- the whole run ------------------------------------------------------------------------
    def run(self) -> int:
        from reentry_advisory.run import check_params_file

        params_doc = check_params_file(str(self.params))
        self.dispersion = self._check_dispersion(params_doc)
        prepare_out(self.out)
        self._check_outputs()
        for f in (self.summary_path, self.analyzer_summary_path, self.run_summary_path):
            try:
                f.unlink(missing_ok=True)
            except OSError:
                pass
        handlers = {}
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
                handlers[sig] = signal.signal(sig, self._on_signal)
        try:
            return self._run()
        finally:
            for sig, h in handlers.items():
                signal.signal(sig, h)

    def _run(self) -> int:
        self.log(
            f"launch: ROS_DOMAIN_ID={self.domain_id} "
            f"(DDS {'on the network: --network' if self.opts.network else 'localhost only'}), "
            f"params {self.params}, "
            f"logs in {self.out / 'logs'}"
        )
        t_start = time.monotonic()
        recorders = self._recorders()
        code = 0
        try:
            analyzer = [f"summary_file:={self.analyzer_summary_path.resolve()}"]
            self._start("gms_analyzer", analyzer + self.dispersion)
            self._start(
                "hq_monitor", [f"summary_file:={self.summary_path.resolve()}"] + self.dispersion
            )
            for name, params in recorders + self.live_nodes:
                self._start(name, params)
            player = self._start("trajectory_player", self._player_params())
            if self.opts.standby:
                for name in RESTARTABLE:
                    self._start(name, self.params_of[name], spare=True)
            self._ros_init()
            self._wait_ready([n for n, _ in recorders])
            self._check_wildcard_keys()
            t_ready = time.monotonic()
            self.log(f"launch: all nodes ready after {t_ready - t_start:.1f} s; playing")
            self.cpu_at_play = {n: c.cpu_s() for n, c in self.children.items()}
            self._resume_player()
            self.played = True
            last, last_change = None, time.monotonic()
            while player.returncode is None:
                self._supervise()
                self._spin(0.2)
                pd = self.diag.get("trajectory_player", {})
                published = pd.get("published")
                if published != last:
                    last, last_change = published, time.monotonic()
                elif pd.get("state") == "finished":
                    pass  # waiting for its readers' acknowledgements (end_ack_timeout_s)
                elif time.monotonic() - last_change > PLAYER_STALL_S:
                    raise LaunchError(
                        f"launch: trajectory_player stalled ({published} states published, "
                        f"no progress for {PLAYER_STALL_S:.0f} s); "
                        f"its last log lines:\n{player.last_lines()}"
                    )
            self._supervise()
            player._reader.join(timeout=5)
            m = player.find(END_LINE)
            n_states = int(m.group(2)) if m else 0
            t_end = time.monotonic()
            self.play_s = t_end - t_ready
            self.log(
                f"launch: player finished: {n_states} states to t = {m.group(1) if m else '?'} s "
                f"in {self.play_s:.1f} s"
            )
            self._drain(n_states)
            self.drain_s = time.monotonic() - t_end  # how far the analysis lagged the player
            self.n_states = n_states
        except LaunchError as exc:
            if exc.exit_code == 2 and not self.played:  # bad input: nothing was flown
                self.stopping = True
                self._shutdown(2)
                raise
            self.log(str(exc))
            self.failures.append(str(exc).splitlines()[0])
            code = exc.exit_code
        except KeyboardInterrupt:
            self.log("launch: interrupted; stopping the producers, then the recorders")
            self.failures.append("interrupted by the user")
            code = 130
        self.stopping = True
        code = self._shutdown(code)
        if self.children:
            code = self._account(code, [n for n, _ in recorders])
        self.log(f"launch: done in {time.monotonic() - t_start:.1f} s (exit {code})")
        return code

    def _stop_group(self, group: list[str], code: int, wait_s: float = STOP_SIGNAL_WAIT_S) -> int:
        threads = []
        results: dict[str, tuple[int | None, bool]] = {}
        for name in group:
            c = self.children.get(name)
            if c is None:
                continue
            was_running = c.returncode is None
            th = threading.Thread(target=_stop_into, args=(c, was_running, results, wait_s))
            th.start()
            threads.append(th)
        for th in threads:
            while th.is_alive():
                th.join(timeout=0.2)
        for name, (rc, was_running) in results.items():
            if rc in (0, None) or name in self.recorders_dead:
                continue
            how = "at shutdown" if was_running else "before shutdown"
            msg = f"{name} failed {how} (exit code {rc})"
            self.failures.append(msg)
            self.log(f"launch: {msg}; its last log lines:\n{self.children[name].last_lines()}")
            if code == 0:
                code = 2 if rc == 2 else 1
        return code

    def _shutdown(self, code: int) -> int:
        """Producers stop producing first; the recorders are stopped once they hold what was
        published.

        The player has ended (or is stopped now); the analyzer and monitor have drained. While
        the recorders catch up, the analyzer and monitor stay alive: a reliable DDS writer is
        what retransmits a message still in flight to a lagging reader, and it dies with its
        process. Then they are stopped (SIGINT: each flushes its publishers, run.FLUSH_TIMEOUT_S,
        and prints its final counts; SIGKILL only after 2 x PRODUCER_STOP_WAIT_S), the recorders
        get what those last seconds sent, and are stopped last."""
        self._pending_restart.clear()
        self._retire_spares()
        code = self._stop_group(["trajectory_player"], code, PRODUCER_STOP_WAIT_S)
        recorders = [n for n in RECORDERS if n in self.children]
        t0 = time.monotonic()
        caught_up = bool(recorders) and self.ros is not None
        if caught_up:
            caught_up = self._await_recorders(recorders, live=True)
        if self.hurry:  # a second stop signal: the recorders finish their files now, meanwhile
            for r in recorders:
                for _ in range(2):
                    self.children[r].signal(signal.SIGINT)
        code = self._stop_group(["gms_analyzer", "hq_monitor"], code, PRODUCER_STOP_WAIT_S)
        if caught_up:
            self._await_recorders(recorders)
        self._stop_recorders(recorders)
        self.record_s = time.monotonic() - t0
        code = self._stop_group([n for n, _ in self.live_nodes], code)  # after the recorders
        if self.viewer is not None:
            self.viewer.stop()
            self.viewer = None
        if self.ros is not None:
            rclpy, ctx, node, ex = self.ros
            ex.shutdown()
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
            self.ros = None
        return code

    def _final_published(self, live: bool = False) -> dict[str, int]:
        """Per topic, what the producers published in total (their final summaries; ``live``:
        the analyzer's and monitor's /diagnostics counters while they still run)."""
        player = self._summary("trajectory_player") or {}
        an, mon = self._counters("gms_analyzer", live), self._counters("hq_monitor", live)
        out = dict(player.get("published", {}))
        if not out:  # no summary (killed): its last /diagnostics
            d = self.diag.get("trajectory_player", {})
            out = {
                k[len("published ") :]: int(v) for k, v in d.items() if k.startswith("published /")
            }
        out["/reentry/stability"] = out["/reentry/modes"] = an.get("published", 0)
        out["/reentry/handling_qualities"] = mon.get("published", 0)
        return out

    def _await_recorders(self, recorders: list[str], live: bool = False) -> bool:
        """Until each live recorder has received every message published on its topics (True),
        or ``record_timeout_s`` ran out or nothing came for RECORDER_STALL_S (a failure,
        reported), or a second stop signal."""
        deadline = time.monotonic() + self.opts.record_timeout_s
        next_report = time.monotonic() + 5.0
        last, last_change = None, time.monotonic()
        while not self.hurry:
            expected = self._final_published(live)
            behind = {}
            for r in recorders:
                if self.children[r].returncode is not None:
                    continue
                got = self.diag.get(RECORDER_STATUS[r], {})
                for topic in RECORDER_TOPICS[r]:
                    n = _count(got, f"received {topic}")
                    if n < expected.get(topic, 0):
                        behind[(r, topic)] = n
            if not behind:
                return True
            now = time.monotonic()
            if behind != last:
                last, last_change = behind, now
            stalled = now - last_change > RECORDER_STALL_S
            if now > deadline or stalled:
                why = (
                    f"no progress for {RECORDER_STALL_S:g} s"
                    if stalled
                    else f"after {self.opts.record_timeout_s:g} s (record_timeout_s)"
                )
                for (r, topic), n in behind.items():
                    self.failures.append(f"{r} had received {n} of {expected[topic]} {topic} {why}")
                self.log(f"launch: the recorders did not catch up ({why}); stopping them")
                return False
            if now > next_report:
                (r, topic), n = next(iter(behind.items()))
                self.log(f"launch: waiting for {r}: {n} of {expected[topic]} {topic}")
                next_report = now + 5.0
            self._spin(0.2)
        msg = "stopped by a second stop signal before the recorders caught up"
        if msg not in self.failures:
            self.failures.append(msg)
        return False

    def _stop_recorders(self, recorders: list[str]) -> None:
        """SIGINT (they drain what is queued and finish their files); a second signal from the
        user sends a second SIGINT at once (drain cut short, files still finished); SIGKILL
        only if one has not exited after a long wait."""
        live = [self.children[r] for r in recorders if self.children[r].returncode is None]
        for c in live:
            c.signal(signal.SIGINT)
        deadline = time.monotonic() + 120.0
        hurried = False
        while any(c.returncode is None for c in live):
            if self.hurry and not hurried:
                hurried = True
                deadline = min(deadline, time.monotonic() + 20.0)
                for c in live:
                    c.signal(signal.SIGINT)
            if time.monotonic() > deadline:
                for c in live:
                    if c.returncode is None:
                        self.failures.append(f"{c.name} did not finish its file; killed")
                        c.signal(signal.SIGKILL)
                break
            time.sleep(0.1)
        for c in live:
            c.stop(wait_s=5.0)  # reaps (and joins its reader); SIGKILL if still running
            rc = c.returncode
            if rc not in (0, None) and c.name not in self.recorders_dead:
                self.recorders_dead[c.name] = rc
                self.failures.append(f"{c.name} failed at shutdown (exit code {rc})")
                self.log(f"launch: {c.name} failed at shutdown (exit code {rc}):\n{c.last_lines()}")

    # ---- accounting ---------------------------------------------------------------------------
    def _summary(self, name: str) -> dict | None:
        c = self.children.get(name)
        return None if c is None else c.summary()

    def _counters(self, name: str, live: bool = False) -> dict[str, int]:
        """A producer's final counters over all its processes (crashed ones: last diagnostics)."""
        doc = None if live else self._summary(name)
        final = doc.get("counters", {}) if doc else self.diag.get(name, {})
        out: collections.Counter[str] = collections.Counter()
        for counters in (final, *(i.counters for i in self.past.get(name, []))):
            for k, v in counters.items():
                try:
                    out[k] += int(v)
                except (TypeError, ValueError):
                    pass
        return dict(out)

    def _account(self, code: int, recorders: list[str]) -> int:
        from reentry_advisory import accounting as acc

        pub = self._final_published()
        player = self._summary("trajectory_player") or {}
        an, mon = self._counters("gms_analyzer"), self._counters("hq_monitor")
        pl = player.get("counters", {}) or self.diag.get("trajectory_player", {})
        bag = rrd = None
        if "mcap_recorder" in recorders:
            bag = acc.bag_counts(self.out / "reentry_advisory")
        if "rerun_recorder" in recorders:
            rrd = acc.rrd_counts(self.out / "reentry_advisory.rrd")

        def in_bag(topic):
            return None if bag is None else bag.counts.get(topic, 0)

        def in_rrd(topic):
            return None if rrd is None else rrd.counts.get(f"/recorder{topic}", 0)

        n_states = pub.get("/reentry/flight_state", 0)
        rows = [
            acc.Row("/reentry/plan", pub.get("/reentry/plan", 0), an.get("plans_received", 0),
                    mon.get("plans_received", 0), in_bag("/reentry/plan")),
            acc.Row("/clock", pub.get("/clock", 0), bag=in_bag("/clock")),
            acc.Row("/reentry/flight_state", n_states, an.get("states_received", 0),
                    bag=in_bag("/reentry/flight_state"), rrd=in_rrd("/reentry/flight_state")),
            acc.Row("/reentry/fix", pub.get("/reentry/fix", 0), bag=in_bag("/reentry/fix"),
                    expected=n_states),
            acc.Row("/reentry/stability", pub["/reentry/stability"],
                    bag=in_bag("/reentry/stability"), rrd=in_rrd("/reentry/stability"),
                    expected=n_states),
            acc.Row("/reentry/modes", pub["/reentry/modes"], monitor=mon.get("modes_received", 0),
                    bag=in_bag("/reentry/modes"), rrd=in_rrd("/reentry/modes"), expected=n_states),
            acc.Row("/reentry/handling_qualities", pub["/reentry/handling_qualities"],
                    bag=in_bag("/reentry/handling_qualities"),
                    rrd=in_rrd("/reentry/handling_qualities"), expected=n_states),
        ]  # fmt: skip
        rows += self._uncounted_rows(in_bag, in_rrd, {r.topic for r in rows})
        diag_pub = sum(_count(c, "diagnostics_published") for c in (pl, an, mon))
        if bag is not None:
            diag_bag = sum(bag.counts.get(f"/diagnostics {n}", 0) for n in PRODUCERS)
            rows.append(acc.Row(acc.DIAGNOSTICS_ROW, diag_pub, bag=diag_bag))
        rsum = self._summary("rerun_recorder") if rrd is not None else None
        if rrd is not None and "first_mission_time" in player:
            import numpy as np

            from reentry_advisory.rerun_recorder import cockpit_frames_expected

            period = float((rsum or {}).get("cockpit_period_s", 1.0))
            times = player["first_mission_time"] + np.arange(n_states) / player["rate_hz"]
            rows.append(
                acc.Row(acc.COCKPIT_ROW, cockpit_frames_expected(times, period),
                        rrd=rrd.counts.get("/cockpit/readout", 0), note=f"one per {period:g} s")
            )  # fmt: skip
        lost = acc.losses(rows)
        files = {}
        for name, fc in (("bag", bag), ("rrd", rrd)):
            if fc is None:
                continue
            files[name] = {"path": fc.path, "readable": fc.readable, "finished": fc.finished,
                           "note": fc.note}  # fmt: skip
            if not fc.readable:
                self.failures.append(f"{name} {fc.path}: {fc.note or 'unreadable'}")
            elif name == "bag" and not fc.finished:
                self.failures.append(
                    f"bag {fc.path} not finished ({fc.note}); counted its complete chunks; "
                    f"`reentry-advisory mcap recover` gets them back"
                )
        recorder_docs = {r: self._summary(r) for r in recorders}
        for r, fc, key in (("mcap_recorder", bag, "{}"), ("rerun_recorder", rrd, "/recorder{}")):
            doc = recorder_docs.get(r)
            if not doc or fc is None or not fc.readable:
                continue
            for topic, n in doc.get("written", {}).items():  # its own word against the file
                held = fc.counts.get(key.format(topic), 0)
                # after a failed write its count is what was confirmed flushed: a partial write of
                # its buffer (disk full) can leave more complete chunks in the file, never fewer
                if held != n and not (doc.get("error") and held > n):
                    self.failures.append(f"{r} counted {n} {topic} written, the file holds {held}")
        for r, doc in recorder_docs.items():
            if doc and doc.get("error"):
                self.failures.append(
                    f"{r}: {doc['error']}"
                    + (f"; stopped {doc['stopped_at']}" if doc.get("stopped_at") else "")
                )
            elif doc is None:
                self.failures.append(f"{r}: no final summary (killed?)")
        if code == 0 and (lost or self.failures):
            code = 1
        self.log("")
        self.log("== accounting: messages per topic (published, received, recorded) ==")
        for line in acc.format_table(rows):
            self.log(line)
        for loss in lost:
            self.log(f"launch: {loss.line()}")
        for f in self.failures:
            self.log(f"launch: FAILED: {f}")
        if any(self.restarts.values()):
            parts = [
                f"{name} {n}"
                + (f" ({k} by its warm standby)" if (k := self.promoted[name]) else "")
                for name, n in self.restarts.items()
                if n
            ]
            self.log("launch: restarts: " + ", ".join(parts))
        self._print_summary()
        asked = self.opts.rtf or player.get("real_time_factor")  # None: the params file's
        self._print_pace(player, asked)
        cpu = self._cpu_per_state()
        self._print_cpu(cpu)
        self.report = {
            "exit_code": code,
            "complete": not lost and not self.failures,
            "states": n_states,
            "rows": acc.as_json(rows),
            "loss": [loss.line() for loss in lost],
            "failures": self.failures,
            "restarts": dict(self.restarts),
            "standby_promotions": dict(self.promoted),
            "files": files,
            "recorders": recorder_docs,
            "wall_s": {
                "play": round(self.play_s, 2),
                "drain": round(self.drain_s, 2),
                "record_drain": round(self.record_s, 2),
            },  # fmt: skip
            "effective_rtf": round(self.effective_rtf, 3),
            "cpu_ms_per_state": cpu,
            "options": {
                "rate_hz": player.get("rate_hz"),
                "rtf": asked,
                "first_mission_time": player.get("first_mission_time"),
            },  # fmt: skip
        }
        from reentry_advisory.diagnostics import write_json

        if not write_json(self.run_summary_path, self.report):
            self.log(f"launch: FAILED: cannot write {self.run_summary_path}")
            code = code or 1
        return code

    def _uncounted_rows(self, in_bag, in_rrd, counted: set[str]) -> list:
        """Rows of /rosout (what the bag and the .rrd hold) and the --record-topic topics (the
        bag); nothing counts their publishers (every node logs; an extra topic's are not the
        suite's), so no LOSS."""
        from reentry_advisory import accounting as acc

        rows = []
        bag, rrd = in_bag("/rosout"), in_rrd("/rosout")
        if bag is not None or rrd is not None:
            rows.append(acc.Row("/rosout", bag=bag, rrd=rrd, note=acc.ROSOUT_NOTE))
        if bag is None:
            return rows
        refused = (self._summary("mcap_recorder") or {}).get("not_recorded", {})
        for topic in dict.fromkeys(self.opts.record_topics):
            if topic in counted or topic == "/rosout":
                continue
            if topic in refused:
                self.log(f"launch: --record-topic {topic}: not recorded: {refused[topic]}")
            note = f"not recorded: {refused[topic]}" if topic in refused else acc.UNCOUNTED
            rows.append(acc.Row(topic, bag=in_bag(topic), note=note))
        return rows

    def _print_pace(self, player: dict, asked: float | None) -> None:
        """The real-time factor achieved: when the machine cannot sustain the requested one, the
        player publishes what is due as fast as it can (states delayed, never dropped)."""
        t0, t1 = player.get("first_mission_time"), player.get("last_mission_time")
        if not (isinstance(t0, (int, float)) and isinstance(t1, (int, float)) and self.play_s > 0):
            return
        self.effective_rtf = (float(t1) - float(t0)) / self.play_s
        if isinstance(asked, (int, float)) and self.effective_rtf < 0.9 * asked:
            self.log(
                f"launch: real-time factor achieved {self.effective_rtf:.1f}, not the requested "
                f"{asked:g}: this machine did not sustain it (states delayed, not dropped)"
            )

    def _cpu_per_state(self) -> dict[str, float]:
        """CPU time per flight state of each node [ms]: its final summary's CPU time less what it
        had used when playing began (start-up: imports, the models). Nodes restarted meanwhile
        are left out (their earlier processes' CPU is not known)."""
        out = {}
        for name in self.children:
            cpu, before = (self._summary(name) or {}).get("cpu_s"), self.cpu_at_play.get(name)
            if self.n_states and isinstance(cpu, (int, float)) and before is not None:
                if not self.restarts.get(name):
                    out[name] = round(1e3 * (float(cpu) - before) / self.n_states, 3)
        return out

    def _print_cpu(self, cpu: dict[str, float]) -> None:
        if not cpu:
            return
        total = sum(cpu.values())
        parts = ", ".join(f"{k} {v:.2f}" for k, v in sorted(cpu.items(), key=lambda kv: -kv[1]))
        cores = os.cpu_count() or 1
        self.log(
            f"launch: CPU per flight state [ms]: {parts}; total {total:.2f}: {cores} core(s) "
            f"sustain at most ~{cores * 1e3 / total:.0f} states per wall second"
        )

    def _print_summary(self) -> None:
        """The monitor's summary (regions) and the analyzer's P minimum."""
        doc = self._summary("hq_monitor")
        if doc is None:
            self.log("launch: no summary from hq_monitor")
            return
        a = self._summary("gms_analyzer") or {}
        doc = dict(doc, p_min=a.get("p_min"), p_min_time=a.get("p_min_time"))
        for line in format_summary(doc, self.n_states, self.diag.get("gms_analyzer", {})):
            self.log(line)


def _count(values: dict, key: str) -> int:
    try:
        return int(values.get(key, 0))
    except (TypeError, ValueError):
        return 0


def _stop_into(child: Child, was_running: bool, results: dict, wait_s: float) -> None:
    results[child.name] = (child.stop(wait_s), was_running)


class OutDirError(InputError):
    """--out names a file, or a directory that cannot be created."""


def prepare_out(out: Path) -> None:
    """Create ``out`` (and parents) for the recordings; one-line error (exit 2) if it is a file
    or cannot be created. A directory that exists but cannot be written is not refused here: the
    run goes on without recordings and ends failed, saying which file stopped where."""
    if out.exists() and not out.is_dir():
        raise OutDirError(f"--out {out}: exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutDirError(f"--out {out}: a parent of it is not a directory") from None
    except NotADirectoryError:
        raise OutDirError(f"--out {out}: a parent of it is not a directory") from None
    except OSError as exc:
        raise OutDirError(f"--out {out}: cannot create it ({exc.strerror or exc})") from None


def format_summary(
    doc: dict, n_states: int | None = None, analyzer: dict | None = None
) -> list[str]:
    """The summary lines: message counts, P minimum, Level-3-or-worse regions per mode."""
    lines = ["", "== reentry advisory summary =="]
    if n_states is not None:
        c = doc.get("counters", {})
        lines.append(
            f"flight states {n_states}, handling-quality messages {doc.get('handled')} "
            f"(modes received {c.get('modes_received', 0)})"
        )
    if analyzer:
        bad = sum(int(v) for k, v in analyzer.items() if k.startswith(("invalid_", "dropped_")))
        lines.append(
            f"analyzer: {analyzer.get('published', '?')} advisories, {bad} bad input(s), "
            f"{analyzer.get('states_missing', 0)} state(s) missing upstream, "
            f"{analyzer.get('batches', 0)} catch-up batch(es)"
        )
    if doc.get("p_min") is not None:
        lines.append(f"P minimum {doc['p_min']:.6g} at t = {doc['p_min_time']:.1f} s")
    else:
        lines.append("P minimum: no valid P received")
    lines.append(f"Level-3-or-worse regions (debounce {doc.get('debounce_s', 0):g} s):")
    for mode, spans in doc.get("level3_or_worse_regions", {}).items():
        text = ", ".join(
            f"{s['start']:.1f}-{s['end']:.1f} s (L{s['level'] if s['level'] < 4 else '>3'})"
            for s in spans
        )
        lines.append(f"  {mode:13s} {text or 'none'}")
    return lines


def launch(opts: LaunchOptions) -> int:
    try:
        return Launcher(opts).run()
    except InputError:
        raise
    except LaunchError as exc:
        print(str(exc), file=sys.stderr)
        return exc.exit_code
