"""`reentry-gms report` on a window of the real reference trajectory (the full run takes ~30 s)."""

from __future__ import annotations

import pytest

from reentry_gms.cli import main
from reentry_gms.paths import default_trajectory


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert (
        main(["report", str(default_trajectory()), "--out", str(out), "--window", "0", "700"]) == 0
    )
    return out


def test_report_writes_figures_and_markdown(report_dir):
    pngs = sorted(report_dir.glob("fig_*.png"))
    assert len(pngs) == 14
    for p in pngs:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000
    md = (report_dir / "report.md").read_text()
    for needle in (
        "Cm_alpha / Cm_q",
        "Cm_alpha / CL_alpha",
        "frozen solution diverges after",
        "Turning points",
        "App. B",
        "Case 12",
    ):
        assert needle in md
    for p in pngs:
        assert f"]({p.name})" in md


def test_report_validation_rows_are_within_bounds(report_dir):
    md = (report_dir / "report.md").read_text()
    rows = [
        r
        for r in md.splitlines()
        if r.startswith("| ") and "(Fig" in r and r.rstrip().endswith(("| yes |", "| NO |"))
    ]
    assert len(rows) == 10
    assert all(r.rstrip().endswith("| yes |") for r in rows), [r for r in rows if "NO" in r]


def test_report_bad_input_exit_code_2(tmp_path, capsys):
    assert main(["report", str(tmp_path / "missing.csv"), "--out", str(tmp_path)]) == 2
    assert "missing.csv" in capsys.readouterr().err
