"""Dispersed model parameters: changes to the aerodynamic coefficients and the mass properties,
applied to the nominal values inside the stability model, for one parameter set or many at once.

A value becomes ``value * factor + offset`` (factor 1, offset 0 when a name is absent). Values
are scalars (one parameter set, e.g. ``evaluate``) or arrays of shape (n_draws,) (constant along
the trajectory) or (n_draws, n_samples); the model's formulas are elementwise numpy, so the same
code gives (n_draws, n_samples) results.

Names: the aerodynamic coefficients of :class:`~reentry_gms.stability.ghame_aero.AeroCoefficients`
(``cl``, ``cd``, ``cm``, their alpha and Mach slopes, ``cm_q``, the lateral derivatives; SI, per
rad), the vehicle's ``mass`` [kg], ``ixx``, ``iyy``, ``izz``, ``ixz`` [kg m^2], and ``cg_x`` [m]
(offset only): the centre of gravity moved aft of the moment reference point. Moving it by dx
transfers the moments (after the coefficient changes):

    Cm += (dx/c) CN,  Cm_alpha += (dx/c) CN_alpha,  Cm_M += (dx/c) CN_M,  Cn_beta += (dx/b) CY_beta

with CN = CL cos(alpha) + CD sin(alpha) (body normal force). The changes of Cm_q, Cn_r, Cl_r by a
CG shift (second order in dx: dx^2 CN_alpha terms and the unknown CZ_q) are left out.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from reentry_gms.stability.ghame_aero import AeroCoefficients
from reentry_gms.stability.vehicle import Vehicle

#: AeroCoefficients fields that are flags or metadata, not coefficients
_NOT_COEFFICIENTS = (
    "alpha_extrapolated",
    "mach_extrapolated",
    "extrapolated",
    "outside_validity",
    "band",
)
AERO_NAMES = tuple(
    f.name for f in dataclasses.fields(AeroCoefficients) if f.name not in _NOT_COEFFICIENTS
)
VEHICLE_NAMES = ("mass", "ixx", "iyy", "izz", "ixz")
CG_NAME = "cg_x"
NAMES = AERO_NAMES + VEHICLE_NAMES + (CG_NAME,)
#: names that must stay positive (inertias, mass)
POSITIVE = ("mass", "ixx", "iyy", "izz")


@dataclass(frozen=True)
class Perturbation:
    """factor: name -> multiplicative factor [-]; offset: name -> additive change (SI units of
    the quantity). Scalars, (n_draws,) or (n_draws, n_samples) arrays."""

    factor: Mapping[str, object] = field(default_factory=dict)
    offset: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self):
        for kind, values in (("factor", self.factor), ("offset", self.offset)):
            for name in values:
                if name not in NAMES:
                    raise ValueError(f"{kind}: unknown parameter {name!r}; known: {NAMES}")
        if CG_NAME in self.factor:
            raise ValueError(f"factor: {CG_NAME!r} is a shift [m], give it as an offset")

    @property
    def n_draws(self) -> int | None:
        """Number of parameter sets (None: scalars, one set)."""
        sizes = {
            np.shape(v)[0] for v in (*self.factor.values(), *self.offset.values()) if np.ndim(v)
        }
        if len(sizes) > 1:
            raise ValueError(f"parameter arrays disagree in n_draws: {sorted(sizes)}")
        return sizes.pop() if sizes else None

    def _column(self, name: str, kind: str):
        """The value as given, (n_draws,) arrays as (n_draws, 1) to broadcast over samples."""
        v = (self.factor if kind == "factor" else self.offset).get(name)
        if v is None:
            return None
        v = np.asarray(v, dtype=float)
        if v.ndim == 0:
            return float(v)
        return v[:, None] if v.ndim == 1 else v

    def _apply(self, name: str, value):
        f, o = self._column(name, "factor"), self._column(name, "offset")
        if f is not None:
            value = value * f
        if o is not None:
            value = value + o
        return value

    def vehicle(self, vehicle: Vehicle) -> Vehicle:
        """The vehicle with dispersed mass and inertias (fields become arrays for many draws)."""
        changed = {n: self._apply(n, getattr(vehicle, n)) for n in VEHICLE_NAMES if self._has(n)}
        return dataclasses.replace(vehicle, **changed) if changed else vehicle

    def aero(self, aero: AeroCoefficients, alpha, vehicle: Vehicle) -> AeroCoefficients:
        """The dispersed coefficients at angle of attack alpha [rad] (CG transfer last)."""
        changed = {n: self._apply(n, getattr(aero, n)) for n in AERO_NAMES if self._has(n)}
        dx = self._column(CG_NAME, "offset")
        if dx is not None:
            cur = {n: changed.get(n, getattr(aero, n)) for n in AERO_NAMES}
            ca, sa = np.cos(alpha), np.sin(alpha)
            xc, xb = dx / vehicle.chord, dx / vehicle.span
            cn = cur["cl"] * ca + cur["cd"] * sa
            cn_alpha = (cur["cl_alpha"] + cur["cd"]) * ca + (cur["cd_alpha"] - cur["cl"]) * sa
            cn_mach = cur["cl_mach"] * ca + cur["cd_mach"] * sa
            changed["cm"] = cur["cm"] + xc * cn
            changed["cm_alpha"] = cur["cm_alpha"] + xc * cn_alpha
            changed["cm_mach"] = cur["cm_mach"] + xc * cn_mach
            changed["cn_beta"] = cur["cn_beta"] + xb * cur["cy_beta"]
        return dataclasses.replace(aero, **changed) if changed else aero

    def slope_factor(self, name: str):
        """The factor of ``name`` (1.0 when absent), for the alpha and Mach slopes of a
        coefficient that is given as a value only (the damping and static derivatives): a
        factor scales the whole function, an offset does not change its slopes."""
        f = self._column(name, "factor")
        return 1.0 if f is None else f

    def _has(self, name: str) -> bool:
        return name in self.factor or name in self.offset

    def take(self, draw: int, sample: int | None = None) -> Perturbation:
        """Parameter set ``draw`` as scalars (per-sample arrays: their value at ``sample``)."""

        def pick(v):
            v = np.asarray(v, dtype=float)
            if v.ndim == 0:
                return float(v)
            if v.ndim == 1:
                return float(v[draw])
            if sample is None:
                raise ValueError("per-sample parameters: give the sample index too")
            return float(v[draw, sample])

        return Perturbation(
            {k: pick(v) for k, v in self.factor.items()},
            {k: pick(v) for k, v in self.offset.items()},
        )


NOMINAL = Perturbation()
