"""`reentry-gms analyze`: per-sample CSV with the documented columns, summary JSON, bad input."""

from __future__ import annotations

import csv
import json

from reentry_gms.cli import main
from reentry_gms.commands.analyze import COLUMN_DOC


def test_analyze_writes_csv_and_summary(synthetic_trajectory_csv, tmp_path, capsys):
    assert main(["analyze", str(synthetic_trajectory_csv), "--out", str(tmp_path)]) == 0
    with (tmp_path / "stability.csv").open() as f:
        lines = [ln for ln in f if not ln.startswith("#")]
    rows = list(csv.DictReader(lines))
    assert list(rows[0].keys()) == [c for c, _, _ in COLUMN_DOC]
    assert len(rows) == 101
    assert all(r["valid"] == "1" for r in rows)
    assert float(rows[0]["p"]) == float(rows[0]["p"])  # a number
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert doc["samples"] == 101 and doc["valid_samples"] == 101
    assert set(doc["level3_or_worse_intervals_s"]) >= {"short_period", "dutch_roll", "overall"}
    assert doc["p_minimum"]["t_s"] in [float(r["t"]) for r in rows]
    assert "P minimum" in capsys.readouterr().out


def test_analyze_bad_file_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,xi\n0,0\n")
    assert main(["analyze", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "bad.csv" in capsys.readouterr().err
