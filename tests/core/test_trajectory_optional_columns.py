"""The trajectory CSV's optional flyability columns: written when present, read back when
present, and a file without them still loads (trajectory_file.OPTIONAL_COLUMNS)."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms.io.trajectory_file import (
    OPTIONAL_COLUMNS,
    TrajectoryFileError,
    load_trajectory,
    save_trajectory,
)
from reentry_gms.paths import config_dir

ORBITER = config_dir() / "trajectories" / "orbiter049_min_heat.csv"


def test_round_trip_with_and_without_the_optional_columns(tmp_path):
    tr = load_trajectory(ORBITER)
    assert not set(OPTIONAL_COLUMNS) & set(tr.data)
    extra = {c: np.linspace(-1.0, 1.0, len(tr)) for c in OPTIONAL_COLUMNS}
    tr.data.update(extra)
    out = save_trajectory(tr, tmp_path / "with.csv")
    back = load_trajectory(out)
    for c in OPTIONAL_COLUMNS:
        np.testing.assert_array_equal(back.data[c], extra[c])
    assert back.digest() == load_trajectory(ORBITER).digest()  # the plan digest ignores them


def test_a_bad_optional_value_names_line_and_column(tmp_path):
    tr = load_trajectory(ORBITER)
    tr.data["lift_residual"] = np.zeros(len(tr))
    out = save_trajectory(tr, tmp_path / "bad.csv")
    lines = out.read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("t,"))
    cells = lines[header + 3].split(",")
    cells[-1] = "oops"
    lines[header + 3] = ",".join(cells)
    out.write_text("\n".join(lines) + "\n")
    with pytest.raises(TrajectoryFileError, match=r"bad.csv:\d+ column 'lift_residual'"):
        load_trajectory(out)
