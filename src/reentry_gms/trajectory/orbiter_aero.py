"""The Orbiter model of record: Betts' Space Shuttle aerodynamics and stagnation heating.

Source: J. T. Betts, *Practical Methods for Optimal Control and Estimation Using Nonlinear
Programming*, 2nd ed., SIAM 2010, Sec. 6.1 (Example 6.1); the data are restated in
``shared/reference/shuttle-entry-problem.md``. Betts' fits take alpha in DEGREES; this module
takes alpha in radians and converts once. The heating fit is in BTU/(ft^2 s) with density in
slug/ft^3 and speed in ft/s; the conversions use the named constants of ``units.py``.

The thesis' own Orbiter 049 thermal-protection data are not available; Betts' Orbiter heating
model stands in for them (stated in docs/trajectory.md).

All functions work on floats, numpy arrays and CasADi expressions (only arithmetic is used).
"""

from __future__ import annotations

from dataclasses import dataclass

from reentry_gms.units import BTU_PER_FT2_S, DEG, FT, G0, LBM, SLUG_PER_FT3

# Betts Example 6.1 coefficients (alpha in degrees)
CL_COEFFS = (-0.20704, 0.029244)  # cL = a0 + a1 alpha
CD_COEFFS = (0.07854, -0.61592e-2, 0.621408e-3)  # cD = b0 + b1 alpha + b2 alpha^2
QA_COEFFS = (1.0672181, -0.19213774e-1, 0.21286289e-3, -0.10117249e-5)  # qa(alpha), cubic
QR_FACTOR = 17_700.0  # qr = 17700 sqrt(rho[slug/ft^3]) (1e-4 v[ft/s])^3.07  [BTU/(ft^2 s)]
QR_EXPONENT = 3.07

BETTS_WEIGHT_LB = 203_000.0  # [lb] Betts: w = 203,000 lb, m = w / g0
BETTS_AREA_FT2 = 2690.0  # [ft^2]


@dataclass(frozen=True)
class OrbiterModel:
    """Betts' Orbiter: point mass with lift/drag polynomials in alpha and a stagnation heating fit.

    mass [kg], reference_area [m^2]. Defaults: Betts' 203,000 lb and 2690 ft^2."""

    mass: float = BETTS_WEIGHT_LB * LBM
    reference_area: float = BETTS_AREA_FT2 * FT**2
    name: str = "orbiter_betts"

    def lift_coefficient(self, alpha):
        """cL(alpha), alpha [rad]."""
        a = alpha / DEG
        return CL_COEFFS[0] + CL_COEFFS[1] * a

    def drag_coefficient(self, alpha):
        """cD(alpha), alpha [rad]."""
        a = alpha / DEG
        return CD_COEFFS[0] + CD_COEFFS[1] * a + CD_COEFFS[2] * a * a

    def heating_alpha_factor(self, alpha):
        """qa(alpha) [-], alpha [rad]."""
        a = alpha / DEG
        return QA_COEFFS[0] + a * (QA_COEFFS[1] + a * (QA_COEFFS[2] + a * QA_COEFFS[3]))

    def heat_rate(self, density, speed, alpha, altitude=None):
        """Stagnation-point heat flux [W/m^2] from density [kg/m^3], speed [m/s], alpha [rad].

        q = qa(alpha) * 17700 sqrt(rho) (1e-4 v)^3.07 in BTU/(ft^2 s) (Betts Sec. 6.1)."""
        rho_slug_ft3 = density / SLUG_PER_FT3
        v_ft_s = speed / FT
        qr = QR_FACTOR * rho_slug_ft3**0.5 * (1e-4 * v_ft_s) ** QR_EXPONENT
        return self.heating_alpha_factor(alpha) * qr * BTU_PER_FT2_S

    def forces(self, density, speed, alpha, altitude=None):
        """(lift [N], drag [N]) = 0.5 rho V^2 S (cL, cD); altitude unused (Mach-independent)."""
        qbar_s = 0.5 * density * speed * speed * self.reference_area
        return qbar_s * self.lift_coefficient(alpha), qbar_s * self.drag_coefficient(alpha)

    def load_factor(self, density, speed, alpha, altitude=None):
        """Aerodynamic acceleration / g0 [-] = sqrt(L^2 + D^2) / (m g0)."""
        lift, drag = self.forces(density, speed, alpha)
        return (lift * lift + drag * drag) ** 0.5 / (self.mass * G0)
