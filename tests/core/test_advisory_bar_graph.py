"""The cockpit bar graph on its stated scale (reentry_gms.advisory.bar_graph)."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms.advisory.bar_graph import P_RANGE, P_REF, bar_graph, check_p_ref
from reentry_gms.advisory.window import CockpitWindow, SeriesP
from reentry_gms.errors import InputError


def test_bars_are_p_minus_the_stated_base_and_vary_where_p_barely_does():
    """The defect: P 0.60..0.66 over a window drew bars 0.60..0.66 high from P = 0 (all alike).
    From the base P_REF the same window's tallest bar is ~1.6x its shortest."""
    rel = np.arange(-30.0, 61.0)
    p = 0.60 + 0.06 * (rel + 30) / 90  # a real-looking slow rise
    bars = bar_graph(rel, p, np.ones(rel.size, bool))
    np.testing.assert_allclose(bars.height, p - P_REF)
    assert p.max() / p.min() < 1.11  # from P = 0: within 11 %
    assert bars.height.max() / bars.height.min() > 1.5  # from the base: 60 % taller
    assert bars.scale == pytest.approx((P_RANGE[0] - P_REF, P_RANGE[1] - P_REF))
    assert bars.boundary == -P_REF  # P = 0, the band's lower edge


def test_groups_minimum_and_invalid_bars():
    rel = np.arange(-3.0, 4.0)
    p = np.array([0.8, 0.3, -0.2, 0.9, 0.7, np.nan, 1.1])
    valid = np.array([1, 1, 1, 1, 1, 1, 0], bool)  # the NaN is not valid either
    bars = bar_graph(rel, p, valid, 0.5)
    assert bars.i_min == 2 and bars.height[2] == pytest.approx(-0.7)  # below the band (P < 0)
    assert list(bars.group) == ["past", "past", "min", "now", "ahead", "ahead", "ahead"]
    assert not bars.valid[5:].any() and (bars.height[5:] == 0).all()  # no bar, never NaN
    assert sum(bars.members(g).sum() for g in ("past", "now", "min", "ahead")) == rel.size
    # the minimum at now stays the red bar 'now'
    at_now = bar_graph(rel, [1, 1, 1, 0.2, 1, 1, 1], np.ones(7, bool), 0.5)
    assert at_now.i_min == 3 and at_now.group[3] == "now" and "min" not in at_now.group
    nothing = bar_graph(rel, np.zeros(7), np.zeros(7, bool))
    assert nothing.i_min == -1 and (nothing.height == 0).all()


def test_the_core_window_drawn():
    """The analyzer's window (CockpitWindow.bars) drawn: its minimum is the amber bar."""
    w = CockpitWindow(30.0, 60.0, 1.0)
    plan = SeriesP(np.array([0.0, 200.0]), np.array([0.9, 0.6]), np.array([True, True]))
    b = w.bars(100.0, 0.75, w.history(), plan)
    bars = bar_graph(w.rel, b.p, b.valid)
    assert bars.rel[bars.i_min] == b.min_time and bars.height[bars.i_min] == b.min_p - P_REF


@pytest.mark.parametrize("bad", [-0.1, P_RANGE[1], float("nan"), float("inf")])
def test_bad_base_is_an_input_error(bad):
    with pytest.raises(InputError, match="cockpit_p_ref"):
        check_p_ref(bad)
