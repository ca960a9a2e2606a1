"""The cockpit readout of the review: the text beside the bars, built from the review's steps
(ROS-free; reentry_gms.review.recording logs it as a Rerun TextDocument)."""

from __future__ import annotations

import math

import numpy as np

from reentry_gms.advisory.dispersion_band import level3_ahead_text
from reentry_gms.review.steps import AdvisoryStep, HqStep, next_level3, next_level3_text
from reentry_gms.review.style import P_MEANING


def band_now(s: AdvisoryStep) -> tuple[float, float] | None:
    """(5 %, 95 %) P of the dispersion at the bar 'now', or None."""
    if s.band_valid is None or s.band_low is None or s.band_high is None:
        return None
    wt = np.asarray(s.window_time, dtype=float)
    i = np.flatnonzero(np.abs(wt) <= 1e-9)
    if not i.size or not bool(np.asarray(s.band_valid)[i[0]]):
        return None
    return float(s.band_low[i[0]]), float(s.band_high[i[0]])


def window_arrays(s: AdvisoryStep) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Window times [s], P (invalid samples as 0, never NaN) and validity."""
    wt = np.asarray(s.window_time, dtype=float)
    wv = np.asarray(s.window_valid, dtype=bool)
    wp = np.where(wv, np.asarray(s.window_p, dtype=float), 0.0)
    return wt, wp, wv


def readout_text(
    s: AdvisoryStep, hq: HqStep | None, plan_note: str, p_ref: float, i_min: int
) -> str:
    """The cockpit readout (markdown) of advisory step ``s``: mission time, the verdict from
    the roots (above P), P and its meaning, the window minimum (bar ``i_min``, -1 none), the
    next Level-3 region (``hq``: the latest HandlingQualities), the dispersion lines, flags,
    re-plans and ``plan_note`` ("plan not flyable: ..."), and how to read the bars (P - p_ref)."""
    wt, wp, _ = window_arrays(s)
    if s.valid:
        state = f"P = {s.p:+.4f} ({P_MEANING})"
    else:
        state = f"**P invalid** ({s.invalid_reason or 'no reason given'})"
    lines = [
        f"### ELAPSED TIME T+\u00a0{s.mission_time:.1f}\u00a0s",
        f"xi = {s.xi:,.0f} vehicle lengths",
    ]
    if s.late_s > 0:
        lines.insert(1, f"**LATE ANSWER ({s.late_s:.1f} s after its state): not current**")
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
    band = band_now(s)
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
            s.level3_by_mode,
        )
        lines.append(f"**{text}**")
    if s.turning_point:
        lines.append("turning point: GMS slow factor not valid")
    if s.aero_extrapolated:
        lines.append("aerodynamics extrapolated")
    if s.replans:
        lines.append(f"**RE-PLAN: look-ahead from plan {s.replans + 1} of the run**")
    if plan_note:
        lines.append(f"**{plan_note}**")
    lines.append(
        f"bars: blue past 30 s, red now, amber window minimum, grey next 60 s; "
        f"height P - {p_ref:.2f} (y axis; 0 is P = {p_ref:.2f}); red band: "
        f"0 < P < {p_ref:.2f}, its lower edge P = 0; invalid samples: no bar"
    )
    return lines[0] + "\n\n" + "  \n".join(lines[1:])  # markdown hard line breaks
