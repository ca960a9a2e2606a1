"""Shared pytest set-up: repository paths and a small synthetic trajectory for fast tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.hot_threads import hot_threads

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def synthetic_trajectory_csv(tmp_path_factory) -> Path:
    """A 100 s straight descent, SI, in the suite's CSV format (not physics: file plumbing only)."""
    from reentry_gms.io.trajectory_file import COLUMNS, Trajectory, save_trajectory, xi_from_speed

    t = np.linspace(0.0, 100.0, 101)
    d = {c: np.zeros_like(t) for c in COLUMNS}
    d.update(
        t=t,
        speed=7000.0 - 10.0 * t,
        altitude=120_000.0 - 100.0 * t,
        flight_path_angle=np.full_like(t, -0.01),
        alpha=np.full_like(t, 0.7),
        mach=(7000.0 - 10.0 * t) / 300.0,
        density=1e-6 * np.exp(t / 50.0),
    )
    d["xi"] = xi_from_speed(t, d["speed"], 71.14)
    return save_trajectory(Trajectory(d, 71.14), tmp_path_factory.mktemp("traj") / "synthetic.csv")


@pytest.fixture(scope="module", autouse=True)
def _no_thread_left_spinning():
    """After each test file, no thread of the test process may still keep a core busy: a leaked
    spinner (a zero-tick Rerun batcher did) halves a two-core machine for the rest of the run."""
    yield
    if hot := hot_threads():
        pytest.fail("a thread left spinning after this file's tests: " + "; ".join(hot))
