"""The stability verdict comes from the roots, never from P: any root with Re > 0 makes the
state "unstable", naming the mode and its time to double."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability.model import StabilityModel
from reentry_gms.stability.verdict import stability_verdict, verdict_of_eigenvalues


def test_a_divergent_root_is_unstable_with_its_mode_and_time_to_double():
    v = stability_verdict(
        {
            "short_period": [complex(0.02, 0.1), complex(0.02, -0.1)],
            "phugoid": [complex(-0.001, 0.01)],
            "spiral": [complex(0.001, 0.0)],
        }
    )
    assert v.unstable
    assert [d.mode for d in v.divergences] == ["short_period", "spiral"]  # fastest first
    assert v.fastest.time_to_double == pytest.approx(math.log(2) / 0.02)
    assert v.text == (
        "unstable: 2 modes diverge (time to double: short period 34.7 s, spiral 693 s)"
    )


def test_all_roots_in_the_left_half_plane_is_stable():
    v = stability_verdict({"short_period": [complex(-0.1, 1.0)], "roll": [complex(-1.0)]})
    assert not v.unstable and v.fastest is None and v.text.startswith("stable")


def test_a_coupled_roll_spiral_pair_is_one_divergence():
    pair = [complex(0.01, 0.05), complex(0.01, -0.05)]
    v = stability_verdict({"roll": pair, "spiral": pair})
    assert [d.mode for d in v.divergences] == ["roll_spiral"]
    assert v.text == "unstable: roll-spiral oscillation diverges (time to double 69.3 s)"


def test_p_positive_while_the_short_period_diverges_is_unstable():
    # issue: late in the entry (Cm_alpha > 0 inside the tables) P = 0.84-0.94 while the
    # consistent model's short-period root diverges (on the linear-Mach deck 1837-1864 s and
    # 1961-1964 s, time to double 14-77 s; on the smooth deck 1828-1871 s and the last seconds)
    entry = load_trajectory(default_trajectory())
    a = StabilityModel.default(model="consistent").analyze(entry)
    sp_growth = np.nanmax(a.mode_roots("short_period").real, axis=1)
    div = sp_growth > 0
    t = a.t[div]
    assert div.sum() >= 30 and t.min() > 1800.0 and 1850.0 in t
    assert (a.p[div] > 0.75).all()
    for i in np.flatnonzero(div):
        v = a.results[i].verdict
        assert v.unstable
        sp = next(d for d in v.divergences if d.mode == "short_period")
        assert sp.time_to_double == pytest.approx(a.results[i].modes["short_period"].time_to_double)
        assert sp.time_to_double == pytest.approx(math.log(2) / sp_growth[i], rel=1e-12)
        assert "short period" in v.text and v.text.startswith("unstable")
    # on this entry the spiral diverges at every sample, so every valid sample is unstable:
    # the verdict follows the roots, whatever P says
    assert all(r.verdict.unstable for r in a.results if r.valid)


def test_every_eigenvalue_enters_the_verdict_also_unnamed_roots():
    lam = [complex(-1.0), complex(0.005), complex(0.002, 0.01), complex(0.002, -0.01)]
    v = verdict_of_eigenvalues(lam, ("roll", "height", "", ""))
    assert [d.mode for d in v.divergences] == ["height", "unnamed root"]  # fastest first
    assert v.text == (
        "unstable: 2 modes diverge (time to double: height mode 139 s, unnamed root 347 s)"
    )


def test_sixdof_divergent_height_mode_is_in_the_verdict():
    """The 9-state Jacobian's height root diverges at 1006 s of the default entry (Re +0.0092
    1/s): the verdict names it with its time to double, not only the five rated modes."""
    traj = load_trajectory(default_trajectory())
    i = int(np.argmin(np.abs(traj.t - 1006.0)))
    sample = {k: float(v[i]) for k, v in traj.data.items()}
    r = StabilityModel.default(model="sixdof").evaluate(sample)
    assert r.valid and r.sixdof is not None
    h = r.sixdof.height.roots[0].real
    assert h > 1e-3  # a divergent height mode at this sample
    assert "height" not in r.modes  # not among the rated modes ...
    heights = [d for d in r.verdict.divergences if d.mode == "height"]
    assert len(heights) == 1  # ... but in the verdict
    assert heights[0].time_to_double == pytest.approx(math.log(2) / h, rel=1e-12)
    assert "height mode" in r.verdict.text
    # every positive eigenvalue is accounted for by one divergence of its mode
    growth = {}
    for lam, name in zip(r.sixdof.eigenvalues, r.sixdof.mode_of_eigenvalue, strict=True):
        growth[name] = max(growth.get(name, -math.inf), lam.real)
    assert {d.mode for d in r.verdict.divergences} == {n for n, g in growth.items() if g > 0}
