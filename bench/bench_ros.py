"""ROS benchmarks: a raw rclpy baseline and the advisory pipeline, measured side by side.

1. ``ros_echo_latency``: raw rclpy round trip between two processes. This process publishes
   reentry_msgs/FlightState on /bench/ping at 10 Hz; an echo peer (this file run with ``--echo``,
   a bare rclpy node) republishes each message unchanged on /bench/pong. Latency = receipt of
   the echo - publish, CLOCK_MONOTONIC [ms] (two DDS hops, no work).
2. ``ros_echo_throughput``: the same pair, flow-controlled burst (at most 100 messages in
   flight): echoed messages per wall second.
3. ``advisory_e2e_latency_1x_10hz``: the real gms_analyzer and hq_monitor processes; this process
   plays the embedded entry at 1x, 10 Hz (plan latched, /clock, flight states, as the player
   does) and measures publish of /reentry/flight_state -> receipt of the matching
   /reentry/handling_qualities (three DDS hops plus the analysis) [ms]. Ratio: e2e / echo
   median, measured in the same run. Target: p99 < 5 ms.
4. ``advisory_max_rtf_zero_loss_{5,10}hz``: the launcher (all nodes as processes, both
   recorders on) flies the whole embedded entry at 5 and 10 Hz at increasing requested
   real-time factors; the highest factor achieved whose accounting is complete (launcher exit 0:
   nothing missing on any topic in any column) with the analysis keeping up, and each node's CPU
   time per flight state (what bounds it). Side by side with the echo throughput of (2),
   measured in the same run. Target: 10 Hz at >= 100.
5. ``ros_transport_floor_cpu_per_state``: what rclpy's transport alone costs per flight state,
   measured in the same run: a source process publishes the five messages of a state
   (FlightState, NavSatFix, StabilityAdvisory with its 91 bars, ModalState, HandlingQualities:
   real payload sizes) and a sink process takes them with the suite's readers (FLOOR_READERS:
   the analyzer's, the monitor's and both recorders', no work in the callbacks); CPU time of
   both processes per state [ms]. Each max-rtf run then reports its total CPU per state against
   it (``cpu_to_transport_floor``; the target is at most 2).
6. ``ros_transport_floor_suite_layout_cpu_per_state``: the same messages in the suite's layout:
   the readers in four sink processes as the suite holds and takes them (SUITE_SINKS), each
   message published by the process that publishes it in the suite (the source the player's
   two, the analyzer's and monitor's sinks their answers to each message taken: ANSWERS); and,
   per max-rtf run, that floor with the source paced at the run's achieved state rate on the
   player's loop timer (``paced_floor_ms_per_state``).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ECHO_IN, ECHO_OUT = "/bench/ping", "/bench/pong"
E2E_WINDOW = (
    150.0,
    250.0,
)  # [s] mission time window played for the 1x latency (P minimum near 225 s)


# Readers per topic in a run with both recorders (analyzer, monitor, mcap_recorder, rerun_recorder).
FLOOR_READERS = {
    "/reentry/flight_state": 3,
    "/reentry/fix": 1,
    "/reentry/stability": 2,
    "/reentry/modes": 3,
    "/reentry/handling_qualities": 2,
}


def _floor_messages():
    """One state's five messages, at the suite's real payload sizes."""
    from reentry_advisory.ros import conversions
    from reentry_msgs.msg import (
        HandlingQualities,
        ModalState,
        Mode,
        ModeLevel,
        StabilityAdvisory,
    )

    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory

    traj = load_trajectory(default_trajectory())
    state = conversions.flight_state_msg(traj.at(500.0), traj.reference_length, 0)
    n = 91
    adv = StabilityAdvisory(header=state.header, p=0.7, valid=True)
    adv.window_time = adv.window_p = adv.window_p_low = adv.window_p_high = [0.5] * n
    adv.window_level3_probability = [0.0] * n
    adv.window_valid = adv.window_band_valid = [True] * n
    adv.window_source = bytes(n)
    names = ("short_period", "phugoid", "roll", "spiral", "dutch_roll")
    modes = ModalState(header=state.header, valid=True)
    modes.modes = [Mode(name=m, roots_real=[-0.1], roots_imag=[0.5], level=2) for m in names]
    hq = HandlingQualities(header=state.header)
    hq.modes = [ModeLevel(name=m, level=2, reason="Level 2: zeta 0.300") for m in names]
    return {
        "/reentry/flight_state": state,
        "/reentry/fix": conversions.nav_sat_fix(state),
        "/reentry/stability": adv,
        "/reentry/modes": modes,
        "/reentry/handling_qualities": hq,
    }


# The same readers as the suite's processes hold them (the mcap_recorder takes raw CDR).
SUITE_SINKS = {
    "gms_analyzer": {"/reentry/flight_state": False},
    "hq_monitor": {"/reentry/modes": False},
    "mcap_recorder": {t: True for t in FLOOR_READERS},
    "rerun_recorder": {
        t: False
        for t in (
            "/reentry/flight_state",
            "/reentry/stability",
            "/reentry/modes",
            "/reentry/handling_qualities",
        )
    },
}
assert all(
    sum(t in readers for readers in SUITE_SINKS.values()) == k for t, k in FLOOR_READERS.items()
)
RECORDERS = ("mcap_recorder", "rerun_recorder")  # their sinks poll (_polled_readers)
# In the suite's layout each of a state's five messages is published by the process that
# publishes it in the suite, on receipt of what it answers (the analyzer's two per flight state,
# the monitor's one per modes message); the source is the player (its two).
ANSWERS = {
    "gms_analyzer": ("/reentry/modes", "/reentry/stability"),
    "hq_monitor": ("/reentry/handling_qualities",),
}
PLAYER_TOPICS = ("/reentry/flight_state", "/reentry/fix")


def _floor_main(
    role: str, n: int, process: str = "", rate: float = 0.0, suite: bool = False
) -> int:
    """--floor-source N [RATE [suite]]: publish N states once every reader has matched, in
    bursts of 50 (RATE 0) or RATE states per wall second on the player's loop timer
    (tick_period), as the entry at that rate publishes them: all five messages, or with
    ``suite`` the player's two (PLAYER_TOPICS); --floor-sink N [NAME]: take them with
    FLOOR_READERS readers in one plain rclpy node, woken per message, or with the readers of the
    suite's process NAME (SUITE_SINKS) taken as that process takes them: a SuiteNode, the
    analyzer and the monitor woken per message and taking what waits behind it, each publishing
    its answers (ANSWERS) for every message taken, the recorders polled. Each prints its CPU
    time for the N states [s]."""
    import rclpy
    from reentry_advisory.nodes.trajectory_player import tick_period
    from reentry_advisory.ros import qos

    rclpy.init()
    name = "_".join(("bench_floor", role, *([process] if process else [])))
    if process:  # a sink of the suite's layout is the Node the suite's processes are
        from reentry_advisory.ros.suite_node import SuiteNode

        node = SuiteNode(name)
    else:
        node = rclpy.create_node(name)
    msgs = _floor_messages()

    def publishers(topics):  # returned once every reader of FLOOR_READERS has matched
        pubs = {t: node.create_publisher(type(msgs[t]), t, qos.STREAM) for t in topics}
        while any(pubs[t].get_subscription_count() < FLOOR_READERS[t] for t in topics):
            rclpy.spin_once(node, timeout_sec=0.05)
        return pubs

    if role == "source":
        pubs = publishers(PLAYER_TOPICS if suite else list(msgs))
        time.sleep(0.5)
        t0, start, k = time.process_time(), time.monotonic(), 0
        while k < n:
            due = n if rate <= 0 else min(n, int((time.monotonic() - start) * rate) + 1)
            while k < due:
                for topic, pub in pubs.items():
                    pub.publish(msgs[topic])
                k += 1
                if rate <= 0 and k % 50 == 0:
                    time.sleep(0.01)  # no burst beyond the readers' queues: nothing is lost
            if rate > 0:
                time.sleep(tick_period(rate))
        cpu = time.process_time() - t0
        for pub in pubs.values():
            pub.wait_for_all_acked()
    else:
        got = {"n": 0}
        answers = {}
        readers = (
            {(t, raw): 1 for t, raw in SUITE_SINKS[process].items()}
            if process
            else {(t, False): k for t, k in FLOOR_READERS.items()}
        )
        if process in RECORDERS:
            _polled_readers(node, msgs, readers, got)
        else:
            answers = publishers(ANSWERS.get(process, ()))

            def answer(k: int) -> None:
                for _ in range(k):
                    for topic, pub in answers.items():
                        pub.publish(msgs[topic])

            _woken_readers(node, msgs, readers, got, batch=bool(process), answer=answer)
        print("floor sink ready", flush=True)
        total = n * sum(readers.values())
        while got["n"] == 0:
            rclpy.spin_once(node, timeout_sec=0.05)
        t0 = time.process_time()
        while got["n"] < total:
            rclpy.spin_once(node, timeout_sec=1.0)
        cpu = time.process_time() - t0
        # a writer gone before every reader acknowledged cannot resend what loopback UDP
        # dropped in a burst: the recorders' sinks would wait for it for good
        for pub in answers.values():
            pub.wait_for_all_acked()
    print(f"floor cpu {cpu:.6f}", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def _woken_readers(node, msgs, readers, got, batch: bool, answer) -> None:
    """Readers the executor wakes for, counting into got["n"] and calling answer(k) for the k
    messages each callback takes; with ``batch`` each callback also takes what is already
    queued behind its message, as the analyzer and the monitor do (batching.take_more; up to the
    monitor's MAX_BATCH, the analyzer's max_batch is 100: at the floor's rates neither bound is
    reached)."""
    from reentry_advisory.nodes.hq_monitor import MAX_BATCH
    from reentry_advisory.ros import qos
    from reentry_advisory.ros.batching import take_more

    for (topic, raw), k in readers.items():
        for _ in range(k):
            sub = {}

            def take(_msg, sub=sub) -> None:
                k = 1 + (len(take_more(sub["s"], MAX_BATCH - 1)) if batch else 0)
                got["n"] += k
                answer(k)

            sub["s"] = node.create_subscription(type(msgs[topic]), topic, take, qos.STREAM, raw=raw)


def _polled_readers(node, msgs, readers, got) -> None:
    """Readers the executor never wakes for, emptied every POLL_S on a steady timer, as the
    recorders hold theirs (batching.Polled, take_waiting, their batch bound)."""
    from rclpy.clock import Clock, ClockType
    from reentry_advisory.recorders.runtime import MAX_BATCH
    from reentry_advisory.ros import qos
    from reentry_advisory.ros.batching import POLL_S, Polled, take_waiting

    group = Polled()
    subs = {
        f"{topic} {i}": node.create_subscription(
            type(msgs[topic]), topic, lambda _m: None, qos.STREAM, raw=raw, callback_group=group
        )
        for (topic, raw), k in readers.items()
        for i in range(k)
    }

    def poll() -> None:
        got["n"] += sum(len(q) for q in take_waiting(subs, MAX_BATCH).values())

    node.create_timer(POLL_S, poll, clock=Clock(clock_type=ClockType.STEADY_TIME))


def _transport_floor(env: dict, tmp: Path, n: int, layout: str = "one", rate: float = 0.0) -> float:
    """CPU per state of the transport alone [ms]: a source process and the readers of
    FLOOR_READERS in one sink process (layout "one"), or in the suite's four reader processes
    (layout "suite": SUITE_SINKS, each waking for its own messages as the nodes do, and each
    message published by the process that publishes it in the suite: ANSWERS); the source in
    bursts (rate 0) or paced at ``rate`` states per wall second (_floor_main)."""
    import re

    me = str(Path(__file__).resolve())
    names = [""] if layout == "one" else list(SUITE_SINKS)
    sinks = [
        Child(
            f"floor_sink{('_' + s) if s else ''}",
            [sys.executable, me, "--floor-sink", str(n), *([s] if s else [])],
            env,
            tmp / f"sink{s}.log",
        )
        for s in names
    ]
    try:
        for sink in sinks:
            sink.start()
        for sink in sinks:
            _wait_line(sink, "floor sink ready", 60)
        src = Child(
            "floor_source",
            [
                sys.executable,
                me,
                "--floor-source",
                str(n),
                repr(rate),
                *(["suite"] * (layout == "suite")),
            ],
            env,
            tmp / "src.log",
        )
        src.start()
        try:
            _wait_line(src, "floor cpu", 300)
            for sink in sinks:
                _wait_line(sink, "floor cpu", 300)
        finally:
            src.stop()
    finally:
        for sink in sinks:
            sink.stop()

    def cpu(c) -> float:
        line = next(ln for ln in c.lines if ln.startswith("floor cpu"))
        return float(re.search(r"floor cpu ([\d.]+)", line).group(1))

    return 1e3 * (cpu(src) + sum(cpu(s) for s in sinks)) / n


def _echo_main() -> int:
    """The echo peer: republish every /bench/ping on /bench/pong."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import FlightState

    rclpy.init()
    node = rclpy.create_node("bench_echo_peer")
    pub = node.create_publisher(FlightState, ECHO_OUT, qos.STREAM)
    node.create_subscription(FlightState, ECHO_IN, pub.publish, qos.STREAM)
    print("echo peer ready", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


class _Ros:
    """An rclpy node in this process on the bench's domain."""

    def __init__(self, domain_id: int):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.rclpy = rclpy
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = rclpy.create_node("bench_ros", context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)

    def spin_until(self, pred, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if pred():
                return True
            self.ex.spin_once(timeout_sec=0.01)
        return pred()

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.ex.spin_once(timeout_sec=max(0.0, min(0.01, deadline - time.monotonic())))

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.ctx)


def _states(traj, t0: float, t1: float, rate: float):
    from reentry_advisory.ros import conversions

    ts = t0 + np.arange(int(round((t1 - t0) * rate)) + 1) / rate
    return ts, [
        conversions.flight_state_msg(traj.at(t), traj.reference_length, k) for k, t in enumerate(ts)
    ]


def _echo(ros: _Ros, traj, n_latency: int, n_burst: int) -> tuple[np.ndarray, list[float]]:
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import FlightState

    sent: dict[int, float] = {}
    lat: list[float] = []
    got: list[int] = []

    def on_pong(msg):
        t = time.monotonic()
        got.append(msg.sequence)
        if msg.sequence in sent:
            lat.append((t - sent.pop(msg.sequence)) * 1e3)

    pub = ros.node.create_publisher(FlightState, ECHO_IN, qos.STREAM)
    ros.node.create_subscription(FlightState, ECHO_OUT, on_pong, qos.STREAM)
    if not ros.spin_until(
        lambda: pub.get_subscription_count() > 0 and ros.node.count_publishers(ECHO_OUT) > 0, 30
    ):
        raise RuntimeError("echo peer did not match")
    _, msgs = _states(traj, 0.0, (n_latency + n_burst) / 10.0, 10.0)
    deadline = time.monotonic() + 20  # warm-up: until the peer answers
    while not got and time.monotonic() < deadline:
        pub.publish(msgs[0])
        ros.spin_for(0.05)
    got.clear()
    sent.clear()
    lat.clear()
    period = 0.1
    t_next = time.monotonic()
    for k in range(1, n_latency + 1):
        m = msgs[k]
        m.sequence = k
        sent[k] = time.monotonic()
        pub.publish(m)
        t_next += period
        ros.spin_for(max(0.0, t_next - time.monotonic()))
    ros.spin_until(lambda: len(got) >= n_latency, 5)
    latency = np.array(lat)

    # Throughput: flow-controlled burst, at most `window` messages in flight.
    got.clear()
    window, chunk = 100, max(n_burst // 10, 1)
    rates = []
    k0 = 1_000_000
    t_chunk, done_chunk = time.monotonic(), 0
    sent_n = 0
    while len(got) < n_burst:
        while sent_n < n_burst and sent_n - len(got) < window:
            m = msgs[(sent_n % (len(msgs) - 1)) + 1]
            m.sequence = k0 + sent_n
            pub.publish(m)
            sent_n += 1
        ros.ex.spin_once(timeout_sec=0.01)
        if len(got) - done_chunk >= chunk:
            now = time.monotonic()
            rates.append((len(got) - done_chunk) / (now - t_chunk))
            t_chunk, done_chunk = now, len(got)
    return latency, rates


def _e2e_latency(ros: _Ros, traj, t0: float, t1: float, rate: float) -> tuple[np.ndarray, int, int]:
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import FlightState, HandlingQualities
    from rosgraph_msgs.msg import Clock

    sent: dict[int, float] = {}
    lat: list[float] = []
    received = [0]

    def on_hq(msg):
        t = time.monotonic()
        received[0] += 1
        s = sent.pop(msg.sequence, None)
        if s is not None:
            lat.append((t - s) * 1e3)

    clock_pub = ros.node.create_publisher(Clock, "/clock", qos.CLOCK)
    state_pub = ros.node.create_publisher(FlightState, "/reentry/flight_state", qos.STREAM)
    ros.node.create_subscription(
        HandlingQualities, "/reentry/handling_qualities", on_hq, qos.STREAM
    )
    _, msgs = _states(traj, t0, t1, rate)
    if not ros.spin_until(
        lambda: (
            state_pub.get_subscription_count() > 0
            and ros.node.count_publishers("/reentry/handling_qualities") > 0
        ),
        60,
    ):
        raise RuntimeError("analyzer/monitor did not match")
    period = 1.0 / rate
    t_next = time.monotonic()
    for m in msgs:
        clock = Clock()
        clock.clock = m.header.stamp
        clock_pub.publish(clock)
        sent[m.sequence] = time.monotonic()
        state_pub.publish(m)
        t_next += period
        ros.spin_for(max(0.0, t_next - time.monotonic()))
    ros.spin_until(lambda: received[0] >= len(msgs), 10)
    return np.array(lat), len(msgs), received[0]


class Child:
    """A benchmark peer process: its output kept line by line."""

    def __init__(self, name: str, cmd: list[str], env: dict, log_path: Path) -> None:
        self.name, self.cmd, self.env, self.log_path = name, cmd, env, log_path
        self.lines: list[str] = []
        self.proc = None

    def start(self) -> None:
        import subprocess
        import threading

        self.proc = subprocess.Popen(
            self.cmd, env=self.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, start_new_session=True,
        )  # fmt: skip
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        with open(self.log_path, "w") as log:
            for line in self.proc.stdout:
                self.lines.append(line.rstrip("\n"))
                log.write(line)

    def find(self, text: str) -> bool:
        return any(text in line for line in list(self.lines))

    @property
    def returncode(self):
        return self.proc.poll()

    def last_lines(self, n: int = 15) -> str:
        return "\n".join(self.lines[-n:])

    def stop(self) -> None:
        from reentry_advisory.ros.processes import stop_process_group

        stop_process_group(self.proc)


def _wait_line(child, text: str, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if child.find(text):
            return
        if child.returncode is not None:
            break
        time.sleep(0.05)
    raise RuntimeError(f"{child.name}: no '{text}' line:\n{child.last_lines()}")


def _max_rtf(candidates: list[float], rate_hz: float, out: Path) -> tuple[float, list[dict]]:
    """Highest real-time factor achieved (mission time played / wall time of the play) at which
    the launcher's accounting is complete (every message of every topic published, received by
    analyzer and monitor, in the bag and in the .rrd: the recorders on) and the analysis lagged
    the player by at most 10 % of the play time at the end (sustained, not merely buffered; the
    recorders may finish later, reported). Each run also gives each node's CPU time per flight
    state, which bounds what the machine's cores can sustain."""
    from reentry_advisory.supervisor.suite_launch import run_launch

    best, runs = 0.0, []
    for rtf in candidates:
        out_dir = out / f"{rate_hz:g}hz_{rtf:g}x"
        lines: list[str] = []
        t = time.monotonic()
        args = {"rtf": repr(rtf), "rate": repr(rate_hz), "out": str(out_dir), "node_output": "log"}
        code, launcher = run_launch(args, log=lines.append)
        wall = time.monotonic() - t
        rep = launcher.report
        zero_loss = code == 0 and bool(rep.get("complete")) and rep.get("states", 0) > 0
        play, lag = launcher.play_s, launcher.drain_s
        sustained = zero_loss and lag <= 0.1 * play
        cpu = rep.get("cpu_ms_per_state", {})
        runs.append(
            {
                "rtf": rtf,
                "effective_rtf": rep.get("effective_rtf"),
                "cpu_ms_per_state": cpu,
                "cpu_ms_per_state_total": round(sum(cpu.values()), 3),
                "rate_hz": rate_hz,
                "states": rep.get("states"),
                "exit": code,
                "zero_loss": zero_loss,
                "loss": rep.get("loss", [])[:6],
                "play_s": round(play, 2),
                "analysis_lag_s": round(lag, 2),
                "recorders_after_producers_s": round(launcher.record_s, 2),
                "sustained": sustained,
                "wall_s": round(wall, 2),
                "load_1min": os.getloadavg()[0],
            }
        )
        print(f"   rtf {rtf:g}: {runs[-1]}", flush=True)
        if not sustained:
            break
        # The player publishes what is due as fast as it can: beyond what the machine sustains
        # the achieved factor is below the requested one (states delayed, not dropped).
        best = max(best, min(rtf, float(rep.get("effective_rtf") or 0.0)))
    return best, runs


def run(ctx) -> list[dict]:
    from reentry_advisory.supervisor.dds import apply_env, dds_env, exe_dir, node_env
    from run import summarize

    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory

    traj = load_trajectory(default_trajectory())
    # BENCH_ROS_DOMAIN: a domain of the caller's own (a test suite may run on 190-198 beside it)
    domain = int(os.environ.get("BENCH_ROS_DOMAIN") or 190 + os.getpid() % 9)
    env = node_env(domain)
    tmp = Path(tempfile.mkdtemp(prefix="bench_ros_"))
    n_lat = 60 if ctx.quick else 300
    n_burst = 1000 if ctx.quick else 5000
    results = []

    apply_env(os.environ, dds_env())  # this process' participant: localhost only, as the nodes
    ros = _Ros(domain)
    echo = Child(
        "echo_peer",
        [sys.executable, str(Path(__file__).resolve()), "--echo"],
        env,
        tmp / "echo.log",
    )
    echo.start()
    try:
        _wait_line(echo, "echo peer ready", 30)
        echo_lat, rates = _echo(ros, traj, n_lat, n_burst)
    finally:
        echo.stop()
    echo_med = float(np.median(echo_lat))
    results.append(
        summarize(
            echo_lat,
            "ms",
            "ros_echo_latency",
            p99=float(np.percentile(echo_lat, 99)),
            notes="raw rclpy FlightState round trip between two processes at 10 Hz",
        )
    )
    results.append(
        summarize(
            rates,
            "msg/s",
            "ros_echo_throughput",
            notes="raw rclpy echo, flow-controlled (100 in flight), FlightState",
        )
    )

    # End-to-end at 1x, 10 Hz through the real analyzer and monitor processes.
    procs = []
    try:
        for exe in ("gms_analyzer", "hq_monitor"):
            c = Child(
                exe,
                [str(exe_dir() / exe), "--ros-args", "-p", "use_sim_time:=true"],
                env,
                tmp / f"{exe}.log",
            )
            c.start()
            procs.append(c)
        for c in procs:
            _wait_line(c, "ready", 60)
        t1 = E2E_WINDOW[0] + n_lat / 10.0
        lat, n_sent, n_got = _e2e_latency_after_plan(ros, traj, procs, E2E_WINDOW[0], t1)
    finally:
        for c in procs:
            c.stop()
        ros.close()
    p99 = float(np.percentile(lat, 99))
    results.append(
        summarize(
            lat,
            "ms",
            "advisory_e2e_latency_1x_10hz",
            p99=p99,
            reference={"name": "ros_echo_latency", "median": echo_med},
            ratio=float(np.median(lat)) / echo_med,
            ratio_definition="e2e median / raw echo median (same run)",
            target="p99 < 5 ms",
            target_met=bool(p99 < 5.0),
            sent=n_sent,
            received=n_got,
            notes=f"flight_state publish -> handling_qualities receipt, mission t "
            f"{E2E_WINDOW[0]:g}..{t1:g} s",
        )
    )

    plan = {
        5.0: [100.0] if ctx.quick else [50.0, 100.0],
        10.0: [] if ctx.quick else [50.0, 100.0],
    }
    # BENCH_ROS_RTF="5:100,200;10:100" replaces the candidates (a full entry with recorders
    # takes minutes on a loaded machine).
    if os.environ.get("BENCH_ROS_RTF"):
        plan = {
            float(rate): [float(x) for x in xs.split(",")]
            for rate, _, xs in (
                part.partition(":") for part in os.environ["BENCH_ROS_RTF"].split(";")
            )
        }
    echo_median = float(np.median(rates))
    n_floor = 500 if ctx.quick else 2000
    floor, suite_floor = [], []
    for _ in range(1 if ctx.quick else 3):  # the two layouts side by side, alternating
        floor.append(_transport_floor(env, tmp, n_floor))
        suite_floor.append(_transport_floor(env, tmp, n_floor, layout="suite"))
    floor_ms, suite_floor_ms = float(np.median(floor)), float(np.median(suite_floor))
    results.append(
        summarize(
            floor,
            "ms",
            "ros_transport_floor_cpu_per_state",
            states=n_floor,
            readers=FLOOR_READERS,
            notes="CPU (source + sink process) per flight state of rclpy's transport alone: the "
            "five publications of a state and the suite's readers taking them, no work",
        )
    )
    results.append(
        summarize(
            suite_floor,
            "ms",
            "ros_transport_floor_suite_layout_cpu_per_state",
            states=n_floor,
            readers=SUITE_SINKS,
            reference={"name": "ros_transport_floor_cpu_per_state", "median": floor_ms},
            ratio=suite_floor_ms / floor_ms,
            ratio_definition="suite-layout floor / one-sink floor (same run)",
            notes="the same publications and readers in the suite's layout: the readers in four "
            "SuiteNode processes as the suite's nodes hold and take them (the mcap_recorder's "
            "raw; the analyzer and monitor woken per message, the recorders polled), each message "
            "published by the process that publishes it in the suite (the analyzer's and the "
            "monitor's answers on receipt). Reported beside the one-sink floor",
        )
    )
    for rate_hz, candidates in plan.items():
        if not candidates:
            continue
        best, runs = _max_rtf(candidates, rate_hz, tmp)
        for r in runs:
            r["transport_floor_ms_per_state"] = round(floor_ms, 3)
            total = r.get("cpu_ms_per_state_total")
            r["cpu_to_transport_floor"] = round(total / floor_ms, 2) if total else None
            r["suite_layout_floor_ms_per_state"] = round(suite_floor_ms, 3)
            r["cpu_to_suite_layout_floor"] = round(total / suite_floor_ms, 2) if total else None
            # the suite-layout floor at the state rate this run achieved (its wake-ups per
            # state grow as the rate falls: fewer messages wait at each wake)
            if total and r.get("effective_rtf"):
                rate = r["effective_rtf"] * rate_hz
                paced = [
                    _transport_floor(env, tmp, n_floor, layout="suite", rate=rate)
                    for _ in range(1 if ctx.quick else 3)
                ]
                r["paced_floor_ms_per_state"] = round(float(np.median(paced)), 3)
                r["paced_floor_samples_ms"] = [round(x, 3) for x in paced]
                r["cpu_to_paced_floor"] = round(total / float(np.median(paced)), 2)
        results.append(
            {
                "name": f"advisory_max_rtf_zero_loss_{rate_hz:g}hz",
                "unit": "x",
                "median": best,
                "n": len(runs),
                "spread": {},
                "runs": runs,
                "target": ">= 100",
                "target_met": best >= 100,
                "reference": {"name": "ros_echo_throughput", "median": echo_median},
                "states_per_s_at_best": best * rate_hz,
                "cpu_ms_per_state_total_last": runs[-1].get("cpu_ms_per_state_total"),
                "transport_floor_ms_per_state": round(floor_ms, 3),
                "cpu_to_transport_floor_last": runs[-1].get("cpu_to_transport_floor"),
                "cpu_to_paced_floor_last": runs[-1].get("cpu_to_paced_floor"),
                "cpu_target": "total CPU per state <= 2 x the transport floor (same run)",
                "cpu_bound_states_per_s": (
                    round((os.cpu_count() or 1) * 1e3 / runs[-1]["cpu_ms_per_state_total"], 1)
                    if runs[-1].get("cpu_ms_per_state_total")
                    else None
                ),
                "ratio": best * rate_hz / echo_median,
                "ratio_definition": "flight states per wall second at the best rtf / raw echo "
                "throughput (msg/s), same run",
                "notes": f"full embedded entry at {rate_hz:g} Hz through the launcher with both "
                "recorders; highest achieved real-time factor whose accounting table is complete "
                "(every topic: published = received = in the bag = in the .rrd) with the "
                "analysis at most 10 % of the play time behind the player",
            }
        )
    return results


def _e2e_latency_after_plan(ros, traj, procs, t0, t1):
    """Publish the plan, wait for both nodes to log 'plan analysed', then time the stream."""
    from reentry_advisory.ros import conversions, qos
    from reentry_msgs.msg import TrajectoryPlan

    plan_pub = ros.node.create_publisher(TrajectoryPlan, "/reentry/plan", qos.LATCHED)
    plan_pub.publish(conversions.plan_msg(traj))
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not all(c.find("plan analysed") for c in procs):
        ros.spin_for(0.1)
    for c in procs:
        _wait_line(c, "plan analysed", 1)
    return _e2e_latency(ros, traj, t0, t1, 10.0)


if __name__ == "__main__":
    if "--echo" in sys.argv:
        sys.exit(_echo_main())
    if "--floor-source" in sys.argv:
        n, *rest = sys.argv[sys.argv.index("--floor-source") + 1 :][:3]
        rate = float(rest[0]) if rest else 0.0
        sys.exit(_floor_main("source", int(n), rate=rate, suite=rest[1:] == ["suite"]))
    if "--floor-sink" in sys.argv:
        n, *process = sys.argv[sys.argv.index("--floor-sink") + 1 :][:2]
        sys.exit(_floor_main("sink", int(n), *process))
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from run import main

    sys.exit(main(["--only", "bench_ros", *sys.argv[1:]]))
