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

**Reference state**: the rigid-body model's trimmed reference (``rigid_body.Reference``: V,
gamma, h, alpha, beta, mu, the body rates that hold alpha, beta and mu, the control deflections
and the constant reaction-control moment of an untrimmable sample), given to JSBSim as it is:
the body attitude is C_bn = R2(alpha) R3(-beta) R1(mu) R2(gamma) R3(chi) (aerospace 3-2-1 Euler
angles from it), chi the trajectory's heading. ``rotational_residual`` reports what JSBSim's own
equations make of that trim (pdot, qdot, rdot, alphadot, betadot there).

**Linearisation.** Central differences of JSBSim's state derivatives (its FGAccelerations /
FGAuxiliary outputs after ``run_ic``, no time step), the Euler-angle rates taken relative to the
local frame (JSBSim's ``velocities/phidot-rad_sec`` leaves the transport rate out).
``linearise_path``: in the rigid-body model's variables [V, gamma, h, alpha, beta, mu, p, q, r]
(JSBSim's derivative carried through the map body state -> those variables), the comparison's
Jacobian. ``linearise``: in body variables [u, v, w, p, q, r, phi, theta, h]; at a state that is
not an equilibrium its slow eigenvalues differ (a frozen Jacobian depends on the variables;
docs/stability.md). Heading, latitude and longitude are left out: on a non-rotating sphere no
other derivative depends on them, so they only add zero eigenvalues. (JSBSim's FGLinearization
needs an engine and its state set mixes IC setters; the same differences are done directly.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from reentry_gms.atmosphere import get_atmosphere
from reentry_gms.units import FT, LBF, SLUG_PER_FT3
from reentry_gms.validation.jsbsim_aircraft import (
    CONTROL_PROPERTIES,
    RCS_PROPERTIES,
    AircraftFiles,
)

RANKINE_PER_K = 1.8
PSF = LBF / FT**2  # [Pa] per lbf/ft^2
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


def _r1(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def _r2(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def _r3(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def body_from_ned(alpha, beta, mu, gamma, heading) -> np.ndarray:
    """C_bn (NED -> body) of the module docstring [rad]."""
    return _r2(alpha) @ _r3(-beta) @ _r1(mu) @ _r2(gamma) @ _r3(heading)


def euler_angles(c_bn: np.ndarray) -> tuple[float, float, float]:
    """(phi, theta, psi) [rad], 3-2-1 Euler angles of C_bn."""
    theta = -math.asin(max(-1.0, min(1.0, c_bn[0, 2])))
    return math.atan2(c_bn[1, 2], c_bn[2, 2]), theta, math.atan2(c_bn[0, 1], c_bn[0, 0])


@dataclass(frozen=True)
class BodyState:
    """JSBSim's initial state, SI: body velocity uvw [m/s], body rates pqr [rad/s], Euler angles
    (phi, theta, psi) [rad], altitude [m]; controls (delta_e, delta_a, delta_r) [rad] and
    moment_rcs (body roll, pitch, yaw) [N m], held during a run."""

    uvw: tuple[float, float, float]
    pqr: tuple[float, float, float]
    euler: tuple[float, float, float]
    altitude: float
    controls: tuple[float, float, float] = (0.0, 0.0, 0.0)
    moment_rcs: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def from_reference(cls, x0, controls, moment_rcs, heading: float = 0.0) -> BodyState:
        """From the rigid-body reference: x0 = [V, gamma, h, alpha, beta, mu, p, q, r] (SI),
        controls [rad], moment_rcs [N m]; heading [rad] (the modes do not depend on it)."""
        v, gam, h, alpha, beta, mu, p, q, r = (float(x) for x in x0)
        ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
        return cls(
            (v * ca * cb, v * sb, v * sa * cb),
            (p, q, r),
            euler_angles(body_from_ned(alpha, beta, mu, gam, heading)),
            h,
            tuple(float(c) for c in controls),
            tuple(float(m) for m in moment_rcs),
        )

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
    """t [s] from the start, one array per CHANNELS name (SI, rad), and the initial state (its
    controls and reaction-control moment were held)."""

    t: np.ndarray
    channels: dict[str, np.ndarray]
    start: BodyState

    def state(self, k: int) -> BodyState:
        """The body state at sample k (for a linearisation along the run)."""
        c = self.channels
        return BodyState(
            (c["u"][k], c["v"][k], c["w"][k]),
            (c["p"][k], c["q"][k], c["r"][k]),
            (c["phi"][k], c["theta"][k], c["psi"][k]),
            c["altitude"][k],
            self.start.controls,
            self.start.moment_rcs,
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
        for prop, value in zip(CONTROL_PROPERTIES, s.controls, strict=True):
            fdm[prop] = value
        for prop, value in zip(RCS_PROPERTIES, s.moment_rcs, strict=True):
            fdm[prop] = value / (LBF * FT)
        fdm.run_ic()

    def derivative(self, s: BodyState) -> np.ndarray:
        """JSBSim's d/dt of [u, v, w, p, q, r, phi, theta, h, psi] at s (SI). The Euler-angle rates
        are those of the attitude relative to the local NED frame: the body rate relative to
        the Earth less the transport rate (v_E/r, -v_N/r, -v_E tan(lat)/r) of that frame
        (JSBSim's ``velocities/phidot-rad_sec`` leaves the transport rate out)."""
        self.set_state(s)
        f = self.fdm
        phi, theta = f["attitude/phi-rad"], f["attitude/theta-rad"]
        radius = f["position/radius-to-vehicle-ft"]
        v_n, v_e = f["velocities/v-north-fps"], f["velocities/v-east-fps"]
        transport = np.array([v_e, -v_n, -v_e * math.tan(f["position/lat-gc-rad"])]) / radius
        c_bn = _r1(phi) @ _r2(theta) @ _r3(f["attitude/psi-rad"])
        pqr = np.array([f[f"velocities/{k}-rad_sec"] for k in "pqr"]) - c_bn @ transport
        p, q, r = pqr
        return np.array(
            [
                f["accelerations/udot-ft_sec2"] * FT,
                f["accelerations/vdot-ft_sec2"] * FT,
                f["accelerations/wdot-ft_sec2"] * FT,
                f["accelerations/pdot-rad_sec2"],
                f["accelerations/qdot-rad_sec2"],
                f["accelerations/rdot-rad_sec2"],
                p + (q * math.sin(phi) + r * math.cos(phi)) * math.tan(theta),
                q * math.cos(phi) - r * math.sin(phi),
                f["velocities/h-dot-fps"] * FT,
                (q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta),
            ]
        )

    def rotational_residual(self, s: BodyState) -> dict[str, float]:
        """JSBSim's pdot, qdot, rdot [rad/s^2], alphadot, betadot [rad/s] at s: zero for a
        reference the rigid-body model trimmed, if both implement the same equations."""
        self.set_state(s)
        f = self.fdm
        return {
            "pdot": f["accelerations/pdot-rad_sec2"],
            "qdot": f["accelerations/qdot-rad_sec2"],
            "rdot": f["accelerations/rdot-rad_sec2"],
            "alphadot": f["aero/alphadot-rad_sec"],
            "betadot": f["aero/betadot-rad_sec"],
        }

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
        return TimeHistory(np.arange(n_samples) * every * self.dt, out, s)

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
            dp, dm = self.derivative(s.with_vector(xp)), self.derivative(s.with_vector(xm))
            a[:, j] = (dp[:9] - dm[:9]) / (2.0 * h)
        return Linearisation(a, np.linalg.eigvals(a), s, f0[:9], step)

    def path_derivative(self, x, controls, moment_rcs, heading: float = 0.0) -> np.ndarray:
        """JSBSim's d/dt of the rigid-body model's states x = [V, gamma, h, alpha, beta, mu, p,
        q, r] (``rigid_body.STATE_NAMES``, SI): JSBSim's body-state derivative carried through
        the map body state -> x (``path_state``) by a central difference along it in time."""
        s = BodyState.from_reference(x, controls, moment_rcs, heading)
        f = self.derivative(s)
        eps = 1e-4  # [s]
        b = np.array([*s.vector(), s.euler[2]])

        def at(y):
            return path_state(BodyState(tuple(y[0:3]), tuple(y[3:6]), (y[6], y[7], y[9]), y[8]))

        return (at(b + eps * f) - at(b - eps * f)) / (2.0 * eps)

    def linearise_path(
        self, x0, controls, moment_rcs, heading: float = 0.0, step: float = 1e-6
    ) -> np.ndarray:
        """(9, 9) Jacobian of ``path_derivative`` at x0 by central differences (steps: ``step``
        x V for V, 1e3 ``step`` m for h, ``step`` rad or rad/s otherwise): JSBSim's linear
        model in the rigid-body model's own variables, so that the two Jacobians (and their
        eigenvalues: the frozen Jacobian of a state that is not an equilibrium changes its
        eigenvalues under a nonlinear change of variables) compare directly."""
        x0 = np.asarray(x0, dtype=float)
        scale = np.array([x0[0], 1.0, 1e3, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
        a = np.zeros((9, 9))
        for j in range(9):
            h = step * scale[j]
            xp, xm = x0.copy(), x0.copy()
            xp[j] += h
            xm[j] -= h
            a[:, j] = (
                self.path_derivative(xp, controls, moment_rcs, heading)
                - self.path_derivative(xm, controls, moment_rcs, heading)
            ) / (2.0 * h)
        return a


def path_state(s: BodyState) -> np.ndarray:
    """[V, gamma, h, alpha, beta, mu, p, q, r] of a body state (no wind): the inverse of
    ``BodyState.from_reference`` (mu from R1(mu) = [R2(alpha) R3(-beta)]^T C_bn R3(chi)^T
    R2(gamma)^T)."""
    u, v, w = s.uvw
    speed = math.sqrt(u * u + v * v + w * w)
    alpha, beta = math.atan2(w, u), math.asin(v / speed)
    phi, theta, psi = s.euler
    c_bn = _r1(phi) @ _r2(theta) @ _r3(psi)
    v_ned = c_bn.T @ np.array(s.uvw)
    gamma = -math.asin(v_ned[2] / speed)
    chi = math.atan2(v_ned[1], v_ned[0])
    m = (_r2(alpha) @ _r3(-beta)).T @ c_bn @ _r3(chi).T @ _r2(gamma).T
    mu = math.atan2(m[1, 2], m[2, 2])
    return np.array([speed, gamma, s.altitude, alpha, beta, mu, *s.pqr])
