"""The cockpit's BarChart arrays built in Arrow equal Rerun's own conversion, and a review
recorded with them holds the same cockpit components as one recorded through rr.BarChart."""

from __future__ import annotations

import numpy as np
import pytest
import rerun as rr
from reentry_advisory import rerun_arrays
from reentry_advisory import rerun_review as rv
from rerun.components import TensorDataBatch

from reentry_gms.review import steps as review_steps


@pytest.mark.parametrize("n", [0, 1, 2, 91])
def test_tensor_equals_rerun_conversion(n):
    v = np.linspace(-1.5, 2.5, n)
    ours, theirs = rerun_arrays.tensor_f64(v), TensorDataBatch(v).as_arrow_array()
    assert ours.type == theirs.type
    assert ours.equals(theirs)


def test_tensor_of_a_strided_view_is_its_values():
    v = np.arange(20.0)[::3]
    assert rerun_arrays.tensor_f64(v).equals(TensorDataBatch(v.copy()).as_arrow_array())


def _reference_bar_chart(values, abscissa, color_array, widths):
    """rr.BarChart the way Rerun converts numpy input itself."""
    return rr.BarChart(
        values,
        abscissa=abscissa,
        color=color_array.to_pylist()[0],
        widths=np.asarray(widths, dtype=np.float32),
    )


def _cockpit_rows(path) -> dict[str, list]:
    """Per cockpit entity: its rows as {column: value} (timelines and components; row ids left
    out), sorted: the batcher may cut the chunks differently between two recordings."""
    from rerun.chunk import RrdReader

    out: dict[str, list] = {}
    for ch in RrdReader(str(path)).stream():
        if not ch.entity_path.startswith("/cockpit/") or ch.is_static:
            continue
        batch = ch.to_record_batch()
        keep = [
            i
            for i, f in enumerate(batch.schema)
            if (f.metadata or {}).get(b"rerun:kind") in (b"data", b"index")
        ]
        assert len(keep) >= 4, batch.schema  # timelines and components
        columns = {batch.schema[i].name: batch.column(i).to_pylist() for i in keep}
        rows = out.setdefault(ch.entity_path, [])
        rows += [dict(zip(columns, r, strict=True)) for r in zip(*columns.values(), strict=True)]
    return {e: sorted(rows, key=str) for e, rows in out.items()}


def test_review_cockpit_components_equal_rerun_conversion(tmp_path, monkeypatch):
    steps = review_steps.synthetic_steps(40)
    rv.record_steps(tmp_path / "fast.rrd", steps, recording_id="r", compact=False)
    monkeypatch.setattr(rerun_arrays, "bar_chart", _reference_bar_chart)
    rv.record_steps(tmp_path / "ref.rrd", steps, recording_id="r", compact=False)
    fast, ref = _cockpit_rows(tmp_path / "fast.rrd"), _cockpit_rows(tmp_path / "ref.rrd")
    assert set(fast) == {f"/cockpit/{k}" for k in rv_cockpit_entities()}
    for entity, rows in ref.items():
        assert len(rows) >= 20, entity  # a frame per mission second of 40 steps at 0.5 s
        assert fast[entity] == rows, entity


def rv_cockpit_entities():
    return ("scale", "boundary", "past", "now", "min", "ahead", "readout")
