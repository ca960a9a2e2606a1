"""The cockpit's BarChart columns built in Arrow equal Rerun's own conversion, and a review whose
cockpit frames go out as columns holds the same rows as one logging each frame with rr.log."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
from rerun.components import ColorBatch, TensorDataBatch

from reentry_gms.review import columns as review_columns
from reentry_gms.review import recording as rv
from reentry_gms.review import rerun_arrays
from reentry_gms.review import steps as review_steps


@pytest.mark.parametrize("sizes", [[], [0], [1], [2, 0, 91], [91] * 5])
def test_tensors_equal_rerun_conversion_of_each(sizes):
    rng = np.random.default_rng(3)
    vectors = [rng.normal(size=n) for n in sizes]
    ours = rerun_arrays.tensors_f64(vectors)
    assert ours.type == TensorDataBatch._ARROW_DATATYPE
    assert len(ours) == len(sizes)
    for i, v in enumerate(vectors):
        assert ours.slice(i, 1).equals(TensorDataBatch(v).as_arrow_array()), i


def test_tensors_of_strided_views_are_their_values():
    v = np.arange(20.0)[::3]
    ours = rerun_arrays.tensors_f64([v, v[::-1]])
    assert ours.slice(1, 1).equals(TensorDataBatch(v[::-1].copy()).as_arrow_array())


def test_colors_pack_as_rerun_does():
    for rgba in [(90, 140, 200), (0, 0, 0, 0), (230, 30, 30, 128)]:
        packed = rerun_arrays.repeat(rerun_arrays.color(rgba), 3)
        assert packed.equals(pa.concat_arrays([ColorBatch(rgba).as_arrow_array()] * 3))


class RowByRowReview(rv.ReviewRecording):
    """The reference: every cockpit frame logged with rr.log, Rerun converting numpy itself."""

    def _send_frames(self, frames):
        for f in frames:
            self._log_ns, self._xi = f.log_ns, float(f.xi)
            self._time(f.mission_time)
            for name, (values, abscissa, widths) in f.charts.items():
                color = review_columns.CHART_COLORS[name]
                self.rec.log(
                    f"cockpit/{name}",
                    rr.BarChart(
                        values,
                        abscissa=abscissa,
                        color=color,
                        widths=np.asarray(widths, dtype=np.float32),
                    ),
                )
            self.rec.log(
                "cockpit/readout", rr.TextDocument(f.readout, media_type=rr.MediaType.MARKDOWN)
            )
            pos = np.array([[1.8, float(i)] for i in range(len(f.labels))])
            self.rec.log(
                "levels/now",
                rr.Points2D(pos, colors=f.colors, labels=f.labels, radii=-8.0, show_labels=True),
            )


def _rows(path, prefixes=("/cockpit/", "/levels/")) -> dict[str, list]:
    """Per entity under ``prefixes``: its rows as {column: value} (timelines and components;
    row ids left out), sorted: two recordings may cut their chunks differently."""
    from rerun.chunk import RrdReader

    out: dict[str, list] = {}
    for ch in RrdReader(str(path)).stream():
        if not ch.entity_path.startswith(prefixes) or ch.is_static:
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


def _record(cls, path, steps, log_ns):
    review = cls(path, recording_id="r", compact=False, batch_steps=7)
    for k, (adv, modes, hq, flight) in enumerate(steps):
        ns = None if log_ns is None else log_ns + k * 200_000_000
        review.log_flight(flight)
        adv.log_time_ns = ns
        review.log_advisory(adv)
        review.log_modes(modes)
        review.log_hq(hq)
    review.close()
    return review


@pytest.mark.parametrize("log_ns", [None, 1_798_000_000_123_456_789])
def test_cockpit_columns_hold_the_rows_rr_log_writes(tmp_path, log_ns):
    steps = review_steps.synthetic_steps(61)  # 30.5 s at 0.5 s: a frame per second, one at close
    ours = _record(rv.ReviewRecording, tmp_path / "columns.rrd", steps, log_ns)
    ref = _record(RowByRowReview, tmp_path / "rows.rrd", steps, log_ns)
    assert ours.cockpit_updates == ref.cockpit_updates == 31
    fast, slow = _rows(tmp_path / "columns.rrd"), _rows(tmp_path / "rows.rrd")
    assert set(slow) == {f"/{e}" for e in rv.COCKPIT_ENTITIES}
    assert set(fast) == set(slow)
    for entity, rows in slow.items():
        assert len(rows) == 31, entity
        assert ("log_time" in rows[0]) == (log_ns is not None)
        assert fast[entity] == rows, entity
