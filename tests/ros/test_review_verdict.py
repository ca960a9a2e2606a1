"""The Rerun review (no ROS processes): Levels not assessed below 10 psf are shown as such, in
grey, never red; the readout puts the verdict from the roots above P and states P's meaning;
the advisory log says "unstable" with the mode when the verdict turns."""

from __future__ import annotations

import numpy as np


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


def test_not_assessed_is_grey_and_says_reaction_control(tmp_path):
    from reentry_gms.review.recording import LEVEL_COLORS, LEVEL_STATES, ReviewRecording

    review = ReviewRecording(tmp_path / "r.rrd")
    logged = {}
    real_log = review.rec.log
    review.rec.log = lambda entity, arch, **kw: (
        logged.__setitem__(entity, arch),
        real_log(entity, arch, **kw),
    )
    texts = []
    review.text = lambda t, m, level="INFO": texts.append((m, level))
    adv, hq = _steps(assessed=False, unstable=False)
    review.log_hq(hq)
    review.log_advisory(adv)
    pts = logged["levels/now"]
    labels = [str(x) for x in pts.labels.as_arrow_array().to_pylist()]
    colors = pts.colors.as_arrow_array().to_pylist()
    grey = LEVEL_COLORS[LEVEL_STATES.index("not assessed")]
    assert labels[0] == "short period: not assessed (reaction control)"
    assert all(c == grey for c in colors[:6])  # five modes and overall: grey, not red
    readout = str(logged["cockpit/readout"].text.as_arrow_array().to_pylist()[0])
    assert "Levels not assessed: reaction-control regime" in readout
    assert any(m.startswith("Levels not assessed: reaction-control regime") for m, _ in texts)
    review.close()


def test_unstable_verdict_above_p_and_in_the_log(tmp_path):
    from reentry_gms.review.recording import ReviewRecording

    review = ReviewRecording(tmp_path / "r.rrd")
    logged = {}
    real_log = review.rec.log
    review.rec.log = lambda entity, arch, **kw: (
        logged.__setitem__(entity, arch),
        real_log(entity, arch, **kw),
    )
    texts = []
    review.text = lambda t, m, level="INFO": texts.append((m, level))
    adv, hq = _steps(assessed=True, unstable=True)
    review.log_hq(hq)
    review.log_advisory(adv)
    readout = str(logged["cockpit/readout"].text.as_arrow_array().to_pylist()[0])
    lines = readout.split("\n")
    i_verdict = next(i for i, x in enumerate(lines) if "UNSTABLE: short period diverges" in x)
    i_p = next(i for i, x in enumerate(lines) if x.strip().startswith("P = +0.8500"))
    assert i_verdict < i_p and "not the verdict" in lines[i_p]
    assert ("unstable: short period diverges (time to double 17.8 s)", "ERROR") in texts
    review.close()
