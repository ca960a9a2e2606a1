"""The Rerun review (no ROS processes): Levels not assessed below 10 psf are shown as such, in
grey, never red; the readout puts the verdict from the roots above P and states P's meaning;
the advisory log says "unstable" with the mode when the verdict turns."""

from __future__ import annotations

import numpy as np

from tests.ros.rrd_readback import latest_per_time, text_log


def _steps(assessed: bool, unstable: bool):
    from reentry_gms.review.recording import AdvisoryStep, HqStep

    wt = np.arange(-30.0, 61.0)
    adv = AdvisoryStep(100.0, 1e4, 0.85, True, wt, np.full(wt.size, 0.85), np.ones(wt.size, bool))
    reason = "not assessed: reaction-control regime (qbar 12.3 Pa < 478.8 Pa = 10 psf)"
    levels = dict.fromkeys(("short_period", "phugoid", "roll", "spiral", "dutch_roll"), 0)
    if assessed:
        levels = {**levels, "short_period": 4, "dutch_roll": 3, "spiral": 1}
    verdict = (
        "unstable: short period diverges (time to double 17.8 s)"
        if unstable
        else "stable: every root of the linear model has Re <= 0"
    )
    hq = HqStep(
        100.0,
        levels,
        {m: lv >= 3 for m, lv in levels.items()},
        max(levels.values()),
        max(levels.values()) >= 3,
        {m: ("" if assessed else reason) for m in levels},
        assessed=assessed,
        not_assessed_reason="" if assessed else reason,
        unstable=unstable,
        unstable_mode="short_period" if unstable else "",
        verdict=verdict,
    )
    return adv, hq


def _recorded(path, assessed: bool, unstable: bool):
    """One monitor step and one advisory step recorded into a finished .rrd at ``path``."""
    from reentry_gms.review.recording import ReviewRecording

    review = ReviewRecording(path)
    adv, hq = _steps(assessed=assessed, unstable=unstable)
    review.log_hq(hq)
    review.log_advisory(adv)
    review.close()


def test_not_assessed_is_grey_and_says_reaction_control(tmp_path):
    from rerun.components import ColorBatch

    from reentry_gms.review.recording import LEVEL_COLORS, LEVEL_STATES

    path = tmp_path / "r.rrd"
    _recorded(path, assessed=False, unstable=False)
    labels = latest_per_time(path, "/levels/now", "Points2D:labels")[100.0]
    colors = latest_per_time(path, "/levels/now", "Points2D:colors")[100.0]
    grey = ColorBatch(LEVEL_COLORS[LEVEL_STATES.index("not assessed")]).as_arrow_array()[0]
    assert labels[0] == "short period: not assessed (reaction control)"
    assert len(labels) == len(colors) == 7  # five modes, overall, the next Level-3 region
    assert all(c == grey.as_py() for c in colors[:6])  # five modes and overall: grey, not red
    readout = latest_per_time(path, "/cockpit/readout", "TextDocument:text")[100.0][0]
    assert "Levels not assessed: reaction-control regime" in readout
    assert any(
        t == 100.0 and m.startswith("Levels not assessed: reaction-control regime")
        for t, m, _ in text_log(path)
    )


def test_unstable_verdict_above_p_and_in_the_log(tmp_path):
    path = tmp_path / "r.rrd"
    _recorded(path, assessed=True, unstable=True)
    readout = latest_per_time(path, "/cockpit/readout", "TextDocument:text")[100.0][0]
    lines = readout.split("\n")
    i_verdict = next(i for i, x in enumerate(lines) if "UNSTABLE: short period diverges" in x)
    i_p = next(i for i, x in enumerate(lines) if x.strip().startswith("P = +0.8500"))
    assert i_verdict < i_p and "not the verdict" in lines[i_p]
    log = text_log(path)
    assert (100.0, "unstable: short period diverges (time to double 17.8 s)", "ERROR") in log
