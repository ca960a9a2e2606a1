"""Unit mistakes and oversized or unreadable trajectory files
are one line naming file, row and column, exit 2 (through `reentry-gms trajectory check`)."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from reentry_gms.cli import main
from reentry_gms.io import trajectory_file as tf
from reentry_gms.io.trajectory_file import TrajectoryFileError, load_trajectory, save_trajectory
from reentry_gms.paths import default_trajectory


@pytest.fixture(scope="module")
def default():
    return load_trajectory(default_trajectory())


def _write(tmp_path, traj, edit, name="edited.csv"):
    data = {k: v.copy() for k, v in traj.data.items()}
    ref = edit(data)
    out = tf.Trajectory(data, traj.reference_length if ref is None else ref)
    return save_trajectory(out, tmp_path / name)


def _exit2(path, capsys, *words):
    assert main(["trajectory", "check", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err, err
    for w in words:
        assert w in err, err
    return err


def _scale(column, factor, until=None):
    def edit(d):
        sel = slice(None) if until is None else d["t"] <= until
        d[column][sel] = d[column][sel] * factor

    return edit


UNIT_MISTAKES = [
    ("speed in km/s", _scale("speed", 1e-3), "speed", "km/s"),
    ("altitude in km", _scale("altitude", 1e-3), "altitude", "km"),
    ("heading in degrees", _scale("heading", 180 / math.pi), "heading", "degrees"),
    ("latitude in degrees", _scale("latitude", 180 / math.pi), "latitude", "degrees"),
    ("longitude in degrees", _scale("longitude", 180 / math.pi), "longitude", "degrees"),
    (
        "flight-path angle in degrees over the first 1800 s",
        _scale("flight_path_angle", 180 / math.pi, until=1800.0),
        "flight_path_angle",
        "degrees",
    ),
]


@pytest.mark.parametrize(
    "label,edit,column,words", UNIT_MISTAKES, ids=[u[0] for u in UNIT_MISTAKES]
)
def test_unit_mistakes_are_caught_naming_row_and_column(
    tmp_path, capsys, default, label, edit, column, words
):
    path = _write(tmp_path, default, edit)
    with pytest.raises(TrajectoryFileError) as err:
        load_trajectory(path)
    assert err.value.column == column and err.value.line is not None
    _exit2(path, capsys, f"column '{column}'", words)


@pytest.mark.parametrize("ref", [math.inf, 1e6, 0.0711])
def test_implausible_reference_length(tmp_path, capsys, default, ref):
    path = _write(tmp_path, default, lambda d: ref)
    _exit2(path, capsys, "reference_length_m")


def test_field_over_128_kib(tmp_path, capsys):
    text = default_trajectory().read_text().splitlines()
    h = next(i for i, s in enumerate(text) if s.startswith("t,"))
    text[h + 5] = text[h + 5] + "," + '"' + "9" * (tf.MAX_FIELD_CHARS + 10) + '"'
    path = tmp_path / "bigfield.csv"
    path.write_text("\n".join(text) + "\n")
    _exit2(path, capsys, f":{h + 6}", str(tf.MAX_FIELD_CHARS))


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads a mode-000 file")
def test_unreadable_file(tmp_path, capsys):
    path = tmp_path / "secret.csv"
    path.write_text(default_trajectory().read_text())
    path.chmod(0)
    _exit2(path, capsys, "cannot read")


def test_directory_and_binary_file(tmp_path, capsys):
    _exit2(tmp_path, capsys, "not a file")
    binary = tmp_path / "binary.csv"
    binary.write_bytes(bytes(range(256)) * 64)
    _exit2(binary, capsys)


def test_too_many_rows_fail_fast_with_the_limit(tmp_path, capsys, monkeypatch):
    """The row bound (MAX_ROWS, 1e6): a line count in binary chunks refuses a runaway file before
    anything is parsed (the 10M-row file of the finding ran 84 s into a MemoryError); the parse
    loop stops at the bound too. Shown with the bounds lowered so the test writes a small file;
    the message states the limit."""
    monkeypatch.setattr(tf, "MAX_ROWS", 1000)
    monkeypatch.setattr(tf, "MAX_OTHER_LINES", 10)
    t = np.arange(1500.0)
    rows = "\n".join(f"{x},0,100000,7000,0,0,0,0,0.5,0,20,1e-5,1,1,1" for x in t)
    path = tmp_path / "long.csv"
    path.write_text(",".join(tf.COLUMNS) + "\n" + rows + "\n")
    _exit2(path, capsys, "more than 1010 lines", "at most 1000 samples")
    monkeypatch.setattr(tf, "MAX_OTHER_LINES", 1000)  # the count passes: the parse loop stops
    _exit2(path, capsys, "more than 1000 samples", ":1002")


@pytest.mark.parametrize(
    "label,content,words",
    [
        ("5000-deep", ("[" * 5000 + "]" * 5000).encode(), "nested deeper than 32"),
        ("binary", bytes(range(256)) * 16, "not UTF-8"),
        ("5 MiB", b"# pad\n" * 900_000, "larger than"),
        ("bad YAML", b"name: [1, 2\n", "not valid YAML"),
    ],
)
def test_hostile_problem_yaml_is_one_line_exit_2(tmp_path, capsys, label, content, words):
    """A problem YAML for `reentry-gms trajectory generate` (before: a
    RecursionError or UnicodeDecodeError traceback, exit 1)."""
    path = tmp_path / "problem.yaml"
    path.write_bytes(content)
    assert main(["trajectory", "generate", str(path), "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and words in err, err
    assert not (tmp_path / "o.csv").exists()


def _shift_t(offset=0.0, factor=1.0):
    def edit(d):
        d["t"] = d["t"] * factor + offset

    return edit


@pytest.mark.parametrize(
    "label,edit,words",
    [
        ("shifted by -5000 s", _shift_t(offset=-5000.0), ["column 't'", "negative"]),
        ("times x1e15", _shift_t(factor=1e15), ["column 't'", "beyond 10000 s"]),
    ],
)
def test_times_the_suite_cannot_fly_are_refused_naming_the_row(
    tmp_path, capsys, default, label, edit, words
):
    """These passed `check` ("OK"), then the shifted file's negative
    /clock killed the nodes and the rescaled one failed the player in np.arange."""
    path = _write(tmp_path, default, edit)
    with pytest.raises(TrajectoryFileError) as err:
        load_trajectory(path)
    assert err.value.column == "t" and err.value.line is not None
    row = err.value.line
    _exit2(path, capsys, f":{row} ", *words)


def test_trajectory_player_refuses_a_negative_time_file_exit_2(tmp_path, default, domain_id):
    """The loader the player uses is the same: one error line, exit 2, no /clock published."""
    from tests.ros.harness import NodeProcess

    path = _write(tmp_path, default, _shift_t(offset=-5000.0))
    p = NodeProcess("trajectory_player", "-p", f"trajectory_file:={path}", domain_id=domain_id)
    assert p.wait(timeout=120) == 2, p.output
    errors = [line for line in p.lines if "error" in line.lower()]
    assert len(errors) == 1 and "negative" in errors[0] and "Traceback" not in p.output, p.output


def test_sparse_2_gib_file_is_refused_before_memory_grows(tmp_path, capsys):
    """`truncate -s 2G x.csv; reentry-gms trajectory check x.csv` peaked at
    4.3 GB (one 2 GiB "line" of NUL bytes). Now refused from its size (MAX_FILE_BYTES): Python
    allocations during the check stay under 1 MiB and it takes well under a second."""
    import time
    import tracemalloc

    path = tmp_path / "x.csv"
    with path.open("wb") as f:
        f.truncate(2 << 30)  # sparse: no disk used
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        err = _exit2(path, capsys, f"larger than {tf.MAX_FILE_BYTES} bytes")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    elapsed = time.perf_counter() - t0
    print(f"2 GiB sparse file: refused in {elapsed:.3f} s, peak Python allocation {peak} B: {err}")
    assert peak < 1 << 20 and elapsed < 1.0


def test_a_line_without_end_is_read_with_a_limit(tmp_path, capsys, monkeypatch):
    """Under the size limit, a file of one endless line (no newline) is read at most
    MAX_FIELD_CHARS + 1 characters at a time: refused at line 1; Python allocations stay under
    4 MiB for the 32 MiB line (reading it whole would take 32 MiB and more)."""
    import tracemalloc

    monkeypatch.setattr(tf, "MAX_FILE_BYTES", 64 << 20)
    path = tmp_path / "one_line.csv"
    path.write_bytes(b"t," + b"9" * (32 << 20))
    tracemalloc.start()
    try:
        _exit2(path, capsys, ":1:", f"longer than {tf.MAX_FIELD_CHARS}")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 4 << 20, peak


def test_utf8_byte_order_mark_is_accepted(tmp_path, capsys, default):
    """A UTF-8 BOM (a spreadsheet's export) gave "missing column(s) t, xi,
    ..."; it is accepted and the file reads exactly as without it."""
    plain = save_trajectory(default, tmp_path / "plain.csv")
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    assert main(["trajectory", "check", str(bom)]) == 0, capsys.readouterr().err
    a, b = load_trajectory(plain), load_trajectory(bom)
    assert a.digest() == b.digest()
    # A BOM in front of a header line (no comments): the first column is still "t".
    text = plain.read_text().splitlines()
    h = next(i for i, s in enumerate(text) if s.startswith("t,"))
    bare = tmp_path / "bare_bom.csv"
    bare.write_bytes(b"\xef\xbb\xbf" + "\n".join(text[h:]).encode() + b"\n")
    assert load_trajectory(bare).digest() == load_trajectory(bare).digest()
    assert np.array_equal(load_trajectory(bare).t, a.t)
