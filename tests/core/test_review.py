"""The review's content without Rerun or ROS: roots-view geometry, the cockpit frame rule, the
advisory log as transitions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reentry_gms.review import cockpit, events, geometry, steps, style
from reentry_gms.stability.handling_qualities import load_spec


def test_damping_rays_lie_on_their_zeta_and_inside_the_axes():
    grid = geometry.root_grid()
    for zeta, seg in zip(geometry.DAMPING_GRID, grid["damping"][0], strict=True):
        (x0, y0), (x1, y1) = seg
        assert (x0, y0) == (0.0, 0.0)
        assert -x1 / math.hypot(x1, y1) == pytest.approx(zeta, rel=1e-12)
        assert style.ROOT_RE_RANGE[0] - 1e-12 <= x1 and y1 <= style.ROOT_IM_RANGE[1] + 1e-12


def test_mil_f_8785c_boundaries_come_from_the_spec_file():
    spec = load_spec()
    grid = geometry.root_grid(spec)
    for lv in (1, 2, 3):
        zeta = spec["short_period"]["zeta"][f"level{lv}"]["min"]
        if zeta:
            (_, _), (x1, y1) = grid[f"short_period_level{lv}"][0][0]
            assert -x1 / math.hypot(x1, y1) == pytest.approx(zeta, rel=1e-12)
    dr1 = spec["dutch_roll"]["level1"]
    strips = grid["dutch_roll_level1"][0]
    circle = strips[-1]  # the omega_n floor: a quarter circle in the upper-left quadrant
    np.testing.assert_allclose(np.hypot(circle[:, 0], circle[:, 1]), dr1["omega_n_min"], rtol=1e-12)
    line = strips[1]
    np.testing.assert_allclose(line[:, 0], -dr1["zeta_omega_n_min"], rtol=1e-12)


def test_ticks_and_key_are_in_view_coordinates():
    pts, labels = geometry.ticks()
    assert len(pts) == len(labels) and "+0.0" in labels and "1.00i" in labels
    i = labels.index("-0.2")
    assert pts[i][0] == pytest.approx(-0.2 * style.ROOT_RE_STRETCH)
    pos, labels, colors = geometry.root_legend()
    assert len(pos) == len(labels) == len(colors)


def test_cockpit_frame_rule_after_a_backward_seek():
    """A seek back (mission time goes down) draws a frame at once; before, the cockpit stayed
    dark until mission time passed the pre-seek point again."""
    assert cockpit.cockpit_due(10.0, 9.0, 1.0) and not cockpit.cockpit_due(9.5, 9.0, 1.0)
    assert cockpit.cockpit_due(5.0, 30.0, 1.0)
    forward = np.arange(0.0, 30.01, 0.2)  # 5 Hz, 0..30 s: a frame per second + none at close
    back = np.arange(5.0, 10.01, 0.2)  # then seek to 5 s and play to 10 s
    assert cockpit.cockpit_frames_expected(forward, 1.0) == 31
    assert cockpit.cockpit_frames_expected(np.r_[forward, back], 1.0) == 31 + 6


def _hq(t, levels, **kw):
    return steps.HqStep(
        t, levels, {m: v >= 3 for m, v in levels.items()}, max(levels.values()), False, **kw
    )


def test_advisory_log_shows_transitions_not_one_line_per_step():
    log = events.AdvisoryEvents()
    lines = []
    seq = [1, 1, 3, 3, 3, 4, 4, 3, 2, 2]
    for k, lv in enumerate(seq):
        res = log.hq(_hq(float(k), {"short_period": lv, "dutch_roll": 1}))
        lines += [e.text for e in res.events]
    sp = [x for x in lines if x.startswith("short period")]
    assert sp == [
        "short period: L3 region entered",
        "short period: worsened to worse than L3",
        "short period: improved to L3",
        "short period: left the Level-3 region, now L2",
    ]


def test_diagnostics_logged_on_level_change_only():
    log = events.AdvisoryEvents()
    name = "hq_monitor: handling qualities"
    out = []
    for k, level in enumerate([0, 1, 1, 1, 2, 1, 0, 0]):
        out += log.diagnostic(float(k), name, level, f"Level 3 or worse: roll (t = {k}.0 s)")
    texts = [(e.text.split(":")[2].strip(), e.level) for e in out]
    assert [t for t, _ in texts] == ["entered WARN", "worsened to ERROR", "improved to WARN",
                                     "back to OK (Level 3 or worse"]  # fmt: skip
    assert [lv for _, lv in texts] == ["WARN", "ERROR", "WARN", "INFO"]


def test_next_region_wording():
    now = 100.0
    under_way = steps.HqRegion("short_period", 4, 90.0, 130.0)
    ahead = steps.HqRegion("dutch_roll", 3, 142.0, 160.0)
    assert steps.next_level3_text(ahead, now) == "in 42 s: dutch roll Level 3"
    text = steps.next_level3_text(under_way, now)
    assert "next" not in text and text.startswith("short period")


@pytest.mark.parametrize(
    ("lo", "hi", "want"),
    [
        (58.2, 72.4, (50.0, 80.0)),  # altitude [km]: 10 km steps, 4 labels
        (4.6, 7.5, (4.0, 8.0)),  # speed [km/s]: 1 km/s steps, 5 labels
        (-1.4, 0.1, (-2.0, 1.0)),  # flight-path angle [deg]
        (-60.0, 60.0, (-100.0, 100.0)),
        (14.0, 26.0, (10.0, 30.0)),  # Mach
        (1.0, 1.3, (1.0, 1.3)),  # load factor [g]
        (0.0, 42.6, (0.0, 50.0)),  # bank [deg]: 0..100 would label only its ends
    ],
)
def test_readable_range_fits_the_data_in_few_power_of_ten_steps(lo, hi, want):
    from reentry_gms.review.axes import PAD, readable_range

    a, b = readable_range(lo, hi)
    assert a <= lo and b >= hi
    pad = PAD * (want[1] - want[0])  # the end labels drawn inside the plot
    assert (a, b) == pytest.approx((want[0] - pad, want[1] + pad))


def test_readout_says_the_verdict_first_the_plan_note_and_the_modes_look_ahead():
    """The cockpit readout (core, readout.readout_text) of a synthetic step: the verdict from
    the roots above P, the dispersion line with the modes before the overall, the plan note."""
    import dataclasses

    from reentry_gms.review.readout import readout_text

    adv, _, hq, _ = steps.synthetic_steps(5)[2]
    hq = dataclasses.replace(hq, unstable=True, verdict="unstable: height mode diverges (75 s)")
    n = len(adv.window_time)
    adv = dataclasses.replace(
        adv,
        band_valid=np.ones(n, bool), band_low=adv.window_p - 0.01, band_high=adv.window_p + 0.01,
        level3_probability_ahead=1.0, level3_probability_ahead_time=adv.mission_time,
        dispersion_draws=20, level3_by_mode={"roll": (1.0, 0.0), "phugoid": (0.25, 30.0)},
    )  # fmt: skip
    text = readout_text(adv, hq, "plan not flyable: lift surplus 3.9 m/s^2", 0.5, -1)
    lines = text.split("\n")
    assert lines[0].startswith("### ELAPSED TIME T+")
    verdict = text.index("**UNSTABLE: height mode diverges (75 s)**")
    assert verdict < text.index("P = ")  # the verdict above P
    assert "roll 100 %, phugoid 25 % (peak at t = 30.0 s); overall 100 %" in text
    assert "**plan not flyable: lift surplus 3.9 m/s^2**" in text
    assert "height P - 0.50" in text
