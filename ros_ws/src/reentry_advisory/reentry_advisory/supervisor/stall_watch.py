"""The supervisor's liveness watch over gms_analyzer and hq_monitor (a mixin of
``launcher.Launcher``), with the core's rule (``reentry_gms.advisory.liveness``): each node's own
status on /diagnostics feeds it; a stalled node (``kill -STOP``, a hung callback) is

- logged at once and listed in the run's summary (``stalls``: node, start as mission time and
  wall time since play, duration, how it ended); a run with a stall is not complete (FAILED line);
- reported on /diagnostics (status ``advisory_launcher: liveness``, ERROR while a node is
  stalled), so the cockpit's advisory log and any diagnostics tool see it;
- replaced as a crashed node would be (SIGKILL, then its warm standby promoted, or a fresh
  process): a hung process must not come back later with answers that look current. Where the
  node cannot be restarted any more, the stall is reported and lasts until it answers again.
"""

from __future__ import annotations

import os
import signal
import time
from dataclasses import asdict

from reentry_advisory.supervisor.preflight import RESTARTABLE
from reentry_gms.advisory.liveness import LivenessWatch

# Each node's input counter; what it dropped or rejected (counted, never answered) is not owed.
RECEIVED = {"gms_analyzer": "states_received", "hq_monitor": "modes_received"}
LIVENESS_STATUS = "advisory_launcher: liveness"
LIVENESS_PERIOD_S = 0.5  # [s wall] between its /diagnostics statuses


def _int(values: dict, key: str) -> int:
    try:
        return int(values.get(key, 0))
    except (TypeError, ValueError):
        return 0


def owed_inputs(values: dict, received_key: str) -> int:
    """Inputs of a node's status that call for an answer: received less dropped/rejected ones
    (the /clock rejections are not inputs)."""
    skipped = sum(
        _int(values, k)
        for k in values
        if k.startswith(("dropped_", "rejected_")) and not k.startswith("rejected_clock")
    )
    return _int(values, received_key) - skipped


class StallWatch:
    def _init_liveness(self) -> None:
        self.liveness = LivenessWatch(self.opts.stall_timeout_s)
        self.stall_kills: dict[str, int] = {}  # name -> pid stopped for a stall
        self._stall_mission: dict[str, float | None] = {}  # name -> mission time at last status
        self._stall_start_mission: dict[tuple[str, float], float | None] = {}
        self._liveness_pub = None
        self._liveness_sent = 0.0
        self._t_play: float | None = None

    def _create_liveness_publisher(self, node) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        from reentry_advisory.ros import qos

        self._liveness_pub = node.create_publisher(
            DiagnosticArray, f"{self.ns}/diagnostics", qos.DIAGNOSTICS
        )

    def _heard(self, name: str, values: dict) -> None:
        """A status of ``name`` arrived (from SuiteGraph._on_diag)."""
        if not self.played or self.stopping or name not in RECEIVED:
            return
        if self._t_play is None:
            self._t_play = time.monotonic()
        now = time.monotonic()
        self.liveness.heard(
            name, now, _int(values, "published"), owed_inputs(values, RECEIVED[name])
        )
        mt = self.diag.get("trajectory_player", {}).get("mission_time")
        try:
            self._stall_mission[name] = float(mt)
        except (TypeError, ValueError):
            self._stall_mission[name] = None

    def _watch_liveness(self, now: float) -> None:
        if not self.played or self.stopping:
            return
        for name in self.liveness.update(now):
            self._on_stall(name, now)
        if now - self._liveness_sent >= LIVENESS_PERIOD_S:
            self._publish_liveness(now)

    def _on_stall(self, name: str, now: float) -> None:
        since = self.liveness.stalled_since(name)
        assert since is not None
        mt = self._stall_mission.get(name)
        self._stall_start_mission[(name, since)] = mt
        at = f"mission time ~{mt:.1f} s" if mt is not None else "an unknown mission time"
        msg = (
            f"{name} stalled: no status or answer for {now - since:.1f} s of wall time "
            f"(stall timeout {self.liveness.stall_s:g} s), since {at}"
        )
        child = self.children.get(name)
        can_restart = name in RESTARTABLE and self.restarts[name] < self.opts.max_restarts
        if can_restart and child is not None and child.pid is not None and child.running:
            how = "its warm standby" if name in self.spares else "a new process"
            self.log(f"launch: {msg}; stopping it (SIGKILL), replacing it with {how}")
            self.stall_kills[name] = child.pid
            try:
                os.kill(child.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        else:
            self.log(f"launch: {msg}; not replaced (no restart left); its late answers are late")
        self.failures.append(msg)
        self._publish_liveness(now)

    def _publish_liveness(self, now: float) -> None:
        if self._liveness_pub is None:
            return
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        self._liveness_sent = now
        stalled = self.liveness.stalled()
        s = DiagnosticStatus(name=LIVENESS_STATUS, hardware_id="reentry_advisory")
        if stalled:
            s.level = DiagnosticStatus.ERROR
            s.message = "stalled (advisory stale): " + ", ".join(
                f"{n} for {now - (self.liveness.stalled_since(n) or now):.1f} s" for n in stalled
            )
        else:
            s.level, s.message = DiagnosticStatus.OK, "gms_analyzer and hq_monitor answering"
        s.values = [
            KeyValue(key="stall_timeout_s", value=f"{self.liveness.stall_s:g}"),
            KeyValue(key="stalls", value=str(len(self.liveness.stalls) + len(stalled))),
            KeyValue(key="stalled", value=",".join(stalled)),
        ]
        msg = DiagnosticArray(status=[s])
        mt = self.diag.get("trajectory_player", {}).get("mission_time", "")
        try:  # mission time, as the nodes' statuses (sim time): the player's latest
            t = max(0.0, float(mt))
            msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int((t % 1.0) * 1e9)
        except ValueError:
            pass
        self._liveness_pub.publish(msg)

    def _stall_report(self) -> list[dict]:
        """Every stall of the run (closing open ones), for run_summary.json and the log."""
        out = []
        t0 = self._t_play if self._t_play is not None else self._t_start
        for s in self.liveness.finish(time.monotonic()):
            doc = asdict(s)
            doc["start_mission_time_s"] = self._stall_start_mission.get((s.node, s.start_s))
            doc["start_s"] = round(s.start_s - t0, 3)  # wall seconds since play
            doc["detected_after_s"] = round(s.detected_s - s.start_s, 3)
            doc["duration_s"] = round(s.duration_s, 3)
            del doc["detected_s"]
            out.append(doc)
        return out
