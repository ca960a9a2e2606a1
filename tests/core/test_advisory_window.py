"""The cockpit window (reentry_gms.advisory.window) without ROS: bar times, sources, history
lookup and trimming, plan interpolation, prediction coverage, the window minimum."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms.advisory.window import (
    SOURCE_HISTORY,
    SOURCE_NOW,
    SOURCE_PLAN,
    SOURCE_PREDICTOR,
    CockpitWindow,
    History,
    SeriesP,
)
from reentry_gms.errors import InputError


def _series(t0, t1, slope=0.01, offset=1.0, invalid=()):
    t = np.arange(t0, t1 + 0.5, 1.0)
    valid = np.ones(t.size, dtype=bool)
    valid[list(invalid)] = False
    return SeriesP(t, np.where(valid, offset + slope * t, 0.0), valid)


def test_series_interpolates_linearly_and_is_invalid_next_to_an_invalid_row():
    s = _series(0.0, 10.0, invalid=[5])
    p, v = s.at(np.array([0.5, 2.25, 4.5, 5.5, 6.0, 10.0, 10.5, -1.0]))
    assert np.allclose(p[:2], [1.005, 1.0225], rtol=0, atol=1e-12)
    assert list(v) == [True, True, False, False, True, True, False, False]
    assert np.all(p[~v] == 0.0)


def test_bars_layout_sources_and_minimum():
    w = CockpitWindow(30.0, 60.0, 1.0)
    assert w.rel.size == 91 and w.rel[0] == -30.0 and w.rel[-1] == 60.0 and w.i_now == 30
    h = w.history()
    for t in np.arange(90.0, 100.0, 1.0):  # live samples for the last 10 s only
        h.add(t, 0.5 + 0.001 * t, True)
    plan = _series(0.0, 500.0)
    bars = w.bars(100.0, 0.42, h, plan)
    src = bars.source
    assert src[30] == SOURCE_NOW and bars.p[30] == 0.42
    assert np.all(src[20:30] == SOURCE_HISTORY)  # t = 90 .. 99
    assert np.allclose(bars.p[20:30], 0.5 + 0.001 * np.arange(90.0, 100.0))
    assert np.all(src[:20] == SOURCE_PLAN) and np.all(src[31:] == SOURCE_PLAN)
    assert np.allclose(bars.p[31:], 1.0 + 0.01 * (100.0 + w.rel[31:]))
    assert bars.min_p == 0.42 and bars.min_time == 0.0
    assert bars.valid.all()


def test_history_sample_only_within_a_quarter_step():
    w = CockpitWindow(3.0, 0.0, 1.0)
    h = w.history()
    h.add(96.8, 0.7, True)  # 0.2 s from the bar at -3 (t = 97): taken
    h.add(98.3, 0.8, True)  # 0.3 s from the bar at -2 (t = 98): too far, plan fills it
    bars = w.bars(100.0, None, h, None)
    assert list(bars.source) == [SOURCE_HISTORY, SOURCE_PLAN, SOURCE_PLAN, SOURCE_NOW]
    assert bars.p[0] == 0.7 and not bars.valid[1] and not bars.valid[3]
    assert bars.min_p == 0.7 and bars.min_time == -3.0


def test_invalid_or_nonfinite_now_is_zero_and_invalid():
    w = CockpitWindow(0.0, 2.0, 1.0)
    for p_now in (None, float("nan"), float("inf")):
        bars = w.bars(10.0, p_now, w.history(), _series(0.0, 20.0))
        assert bars.p[0] == 0.0 and not bars.valid[0] and bars.source[0] == SOURCE_NOW
        assert bars.min_time == 1.0  # the minimum over the valid plan bars


def test_prediction_replaces_the_plan_where_it_covers_the_bar():
    w = CockpitWindow(0.0, 5.0, 1.0)
    pred = SeriesP(np.array([100.0, 103.0]), np.array([2.0, 2.3]), np.array([True, True]))
    bars = w.bars(100.0, 1.0, w.history(), _series(0.0, 500.0), pred)
    assert list(bars.source) == [SOURCE_NOW] + [SOURCE_PREDICTOR] * 3 + [SOURCE_PLAN] * 2
    assert np.allclose(bars.p[1:4], [2.1, 2.2, 2.3])


def test_no_plan_no_history_only_now():
    w = CockpitWindow(2.0, 2.0, 1.0)
    bars = w.bars(5.0, 0.3, w.history(), None)
    assert list(bars.valid) == [False, False, True, False, False]
    assert (bars.min_p, bars.min_time) == (0.3, 0.0)


def test_history_trims_to_what_the_window_needs_and_stores_invalid_as_zero():
    h = History(keep_s=32.0)
    for t in np.arange(0.0, 1000.0, 0.1):
        h.add(t, float("nan") if int(t) == 500 else 1.0, True)
    assert len(h) < 32.0 / 0.1 + 64 + 2  # bounded, not 10 000
    assert h.t[0] <= 999.9 - 32.0  # still covers the past the window needs
    assert all(np.diff(h.t) > 0)
    h2 = History(keep_s=10.0)
    h2.add(0.0, float("nan"), True)
    h2.add(1.0, 2.0, False)
    assert list(h2.p) == [0.0, 0.0] and list(h2.valid) == [False, False]
    h2.clear()
    assert len(h2) == 0


@pytest.mark.parametrize("past,future,step", [(-1, 60, 1), (30, -1, 1), (30, 60, 0), (30, 60, -1)])
def test_bad_window_parameters_are_input_errors(past, future, step):
    with pytest.raises(InputError, match="window"):
        CockpitWindow(past, future, step)
