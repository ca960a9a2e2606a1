"""The Rerun review of an entry (no ROS): advisory steps logged headless into a .rrd + blueprint.

Views (``blueprint()``):
- Cockpit advisory (thesis Sec. 4.5): the P bar graph over the last 30 s and the next 60 s
  (``/cockpit/past``, ``/cockpit/now`` - the current instant, its own colour -, ``/cockpit/ahead``)
  and an elapsed-time readout (``/cockpit/readout``, markdown).
- P (Eq. 4.29) against mission time (``/stability/p``; with the timeline set to ``xi`` the same
  view plots P against xi, vehicle lengths flown, Eq. 4.7) and the window minimum ahead.
- Modal roots on the complex plane, one entity per mode (``/roots/<mode>``, both conjugates,
  the last 30 s as trails).
- Handling-quality Level per mode and overall (``/hq/<mode>``, a state timeline; Level 3 and
  worse-than-Level-3 regions in red).
- Text log of advisories (``/advisory``): P invalid/valid, P < 0, P < 0 ahead, turning points,
  Level-3-or-worse regions entered/left.
Timelines: ``mission_time`` (duration, s since entry interface) and ``xi`` (sequence, integer
vehicle lengths). ``log_time`` is disabled so a re-run gives the same file content.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

MODES = ("short_period", "phugoid", "roll", "spiral", "dutch_roll")
MODE_COLORS = {
    "short_period": (31, 119, 180),
    "phugoid": (255, 127, 14),
    "roll": (44, 160, 44),
    "spiral": (148, 103, 189),
    "dutch_roll": (214, 39, 40),
}
LEVEL_STATES = ("L1", "L2", "L3", "worse than L3", "not assessed")
LEVEL_COLORS = (0x2E7D32FF, 0xF9A825FF, 0xE53935FF, 0x8E0000FF, 0x9E9E9EFF)
PAST_COLOR, NOW_COLOR, AHEAD_COLOR = (90, 140, 200), (230, 30, 30), (150, 150, 150)


def _bar_widths(abscissa: np.ndarray) -> np.ndarray:
    """Bar widths: the abscissa spacing (1 s for the default window; a lone bar gets 1)."""
    d = np.diff(abscissa)
    w = float(np.median(d)) if d.size else 1.0
    return np.full(abscissa.size, 0.9 * w, dtype=np.float32)


def level_state(level: int) -> str:
    """State label of a MIL-F-8785C level (1..3, 4 = worse than Level 3, 0 = not assessed)."""
    return {1: "L1", 2: "L2", 3: "L3", 4: "worse than L3"}.get(int(level), "not assessed")


@dataclass
class AdvisoryStep:
    """One StabilityAdvisory: P now and the cockpit window (relative times [s], P [-])."""

    mission_time: float  # [s]
    xi: float  # [-]
    p: float
    valid: bool
    window_time: np.ndarray  # [s] relative to now, -30..+60
    window_p: np.ndarray
    window_valid: np.ndarray
    invalid_reason: str = ""
    turning_point: bool = False
    aero_extrapolated: bool = False


@dataclass
class ModeRoots:
    name: str
    roots: np.ndarray  # complex [1/s]; conjugates listed once (Im >= 0)
    level: int = 0


@dataclass
class ModesStep:
    mission_time: float
    xi: float
    valid: bool
    modes: list[ModeRoots]


@dataclass
class HqStep:
    """One HandlingQualities: level per mode (1..4, 0 n/a), debounced level3 flags."""

    mission_time: float
    levels: dict[str, int]
    level3_or_worse: dict[str, bool]
    overall_level: int
    overall_level3: bool
    reasons: dict[str, str] = field(default_factory=dict)


def blueprint() -> rrb.Blueprint:
    trail = rrb.VisibleTimeRange(
        "mission_time",
        start=rrb.TimeRangeBoundary.cursor_relative(seconds=-30.0),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    # The headless renderer's notifications cover the top-right corner: the text log sits there
    # (its latest entries are at the bottom).
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(
                rrb.TextDocumentView(origin="/cockpit/readout", name="Elapsed time"),
                rrb.BarChartView(
                    origin="/cockpit",
                    contents=["/cockpit/past", "/cockpit/now", "/cockpit/ahead"],
                    name="Cockpit advisory: P, last 30 s | now (red) | next 60 s",
                ),
                rrb.TextLogView(origin="/advisory", name="Advisories"),
                column_shares=[1, 3, 2],
            ),
            rrb.Horizontal(
                rrb.TimeSeriesView(
                    origin="/stability",
                    name="P against mission time (timeline xi: against xi)",
                ),
                rrb.Spatial2DView(
                    origin="/roots", name="Roots on the complex plane [1/s]", time_ranges=trail
                ),
            ),
            rrb.StateTimelineView(origin="/hq", name="Handling-quality Level per mode"),
            row_shares=[2, 2, 2],
        ),
        rrb.TimePanel(timeline="mission_time", play_state="following"),
        collapse_panels=True,
    )


class ReviewRecording:
    """Logs advisory, modal and handling-quality steps into a .rrd file (file sink, no viewer).

    Cost control (a live entry runs at up to 1000 steps per wall second): per-step series (P,
    the window minimum, the P = 0 line, the roots) are buffered and sent as columns every
    ``batch_steps`` steps (``flush()``; about 3 us per row against 60-240 us per ``log`` call);
    the cockpit bars and readout (about 3 ms per update, BarChart tensors) are logged at most once
    per ``cockpit_period_s`` of mission time (0: every step) and always for the last step at
    ``close()``. Text-log entries and Level changes are logged at once."""

    def __init__(
        self,
        path: str | Path,
        *,
        recording_id: str = "reentry_advisory",
        application_id: str = "reentry_advisory",
        cockpit_period_s: float = 1.0,
        batch_steps: int = 200,
    ) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.cockpit_period_s = float(cockpit_period_s)
        self.batch_steps = int(batch_steps)
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id)
        self.rec.set_log_time_enabled(False)
        self.rec.save(self.path, default_blueprint=blueprint())
        self.events = 0
        self.axes_redrawn = 0
        self.cockpit_updates = 0
        self._xi = 0.0
        self._last_adv: AdvisoryStep | None = None
        self._cockpit_t = -np.inf  # mission time of the last cockpit update
        self._cockpit_pending: AdvisoryStep | None = None
        self._neg_ahead = False
        self._levels: dict[str, int] = {}
        self._extent = 0.0  # [1/s] largest |Re|, |Im| of any root so far (sizes the axes)
        # entity -> (mission times, xi, values); roots: values are (n, 2) blocks
        self._series: dict[str, tuple[list, list, list]] = {}
        self._pending_rows = 0
        self._static()

    def _static(self) -> None:
        log = self.rec.log
        log(
            "stability/p",
            rr.SeriesLines(colors=[255, 80, 0], widths=2.0, names="P now"),
            static=True,
        )
        log(
            "stability/p_min_ahead",
            rr.SeriesLines(colors=[120, 120, 120], widths=1.0, names="min P in window"),
            static=True,
        )
        log(
            "stability/zero",
            rr.SeriesLines(colors=[0, 0, 0], widths=0.5, names="P = 0"),
            static=True,
        )
        for mode in (*MODES, "overall"):
            log(
                f"hq/{mode}",
                rr.StateConfiguration(values=list(LEVEL_STATES), colors=list(LEVEL_COLORS)),
                static=True,
            )
        for mode, color in MODE_COLORS.items():
            log(f"roots/{mode}", rr.Points2D.from_fields(colors=color, radii=-3.0), static=True)

    def _time(self, mission_time: float, xi: float | None = None) -> None:
        if xi is not None:
            self._xi = float(xi)
        self.rec.set_time("mission_time", duration=float(mission_time))
        self.rec.set_time("xi", sequence=int(round(self._xi)))

    def _row(self, entity: str, t: float, value) -> None:
        ts, xs, vs = self._series.setdefault(entity, ([], [], []))
        ts.append(float(t))
        xs.append(int(round(self._xi)))
        vs.append(value)
        self._pending_rows += 1

    def text(self, mission_time: float, message: str, level: str = "INFO") -> None:
        """An advisory entry in the text log."""
        self._time(mission_time)
        self.rec.log("advisory", rr.TextLog(message, level=level))
        self.events += 1

    def flush(self) -> None:
        """Send the buffered per-step rows as columns."""
        for entity, (ts, xs, vs) in self._series.items():
            if not ts:
                continue
            indexes = [
                rr.TimeColumn("mission_time", duration=np.asarray(ts)),
                rr.TimeColumn("xi", sequence=np.asarray(xs, dtype=np.int64)),
            ]
            if entity.startswith("roots/"):
                cols = rr.Points2D.columns(positions=np.concatenate(vs)).partition(
                    [len(v) for v in vs]
                )
            else:
                cols = rr.Scalars.columns(scalars=np.asarray(vs, dtype=float))
            self.rec.send_columns(entity, indexes=indexes, columns=cols)
            ts.clear()
            xs.clear()
            vs.clear()
        self._pending_rows = 0

    def _maybe_flush(self) -> None:
        if self._pending_rows >= self.batch_steps * 4:
            self.flush()

    # ---- steps ----------------------------------------------------------------------------------
    def log_advisory(self, s: AdvisoryStep) -> None:
        self._xi = float(s.xi)
        wt = np.asarray(s.window_time, dtype=float)
        wv = np.asarray(s.window_valid, dtype=bool)
        wp = np.where(wv, np.asarray(s.window_p, dtype=float), 0.0)
        if s.valid:
            self._row("stability/p", s.mission_time, float(s.p))
        self._row("stability/zero", s.mission_time, 0.0)
        ahead = wv & (wt > 1e-9)
        min_ahead, t_min = np.nan, np.nan
        if ahead.any():
            i = int(np.argmin(wp[ahead]))
            min_ahead, t_min = float(wp[ahead][i]), float(wt[ahead][i])
            self._row("stability/p_min_ahead", s.mission_time, min_ahead)
        if s.mission_time - self._cockpit_t >= self.cockpit_period_s - 1e-9:
            self._log_cockpit(s, wt, wp, min_ahead, t_min)
            self._cockpit_pending = None
        else:
            self._cockpit_pending = s
        self._advisory_events(s, min_ahead, t_min)
        self._last_adv = s
        self._maybe_flush()

    def _log_cockpit(self, s: AdvisoryStep, wt, wp, min_ahead: float, t_min: float) -> None:
        """The cockpit bar graph (past | now | ahead) and the elapsed-time readout."""
        self._time(s.mission_time, s.xi)
        self._cockpit_t = s.mission_time
        self.cockpit_updates += 1
        log = self.rec.log
        for name, mask, color in (
            ("past", wt < -1e-9, PAST_COLOR),
            ("now", np.abs(wt) <= 1e-9, NOW_COLOR),
            ("ahead", wt > 1e-9, AHEAD_COLOR),
        ):
            log(
                f"cockpit/{name}",
                rr.BarChart(wp[mask], abscissa=wt[mask], color=color, widths=_bar_widths(wt[mask])),
            )
        state = f"P = {s.p:+.4f}" if s.valid else f"P invalid ({s.invalid_reason or 'no reason'})"
        lines = [
            f"### T+\u00a0{s.mission_time:.1f}\u00a0s",
            f"xi = {s.xi:,.0f} vehicle lengths",
            "",
            f"**{state}**",
        ]
        if np.isfinite(min_ahead):
            lines.append(f"min P ahead: {min_ahead:+.4f} at +{t_min:.0f} s")
        if s.turning_point:
            lines.append("turning point: GMS slow factor not valid")
        if s.aero_extrapolated:
            lines.append("aerodynamics extrapolated")
        doc = rr.TextDocument("\n\n".join(lines), media_type=rr.MediaType.MARKDOWN)
        log("cockpit/readout", doc)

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
                self.text(t, f"P = {s.p:+.4f} <= 0: unstable (GMS, Eq. 4.29)", "ERROR")
            else:
                self.text(t, f"P = {s.p:+.4f} > 0 again: stable")
        neg = bool(np.isfinite(min_ahead) and min_ahead <= 0)
        if neg and not self._neg_ahead:
            self.text(t, f"P <= 0 ahead: {min_ahead:+.4f} at +{t_min:.0f} s", "WARN")
        self._neg_ahead = neg
        if s.turning_point and (prev is None or not prev.turning_point):
            self.text(t, "modal turning point: GMS slow factor not valid here", "WARN")

    def log_modes(self, s: ModesStep) -> None:
        self._xi = float(s.xi)
        extent = max(
            (float(np.abs(np.asarray(m.roots)).max()) for m in s.modes if np.size(m.roots)),
            default=0.0,
        )
        if extent > 1.25 * self._extent:  # real and imaginary axes, redrawn when roots outgrow them
            self._extent = extent
            e = 1.2 * extent
            self._time(s.mission_time, s.xi)
            self.rec.log(
                "roots/axes",
                rr.LineStrips2D(
                    [[[-e, 0.0], [e, 0.0]], [[0.0, -e], [0.0, e]]], colors=[200, 200, 200]
                ),
            )
            self.axes_redrawn += 1
        for m in s.modes:
            r = np.asarray(m.roots, dtype=complex).ravel()
            pts = np.concatenate([np.c_[r.real, r.imag], np.c_[r.real, -r.imag][r.imag != 0]])
            self._row(f"roots/{m.name}", s.mission_time, pts.reshape(-1, 2))
        self._maybe_flush()

    def log_hq(self, s: HqStep) -> None:
        self._time(s.mission_time)
        items = [*s.levels.items(), ("overall", s.overall_level)]
        for mode, level in items:
            level = int(level)
            old = self._levels.get(mode)
            if old == level:
                continue
            self.rec.log(f"hq/{mode}", rr.StateChange(state=level_state(level)))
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

    def close(self) -> None:
        """Log the last cockpit state, send buffered rows, finish the file (footer)."""
        last = self._cockpit_pending
        if last is not None:
            wt = np.asarray(last.window_time, dtype=float)
            wv = np.asarray(last.window_valid, dtype=bool)
            wp = np.where(wv, np.asarray(last.window_p, dtype=float), 0.0)
            ahead = wv & (wt > 1e-9)
            m, tm = np.nan, np.nan
            if ahead.any():
                i = int(np.argmin(wp[ahead]))
                m, tm = float(wp[ahead][i]), float(wt[ahead][i])
            self._log_cockpit(last, wt, wp, m, tm)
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


def synthetic_steps(n: int, dt: float = 0.5) -> Sequence[tuple[AdvisoryStep, ModesStep, HqStep]]:
    """A deterministic advisory sequence for tests and benchmarks (not physics): P dips below 0,
    one window sample is invalid, the phugoid pair crosses into Level 3 and back."""
    out = []
    wt = np.arange(-30.0, 61.0)
    for k in range(n):
        t = k * dt
        p = np.cos(2 * np.pi * t / 60.0) + 0.3
        valid = not (40 <= k < 44)
        window = np.cos(2 * np.pi * (t + wt) / 60.0) + 0.3
        wv = np.ones(wt.size, dtype=bool)
        wv[0] = k % 2 == 0
        adv = AdvisoryStep(t, 100.0 * t, p, valid, wt, window, wv, "" if valid else "test gap")
        zeta = 0.3 * np.cos(2 * np.pi * t / 40.0)
        wn = 0.05
        ph = complex(-zeta * wn, wn * np.sqrt(max(1 - zeta**2, 0.0)))
        modes = [
            ModeRoots("short_period", np.array([complex(-0.8, 2.0)]), 1),
            ModeRoots("phugoid", np.array([ph]), 1 if zeta > 0.04 else 3),
            ModeRoots("roll", np.array([complex(-1.2, 0)]), 1),
            ModeRoots("spiral", np.array([complex(0.01, 0)]), 2),
            ModeRoots("dutch_roll", np.array([complex(-0.1, 1.5)]), 1),
        ]
        levels = {m.name: m.level for m in modes}
        hq = HqStep(
            t,
            levels,
            {m: lv >= 3 for m, lv in levels.items()},
            max(levels.values()),
            max(levels.values()) >= 3,
            {"phugoid": f"zeta {zeta:.3f}"},
        )
        out.append((adv, ModesStep(t, 100.0 * t, True, modes), hq))
    return out
