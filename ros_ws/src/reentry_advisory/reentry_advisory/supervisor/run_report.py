"""The end of a run: the accounting table (per topic: published, received by the analyzer and the
monitor, in the bag, in the .rrd), read from the nodes' summary files and the recordings
themselves; LOSS and FAILED lines; the summary of the entry; the pace and CPU per state."""

from __future__ import annotations

import collections
import json
import os
from dataclasses import asdict

PRODUCERS = ("trajectory_player", "gms_analyzer", "hq_monitor")


class RunReport:
    """The accounting of ``Launcher`` (a mixin: it reads the launcher's state)."""

    def _summary(self, name: str) -> dict | None:
        """The node's final counts: the summary JSON its last process wrote at exit (None if it
        wrote none: killed, or not a node of this run)."""
        if name not in self.children or name not in self.summary_files:
            return None
        try:
            doc = json.loads(self.summary_files[name].read_text())
        except (OSError, ValueError):
            return None
        return doc if isinstance(doc, dict) else None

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
        from reentry_advisory.supervisor import accounting as acc

        pub = self._final_published()
        player = self._summary("trajectory_player") or {}
        an, mon = self._counters("gms_analyzer"), self._counters("hq_monitor")
        pl = player.get("counters", {}) or self.diag.get("trajectory_player", {})
        bag = rrd = None
        if "mcap_recorder" in recorders:
            bag = acc.bag_counts(self.out / "reentry_advisory")
        if "rerun_recorder" in recorders:
            rrd = acc.rrd_counts(self.out / "reentry_advisory.rrd")

        n_states = pub.get("/reentry/flight_state", 0)
        by_id = {}  # topic -> IdentityCount: the bag matched with the player's states
        if bag is not None:
            by_id = {
                t: acc.identity_count(c, self.run_id, n_states) for t, c in bag.identities.items()
            }

        def in_bag(topic):
            if bag is None:
                return None
            if topic in by_id:  # by (run id, sequence): foreign or duplicated ones do not count
                return by_id[topic].own
            return bag.counts.get(topic, 0)

        def received(counted, answers):
            """A node received at least the run's states it answered (in the bag): more than its
            counters when a killed process' last counters lag."""
            return max(counted, by_id[answers].own) if answers in by_id else counted

        def answered(topic):
            """Published by the run's analyzer/monitor: its counters, or what the bag holds of
            the run's states where that is more (a killed process' last counters lag)."""
            counted = pub[topic]
            return max(counted, by_id[topic].own) if topic in by_id else counted

        def in_rrd(topic):
            return None if rrd is None else rrd.counts.get(f"/recorder{topic}", 0)

        rows = [
            acc.Row("/reentry/plan", pub.get("/reentry/plan", 0), an.get("plans_received", 0),
                    mon.get("plans_received", 0), in_bag("/reentry/plan")),
            acc.Row("/clock", pub.get("/clock", 0), bag=in_bag("/clock")),
            acc.Row("/reentry/flight_state", n_states,
                    received(an.get("states_received", 0), "/reentry/stability"),
                    bag=in_bag("/reentry/flight_state"), rrd=in_rrd("/reentry/flight_state")),
            acc.Row("/reentry/fix", pub.get("/reentry/fix", 0), bag=in_bag("/reentry/fix"),
                    expected=n_states),
            acc.Row("/reentry/stability", answered("/reentry/stability"),
                    bag=in_bag("/reentry/stability"), rrd=in_rrd("/reentry/stability"),
                    expected=n_states),
            acc.Row("/reentry/modes", answered("/reentry/modes"),
                    monitor=received(mon.get("modes_received", 0), "/reentry/handling_qualities"),
                    bag=in_bag("/reentry/modes"), rrd=in_rrd("/reentry/modes"), expected=n_states),
            acc.Row("/reentry/handling_qualities", answered("/reentry/handling_qualities"),
                    bag=in_bag("/reentry/handling_qualities"),
                    rrd=in_rrd("/reentry/handling_qualities"), expected=n_states),
        ]  # fmt: skip
        for r in rows:
            ic = by_id.get(r.topic)
            if ic is not None and (ic.duplicates or ic.foreign or ic.outside):
                r.note = (
                    f"bag by (run id, sequence); also {ic.duplicates} duplicate(s), "
                    f"{ic.foreign} of other runs, {ic.outside} unknown sequence(s)"
                )
        foreign = self._foreign(recorders)
        for r in rows:
            if r.topic in foreign:
                seen = ", ".join(f"{node} {n}" for node, n in foreign[r.topic].items())
                r.note = "; ".join(x for x in (r.note, f"other runs' refused: {seen}") if x)
        rows += self._uncounted_rows(in_bag, in_rrd, {r.topic for r in rows})
        diag_pub = sum(_count(c, "diagnostics_published") for c in (pl, an, mon))
        if bag is not None:
            diag_bag = sum(bag.counts.get(f"/diagnostics {n}", 0) for n in PRODUCERS)
            early = sum(bag.diag_before_match.get(n, 0) for n in PRODUCERS)
            note = f"{early} sent before the bag matched (volatile: not delivered)" if early else ""
            rows.append(acc.Row(acc.DIAGNOSTICS_ROW, diag_pub - early, bag=diag_bag, note=note))
        rsum = self._summary("rerun_recorder") if rrd is not None else None
        if rrd is not None and "first_mission_time" in player:
            import numpy as np

            from reentry_gms.review.cockpit import cockpit_frames_expected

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
        stalls = self._stall_report()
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
        for topic, seen in foreign.items():
            where = ", ".join(f"{node} {n}" for node, n in seen.items())
            self.log(
                f"launch: FOREIGN: {topic}: messages of other runs on this run's topic, "
                f"counted and not answered or recorded: {where}"
            )
        if any(self.restarts.values()):
            parts = [
                f"{name} {n}"
                + (f" ({k} by its warm standby)" if (k := self.promoted[name]) else "")
                for name, n in self.restarts.items()
                if n
            ]
            self.log("launch: restarts: " + ", ".join(parts))
        rdoc = recorder_docs.get("rerun_recorder") or {}
        if rdoc.get("late_answers") or rdoc.get("stale_marks"):
            self.log(
                f"launch: cockpit: {rdoc.get('late_answers', 0)} advisories shown LATE (more than "
                f"{self.opts.stall_timeout_s:g} s of wall time after their state), "
                f"{rdoc.get('stale_marks', 0)} time(s) marked stale"
            )
        for st in stalls:
            mt = st["start_mission_time_s"]
            self.log(
                f"launch: stall: {st['node']} from mission time "
                + (f"~{mt:.1f} s" if mt is not None else "?")
                + f" ({st['start_s']:.1f} s after play) for {st['duration_s']:.1f} s of wall time, "
                f"detected after {st['detected_after_s']:.1f} s; {st['ended']}"
            )
        self._print_summary(answered("/reentry/stability"))
        if (line := flyability_line(player, n_states)) is not None:
            self.log(line)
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
            "run_id": self.run_id,
            "foreign": foreign,
            "bag_by_identity": {t: asdict(ic) for t, ic in by_id.items()},
            "failures": self.failures,
            "restarts": dict(self.restarts),
            "standby_promotions": dict(self.promoted),
            "stalls": stalls,
            "files": files,
            "recorders": recorder_docs,
            "wall_s": {
                "play": round(self.play_s, 2),
                "drain": round(self.drain_s, 2),
                "record_drain": round(self.record_s, 2),
            },  # fmt: skip
            "effective_rtf": round(self.effective_rtf, 3),
            "plan_flyability": {
                "plan": player.get("plan_flyability"),
                "unflyable_states_published": player.get("unflyable_states_published"),
            },
            "cpu_ms_per_state": cpu,
            "options": {
                "rate_hz": player.get("rate_hz"),
                "rtf": asked,
                "first_mission_time": player.get("first_mission_time"),
            },  # fmt: skip
        }
        from reentry_advisory.ros.diagnostics import write_json

        if not write_json(self.run_summary_path, self.report):
            self.log(f"launch: FAILED: cannot write {self.run_summary_path}")
            code = code or 1
        return code

    def _foreign(self, recorders: list[str]) -> dict[str, dict[str, int]]:
        """topic -> node -> messages of other runs it refused (the nodes' summaries; a killed
        process's last diagnostics)."""
        out: dict[str, dict[str, int]] = collections.defaultdict(dict)
        for name in (*PRODUCERS[1:], *recorders):
            doc = self._summary(name)
            if doc is not None:
                counts = doc.get("foreign", {})
            else:
                prefix = "foreign "
                counts = {
                    k[len(prefix) :]: _count(self.diag.get(name, {}), k)
                    for k in self.diag.get(name, {})
                    if k.startswith(prefix + "/")
                }
            for topic, n in counts.items():
                if n:
                    out[topic][name] = int(n)
        return dict(out)

    def _uncounted_rows(self, in_bag, in_rrd, counted: set[str]) -> list:
        """Rows of /rosout (what the bag and the .rrd hold) and the --record-topic topics (the
        bag); nothing counts their publishers (every node logs; an extra topic's are not the
        suite's), so no LOSS."""
        from reentry_advisory.supervisor import accounting as acc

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

    def _print_summary(self, advisories: int) -> None:
        """The monitor's summary (regions) and the analyzer's P minimum; ``advisories``: as the
        accounting table counts them."""
        doc = self._summary("hq_monitor")
        if doc is None:
            self.log("launch: no summary from hq_monitor")
            return
        a = self._summary("gms_analyzer") or {}
        # every process of the analyzer: a replaced one's minimum is in its last status
        mins = [(a.get("p_min"), a.get("p_min_time"))] + [
            (i.counters.get("p_min"), i.counters.get("p_min_time"))
            for i in self.past.get("gms_analyzer", [])
        ]
        found = [(float(p), float(t)) for p, t in mins if p is not None and t is not None]
        p_min, p_min_time = min(found) if found else (None, None)
        doc = dict(doc, p_min=p_min, p_min_time=p_min_time)
        counters = dict(self._counters("gms_analyzer"), published=advisories)
        for line in format_summary(doc, self.n_states, counters):
            self.log(line)


def flyability_line(player: dict, n_states: int) -> str | None:
    """The summary line of the plan's flyability for GHAME (the player's summary), or None."""
    fly = player.get("plan_flyability")
    if not fly:
        return None
    n_bad = player.get("unflyable_states_published", 0)
    line = (
        f"plan: GHAME cannot fly {n_bad} of {n_states} flight states played "
        f"({fly['samples'] - fly['flyable']} of {fly['samples']} plan samples: "
        f"{fly['untrimmable']} untrimmable, lift residual beyond {fly['tolerance_m_s2']:g} m/s^2 "
        f"at {fly['lift_beyond_tolerance']}"
    )
    if "worst" in fly:
        line += f", worst {fly['worst']['lift_residual']:+.2f} m/s^2 at {fly['worst']['t']:.0f} s"
    return line + ")"


def _count(values: dict, key: str) -> int:
    try:
        return int(values.get(key, 0))
    except (TypeError, ValueError):
        return 0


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
