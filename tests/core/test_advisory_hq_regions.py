"""Handling-quality regions (reentry_gms.advisory.hq_regions) without ROS: the debounce, the
overall Level, the plan's predicted regions."""

from __future__ import annotations

import pytest

from reentry_gms.advisory.hq_regions import (
    MODE_NAMES,
    OVERALL,
    LiveRegions,
    PlanRegions,
    PredictedRegion,
    RegionTracker,
    overall_level,
    plan_regions,
    share_label,
)


def _feed(tracker, samples):
    for t, lv in samples:
        tracker.update(t, lv)
    return [(r.start, r.end, r.level) for r in tracker.all_regions()]


def test_debounce_zero_gives_the_maximal_bad_runs():
    levels = [1, 3, 3, 2, 4, 0, 3, 3]
    got = _feed(RegionTracker("roll", 0.0), list(enumerate(levels)))
    assert got == [(1, 2, 3), (4, 4, 4), (6, 7, 3)]


def test_debounce_ignores_short_runs_and_short_recoveries():
    tr = RegionTracker("roll", 1.0)
    samples = [(0.0, 1), (0.5, 3), (1.0, 1)]  # bad for 0.5 s only: no region
    samples += [(2.0, 3), (2.5, 4), (3.0, 3)]  # bad for 1 s: a region from 2.0
    samples += [(3.5, 2), (4.0, 3)]  # good for 0 s < 1 s: still inside
    samples += [(4.5, 2), (5.0, 2), (5.5, 2)]  # good for 1 s: closed at the last bad (4.0)
    assert _feed(tr, samples[:6]) == [(2.0, 3.0, 4)]
    assert tr.in_region and tr.start == 2.0
    for t, lv in samples[6:]:
        tr.update(t, lv)
    assert not tr.in_region
    assert [(r.start, r.end, r.level) for r in tr.regions] == [(2.0, 4.0, 4)]


def test_overall_level_is_the_worst_assessed():
    assert overall_level([1, 2, 0, 4]) == 4
    assert overall_level([0, 0]) == 0
    assert overall_level([]) == 0


def _plain(regions):
    return [{k: r[k] for k in ("start", "end", "level")} for r in regions]


def test_live_regions_track_every_mode_and_overall_and_close_on_epoch():
    live = LiveRegions(0.0, include_phugoid=True)
    levels = dict.fromkeys(MODE_NAMES, 1)
    assert live.update(0.0, levels) == 1
    assert live.update(1.0, {**levels, "phugoid": 3}) == 3
    live.close()
    assert live.update(2.0, {**levels, "phugoid": 3, "not_a_mode": 4}) == 4
    s = live.summary()
    assert _plain(s["phugoid"]) == [
        {"start": 1.0, "end": 1.0, "level": 3},
        {"start": 2.0, "end": 2.0, "level": 3},
    ]
    assert _plain(s[OVERALL])[-1] == {"start": 2.0, "end": 2.0, "level": 4}
    assert s["roll"] == [] and "not_a_mode" not in s


def test_live_overall_leaves_the_phugoid_out_like_the_batch():
    # the live monitor's overall Level follows include_phugoid_in_overall (default
    # false in the spec, as handling_qualities.overall_level of the batch analysis)
    from reentry_gms.stability.handling_qualities import include_phugoid_in_overall, load_spec

    assert include_phugoid_in_overall(load_spec()) is False
    live = LiveRegions(0.0)
    levels = dict.fromkeys(MODE_NAMES, 1)
    assert live.update(0.0, {**levels, "phugoid": 4}) == 1
    assert live.trackers[OVERALL].all_regions() == []
    assert live.trackers["phugoid"].in_region


def test_region_label_gives_the_share_of_its_samples_per_level():
    # a merged Level-3-or-worse region labelled by the share of its samples per Level
    tr = RegionTracker("phugoid", 1.0)
    samples = [(float(i), 3) for i in range(19)] + [(19.0, 4)]  # 95 % Level 3, 5 % worse
    samples += [(19.5, 2), (20.0, 3)]  # a short recovery inside the region counts too
    for t, lv in samples:
        tr.update(t, lv)
    (r,) = tr.all_regions()
    assert r.level == 4
    assert r.level_share == pytest.approx({2: 1 / 22, 3: 20 / 22, 4: 1 / 22})
    assert r.label == "91 % Level 3, 5 % Level 2, 5 % worse than Level 3"
    tr2 = RegionTracker("phugoid", 0.0)
    for t, lv in [(float(i), 3) for i in range(19)] + [(19.0, 4)]:
        tr2.update(t, lv)
    assert tr2.all_regions()[0].label == "95 % Level 3, 5 % worse than Level 3"
    assert tr2.all_regions()[0].as_dict()["label"] == "95 % Level 3, 5 % worse than Level 3"


def test_plan_regions_clip_to_the_look_ahead():
    pr = PlanRegions({"roll": [(10.0, 20.0, 3), (50.0, 200.0, 4)], OVERALL: [(10.0, 20.0, 3)]})
    assert pr.next_region("roll", 0.0, 15.0) == PredictedRegion("roll", 3, 10.0, 15.0, True)
    assert pr.next_region("roll", 0.0, 30.0) == PredictedRegion("roll", 3, 10.0, 20.0, False)
    assert pr.next_region("roll", 20.0, 60.0) == PredictedRegion("roll", 4, 50.0, 80.0, True)
    assert pr.next_region("roll", 0.0, 5.0) is None
    assert pr.next_region("spiral", 0.0, 100.0) is None
    assert [r.mode for r in pr.ahead(0.0, 60.0)] == ["roll", OVERALL]
    assert pr.count() == 3


@pytest.mark.slow
def test_plan_regions_of_the_default_entry_are_the_batch_intervals():
    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory
    from reentry_gms.stability.model import StabilityModel

    analysis = StabilityModel.default().analyze(load_trajectory(default_trajectory()))
    pr = plan_regions(analysis)
    want = analysis.level3_or_worse_intervals()
    assert {m: [(s, e) for s, e, *_ in v] for m, v in pr.intervals.items()} == want
    assert any(pr.intervals.values())  # the entry has Level-3 regions: the test has content
    for mode, rows in pr.intervals.items():
        for start, end, level, label in rows:
            inside = [
                (r.overall_level if mode == OVERALL else r.modes[mode].level)
                for t, r in zip(analysis.t, analysis.results, strict=True)
                if start <= t <= end
            ]
            assert level == max(inside) and level in (3, 4)
            share = {lv: inside.count(lv) / len(inside) for lv in set(inside)}
            assert label == share_label(share)
