"""The numbers of docs/stability.md's side-by-side section are the generator's output
(python -m reentry_gms.analysis.model_comparison --write-docs docs/stability.md): they cannot
drift from the code."""

from __future__ import annotations

from reentry_gms.analysis import model_comparison, sixdof_tables
from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import config_dir, default_trajectory

PAGE = config_dir().parent / "docs" / "stability.md"


def test_committed_docs_section_equals_the_generator():
    traj = load_trajectory(default_trajectory())
    want = model_comparison.docs_tables(model_comparison.compare(traj), traj)
    have = model_comparison.docs_section(PAGE)
    assert have == want, (
        "stale: run python -m reentry_gms.analysis.model_comparison --write-docs docs/stability.md"
    )


def test_the_three_corrected_numbers_are_in_it():
    text = model_comparison.docs_section(PAGE)
    assert "at Mach 24: **0.605**" in text
    assert "1915..1944 s, Mach 3.26..3.73" in text
    assert "CAP alone gives Level 1-2 at **" in text and "**none**" not in text


def test_committed_sixdof_section_equals_the_generator():
    have = model_comparison.docs_section(PAGE, sixdof_tables.MARKERS)
    assert have == sixdof_tables.docs_tables(), (
        "stale: run python -m reentry_gms.analysis.sixdof_tables --write-docs docs/stability.md"
    )
