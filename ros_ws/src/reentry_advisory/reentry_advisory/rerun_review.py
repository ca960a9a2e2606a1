"""The Rerun review of an entry (no ROS): advisory steps logged headless into a .rrd + blueprint.

Views (``blueprint()``), every one titled with its quantity and unit:
- Cockpit advisory (thesis Sec. 4.5, Figs. 4-17..4-19): the P bar graph over the last 30 s and
  the next 60 s on a FIXED, stated scale (P -0.25..+1.25, ``COCKPIT_SCALE``), drawn from a
  stated base P = p_ref (bar height P - p_ref; parameter ``cockpit_p_ref``, default 0.5; see
  ``reentry_gms.advisory.bar_graph``), the band 0 < P < p_ref shaded (``/cockpit/boundary``: its
  lower edge is P = 0, the boundary of Eq. 4.29's second-order parameter), the current instant
  in red, the window minimum
  in amber (``/cockpit/past|now|min|ahead``; ``/cockpit/scale`` holds two invisible bars that
  pin the scale), and the readout (``/cockpit/readout``, markdown): elapsed time, the stability
  verdict from the roots (HandlingQualities), P and its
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
from pathlib import Path

import numpy as np
import rerun as rr

from reentry_advisory.review_blueprint import (
    _root_legend,
    _ticks,
    blueprint,
    root_grid,
)
from reentry_advisory.review_steps import (
    AdvisoryStep,
    FlightStep,
    HqStep,
    ModesStep,
    next_level3,
    next_level3_text,
)
from reentry_advisory.review_style import (
    BOUNDARY_BAND_COLOR,
    COCKPIT_SCALE,
    FLIGHT_COLORS,
    FLIGHT_SERIES,
    HQ_ENTITY,
    LEVEL_COLORS,
    LEVEL_STATES,
    MIN_COLOR,
    MODE_COLORS,
    MODE_LABELS,
    MODES,
    P_MEANING,
    ROS_LOG_LEVELS,
    TRACK_PERIOD_S,
    WINDOW_SPAN,
    _bar_widths,
    hq_state_labels,
    level_color,
    level_state,
    level_text,
    root_xy,
)
from reentry_gms.advisory.bar_graph import P_REF, bar_graph, check_p_ref
from reentry_gms.advisory.dispersion_band import level3_ahead_text
from reentry_gms.io import safe_paths
from reentry_gms.trajectory.path_following import reason

PAST_COLOR, NOW_COLOR, AHEAD_COLOR = (90, 140, 200), (230, 30, 30), (150, 150, 150)
"""rcl_interfaces/msg/Log levels -> Rerun TextLog levels."""


class ReviewRecording:
    """Logs advisory, modal, handling-quality and flight steps into a .rrd file (file sink, and
    optionally a live gRPC sink for a viewer).

    Cost control (a live entry runs at up to 1000 steps per wall second): per-step series (P,
    the window minimum, the P = 0 line, the roots, the flight context) are buffered and sent as
    columns every ``batch_steps`` steps (``flush()``; about 3 us per row against 60-240 us per
    ``log`` call); the cockpit bars, readout and Levels (about 3 ms per update, BarChart
    tensors) are logged at most once per ``cockpit_period_s`` of mission time (0: every step)
    and always for the last step at ``close()``. Text-log entries and Level changes are logged
    at once."""

    def __init__(
        self,
        path: str | Path,
        *,
        recording_id: str = "reentry_advisory",
        application_id: str = "reentry_advisory",
        cockpit_period_s: float = 1.0,
        batch_steps: int = 200,
        live_url: str | None = None,
        p_ref: float = P_REF,
    ) -> None:
        self.path = Path(path)
        self.p_ref = check_p_ref(p_ref)
        # Rerun opens the file itself: checked just before (a planted link is refused).
        safe_paths.check_output(self.path)
        self.cockpit_period_s = float(cockpit_period_s)
        self.batch_steps = int(batch_steps)
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id)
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
        self._neg_ahead = False
        self._levels: dict[str, int] = {}
        self._hq: HqStep | None = None
        self._track: list[tuple[float, float]] = []  # flown ground track [deg]
        self._track_t = -np.inf
        self._plan_note = ""  # "plan not flyable: ..." of the latest flight state
        # entity -> (mission times, xi, log times, values); roots: values are (n, 2) blocks
        self._series: dict[str, tuple[list, list, list, list]] = {}
        self._pending_rows = 0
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
            entity = f"flight/angles/{key}" if key in ("alpha", "bank") else f"flight/{key}"
            log(
                entity,
                rr.SeriesLines(colors=FLIGHT_COLORS[key], widths=1.5, names=f"{label} [{unit}]"),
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
        # bars that pin the fixed cockpit scale (transparent, outside the window), and the band
        # 0 < P < p_ref (one bar from the base P = p_ref down to P = 0 across the window)
        span = np.array(WINDOW_SPAN)
        log(
            "cockpit/scale",
            rr.BarChart(
                np.array(COCKPIT_SCALE) - self.p_ref,
                abscissa=span,
                color=(0, 0, 0, 0),
                widths=np.array([1e-6, 1e-6], dtype=np.float32),
            ),
            static=True,
        )
        log(
            "cockpit/boundary",
            rr.BarChart(
                np.array([-self.p_ref]),
                abscissa=span[:1],  # Rerun 0.41 draws a bar from its abscissa to the right
                color=BOUNDARY_BAND_COLOR,
                widths=np.array([span[1] - span[0]], dtype=np.float32),
            ),
            static=True,
        )
        for name, (strips, color) in root_grid().items():
            log(
                f"roots/grid/{name}",
                rr.LineStrips2D([root_xy(p[:, 0], p[:, 1]) for p in strips], colors=color),
                static=True,
            )
        pts, labels = _ticks()
        log(
            "roots/grid/ticks",
            rr.Points2D(pts, labels=labels, radii=-1.0, colors=(200, 200, 200), show_labels=True),
            static=True,
        )
        pos, labels, colors = _root_legend()
        log(
            "roots/grid/legend",
            rr.Points2D(pos, colors=colors, labels=labels, radii=-4.0, show_labels=True),
            static=True,
        )

    def _time(self, mission_time: float, xi: float | None = None) -> None:
        if xi is not None:
            self._xi = float(xi)
        self.rec.set_time("mission_time", duration=float(mission_time))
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

    def ros_log(self, mission_time: float, node: str, message: str, level: int) -> None:
        """A node's log line (/rosout, rcl_interfaces/Log ``level``) in the same text log view,
        entity ``advisory/ros``, at the mission time of the latest advisory step."""
        self._time(mission_time)
        text = f"[{node}] {message}"
        self.rec.log("advisory/ros", rr.TextLog(text, level=ROS_LOG_LEVELS.get(level, "INFO")))

    def flush(self) -> None:
        """Send the buffered per-step rows as columns."""
        for entity, (ts, xs, ls, vs) in self._series.items():
            if not ts:
                continue
            indexes = [
                rr.TimeColumn("mission_time", duration=np.asarray(ts)),
                rr.TimeColumn("xi", sequence=np.asarray(xs, dtype=np.int64)),
            ]
            if all(v is not None for v in ls):
                indexes.append(
                    rr.TimeColumn("log_time", timestamp=np.asarray(ls, dtype="datetime64[ns]"))
                )
            if entity.startswith("roots/"):
                cols = rr.Points2D.columns(positions=np.concatenate(vs)).partition(
                    [len(v) for v in vs]
                )
            elif entity == "flight/map/position":
                cols = rr.GeoPoints.columns(positions=np.asarray(vs, dtype=float))
            else:
                cols = rr.Scalars.columns(scalars=np.asarray(vs, dtype=float))
            self.rec.send_columns(entity, indexes=indexes, columns=cols)
            for buf in (ts, xs, ls, vs):
                buf.clear()
        self._pending_rows = 0

    def _maybe_flush(self) -> None:
        if self._pending_rows >= self.batch_steps * 4:
            self.flush()

    # ---- steps ----------------------------------------------------------------------------------
    def log_advisory(self, s: AdvisoryStep) -> None:
        self._xi = float(s.xi)
        self._log_ns = s.log_time_ns
        wt, wp, wv = self._window(s)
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
        now = self._band_now(s)
        if now is not None:  # the dispersion's 5-95 % P band beside P on the P plot
            self._row("stability/p_band_5", s.mission_time, now[0])
            self._row("stability/p_band_95", s.mission_time, now[1])
        if s.mission_time - self._cockpit_t >= self.cockpit_period_s - 1e-9:
            self._log_cockpit(s)
            self._cockpit_pending = None
        else:
            self._cockpit_pending = s
        self._advisory_events(s, min_ahead, t_min)
        self._last_adv = s
        self._maybe_flush()

    @staticmethod
    def _band_now(s: AdvisoryStep) -> tuple[float, float] | None:
        """(5 %, 95 %) P of the dispersion at the bar 'now', or None."""
        if s.band_valid is None or s.band_low is None or s.band_high is None:
            return None
        wt = np.asarray(s.window_time, dtype=float)
        i = np.flatnonzero(np.abs(wt) <= 1e-9)
        if not i.size or not bool(np.asarray(s.band_valid)[i[0]]):
            return None
        return float(s.band_low[i[0]]), float(s.band_high[i[0]])

    @staticmethod
    def _window(s: AdvisoryStep) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Window times [s], P (invalid samples as 0, never NaN) and validity."""
        wt = np.asarray(s.window_time, dtype=float)
        wv = np.asarray(s.window_valid, dtype=bool)
        wp = np.where(wv, np.asarray(s.window_p, dtype=float), 0.0)
        return wt, wp, wv

    def _log_cockpit(self, s: AdvisoryStep) -> None:
        """The cockpit bar graph (past | now | window minimum | ahead: P - p_ref, see
        ``bar_graph``), the readout, the Levels."""
        wt, wp, wv = self._window(s)
        self._log_ns = s.log_time_ns
        self._time(s.mission_time, s.xi)
        self._cockpit_t = s.mission_time
        self.cockpit_updates += 1
        log = self.rec.log
        bars = bar_graph(wt, wp, wv, self.p_ref)
        colors = {"past": PAST_COLOR, "now": NOW_COLOR, "min": MIN_COLOR, "ahead": AHEAD_COLOR}
        for name, color in colors.items():
            m = bars.members(name)
            log(
                f"cockpit/{name}",
                rr.BarChart(bars.height[m], abscissa=wt[m], color=color, widths=_bar_widths(wt[m])),
            )
        log(
            "cockpit/readout",
            rr.TextDocument(
                self._readout(s, wt, wp, wv, bars.i_min), media_type=rr.MediaType.MARKDOWN
            ),
        )
        self._log_levels(s.mission_time)

    def _readout(self, s: AdvisoryStep, wt, wp, wv, i_min: int) -> str:
        lo, hi = COCKPIT_SCALE
        hq = self._hq
        if s.valid:
            state = (
                f"P = {s.p:+.4f}: {s.p:+.4f} from P = 0 ({P_MEANING}); "
                f"bar {s.p - self.p_ref:+.4f} from the base P = {self.p_ref:.2f}"
            )
        else:
            state = f"**P invalid** ({s.invalid_reason or 'no reason given'})"
        lines = [
            f"### ELAPSED TIME T+\u00a0{s.mission_time:.1f}\u00a0s",
            f"xi = {s.xi:,.0f} vehicle lengths",
        ]
        if hq is not None and hq.verdict:  # the verdict from the roots, above P
            text = hq.verdict
            if hq.unstable and text.startswith("unstable"):
                text = "UNSTABLE" + text[len("unstable") :]
            lines.append(f"**{text}**")
        lines.append(state)
        if hq is not None and not hq.assessed and hq.not_assessed_reason:
            lines.append(f"Levels {hq.not_assessed_reason}")
        if i_min >= 0:
            lines.append(f"window min P = {wp[i_min]:+.4f} at {wt[i_min]:+.0f} s (amber bar)")
        if hq is not None:
            lines.append(
                f"**{next_level3_text(next_level3(hq.predicted, s.mission_time), s.mission_time)}**"
            )
        band = self._band_now(s)
        if band is not None:
            lines.append(f"dispersion: P 5-95 % now {band[0]:+.4f} .. {band[1]:+.4f}")
        if s.band_valid is not None:  # a dispersion of the plan: how likely Level 3 ahead
            prob = s.level3_probability_ahead
            when = s.level3_probability_ahead_time
            text = level3_ahead_text(
                math.nan if prob is None else prob,
                math.nan if when is None else when,
                float(wt.max()),
                s.dispersion_draws,
            )
            lines.append(f"**{text}**")
        if s.turning_point:
            lines.append("turning point: GMS slow factor not valid")
        if s.aero_extrapolated:
            lines.append("aerodynamics extrapolated")
        if self._plan_note:
            lines.append(f"**{self._plan_note}**")
        lines.append(
            f"bars: blue past 30 s, red now, amber window minimum, grey next 60 s; "
            f"height P - {self.p_ref:.2f} (up: above, down: below); scale fixed P "
            f"{lo:+.2f}..{hi:+.2f}; red band: 0 < P < {self.p_ref:.2f}, its lower edge P = 0; "
            "invalid samples: no bar"
        )
        return lines[0] + "\n\n" + "  \n".join(lines[1:])  # markdown hard line breaks

    def _log_levels(self, now: float) -> None:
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
        labels.append("next: " + next_level3_text(region, now))
        colors = [level_color(lv) for lv in levels] + [
            level_color(region.level) if region else level_color(1)
        ]
        pos = np.array([[1.8, float(i)] for i in range(len(labels))])
        self.rec.log(
            "levels/now",
            rr.Points2D(pos, colors=colors, labels=labels, radii=-8.0, show_labels=True),
        )

    def _advisory_events(self, s: AdvisoryStep, min_ahead: float, t_min: float) -> None:
        prev = self._last_adv
        t = s.mission_time
        if prev is None:
            self.text(t, f"advisory started at T+ {t:.1f} s (xi = {s.xi:,.0f})")
        if prev is None or prev.valid != s.valid:
            if not s.valid:
                self.text(t, f"P invalid: {s.invalid_reason or 'no reason given'}", "WARN")
            elif prev is not None:
                self.text(t, f"P valid again: {s.p:+.4f}")
        if s.valid and prev is not None and prev.valid and (prev.p > 0) != (s.p > 0):
            if s.p <= 0:
                self.text(t, f"P = {s.p:+.4f} <= 0: second-order parameter (Eq. 4.29)", "WARN")
            else:
                self.text(t, f"P = {s.p:+.4f} > 0 again (Eq. 4.29)")
        neg = bool(np.isfinite(min_ahead) and min_ahead <= 0)
        if neg and not self._neg_ahead:
            self.text(t, f"P <= 0 ahead: {min_ahead:+.4f} at +{t_min:.0f} s", "WARN")
        self._neg_ahead = neg
        if s.turning_point and (prev is None or not prev.turning_point):
            self.text(t, "modal turning point: GMS slow factor not valid here", "WARN")

    def log_modes(self, s: ModesStep) -> None:
        self._xi = float(s.xi)
        self._log_ns = s.log_time_ns
        for m in s.modes:
            r = np.asarray(m.roots, dtype=complex).ravel()
            r = np.where(r.imag < 0, np.conj(r), r)  # the upper half-plane member of a pair
            self._row(f"roots/{m.name}", s.mission_time, root_xy(r.real, r.imag))
        self._maybe_flush()

    def log_hq(self, s: HqStep) -> None:
        self._log_ns = s.log_time_ns
        self._time(s.mission_time)
        prev = self._hq
        self._hq = s
        changed = prev is None or (prev.unstable, prev.unstable_mode) != (
            s.unstable,
            s.unstable_mode,
        )
        if s.verdict and changed:
            self.text(s.mission_time, s.verdict, "ERROR" if s.unstable else "INFO")
        if prev is None or prev.assessed != s.assessed:
            if not s.assessed:
                self.text(s.mission_time, f"Levels {s.not_assessed_reason}")
            elif prev is not None:
                self.text(s.mission_time, "Levels assessed from here (aerodynamic flight)")
        items = [*s.levels.items(), ("overall", s.overall_level)]
        for mode, level in items:
            level = int(level)
            old = self._levels.get(mode)
            if old == level:
                continue
            self.rec.log(HQ_ENTITY[mode], rr.StateChange(state=level_state(level)))
            self._levels[mode] = level
            bad, was_bad = level >= 3, (old or 0) >= 3
            reason = s.reasons.get(mode, "")
            if bad and not was_bad:
                msg = f"{mode}: {level_state(level)} region entered" + (
                    f" ({reason})" if reason else ""
                )
                self.text(s.mission_time, msg, "ERROR" if level == 4 else "WARN")
            elif was_bad and not bad:
                self.text(s.mission_time, f"{mode}: back to {level_state(level)}")
        nxt = next_level3(s.predicted, s.mission_time)
        old = next_level3(prev.predicted, prev.mission_time) if prev else None
        if nxt is not None and nxt.start_time > s.mission_time + 0.5:
            if old is None or (old.mode, old.level) != (nxt.mode, nxt.level):
                self.text(
                    s.mission_time, f"predicted: {next_level3_text(nxt, s.mission_time)}", "WARN"
                )

    def log_flight(self, s: FlightStep) -> None:
        """The flight context (SI in, display units out: see FLIGHT_SERIES) and the ground track."""
        self._xi = float(s.xi)
        self._log_ns = s.log_time_ns
        note = reason(int(s.unflyable_code), s.elevon_needed, s.lift_residual, s.drag_residual)
        if bool(note) != bool(self._plan_note):  # into or out of an unflyable stretch
            self.text(s.mission_time, note or "plan flyable again", "WARN" if note else "INFO")
        self._plan_note = note
        for key, _label, factor, _unit in FLIGHT_SERIES:
            entity = f"flight/angles/{key}" if key in ("alpha", "bank") else f"flight/{key}"
            self._row(entity, s.mission_time, factor * float(getattr(s, key)))
        latlon = (math.degrees(s.latitude), math.degrees(s.longitude))
        self._row("flight/map/position", s.mission_time, latlon)
        if s.mission_time - self._track_t >= TRACK_PERIOD_S - 1e-9:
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
