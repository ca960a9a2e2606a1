"""The stability model of the advisory: one flight state (or a whole trajectory) -> P, the
second-order coefficients, longitudinal and lateral roots, modal figures and handling-quality
Levels. Public API (the contract of docs/stability.md, "Layout"):

    model = StabilityModel.default()
    r = model.evaluate(sample)          # never raises; r.valid / r.reasons
    a = model.analyze(traj)             # same numbers, vectorised over the trajectory

Both paths run the same vectorised core (:meth:`StabilityModel._core`), so they agree to rounding.
The coefficient arrays the GMS analysis needs are in ``a.coefficients``
(:class:`StabilityCoefficients`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from reentry_gms.atmosphere import get_atmosphere
from reentry_gms.errors import InputError
from reentry_gms.io.trajectory_file import Trajectory
from reentry_gms.stability import consistent, sixdof_batch
from reentry_gms.stability import handling_qualities as hq
from reentry_gms.stability.batch import BatchAnalysis, DerivedArrays, assemble
from reentry_gms.stability.ghame_aero import AeroCoefficients, GhameAero
from reentry_gms.stability.lateral import (
    LATERAL_DERIVATIVES,
    LateralDerivatives,
    lateral_derivatives,
    lateral_polynomial,
    lateral_polynomial_partials,
)
from reentry_gms.stability.longitudinal import (
    A6_CM,
    FORCE_SCALES,
    LONGITUDINAL_DERIVATIVES,
    VARIANTS,
    LongitudinalDerivatives,
    SecondOrderCoefficients,
    longitudinal_derivatives,
    longitudinal_polynomial,
    longitudinal_polynomial_partials,
    second_order,
)
from reentry_gms.stability.mode_arrays import KIND_CODES, KIND_NAMES, ModeArrays
from reentry_gms.stability.modes import (
    MODE_NAMES,
    ModeResult,
    TurningPointEvent,
    identify_lateral,
    identify_longitudinal,
    separation,
    turning_point_events,
)
from reentry_gms.stability.perturbation import NOMINAL, Perturbation
from reentry_gms.stability.rigid_body import DECK_FIELDS, MASS_FIELDS, TOTAL_FIELDS, RigidBody
from reentry_gms.stability.rigid_body import REFERENCE_FIELDS as REFERENCE_COLUMNS
from reentry_gms.stability.sixdof_modes import identify as identify_sixdof
from reentry_gms.stability.sixdof_modes import identify_names, modes_of_names
from reentry_gms.stability.vehicle import Vehicle, load_vehicle
from reentry_gms.stability.verdict import (
    StabilityVerdict,
    verdict_of_eigenvalues,
)

__all__ = [
    "StabilityModel",
    "SampleResult",
    "ModeResult",
    "TrajectoryAnalysis",
    "StabilityCoefficients",
    "QuarticCoefficients",
    "TurningPointEvent",
    "SixDofResult",
]

NAN = math.nan
INPUT_FIELDS = ("t", "xi", "altitude", "speed", "flight_path_angle", "alpha", "mach", "density")
MAX_SPEED = 12_000.0  # [m/s]
ALTITUDE_RANGE = (-1_000.0, 1_000_000.0)  # [m] the atmosphere model's domain
CL_MIN_1G = 0.005  # below this the thesis' qbar S / m = g / CL is meaningless
# a harmless state used in place of an invalid sample so that the vectorised core stays finite
_SAFE = {
    "t": 0.0,
    "xi": 0.0,
    "altitude": 60_000.0,
    "speed": 6000.0,
    "flight_path_angle": -0.01,
    "alpha": 0.6,
    "mach": 20.0,
    "density": 3e-4,
    "bank": 0.0,
}


@dataclass(frozen=True)
class SixDofResult:
    """What ``model: sixdof`` adds to a SampleResult (stability/rigid_body.py): trim
    ("trimmed" | "untrimmable" | "impossible") and trim_reason; controls and controls_needed
    (delta_e, delta_a, delta_r) [rad] (held at the limits / before them); qbar [Pa]; the
    height mode (ModeResult, not rated); eigenvalues (9) [1/s] and the mode of each."""

    trim: str
    trim_reason: str
    controls: tuple[float, float, float]
    controls_needed: tuple[float, float, float]
    qbar: float
    height: ModeResult
    eigenvalues: tuple[complex, ...]
    mode_of_eigenvalue: tuple[str, ...]


@dataclass(frozen=True)
class SampleResult:
    """The stability advisory at one flight state (SI; per-xi quantities dimensionless).

    valid/reasons; t [s]; xi [-] (vehicle lengths with THIS vehicle's l); p (Eq. 4.29) and
    p_damping [-]; omega1, omega0 [-] (Eqs. 4.9-4.10, per xi); clock_roots (k1, k2 per xi) and
    clock_roots_per_s [1/s]; aero_extrapolated; turning_point (any mode near one); modes
    (short_period, phugoid, roll, spiral, dutch_roll); overall_level (worst assessed; 4 = worse
    than Level 3, 0 = none assessed); longitudinal_polynomial, lateral_polynomial (w3, w2, w1, w0);
    derivatives: name -> value (App. A, SI); n_alpha [g/rad]; dynamic_pressure [Pa];
    hq_assessed: the handling-quality criteria apply (qbar >= the spec's minimum; else every
    Level is 0 with hq_reason); verdict: the stability verdict from the roots (verdict.py).
    Every float is nan when not valid."""

    valid: bool
    reasons: tuple[str, ...]
    t: float
    xi: float
    p: float
    p_damping: float
    omega1: float
    omega0: float
    clock_roots: tuple[complex, complex]
    clock_roots_per_s: tuple[complex, complex]
    aero_extrapolated: bool
    turning_point: bool
    modes: dict[str, ModeResult]
    overall_level: int
    longitudinal_polynomial: tuple[float, float, float, float]
    lateral_polynomial: tuple[float, float, float, float]
    derivatives: dict[str, float] = field(default_factory=dict)
    n_alpha: float = NAN
    aero_outside_validity: bool = False
    sixdof: SixDofResult | None = None
    dynamic_pressure: float = NAN
    hq_assessed: bool = False
    hq_reason: str = ""

    @property
    def verdict(self) -> StabilityVerdict:
        """Unstable wherever any root of the linear model has Re > 0, with the mode and its
        time to double: model sixdof from every eigenvalue of the 9-state Jacobian (the height
        mode included, each root under the name its eigenvector gives), the others from the
        five modes' roots."""
        names, roots = self.named_roots
        return verdict_of_eigenvalues(roots, names)

    @property
    def named_roots(self) -> tuple[tuple[str, ...], tuple[complex, ...]]:
        """Every root of the linear model [1/s] and the mode of each: model sixdof the nine
        eigenvalues of the Jacobian under their eigenvector names ("" unnamed), the others the
        five modes' roots (conjugates listed once). What ``verdict`` counts."""
        if self.sixdof is not None:
            return tuple(self.sixdof.mode_of_eigenvalue), tuple(self.sixdof.eigenvalues)
        pairs = [(name, complex(r)) for name, m in self.modes.items() for r in m.roots]
        return tuple(n for n, _ in pairs), tuple(r for _, r in pairs)


@dataclass(frozen=True)
class QuarticCoefficients:
    """s^4 + w3 s^3 + w2 s^2 + w1 s + w0 along a trajectory: w (N, 4) as [w3, w2, w1, w0]
    [1/s^k], roots (N, 4) [1/s] and partials name -> (N, 4) = d[w3..w0]/d(derivative)."""

    w: np.ndarray
    roots: np.ndarray
    partials: dict[str, np.ndarray]
    derivatives: LongitudinalDerivatives | LateralDerivatives


@dataclass(frozen=True)
class StabilityCoefficients:
    """Coefficient arrays along a trajectory for the GMS analysis: t [s], xi [-] (vehicle l),
    speed [m/s], the second-order model (omega1, omega0 and partials, per xi), the longitudinal
    and lateral quartics (per second), the aero coefficients used, and the validity mask."""

    t: np.ndarray
    xi: np.ndarray
    speed: np.ndarray
    reference_length: float
    second_order: SecondOrderCoefficients
    longitudinal: QuarticCoefficients
    lateral: QuarticCoefficients
    aero: AeroCoefficients
    valid: np.ndarray


try:  # the gufunc behind np.linalg.eigvals (same LAPACK geev, same numbers), without the
    # wrapper's per-call checks (~50 us of Python on a (2, 4, 4) stack)
    from numpy.linalg._umath_linalg import eigvals as _geev_eigvals
except ImportError:  # pragma: no cover - a numpy without it: the public function
    _geev_eigvals = None


def _companion_roots(w: np.ndarray) -> np.ndarray:
    """Roots of monic quartics (rows of w = [w3, w2, w1, w0]) as eigenvalues of the companion
    matrices (LAPACK geev with balancing), one batched call."""
    n = w.shape[0]
    c = np.zeros((n, 4, 4))
    c[:, 0, :] = -w
    c[:, 1, 0] = c[:, 2, 1] = c[:, 3, 2] = 1.0
    if _geev_eigvals is not None:
        roots = _geev_eigvals(c, signature="d->D")
        if np.isfinite(roots).all():  # else: let np.linalg report non-convergence (LinAlgError)
            return roots if roots.imag.any() else roots.real  # as np.linalg.eigvals returns
    return np.linalg.eigvals(c)


MODELS = ("thesis", "consistent", "sixdof")
#: the model of the live advisory and of ``reentry-gms analyze`` (docs/stability.md, "Model sixdof")
DEFAULT_MODEL = "sixdof"
#: the models with an array-at-a-time path (analyze_batch: the dispersion)
BATCH_MODELS = ("thesis", "consistent", "sixdof")
#: the models that take the deck extended by impact theory and the actual dynamic pressure
ACTUAL_QBAR_MODELS = ("consistent", "sixdof")
#: model sixdof: batches of at most this many states name their eigenvalues state by state
FEW_NAMED_STATES = 6


class ModelChoiceError(InputError, ValueError):
    """An unknown model name (a parameter or CLI option)."""


#: the aero method of the thesis' deck (GhameAero has no ``method`` attribute)
THESIS_AERO_METHOD = "ghame_tables+least_squares_fit(thesis Sec. 4.3)"


class StabilityModel:
    """GHAME + MIL-F-8785C Class III Cat B stability model (fits precomputed at construction).

    model: "thesis" (default: the thesis' equations, App. A as printed)
    or "consistent" (stability/consistent.py: actual dynamic pressure in every derivative, trimmed
    Cm, V^2/r and path-angle terms, Ixz, CAP from one scaling with g0; force_scale and a6_cm are
    then "dynamic_pressure" and "trim" whatever is passed). ``default(model="consistent")`` also
    takes the deck extended by hypersonic impact theory (aero_extension.py).

    variant: "derived" (default) or "as_printed" second-order coefficients (longitudinal.py);
    force_scale: "thesis_1g" (App. A as printed, default) or "dynamic_pressure";
    atmosphere: the model giving d(ln rho)/dh for delta' (the sample's own density is used
    for rho); turning_point_tolerance: |separation| below which a pair is near a turning point;
    a6_cm: "deck" (A.6 as printed, default) or "trim" (Cm = 0 in A.6);
    perturbation: dispersed parameters of one draw (scalars), applied in evaluate/analyze."""

    def __init__(
        self,
        vehicle: Vehicle,
        aero: GhameAero,
        spec: hq.HqSpec,
        variant: str = "derived",
        force_scale: str = "thesis_1g",
        atmosphere: str = "ussa76",
        turning_point_tolerance: float = 0.01,
        a6_cm: str = "deck",
        perturbation: Perturbation = NOMINAL,
        model: str = "thesis",
    ):
        if model not in MODELS:
            raise ModelChoiceError(f"model {model!r}: must be one of {', '.join(MODELS)}")
        self.model_name = model
        if model in ACTUAL_QBAR_MODELS:
            force_scale, a6_cm = "dynamic_pressure", "trim"
        if variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}")
        if force_scale not in FORCE_SCALES:
            raise ValueError(f"force_scale must be one of {FORCE_SCALES}")
        self.vehicle = vehicle
        self.aero = aero
        self.aero_method = getattr(aero, "method", THESIS_AERO_METHOD)
        self.spec = spec
        self.variant = variant
        self.force_scale = force_scale
        if a6_cm not in A6_CM:
            raise ValueError(f"a6_cm must be one of {A6_CM}")
        self.a6_cm = a6_cm
        if perturbation.n_draws is not None:
            raise ValueError("perturbation: one parameter set (scalars); use analyze_batch")
        self.perturbation = perturbation
        self.atmosphere_name = atmosphere
        self.atmosphere = get_atmosphere(atmosphere)
        # d(ln rho)/dh of the atmosphere model tabulated once (analytic derivative of its smooth
        # density), linearly interpolated per call: 50 m spacing to 200 km, 1 km above.
        self._h_grid = np.concatenate(
            [np.arange(-1_000.0, 200_000.0, 50.0), np.arange(200_000.0, 1_000_001.0, 1_000.0)]
        )
        self._dlnrho_grid = self.atmosphere.density_gradient(
            self._h_grid
        ) / self.atmosphere.density(self._h_grid)
        self.tp_tol = float(turning_point_tolerance)
        opts = vehicle.aero_options
        self.alpha_valid = np.radians(opts.get("alpha_valid_deg", [-10.0, 60.0]))
        self.mach_valid = tuple(float(x) for x in opts.get("mach_valid", [0.2, 40.0]))
        self.rigid_body = (
            RigidBody(vehicle, aero, atmosphere=atmosphere) if model == "sixdof" else None
        )

    @classmethod
    def default(cls, **kwargs) -> StabilityModel:
        """GHAME from config/vehicles/ghame.yaml, its aero deck, MIL-F-8785C Class III Cat B."""
        vehicle = load_vehicle(kwargs.pop("vehicle_path", None))
        fit = vehicle.aero_options.get("fit_degree")
        aero_variant = kwargs.pop("aero_variant", None)
        if kwargs.get("model", "thesis") in ACTUAL_QBAR_MODELS:
            from reentry_gms.stability.aero_extension import PRIMARY, ExtendedGhameAero

            aero = ExtendedGhameAero(vehicle.aero_deck, aero_variant or PRIMARY, fit)
        else:
            aero = GhameAero(vehicle.aero_deck, fit)
        spec = hq.load_spec(kwargs.pop("spec_path", None))
        return cls(vehicle, aero, spec, **kwargs)

    # ------------------------------------------------------------------------------------------
    def _plausible(self, x: dict[str, float]) -> bool:
        """Fast gate for one sample: True when _check would find nothing (same limits)."""
        for name in INPUT_FIELDS:
            if not math.isfinite(x[name]):
                return False
        return (
            0.0 < x["speed"] <= MAX_SPEED
            and x["density"] >= 0.0
            and ALTITUDE_RANGE[0] <= x["altitude"] <= ALTITUDE_RANGE[1]
            and abs(x["flight_path_angle"]) <= math.pi / 2
            and self.alpha_valid[0] <= x["alpha"] <= self.alpha_valid[1]
            and self.mach_valid[0] <= x["mach"] <= self.mach_valid[1]
        )

    def _check(self, cols: dict[str, np.ndarray], missing: list[str]) -> list[list[str]]:
        n = len(cols["t"])
        reasons: list[list[str]] = [[] for _ in range(n)]
        for name in missing:
            for r in reasons:
                r.append(f"missing field '{name}'")
        for name in INPUT_FIELDS:
            if name in missing:
                continue
            bad = ~np.isfinite(cols[name])
            if bad.any():
                for i in np.flatnonzero(bad):
                    reasons[i].append(f"{name} is not finite ({cols[name][i]})")
        with np.errstate(invalid="ignore"):
            checks = [
                (cols["speed"] <= 0, "speed <= 0 m/s"),
                (cols["speed"] > MAX_SPEED, f"speed > {MAX_SPEED:.0f} m/s"),
                (cols["density"] < 0, "density < 0"),
                (
                    (cols["altitude"] < ALTITUDE_RANGE[0]) | (cols["altitude"] > ALTITUDE_RANGE[1]),
                    "altitude outside -1..1000 km",
                ),
                (np.abs(cols["flight_path_angle"]) > math.pi / 2, "|flight_path_angle| > 90 deg"),
                (
                    (cols["alpha"] < self.alpha_valid[0]) | (cols["alpha"] > self.alpha_valid[1]),
                    "alpha outside the extrapolation range "
                    f"{math.degrees(self.alpha_valid[0]):.0f}.."
                    f"{math.degrees(self.alpha_valid[1]):.0f} deg",
                ),
                (
                    (cols["mach"] < self.mach_valid[0]) | (cols["mach"] > self.mach_valid[1]),
                    f"Mach outside {self.mach_valid[0]}..{self.mach_valid[1]}",
                ),
            ]
        for mask, text in checks:
            if mask.any():
                for i in np.flatnonzero(mask):
                    reasons[i].append(text)
        return reasons

    def _derived(
        self,
        cols: dict[str, np.ndarray],
        missing: list[str],
        reference_length: float | None,
        perturbation: Perturbation,
    ) -> DerivedArrays:
        """Input checks, aero, second-order coefficients, App. A derivatives and both quartics:
        elementwise numpy, so (n_draws, n_samples) when the perturbation holds many draws."""
        n = len(cols["t"])
        scalar = n == 1 and perturbation.n_draws is None  # Python floats (the fast evaluate)
        if scalar and not missing:
            x1 = {k: float(v[0]) for k, v in cols.items()}
            reasons = [[]] if self._plausible(x1) else self._check(cols, missing)
        else:
            reasons = self._check(cols, missing)
        bad = np.array([bool(r) for r in reasons])
        if scalar:
            x = {k: _SAFE[k] if bad[0] else float(v[0]) for k, v in cols.items()}
        else:
            x = {k: np.where(bad, _SAFE[k], v) for k, v in cols.items()}
        veh = perturbation.vehicle(self.vehicle)
        lscale = (reference_length or veh.length) / veh.length
        with np.errstate(all="ignore"):
            aero = perturbation.aero(self.aero.coefficients(x["alpha"], x["mach"]), x["alpha"], veh)
            # d rho/dh = rho_sample * d(ln rho)/dh of the atmosphere model
            h = x["altitude"]
            dlnrho = np.interp(h, self._h_grid, self._dlnrho_grid)
            drho = x["density"] * (float(dlnrho) if scalar else dlnrho)
            so = second_order(
                veh,
                aero,
                x["speed"],
                x["density"],
                drho,
                h,
                x["flight_path_angle"],
                x["alpha"],
                self.variant,
            )
            cons = self.model_name in ACTUAL_QBAR_MODELS
            ld = longitudinal_derivatives(
                veh,
                aero,
                x["speed"],
                x["density"],
                h,
                x["mach"],
                self.force_scale,
                self.a6_cm,
                consistent.G0 if cons else None,
            )
            latd = lateral_derivatives(veh, aero, x["speed"], x["density"], h, self.force_scale)
            if self.rigid_body is not None:  # sixdof: the roots come from the rigid body
                w_lon = w_lat = np.zeros(4) if scalar else np.zeros(np.shape(so.p) + (4,))
            elif cons:
                gam = x["flight_path_angle"]
                latd = consistent.primed_lateral(latd, veh, gam)
                lift = consistent.lift_acceleration(veh, x["density"], x["speed"], aero.cl)
                w_lon = consistent.longitudinal_polynomial(ld, x["speed"], h, gam, lift)
            else:
                w_lon = longitudinal_polynomial(ld)
            if self.rigid_body is None:
                w_lat = lateral_polynomial(latd)
            qbar = 0.5 * x["density"] * x["speed"] ** 2
        return DerivedArrays(reasons, bad, x["xi"] * lscale, aero, so, ld, latd, w_lon, w_lat, qbar)

    def _core(
        self,
        cols: dict[str, np.ndarray],
        missing: list[str],
        reference_length: float | None,
        partials: bool = True,
    ) -> tuple[list[SampleResult], StabilityCoefficients]:
        if self.model_name == "sixdof":
            return self._core_sixdof(cols, missing, reference_length)
        n = len(cols["t"])
        d = self._derived(cols, missing, reference_length, self.perturbation)
        reasons, xi, aero, so, ld, latd = d.reasons, d.xi, d.aero, d.so, d.ld, d.latd
        qbar = d.dynamic_pressure
        with np.errstate(all="ignore"):
            self._result_reasons(d)
            w_lon = np.atleast_2d(d.w_lon)
            w_lat = np.atleast_2d(d.w_lat)
            ok = np.array([not r for r in reasons])
            w_all = np.concatenate([w_lon, w_lat])
            w_all[~np.isfinite(w_all)] = 0.0
            roots = _companion_roots(w_all)
            r_lon, r_lat = roots[:n], roots[n:]
        coeffs = StabilityCoefficients(
            t=np.asarray(cols["t"], dtype=float),
            xi=np.where(ok, xi, NAN),
            speed=np.asarray(cols["speed"], dtype=float),
            reference_length=self.vehicle.length,
            second_order=so,
            longitudinal=QuarticCoefficients(
                w_lon,
                r_lon,
                self._lon_partials(ld, cols, aero) if partials else {},
                ld,
            ),
            lateral=QuarticCoefficients(
                w_lat, r_lat, lateral_polynomial_partials(latd) if partials else {}, latd
            ),
            aero=aero,
            valid=ok,
        )
        results = [
            self._sample(
                i, cols, xi, so, ld, latd, w_lon, w_lat, r_lon, r_lat, aero, qbar, reasons[i]
            )
            for i in range(n)
        ]
        return results, coeffs

    def _core_sixdof(
        self, cols: dict[str, np.ndarray], missing: list[str], reference_length: float | None
    ) -> tuple[list[SampleResult], StabilityCoefficients]:
        """model: sixdof. P and the second-order coefficients as the consistent model; the
        modes from the eigenvectors of the rigid body's Jacobian about the trimmed reference
        (rigid_body.py, sixdof_modes.py); no Level where the reference cannot be trimmed."""
        n = len(cols["t"])
        d = self._derived(cols, missing, reference_length, self.perturbation)
        with np.errstate(all="ignore"):
            self._result_reasons(d)
        bank = _check_bank(cols.get("bank"), d.reasons)
        idx = np.array([i for i in range(n) if not d.reasons[i]], dtype=int)
        w_lon = np.full((n, 4), NAN)
        w_lat = np.full((n, 4), NAN)
        r_lon = np.full((n, 4), complex(NAN, NAN))
        r_lat = np.full((n, 4), complex(NAN, NAN))
        six: dict[int, tuple] = {}
        if idx.size:
            la = self._sixdof_linear(d, cols, bank, idx, self.perturbation, 1)
            ref = la.reference
            finite = np.isfinite(la.eigenvalues).all(axis=1)
            finite &= np.isfinite(la.participation).all(axis=(1, 2))
            # many states: the names array-at-a-time (identify's, tested), figures per state;
            # a few: identify() per state (the array path's fixed cost, ~0.2 ms, is about six
            # states' identify(), measured here)
            many = idx.size > FEW_NAMED_STATES
            named = identify_names(la.eigenvalues, la.participation) if many else None
            for k, i in enumerate(idx.tolist()):
                lam = la.eigenvalues[k]
                if not finite[k]:
                    d.reasons[i].append("non-finite 6-DOF linear model")
                    continue
                if named is None:
                    modes, names = identify_sixdof(lam, la.participation[k], self.tp_tol)
                else:
                    names = tuple(named[k])
                    modes = modes_of_names(lam.tolist(), names, self.tp_tol)
                lon = [*modes["short_period"].roots, *modes["phugoid"].roots]
                lat = [*modes["dutch_roll"].roots, *modes["roll"].roots]
                lat += [] if len(modes["roll"].roots) == 2 else list(modes["spiral"].roots)
                r_lon[i], r_lat[i] = lon, lat
                w_lon[i], w_lat[i] = _monic(lon), _monic(lat)
                result = SixDofResult(
                    trim=str(ref.trim[k]),
                    trim_reason=ref.trim_reason[k],
                    controls=tuple(ref.controls[k].tolist()),
                    controls_needed=tuple(ref.controls_needed[k].tolist()),
                    qbar=float(ref.qbar[k]),
                    height=modes.pop("height"),
                    eigenvalues=tuple(lam.tolist()),
                    mode_of_eigenvalue=names,
                )
                six[i] = (modes, result)
        ok = np.array([not r for r in d.reasons])
        coeffs = StabilityCoefficients(
            t=np.asarray(cols["t"], dtype=float),
            xi=np.where(ok, d.xi, NAN),
            speed=np.asarray(cols["speed"], dtype=float),
            reference_length=self.vehicle.length,
            second_order=d.so,
            longitudinal=QuarticCoefficients(w_lon, r_lon, {}, d.ld),
            lateral=QuarticCoefficients(w_lat, r_lat, {}, d.latd),
            aero=d.aero,
            valid=ok,
        )
        results = []
        for i in range(n):
            modes, result = six.get(i, (None, None))
            results.append(
                self._sample(
                    i,
                    cols,
                    d.xi,
                    d.so,
                    d.ld,
                    d.latd,
                    w_lon,
                    w_lat,
                    r_lon,
                    r_lat,
                    d.aero,
                    d.dynamic_pressure,
                    d.reasons[i],
                    modes=modes,
                    sixdof=result,
                )  # fmt: skip
            )
        return results, coeffs

    def _sixdof_linear(self, d: DerivedArrays, cols, bank, idx, perturbation, n_draws: int):
        """The rigid body's linear models of the samples idx under n_draws parameter sets
        (draw-major, n_draws * len(idx) states): the deck as the perturbation disperses it (d.aero)
        and the dispersed mass properties."""
        every = idx.size == len(cols["t"])  # no fancy indexing when every sample is valid
        sub = {k: np.asarray(cols[k], dtype=float) for k in REFERENCE_COLUMNS}
        sub["bank"] = np.asarray(bank, dtype=float)
        if not every:
            sub = {k: v[idx] for k, v in sub.items()}
        rb = self.rigid_body
        with np.errstate(all="ignore"):
            ref, atm, coef = rb.reference_inputs(sub)
            m = idx.size
            if perturbation is NOMINAL:
                mass = rb.mass_rows(n=m)
                if n_draws > 1:
                    ref, atm = np.tile(ref, n_draws), np.tile(atm, n_draws)
                    coef, mass = np.tile(coef, n_draws), np.tile(mass, n_draws)
            else:
                n = len(cols["t"])
                shape = (n_draws, n)
                aero = replace(
                    d.aero,
                    **{
                        f: np.broadcast_to(getattr(d.aero, f), shape)[:, idx]
                        for f in _AERO_ROW_FIELDS
                    },
                )
                coef = rb.perturbed_coefficients(coef, aero, perturbation, n_draws)
                veh = perturbation.vehicle(self.vehicle)
                mass = np.vstack(
                    [
                        np.broadcast_to(np.asarray(getattr(veh, f), float), shape)[:, idx].ravel()
                        for f in MASS_FIELDS
                    ]
                )
                ref, atm = np.tile(ref, n_draws), np.tile(atm, n_draws)
            return rb.linearise_inputs(ref, atm, coef, mass)

    def _analyze_batch_sixdof(self, traj: Trajectory, params: Perturbation) -> BatchAnalysis:
        """analyze_batch of model sixdof (the eigenvalues named per state by sixdof_modes)."""
        cols = self._columns(traj)
        n = len(cols["t"])
        d = self._derived(cols, [], traj.reference_length, params)
        n_draws = params.n_draws or 1
        shape = (n_draws, n)
        with np.errstate(all="ignore"):
            reasons = [list(r) for r in d.reasons]
            finite = np.isfinite(np.broadcast_to(d.so.p, shape)).all(axis=0)
            for i in np.flatnonzero(~finite):
                reasons[i].append("non-finite stability result")
        bank = _check_bank(cols.get("bank"), reasons)
        idx = np.array([i for i in range(n) if not reasons[i]], dtype=int)
        lam = np.full((n_draws, n, 9), complex(NAN, NAN))
        names = np.full((n_draws, n, 9), "", dtype=object)
        trimmed = np.zeros(shape, dtype=bool)
        if idx.size:
            la = self._sixdof_linear(d, cols, bank, idx, params, n_draws)
            m = idx.size
            ev = la.eigenvalues.reshape(n_draws, m, 9)
            nm = identify_names(la.eigenvalues, la.participation).reshape(n_draws, m, 9)
            lam[:, idx], names[:, idx] = ev, nm
            trimmed[:, idx] = (la.reference.trim == "trimmed").reshape(n_draws, m)
        sample_ok = np.array([not r for r in reasons], dtype=bool)
        return sixdof_batch.assemble(
            d, cols["t"], sample_ok, lam, names, trimmed, self.tp_tol, self.spec
        )

    def _result_reasons(self, d: DerivedArrays) -> None:
        """Adds to d.reasons (one parameter set) what makes a plausible state invalid: App.
        A's g/CL below CL_MIN_1G (thesis_1g), a non-finite result."""
        so, aero = d.so, d.aero
        with np.errstate(all="ignore"):
            if self.force_scale == "thesis_1g":
                low = np.atleast_1d(aero.cl < CL_MIN_1G) & ~d.bad
                for i in np.flatnonzero(low) if low.any() else ():
                    d.reasons[i].append(
                        f"CL {_g(aero.cl, i):.3g} < {CL_MIN_1G}: App. A qbar S/m = g/CL undefined"
                    )
            w_lon, w_lat = np.atleast_2d(d.w_lon), np.atleast_2d(d.w_lat)
            finite = np.isfinite(w_lon).all(axis=1) & np.isfinite(w_lat).all(axis=1)
            finite &= np.isfinite(so.omega1) & np.isfinite(so.omega0) & np.isfinite(so.p)
            for i in np.flatnonzero(~finite) if not finite.all() else ():
                if not d.reasons[i]:
                    d.reasons[i].append("non-finite stability result")

    def _lon_partials(self, ld, cols, aero) -> dict[str, np.ndarray]:
        if self.model_name in ACTUAL_QBAR_MODELS:
            v, rho = cols["speed"], cols["density"]
            lift = consistent.lift_acceleration(self.vehicle, rho, v, aero.cl)
            return consistent.longitudinal_polynomial_partials(
                ld, v, cols["altitude"], cols["flight_path_angle"], lift
            )
        return longitudinal_polynomial_partials(ld)

    def _sample(
        self, i, cols, xi, so, ld, latd, w_lon, w_lat, r_lon, r_lat, aero, qbar, reasons,
        modes: dict[str, ModeResult] | None = None, sixdof: SixDofResult | None = None,
    ):  # fmt: skip
        """One SampleResult; modes (sixdof: named from the eigenvectors) are identified from
        the quartics' roots when not given. No Level below the spec's dynamic pressure
        (reaction-control regime), nor where a sixdof reference is not trimmed (the trim
        reason in each mode's reason)."""
        t = float(cols["t"][i]) if math.isfinite(cols["t"][i]) else NAN
        if reasons:
            return _invalid(t, tuple(reasons))
        if modes is None:
            modes = identify_longitudinal(r_lon[i], self.tp_tol)
            modes.update(identify_lateral(r_lat[i], self.tp_tol))
        n_alpha = float(_g(ld.n_alpha, i))
        qbar = float(_g(qbar, i))
        applies = hq.assessment(qbar, self.spec)
        if applies.assessed and sixdof is not None and sixdof.trim != "trimmed":
            why = f"not assessed: {sixdof.trim_reason}"
            modes = {k: replace(modes[k], level=hq.NOT_ASSESSED, reason=why) for k in MODE_NAMES}
            applies = replace(applies, assessed=False, reason=why)
        else:
            modes = hq.rate_modes({k: modes[k] for k in MODE_NAMES}, n_alpha, self.spec, qbar)
        k1, k2 = complex(_g(so.k1, i)), complex(_g(so.k2, i))
        clock_tp = abs(separation(k1, k2)) < self.tp_tol
        derivs = {name: float(_g(getattr(ld, name), i)) for name in LONGITUDINAL_DERIVATIVES}
        derivs.update({name: float(_g(getattr(latd, name), i)) for name in LATERAL_DERIVATIVES})
        return SampleResult(
            valid=True,
            reasons=(),
            t=t,
            xi=float(_g(xi, i)),
            p=float(_g(so.p, i)),
            p_damping=float(_g(so.p_damping, i)),
            omega1=float(_g(so.omega1, i)),
            omega0=float(_g(so.omega0, i)),
            clock_roots=(k1, k2),
            clock_roots_per_s=(complex(_g(so.k1_per_s, i)), complex(_g(so.k2_per_s, i))),
            aero_extrapolated=bool(_g(aero.extrapolated, i)),
            turning_point=clock_tp or any(m.near_turning_point for m in modes.values()),
            modes=modes,
            overall_level=hq.overall_level(modes, self.spec),
            longitudinal_polynomial=tuple(float(v) for v in w_lon[i]),
            lateral_polynomial=tuple(float(v) for v in w_lat[i]),
            derivatives=derivs,
            n_alpha=n_alpha,
            aero_outside_validity=bool(_g(aero.outside_validity, i)),
            sixdof=sixdof,
            dynamic_pressure=qbar,
            hq_assessed=applies.assessed,
            hq_reason=applies.reason,
        )

    # ------------------------------------------------------------------------------------------
    def evaluate(
        self, sample: Mapping[str, float], reference_length: float | None = None
    ) -> SampleResult:
        """One flight state (trajectory column names, SI) -> SampleResult. Never raises.

        reference_length [m]: the l of the sample's xi (default: this vehicle's l); xi is
        rescaled to the vehicle's l."""
        try:
            cols: dict[str, np.ndarray] = {}
            missing: list[str] = []
            for name in INPUT_FIELDS:
                v = sample.get(name) if hasattr(sample, "get") else None
                if v is None:
                    missing.append(name)
                    v = NAN
                try:
                    cols[name] = np.array([float(v)])
                except (TypeError, ValueError):
                    cols[name] = np.array([NAN])
            bank = sample.get("bank") if hasattr(sample, "get") else None
            if bank is not None and self.rigid_body is not None:
                try:
                    cols["bank"] = np.array([float(bank)])
                except (TypeError, ValueError):
                    cols["bank"] = np.array([NAN])
            return self._core(cols, missing, reference_length, partials=False)[0][0]
        except Exception as exc:  # the live API must never raise
            t = NAN
            try:
                t = float(sample["t"])
            except Exception:
                pass
            return _invalid(t, (f"internal error: {type(exc).__name__}: {exc}",))

    def analyze(self, traj: Trajectory) -> TrajectoryAnalysis:
        """Every sample of a Trajectory, vectorised; numbers identical to evaluate() per sample."""
        cols = self._columns(traj)
        results, coeffs = self._core(cols, [], traj.reference_length)
        return TrajectoryAnalysis(results, coeffs, self)

    def _columns(self, traj: Trajectory) -> dict[str, np.ndarray]:
        cols = {name: np.asarray(traj.data[name], dtype=float) for name in INPUT_FIELDS}
        if self.rigid_body is not None and "bank" in traj.data:
            cols["bank"] = np.asarray(traj.data["bank"], dtype=float)
        return cols

    def p_along(self, traj: Trajectory) -> PAlong:
        """P (Eq. 4.29) and its validity along a Trajectory without the modes: the numbers of
        analyze().p and .valid (the same input checks and formulas; model sixdof: its bank
        check too, not the rigid body, which gives the modes). The predictor's bars need P only."""
        cols = self._columns(traj)
        d = self._derived(cols, [], traj.reference_length, self.perturbation)
        with np.errstate(all="ignore"):
            self._result_reasons(d)
        if self.rigid_body is not None:
            bank = cols.get("bank")
            for i in range(len(d.reasons)):
                if bank is None or not (math.isfinite(bank[i]) and abs(bank[i]) <= math.pi):
                    d.reasons[i].append("bank")
        valid = np.array([not r for r in d.reasons], dtype=bool)
        p = np.broadcast_to(np.asarray(d.so.p, dtype=float), valid.shape)
        return PAlong(np.asarray(cols["t"], dtype=float), np.where(valid, p, NAN), valid)

    def analyze_batch(self, traj: Trajectory, params: Perturbation | None = None) -> BatchAnalysis:
        """Every sample of a Trajectory under every parameter set of ``params`` (arrays of shape
        (n_draws,) or (n_draws, n_samples); None: this model's own, one draw), array-at-a-time:
        results (n_draws, n_samples), equal to evaluate() per sample and draw (tested)."""
        params = self.perturbation if params is None else params
        if self.rigid_body is not None:
            return self._analyze_batch_sixdof(traj, params)
        cols = {name: np.asarray(traj.data[name], dtype=float) for name in INPUT_FIELDS}
        d = self._derived(cols, [], traj.reference_length, params)
        shape = (params.n_draws or 1, len(cols["t"]))
        cl_min = CL_MIN_1G if self.force_scale == "thesis_1g" else None
        return assemble(d, cols["t"], shape, cl_min, self.tp_tol, self.spec)

    def analyze_states(self, traj: Trajectory) -> list[SampleResult]:
        """Every sample of a Trajectory as SampleResults through the array path of
        analyze_batch (quartic roots in closed form, modes and Levels elementwise) instead of
        analyze()'s per-sample identification and rating: the live analyzer's catch-up batches.
        Equal to evaluate() per sample (tests/core/test_stability_batch.py, 1e-12), except that
        ModeResult.reason and .criteria (the per-criterion texts) are left empty.
        model sixdof: analyze()'s results (its modes come from eigenvectors, per sample)."""
        if self.rigid_body is not None:
            return self.analyze(traj).results
        cols = {name: np.asarray(traj.data[name], dtype=float) for name in INPUT_FIELDS}
        n = len(cols["t"])
        d = self._derived(cols, [], traj.reference_length, self.perturbation)
        cl_min = CL_MIN_1G if self.force_scale == "thesis_1g" else None
        b = assemble(d, cols["t"], (1, n), cl_min, self.tp_tol, self.spec)
        self._result_reasons(d)
        mode_lists = {name: _mode_results(m, b.levels[name][0]) for name, m in b.modes.items()}

        def per_sample(x, shape=(n,)) -> list:  # Python values per sample (cheap to index)
            return np.broadcast_to(x, shape).tolist()

        w_lon, w_lat = per_sample(d.w_lon, (n, 4)), per_sample(d.w_lat, (n, 4))
        k = per_sample(np.stack([d.so.k1, d.so.k2], axis=-1), (n, 2))
        k_s = b.clock_roots[0].tolist()
        lon = {name: per_sample(getattr(d.ld, name)) for name in LONGITUDINAL_DERIVATIVES}
        lat = {name: per_sample(getattr(d.latd, name)) for name in LATERAL_DERIVATIVES}
        row = {
            f: getattr(b, f)[0].tolist()
            for f in ("p", "p_damping", "omega1", "omega0", "n_alpha", "overall_level")
        }
        tp, xi = b.turning_point[0].tolist(), per_sample(d.xi)
        qbar = per_sample(d.dynamic_pressure)
        extrapolated = per_sample(b.aero_extrapolated)
        outside = per_sample(d.aero.outside_validity)
        out = []
        for i in range(n):
            t = float(cols["t"][i]) if math.isfinite(cols["t"][i]) else NAN
            if d.reasons[i]:
                out.append(_invalid(t, tuple(d.reasons[i])))
                continue
            out.append(
                SampleResult(
                    valid=True,
                    reasons=(),
                    t=t,
                    xi=xi[i],
                    p=row["p"][i],
                    p_damping=row["p_damping"][i],
                    omega1=row["omega1"][i],
                    omega0=row["omega0"][i],
                    clock_roots=(complex(k[i][0]), complex(k[i][1])),
                    clock_roots_per_s=(k_s[i][0], k_s[i][1]),
                    aero_extrapolated=bool(extrapolated[i]),
                    turning_point=bool(tp[i]),
                    modes={name: ms[i] for name, ms in mode_lists.items()},
                    overall_level=int(row["overall_level"][i]),
                    longitudinal_polynomial=tuple(w_lon[i]),
                    lateral_polynomial=tuple(w_lat[i]),
                    derivatives={
                        **{name: v[i] for name, v in lon.items()},
                        **{name: v[i] for name, v in lat.items()},
                    },
                    n_alpha=row["n_alpha"][i],
                    aero_outside_validity=bool(outside[i]),
                    dynamic_pressure=qbar[i],
                    **_assessment_fields(hq.assessment(qbar[i], self.spec)),
                )
            )
        return out

    def coefficients(self, traj: Trajectory) -> StabilityCoefficients:
        """The coefficient arrays (omega1/omega0 with partials, quartics with partials) only."""
        return self.analyze(traj).coefficients


def _check_bank(bank, reasons: list[list[str]]) -> np.ndarray:
    """The bank column (model sixdof needs it), its problems added to reasons per sample."""
    n = len(reasons)
    if bank is None:
        for r in reasons:
            r.append("missing field 'bank'")
        return np.full(n, NAN)
    bad = ~np.isfinite(bank) | (np.abs(bank) > math.pi)
    for i in np.flatnonzero(bad):
        reasons[i].append(f"bank is not finite or |bank| > 180 deg ({bank[i]})")
    return bank


#: the AeroCoefficients fields the rigid body's coefficient rows take from the dispersed deck
_AERO_ROW_FIELDS = (
    *DECK_FIELDS,
    *(f + s for f in TOTAL_FIELDS for s in ("_alpha", "_mach")),
)


def _monic(roots: list[complex]) -> list[float]:
    """[w3, w2, w1, w0] of prod (s - k) over four roots (conjugate pairs: real)."""
    c = [1.0 + 0j]
    for k in roots:
        c = [a - k * b for a, b in zip(c + [0j], [0j] + c, strict=True)]
    return [x.real for x in c[1:]]


def _assessment_fields(a: hq.Assessment) -> dict:
    return {"hq_assessed": a.assessed, "hq_reason": a.reason}


def _g(x, i: int):
    """Element i of a per-sample array, or the value itself on the scalar path."""
    return x[i] if isinstance(x, np.ndarray) and x.ndim else x


def _mode_results(m: ModeArrays, levels: np.ndarray) -> list[ModeResult]:
    """Row 0 of a batch mode (shape (1, n)) as n ModeResults (a single real root: one root)."""
    real = KIND_CODES["real"]
    rows = zip(
        m.kind[0].tolist(),
        m.roots[0].tolist(),
        *(getattr(m, f)[0].tolist() for f in ("zeta", "omega_n", "zeta_omega_n")),
        *(getattr(m, f)[0].tolist() for f in ("time_constant", "time_to_double")),
        m.near_turning_point[0].tolist(),
        m.separation[0].tolist(),
        levels.tolist(),
        strict=True,
    )
    return [
        ModeResult(
            m.name,
            KIND_NAMES.get(kind, "real"),
            (r[0],) if kind == real else (r[0], r[1]),
            zeta,
            wn,
            zw,
            tc,
            t2,
            near,
            sep,
            level,
        )  # fmt: skip
        for kind, r, zeta, wn, zw, tc, t2, near, sep, level in rows
    ]


def _invalid(t: float, reasons: tuple[str, ...]) -> SampleResult:
    return SampleResult(
        valid=False,
        reasons=reasons,
        t=t,
        xi=NAN,
        p=NAN,
        p_damping=NAN,
        omega1=NAN,
        omega0=NAN,
        clock_roots=(complex(NAN, NAN), complex(NAN, NAN)),
        clock_roots_per_s=(complex(NAN, NAN), complex(NAN, NAN)),
        aero_extrapolated=False,
        turning_point=False,
        modes={},
        overall_level=0,
        longitudinal_polynomial=(NAN, NAN, NAN, NAN),
        lateral_polynomial=(NAN, NAN, NAN, NAN),
    )


@dataclass(frozen=True)
class PAlong:
    """StabilityModel.p_along: t [s], p [-] (nan where not valid), valid (bool), per sample."""

    t: np.ndarray
    p: np.ndarray
    valid: np.ndarray


class TrajectoryAnalysis:
    """Batch results: ``results`` (list of SampleResult) and arrays t, xi, p, p_damping, omega1,
    omega0, valid, overall_level, aero_extrapolated, turning_point; ``mode_array(mode, field)``;
    ``coefficients`` for the GMS analysis; ``turning_points`` events; Level-3-or-worse intervals."""

    def __init__(self, results: list[SampleResult], coefficients: StabilityCoefficients, model):
        self.results = results
        self.coefficients = coefficients
        self.model = model
        self.t = np.array([r.t for r in results])
        self.xi = np.array([r.xi for r in results])
        self.valid = np.array([r.valid for r in results])
        for name in ("p", "p_damping", "omega1", "omega0", "n_alpha"):
            setattr(self, name, np.array([getattr(r, name) for r in results]))
        self.overall_level = np.array([r.overall_level for r in results])
        self.aero_extrapolated = np.array([r.aero_extrapolated for r in results])
        self.aero_outside_validity = np.array([r.aero_outside_validity for r in results])
        self.turning_point = np.array([r.turning_point for r in results])

    def __len__(self) -> int:
        return len(self.results)

    def mode_array(self, mode: str, field_name: str) -> np.ndarray:
        """One ModeResult field along the trajectory (nan / 0 / False where not valid)."""
        out = []
        for r in self.results:
            m = r.modes.get(mode)
            if m is None:
                out.append(0 if field_name == "level" else NAN)
            else:
                out.append(getattr(m, field_name))
        return np.array(out)

    def mode_roots(self, mode: str) -> np.ndarray:
        """(N, 2) complex roots of a mode (single real roots padded with nan)."""
        out = np.full((len(self), 2), complex(NAN, NAN))
        for i, r in enumerate(self.results):
            m = r.modes.get(mode)
            if m is not None:
                out[i, : len(m.roots)] = m.roots
        return out

    def p_minimum(self) -> tuple[float, float]:
        """(min P, its mission time [s]) over valid samples."""
        p = np.where(self.valid, self.p, np.inf)
        i = int(np.argmin(p))
        return float(self.p[i]), float(self.t[i])

    def level3_or_worse_intervals(self) -> dict[str, list[tuple[float, float]]]:
        """Per mode and "overall": maximal runs of consecutive samples with level >= 3
        (3 or 4), as (t_first, t_last) [s]."""
        out: dict[str, list[tuple[float, float]]] = {}
        series = {m: self.mode_array(m, "level") for m in MODE_NAMES}
        series["overall"] = self.overall_level
        for name, lev in series.items():
            mask = np.asarray(lev) >= 3
            runs: list[tuple[float, float]] = []
            start = None
            for i, flag in enumerate(mask):
                if flag and start is None:
                    start = i
                if not flag and start is not None:
                    runs.append((float(self.t[start]), float(self.t[i - 1])))
                    start = None
            if start is not None:
                runs.append((float(self.t[start]), float(self.t[-1])))
            out[name] = runs
        return out

    @property
    def turning_points(self) -> list[TurningPointEvent]:
        """Complex <-> real changes of every pair (short_period, phugoid, dutch_roll, the lateral
        roll-spiral pair, and the second-order clock roots "second_order"), in time order."""
        events: list[TurningPointEvent] = []
        for mode in ("short_period", "phugoid", "dutch_roll"):
            events += turning_point_events(
                self.t, self.xi, self.mode_array(mode, "separation"), self.valid, mode
            )
        rs = np.array(
            [
                separation(r.modes["roll"].roots[0], r.modes["spiral"].roots[-1])
                if r.valid and r.modes["roll"].kind == "real"
                else (r.modes["roll"].separation if r.valid else NAN)
                for r in self.results
            ]
        )
        events += turning_point_events(self.t, self.xi, rs, self.valid, "roll_spiral")
        ck = np.array([separation(*r.clock_roots) if r.valid else NAN for r in self.results])
        events += turning_point_events(self.t, self.xi, ck, self.valid, "second_order")
        return sorted(events, key=lambda e: e.t)


def load_model(path: Path | None = None) -> StabilityModel:
    """StabilityModel.default() with an optional vehicle file."""
    return StabilityModel.default(vehicle_path=path)
