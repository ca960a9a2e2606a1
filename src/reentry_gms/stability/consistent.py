"""The physically consistent fourth-order models (``model: consistent``), elementwise
numpy over flight states.

Differences from the thesis' App. A / Eqs. 5.11-5.21 / 6.7 (``model: thesis``), each because the
thesis' form does not hold on an entry (L/W runs from 3e-4 to 2.9):

* every dimensional derivative from the actual dynamic pressure (``force_scale
  "dynamic_pressure"``), not App. A's 1-g qbar S/m = g/CL; trimmed Cm = 0 in A.6 (``a6_cm "trim"``,
  as the second-order model and the linearisation check assume);
* longitudinal (x = [dV, dalpha, dtheta, q], dgamma = dtheta - dalpha, theta from the local
  horizontal), linearised from dV/dt = -D/m - g sin(gamma), V dgamma/dt = L/m - (g - V^2/r)
  cos(gamma), dtheta/dt = q + (V/r) cos(gamma) about the ACTUAL state (not a level 1-g glide):

      dV'     = -D_V dV - D_alpha dalpha - g cos(gamma) dgamma
      dgamma' = c_V dV + (L_alpha/V0) dalpha + k dgamma
      dtheta' = q + (cos(gamma)/r) dV - (V sin(gamma)/r) dgamma,   dalpha' = dtheta' - dgamma'
      q'      = M_V dV + M_alpha dalpha + M_q q

  with c_V = L_V/V0 - (L/m)/V^2 + (g/V^2 + 1/r) cos(gamma) (= L_V/V0 + 2 cos(gamma)/r in an
  equilibrium glide, L/m = (g - V^2/r) cos(gamma): the V^2/r relief) and k = (g/V - V/r)
  sin(gamma). Eqs. 5.11-5.13 are the level-flight, flat-Earth, L = W limit. Left out: altitude
  (density and g) perturbations (no dh state), as in the thesis;
* lateral (Eq. 6.7 with I_xz): Ixx p' - Ixz r' = L, Izz r' - Ixz p' = N give the primed
  derivatives L'_k = (L_k + (Ixz/Ixx) N_k)/D, N'_k = (N_k + (Ixz/Izz) L_k)/D,
  D = 1 - Ixz^2/(Ixx Izz), k = v, p, r (L_k, N_k per unit inertia as in App. A), and
  g cos(gamma) in the side-force row;
  the derivatives stay in the thesis' axes (the deck's; no body-to-stability transformation);
* CAP from one scaling: n/alpha = qbar S CL_alpha / (m g0) with the actual qbar, g0 = 9.80665, and
  omega_n of the same (actual-qbar) short-period roots.

The quartic's coefficients are those of det(sI - A) (Faddeev-LeVerrier, exact), so the roots equal
the eigenvalues of these state matrices (tested); their partials by complex step.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from reentry_gms.stability.lateral import LateralDerivatives
from reentry_gms.stability.longitudinal import (
    EARTH_RADIUS,
    LONGITUDINAL_DERIVATIVES,
    LongitudinalDerivatives,
)
from reentry_gms.stability.vehicle import Vehicle

G0 = 9.80665  # [m/s^2] standard gravity: the g of the load factor n (MIL-F-8785C CAP)
COMPLEX_STEP = 1e-30

#: entry of the state matrix each derivative sits in, with its sign
_LON_ENTRY = {
    "D_V": ((0, 0), -1.0),
    "D_alpha": ((0, 1), -1.0),
    "L_alpha_V": ((1, 1), -1.0),
    "L_V_V": ((1, 0), -1.0),  # through c_V
    "M_V": ((3, 0), 1.0),
    "M_alpha": ((3, 1), 1.0),
    "M_q": ((3, 3), 1.0),
}


def longitudinal_matrix(
    d: LongitudinalDerivatives, speed, altitude, flight_path_angle, lift_accel
) -> np.ndarray:
    """(..., 4, 4) state matrices of the consistent longitudinal model (module docstring);
    lift_accel = qbar S CL / m [m/s^2] at the state."""
    r = EARTH_RADIUS + np.asarray(altitude, dtype=float)
    v = np.asarray(speed, dtype=float)
    cg, sg = np.cos(flight_path_angle), np.sin(flight_path_angle)
    gc = d.g * cg
    c_v = d.L_V_V - lift_accel / v**2 + (d.g / v**2 + 1.0 / r) * cg
    k = (d.g / v - v / r) * sg
    th_v, th_g = cg / r, -v * sg / r  # dtheta' per dV and per dgamma
    shape = np.broadcast(d.D_V, c_v, k).shape
    a = np.zeros(shape + (4, 4))
    # dgamma = dtheta - dalpha: a term X dgamma puts -X in the dalpha column, +X in dtheta
    a[..., 0, 0] = -d.D_V
    a[..., 0, 1] = -d.D_alpha + gc
    a[..., 0, 2] = -gc
    a[..., 2, 0] = th_v
    a[..., 2, 1] = -th_g
    a[..., 2, 2] = th_g
    a[..., 2, 3] = 1.0
    # dalpha' = dtheta' - dgamma'
    a[..., 1, 0] = th_v - c_v
    a[..., 1, 1] = -th_g - d.L_alpha_V + k
    a[..., 1, 2] = th_g - k
    a[..., 1, 3] = 1.0
    a[..., 3, 0] = d.M_V
    a[..., 3, 1] = d.M_alpha
    a[..., 3, 3] = d.M_q
    return a


def characteristic_polynomial(a: np.ndarray) -> np.ndarray:
    """[w3, w2, w1, w0] (last axis) of det(sI - A) = s^4 + w3 s^3 + w2 s^2 + w1 s + w0 for a
    stack of 4x4 matrices (Faddeev-LeVerrier; real or complex)."""
    eye = np.eye(4)
    m = np.broadcast_to(eye, a.shape).astype(a.dtype)
    out = []
    c = None
    for k in range(1, 5):
        am = a @ m
        c = -np.trace(am, axis1=-2, axis2=-1) / k
        out.append(c)
        m = am + c[..., None, None] * eye
    return np.stack(out, axis=-1)


def longitudinal_polynomial(
    d: LongitudinalDerivatives, speed, altitude, flight_path_angle, lift_accel
) -> np.ndarray:
    """The quartic [w3..w0] (last axis) of the consistent longitudinal state matrix."""
    a = longitudinal_matrix(d, speed, altitude, flight_path_angle, lift_accel)
    return characteristic_polynomial(a)


def longitudinal_polynomial_partials(
    d: LongitudinalDerivatives, speed, altitude, flight_path_angle, lift_accel
) -> dict[str, np.ndarray]:
    """d[w3..w0]/d(derivative) for each name in LONGITUDINAL_DERIVATIVES (complex step: exact
    to rounding; the state matrix is linear in each derivative)."""
    a = longitudinal_matrix(d, speed, altitude, flight_path_angle, lift_accel)
    partials = {}
    for name in LONGITUDINAL_DERIVATIVES:
        (i, j), sign = _LON_ENTRY[name]
        ac = a.astype(complex)
        ac[..., i, j] += sign * 1j * COMPLEX_STEP
        partials[name] = characteristic_polynomial(ac).imag / COMPLEX_STEP
    return partials


def primed_lateral(
    d: LateralDerivatives, vehicle: Vehicle, flight_path_angle
) -> LateralDerivatives:
    """Eq. 6.7's derivatives with the product of inertia (primed, module docstring) and
    g cos(gamma); the same fields, so Eqs. 6.12-6.15 and lateral_system_matrix apply unchanged."""
    ix, iz = vehicle.ixz / vehicle.ixx, vehicle.ixz / vehicle.izz
    den = 1.0 - ix * iz
    return replace(
        d,
        L_v=(d.L_v + ix * d.N_v) / den,
        L_p=(d.L_p + ix * d.N_p) / den,
        L_r=(d.L_r + ix * d.N_r) / den,
        N_v=(d.N_v + iz * d.L_v) / den,
        N_p=(d.N_p + iz * d.L_p) / den,
        N_r=(d.N_r + iz * d.L_r) / den,
        g=d.g * np.cos(flight_path_angle),
    )


def lateral_matrix(d: LateralDerivatives) -> np.ndarray:
    """(..., 4, 4) first-order form of Eq. 6.7, x = [dv, dr, dphi, p] (lateral_system_matrix for
    all samples at once)."""
    shape = np.broadcast(d.Y_v, d.V, d.g).shape
    a = np.zeros(shape + (4, 4))
    a[..., 0, 0] = d.Y_v
    a[..., 0, 1] = -d.V
    a[..., 0, 2] = d.g
    a[..., 1, 0] = d.N_v
    a[..., 1, 1] = d.N_r
    a[..., 1, 3] = d.N_p
    a[..., 2, 3] = 1.0
    a[..., 3, 0] = d.L_v
    a[..., 3, 1] = d.L_r
    a[..., 3, 3] = d.L_p
    return a


def lift_acceleration(vehicle: Vehicle, density, speed, cl):
    """qbar S CL / m [m/s^2] (the actual lift per unit mass)."""
    return 0.5 * density * speed**2 * vehicle.reference_area * cl / vehicle.mass
