"""A finished .rrd read back with Rerun's own reader, for tests that check what a review holds
(not how it was logged: rows sent as columns and rows logged one by one read back the same)."""

from __future__ import annotations

from pathlib import Path

from rerun.chunk import RrdReader


def latest_per_time(path: str | Path, entity: str, component: str) -> dict[float, list]:
    """Per mission time [s], the value of ``component`` (e.g. "TextDocument:text") at
    ``entity`` (e.g. "/cockpit/readout") in the file: the dataframe view, one row per instant."""
    store = RrdReader(str(path)).stream().collect()
    table = store.reader(index="mission_time", contents=entity).to_arrow_table()
    times = [d.total_seconds() for d in table["mission_time"].to_pylist()]
    return dict(zip(times, table[f"{entity}:{component}"].to_pylist(), strict=True))


def text_log(path: str | Path, entity: str = "/advisory") -> list[tuple[float, str, str]]:
    """Every TextLog entry at ``entity`` as (mission time [s], text, level), in time order
    (each entry: the dataframe view would keep one per instant)."""
    out = []
    for ch in RrdReader(str(path)).stream():
        if ch.entity_path != entity:
            continue
        batch = ch.to_record_batch()
        if "TextLog:text" not in batch.schema.names:
            continue
        times = [d.total_seconds() for d in batch.column("mission_time").to_pylist()]
        texts = batch.column("TextLog:text").to_pylist()
        levels = batch.column("TextLog:level").to_pylist()
        out += [(t, x[0], lv[0]) for t, x, lv in zip(times, texts, levels, strict=True)]
    return sorted(out, key=lambda e: e[0])
