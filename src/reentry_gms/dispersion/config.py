"""Dispersion files (config/dispersions/*.yaml): the uncertain parameters, each with its
distribution and the source of its magnitude, and the correlations between them.

    parameters:
      cm_alpha:                       # a name of stability.perturbation.NAMES
        distribution: normal          # normal | uniform
        kind: multiplicative          # multiplicative: value * (1 + x); additive: value + x
        sd: 0.15                      # normal: standard deviation of x (>= 0)
        truncate_sd: 3                # normal, optional: x limited to mean +- k sd
        # half_width: 0.1             # uniform: x in mean +- half_width (>= 0)
        mean: 0.0                     # optional (default 0)
        scale_vs_mach: [[0, 1], [10, 1], [24, 1.5]]   # optional: magnitude x this along the entry
        source: "where the number comes from"         # required
    correlations:                     # optional; of the underlying normals (Gaussian copula)
      - {between: [cl_alpha, cd_alpha], rho: 0.6, source: "..."}

Several files combine (:func:`combine`, ``--config A.yaml --config B.yaml``): their parameters
side by side, independent between files (the correlation matrix block-diagonal), each file's
change applied after the previous one's (value (1 + x_A) (1 + x_B), value + x_A + x_B, or
value (1 + x_A) + x_B). A parameter named in more than one file is labelled ``name@file-stem``.

Validation (InputError: one line naming the file and the key, exit code 2): unknown names or
keys, a missing source, negative widths, |rho| > 1 or a correlation matrix that is not positive
definite, and any distribution whose support reaches a non-positive mass or inertia (multiplicative:
1 + mean - k sd <= 0; additive: nominal + mean - k sd <= 0; an untruncated normal always can).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.linalg import block_diag

from reentry_gms.errors import InputError
from reentry_gms.io.yaml_file import YamlFileError, read_yaml
from reentry_gms.stability.perturbation import CG_NAME, NAMES, POSITIVE
from reentry_gms.stability.vehicle import Vehicle

DISTRIBUTIONS = ("normal", "uniform")
KINDS = ("multiplicative", "additive")
PARAMETER_KEYS = {
    "distribution",
    "kind",
    "sd",
    "truncate_sd",
    "half_width",
    "mean",
    "scale_vs_mach",
    "source",
}


class DispersionFileError(InputError):
    """A dispersion YAML that cannot be used; str() names the file and the key."""


@dataclass(frozen=True)
class ParameterSpec:
    """One uncertain parameter: x ~ distribution (normal: mean, sd, truncated at +- truncate_sd
    sd if given; uniform: mean +- half_width); applied multiplicatively (value (1 + x)) or
    additively (value + x); magnitude scaled by scale_vs_mach (Mach, multiplier) along the
    entry if given."""

    name: str
    distribution: str
    kind: str
    mean: float
    width: float  # sd (normal) or half_width (uniform)
    truncate_sd: float | None
    scale_vs_mach: tuple[tuple[float, float], ...] | None
    source: str
    label: str = ""  # unique within a combined config (the name if empty)

    @property
    def key(self) -> str:
        """The parameter's label in outputs (column names, the sensitivity ranking)."""
        return self.label or self.name

    def support(self) -> tuple[float, float]:
        """(lowest, highest) value of x (infinite for an untruncated normal)."""
        scale = max((s for _, s in self.scale_vs_mach), default=1.0) if self.scale_vs_mach else 1.0
        if self.distribution == "uniform":
            half = self.width * scale
        elif self.truncate_sd is not None:
            half = self.truncate_sd * self.width * scale
        else:
            half = math.inf if self.width > 0 else 0.0
        return self.mean - half, self.mean + half


@dataclass(frozen=True)
class DispersionConfig:
    """The parsed file: parameters in file order, the correlation matrix (of the underlying
    standard normals, identity where not stated), the file's own description and path."""

    parameters: tuple[ParameterSpec, ...]
    correlation: np.ndarray
    correlation_sources: tuple[str, ...]
    description: str
    source: str

    @property
    def names(self) -> tuple[str, ...]:
        """Each parameter's label (``ParameterSpec.key``), unique."""
        return tuple(p.key for p in self.parameters)


def _number(path: Path, key: str, value, minimum: float | None = None) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise DispersionFileError(f"{path}: {key}: not a number ({value!r})") from None
    if not math.isfinite(v):
        raise DispersionFileError(f"{path}: {key}: not finite ({value!r})")
    if minimum is not None and v < minimum:
        raise DispersionFileError(f"{path}: {key}: must be >= {minimum:g}, got {v:g}")
    return v


def _parameter(path: Path, name: str, doc, vehicle: Vehicle) -> ParameterSpec:
    where = f"parameters.{name}"
    if name not in NAMES:
        raise DispersionFileError(f"{path}: {where}: unknown parameter; known: {', '.join(NAMES)}")
    if not isinstance(doc, dict):
        raise DispersionFileError(f"{path}: {where}: expected a mapping")
    extra = sorted(set(doc) - PARAMETER_KEYS)
    if extra:
        raise DispersionFileError(f"{path}: {where}.{extra[0]}: unknown key")
    dist = doc.get("distribution")
    if dist not in DISTRIBUTIONS:
        raise DispersionFileError(
            f"{path}: {where}.distribution: must be one of {', '.join(DISTRIBUTIONS)}, got {dist!r}"
        )
    kind = doc.get("kind")
    if kind not in KINDS:
        raise DispersionFileError(
            f"{path}: {where}.kind: must be one of {', '.join(KINDS)}, got {kind!r}"
        )
    if name == CG_NAME and kind != "additive":
        raise DispersionFileError(f"{path}: {where}.kind: a CG shift [m] must be additive")
    source = doc.get("source")
    if not isinstance(source, str) or not source.strip():
        raise DispersionFileError(f"{path}: {where}.source: required (where the number comes from)")
    width_key = "sd" if dist == "normal" else "half_width"
    other = "half_width" if dist == "normal" else "sd"
    if other in doc:
        raise DispersionFileError(
            f"{path}: {where}.{other}: not a parameter of a {dist} distribution"
        )
    if width_key not in doc:
        raise DispersionFileError(
            f"{path}: {where}.{width_key}: required for a {dist} distribution"
        )
    width = _number(path, f"{where}.{width_key}", doc[width_key], 0.0)
    truncate = None
    if "truncate_sd" in doc:
        if dist != "normal":
            raise DispersionFileError(
                f"{path}: {where}.truncate_sd: only for a normal distribution"
            )
        truncate = _number(path, f"{where}.truncate_sd", doc["truncate_sd"])
        if truncate <= 0:
            raise DispersionFileError(f"{path}: {where}.truncate_sd: must be > 0, got {truncate:g}")
    table = None
    if "scale_vs_mach" in doc:
        rows = doc["scale_vs_mach"]
        if not isinstance(rows, list) or len(rows) < 1:
            raise DispersionFileError(
                f"{path}: {where}.scale_vs_mach: expected [[mach, scale], ...]"
            )
        pts = []
        for k, row in enumerate(rows):
            if not isinstance(row, list) or len(row) != 2:
                raise DispersionFileError(
                    f"{path}: {where}.scale_vs_mach[{k}]: expected [mach, scale]"
                )
            pts.append(
                (
                    _number(path, f"{where}.scale_vs_mach[{k}][0]", row[0]),
                    _number(path, f"{where}.scale_vs_mach[{k}][1]", row[1], 0.0),
                )
            )
        if any(b[0] <= a[0] for a, b in zip(pts[:-1], pts[1:], strict=True)):
            raise DispersionFileError(f"{path}: {where}.scale_vs_mach: Mach must increase")
        table = tuple(pts)
    spec = ParameterSpec(
        name,
        dist,
        kind,
        _number(path, f"{where}.mean", doc.get("mean", 0.0)),
        width,
        truncate,
        table,
        source.strip(),
    )
    _check_positive(path, where, [spec], vehicle)
    return spec


def _lowest(specs: list[ParameterSpec], nominal: float) -> float:
    """The lowest value the specs (applied in order) can give a positive quantity."""
    value = nominal
    for spec in specs:
        lo, _ = spec.support()
        value = value * (1.0 + lo) if spec.kind == "multiplicative" else value + lo
    return value


def _check_positive(path, where: str, specs: list[ParameterSpec], vehicle: Vehicle) -> None:
    name = specs[0].name
    if name not in POSITIVE:
        return
    nominal = getattr(vehicle, name)
    lowest = _lowest(specs, nominal)
    if not lowest > 0:
        how = (
            "an untruncated normal"
            if math.isinf(lowest)
            else f"its lowest value {lowest:.4g} (nominal {nominal:.4g})"
        )
        raise DispersionFileError(
            f"{path}: {where}: can make {name} non-positive ({how}); "
            "use truncate_sd or a uniform distribution"
        )


def combine(configs: list[DispersionConfig], vehicle: Vehicle) -> DispersionConfig:
    """Several dispersion files as one (module docstring); one file is returned as it is.
    DispersionFileError when together they can make a mass or an inertia non-positive."""
    if len(configs) == 1:
        return configs[0]
    counts: dict[str, int] = {}
    for c in configs:
        for p in c.parameters:
            counts[p.name] = counts.get(p.name, 0) + 1
    stems = [Path(c.source).stem for c in configs]
    if len(set(stems)) < len(stems):
        stems = [f"{stem}{i + 1}" for i, stem in enumerate(stems)]
    specs = [
        dataclasses.replace(p, label=f"{p.name}@{stem}" if counts[p.name] > 1 else "")
        for c, stem in zip(configs, stems, strict=True)
        for p in c.parameters
    ]
    sources = " + ".join(c.source for c in configs)
    for name, n in counts.items():
        if n > 1:
            _check_positive(
                sources, f"parameters.{name}", [p for p in specs if p.name == name], vehicle
            )
    return DispersionConfig(
        tuple(specs),
        block_diag(*(c.correlation for c in configs)),
        tuple(s for c in configs for s in c.correlation_sources),
        " | ".join(c.description.strip() for c in configs if c.description.strip()),
        sources,
    )


def load_config(path: Path | str, vehicle: Vehicle) -> DispersionConfig:
    """Read and validate a dispersion file against the nominal ``vehicle`` (SI)."""
    path = Path(path)
    if not path.is_file():
        raise DispersionFileError(f"{path}: no such dispersion file")
    try:  # size, nesting and alias expansion bounded (yaml_file.py)
        doc = read_yaml(path)
    except YamlFileError as exc:
        raise DispersionFileError(str(exc)) from None
    if not isinstance(doc, dict):
        raise DispersionFileError(f"{path}: expected a mapping at top level")
    extra = sorted(set(doc) - {"description", "parameters", "correlations"})
    if extra:
        raise DispersionFileError(f"{path}: {extra[0]}: unknown key")
    params = doc.get("parameters")
    if not isinstance(params, dict) or not params:
        raise DispersionFileError(f"{path}: parameters: required, a non-empty mapping")
    specs = tuple(_parameter(path, str(k), v, vehicle) for k, v in params.items())
    names = [s.name for s in specs]
    corr = np.eye(len(specs))
    sources = []
    for k, c in enumerate(doc.get("correlations") or []):
        where = f"correlations[{k}]"
        if not isinstance(c, dict) or set(c) - {"between", "rho", "source"}:
            raise DispersionFileError(f"{path}: {where}: expected {{between, rho, source}}")
        pair = c.get("between")
        if not isinstance(pair, list) or len(pair) != 2 or pair[0] == pair[1]:
            raise DispersionFileError(f"{path}: {where}.between: expected two different names")
        for n in pair:
            if n not in names:
                raise DispersionFileError(f"{path}: {where}.between: {n!r} is not a parameter here")
        rho = _number(path, f"{where}.rho", c.get("rho"))
        if abs(rho) > 1:
            raise DispersionFileError(f"{path}: {where}.rho: must be in -1..1, got {rho:g}")
        if not isinstance(c.get("source"), str) or not c["source"].strip():
            raise DispersionFileError(f"{path}: {where}.source: required")
        i, j = names.index(pair[0]), names.index(pair[1])
        corr[i, j] = corr[j, i] = rho
        sources.append(f"{pair[0]}~{pair[1]}: {c['source'].strip()}")
    try:
        np.linalg.cholesky(corr)
    except np.linalg.LinAlgError:
        raise DispersionFileError(
            f"{path}: correlations: the matrix is not positive definite"
        ) from None
    return DispersionConfig(specs, corr, tuple(sources), str(doc.get("description", "")), str(path))
