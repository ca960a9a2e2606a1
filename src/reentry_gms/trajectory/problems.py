"""Entry optimal-control problems from ``config/trajectories/*.yaml``: schema, units, validation.

A dimensional value is written as ``"<number> <unit>"`` (e.g. ``"400000 ft"``, ``"-1 deg"``) and
converted to SI here, once, with the constants of ``units.py``; a bare number is accepted only
for dimensionless values. A bound is ``[lo, hi]``; a fixed value is a single quantity.
Every error (unknown key, missing required key, wrong unit, out-of-range value) raises
:class:`ProblemFileError` naming the file and the dotted key.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from reentry_gms.errors import InputError
from reentry_gms.io.yaml_file import YamlFileError, read_yaml
from reentry_gms.paths import config_dir
from reentry_gms.units import BTU_PER_FT2_S, DEG, FT, LBM, NMI

# unit -> (factor to SI, dimension)
UNITS: dict[str, tuple[float, str]] = {
    "m": (1.0, "length"),
    "km": (1000.0, "length"),
    "ft": (FT, "length"),
    "nmi": (NMI, "length"),
    "s": (1.0, "time"),
    "m/s": (1.0, "speed"),
    "ft/s": (FT, "speed"),
    "rad": (1.0, "angle"),
    "deg": (DEG, "angle"),
    "rad/s": (1.0, "angular_rate"),
    "deg/s": (DEG, "angular_rate"),
    "kg": (1.0, "mass"),
    "lb": (LBM, "mass"),
    "m^2": (1.0, "area"),
    "ft^2": (FT**2, "area"),
    "W/m^2": (1.0, "heat_flux"),
    "BTU/ft^2/s": (BTU_PER_FT2_S, "heat_flux"),
    "g": (1.0, "load_factor"),
}
STATES = ("altitude", "longitude", "latitude", "speed", "flight_path_angle", "heading")
STATE_DIMENSION = {
    "altitude": "length",
    "longitude": "angle",
    "latitude": "angle",
    "speed": "speed",
    "flight_path_angle": "angle",
    "heading": "angle",
}
OBJECTIVES = ("min_heat_load", "max_final_latitude")
#: the 3-DOF's vehicle models: Betts' Orbiter (orbiter_aero.py), GHAME (ghame_point_mass.py)
VEHICLE_MODELS = ("orbiter_betts", "ghame_trimmed")
ATMOSPHERES = ("ussa76", "betts_exponential")


class ProblemFileError(InputError):
    """A problem YAML is invalid. The message names the file and the key."""

    def __init__(self, path: Path | str, key: str | None, message: str):
        where = str(path) + (f": key '{key}'" if key else "")
        super().__init__(f"{where}: {message}")
        self.path, self.key = Path(path), key


Bounds = tuple[float, float]


@dataclass(frozen=True)
class ControlSpec:
    """Controls alpha, bank are states; their rates [rad/s] are the NLP controls (piecewise
    constant per mesh interval), so alpha(t), bank(t) are continuous and piecewise linear."""

    alpha: Bounds  # [rad]
    bank: Bounds  # [rad]
    alpha_rate_max: float  # [rad/s], math.inf = unbounded
    bank_rate_max: float  # [rad/s]
    rate_penalty: float  # [-] weight of integral((alpha'/ref)^2 + (bank'/ref)^2) dt / tf
    rate_reference: float  # [rad/s]


@dataclass(frozen=True)
class EntryProblem:
    """One entry optimal-control problem, SI throughout."""

    name: str
    description: str
    path: Path
    mass: float  # [kg]
    reference_area: float  # [m^2]
    atmosphere: str
    objective: str
    initial: dict[str, Bounds]  # state -> bounds at t0 = 0 (lo == hi: fixed)
    final: dict[str, Bounds]  # state (or downrange/crossrange [m]) -> bounds at tf
    state_bounds: dict[str, Bounds]
    final_time: Bounds  # [s]
    controls: ControlSpec
    load_factor_max: float | None  # [-] (g)
    heat_rate_max: float | None  # [W/m^2]
    mesh_intervals: int
    mesh_degree: int
    guess_final_time: float  # [s]
    guess_final: dict[str, float]
    guess_alpha: Bounds  # (start, end) [rad], linear in time
    guess_bank: Bounds
    output_dt: float  # [s]
    reference_length: float  # [m] l of xi
    objective_scale: float
    ipopt: dict[str, Any] = field(default_factory=dict)
    vehicle_model: str = "orbiter_betts"
    elevon_margin: float = 0.0  # [rad] GHAME: plan the trim this far inside the elevon limits
    mesh_warm_start: int = (
        0  # intervals of a first, coarser solve that warm-starts this one (0: none)
    )


# ----------------------------------------------------------------------------- parsing helpers
_QTY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S*)\s*$")


class _Reader:
    def __init__(self, path: Path, doc: dict):
        self.path = path
        self.doc = doc

    def fail(self, key: str | None, message: str) -> ProblemFileError:
        return ProblemFileError(self.path, key, message)

    def section(
        self, parent: dict, key: str, prefix: str, allowed: set[str], required=True
    ) -> dict:
        full = f"{prefix}{key}"
        if key not in parent:
            if required:
                raise self.fail(full, "missing required key")
            return {}
        value = parent[key]
        if not isinstance(value, dict):
            raise self.fail(full, f"must be a mapping, got {type(value).__name__}")
        unknown = sorted(set(value) - allowed)
        if unknown:
            raise self.fail(
                f"{full}.{unknown[0]}", f"unknown key (allowed: {', '.join(sorted(allowed))})"
            )
        return value

    def quantity(self, value: Any, key: str, dimension: str) -> float:
        if isinstance(value, bool):
            raise self.fail(key, f"expected a {dimension} quantity, got {value!r}")
        if isinstance(value, int | float):
            if dimension in ("dimensionless", "load_factor"):
                return float(value)
            raise self.fail(
                key, f"{value!r} has no unit; write it as '<number> <unit>' ({dimension})"
            )
        if not isinstance(value, str):
            raise self.fail(key, f"expected a {dimension} quantity, got {value!r}")
        m = _QTY.match(value)
        if not m:
            raise self.fail(key, f"cannot read {value!r} as '<number> <unit>'")
        number, unit = float(m.group(1)), m.group(2)
        if not unit:
            if dimension in ("dimensionless", "load_factor"):
                return number
            raise self.fail(key, f"{value!r} has no unit ({dimension})")
        if unit not in UNITS:
            raise self.fail(key, f"unknown unit {unit!r} (known: {', '.join(UNITS)})")
        factor, dim = UNITS[unit]
        if dim != dimension:
            raise self.fail(key, f"unit {unit!r} is a {dim}, expected a {dimension}")
        return number * factor

    def bounds(self, value: Any, key: str, dimension: str, allow_scalar=True) -> Bounds:
        if isinstance(value, list):
            if len(value) != 2:
                raise self.fail(key, f"a bound is [lo, hi], got {value!r}")
            lo, hi = (self.quantity(v, key, dimension) for v in value)
            if not lo <= hi:
                raise self.fail(key, f"lower bound {value[0]!r} exceeds upper bound {value[1]!r}")
            return lo, hi
        if not allow_scalar:
            raise self.fail(key, f"expected [lo, hi], got {value!r}")
        v = self.quantity(value, key, dimension)
        return v, v

    def number(
        self, parent: dict, key: str, full: str, lo: float, hi: float, default=None, integer=False
    ) -> float:
        if key not in parent:
            if default is None:
                raise self.fail(full, "missing required key")
            return default
        v = parent[key]
        if (
            isinstance(v, bool)
            or not isinstance(v, int | float)
            or (integer and not isinstance(v, int))
        ):
            raise self.fail(full, f"expected {'an integer' if integer else 'a number'}, got {v!r}")
        if not (lo <= v <= hi) or not math.isfinite(v):
            raise self.fail(full, f"value {v!r} out of range [{lo}, {hi}]")
        return v


def _check_range(r: _Reader, key: str, b: Bounds, lo: float, hi: float, unit: str, factor: float):
    if b[0] < lo or b[1] > hi:
        raise r.fail(key, f"value out of range [{lo / factor:g}, {hi / factor:g}] {unit}")


# Physical range of each state (checks for typos and unit mix-ups, not physics)
STATE_RANGE = {
    "altitude": (-1000.0, 1_000_000.0, "m", 1.0),
    "longitude": (-2 * math.pi, 2 * math.pi, "deg", DEG),
    "latitude": (-math.pi / 2, math.pi / 2, "deg", DEG),
    "speed": (0.0, 12_000.0, "m/s", 1.0),
    "flight_path_angle": (-math.pi / 2, math.pi / 2, "deg", DEG),
    "heading": (-2 * math.pi, 2 * math.pi, "deg", DEG),
}


def load_problem(name_or_path: str | Path) -> EntryProblem:
    """Load a problem by name (config/trajectories/<name>.yaml) or path; ProblemFileError if bad."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        candidate = config_dir() / "trajectories" / f"{name_or_path}.yaml"
        if not candidate.is_file():
            known = ", ".join(list_problems()) or "none"
            raise ProblemFileError(
                candidate, None, f"no such problem {str(name_or_path)!r} (known: {known})"
            )
        path = candidate
    if not path.is_file():
        raise ProblemFileError(path, None, "no such file")
    try:
        doc = read_yaml(path)
    except YamlFileError as exc:
        raise ProblemFileError(path, None, exc.problem) from None
    if not isinstance(doc, dict):
        raise ProblemFileError(path, None, "top level must be a mapping")
    r = _Reader(path, doc)
    top = {
        "name",
        "description",
        "vehicle",
        "atmosphere",
        "objective",
        "initial",
        "final",
        "bounds",
        "controls",
        "path_constraints",
        "mesh",
        "guess",
        "output",
        "ipopt",
        "objective_scale",
    }
    unknown = sorted(set(doc) - top)
    if unknown:
        raise r.fail(unknown[0], f"unknown key (allowed: {', '.join(sorted(top))})")
    for key in ("name", "atmosphere", "objective"):
        if key not in doc:
            raise r.fail(key, "missing required key")
    name = str(doc["name"])
    if doc["atmosphere"] not in ATMOSPHERES:
        raise r.fail("atmosphere", f"{doc['atmosphere']!r} is not one of {', '.join(ATMOSPHERES)}")
    if doc["objective"] not in OBJECTIVES:
        raise r.fail("objective", f"{doc['objective']!r} is not one of {', '.join(OBJECTIVES)}")

    veh = r.section(doc, "vehicle", "", {"model", "mass", "reference_area"})
    for k in ("mass", "reference_area"):
        if k not in veh:
            raise r.fail(f"vehicle.{k}", "missing required key")
    model = str(veh.get("model", "orbiter_betts"))
    if model not in VEHICLE_MODELS:
        raise r.fail("vehicle.model", f"{model!r} is not one of {', '.join(VEHICLE_MODELS)}")
    mass = r.quantity(veh["mass"], "vehicle.mass", "mass")
    area = r.quantity(veh["reference_area"], "vehicle.reference_area", "area")
    if not mass > 0:
        raise r.fail("vehicle.mass", "must be > 0")
    if not area > 0:
        raise r.fail("vehicle.reference_area", "must be > 0")
    if model == "ghame_trimmed":  # mass and area are the vehicle file's: the YAML must agree
        from reentry_gms.stability.vehicle import load_vehicle

        gv = load_vehicle()
        checks = (("mass", mass, gv.mass), ("reference_area", area, gv.reference_area))
        for k, given, actual in checks:
            if abs(given - actual) > 1e-6 * actual:
                raise r.fail(
                    f"vehicle.{k}", f"{given:g} (SI) is not the GHAME vehicle file's {actual:g}"
                )

    ini = r.section(doc, "initial", "", set(STATES))
    initial: dict[str, Bounds] = {}
    for s in STATES:
        if s not in ini:
            raise r.fail(f"initial.{s}", "missing required key (every initial state must be given)")
        b = r.bounds(ini[s], f"initial.{s}", STATE_DIMENSION[s])
        _check_range(r, f"initial.{s}", b, *STATE_RANGE[s])
        initial[s] = b
    if not initial["speed"][0] > 0:
        raise r.fail("initial.speed", "must be > 0")

    fin = r.section(doc, "final", "", set(STATES) | {"downrange", "crossrange"})
    final: dict[str, Bounds] = {}
    for s, v in fin.items():
        dim = "length" if s in ("downrange", "crossrange") else STATE_DIMENSION[s]
        b = r.bounds(v, f"final.{s}", dim)
        if s in STATE_RANGE:
            _check_range(r, f"final.{s}", b, *STATE_RANGE[s])
        elif abs(b[0]) > 20_000e3 or abs(b[1]) > 20_000e3:
            raise r.fail(f"final.{s}", "value out of range [-10800, 10800] nmi")
        final[s] = b

    bnd = r.section(doc, "bounds", "", set(STATES) | {"final_time"})
    state_bounds: dict[str, Bounds] = {}
    for s in STATES:
        if s in bnd:
            b = r.bounds(bnd[s], f"bounds.{s}", STATE_DIMENSION[s], allow_scalar=False)
            _check_range(r, f"bounds.{s}", b, *STATE_RANGE[s])
            state_bounds[s] = b
    if "final_time" not in bnd:
        raise r.fail("bounds.final_time", "missing required key")
    tf = r.bounds(bnd["final_time"], "bounds.final_time", "time", allow_scalar=False)
    if not tf[0] > 0 or tf[1] > 20_000:
        raise r.fail("bounds.final_time", "value out of range (0, 20000] s")

    ctl = r.section(
        doc,
        "controls",
        "",
        {"alpha", "bank", "alpha_rate_max", "bank_rate_max", "rate_penalty", "rate_reference"},
    )
    for k in ("alpha", "bank"):
        if k not in ctl:
            raise r.fail(f"controls.{k}", "missing required key")
    alpha_b = r.bounds(ctl["alpha"], "controls.alpha", "angle", allow_scalar=False)
    bank_b = r.bounds(ctl["bank"], "controls.bank", "angle", allow_scalar=False)
    _check_range(r, "controls.alpha", alpha_b, -math.pi / 2, math.pi / 2, "deg", DEG)
    _check_range(r, "controls.bank", bank_b, -math.pi, math.pi, "deg", DEG)

    def rate(key: str) -> float:
        if key not in ctl or ctl[key] in (None, "unbounded"):
            return math.inf
        v = r.quantity(ctl[key], f"controls.{key}", "angular_rate")
        if not v > 0:
            raise r.fail(f"controls.{key}", "must be > 0 (or 'unbounded')")
        return v

    rate_ref = r.quantity(
        ctl.get("rate_reference", "1 deg/s"), "controls.rate_reference", "angular_rate"
    )
    if not rate_ref > 0:
        raise r.fail("controls.rate_reference", "must be > 0")
    controls = ControlSpec(
        alpha=alpha_b,
        bank=bank_b,
        alpha_rate_max=rate("alpha_rate_max"),
        bank_rate_max=rate("bank_rate_max"),
        rate_penalty=float(
            r.number(ctl, "rate_penalty", "controls.rate_penalty", 0.0, 1e6, default=0.0)
        ),
        rate_reference=rate_ref,
    )

    pc = r.section(
        doc,
        "path_constraints",
        "",
        {"load_factor_max", "heat_rate_max", "elevon_margin"},
        required=False,
    )
    nmax = qmax = None
    margin = 0.0
    if "elevon_margin" in pc:
        margin = r.quantity(pc["elevon_margin"], "path_constraints.elevon_margin", "angle")
        if model != "ghame_trimmed" or not 0.0 <= margin < math.radians(20.0):
            raise r.fail(
                "path_constraints.elevon_margin",
                "only for vehicle.model ghame_trimmed, in [0, 20) deg",
            )
    if "load_factor_max" in pc:
        nmax = r.quantity(pc["load_factor_max"], "path_constraints.load_factor_max", "load_factor")
        if not 0 < nmax <= 100:
            raise r.fail("path_constraints.load_factor_max", "value out of range (0, 100] g")
    if "heat_rate_max" in pc:
        qmax = r.quantity(pc["heat_rate_max"], "path_constraints.heat_rate_max", "heat_flux")
        if not qmax > 0:
            raise r.fail("path_constraints.heat_rate_max", "must be > 0")

    mesh = r.section(doc, "mesh", "", {"intervals", "degree", "warm_start"})
    intervals = int(r.number(mesh, "intervals", "mesh.intervals", 2, 5000, integer=True))
    warm = int(r.number(mesh, "warm_start", "mesh.warm_start", 0, intervals - 1, 0, integer=True))
    if 0 < warm < 2:
        raise r.fail("mesh.warm_start", "value out of range: 0 (none) or 2 .. intervals - 1")
    degree = int(r.number(mesh, "degree", "mesh.degree", 1, 9, integer=True))

    gs = r.section(doc, "guess", "", {"final_time", "final", "alpha", "bank"})
    if "final_time" not in gs:
        raise r.fail("guess.final_time", "missing required key")
    g_tf = r.quantity(gs["final_time"], "guess.final_time", "time")
    if not tf[0] <= g_tf <= tf[1]:
        raise r.fail("guess.final_time", "value out of range: outside bounds.final_time")
    gfin = r.section(gs, "final", "guess.", set(STATES), required=False)
    guess_final = {
        s: r.quantity(v, f"guess.final.{s}", STATE_DIMENSION[s]) for s, v in gfin.items()
    }
    for k in ("alpha", "bank"):
        if k not in gs:
            raise r.fail(f"guess.{k}", "missing required key")
    g_alpha = (
        r.bounds(gs["alpha"], "guess.alpha", "angle")
        if not isinstance(gs["alpha"], list)
        else tuple(r.quantity(v, "guess.alpha", "angle") for v in gs["alpha"])
    )
    g_bank = (
        r.bounds(gs["bank"], "guess.bank", "angle")
        if not isinstance(gs["bank"], list)
        else tuple(r.quantity(v, "guess.bank", "angle") for v in gs["bank"])
    )
    if len(g_alpha) != 2 or len(g_bank) != 2:
        raise r.fail("guess", "alpha and bank guesses are a value or [start, end]")

    out = r.section(doc, "output", "", {"dt", "reference_length"})
    dt = r.quantity(out.get("dt", "1 s"), "output.dt", "time")
    if not 0 < dt <= 100:
        raise r.fail("output.dt", "value out of range (0, 100] s")
    ref_len = r.quantity(
        out.get("reference_length", "233.4 ft"), "output.reference_length", "length"
    )
    if not 0 < ref_len < 1000:
        raise r.fail("output.reference_length", "value out of range (0, 1000) m")

    ipopt = doc.get("ipopt", {}) or {}
    if not isinstance(ipopt, dict):
        raise r.fail("ipopt", "must be a mapping of IPOPT options")
    obj_scale = float(r.number(doc, "objective_scale", "objective_scale", 1e-12, 1e12, default=1.0))

    return EntryProblem(
        name=name,
        description=str(doc.get("description", "")).strip(),
        path=path,
        mass=mass,
        reference_area=area,
        atmosphere=doc["atmosphere"],
        objective=doc["objective"],
        initial=initial,
        final=final,
        state_bounds=state_bounds,
        final_time=tf,
        controls=controls,
        load_factor_max=nmax,
        heat_rate_max=qmax,
        mesh_intervals=intervals,
        mesh_degree=degree,
        guess_final_time=g_tf,
        guess_final=guess_final,
        guess_alpha=g_alpha,
        guess_bank=g_bank,
        output_dt=dt,
        reference_length=ref_len,
        objective_scale=obj_scale,
        ipopt=dict(ipopt),
        vehicle_model=model,
        elevon_margin=margin,
        mesh_warm_start=warm,
    )


def list_problems() -> list[str]:
    """Names of the problems shipped in config/trajectories/."""
    return sorted(p.stem for p in (config_dir() / "trajectories").glob("*.yaml"))
