"""The GHAME vehicle of record (thesis Table 2.1), loaded from config/vehicles/ghame.yaml in SI.

The YAML holds the thesis' imperial numbers; they are converted here, once, with the named
constants of :mod:`reentry_gms.units` (ft -> m, lbm -> kg, slug ft^2 -> kg m^2).

**Inertia** (stated once, here): body axes x forward, y right, z down, about the c.g.;
Ixx, Iyy, Izz the moments and ``ixz`` = Ixz = integral of x z dm, Etkin's product of inertia,
so the tensor is J = [[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]] (Ixy = Iyz = 0: the vehicle is
symmetric about its x-z plane). GHAME: Ixz = +0.28e6 slug ft^2, thesis Table 2.1, whose Eqs.
6.2-6.3 (Ixx p' - Ixz r' and Izz r' - Ixz p') use Etkin's sign. (Zipfel's GHAME6 stores +0.38e6 /
+0.24e6 kg m^2 in its tensor's x-z entry, full fuel / burn-out; if that entry is J's, its Ixz
is of the opposite sign. The thesis' value equals the full-fuel one, 0.38e6 kg m^2: facts note
sec. 9. docs/stability.md gives the roots with both signs.) The tensor must be positive
definite (Ixx Izz > Ixz^2); a file that is not is refused, naming the field.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from reentry_gms.errors import InputError
from reentry_gms.io.yaml_file import YamlFileError, read_yaml
from reentry_gms.paths import config_dir
from reentry_gms.units import FT, LBM, SLUG_FT2


class VehicleFileError(InputError):
    """The vehicle YAML is missing a key or holds a non-positive / non-numeric value."""


@dataclass(frozen=True)
class Vehicle:
    """Rigid-body reference data, SI.

    length [m] (l of xi and of Eqs. 4.7-4.11), reference_area [m^2] (S), span [m] (b),
    chord [m] (c), mass [kg], ixx/iyy/izz/ixz [kg m^2] (body axes; ixz = integral x z dm,
    module docstring)."""

    name: str
    length: float
    reference_area: float
    span: float
    chord: float
    mass: float
    ixx: float
    iyy: float
    izz: float
    ixz: float
    aero_deck: Path
    aero_options: dict[str, Any] = field(default_factory=dict)
    source: str = ""

    @property
    def kx2(self) -> float:
        """[m^2] roll radius of gyration squared, Ixx/m (App. A)."""
        return self.ixx / self.mass

    @property
    def ky2(self) -> float:
        """[m^2] pitch radius of gyration squared, Iyy/m (App. A)."""
        return self.iyy / self.mass

    @property
    def kz2(self) -> float:
        """[m^2] yaw radius of gyration squared, Izz/m (App. A)."""
        return self.izz / self.mass

    @property
    def sigma(self) -> float:
        """[-] sigma = m l^2 / Iyy (Eq. 4.11)."""
        return self.mass * self.length**2 / self.iyy

    @property
    def nu(self) -> float:
        """[-] nu = (Ixx - Izz) / Iyy (Eq. 4.11)."""
        return (self.ixx - self.izz) / self.iyy


def default_vehicle_path() -> Path:
    return config_dir() / "vehicles" / "ghame.yaml"


def load_vehicle(path: Path | str | None = None) -> Vehicle:
    """Read a vehicle YAML (imperial, as tabulated) and return it in SI."""
    path = Path(path) if path is not None else default_vehicle_path()
    if not path.is_file():
        raise VehicleFileError(f"{path}: no such vehicle file")
    try:
        doc = read_yaml(path)
    except YamlFileError as exc:
        raise VehicleFileError(str(exc)) from None
    if not isinstance(doc, dict):
        raise VehicleFileError(f"{path}: expected a mapping at top level")

    def num(container: dict, key: str, where: str) -> float:
        if key not in container:
            raise VehicleFileError(f"{path}: missing key '{where}{key}'")
        try:
            v = float(container[key])
        except (TypeError, ValueError):
            raise VehicleFileError(f"{path}: '{where}{key}' is not a number") from None
        if not v > 0 and key != "ixz":
            raise VehicleFileError(f"{path}: '{where}{key}' must be > 0, got {v}")
        return v

    inertia = doc.get("inertia_slug_ft2")
    if not isinstance(inertia, dict):
        raise VehicleFileError(f"{path}: missing mapping 'inertia_slug_ft2'")
    ixx, iyy, izz, ixz = (
        num(inertia, k, "inertia_slug_ft2.") for k in ("ixx", "iyy", "izz", "ixz")
    )
    if not ixx * izz > ixz * ixz:
        raise VehicleFileError(
            f"{path}: 'inertia_slug_ft2.ixz' = {ixz:g}: the inertia tensor is not positive "
            f"definite (Ixx Izz = {ixx * izz:.4g} <= Ixz^2 = {ixz * ixz:.4g})"
        )
    aero = doc.get("aero") or {}
    deck = aero.get("deck", "../aero/ghame_aero_tables.json")
    return Vehicle(
        name=str(doc.get("name", path.stem)),
        length=num(doc, "length_ft", "") * FT,
        reference_area=num(doc, "reference_area_ft2", "") * FT**2,
        span=num(doc, "span_ft", "") * FT,
        chord=num(doc, "chord_ft", "") * FT,
        mass=num(doc, "mass_lbm", "") * LBM,
        ixx=ixx * SLUG_FT2,
        iyy=iyy * SLUG_FT2,
        izz=izz * SLUG_FT2,
        ixz=ixz * SLUG_FT2,
        aero_deck=(path.parent / deck).resolve(),
        aero_options={k: v for k, v in aero.items() if k != "deck"},
        source=str(doc.get("source", "")),
    )
