"""Longitudinal stability of the GHAME along the entry: the second-order Vinh-Laitone model
(thesis Eqs. 4.7-4.11, 4.29) and the fourth-order model of App. A / Eqs. 5.16-5.21.

All functions take numpy arrays (one entry per flight state) and return dataclasses of arrays.

Decisions on the garbled text (checked by dimensions and by re-deriving; see docs/stability.md):

* Eq. 4.9 prints omega1 = delta [CL_a - sigma (Cm_a + Cm_q)] + V'/V. Re-deriving the alpha
  equation from Eqs. 4.1-4.6 gives the pitch-DAMPING derivatives there, sigma (Cm_q + Cm_adot);
  the printed "Cm_a" is Cm_adot with the dot lost. GHAME has no Cm_adot (facts note section 10),
  so omega1 = delta (CL_a - sigma Cm_q) + V'/V ("derived", the default). ``variant="as_printed"``
  keeps the printed static Cm_a in omega1 for comparison.
* Eq. 4.10's bracket delta^2 [CL_a (sigma Cm_a + CD0) + CL0 CD_a]: the derivation and Eq. 4.28
  (d omega0 / d Cm_q = -delta^2 sigma CL_a) both say sigma Cm_q, not sigma Cm_a. "derived" uses
  Cm_q; "as_printed" keeps Cm_a.
* Eq. 4.10's "- delta^2 CL_a CD0" counts the drag deceleration twice: the term delta (V'/V) CL_a
  (from d/dt of the lift term) already holds it, since V'/V = -delta CD - g l sin(gamma)/V^2
  (Eq. 4.1). Re-deriving Eq. 4.8 from Eqs. 4.1-4.6 gives it once; the nonlinear planar check
  (validation/linearisation_check.py, docs/stability.md) confirmed it: with the path held on the
  nominal the error fell from 6.6e-3 to 3.1e-4 (1600-1700 s) without the duplicate. "derived"
  drops it, "as_printed" keeps it. (It is at most ~1 % of omega0, late in the entry.)
* Eqs. 4.23 and 4.24 have their left-hand sides swapped: d omega1/d CL_a = delta and
  d omega0/d CL_a = delta' + delta V'/V - delta^2 sigma Cm_q (4.23 as printed has no CD0 term,
  consistent with the duplicate above being an error). Partials below are exact derivatives of
  the omegas implemented.
* Eq. 5.19 prints "- D_a (L_a/V0)"; the determinant of Eq. 5.17 gives "- D_a (L_V/V0)"
  (verified numerically in tests/core/test_longitudinal.py). The determinant is used.

Normalisation of the Vinh-Laitone coefficients: CL_a [1/rad]; Cm referenced to l:
Cm_a,l = Cm_a,c * c / l [1/rad]; Cm_q,l per radian of q l / V: Cm_q,l = Cm_q,c * c^2 / (2 l^2)
(the deck's Cm_q is per q c / (2V) on c). Primes are d/dxi with l xi = integral V dt (Eq. 4.7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reentry_gms.stability.ghame_aero import AeroCoefficients
from reentry_gms.stability.vehicle import Vehicle
from reentry_gms.units import FT

# Earth of the trajectory (Betts 2010, Sec. 6.1; shared/reference/shuttle-entry-problem.md):
EARTH_RADIUS = 20_902_900.0 * FT  # [m]
EARTH_MU = 0.14076539e17 * FT**3  # [m^3/s^2]

VARIANTS = ("derived", "as_printed")
A6_CM = ("deck", "trim")
FORCE_SCALES = ("thesis_1g", "dynamic_pressure")


def gravity(altitude: np.ndarray) -> np.ndarray:
    """[m/s^2] inverse-square gravity mu / (Re + h)^2 (Betts' Earth)."""
    return EARTH_MU / (EARTH_RADIUS + altitude) ** 2


def force_scale(
    kind: str, speed: np.ndarray, density: np.ndarray, cl: np.ndarray, vehicle: Vehicle, g
) -> np.ndarray:
    """[m/s^2] the aerodynamic force per unit coefficient and mass, qbar S / m, in App. A.

    ``thesis_1g``: App. A as printed, qbar S / m = g / CL (the textbook estimate for steady flight,
    lift = weight); ``dynamic_pressure``: 0.5 rho V^2 S / m from the actual density."""
    if kind == "thesis_1g":
        return g / cl
    if kind == "dynamic_pressure":
        return 0.5 * density * speed**2 * vehicle.reference_area / vehicle.mass
    raise ValueError(f"unknown force scale {kind!r}; known: {', '.join(FORCE_SCALES)}")


# ----------------------------------------------------------------------------------------------
# Second order: Eqs. 4.8-4.11, 4.29
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SecondOrderCoefficients:
    """Vinh-Laitone alpha equation  a'' + omega1 a' + omega0 a = 0  (d/dxi), per flight state.

    delta = rho S l / 2m, sigma = m l^2 / Iyy, nu = (Ixx - Izz)/Iyy (Eq. 4.11) [-];
    delta_prime = d delta / d xi, v_prime_over_v = (dV/dxi)/V [-] (from Eq. 4.1 and the atmosphere);
    cl_alpha [1/rad], cm_alpha_l [1/rad, on l], cm_q_l [per rad of q l/V, on l], cd, cl, cd_alpha
    (the values used); omega1, omega0 [-] (Eqs. 4.9, 4.10); their partials
    d_omega{1,0}_d_{cl_alpha, cm_alpha, cm_q} w.r.t. the Vinh-Laitone-normalised coefficients
    above (Eqs. 4.23-4.28, corrected);
    p = CL_a - CD_trim - sigma Cm_a,l (Eq. 4.29, as printed) and p_damping = CL_a - CD_trim -
    sigma Cm_q,l (the classical Allen / Vinh-Laitone damping combination, for comparison);
    clock roots k1, k2 of s^2 + omega1 s + omega0 (per xi, complex; Im k1 >= 0, or k1 >= k2 real),
    and the same per second, k * V / l [1/s]."""

    delta: np.ndarray
    sigma: float
    nu: float
    delta_prime: np.ndarray
    v_prime_over_v: np.ndarray
    cl_alpha: np.ndarray
    cm_alpha_l: np.ndarray
    cm_q_l: np.ndarray
    cd: np.ndarray
    cl: np.ndarray
    cd_alpha: np.ndarray
    omega1: np.ndarray
    omega0: np.ndarray
    d_omega1_d_cl_alpha: np.ndarray
    d_omega0_d_cl_alpha: np.ndarray
    d_omega1_d_cm_alpha: np.ndarray
    d_omega0_d_cm_alpha: np.ndarray
    d_omega1_d_cm_q: np.ndarray
    d_omega0_d_cm_q: np.ndarray
    p: np.ndarray
    p_damping: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    k1_per_s: np.ndarray
    k2_per_s: np.ndarray
    variant: str


def second_order(
    vehicle: Vehicle,
    aero: AeroCoefficients,
    speed: np.ndarray,
    density: np.ndarray,
    density_gradient: np.ndarray,
    altitude: np.ndarray,
    flight_path_angle: np.ndarray,
    alpha: np.ndarray,
    variant: str = "derived",
) -> SecondOrderCoefficients:
    """omega1, omega0 (Eqs. 4.9-4.10, decisions in the module docstring), P (Eq. 4.29), clock roots.

    speed [m/s], density [kg/m^3], density_gradient d rho/dh [kg/m^4], altitude [m],
    flight_path_angle gamma [rad], alpha the nominal alpha_0 [rad]."""
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; known: {', '.join(VARIANTS)}")
    lv, S, m = vehicle.length, vehicle.reference_area, vehicle.mass
    c = vehicle.chord
    sigma, nu = vehicle.sigma, vehicle.nu
    g = gravity(altitude)
    radius = EARTH_RADIUS + altitude
    V2 = speed**2
    delta = density * S * lv / (2.0 * m)
    # d/dxi = (l/V) d/dt; dh/dxi = l sin(gamma)
    delta_prime = density_gradient * lv * np.sin(flight_path_angle) * S * lv / (2.0 * m)
    # Eq. 4.1: dV/dt = -rho S CD V^2 / 2m - g sin(gamma)
    v_prime_over_v = -delta * aero.cd - g * lv * np.sin(flight_path_angle) / V2
    cla = aero.cl_alpha
    cma = aero.cm_alpha * c / lv
    cmq = aero.cm_q * c**2 / (2.0 * lv**2)
    cd, cl, cda = aero.cd, aero.cl, aero.cd_alpha
    glv2 = g * lv / V2
    damp_static = cma if variant == "as_printed" else 0.0  # the printed "Cm_a" of Eq. 4.9
    bracket_m = cma if variant == "as_printed" else cmq  # the printed "sigma Cm_a" of Eq. 4.10
    bracket_cd = cd if variant == "as_printed" else 0.0  # the printed duplicate "CD0" of Eq. 4.10
    omega1 = delta * (cla - sigma * (damp_static + cmq)) + v_prime_over_v
    omega0 = (
        -delta * (sigma * cma + glv2 * cda * np.cos(flight_path_angle))
        + delta_prime * cla
        + delta * v_prime_over_v * cla
        - delta**2 * (cla * (sigma * bracket_m + bracket_cd) + cl * cda)
        + 3.0 * lv / radius * glv2 * nu * np.cos(2.0 * (flight_path_angle + alpha))
    )
    zeros = np.zeros_like(delta)
    d1_dcla = delta
    d0_dcla = delta_prime + delta * v_prime_over_v - delta**2 * (sigma * bracket_m + bracket_cd)
    if variant == "as_printed":
        d1_dcma = -delta * sigma
        d0_dcma = -delta * sigma - delta**2 * cla * sigma
        d0_dcmq = zeros
    else:
        d1_dcma = zeros
        d0_dcma = -delta * sigma
        d0_dcmq = -(delta**2) * sigma * cla
    d1_dcmq = -delta * sigma
    disc = np.asarray(omega1**2 - 4.0 * omega0, dtype=complex)
    root = np.sqrt(disc)
    k1 = (-omega1 + root) / 2.0
    k2 = (-omega1 - root) / 2.0
    per_s = speed / lv
    return SecondOrderCoefficients(
        delta=delta,
        sigma=sigma,
        nu=nu,
        delta_prime=delta_prime,
        v_prime_over_v=v_prime_over_v,
        cl_alpha=cla,
        cm_alpha_l=cma,
        cm_q_l=cmq,
        cd=cd,
        cl=cl,
        cd_alpha=cda,
        omega1=omega1,
        omega0=omega0,
        d_omega1_d_cl_alpha=d1_dcla,
        d_omega0_d_cl_alpha=d0_dcla,
        d_omega1_d_cm_alpha=d1_dcma,
        d_omega0_d_cm_alpha=d0_dcma,
        d_omega1_d_cm_q=d1_dcmq,
        d_omega0_d_cm_q=d0_dcmq,
        p=cla - cd - sigma * cma,
        p_damping=cla - cd - sigma * cmq,
        k1=k1,
        k2=k2,
        k1_per_s=k1 * per_s,
        k2_per_s=k2 * per_s,
        variant=variant,
    )


# ----------------------------------------------------------------------------------------------
# Fourth order: App. A (A.1-A.7), Eqs. 5.16-5.21
# ----------------------------------------------------------------------------------------------
LONGITUDINAL_DERIVATIVES = ("D_V", "D_alpha", "L_alpha_V", "L_V_V", "M_V", "M_alpha", "M_q")


@dataclass(frozen=True)
class LongitudinalDerivatives:
    """Dimensional stability derivatives (thesis Sec. 5.2; T_V = M_adot = 0 as the thesis sets):

    D_V [1/s], D_alpha [m/s^2/rad], L_alpha_V = L_alpha/V0 [1/s], L_V_V = L_V/V0 [1/m],
    M_V [1/(m s)], M_alpha [1/s^2], M_q = M_thetadot [1/s]; g [m/s^2] local gravity;
    n_alpha [g/rad] = V (L_alpha/V0) / g: normal load factor per radian of alpha (for CAP)."""

    D_V: np.ndarray
    D_alpha: np.ndarray
    L_alpha_V: np.ndarray
    L_V_V: np.ndarray
    M_V: np.ndarray
    M_alpha: np.ndarray
    M_q: np.ndarray
    g: np.ndarray
    n_alpha: np.ndarray


def longitudinal_derivatives(
    vehicle: Vehicle,
    aero: AeroCoefficients,
    speed: np.ndarray,
    density: np.ndarray,
    altitude: np.ndarray,
    mach: np.ndarray,
    scale: str = "thesis_1g",
    a6_cm: str = "deck",
    g_load: float | None = None,
) -> LongitudinalDerivatives:
    """App. A, Eqs. A.1-A.7, with qbar S/m from ``force_scale`` (A.3 always uses the actual density,
    as printed). A.1's parabolic polar 2 g CL_a/(pi e A) is replaced by the deck's own slope:
    D_alpha = (qbar S/m) CD_alpha, which is what A.1 approximates.

    a6_cm: the Cm of A.6. "deck" (default, A.6 as printed): the deck's Cm(alpha, M) at delta_e = 0
    (the thesis trims nothing); "trim": Cm = 0, the value in trimmed flight.
    g_load [m/s^2]: the g of n/alpha (None: the local g, as the thesis; consistent model: g0)."""
    g = gravity(altitude)
    F = force_scale(scale, speed, density, aero.cl, vehicle, g)
    c, ky2 = vehicle.chord, vehicle.ky2
    D_alpha = F * aero.cd_alpha  # A.1
    D_V = 2.0 * F / speed * (aero.cd + 0.5 * mach * aero.cd_mach)  # A.2
    L_alpha_V = density * speed * vehicle.reference_area * aero.cl_alpha / (2.0 * vehicle.mass)
    L_V_V = 2.0 * F / speed**2 * (aero.cl + 0.5 * mach * aero.cl_mach)  # A.4
    M_alpha = F * c * aero.cm_alpha / ky2  # A.5
    if a6_cm not in A6_CM:
        raise ValueError(f"unknown a6_cm {a6_cm!r}; known: {', '.join(A6_CM)}")
    cm = aero.cm if a6_cm == "deck" else 0.0
    M_V = 2.0 * F * c / (speed * ky2) * (cm + 0.5 * mach * aero.cm_mach)  # A.6
    M_q = F * c**2 * aero.cm_q / (2.0 * speed * ky2)  # A.7
    return LongitudinalDerivatives(
        D_V=D_V,
        D_alpha=D_alpha,
        L_alpha_V=L_alpha_V,
        L_V_V=L_V_V,
        M_V=M_V,
        M_alpha=M_alpha,
        M_q=M_q,
        g=g,
        n_alpha=speed * L_alpha_V / (g if g_load is None else g_load),
    )


def longitudinal_polynomial(d: LongitudinalDerivatives) -> np.ndarray:
    """Monic quartic coefficients [w3, w2, w1, w0] (last axis) of det Eq. 5.17 (Eqs. 5.18-5.21,
    with Eq. 5.19's misprint corrected to the determinant). Units 1/s, 1/s^2, 1/s^3, 1/s^4."""
    a, b, mq, g = d.L_alpha_V, d.L_V_V, d.M_q, d.g
    w3 = a - mq + d.D_V
    w2 = d.D_V * a - d.D_V * mq - mq * a - d.M_alpha - d.D_alpha * b + g * b
    w1 = d.M_V * d.D_alpha - d.M_alpha * d.D_V - d.D_V * mq * a + d.D_alpha * mq * b - g * mq * b
    w0 = g * (d.M_V * a - d.M_alpha * b)
    if np.ndim(w3) == 0:  # one flight state (evaluate): same values, without np.stack's cost
        return np.array([w3, w2, w1, w0], dtype=float)
    return np.stack(np.broadcast_arrays(w3, w2, w1, w0), axis=-1)  # draws x samples


def longitudinal_polynomial_partials(d: LongitudinalDerivatives) -> dict[str, np.ndarray]:
    """d[w3, w2, w1, w0]/d(derivative) for each name in LONGITUDINAL_DERIVATIVES (last axis 4)."""
    a, b, mq, g = d.L_alpha_V, d.L_V_V, d.M_q, d.g
    z = np.zeros_like(a)
    one = np.ones_like(a)
    return {
        "D_V": np.stack([one, a - mq, -d.M_alpha - mq * a, z], axis=-1),
        "D_alpha": np.stack([z, -b, d.M_V + mq * b, z], axis=-1),
        "L_alpha_V": np.stack([one, d.D_V - mq, -d.D_V * mq, g * d.M_V], axis=-1),
        "L_V_V": np.stack([z, g - d.D_alpha, d.D_alpha * mq - g * mq, -g * d.M_alpha], axis=-1),
        "M_V": np.stack([z, z, d.D_alpha, g * a], axis=-1),
        "M_alpha": np.stack([z, -one, -d.D_V, -g * b], axis=-1),
        "M_q": np.stack([-one, -d.D_V - a, -d.D_V * a + d.D_alpha * b - g * b, z], axis=-1),
    }


def longitudinal_state_matrix(d: LongitudinalDerivatives, i: int, s: complex) -> np.ndarray:
    """The 3x3 operator matrix of Eq. 5.17 (Eq. 5.16 with T_V = M_adot = 0) at sample i, for the
    Laplace variable s (an independent check of the polynomial through its determinant)."""
    return np.array(
        [
            [s + d.D_V[i], d.D_alpha[i] - d.g[i], d.g[i]],
            [d.L_V_V[i], s + d.L_alpha_V[i], -s],
            [-d.M_V[i], -d.M_alpha[i], s * (s - d.M_q[i])],
        ],
        dtype=complex,
    )


def longitudinal_system_matrix(d: LongitudinalDerivatives, i: int) -> np.ndarray:
    """First-order form x' = A x of Eqs. 5.11-5.13, x = [dV, dalpha, dtheta, q] (q = dtheta')."""
    return np.array(
        [
            [-d.D_V[i], -(d.D_alpha[i] - d.g[i]), -d.g[i], 0.0],
            [-d.L_V_V[i], -d.L_alpha_V[i], 0.0, 1.0],
            [0.0, 0.0, 0.0, 1.0],
            [d.M_V[i], d.M_alpha[i], 0.0, d.M_q[i]],
        ]
    )
