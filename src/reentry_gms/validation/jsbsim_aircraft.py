"""The project's GHAME written as a JSBSim aircraft (JSBSim-ML 2.0), from the vehicle file and the
project's aero code, for an independent nonlinear 6-DOF check of the stability model.

What is written (``write_aircraft``), into ``DIR/aircraft/NAME/NAME.xml`` of a directory the caller
chooses (JSBSim's root: ``jsbsim.FGFDMExec(root_dir=DIR)``, ``load_model(NAME)``), nothing
elsewhere:

* ``<metrics>``: S, b, c of the vehicle file. The aerodynamic reference point
  and the CG are the same point, because the deck's moments are about the CG the project assumes
  (no moment transfer).
* ``<mass_balance negated_crossproduct_inertia="false">``: mass, Ixx, Iyy, Izz and Ixz. JSBSim's
  convention (FGMassBalance.h): the tensor is given in the structural frame (x aft, y right, z up)
  and, with ``negated_crossproduct_inertia="false"``, ixz = integral(x z dm); the body tensor is
  then [[Ixx, 0, -ixz], [0, Iyy, 0], [-ixz, 0, Izz]]. Because x and z both change sign between
  the structural and the body frame (x forward, z down), integral(x z dm) is the same in both: the
  vehicle file's ``ixz`` (the body-axis product of the project's equations Ixx p' - Ixz r' = L,
  Izz r' - Ixz p' = N, ``stability/consistent.py``) is written unchanged.
* ``<planet>``: the project's Earth (``stability/longitudinal.py``: Betts' sphere, R = 20,902,900
  ft, mu = 1.4076539e16 ft^3/s^2), spherical (equatorial = polar radius), J2 = 0, not rotating.
  The simulation selects JSBSim's inverse-square gravity (``simulation/gravity-model`` 0); without
  this JSBSim would fly WGS84 (ellipsoid, J2 gravity, 7.292e-5 rad/s rotation).
* ``<aerodynamics>``: every coefficient a table in alpha [deg] (rows) and Mach (columns),
  tabulated from ``aero.coefficients`` (the project's code, its high-alpha extension included)
  and, for the control derivatives, from ``controls.evaluate`` (``rigid_body.ControlTables``),
  interpolated linearly by JSBSim. The axes are those of ``stability/rigid_body.py`` (the deck's,
  facts note sec. 10): CL, CD stability-axis coefficients turned into body axes with alpha only,
  the side force and the moments in body axes (``frame``: BODY; STABILITY is offered for
  comparison), rates p, q, r body rates relative to the air (JSBSim
  ``velocities/p-aero-rad_sec``; no wind and no Earth rotation: the inertial rates):

      X = qbar S (-CD cos a + CL' sin a),  Z = qbar S (-CD sin a - CL' cos a),  CL' = CL + CLDE de
      Y = qbar S (CY_beta beta + CYDA da + CYDR dr)
      l = qbar S b [Cl_beta beta + CLLDA da + CLLDR dr + (Cl_p p + Cl_r r) b/2V] + l_rcs
      m = qbar S c [Cm(a, M) + CMDE de + Cm_q q c/2V] + m_rcs
      n = qbar S b [Cn_beta beta + CNDA da + CNDR dr + (Cn_p p + Cn_r r) b/2V] + n_rcs

  The deflections de, da, dr [rad] (``fcs/elevon-rad``, ``fcs/aileron-rad``, ``fcs/rudder-rad``)
  and the constant body moments (``aero/moment-rcs/{roll,pitch,yaw}-lbsft``: the reaction control
  an untrimmable reference needs) are properties the caller sets, 0 when written: the trim is
  the rigid-body model's (``rigid_body.trim``), given to JSBSim, not redone. No propulsion, no
  ground contacts.

Units: every number is written in JSBSim's own units (ft, slug ft^2, lbm, ft^3/s^2), converted
with the exact factors of ``units.py``: JSBSim's built-in SI conversions are rounded (its
KG*M2 -> SLUG*FT2 factor is 9e-5 off). Forces in JSBSim's lbf = qbar [psf] S [ft^2] C; the
tables are dimensionless and the static lateral derivatives per radian of ``aero/beta-rad``.
The interpolation error of the tables (linear in alpha and Mach between the breakpoints) is what
separates JSBSim's coefficients from the project's; ``tabulation_error`` measures it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from reentry_gms.stability.ghame_aero import AeroCoefficients
from reentry_gms.stability.longitudinal import EARTH_MU, EARTH_RADIUS
from reentry_gms.stability.vehicle import Vehicle
from reentry_gms.units import FT, LBM, SLUG_FT2

#: default breakpoints: the entry's alpha range (the extension's validity) and Mach range
DEFAULT_ALPHA_DEG = np.arange(-3.0, 60.0 + 1e-9, 0.5)
DEFAULT_MACH = np.concatenate(
    [[0.4, 0.6, 0.8, 0.9, 0.95, 1.05, 1.2, 1.5, 2.0], np.arange(3.0, 40.01, 0.5)]
)
MOMENT_FRAMES = ("BODY", "STABILITY")

#: JSBSim table name -> AeroCoefficients field
TABLES = {
    "CL": "cl",
    "CD": "cd",
    "CM": "cm",
    "CMQ": "cm_q",
    "CYB": "cy_beta",
    "CLLB": "cl_beta",
    "CLLP": "cl_p",
    "CLLR": "cl_r",
    "CNB": "cn_beta",
    "CNP": "cn_p",
    "CNR": "cn_r",
}
ALPHA_PROPERTY = "aero/alpha-deg"
MACH_PROPERTY = "velocities/mach"
CONTROL_PROPERTIES = ("fcs/elevon-rad", "fcs/aileron-rad", "fcs/rudder-rad")
RCS_PROPERTIES = tuple(f"aero/moment-rcs/{k}-lbsft" for k in ("roll", "pitch", "yaw"))
#: control-derivative tables (rigid_body.CONTROL_TABLES), per rad of deflection
CONTROL_TABLES = ("CLDE", "CMDE", "CYDA", "CYDR", "CLLDA", "CLLDR", "CNDA", "CNDR")


class AircraftSpecError(ValueError):
    """Breakpoints or options the generator cannot write (not increasing, unknown frame)."""


@dataclass(frozen=True)
class AircraftFiles:
    """root: the directory to give JSBSim as its root; model: the name for ``load_model``;
    aircraft_xml: the file written; alpha_deg, mach: the table breakpoints; moment_frame."""

    root: Path
    model: str
    aircraft_xml: Path
    alpha_deg: np.ndarray
    mach: np.ndarray
    moment_frame: str


def coefficient_tables(
    aero, alpha_deg: np.ndarray, mach: np.ndarray, controls=None
) -> dict[str, np.ndarray]:
    """Every table of ``TABLES`` (and of ``CONTROL_TABLES`` when ``controls`` is given) on the
    grid, (n_alpha, n_mach), from ``aero.coefficients`` and ``controls.evaluate`` (alpha in rad
    there)."""
    a, m = np.meshgrid(np.radians(alpha_deg), mach, indexing="ij")
    c: AeroCoefficients = aero.coefficients(a, m)
    out = {name: np.asarray(getattr(c, field), dtype=float) for name, field in TABLES.items()}
    if controls is not None:
        ctl = controls.evaluate(a, m)
        out.update({name: np.asarray(ctl[name][0], dtype=float) for name in CONTROL_TABLES})
    return out


def _table_xml(name: str, values: np.ndarray, alpha_deg: np.ndarray, mach: np.ndarray) -> str:
    head = " " * 12 + "".join(f"{x:>24.17g}" for x in mach)
    rows = [
        f"{a:>12.6g}" + "".join(f"{v:>24.17g}" for v in row)
        for a, row in zip(alpha_deg, values, strict=True)
    ]
    body = "\n".join([head, *rows])
    return (
        f'<table name="aero/table/{name}">\n'
        f'  <independentVar lookup="row">{ALPHA_PROPERTY}</independentVar>\n'
        f'  <independentVar lookup="column">{MACH_PROPERTY}</independentVar>\n'
        f"  <tableData>\n{body}\n  </tableData>\n</table>"
    )


def _function(name: str, description: str, factors: list[str]) -> str:
    inner = "\n".join(
        f"    {f}" if f.startswith("<") else f"    <property>{f}</property>" for f in factors
    )
    return (
        f'<function name="aero/force-moment/{name}">\n'
        f"  <description>{escape(description)}</description>\n"
        f"  <product>\n{inner}\n  </product>\n</function>"
    )


def _tref(name: str) -> str:
    return f"<property>aero/coefficient/{name}</property>"


def aircraft_xml(
    vehicle: Vehicle,
    tables: dict[str, np.ndarray],
    alpha_deg: np.ndarray,
    mach: np.ndarray,
    moment_frame: str = "BODY",
    name: str = "GHAME",
) -> str:
    """The aircraft file's text (module docstring) for the tables of ``coefficient_tables``."""
    if moment_frame not in MOMENT_FRAMES:
        raise AircraftSpecError(f"moment_frame {moment_frame!r}: must be one of {MOMENT_FRAMES}")
    coef = "\n".join(
        f'<function name="aero/coefficient/{t}">\n{_table_xml(t, v, alpha_deg, mach)}\n</function>'
        for t, v in tables.items()
    )
    qs = ["aero/qbar-psf", "metrics/Sw-sqft"]
    qsb = [*qs, "metrics/bw-ft"]
    qsc = [*qs, "metrics/cbarw-ft"]
    beta, bi2v, ci2v = "aero/beta-rad", "aero/bi2vel", "aero/ci2vel"
    p, q, r = (f"velocities/{k}-aero-rad_sec" for k in "pqr")
    de, da, dr = CONTROL_PROPERTIES
    ctl = CONTROL_TABLES[0] in tables
    sin_a, cos_a = (
        "<sin><property>aero/alpha-rad</property></sin>",
        "<cos><property>aero/alpha-rad</property></cos>",
    )
    cl = [_tref("CL")] + (
        [f"<product>{_tref('CLDE')}<property>{de}</property></product>"] if ctl else []
    )
    cl_total = f"<sum>{''.join(cl)}</sum>"

    def control(name: str, deflection: str, scale: list[str]) -> list[str]:
        if not ctl:
            return []
        return [
            _function(
                f"{name}-{deflection.split('/')[1][:-4]}",
                f"{name} control {deflection}",
                [*scale, _tref(name), deflection],
            )
        ]

    rcs = dict(zip(("ROLL", "PITCH", "YAW"), RCS_PROPERTIES, strict=True))
    axes = {
        "X": [
            _function(
                "x-drag", "-qbar S CD cos(alpha)", [*qs, "<value>-1.0</value>", _tref("CD"), cos_a]
            ),
            _function("x-lift", "qbar S (CL + CLDE de) sin(alpha)", [*qs, cl_total, sin_a]),
        ],
        "Y": [
            _function("side", "qbar S CY_beta beta", [*qs, _tref("CYB"), beta]),
            *control("CYDA", da, qs),
            *control("CYDR", dr, qs),
        ],
        "Z": [
            _function(
                "z-drag", "-qbar S CD sin(alpha)", [*qs, "<value>-1.0</value>", _tref("CD"), sin_a]
            ),
            _function(
                "z-lift",
                "-qbar S (CL + CLDE de) cos(alpha)",
                [*qs, "<value>-1.0</value>", cl_total, cos_a],
            ),
        ],
        "ROLL": [
            _function("roll-beta", "qbar S b Cl_beta beta", [*qsb, _tref("CLLB"), beta]),
            _function("roll-p", "qbar S b Cl_p p b/2V", [*qsb, _tref("CLLP"), bi2v, p]),
            _function("roll-r", "qbar S b Cl_r r b/2V", [*qsb, _tref("CLLR"), bi2v, r]),
            *control("CLLDA", da, qsb),
            *control("CLLDR", dr, qsb),
        ],
        "PITCH": [
            _function("pitch-basic", "qbar S c Cm(alpha, M)", [*qsc, _tref("CM")]),
            _function("pitch-q", "qbar S c Cm_q q c/2V", [*qsc, _tref("CMQ"), ci2v, q]),
            *control("CMDE", de, qsc),
        ],
        "YAW": [
            _function("yaw-beta", "qbar S b Cn_beta beta", [*qsb, _tref("CNB"), beta]),
            _function("yaw-p", "qbar S b Cn_p p b/2V", [*qsb, _tref("CNP"), bi2v, p]),
            _function("yaw-r", "qbar S b Cn_r r b/2V", [*qsb, _tref("CNR"), bi2v, r]),
            *control("CNDA", da, qsb),
            *control("CNDR", dr, qsb),
        ],
    }
    for n, prop in rcs.items():
        axes[n].append(
            f'<function name="aero/force-moment/{n.lower()}-rcs">\n'
            f"  <description>constant body moment (reaction control)</description>\n"
            f"  <property>{prop}</property>\n</function>"
        )

    def axis(n: str) -> str:
        frame = f' frame="{moment_frame}"' if n in ("ROLL", "PITCH", "YAW") else ""
        return f'<axis name="{n}"{frame}>\n' + "\n".join(axes[n]) + "\n</axis>"

    declared = "\n".join(
        f'<property value="0.0">{p}</property>' for p in (*CONTROL_PROPERTIES, *RCS_PROPERTIES)
    )
    loc = '<location name="{}" unit="M"><x>0</x><y>0</y><z>0</z></location>'
    r_ft = EARTH_RADIUS / FT
    return f"""<?xml version="1.0"?>
<!-- Generated by reentry_gms.validation.jsbsim_aircraft from the vehicle file
     ({escape(vehicle.source or vehicle.name)}) and the project's aero code; regenerate it. -->
<fdm_config name="{escape(name)}" version="2.0" release="ALPHA">
<fileheader>
  <author>reentry_gms</author>
  <description>{escape(vehicle.name)}: rigid body, tabulated aero, no propulsion</description>
</fileheader>
<metrics>
  <wingarea unit="FT2">{vehicle.reference_area / FT**2!r}</wingarea>
  <wingspan unit="FT">{vehicle.span / FT!r}</wingspan>
  <chord unit="FT">{vehicle.chord / FT!r}</chord>
  {loc.format("AERORP")}
  {loc.format("EYEPOINT")}
  {loc.format("VRP")}
</metrics>
<mass_balance negated_crossproduct_inertia="false">
  <ixx unit="SLUG*FT2">{vehicle.ixx / SLUG_FT2!r}</ixx>
  <iyy unit="SLUG*FT2">{vehicle.iyy / SLUG_FT2!r}</iyy>
  <izz unit="SLUG*FT2">{vehicle.izz / SLUG_FT2!r}</izz>
  <ixz unit="SLUG*FT2">{vehicle.ixz / SLUG_FT2!r}</ixz>
  <emptywt unit="LBS">{vehicle.mass / LBM!r}</emptywt>
  {loc.format("CG")}
</mass_balance>
<ground_reactions/>
<planet name="spherical non-rotating Earth (Betts)">
  <equatorial_radius unit="FT">{r_ft!r}</equatorial_radius>
  <polar_radius unit="FT">{r_ft!r}</polar_radius>
  <rotation_rate unit="RAD/SEC">0.0</rotation_rate>
  <GM unit="FT3/SEC2">{EARTH_MU / FT**3!r}</GM>
  <J2>0.0</J2>
</planet>
<aerodynamics>
{declared}
{coef}
{chr(10).join(axis(n) for n in axes)}
</aerodynamics>
</fdm_config>
"""


def write_aircraft(
    directory: Path | str,
    vehicle: Vehicle,
    aero,
    alpha_deg: np.ndarray = DEFAULT_ALPHA_DEG,
    mach: np.ndarray = DEFAULT_MACH,
    moment_frame: str = "BODY",
    name: str = "GHAME",
    controls=None,
) -> AircraftFiles:
    """Write DIR/aircraft/NAME/NAME.xml (module docstring) and return where it is; ``controls``
    (``rigid_body.ControlTables``) adds the control derivatives."""
    alpha_deg = np.asarray(alpha_deg, dtype=float)
    mach = np.asarray(mach, dtype=float)
    for label, grid in (("alpha_deg", alpha_deg), ("mach", mach)):
        if grid.ndim != 1 or grid.size < 2 or not np.all(np.diff(grid) > 0):
            raise AircraftSpecError(f"{label}: need at least 2 strictly increasing breakpoints")
    root = Path(directory)
    folder = root / "aircraft" / name
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.xml"
    tables = coefficient_tables(aero, alpha_deg, mach, controls)
    path.write_text(aircraft_xml(vehicle, tables, alpha_deg, mach, moment_frame, name))
    return AircraftFiles(root, name, path, alpha_deg, mach, moment_frame)


def bilinear(table: np.ndarray, alpha_deg: np.ndarray, mach: np.ndarray, a: float, m: float):
    """The value JSBSim's 2-D table lookup gives at (a [deg], m): bilinear, clamped at the edges."""
    a = min(max(a, alpha_deg[0]), alpha_deg[-1])
    m = min(max(m, mach[0]), mach[-1])
    i = min(int(np.searchsorted(alpha_deg, a, side="right")) - 1, alpha_deg.size - 2)
    j = min(int(np.searchsorted(mach, m, side="right")) - 1, mach.size - 2)
    u = (a - alpha_deg[i]) / (alpha_deg[i + 1] - alpha_deg[i])
    w = (m - mach[j]) / (mach[j + 1] - mach[j])
    t = table
    return (1 - u) * ((1 - w) * t[i, j] + w * t[i, j + 1]) + u * (
        (1 - w) * t[i + 1, j] + w * t[i + 1, j + 1]
    )


def tabulation_error(aero, alpha_deg: np.ndarray, mach: np.ndarray, n: int = 7) -> dict:
    """Max |bilinear table - aero.coefficients| per table at the cell centres and edges between
    the breakpoints (n points per cell and direction): the interpolation error JSBSim adds."""
    tables = coefficient_tables(aero, alpha_deg, mach)
    fa = np.linspace(0, 1, n)
    a = np.unique(np.concatenate([alpha_deg[:-1] + f * np.diff(alpha_deg) for f in fa]))
    m = np.unique(np.concatenate([mach[:-1] + f * np.diff(mach) for f in fa]))
    exact = coefficient_tables(aero, a, m)
    out = {}
    for name, t in tables.items():
        ia = np.clip(np.searchsorted(alpha_deg, a, side="right") - 1, 0, alpha_deg.size - 2)
        jm = np.clip(np.searchsorted(mach, m, side="right") - 1, 0, mach.size - 2)
        u = ((a - alpha_deg[ia]) / (alpha_deg[ia + 1] - alpha_deg[ia]))[:, None]
        w = ((m - mach[jm]) / (mach[jm + 1] - mach[jm]))[None, :]
        lin = (1 - u) * ((1 - w) * t[np.ix_(ia, jm)] + w * t[np.ix_(ia, jm + 1)]) + u * (
            (1 - w) * t[np.ix_(ia + 1, jm)] + w * t[np.ix_(ia + 1, jm + 1)]
        )
        err = np.abs(lin - exact[name])
        out[name] = {"max_abs": float(err.max()), "scale": float(np.abs(exact[name]).max())}
    return out
