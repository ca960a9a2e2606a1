"""JSBSim flying the generated GHAME (``jsbsim_aircraft``) from a flight state of the entry: initial
conditions, the project's atmosphere, time histories and JSBSim's own finite-difference
linearisation. SI in and out; JSBSim's imperial properties are converted here only.

**Atmosphere.** JSBSim's standard atmosphere is the 1976 standard up to 86 km and extrapolates its
last layer above (our entry starts at 122 km). JSBSim reads ``atmosphere/override/density``,
``.../temperature`` and ``.../pressure`` when they exist (FGAtmosphere::Calculate), so before
every step this driver writes the project's USSA76 (``reentry_gms.atmosphere``) at the altitude
the step will reach (h + hdot dt: JSBSim's Propagate runs before its Atmosphere in a frame). The
vehicle then flies the project's density, and JSBSim's Mach comes from the project's temperature
(sqrt(1.4 R T)). ``project_atmosphere=False`` leaves JSBSim's own atmosphere (below 86 km).

**Earth.** The aircraft file's planet is the project's sphere without rotation; this driver selects
JSBSim's inverse-square gravity (``simulation/gravity-model`` 0). Latitude and longitude start at 0
(on a non-rotating sphere the modes do not depend on where, nor on the heading).

**Integration.** JSBSim's default integrators are first order for the rotational rates
(rectangular Euler); here every integrator is Adams-Bashforth 4, dt = ``dt`` (default 1/200 s).

**Reference state** (``ReferenceState``): altitude, speed, flight-path angle, heading, alpha,
sideslip and bank about the velocity vector (the trajectory's bank, mu). The body attitude is
C_bn = R2(alpha) R3(-beta) R1(mu) R2(gamma) R3(chi) (aerospace 3-2-1 Euler angles from it); the
body rates are those of the wind frame that hold alpha and beta (alphadot = betadot = 0 in JSBSim's
own equations, wind-axis roll rate 0), and ``aero/cm-control`` is set so that qdot = 0: the
reference trimmed by a pitching-moment control that scales with qbar.

**Linearisation** (``linearise``): central differences of JSBSim's state derivatives (its
FGAccelerations / FGAuxiliary outputs after ``run_ic`` with integration suspended), over the
9 states x = [u, v, w, p, q, r, phi, theta, h] (body velocities and rates, Euler roll and pitch,
altitude). Heading, latitude and longitude are left out: on a non-rotating sphere no other
derivative depends on them, so they only add zero eigenvalues. (JSBSim's FGLinearization needs an
engine and its state set mixes IC setters; we do the same differences directly.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from reentry_gms.atmosphere import get_atmosphere
from reentry_gms.units import FT, SLUG_PER_FT3
from reentry_gms.validation.jsbsim_aircraft import CM_CONTROL_PROPERTY, AircraftFiles

RANKINE_PER_K = 1.8
PSF = 4.4482216152605 / FT**2  # [Pa] per lbf/ft^2
AB4 = 5  # FGPropagate::eAdamsBashforth4
STATE_NAMES = ("u", "v", "w", "p", "q", "r", "phi", "theta", "h")
#: recorded time-history channels (SI, rad): JSBSim property and factor
CHANNELS = {
    "speed": ("velocities/vt-fps", FT),
    "flight_path_angle": ("flight-path/gamma-rad", 1.0),
    "alpha": ("aero/alpha-rad", 1.0),
    "q": ("velocities/q-rad_sec", 1.0),
    "altitude": ("position/h-sl-ft", FT),
    "beta": ("aero/beta-rad", 1.0),
    "p": ("velocities/p-rad_sec", 1.0),
    "r": ("velocities/r-rad_sec", 1.0),
    "phi": ("attitude/phi-rad", 1.0),
    "theta": ("attitude/theta-rad", 1.0),
    "psi": ("attitude/psi-rad", 1.0),
    "u": ("velocities/u-fps", FT),
    "v": ("velocities/v-fps", FT),
    "w": ("velocities/w-fps", FT),
    "mach": ("velocities/mach", 1.0),
    "dynamic_pressure": ("aero/qbar-psf", PSF),
}


@dataclass(frozen=True)
class ReferenceState:
    """A flight state, SI: altitude [m], speed [m/s] (airspeed = inertial: no wind, no rotation),
    flight_path_angle, heading, alpha, beta, bank (about the velocity vector) [rad]."""

    altitude: float
    speed: float
    flight_path_angle: float
    heading: float
    alpha: float
    beta: float
    bank: float

    @classmethod
    def from_sample(cls, sample: dict) -> ReferenceState:
        """From a trajectory row (trajectory CSV column names, SI); beta = 0."""
        return cls(
            float(sample["altitude"]),
            float(sample["speed"]),
            float(sample["flight_path_angle"]),
            float(sample["heading"]),
            float(sample["alpha"]),
            0.0,
            float(sample["bank"]),
        )


def _r1(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def _r2(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def _r3(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def body_from_ned(s: ReferenceState) -> np.ndarray:
    """C_bn (NED -> body) of the module docstring."""
    c_wn = _r1(s.bank) @ _r2(s.flight_path_angle) @ _r3(s.heading)
    return _r2(s.alpha) @ _r3(-s.beta) @ c_wn


def euler_angles(c_bn: np.ndarray) -> tuple[float, float, float]:
    """(phi, theta, psi) [rad], 3-2-1 Euler angles of C_bn."""
    theta = -math.asin(max(-1.0, min(1.0, c_bn[0, 2])))
    return math.atan2(c_bn[1, 2], c_bn[2, 2]), theta, math.atan2(c_bn[0, 1], c_bn[0, 0])


@dataclass(frozen=True)
class BodyState:
    """JSBSim's initial state, SI: body velocity uvw [m/s], body rates pqr [rad/s], Euler angles
    (phi, theta, psi) [rad], altitude [m]; cm_control [-] (``aero/cm-control``)."""

    uvw: tuple[float, float, float]
    pqr: tuple[float, float, float]
    euler: tuple[float, float, float]
    altitude: float
    cm_control: float = 0.0

    def vector(self) -> np.ndarray:
        """x = [u, v, w, p, q, r, phi, theta, h] (the linearisation's states)."""
        return np.array([*self.uvw, *self.pqr, *self.euler[:2], self.altitude])

    def with_vector(self, x: np.ndarray) -> BodyState:
        x = [float(v) for v in x]
        return replace(
            self,
            uvw=tuple(x[0:3]),
            pqr=tuple(x[3:6]),
            euler=(x[6], x[7], self.euler[2]),
            altitude=x[8],
        )


@dataclass(frozen=True)
class Linearisation:
    """JSBSim's Jacobian about a state: a (9, 9) over STATE_NAMES (SI, rad), eigenvalues [1/s],
    the state, the derivative there (f0) and the relative step used."""

    a: np.ndarray
    eigenvalues: np.ndarray
    state: BodyState
    f0: np.ndarray
    step: float


@dataclass(frozen=True)
class TimeHistory:
    """t [s] from the start, one array per CHANNELS name (SI, rad), and the pitch control the
    run was flown with."""

    t: np.ndarray
    channels: dict[str, np.ndarray]
    cm_control: float = 0.0

    def state(self, k: int) -> BodyState:
        """The body state at sample k (for a linearisation along the run)."""
        c = self.channels
        return BodyState(
            (c["u"][k], c["v"][k], c["w"][k]),
            (c["p"][k], c["q"][k], c["r"][k]),
            (c["phi"][k], c["theta"][k], c["psi"][k]),
            c["altitude"][k],
            self.cm_control,
        )


class JsbsimGhame:
    """One JSBSim instance with the generated aircraft loaded (``AircraftFiles``)."""

    def __init__(
        self,
        files: AircraftFiles,
        dt: float = 1.0 / 200.0,
        project_atmosphere: bool = True,
        atmosphere: str = "ussa76",
    ):
        import jsbsim  # imported here: the rest of the core does not need the package

        self.files = files
        self.dt = float(dt)
        self.project_atmosphere = project_atmosphere
        self.atmosphere = get_atmosphere(atmosphere)
        self.fdm = jsbsim.FGFDMExec(str(files.root))
        self.fdm.set_debug_level(0)
        if not self.fdm.load_model(files.model):
            raise RuntimeError(f"{files.aircraft_xml}: JSBSim could not load the aircraft")
        fdm = self.fdm
        fdm.set_dt(self.dt)
        fdm["simulation/gravity-model"] = 0
        for kind in ("rate", "position"):
            for part in ("rotational", "translational"):
                fdm[f"simulation/integrator/{kind}/{part}"] = AB4

    # -- atmosphere --------------------------------------------------------------------------
    def _set_atmosphere(self, altitude: float) -> None:
        if not self.project_atmosphere:
            return
        st = self.atmosphere(altitude)
        fdm = self.fdm
        fdm["atmosphere/override/density"] = float(st.density[0]) / SLUG_PER_FT3
        fdm["atmosphere/override/temperature"] = float(st.temperature[0]) * RANKINE_PER_K
        fdm["atmosphere/override/pressure"] = float(st.pressure[0]) / PSF

    # -- initial conditions ------------------------------------------------------------------
    def set_state(self, s: BodyState) -> None:
        """Initialise JSBSim at s (run_ic: derivatives computed, no time step)."""
        fdm = self.fdm
        self._set_atmosphere(s.altitude)
        fdm["ic/lat-gc-rad"] = 0.0
        fdm["ic/long-gc-rad"] = 0.0
        fdm["ic/h-sl-ft"] = s.altitude / FT
        fdm["ic/phi-rad"], fdm["ic/theta-rad"], fdm["ic/psi-true-rad"] = s.euler
        fdm["ic/u-fps"], fdm["ic/v-fps"], fdm["ic/w-fps"] = (x / FT for x in s.uvw)
        fdm["ic/p-rad_sec"], fdm["ic/q-rad_sec"], fdm["ic/r-rad_sec"] = s.pqr
        fdm[CM_CONTROL_PROPERTY] = s.cm_control
        fdm.run_ic()

    def derivative(self, s: BodyState) -> np.ndarray:
        """JSBSim's d/dt of [u, v, w, p, q, r, phi, theta, h] at s (SI)."""
        self.set_state(s)
        f = self.fdm
        return np.array(
            [
                f["accelerations/udot-ft_sec2"] * FT,
                f["accelerations/vdot-ft_sec2"] * FT,
                f["accelerations/wdot-ft_sec2"] * FT,
                f["accelerations/pdot-rad_sec2"],
                f["accelerations/qdot-rad_sec2"],
                f["accelerations/rdot-rad_sec2"],
                f["velocities/phidot-rad_sec"],
                f["velocities/thetadot-rad_sec"],
                f["velocities/h-dot-fps"] * FT,
            ]
        )

    def aero_rates(self, s: BodyState) -> tuple[float, float]:
        """JSBSim's (alphadot, betadot) [rad/s] at s."""
        self.set_state(s)
        return self.fdm["aero/alphadot-rad_sec"], self.fdm["aero/betadot-rad_sec"]

    def reference(self, ref: ReferenceState) -> BodyState:
        """The body state of a reference flight state, with the rates that hold alpha and beta
        and the pitch control that makes qdot = 0 (module docstring). Each condition is affine
        in its unknowns (no aero force depends on the rates), so two solves are exact."""
        c_bn = body_from_ned(ref)
        ca, sa, cb, sb = (
            math.cos(ref.alpha),
            math.sin(ref.alpha),
            math.cos(ref.beta),
            math.sin(ref.beta),
        )
        v = ref.speed
        uvw = (v * ca * cb, v * sb, v * sa * cb)
        c_bw = _r2(ref.alpha) @ _r3(-ref.beta)
        base = BodyState(uvw, (0.0, 0.0, 0.0), euler_angles(c_bn), ref.altitude)

        def with_wind_rates(qw: float, rw: float) -> BodyState:
            return replace(base, pqr=tuple(float(x) for x in c_bw @ np.array([0.0, qw, rw])))

        f0 = np.array(self.aero_rates(with_wind_rates(0.0, 0.0)))
        unit = 1e-3
        jac = np.column_stack(
            [
                (np.array(self.aero_rates(with_wind_rates(unit, 0.0))) - f0) / unit,
                (np.array(self.aero_rates(with_wind_rates(0.0, unit))) - f0) / unit,
            ]
        )
        qw, rw = np.linalg.solve(jac, -f0)
        held = with_wind_rates(qw, rw)
        qd0 = self.derivative(held)[4]
        qd1 = self.derivative(replace(held, cm_control=1e-3))[4]
        return replace(held, cm_control=-qd0 * 1e-3 / (qd1 - qd0))

    # -- time histories ----------------------------------------------------------------------
    def fly(self, s: BodyState, duration: float, sample_dt: float) -> TimeHistory:
        """Integrate from s for ``duration`` [s]; channels sampled every ``sample_dt`` [s]
        (a multiple of dt)."""
        every = max(1, round(sample_dt / self.dt))
        n_samples = int(round(duration / (every * self.dt))) + 1
        self.set_state(s)
        fdm = self.fdm
        props = [(name, p, k) for name, (p, k) in CHANNELS.items()]
        out = {name: np.empty(n_samples) for name in CHANNELS}
        h_ft = fdm["position/h-sl-ft"]
        for i in range(n_samples):
            for name, p, k in props:
                out[name][i] = fdm[p] * k
            if i == n_samples - 1:
                break
            for _ in range(every):
                h_ft = fdm["position/h-sl-ft"]
                self._set_atmosphere((h_ft + fdm["velocities/h-dot-fps"] * self.dt) * FT)
                fdm.run()
        return TimeHistory(np.arange(n_samples) * every * self.dt, out, s.cm_control)

    # -- linearisation -----------------------------------------------------------------------
    def linearise(self, s: BodyState, step: float = 1e-6) -> Linearisation:
        """Central differences of ``derivative`` over the 9 states (module docstring); steps
        ``step`` x speed for u, v, w, ``step`` rad/s and rad for the rates and angles, 1e3 x
        ``step`` m for the altitude."""
        x0 = s.vector()
        v = float(np.linalg.norm(x0[:3]))
        scale = np.array([v, v, v, 1.0, 1.0, 1.0, 1.0, 1.0, 1e3])
        f0 = self.derivative(s)
        a = np.zeros((9, 9))
        for j in range(9):
            h = step * scale[j]
            xp, xm = x0.copy(), x0.copy()
            xp[j] += h
            xm[j] -= h
            a[:, j] = (self.derivative(s.with_vector(xp)) - self.derivative(s.with_vector(xm))) / (
                2.0 * h
            )
        return Linearisation(a, np.linalg.eigvals(a), s, f0, step)
