"""Trajectory files: the suite's CSV format (SI, one row per sample), its loader and writer.

Format (``# ``-prefixed comment lines first, then a header row, then one row per sample):

======================  =========  ==============================================================
column                  unit       meaning
======================  =========  ==============================================================
t                       s          mission time since entry interface, strictly increasing
xi                      -          vehicle lengths flown, xi = (1/l) * integral V dt (Eq. 4.7)
altitude                m          geometric altitude above the spherical Earth
speed                   m/s        speed relative to the non-rotating Earth
flight_path_angle       rad        gamma, positive climbing
heading                 rad        azimuth of the velocity from north, positive east
latitude                rad
longitude               rad
alpha                   rad        angle of attack
bank                    rad        bank angle
mach                    -          Mach number
density                 kg/m^3     air density
dynamic_pressure        Pa         0.5 rho V^2
heat_rate               W/m^2      stagnation-point heat flux
load_factor             -          aerodynamic acceleration / g0
======================  =========  ==============================================================

The reference length l of xi is stated in a comment line ``# reference_length_m: <value>`` and in
the JSON sidecar that ``reentry-gms trajectory generate`` writes next to the CSV.
"""

from __future__ import annotations

import csv
import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from reentry_gms.errors import InputError
from reentry_gms.io import safe_paths

COLUMNS: tuple[str, ...] = (
    "t",
    "xi",
    "altitude",
    "speed",
    "flight_path_angle",
    "heading",
    "latitude",
    "longitude",
    "alpha",
    "bank",
    "mach",
    "density",
    "dynamic_pressure",
    "heat_rate",
    "load_factor",
)
#: optional columns (read and written when present): the plan's trim and flyability for the
#: vehicle it is analysed for (trajectory/path_following.py): elevon applied and needed [rad],
#: lift and drag residuals [m/s^2], flyable (1/0), unflyable_code (reason bits)
OPTIONAL_COLUMNS: tuple[str, ...] = (
    "elevon",
    "elevon_needed",
    "lift_residual",
    "drag_residual",
    "flyable",
    "unflyable_code",
)
UNITS: dict[str, str] = {
    "elevon": "rad",
    "elevon_needed": "rad",
    "lift_residual": "m/s^2",
    "drag_residual": "m/s^2",
    "flyable": "-",
    "unflyable_code": "-",
    "t": "s",
    "xi": "-",
    "altitude": "m",
    "speed": "m/s",
    "flight_path_angle": "rad",
    "heading": "rad",
    "latitude": "rad",
    "longitude": "rad",
    "alpha": "rad",
    "bank": "rad",
    "mach": "-",
    "density": "kg/m^3",
    "dynamic_pressure": "Pa",
    "heat_rate": "W/m^2",
    "load_factor": "-",
}

# Plausibility limits used by the loader (and the live analyzer's input checks); generous, they
# catch unit mistakes, not physics. Stated in docs/trajectory.md.
MAX_ALTITUDE_M = 200_000.0  # entry interface is 121.9 km; > 200 km means feet were written
MIN_ALTITUDE_M = -1000.0  # below the lowest land (Dead Sea shore, -430 m) with margin
MAX_SPEED_M_S = 12_000.0  # > escape speed: ft/s were written
MAX_ABS_ANGLE_RAD = {
    "flight_path_angle": math.pi / 2,
    "heading": 2 * math.pi,
    "latitude": math.pi / 2,
    "longitude": 2 * math.pi,
    "alpha": math.pi,
    "bank": math.pi,
}
# Speed of sound implied by speed / mach (rows with mach >= 1): USSA76 0-200 km spans
# 274-~600 m/s; speed in km/s gives ~0.3 m/s, in ft/s ~1000+ m/s.
SOUND_SPEED_RANGE_M_S = (150.0, 1000.0)
# Below this altitude no entry vehicle flies faster than this: altitude written in km (121.9 km
# read as 121.9 m) while the speed is in m/s. The Orbiter is at ~600 m/s at 20 km.
LOW_ALTITUDE_M, MAX_LOW_ALTITUDE_SPEED_M_S = 20_000.0, 2_500.0
# V sin(gamma) must agree with the altitude rate (3-DOF kinematics) within this ([m/s] plus a
# multiple of the altitude rate): a flight-path angle in degrees (-1.2 read as rad) misses by
# km/s; a trajectory that is merely not a solution of the dynamics (gamma off by 0.5 deg, as in
# tests/ros/test_predictor.py) passes.
GAMMA_RATE_TOLERANCE = (200.0, 4.0)
REFERENCE_LENGTH_RANGE_M = (1.0, 1000.0)  # GHAME 71.1 m, Orbiter 32.8 m
MAX_ROWS = 1_000_000  # samples per file (an entry at 100 Hz for 2 h 45 min); fail fast beyond
MAX_OTHER_LINES = 10_000  # comment, header and blank lines allowed on top of MAX_ROWS
MAX_FIELD_CHARS = 131_072  # the csv module's field limit (128 KiB); a line's limit too
# 1e6 rows of 15 repr() floats (at most 24 characters each) fit; refused from stat, unread
MAX_FILE_BYTES = 512 << 20
# Mission time: from entry interface (t = 0) to at most 10,000 s (an entry lasts under an hour;
# MAX_ROWS at 100 Hz spans 10,000 s; the player interpolates the whole window at rate_hz); a
# negative time or one beyond this is a shifted or rescaled column, not a trajectory to fly.
MAX_TIME_S = 10_000.0


class TrajectoryFileError(InputError):
    """A trajectory file is malformed. The message names the file, line and column."""

    def __init__(
        self, path: Path | str, message: str, line: int | None = None, column: str | None = None
    ):
        where = str(path)
        if line is not None:
            where += f":{line}"
        if column is not None:
            where += f" column '{column}'"
        super().__init__(f"{where}: {message}")
        self.path, self.line, self.column = Path(path), line, column


@dataclass
class Trajectory:
    """A sampled entry trajectory. Every array has one entry per sample; units as in COLUMNS."""

    data: dict[str, np.ndarray]
    reference_length: float  # [m] l of xi
    source: str = ""
    meta: dict[str, str] = field(default_factory=dict)

    def __getattr__(self, name: str) -> np.ndarray:
        data = self.__dict__.get("data")
        if data is not None and name in data:
            return data[name]
        raise AttributeError(name)

    def __len__(self) -> int:
        return len(self.data["t"])

    @property
    def duration(self) -> float:
        """[s] final minus initial mission time."""
        return float(self.data["t"][-1] - self.data["t"][0])

    def at(self, t: float | np.ndarray) -> dict[str, np.ndarray]:
        """All columns linearly interpolated at mission time(s) t [s], clipped to the file's span.

        Angles are interpolated as stored (the entry does not wrap heading or longitude)."""
        tt = np.clip(np.asarray(t, dtype=float), self.data["t"][0], self.data["t"][-1])
        return {k: np.interp(tt, self.data["t"], v) for k, v in self.data.items()}

    def digest(self) -> str:
        """SHA-256 of the samples (every column of COLUMNS as little-endian float64, in order)
        and the reference length: the same for this trajectory read from a file or received as
        a TrajectoryPlan (float64 both ways), different for any other."""
        h = hashlib.sha256()
        for name in COLUMNS:
            h.update(name.encode())
            h.update(np.ascontiguousarray(self.data[name], dtype="<f8").tobytes())
        h.update(np.float64(self.reference_length).astype("<f8").tobytes())
        return h.hexdigest()

    def window(self, t0: float, t1: float) -> Trajectory:
        """The samples with t0 <= t <= t1, as a new Trajectory."""
        m = (self.data["t"] >= t0) & (self.data["t"] <= t1)
        return Trajectory(
            {k: v[m] for k, v in self.data.items()},
            self.reference_length,
            self.source,
            dict(self.meta),
        )


def xi_from_speed(t: np.ndarray, speed: np.ndarray, reference_length: float) -> np.ndarray:
    """Vehicle lengths flown, xi = (1/l) * integral_0^t V dt (thesis Eq. 4.7), trapezoidal. [-]"""
    from scipy.integrate import cumulative_trapezoid

    return cumulative_trapezoid(speed, t, initial=0.0) / reference_length


def load_trajectory(path: Path | str) -> Trajectory:
    """Read and validate a trajectory CSV. Raises TrajectoryFileError naming file, line and column.

    Checked: every column in COLUMNS present; every value a finite number; t strictly increasing
    within [0, MAX_TIME_S]; speed and density >= 0; |gamma| <= 90 deg, |alpha|, |bank| <= 180
    deg; altitude and speed plausible in metres (a file written in feet is caught by the MAX_*
    limits).

    Bounded before memory grows: the file's size (MAX_FILE_BYTES, from stat), its line count
    (MAX_ROWS + MAX_OTHER_LINES, counted in binary chunks) and each line's length
    (MAX_FIELD_CHARS, read with a limit); rows are parsed one at a time into a preallocated array
    (no list of the file's text). UTF-8, with or without a byte-order mark."""
    path = Path(path)
    if not path.is_file():
        raise TrajectoryFileError(path, "no such file" if not path.exists() else "not a file")
    _check_size(path)
    n_lines = _check_line_count(path)
    meta: dict[str, str] = {}
    header: list[str] | None = None
    header_line = 0
    index: dict[str, int] = {}
    values = np.empty((0, 0))  # at most one row per line, a column per header name read
    line_numbers = np.empty(n_lines + 1, dtype=np.int64)
    n = 0
    lineno = 0
    try:
        with path.open(encoding="utf-8-sig", newline="") as f:
            while raw := f.readline(MAX_FIELD_CHARS + 1):
                lineno += 1
                if len(raw) > MAX_FIELD_CHARS and not raw.endswith("\n"):
                    raise TrajectoryFileError(
                        path, f"line longer than {MAX_FIELD_CHARS} characters", lineno
                    )
                s = raw.strip()
                if not s:
                    continue
                if s.startswith("#"):
                    key, sep, value = s.lstrip("# ").partition(":")
                    if sep:
                        meta[key.strip()] = value.strip()
                    continue
                cells = next(csv.reader([s]))
                if header is None:
                    header, header_line = [c.strip() for c in cells], lineno
                    index = _column_index(path, header, header_line)
                    values = np.empty((n_lines + 1, len(index)))
                    continue
                if n >= MAX_ROWS:
                    raise TrajectoryFileError(path, f"more than {MAX_ROWS} samples", lineno)
                values[n] = _parse_row(path, cells, len(header), index, lineno)
                line_numbers[n] = lineno
                n += 1
    except UnicodeDecodeError as exc:
        raise TrajectoryFileError(path, f"not a text CSV file ({exc.reason})") from None
    except csv.Error as exc:
        raise TrajectoryFileError(
            path,
            f"not a CSV row ({exc}; a field may have at most {MAX_FIELD_CHARS} characters)",
            lineno,
        ) from None
    except OSError as exc:
        raise TrajectoryFileError(path, f"cannot read: {exc.strerror or exc}") from None
    if header is None:
        raise TrajectoryFileError(path, "empty file: no header row")
    if n < 2:
        raise TrajectoryFileError(path, f"needs at least 2 samples, found {n}")
    data = {name: values[:n, c].copy() for c, name in enumerate(index)}
    _validate(path, data, line_numbers[:n].tolist())
    if "reference_length_m" in meta:
        try:
            ref = float(meta["reference_length_m"])
        except ValueError:
            raise TrajectoryFileError(
                path, "reference_length_m is not a number", header_line
            ) from None
    else:
        # xi and V determine l: l = integral V dt / xi at the end.
        ref = (
            float(np.trapezoid(data["speed"], data["t"]) / data["xi"][-1])
            if data["xi"][-1] > 0
            else 1.0
        )
    check_reference_length(path, ref, header_line)
    return Trajectory(data, ref, source=str(path), meta=meta)


def _column_index(path: Path, header: list[str], line: int) -> dict[str, int]:
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise TrajectoryFileError(path, f"missing column(s) {', '.join(missing)}", line, missing[0])
    present = COLUMNS + tuple(c for c in OPTIONAL_COLUMNS if c in header)
    return {name: header.index(name) for name in present}


def _parse_row(
    path: Path, cells: list[str], n_header: int, index: dict[str, int], lineno: int
) -> list[float]:
    if len(cells) != n_header:
        raise TrajectoryFileError(path, f"{len(cells)} fields, header has {n_header}", lineno)
    row = []
    for name in index:  # COLUMNS, then the optional columns present
        text = cells[index[name]].strip()
        try:
            v = float(text)
        except ValueError:
            raise TrajectoryFileError(path, f"not a number: {text!r}", lineno, name) from None
        if not math.isfinite(v):
            raise TrajectoryFileError(path, f"not a finite number: {text!r}", lineno, name)
        row.append(v)
    return row


def _check_size(path: Path) -> None:
    """Refuse a file larger than MAX_FILE_BYTES from its size alone (a sparse 2 GiB file costs
    nothing to refuse)."""
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise TrajectoryFileError(path, f"cannot read: {exc.strerror or exc}") from None
    if size > MAX_FILE_BYTES:
        raise TrajectoryFileError(
            path, f"{size} bytes: larger than {MAX_FILE_BYTES} bytes (at most {MAX_ROWS} samples)"
        )


def _check_line_count(path: Path) -> int:
    """The number of lines; fail fast on a runaway file: count lines in binary chunks (a 10M-row
    file in about a second) before anything is parsed."""
    limit = MAX_ROWS + MAX_OTHER_LINES
    lines = 0
    try:
        with path.open("rb") as f:
            while chunk := f.read(1 << 20):
                lines += chunk.count(b"\n")
                if lines > limit:
                    raise TrajectoryFileError(
                        path, f"more than {limit} lines: at most {MAX_ROWS} samples"
                    )
    except OSError as exc:
        raise TrajectoryFileError(path, f"cannot read: {exc.strerror or exc}") from None
    return lines


def check_play_window(
    t_first: float, t_last: float, start: float, end: float
) -> tuple[float, float]:
    """The mission times [s] to play from a trajectory spanning t_first..t_last: ``start``
    (below t_first: t_first) to ``end`` (-1 or beyond t_last: t_last). InputError naming the
    parameter for a start that is not finite, negative or beyond t_last, an end that is not
    finite or before the start (either would play nothing, or one state, without a word)."""
    if not (math.isfinite(start) and 0.0 <= start <= t_last):
        raise InputError(
            f"parameter start_time {start}: must be a mission time in [0, {t_last:g}] s "
            f"(the trajectory spans {t_first:g}..{t_last:g} s)"
        )
    begin = max(start, t_first)
    if end == -1.0:
        return begin, t_last
    if not (math.isfinite(end) and end >= begin):
        raise InputError(
            f"parameter end_time {end}: must be -1 (the end) or a mission time >= the start "
            f"{begin:g} s"
        )
    return begin, min(end, t_last)


def check_reference_length(where: Path | str, ref: float, line: int | None = None) -> None:
    """TrajectoryFileError unless ref [m] is finite and within REFERENCE_LENGTH_RANGE_M."""
    lo, hi = REFERENCE_LENGTH_RANGE_M
    if not (math.isfinite(ref) and lo <= ref <= hi):
        raise TrajectoryFileError(
            where, f"reference_length_m {ref} outside [{lo:g}, {hi:g}] m", line
        )


def check_trajectory(where: Path | str, data: dict[str, np.ndarray], reference_length: float):
    """The loader's checks on arrays that did not come from a file (e.g. a received plan): every
    column present, equal lengths, 2..MAX_ROWS samples, finite, plausible. Raises
    TrajectoryFileError naming ``where``, the row (1-based, as ``line``) and the column."""
    missing = [c for c in COLUMNS if c not in data]
    if missing:
        raise TrajectoryFileError(where, f"missing column(s) {', '.join(missing)}")
    n = len(data["t"])
    for c in COLUMNS:
        if len(data[c]) != n:
            raise TrajectoryFileError(where, f"{len(data[c])} samples, t has {n}", column=c)
    if not 2 <= n <= MAX_ROWS:
        raise TrajectoryFileError(where, f"{n} samples, needs 2..{MAX_ROWS}")
    arrays = {c: np.asarray(data[c], dtype=float) for c in COLUMNS}
    for c, a in arrays.items():
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise TrajectoryFileError(where, f"not finite: {a[bad[0]]}", int(bad[0]) + 1, c)
    _validate(where, arrays, list(range(1, n + 1)))
    check_reference_length(where, float(reference_length))


def _validate(path: Path | str, data: dict[str, np.ndarray], lines: list[int]) -> None:
    def first_bad(mask: np.ndarray, column: str, message: str) -> None:
        bad = np.flatnonzero(mask)
        if bad.size:
            i = int(bad[0])
            raise TrajectoryFileError(path, message.format(v=data[column][i]), lines[i], column)

    first_bad(
        data["t"] < 0, "t", "time {v} s is negative (mission time starts at entry interface, 0)"
    )
    first_bad(
        data["t"] > MAX_TIME_S,
        "t",
        f"time {{v}} s is beyond {MAX_TIME_S:g} s (times in ms or rescaled?)",
    )
    dt = np.diff(data["t"])
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise TrajectoryFileError(
            path, f"time not increasing ({data['t'][i - 1]} then {data['t'][i]})", lines[i], "t"
        )
    first_bad(data["speed"] < 0, "speed", "negative speed {v}")
    first_bad(
        data["speed"] > MAX_SPEED_M_S,
        "speed",
        "speed {v} m/s is implausible (ft/s written as m/s?)",
    )
    first_bad(data["density"] < 0, "density", "negative density {v}")
    first_bad(data["mach"] < 0, "mach", "negative Mach number {v}")
    first_bad(
        data["altitude"] > MAX_ALTITUDE_M,
        "altitude",
        "altitude {v} m is implausible (feet written as metres?)",
    )
    first_bad(
        data["altitude"] < MIN_ALTITUDE_M, "altitude", "altitude {v} m is below the Earth's surface"
    )
    for column, limit in MAX_ABS_ANGLE_RAD.items():
        first_bad(
            np.abs(data[column]) > limit + 1e-9,
            column,
            f"|{column}| = {{v}} rad exceeds {math.degrees(limit):.0f} deg "
            "(degrees written as radians?)",
        )
    _check_units(path, data, lines, first_bad)


def _check_units(path, data, lines, first_bad) -> None:
    """Cross-checks between columns that catch a column in the wrong unit (limits above)."""
    mach, speed = data["mach"], data["speed"]
    with np.errstate(divide="ignore", invalid="ignore"):
        sound = np.where(mach >= 1.0, speed / mach, np.nan)
    lo, hi = SOUND_SPEED_RANGE_M_S
    first_bad(
        (sound < lo) | (sound > hi),
        "speed",
        f"speed {{v}} m/s over the Mach number is outside {lo:g}..{hi:g} m/s, the speed of sound "
        "(speed in km/s or ft/s?)",
    )
    first_bad(
        (data["altitude"] < LOW_ALTITUDE_M) & (speed > MAX_LOW_ALTITUDE_SPEED_M_S),
        "altitude",
        f"altitude {{v}} m with a speed above {MAX_LOW_ALTITUDE_SPEED_M_S:g} m/s (altitude in km?)",
    )
    if data["t"].size >= 3:
        rate = np.gradient(data["altitude"], data["t"])
        climb = speed * np.sin(data["flight_path_angle"])
        tol_abs, tol_rel = GAMMA_RATE_TOLERANCE
        off = np.abs(rate - climb) > tol_abs + tol_rel * np.abs(rate)
        i = np.flatnonzero(off)
        if i.size:
            k = int(i[0])
            raise TrajectoryFileError(
                path,
                f"flight_path_angle {data['flight_path_angle'][k]} rad: V sin(gamma) = "
                f"{climb[k]:.1f} m/s but the altitude rate is {rate[k]:.1f} m/s "
                "(degrees written as radians?)",
                lines[k],
                "flight_path_angle",
            )


def save_trajectory(
    traj: Trajectory,
    path: Path | str,
    comments: dict[str, str] | None = None,
    significant_digits: int | None = None,
) -> Path:
    """Write a trajectory CSV with the documented header and a reference_length_m comment.

    significant_digits: None writes repr() floats (exact round trip); an integer n writes
    n significant digits (smaller files, e.g. the embedded default uses 10)."""
    path = Path(path)
    meta = {
        "format": "reentry-gms trajectory v1 (SI)",
        "reference_length_m": repr(traj.reference_length),
    }
    meta.update(comments or {})
    names = COLUMNS + tuple(c for c in OPTIONAL_COLUMNS if c in traj.data)
    meta["units"] = " ".join(f"{c}[{UNITS[c]}]" for c in names)
    cols = np.column_stack([traj.data[c] for c in names])
    with safe_paths.open_output(path, "w", newline="") as f:
        for k, v in meta.items():
            f.write(f"# {k}: {v}\n")
        f.write(",".join(names) + "\n")
        for row in cols:
            if significant_digits is None:
                f.write(",".join(repr(float(x)) for x in row) + "\n")
            else:
                f.write(",".join(f"{float(x):.{significant_digits}g}" for x in row) + "\n")
    return path


def sidecar_path(csv_path: Path | str) -> Path:
    """The JSON sidecar next to a trajectory CSV: same name, suffix .json."""
    return Path(csv_path).with_suffix(".json")


def save_sidecar(csv_path: Path | str, info: dict) -> Path:
    """Write the JSON sidecar of a trajectory CSV (problem, solver statistics, reference length)."""
    import json

    return safe_paths.write_text(
        sidecar_path(csv_path), json.dumps(info, indent=2, sort_keys=False) + "\n"
    )


def load_sidecar(csv_path: Path | str) -> dict | None:
    """The JSON sidecar of a trajectory CSV as a dict, or None if there is none."""
    import json

    path = sidecar_path(csv_path)
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise TrajectoryFileError(path, f"not valid JSON ({exc.msg})", exc.lineno) from None


def resolve_trajectory(name_or_path: Path | str) -> Path:
    """A trajectory CSV by path, or by name: config/trajectories/<name>.csv (e.g.
    ``ghame_orbiter049``); '' is the advisory's default (paths.ADVISORY_TRAJECTORY).
    TrajectoryFileError (listing the shipped names) if neither exists."""
    from reentry_gms.paths import advisory_trajectory, config_dir

    if name_or_path == "":
        return advisory_trajectory()
    path = Path(name_or_path)
    if path.exists() or path.suffix == ".csv" or len(path.parts) > 1:
        return path
    folder = config_dir() / "trajectories"
    candidate = folder / f"{name_or_path}.csv"
    if candidate.is_file():
        return candidate
    known = ", ".join(sorted(p.stem for p in folder.glob("*.csv"))) or "none"
    raise TrajectoryFileError(path, f"no such file or shipped trajectory (known: {known})")
