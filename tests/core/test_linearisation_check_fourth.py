"""The consistent fourth-order longitudinal model against the nonlinear planar simulation
(reentry_gms.validation.linearisation_check_fourth; numbers in docs/stability.md)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability import consistent
from reentry_gms.stability.model import StabilityModel
from reentry_gms.validation.linearisation_check import PlanarEntryModel
from reentry_gms.validation.linearisation_check_fourth import check_window


@pytest.fixture(scope="module")
def planar():
    return PlanarEntryModel(
        StabilityModel.default(model="consistent"), load_trajectory(default_trajectory())
    )


@pytest.fixture(scope="module")
def late(planar):
    return check_window(planar, 1200.0, 80.0)


def test_fourth_order_follows_the_nonlinear_alpha(late):
    # measured 1.7e-3 (max) of the initial perturbation over 1200-1280 s; linear to 2.4e-3
    assert late.alpha_max_error < 4e-3
    assert late.linearity < 5e-3
    assert np.abs(late.nonlinear[1]).max() > 0.5  # the perturbation is there to compare


def test_a_wrong_m_alpha_is_detected(planar, late, monkeypatch):
    # negative check: the same comparison with M_alpha 20 % low fails the bound above
    orig = consistent.longitudinal_matrix

    def wrong(d, *args):
        return orig(dataclasses.replace(d, M_alpha=0.8 * d.M_alpha), *args)

    monkeypatch.setattr(consistent, "longitudinal_matrix", wrong)
    bad = check_window(planar, 1200.0, 80.0)
    assert bad.alpha_max_error > 10 * late.alpha_max_error
