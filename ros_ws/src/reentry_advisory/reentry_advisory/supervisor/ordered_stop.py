"""The end of a run in order: the producers stop first, the recorders once they hold what was
published (or ran out of time), the live views last. A mixin of ``launcher.Launcher``."""

from __future__ import annotations

import signal
import time

from reentry_advisory.ros.readiness import Drain
from reentry_advisory.supervisor.run_report import _count

RECORDERS = ("mcap_recorder", "rerun_recorder")
# [s] launch's escalation for a node asked to stop: SIGTERM this long after SIGINT (a node's
# clean exit, with its publishers flushed, can take seconds on a loaded machine; it ignores
# further stop signals while it cleans up), SIGKILL this long after that.
STOP_TIMEOUTS_S = {"producer": (10.0, 10.0), "recorder": (120.0, 10.0), "viewer": (3.0, 3.0)}
# [s] no recorder received anything new for this long while behind: what is missing is lost.
RECORDER_STALL_S = 60.0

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


class OrderedStop:
    def _retire_spares(self) -> None:
        """Each standby exits 0 on SIGINT without having created its node."""
        spares, self.spares = list(self.spares.values()), {}
        self._spare_due.clear()
        for c in spares:
            c.shutdown()
        for c in spares:
            c.exited.wait(STOP_TIMEOUTS_S["producer"][0])

    def _stop_group(self, group: list[str], code: int) -> int:
        """Shut the group's nodes down at once (launch's escalation) and wait for their exits."""
        running = {n: self.children[n] for n in group if n in self.children}
        was_running = {n: c.returncode is None for n, c in running.items()}
        for c in running.values():
            c.shutdown()
        for name, c in running.items():
            term, kill = STOP_TIMEOUTS_S["viewer" if name in dict(self.live_nodes) else "producer"]
            rc = c.stop(term + kill + 10.0)
            if rc in (0, None) or name in self.recorders_dead:
                continue
            how = "at shutdown" if was_running[name] else "before shutdown"
            msg = f"{name} failed {how} (exit code {rc})"
            self.failures.append(msg)
            self.log(f"launch: {msg}; its last log lines:\n{c.last_lines()}")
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
        and writes its summary; launch's SIGTERM and SIGKILL only after STOP_TIMEOUTS_S), the
        recorders get what those last seconds sent, and are stopped last."""
        self._pending_restart.clear()
        self._retire_spares()
        code = self._stop_group(["trajectory_player"], code)
        recorders = [n for n in RECORDERS if n in self.children]
        t0 = time.monotonic()
        caught_up = bool(recorders) and self.ros is not None
        if caught_up:
            caught_up = self._await_recorders(recorders, live=True)
        if self.hurry:  # a second stop signal: the recorders finish their files now, meanwhile
            for r in recorders:
                for _ in range(2):
                    self.children[r].signal(signal.SIGINT)
        code = self._stop_group(["gms_analyzer", "hq_monitor"], code)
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
        drain = Drain(RECORDER_STALL_S)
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
            state = drain.update(behind)
            if state == "done":
                return True
            now = time.monotonic()
            stalled = state == "stalled"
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
            c.stop(15.0)  # launch's escalation if one is still running
            rc = c.returncode
            if rc not in (0, None) and c.name not in self.recorders_dead:
                self.recorders_dead[c.name] = rc
                self.failures.append(f"{c.name} failed at shutdown (exit code {rc})")
                self.log(f"launch: {c.name} failed at shutdown (exit code {rc}):\n{c.last_lines()}")
