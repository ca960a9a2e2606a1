"""The Rerun review of an entry (no ROS): advisory steps logged headless into a .rrd + blueprint.

Views (``blueprint()``), every one titled with its quantity and unit:
- Cockpit advisory (thesis Sec. 4.5, Figs. 4-17..4-19): the P bar graph over the last 30 s and
  the next 60 s on a y range that follows the window (``cockpit_range``), drawn from a
  stated base P = p_ref (bar height P - p_ref; parameter ``cockpit_p_ref``, default 0.5; see
  ``reentry_gms.advisory.bar_graph``), the band 0 < P < p_ref shaded (``/cockpit/boundary``: its
  lower edge is P = 0, the boundary of Eq. 4.29's second-order parameter), the current instant
  in red, the window minimum
  in amber (``/cockpit/past|now|min|ahead``; ``/cockpit/scale`` holds two invisible bars that
  pin the y range per frame), and the readout (``/cockpit/readout``, markdown): elapsed time,
  the stability verdict from the roots (HandlingQualities), P and its
  margin, the window minimum, the next predicted Level-3-or-worse region ("in 42 s: dutch roll
  Level 3").
- Levels now (``/levels``): the current MIL-F-8785C Level per mode as coloured labels (green L1,
  amber L2, red L3, dark red worse than L3, grey not assessed) and the next predicted region.
- P (Eq. 4.29), the window minimum, P = 0 and the bar base P = p_ref against mission time on
  the same fixed scale, whole entry (``/stability``; with the timeline set to ``xi`` the same
  view plots P against xi, Eq. 4.7).
- Roots on the complex plane [1/s] with fixed axes, constant-damping lines and the MIL-F-8785C
  Level boundaries of the short period and the dutch roll (``/roots/grid/**``, static, so they
  never leave the 30 s trail window), one trail per mode (``/roots/<mode>``, both conjugates).
  Rerun's 2D view has y pointing down and equal axis scales: points are drawn at
  (ROOT_RE_STRETCH * Re, -Im), the tick labels give the true values (stated on the view).
- Handling-quality Level per mode and overall (``/hq/<mode>``, a state timeline; Rerun 0.41
  heads a lane with its entity path only, so every state is labelled with the mode's name:
  "short period: L3", ``StateConfiguration.labels``).
- Flight context (``/flight/<quantity>``): altitude [km], speed [km/s], Mach [-], dynamic
  pressure [kPa], alpha and bank [deg], load factor [g], stagnation heat rate [kW/m^2] on the
  mission-time and xi timelines; the ground track on a map (``/flight/map``: the planned track,
  the flown track, the current position; latitude/longitude in degrees as GeoPoints).
- Text log of advisories (``/advisory``).

Timelines: ``mission_time`` (duration, s since entry interface; = the messages' stamp, which is
the bag's publish time), ``xi`` (sequence, integer vehicle lengths) and, where the recorder
passes it, ``log_time`` (timestamp: the ROS reception time of the message at the recorder, the
clock the bag's log time uses). Rerun's own log_time (the time of the logging call, which the
column batching shifts) is disabled, so a re-run gives the same file content.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rerun as rr

from reentry_gms.advisory.bar_graph import P_REF, bar_graph, check_p_ref
from reentry_gms.io import safe_paths
from reentry_gms.review.axes import readable_range
from reentry_gms.review.blueprint import blueprint
from reentry_gms.review.cockpit import cockpit_due, cockpit_range
from reentry_gms.review.columns import (
    BAR_GROUPS,
    COCKPIT_ENTITIES,
    SCALE_WIDTHS,
    CockpitFrame,
    send_cockpit,
    time_columns,
)
from reentry_gms.review.events import AdvisoryEvents, LogEvent
from reentry_gms.review.geometry import root_grid, root_legend, ticks
from reentry_gms.review.readout import band_now, readout_text, window_arrays
from reentry_gms.review.steps import (
    AdvisoryStep,
    FlightStep,
    HqStep,
    ModesStep,
    next_level3,
    next_level3_text,
)
from reentry_gms.review.style import (
    FLIGHT_COLORS,
    FLIGHT_SERIES,
    HQ_ENTITY,
    LEVEL_COLORS,
    LEVEL_STATES,
    MODE_COLORS,
    MODE_LABELS,
    MODES,
    ROS_LOG_LEVELS,
    SECONDS_TIMELINE,
    TRACK_PERIOD_S,
    WINDOW_SPAN,
    bar_width,
    flight_entity,
    flight_view,
    hq_state_labels,
    level_color,
    level_state,
    level_text,
    pair_xy,
    root_xy,
)
from reentry_gms.trajectory.path_following import reason

BATCH_TICK_S = 1.0
"""[s wall] Rerun's chunk batcher tick: rows logged within it go out as one chunk per entity
(Rerun's default, 0.2 s, made a whole entry thousands of one-row cockpit chunks)."""
MIN_BATCH_TICK_S = 1e-3
"""[s wall] The shortest tick accepted. With a tick of 0 Rerun's batcher thread (rerun-sdk 0.41)
spins a whole core, and goes on spinning after the stream is flushed, disconnected and deleted:
for the rest of the process."""


class ReviewRecording:
    """Logs advisory, modal, handling-quality and flight steps into a .rrd file (file sink, and
    optionally a live gRPC sink for a viewer).

    Cost control (a live entry runs at up to 1000 steps per wall second): per-step series (P,
    the window minimum, the P = 0 line, the roots, the flight context) and the cockpit frames
    (bars, readout and Levels, at most once per ``cockpit_period_s`` of mission time, 0: every
    step, and always for the last step at ``close()``) are buffered and sent as columns, one
    chunk per entity, by ``flush()`` (the recorder calls it every ``flush_interval`` of wall
    time) or once ``batch_steps`` steps' rows are pending. A flush costs about 0.6 ms per entity
    whatever its rows (measured: 22 ms per flush of about 35 entities; about 3 us per row,
    against 60-240 us per ``log`` call and about 5 ms for a cockpit frame logged row by row),
    so the row bound is set for the flush timer to govern up to about 500 steps per wall
    second. Text-log entries and Level changes are logged at once."""

    def __init__(
        self,
        path: str | Path,
        *,
        recording_id: str = "reentry_advisory",
        application_id: str = "reentry_advisory",
        cockpit_period_s: float = 1.0,
        batch_steps: int = 2500,
        live_url: str | None = None,
        p_ref: float = P_REF,
        batch_tick_s: float = BATCH_TICK_S,
        compact: bool = True,
    ) -> None:
        self.path = Path(path)
        self.p_ref = check_p_ref(p_ref)
        if not batch_tick_s >= MIN_BATCH_TICK_S:  # also NaN
            raise ValueError(
                f"batch_tick_s {batch_tick_s!r} is below {MIN_BATCH_TICK_S} s: a zero tick keeps "
                "Rerun's batcher thread spinning a core for the life of the process"
            )
        # Rerun opens the file itself: checked just before (a planted link is refused).
        safe_paths.check_output(self.path)
        self.cockpit_period_s = float(cockpit_period_s)
        self.batch_steps = int(batch_steps)
        self.compact = bool(compact)
        self.compaction: dict = {}
        self.rec = rr.RecordingStream(
            application_id,
            recording_id=recording_id,
            batcher_config=rr.ChunkBatcherConfig(flush_tick=float(batch_tick_s)),
        )
        self.rec.set_log_time_enabled(False)
        if live_url:
            self.rec.set_sinks(
                rr.FileSink(self.path),
                rr.GrpcSink(live_url),
                default_blueprint=blueprint(self.p_ref),
            )
        else:
            self.rec.save(self.path, default_blueprint=blueprint(self.p_ref))
        self.events = 0
        self.cockpit_updates = 0
        self._xi = 0.0
        self._log_ns: int | None = None
        self._last_adv: AdvisoryStep | None = None
        self._cockpit_t = -np.inf  # mission time of the last cockpit update
        self._cockpit_pending: AdvisoryStep | None = None
        self._frames: list[CockpitFrame] = []  # cockpit frames not sent yet
        self._events = AdvisoryEvents()
        self._hq: HqStep | None = None
        self._track: list[tuple[float, float]] = []  # flown ground track [deg]
        self._track_t = -np.inf
        self._plan_note = ""  # "plan not flyable: ..." of the latest flight state
        # entity -> (mission times, xi, log times, values); roots: values are (n, 2) blocks
        self._series: dict[str, tuple[list, list, list, list]] = {}
        self._pending_rows = 0
        self._y_data: dict[str, tuple[float, float]] = {}  # flight view -> data min, max
        self._static()

    def _static(self) -> None:
        log = self.rec.log
        for entity, color, width, name in (
            ("stability/p", [255, 80, 0], 2.0, "P now"),
            ("stability/p_min_ahead", [120, 120, 120], 1.0, "min P in the next 60 s"),
            ("stability/zero", [0, 0, 0], 0.5, "P = 0 (Eq. 4.29 second-order boundary)"),
            ("stability/p_ref", [229, 57, 53], 0.5, f"P = {self.p_ref:.2f} (cockpit bar base)"),
            ("stability/p_band_5", [70, 130, 200], 1.0, "P 5 % (dispersion)"),
            ("stability/p_band_95", [70, 130, 200], 1.0, "P 95 % (dispersion)"),
        ):
            log(entity, rr.SeriesLines(colors=color, widths=width, names=name), static=True)
        for key, label, _f, unit in FLIGHT_SERIES:
            entity = flight_entity(key)
            log(
                entity,
                rr.SeriesLines(colors=FLIGHT_COLORS[key], widths=1.5, names=f"{label} [{unit}]"),
                static=True,
            )
        for view in dict.fromkeys(flight_view(key) for key, *_ in FLIGHT_SERIES):
            log(
                f"{view}/y_range",
                rr.SeriesLines(colors=[(0, 0, 0, 0)] * 2, widths=0.0, names=["", ""]),
                static=True,
            )
        for mode in (*MODES, "overall"):
            log(
                HQ_ENTITY[mode],
                rr.StateConfiguration(
                    values=list(LEVEL_STATES),
                    labels=hq_state_labels(mode),
                    colors=list(LEVEL_COLORS),
                ),
                static=True,
            )
        for mode, color in MODE_COLORS.items():
            log(f"roots/{mode}", rr.Points2D.from_fields(colors=color, radii=-3.0), static=True)
        for name, (strips, color) in root_grid().items():
            log(
                f"roots/grid/{name}",
                rr.LineStrips2D([root_xy(p[:, 0], p[:, 1]) for p in strips], colors=color),
                static=True,
            )
        pts, labels = ticks()
        log(
            "roots/grid/ticks",
            rr.Points2D(pts, labels=labels, radii=-1.0, colors=(200, 200, 200), show_labels=True),
            static=True,
        )
        pos, labels, colors = root_legend()
        log(
            "roots/grid/legend",
            rr.Points2D(pos, colors=colors, labels=labels, radii=-4.0, show_labels=True),
            static=True,
        )

    def _time(self, mission_time: float, xi: float | None = None) -> None:
        if xi is not None:
            self._xi = float(xi)
        self.rec.set_time("mission_time", duration=float(mission_time))
        self.rec.set_time(SECONDS_TIMELINE, sequence=math.floor(mission_time))
        self.rec.set_time("xi", sequence=int(round(self._xi)))
        if self._log_ns is not None:
            self.rec.set_time("log_time", timestamp=np.datetime64(int(self._log_ns), "ns"))

    def _row(self, entity: str, t: float, value) -> None:
        ts, xs, ls, vs = self._series.setdefault(entity, ([], [], [], []))
        ts.append(float(t))
        xs.append(int(round(self._xi)))
        ls.append(self._log_ns)
        vs.append(value)
        self._pending_rows += 1

    def text(self, mission_time: float, message: str, level: str = "INFO") -> None:
        """An advisory entry in the text log."""
        self._time(mission_time)
        self.rec.log("advisory", rr.TextLog(message, level=level))
        self.events += 1

    def mark_stale(self, mission_time: float, last_answered: float | None, waited_s: float) -> None:
        """The advisory on display is stale (reentry_gms.advisory.liveness): ``cockpit/stale``
        and a WARN line in the advisory log, at the mission time of the newest state."""
        since = "none yet" if last_answered is None else f"last answered T+ {last_answered:.1f} s"
        text = f"ADVISORY STALE: no answer for {waited_s:.1f} s of wall time ({since})"
        self._time(mission_time)
        self.rec.log(
            "cockpit/stale", rr.TextDocument(f"**{text}**", media_type=rr.MediaType.MARKDOWN)
        )
        self.text(mission_time, text, "WARN")

    def _log_events(self, events: list[LogEvent]) -> None:
        for e in events:
            self.text(e.mission_time, e.text, e.level)

    def diagnostic(self, mission_time: float, name: str, level: int, message: str) -> None:
        """A node's /diagnostics status (``level`` 0 OK .. 3 STALE): logged when its level
        changes (``AdvisoryEvents.diagnostic``)."""
        self._log_events(self._events.diagnostic(mission_time, name, int(level), message))

    def ros_log(self, mission_time: float, node: str, message: str, level: int) -> None:
        """A node's log line (/rosout, rcl_interfaces/Log ``level``) in the same text log view,
        entity ``advisory/ros``, at the mission time of the latest advisory step."""
        self._time(mission_time)
        text = f"[{node}] {message}"
        self.rec.log("advisory/ros", rr.TextLog(text, level=ROS_LOG_LEVELS.get(level, "INFO")))

    def flush(self) -> None:
        """Send the buffered per-step rows and cockpit frames as columns."""
        if self._frames:
            self._send_frames(self._frames)
            self._frames = []
        for entity, (ts, xs, ls, vs) in self._series.items():
            if not ts:
                continue
            indexes = time_columns(ts, xs, ls)
            if entity.startswith("roots/"):
                cols = rr.Points2D.columns(positions=np.concatenate(vs)).partition(
                    [len(v) for v in vs]
                )
            elif entity == "flight/map/position":
                cols = rr.GeoPoints.columns(positions=np.asarray(vs, dtype=float))
            else:
                cols = rr.Scalars.columns(scalars=np.asarray(vs, dtype=float))
            self.rec.send_columns(entity, indexes=indexes, columns=cols)
            if entity.startswith("flight/") and not entity.startswith("flight/map"):
                self._pin_y_range(entity, (ts, xs, ls, vs))
            for buf in (ts, xs, ls, vs):
                buf.clear()
        self._pending_rows = 0

    def _pin_y_range(self, entity: str, rows: tuple[list, list, list, list]) -> None:
        """Two transparent series at the view's ``readable_range`` of the data so far, at the
        batch's first and last row: the plot's y axis carries labelled values."""
        ts, xs, ls, vs = rows
        view = flight_view(entity.removeprefix("flight/").removeprefix("angles/"))
        v = np.asarray(vs, dtype=float)
        v = v[np.isfinite(v)]
        if not v.size:
            return
        old = self._y_data.get(view, (np.inf, -np.inf))
        lo, hi = min(old[0], float(v.min())), max(old[1], float(v.max()))
        self._y_data[view] = (lo, hi)
        ends = sorted({0, len(ts) - 1})
        indexes = [
            rr.TimeColumn("mission_time", duration=np.asarray(ts)[ends]),
            rr.TimeColumn(
                SECONDS_TIMELINE, sequence=np.floor(np.asarray(ts)[ends]).astype(np.int64)
            ),
            rr.TimeColumn("xi", sequence=np.asarray(xs, dtype=np.int64)[ends]),
        ]
        if all(ls[i] is not None for i in ends):
            stamps = np.asarray([ls[i] for i in ends], dtype="datetime64[ns]")
            indexes.append(rr.TimeColumn("log_time", timestamp=stamps))
        cols = rr.Scalars.columns(scalars=np.array([readable_range(lo, hi)] * len(ends)))
        self.rec.send_columns(f"{view}/y_range", indexes=indexes, columns=cols)

    def _maybe_flush(self) -> None:
        if self._pending_rows >= self.batch_steps * 4:
            self.flush()

    # ---- steps ----------------------------------------------------------------------------------
    def log_advisory(self, s: AdvisoryStep) -> None:
        self._xi = float(s.xi)
        self._log_ns = s.log_time_ns
        wt, wp, wv = window_arrays(s)
        if s.valid:
            self._row("stability/p", s.mission_time, float(s.p))
        self._row("stability/zero", s.mission_time, 0.0)
        self._row("stability/p_ref", s.mission_time, self.p_ref)
        ahead = wv & (wt > 1e-9)
        min_ahead, t_min = np.nan, np.nan
        if ahead.any():
            i = int(np.argmin(wp[ahead]))
            min_ahead, t_min = float(wp[ahead][i]), float(wt[ahead][i])
            self._row("stability/p_min_ahead", s.mission_time, min_ahead)
        now = band_now(s)
        if now is not None:  # the dispersion's 5-95 % P band beside P on the P plot
            self._row("stability/p_band_5", s.mission_time, now[0])
            self._row("stability/p_band_95", s.mission_time, now[1])
        if cockpit_due(s.mission_time, self._cockpit_t, self.cockpit_period_s):
            self._log_cockpit(s)
            self._cockpit_pending = None
        else:
            self._cockpit_pending = s
        self._log_events(self._events.advisory(s, min_ahead, t_min))
        self._last_adv = s
        self._maybe_flush()

    def _log_cockpit(self, s: AdvisoryStep) -> None:
        """The cockpit bar graph (past | now | window minimum | ahead: P - p_ref, see
        ``bar_graph``), the readout, the Levels: one frame, buffered (``CockpitFrame``) and
        sent as columns with the series."""
        wt, wp, wv = window_arrays(s)
        self._cockpit_t = s.mission_time
        self.cockpit_updates += 1
        bars = bar_graph(wt, wp, wv, self.p_ref)
        lo, hi = cockpit_range(bars.height[bars.valid])
        span = np.array(WINDOW_SPAN)
        # two transparent bars outside the window pin the y range; the band 0 < P < p_ref
        # (from the base down to P = 0) clipped to it
        charts = {
            "scale": (np.array([lo, hi]), span, SCALE_WIDTHS),
            # Rerun 0.41 draws a bar from its abscissa to the right
            "boundary": (np.array([max(-self.p_ref, lo)]), span[:1], np.array([span[1] - span[0]])),
        }
        width = np.float32(bar_width(wt))
        for name in BAR_GROUPS:
            m = bars.members(name)
            charts[name] = (bars.height[m], wt[m], np.full(int(m.sum()), width))
        labels, colors = self._levels_now(s.mission_time)
        self._frames.append(
            CockpitFrame(
                s.mission_time,
                int(round(float(s.xi))),
                s.log_time_ns,
                charts,
                readout_text(s, self._hq, self._plan_note, self.p_ref, bars.i_min),
                labels,
                colors,
            )
        )
        self._pending_rows += len(COCKPIT_ENTITIES)

    def _levels_now(self, now: float) -> tuple[list[str], list[int]]:
        """The Levels-now readout: one coloured label per mode, overall, and the next region."""
        hq = self._hq
        names = [*MODES, "overall"]
        levels = [
            (hq.overall_level if m == "overall" else hq.levels.get(m, 0)) if hq else 0
            for m in names
        ]
        why = ""
        if hq is not None and not hq.assessed:
            why = " (reaction control)" if "reaction-control" in hq.not_assessed_reason else ""
        labels = [
            f"{MODE_LABELS[m]}: {level_text(lv)}{why if lv == 0 else ''}"
            for m, lv in zip(names, levels, strict=True)
        ]
        region = next_level3(hq.predicted, now) if hq else None
        ahead = next_level3_text(region, now) if region else "Level 3 ahead: none predicted"
        labels.append(("next Level-3 region " if ahead.startswith("in ") else "") + ahead)
        colors = [level_color(lv) for lv in levels] + [
            level_color(region.level) if region else level_color(1)
        ]
        return labels, colors

    def _send_frames(self, frames: list[CockpitFrame]) -> None:
        send_cockpit(self.rec, frames)

    def log_modes(self, s: ModesStep) -> None:
        self._xi = float(s.xi)
        self._log_ns = s.log_time_ns
        for m in s.modes:
            self._row(f"roots/{m.name}", s.mission_time, pair_xy(complex(r) for r in m.roots))
        self._maybe_flush()

    def log_hq(self, s: HqStep) -> None:
        self._log_ns = s.log_time_ns
        self._time(s.mission_time)
        self._hq = s
        res = self._events.hq(s)
        for mode, level in res.level_changes.items():
            self.rec.log(HQ_ENTITY[mode], rr.StateChange(state=level_state(level)))
        self._log_events(res.events)

    def log_flight(self, s: FlightStep) -> None:
        """The flight context (SI in, display units out: see FLIGHT_SERIES) and the ground track."""
        self._xi = float(s.xi)
        self._log_ns = s.log_time_ns
        note = reason(int(s.unflyable_code), s.elevon_needed, s.lift_residual, s.drag_residual)
        if bool(note) != bool(self._plan_note):  # into or out of an unflyable stretch
            self.text(s.mission_time, note or "plan flyable again", "WARN" if note else "INFO")
        self._plan_note = note
        for key, _label, factor, _unit in FLIGHT_SERIES:
            self._row(flight_entity(key), s.mission_time, factor * float(getattr(s, key)))
        latlon = (math.degrees(s.latitude), math.degrees(s.longitude))
        self._row("flight/map/position", s.mission_time, latlon)
        if s.mission_time < self._track_t:  # a seek back: the flown track starts again here
            self._track.clear()
        if cockpit_due(s.mission_time, self._track_t, TRACK_PERIOD_S):
            self._track_t = s.mission_time
            self._track.append(latlon)
            if len(self._track) >= 2:
                self._time(s.mission_time, s.xi)
                self.rec.log(
                    "flight/map/flown",
                    rr.GeoLineStrings(lat_lon=[self._track], colors=(230, 30, 30), radii=-2.0),
                )
        self._maybe_flush()

    def log_plan(self, latitude: np.ndarray, longitude: np.ndarray) -> None:
        """The planned ground track [rad], static (the thesis assumes it known before flight)."""
        ll = np.c_[
            np.degrees(np.asarray(latitude, float)), np.degrees(np.asarray(longitude, float))
        ]
        ll = ll[np.isfinite(ll).all(axis=1)]
        if len(ll) >= 2:
            step = max(1, len(ll) // 500)
            self.rec.log(
                "flight/map/planned",
                rr.GeoLineStrings(lat_lon=[ll[::step]], colors=(120, 120, 120), radii=-1.5),
                static=True,
            )

    def close(self) -> None:
        """Log the last cockpit state, send buffered rows, finish the file (footer)."""
        if self._cockpit_pending is not None:
            self._log_cockpit(self._cockpit_pending)
            self._cockpit_pending = None
        self.flush()
        self.rec.flush()
        self.rec.disconnect()
        if self.compact:
            self.compaction = compact_rrd(self.path)


def _rerun_cli() -> str:
    """The ``rerun`` CLI of this interpreter's rerun-sdk (else from PATH)."""
    here = Path(sys.executable).parent / "rerun"
    return str(here) if here.is_file() else "rerun"


def compact_rrd(path: str | Path, timeout: float = 300.0) -> dict:
    """Rewrite a finished .rrd with its chunks merged (``rerun rrd optimize``; same rows, same
    recording and blueprint): a whole entry logged live is thousands of small chunks (one per
    entity per batcher tick), which a viewer loads one by one (461 s in the web viewer). The
    result replaces the file only when complete; returns {bytes_before, bytes_after, seconds}
    or {error} (the original file is kept). The rewrite runs in the ``rerun`` CLI, not in
    this process."""
    path = Path(path)
    tmp = path.with_name(path.name + ".compact")
    t0 = time.monotonic()
    try:
        safe_paths.check_output(tmp)
        before = path.stat().st_size
        proc = subprocess.run(
            [_rerun_cli(), "rrd", "optimize", str(path), "-o", str(tmp)],
            capture_output=True,
            text=True,
            timeout=timeout,
            env=dict(os.environ, RERUN_ANALYTICS="0", RUST_LOG="warn"),
        )
        if proc.returncode != 0 or not tmp.is_file():
            raise RuntimeError(proc.stderr.strip().splitlines()[-1:] or ["no output"])
        after = tmp.stat().st_size
        os.replace(tmp, path)
    except Exception as exc:  # noqa: BLE001 (a failed compaction keeps the valid original)
        tmp.unlink(missing_ok=True)
        return {"error": f"compaction of {path} failed: {exc}"}
    return {"bytes_before": before, "bytes_after": after, "seconds": time.monotonic() - t0}


def rows_per_entity(path: str | Path) -> dict[str, int]:
    """Row counts per entity of a .rrd read back with Rerun's own reader (footerless files too)."""
    from rerun.chunk import RrdReader

    rows: dict[str, int] = {}
    for ch in RrdReader(str(path)).stream():
        rows[ch.entity_path] = rows.get(ch.entity_path, 0) + ch.num_rows
    return rows


def record_steps(path: str | Path, steps, **kw) -> ReviewRecording:
    """A finished review of ``steps`` ((advisory, modes, hq, flight) tuples, e.g.
    ``synthetic_steps``) at ``path``; ``kw`` go to ReviewRecording (``live_url``, ...)."""
    review = ReviewRecording(path, **kw)
    for adv, modes, hq, flight in steps:
        review.log_flight(flight)
        review.log_advisory(adv)
        review.log_modes(modes)
        review.log_hq(hq)
    review.close()
    return review
