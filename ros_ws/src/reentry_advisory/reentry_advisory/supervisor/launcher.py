"""The suite's supervisor, run inside launch: ``ros2 launch reentry_advisory
reentry_advisory.launch.py`` and ``reentry-advisory launch`` (which runs that launch file through
``LaunchService`` with its options as launch arguments) are one path.

launch starts every process (``launch_ros.actions.Node``) and stops it (``ShutdownProcess``:
SIGINT, SIGTERM after ``sigterm_timeout``, SIGKILL after ``sigkill_timeout``). ``Launcher``
builds those actions and a ``SuperviseSuite`` action, whose thread runs the order of events:

1. gms_analyzer, hq_monitor, the recorders (unless record:=false) and trajectory_player
   (``start_paused``, ``exit_at_end``, ``wait_for_ready``) start with the params file and
   ``use_sim_time`` on one ROS domain, discovery kept on localhost (dds.py); each node dies with
   the launch process (lifeline.py) and sits in a session of its own, so a terminal's Ctrl-C
   reaches launch only, which then stops the nodes in order. A warm standby of the analyzer and
   the monitor waits beside them (standby.py).
2. Once the analyzer and the monitor report ``ready: true`` on /diagnostics (plan analysed) and
   the graph shows them and the recorders subscribed, the standbys in the graph and the
   params file's ``/**`` keys checked, ``/trajectory_player/resume`` is called.
3. The player exits 0 at the end of the entry; its summary file says how many states it
   published. The supervisor waits until analyzer and monitor have published as many
   (drained). Meanwhile a crashed analyzer or monitor is restarted: its standby promoted
   (SIGUSR1), or a new process after a back-off; a recorder that dies is reported.
4. The producers are stopped first; the recorders, once they hold what was published
   (``record_timeout``), last.
5. Accounting (run_report.py) from the nodes' summary files and the recordings; any shortfall is
   a LOSS line and exit code 1 (``ros2 launch``: launch's own non-zero code, 1).

A first Ctrl-C (SIGINT, SIGHUP) stops the run in that order; a second one during the shutdown
stops the recorders at once (files still finished) and the summary says what is missing.
"""

from __future__ import annotations

import collections
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from reentry_advisory.ros.readiness import Drain
from reentry_advisory.ros.standby import PROMOTE_SIGNAL, STANDBY_ENV
from reentry_advisory.supervisor.dds import (
    PACKAGE,
    default_params_file,
    domain_id_from_env,
    exe_dir,
    node_env,
    own_domain_id,
)
from reentry_advisory.supervisor.domain_lock import DomainLock
from reentry_advisory.supervisor.launched import LaunchedNode, LaunchError
from reentry_advisory.supervisor.ordered_stop import STOP_TIMEOUTS_S, OrderedStop
from reentry_advisory.supervisor.preflight import RESTARTABLE, Preflight, prepare_out
from reentry_advisory.supervisor.run_report import RunReport, _count
from reentry_advisory.supervisor.stall_watch import StallWatch
from reentry_advisory.supervisor.suite_graph import SuiteGraph
from reentry_gms.advisory.liveness import STALL_S
from reentry_gms.advisory.run_identity import new_run_id
from reentry_gms.errors import InputError
from reentry_gms.io import safe_paths

RECORDERS = ("mcap_recorder", "rerun_recorder")
PRODUCERS = ("trajectory_player", "gms_analyzer", "hq_monitor")

# [s] no published state for this long is a stalled player (at its end it waits up to 30 s for
# its readers' acknowledgements, publishing nothing: longer than that).
PLAYER_STALL_S = 45.0
# [s] delay before a restart after 0, 1, 2, ... earlier deaths in a row, each within
# STABLE_RUN_S of its process' start (a crash loop); a node that ran longer restarts at once.
RESTART_BACKOFF_S = (0.0, 1.0, 2.0, 4.0, 8.0)
STABLE_RUN_S = 30.0
# [s wall] after a standby was promoted, its successor starts this much later: its imports and
# model build must not take the CPU from the promoted node while it catches up.
NEXT_STANDBY_DELAY_S = 5.0
WATCHED_STATUS_PERIOD_S = 0.5  # [s wall] /diagnostics period of gms_analyzer and hq_monitor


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
    namespace: str = ""  # of every node and topic ("" = the root)
    node_output: str = "log"  # launch's output of the nodes: "screen" or "log" (OUT/logs always)
    # [s wall] no status, or input unanswered, this long: the node stalled (stall_watch.py)
    stall_timeout_s: float = STALL_S


@dataclass
class Incarnation:
    """What a crashed process of a restarted node had done (its last /diagnostics counters)."""

    counters: dict[str, str]
    exit_code: int | None


class Launcher(Preflight, SuiteGraph, StallWatch, OrderedStop, RunReport):
    def __init__(self, opts: LaunchOptions, log=print):
        self.opts = opts
        self.log = log
        self.domain_id = next(
            d for d in (opts.domain_id, domain_id_from_env(), own_domain_id()) if d is not None
        )
        self.params = Path(opts.params_file or default_params_file())
        # every message of this run carries it (run_identity.py); one launch per domain per host
        self.run_id = new_run_id()
        self.domain_lock = DomainLock(self.domain_id, namespace=opts.namespace)
        self.out = Path(opts.out)
        self.ns = f"/{opts.namespace}" if opts.namespace else ""
        self.summary_path = self.out / "hq_summary.json"
        self.analyzer_summary_path = self.out / "analyzer_summary.json"
        self.run_summary_path = self.out / "run_summary.json"
        # The nodes write their summaries here, the run copies them below --out at the end: a
        # full --out must not take the accounting's data with it.
        self.state_dir: Path | None = None
        self.summary_files: dict[str, Path] = {}
        self.children: dict[str, LaunchedNode] = {}
        self.params_of: dict[str, list[str]] = {}
        self.diag: dict[str, dict[str, str]] = {}
        self.ros = None
        self.failures: list[str] = []  # what went wrong, for the summary (besides LOSS)
        self.restarts: dict[str, int] = collections.Counter()
        self.past: dict[str, list[Incarnation]] = collections.defaultdict(list)
        self._pending_restart: dict[str, float] = {}  # name -> monotonic time to restart at
        self.spares: dict[str, LaunchedNode] = {}  # name -> its warm standby (standby.py)
        self._spare_due: dict[str, float] = {}  # name -> monotonic time to start a new standby
        self.spares_lost: dict[str, int] = collections.Counter()  # standbys that died waiting
        self.promoted: dict[str, int] = collections.Counter()  # restarts by promotion
        self.processes: dict[str, int] = collections.Counter()  # processes started per node
        self.played = False  # the player was resumed
        self.started_at: dict[str, float] = {}  # name -> monotonic start of its current process
        self.crash_streak: dict[str, int] = collections.Counter()  # deaths in a row (back-off)
        self.announced: set[str] = set()  # standbys whose readiness was logged
        self.recorders_dead: dict[str, int | None] = {}
        self.stopping = False
        self.hurry = False
        self.interrupted = False
        self.signals = 0
        self.n_states: int | None = None
        self.play_s = self.drain_s = self.record_s = self.effective_rtf = 0.0
        self.cpu_at_play: dict[str, float | None] = {}
        self.report: dict = {}
        self.code: int | None = None
        self.error: Exception | None = None  # bad input found before any node started
        self.viewer = None  # live_view.RerunWebViewer while --view serves
        self.live_nodes: list[tuple[str, list[str]]] = []  # --foxglove: the bridge
        self.recorders: list[tuple[str, list[str]]] = []
        self.dispersion: list[str] = []  # dispersion_summary:=F of analyzer and monitor
        self._context = None  # launch's context once SuperviseSuite runs
        self._initial: list = []  # entities of the launch description (before it runs)
        self._t_start = time.monotonic()
        self._init_liveness()
        self.out_lock: safe_paths.FolderLock | None = None

    # ---- the launch description ---------------------------------------------------------------
    def entities(self) -> list:
        """Check the run's inputs and outputs (InputError: nothing started), then the launch
        entities: every node of the run, the standbys and the supervisor."""
        from reentry_advisory.ros.run import check_params_file

        if self.opts.view and not self.opts.record:
            raise InputError("--view streams the rerun_recorder's review: not with --no-record")
        params_doc = check_params_file(str(self.params))
        self._check_play_window(params_doc)
        self.dispersion = self._check_dispersion(params_doc)
        prepare_out(self.out)
        self.out_lock = safe_paths.lock_folder(self.out)  # a second run on --out: exit 2
        try:
            self._check_outputs()
            self.domain_lock.acquire(self.run_id)  # InputError: another launch on this domain
        except BaseException:
            self.release_out()
            raise
        for f in (self.summary_path, self.analyzer_summary_path, self.run_summary_path):
            try:
                f.unlink(missing_ok=True)
            except OSError:
                pass
        self.state_dir = Path(tempfile.mkdtemp(prefix="reentry_launch_"))
        self.log(
            f"launch: ROS_DOMAIN_ID={self.domain_id} "
            f"(DDS {'on the network: --network' if self.opts.network else 'localhost only'}), "
            f"run {self.run_id}, "
            f"params {self.params}, "
            f"logs in {self.out / 'logs'}"
        )
        self.recorders = self._recorders()
        # the watched nodes report twice per second: a stall (stall_watch.py) is 4 missed statuses
        watched = [
            f"diagnostics_period_s:={WATCHED_STATUS_PERIOD_S!r}",
            *self._wait_for_recorders(),
        ]
        self._start("gms_analyzer", [*self.dispersion, *watched])
        self._start("hq_monitor", [*self.dispersion, *watched])
        for name, params in self.recorders + self.live_nodes:
            self._start(name, params)
        self._start("trajectory_player", self._player_params())
        if self.opts.standby:
            for name in RESTARTABLE:
                self._start(name, self.params_of[name], spare=True)
        from reentry_advisory.supervisor.suite_launch import SuperviseSuite

        return [*self._initial, SuperviseSuite(self)]

    def _summary_param(self, name: str) -> list[str]:
        assert self.state_dir is not None
        self.summary_files[name] = self.state_dir / f"{name}_summary.json"
        return [f"summary_file:={self.summary_files[name]}"]

    def _node_action(self, name: str, params: list[str], spare: bool):
        from launch_ros.actions import Node

        args = ["--params-file", str(self.params), "-p", "use_sim_time:=true"]
        if self.ns:
            args += ["-r", "/clock:=clock"]  # the player's clock is <ns>/clock
        if self.opts.strict:
            args += ["-p", "strict_parameters:=true"]  # unknown keys: exit 2 (run.py)
        if name in (*PRODUCERS, *RECORDERS):
            args += ["-p", f"run_id:={self.run_id}"]
        for p in (*params, *self.opts.node_params.get(name, [])):
            args += ["-p", p]
        env = node_env(self.domain_id, self.opts.network)
        if spare:
            env[STANDBY_ENV] = "1"
        kind = "recorder" if name in RECORDERS else "producer"
        kind = "viewer" if name in dict(self.live_nodes) else kind
        term, kill = STOP_TIMEOUTS_S[kind]
        if kind == "recorder":
            term = max(term, self.opts.record_timeout_s + 60.0)
        return Node(
            package=PACKAGE,
            executable=name,
            namespace=self.opts.namespace or None,
            ros_arguments=args,
            env=env,
            # "log": launch's log file only (its own "log" also puts stderr, rclpy's, on screen)
            output={"both": "log"} if self.opts.node_output == "log" else "screen",
            emulate_tty=False,
            sigterm_timeout=str(term),
            sigkill_timeout=str(kill),
        )

    def _start(self, name: str, params: list[str], spare: bool = False) -> LaunchedNode:
        """A node process (``spare``: its warm standby, kept in ``self.spares``): part of the
        launch description before the launch runs, included into the running launch after.
        The first process of a node logs to logs/<name>.log, a later one to logs/<name>.<k>.log."""
        if name in (*PRODUCERS, *RECORDERS):  # every process, a restarted or promoted one too
            params = [p for p in params if not p.startswith("summary_file:=")]
            params += self._summary_param(name)
        self.processes[name] += 1
        k = self.processes[name]
        handle = LaunchedNode(
            name,
            self._node_action(name, params, spare),
            self.out / "logs" / (f"{name}.log" if k == 1 else f"{name}.{k}.log"),
            launch_soon=self._launch_soon,
            launch_is_shutting_down=lambda: self._context is not None and self._context.is_shutdown,
        )
        if self._context is None:
            self._initial += handle.entities
        else:
            from launch import LaunchDescription
            from launch.events import IncludeLaunchDescription

            self._launch_soon(IncludeLaunchDescription(LaunchDescription(handle.entities)))
        if spare:
            self.spares[name] = handle
        else:
            self.children[name] = handle
            self.started_at[name] = time.monotonic()
        self.params_of[name] = [p for p in params if not p.startswith("summary_file:=")]
        return handle

    def _launch_soon(self, event) -> None:
        """Emit a launch event from the supervisor's thread (processed in launch's loop)."""
        ctx = self._context
        ctx.asyncio_loop.call_soon_threadsafe(ctx.emit_event_sync, event)

    def attach(self, context) -> None:
        self._context = context

    def _out_file(self, name: str) -> str:
        return str((self.out / name).resolve())

    def _player_params(self) -> list[str]:
        o = self.opts
        p = ["start_paused:=true", "exit_at_end:=true", "loop:=false"]
        p.append("wait_for_ready:=[gms_analyzer,hq_monitor]")
        p += self._wait_for_recorders()
        p.append(f"end_ack_timeout_s:={float(o.record_timeout_s)!r}")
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

    def _wait_for_recorders(self) -> list[str]:
        """Every producer's first message waits until its own graph shows the recorders subscribed
        and its writers have matched them (readiness.WritersMatched): discovery reaches each
        participant in its own time, the launch's graph is not the producer's."""
        names = ",".join(n for n, _ in self.recorders)
        return [f"wait_for_subscribed:=[{names}]"] if names else []

    def _recorders(self) -> list[tuple[str, list[str]]]:
        """The recorders' (name, parameters) (none with --no-record); sets the live views'."""
        out: list[tuple[str, list[str]]] = []
        if not self.opts.record:
            self.live_nodes = self._live_views(out)  # --foxglove needs no recording
            return out
        common = ["diagnostics_period_s:=0.5"]
        wanted = {
            "mcap_recorder": [f"output_path:={self._out_file('reentry_advisory')}"],
            "rerun_recorder": [
                f"output_path:={self._out_file('reentry_advisory.rrd')}",
                f"stall_timeout_s:={float(self.opts.stall_timeout_s)!r}",
            ],
        }
        for name in RECORDERS:
            if not (exe_dir() / name).is_file():
                self.log(
                    f"launch: warning: {name} is not installed ({exe_dir() / name}); "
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
        from reentry_advisory.recorders.runtime import SUITE_TOPICS

        names = dict.fromkeys([*SUITE_TOPICS, *self.opts.record_topics])
        return [f"topics:=[{','.join(names)}]"]

    def _live_views(self, recorders: list[tuple[str, list[str]]]) -> list[tuple[str, list[str]]]:
        """--view and --foxglove (live_view.start_live_views): the bridge node to start."""
        from reentry_advisory.live.live_view import start_live_views

        rerun = next((p for n, p in recorders if n == "rerun_recorder"), None)
        self.viewer, extra = start_live_views(self.opts, self.out, rerun, self.log)
        return extra

    # ---- processes ----------------------------------------------------------------------------
    def _failed(self, name: str, rc: int | None) -> LaunchError:
        child = self.children[name]
        # print()ed before rclpy is up ("[name] error: ..."), or the logger's "[ERROR] [t] [name]:"
        error = child.find(r"\berror: (.*)") or child.find(r"\[ERROR\] \[[\d.]+\] \[[^\]]+\]: (.*)")
        if rc == 2 and not self.played and error is not None:  # bad input at start: one line
            return LaunchError(f"launch: {name} failed (exit code 2): error: {error.group(1)}", 2)
        return LaunchError(
            f"launch: {name} failed (exit code {rc}); its last log lines:\n{child.last_lines()}",
            exit_code=2 if rc == 2 else 1,
        )

    def _check_alive(self) -> None:
        self._poll_interrupt()
        for name, c in self.children.items():
            if c.returncode is not None:
                raise self._failed(name, c.returncode)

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
                if self.stall_kills.pop(name, None) == c.pid:  # reported as a stall already
                    self.log(f"launch: {name} (stalled) stopped; restarting in {delay:g} s")
                else:
                    self.failures.append(f"{name} died (exit code {rc}) and was restarted")
                    self.log(
                        f"launch: {name} died (exit code {rc}); restarting in {delay:g} s; "
                        f"its last log lines:\n{c.last_lines(5)}"
                    )
                self._pending_restart[name] = now + delay
                continue
            raise self._failed(name, rc)
        self._supervise_spares(now)
        self._watch_liveness(now)

    def _restart(self, name: str, now: float) -> None:
        """Promote the node's warm standby (PROMOTE_SIGNAL; it is prepared and already in the DDS
        graph), or start a fresh process where there is none; a new standby follows later."""
        self.restarts[name] += 1
        self.liveness.forget(name, now)  # its successor is watched from its first status
        spare = self.spares.pop(name, None)
        if spare is not None and spare.running:
            spare.signal(PROMOTE_SIGNAL)
            self.children[name] = spare
            self.started_at[name] = now
            self.promoted[name] += 1
            self.log(
                f"launch: restarting {name} (restart {self.restarts[name]}): promoted its warm "
                f"standby (pid {spare.pid})"
            )
        else:
            if spare is not None:
                spare.shutdown()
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
                key = f"{name} {spare.pid}"
                if spare.pid is not None and key not in self.announced and self._spare_ready(name):
                    self.announced.add(key)
                    self.log(f"launch: warm standby of {name} ready (pid {spare.pid})")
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

    # ---- ROS side of the launcher -------------------------------------------------------------

    def _published(self, name: str) -> int:
        """Messages published by the analyzer / monitor so far, over all its processes."""
        return _count(self.diag.get(name, {}), "published") + sum(
            _count(i.counters, "published") for i in self.past[name]
        )

    def _drain(self, n_states: int) -> None:
        """Until analyzer and monitor have published n_states messages (or stop progressing)."""
        drain = Drain(self.opts.drain_timeout_s)
        while True:
            counts = {n: self._published(n) for n in RESTARTABLE}
            state = drain.update({n: c for n, c in counts.items() if c < n_states})
            if state == "done":
                return
            if state == "stalled":
                self.log(
                    f"launch: warning: drain stalled: analyzer {counts['gms_analyzer']}, monitor "
                    f"{counts['hq_monitor']} of {n_states} states"
                )
                return
            self._supervise()
            self._spin(0.2)

    # ---- signals ------------------------------------------------------------------------------
    def on_signal(self, signum, _frame) -> None:
        """First stop signal: stop the run in order (producers, then drained recorders);
        second: stop the recorders at once. (Runs in launch's main thread.)"""
        self.signals += 1
        if self.signals == 1:
            self.interrupted = True
            if self.stopping:
                self.log("launch: stop signal: letting the recorders finish (again to stop now)")
                self.failures.append("interrupted by the user")
        elif not self.hurry:
            self.hurry = True
            self.log("launch: second stop signal: stopping the recorders now")

    # ---- the whole run (the supervisor's thread) ----------------------------------------------
    def supervise(self) -> int:
        code = 0
        t_start = self._t_start
        try:
            self._ros_init()
            self._wait_ready([n for n, _ in self.recorders])
            self._check_wildcard_keys()
            t_ready = time.monotonic()
            self.log(f"launch: all nodes ready after {t_ready - t_start:.1f} s; playing")
            self.cpu_at_play = {n: c.cpu_s() for n, c in self.children.items()}
            self._resume_player()
            self.played = True
            player = self.children["trajectory_player"]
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
            played = self._summary("trajectory_player") or {}
            n_states = int(played.get("published", {}).get("/reentry/flight_state", 0))
            t_end = time.monotonic()
            self.play_s = t_end - t_ready
            self.log(
                f"launch: player finished: {n_states} states to t = "
                f"{played.get('last_mission_time', '?')} s in {self.play_s:.1f} s"
            )
            self._drain(n_states)
            self.drain_s = time.monotonic() - t_end  # how far the analysis lagged the player
            self.n_states = n_states
        except LaunchError as exc:
            if exc.exit_code == 2 and not self.played:  # bad input: nothing was flown
                self.stopping = True
                self._shutdown(2)
                self._copy_summaries()
                self.error = exc
                self.code = 2
                return 2
            self.log(str(exc))
            self.failures.append(str(exc).splitlines()[0])
            code = exc.exit_code
        except KeyboardInterrupt:
            self.log("launch: interrupted; stopping the producers, then the recorders")
            self.failures.append("interrupted by the user")
            code = 130
        self.stopping = True
        code = self._shutdown(code)
        self._copy_summaries()
        code = self._account(code, [n for n, _ in self.recorders])
        self.log(f"launch: done in {time.monotonic() - t_start:.1f} s (exit {code})")
        self.code = code
        return code

    def _copy_summaries(self) -> None:
        """The nodes' summary files to --out (hq_summary.json, analyzer_summary.json,
        logs/<node>_summary.json); a file that cannot be written is one warning line."""
        for name, src in self.summary_files.items():
            dst = {"gms_analyzer": self.analyzer_summary_path, "hq_monitor": self.summary_path}.get(
                name, self.out / "logs" / f"{name}_summary.json"
            )
            try:
                text = src.read_text()
            except OSError:
                continue  # the node wrote none (killed)
            try:
                dst.parent.mkdir(parents=True, exist_ok=True)
                safe_paths.write_text(dst, text)
            except OSError as exc:
                self.log(f"launch: warning: cannot write {dst}: {exc.strerror or exc}")

    def release_out(self) -> None:
        """Release the lock on --out (taken in ``entities``; the process' exit releases it too)."""
        if self.out_lock is not None:
            self.out_lock.release()
            self.out_lock = None

    def cleanup(self) -> None:
        self.domain_lock.release()
        if self.state_dir is not None:
            shutil.rmtree(self.state_dir, ignore_errors=True)
