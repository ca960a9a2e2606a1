"""The rigid-body model's modes checked against JSBSim at points of the entry.

    python -m reentry_gms.validation.jsbsim_check [--points 300 715 1000 1200 1700] [--json F]

Per point (a trajectory row):

1. **Same state, two implementations.** ``rigid_body.RigidBody.linearise`` (CasADi Jacobian of
   the project's 6-DOF equations, its trim) and JSBSim's finite-difference linearisation of its
   own equations of motion (``JsbsimGhame.linearise_path``) at that reference, in the same nine
   variables; eigenvalues paired by least relative distance (``linear_sum_assignment``), named
   by the rigid-body model. The aircraft is tabulated for each point on a 0.1 deg x 0.1 Mach grid
   around it whose breakpoints include the deck's nodes (JSBSim interpolates linearly: its
   slopes are the secants of a 0.1 deg cell).
2. **Free response.** Three JSBSim runs from the reference with alpha + 0.1 deg, beta + 0.1 deg,
   p + 0.01 deg/s, minus the unperturbed run, in the same nine variables; the modes fitted by
   ``modal_fit.fit_modes`` (roots drifting linearly with time, amplitudes per channel and run)
   on alpha, beta, q and r, for the modes of which the window holds at least half a period
   (oscillatory) or time constant (real), reported for the oscillatory modes of which it holds
   two periods (the real roots' fits are degenerate over these windows), with a quadratic
   background for the slower ones
   (not fitted: the reference changes on their own time scale). The entry is not an
   equilibrium: the reference decelerates and, at the trajectory's bank, climbs (GHAME is not
   the Orbiter that flew it), so JSBSim's own roots move during the window. The response runs
   therefore start from the same state in level flight (gamma = 0) with the bank that holds it
   (gamma_dot = 0 of the rigid-body equations, where the lift can), and the window ends before a
   divergent root has grown the perturbation 5x (so that its quadratic terms, e^(2 k t),
   stay small); the fitted root at
   mid-window is compared with JSBSim's linearisation along its own unperturbed run (mean over
   the window, and its range).

The JSBSim side uses the project's atmosphere (JSBSim's override properties) and Earth (sphere,
no rotation, inverse-square gravity): see ``jsbsim_aircraft`` and ``jsbsim_run``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import brentq, linear_sum_assignment

from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import config_dir
from reentry_gms.stability.model import StabilityModel
from reentry_gms.stability.rigid_body import RigidBody
from reentry_gms.validation.jsbsim_aircraft import write_aircraft
from reentry_gms.validation.jsbsim_run import BodyState, JsbsimGhame, path_state
from reentry_gms.validation.modal_fit import fit_modes

DEFAULT_POINTS = (300.0, 715.0, 1000.0, 1200.0, 1700.0)
PERTURBATIONS = (("alpha", 3, math.radians(0.1)), ("beta", 4, math.radians(0.1)),
                 ("p", 6, math.radians(0.01)))  # fmt: skip
GRID_STEP = 0.1  # [deg] and [-] (Mach)
MIN_WINDOW, MAX_WINDOW = 30.0, 300.0  # [s]
#: a fitted root is reported when the window holds this many periods; real roots are modelled
#: but not reported: over the windows the entry allows (1.5-5 time constants) their fits merge
#: with the background or with each other (measured at 300, 715, 1000 s)
REPORTED = {False: math.inf, True: 2.0}
MAX_GROWTH = 5.0  # the window ends before a divergent root has grown the perturbation 5x
CYCLES = 4.0  # periods of the fastest oscillatory mode in the response window
#: the fitted channels (rigid_body.STATE_NAMES indices alpha, beta, q, r: the fast modes show
#: there; V, gamma, h and mu are dominated by the modes slower than the window) and the degree
#: of the background polynomial that stands for those slower modes
FIT_CHANNELS = (3, 4, 7, 8)
POLY_DEGREE = 2


def _time_scales(k: complex) -> float:
    """Periods (oscillatory) or time constants (real) per second of a root [1/s]."""
    return abs(k.imag) / (2 * math.pi) if k.imag > 0 else abs(k.real)


@dataclass(frozen=True)
class ModeRow:
    """One mode at one point: the rigid-body root [1/s], JSBSim's linearised root and their
    relative difference |dk|/|k|; the fit: the fitted root at mid-window, its standard errors,
    JSBSim's linearised root along its run (mean, and the min..max of real and imaginary parts)
    and the fit's relative difference to that mean (None when the window cannot resolve it);
    consistent: the root of the former default model (``model: consistent``, 4 + 4 states) for
    the same mode, for comparison (None: it has no such mode)."""

    name: str
    sixdof: complex
    jsbsim_linear: complex
    relative_difference: float
    fit: complex | None = None
    fit_stderr: tuple[float, float] | None = None
    jsbsim_linear_window_mean: complex | None = None
    jsbsim_linear_window_range: tuple[float, float, float, float] | None = None
    fit_relative_difference: float | None = None
    consistent: complex | None = None


@dataclass(frozen=True)
class PointResult:
    """One point: t [s], trim status, JSBSim's rotational residual at the rigid-body trim
    (pdot, qdot, rdot [rad/s^2], alphadot, betadot [rad/s]), the response window [s], the bank
    of the response runs [rad] and how the reference drifted over it (qbar end/start), the fit's
    relative residual, and the modes; where a root diverges faster than the window resolves:
    growth_rate [1/s], the slope of ln |response| of the beta run over the window's second half,
    and growth_rate_linear, the largest real root of JSBSim's linearisation at the start."""

    t: float
    trim: str
    residual: dict[str, float]
    window: float
    response_bank: float
    qbar_ratio: float
    fit_residual: float
    modes: list[ModeRow] = field(default_factory=list)
    growth_rate: float | None = None
    growth_rate_linear: float | None = None


def _grid(center: float, below: float, above: float, low: float) -> np.ndarray:
    lo = max(low, math.floor(center - below))
    return np.round(np.arange(lo, math.ceil(center + above) + 1e-9, GRID_STEP), 10)


def _pair(reference: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Index into ``other`` of each root of ``reference`` (least total relative distance)."""
    cost = np.abs(reference[:, None] - other[None, :]) / np.abs(reference)[:, None]
    rows, cols = linear_sum_assignment(cost)
    out = np.empty(reference.size, dtype=int)
    out[rows] = cols
    return out


def _upper(names, roots) -> dict[str, complex]:
    """name -> root with Im >= 0 (one per complex pair; a mode made of two real roots, as the
    dutch roll split into a divergence and a subsidence, gives "name" and "name (2)")."""
    out: dict[str, complex] = {}
    for n, k in sorted(zip(names, roots, strict=True), key=lambda nk: -nk[1].real):
        if k.imag < 0 or (k.imag > 0 and n in out):
            continue
        key = n if n not in out else f"{n} (2)"
        out[key] = complex(k)
    return out


def holding_bank(rb: RigidBody, sample: dict) -> float | None:
    """|bank| [rad] at which the trimmed reference has gamma_dot = 0 (None if no bank can)."""

    def gamma_dot(mu: float) -> float:
        ref = rb.linearise(dict(sample, bank=-mu)).reference
        return float(np.asarray(rb.rhs(0.0, np.asarray(ref.x0, dtype=float), ref))[1])

    lo, hi = gamma_dot(0.0), gamma_dot(math.pi / 2)
    if lo > 0.0 > hi:
        return brentq(gamma_dot, 0.0, math.pi / 2, xtol=1e-10)
    return None


def check_point(
    rb: RigidBody,
    sample: dict,
    workdir: Path,
    dt: float = 1.0 / 200.0,
    fit: bool = True,
    consistent: StabilityModel | None = None,
) -> PointResult:
    """The comparison of the module docstring at one trajectory row (``consistent``: also list
    that model's roots)."""
    lin = rb.linearise(sample)
    ref = lin.reference
    alpha0, mach0 = math.degrees(sample["alpha"]), float(sample["mach"])
    files = write_aircraft(
        workdir / f"t{sample['t']:.0f}",
        rb.vehicle,
        rb.aero,
        _grid(alpha0, 4.0, 4.0, -3.0),
        _grid(mach0, 8.0, 1.0, 0.4),
        controls=rb.controls,
    )
    sim = JsbsimGhame(files, dt=dt)
    heading = float(sample["heading"])
    x0 = np.asarray(ref.x0, dtype=float)
    start = BodyState.from_reference(x0, ref.controls, ref.moment_rcs, heading)
    residual = sim.rotational_residual(start)
    a_jsb = sim.linearise_path(x0, ref.controls, ref.moment_rcs, heading)
    ev_jsb = np.linalg.eigvals(a_jsb)
    idx = _pair(lin.eigenvalues, ev_jsb)
    names = lin.mode_of_eigenvalue
    six = _upper(names, lin.eigenvalues)
    jsb = _upper(names, ev_jsb[idx])
    old = {}
    if consistent is not None:
        res = consistent.evaluate(sample)
        old = {n: complex(max(m.roots, key=lambda k: k.imag)) for n, m in res.modes.items()}
    rows = {
        n: ModeRow(n, six[n], jsb[n], abs(jsb[n] - six[n]) / abs(six[n]), consistent=old.get(n))
        for n in six
    }
    window = bank = qbar_ratio = fit_resid = float("nan")
    if fit:
        # level flight (gamma = 0) with the bank that holds it: JSBSim's run stays near the
        # reference's qbar (the entry's own descent would change the density 2-30x in a window)
        level = dict(sample, flight_path_angle=0.0)
        mu = holding_bank(rb, level)
        fsample = dict(level, bank=-mu) if mu is not None else level
        flin = rb.linearise(fsample)
        fref = flin.reference
        bank = float(fsample["bank"])
        fx0 = np.asarray(fref.x0, dtype=float)
        a0 = sim.linearise_path(fx0, fref.controls, fref.moment_rcs, heading)
        ev0 = np.linalg.eigvals(a0)
        guesses = _upper(flin.mode_of_eigenvalue, ev0[_pair(flin.eigenvalues, ev0)])
        w_fast = max(abs(k.imag) for k in guesses.values())
        window = float(np.clip(CYCLES * 2 * math.pi / w_fast, MIN_WINDOW, MAX_WINDOW))
        fastest_growth = max(k.real for k in guesses.values())
        if fastest_growth * window > math.log(MAX_GROWTH):  # keep the perturbation small (linear)
            window = math.log(MAX_GROWTH) / fastest_growth
        sample_dt = min(0.1, 2 * math.pi / w_fast / 40.0, window / 200.0)
        s_nom = BodyState.from_reference(fx0, fref.controls, fref.moment_rcs, heading)
        nom = sim.fly(s_nom, window, sample_dt)
        p_nom = np.array([path_state(nom.state(k)) for k in range(nom.t.size)])
        responses = []
        for _, j, d in PERTURBATIONS:
            x = fx0.copy()
            x[j] += d
            run = sim.fly(
                BodyState.from_reference(x, fref.controls, fref.moment_rcs, heading),
                window,
                sample_dt,
            )
            responses.append(
                np.array([path_state(run.state(k)) for k in range(run.t.size)]) - p_nom
            )
        # modelled: every mode with half a period (time constant) in the window; reported: two
        resolved = {n: k for n, k in guesses.items() if _time_scales(k) * window >= 0.5}
        q = nom.channels["dynamic_pressure"]
        qbar_ratio = float(q[-1] / q[0])
        top = max(guesses.values(), key=lambda k: k.real)
        growth = growth_lin = None
        if top.real * window >= 1.0:
            half = nom.t >= window / 2
            norm = np.linalg.norm(
                responses[1][:, list(FIT_CHANNELS)]
                / np.max(np.abs(responses[1][:, list(FIT_CHANNELS)]), axis=0),
                axis=1,
            )
            growth = float(np.polyfit(nom.t[half], np.log(norm[half]), 1)[0])
            growth_lin = float(top.real)
        if not resolved:  # every mode slower than the window: nothing to fit
            return PointResult(
                float(sample["t"]), str(ref.trim), residual, window, bank, qbar_ratio,
                float("nan"), list(rows.values()), growth, growth_lin,
            )  # fmt: skip
        channels = list(FIT_CHANNELS)
        result = fit_modes(
            nom.t, [r[:, channels] for r in responses], resolved, poly_degree=POLY_DEGREE
        )
        fit_resid = result.fit_residual
        # JSBSim's roots along its own unperturbed run
        along = []
        for k in np.linspace(0, nom.t.size - 1, 7).astype(int):
            st = nom.state(k)
            ak = sim.linearise_path(path_state(st), fref.controls, fref.moment_rcs, st.euler[2])
            ek = np.linalg.eigvals(ak)
            along.append(_upper(flin.mode_of_eigenvalue, ek[_pair(flin.eigenvalues, ek)]))
        for n, m in result.modes.items():
            if n not in rows or _time_scales(guesses[n]) * window < REPORTED[guesses[n].imag > 0]:
                continue
            k = m.root
            mid = complex(k.real + m.sigma1 * window / 2, k.imag + m.omega1 * window / 2)
            vals = np.array([a[n] for a in along])
            mean = complex(vals.mean())
            rng = (vals.real.min(), vals.real.max(), vals.imag.min(), vals.imag.max())
            rows[n] = ModeRow(
                **{
                    **asdict(rows[n]),
                    "fit": mid,
                    "fit_stderr": (m.sigma0_stderr, m.omega0_stderr),
                    "jsbsim_linear_window_mean": mean,
                    "jsbsim_linear_window_range": tuple(float(x) for x in rng),
                    "fit_relative_difference": abs(mid - mean) / abs(mean),
                }
            )
    return PointResult(
        float(sample["t"]), str(ref.trim), residual, window, bank, qbar_ratio, fit_resid,
        list(rows.values()), growth, growth_lin,
    )  # fmt: skip


def run_check(
    points=DEFAULT_POINTS, trajectory: Path | None = None, dt: float = 1.0 / 200.0
) -> list[PointResult]:
    """check_point at the trajectory rows nearest each time of ``points`` [s]."""
    path = trajectory or config_dir() / "trajectories" / "orbiter049_min_heat.csv"
    data = load_trajectory(path).data
    rb = RigidBody.default()
    cons = StabilityModel.default(model="consistent")
    out = []
    with tempfile.TemporaryDirectory(prefix="jsbsim_check_") as tmp:
        for t in points:
            i = int(np.argmin(np.abs(data["t"] - t)))
            sample = {k: float(v[i]) for k, v in data.items()}
            out.append(check_point(rb, sample, Path(tmp), dt, consistent=cons))
    return out


def _c(k: complex | None) -> str:
    if k is None:
        return "-"
    return f"{k.real:+.5f}" if k.imag == 0 else f"{k.real:+.5f} ± {k.imag:.5f}i"


def markdown(results: list[PointResult]) -> str:
    """The docs' table."""
    lines = [
        "| t [s] | trim | mode | `consistent` (old) | rigid body (CasADi) | JSBSim linearised | "
        "rel. diff | window [s] | JSBSim fit (mid-window) | JSBSim linearised along the run "
        "(mean) | fit rel. diff |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        for m in r.modes:
            fd = "-" if m.fit_relative_difference is None else f"{m.fit_relative_difference:.2e}"
            lines.append(
                f"| {r.t:.0f} | {r.trim} | {m.name} | {_c(m.consistent)} | {_c(m.sixdof)} | "
                f"{_c(m.jsbsim_linear)} | "
                f"{m.relative_difference:.1e} | {r.window:.0f} | {_c(m.fit)} | "
                f"{_c(m.jsbsim_linear_window_mean)} | {fd} |"
            )
    return "\n".join(lines)


def _jsonable(x):
    if isinstance(x, complex):
        return [x.real, x.imag]
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.floating | float):
        return float(x)
    return x


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=float, nargs="+", default=list(DEFAULT_POINTS))
    ap.add_argument("--json", type=Path, default=None, help="write the results as JSON here")
    args = ap.parse_args(argv)
    results = run_check(args.points)
    print(markdown(results))
    for r in results:
        res = ", ".join(f"{k} {v:.1e}" for k, v in r.residual.items())
        print(
            f"t={r.t:.0f} s: JSBSim residual at the trim: {res}; response bank "
            f"{math.degrees(r.response_bank):.1f} deg, qbar end/start {r.qbar_ratio:.3f}, "
            f"fit residual {r.fit_residual:.2e}"
            + (
                f"; divergence: growth rate of the response {r.growth_rate:+.4f} 1/s, "
                f"JSBSim's linearised root {r.growth_rate_linear:+.4f} 1/s"
                if r.growth_rate is not None
                else ""
            )
        )
    if args.json:
        args.json.write_text(json.dumps([_jsonable(asdict(r)) for r in results], indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
