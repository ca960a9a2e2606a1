# GHAME aerodynamic and mass-property uncertainty for the Monte Carlo dispersion.
#
# x is the draw: multiplicative -> value * (1 + x), additive -> value + x (SI, per rad).
# Sources of the approach (per-coefficient "variations" with correlations, applied on top of the
# nominal deck; CG and inertia dispersions beside them):
#   [ORB] J. C. Young, J. M. Underwood, "The development and application of aerodynamic
#         uncertainties in the design of the entry trajectory and flight control system of the
#         Space Shuttle Orbiter", AIAA 82-1335 (1982): worst-case variations per coefficient,
#         correlated, certified against STS flight data.
#   [X33] B. R. Cobleigh, "Development of the X-33 Aerodynamic Uncertainty Model",
#         NASA/TP-1998-206544 (1998): uncertainties derived from flight-minus-prediction
#         differences of earlier vehicles (Shuttle, X-15, lifting bodies), per coefficient.
#   [X43] E. Baumann et al., "The X-43A Six Degree of Freedom Monte Carlo Analysis",
#         AIAA 2008-203: multiplicative and bias uncertainties per coefficient and a CG
#         dispersion in a Monte Carlo of a hypersonic vehicle.
# HONEST NOTE: the tables of those reports were not available here (only their abstracts), so
# every MAGNITUDE below is engineering judgement in the spirit of those models, stated as such
# per parameter; GHAME's deck is a conceptual-design (engineering-method) deck, so its
# uncertainty is larger than the Shuttle's flight-calibrated one. The high-alpha extension's
# own band is ghame_aero_band.yaml (python -m reentry_gms.dispersion.aero_band).
description: >-
  GHAME aero and mass-property dispersion, 1-sigma magnitudes by engineering judgement
  (approach of the Orbiter, X-33 and X-43A uncertainty models; see the file header).
parameters:
  cl:
    distribution: normal
    kind: multiplicative
    sd: 0.05
    source: "judgement: 5 % on total lift, typical engineering-method vs wind-tunnel spread [X33]"
  cd:
    distribution: normal
    kind: multiplicative
    sd: 0.05
    source: "judgement: 5 % on total drag at high alpha [X33]"
  cl_alpha:
    distribution: normal
    kind: multiplicative
    sd: 0.08
    source: "judgement: 8 % on the lift slope (slopes of an extrapolated deck, alpha > 21 deg)"
  cd_alpha:
    distribution: normal
    kind: multiplicative
    sd: 0.10
    source: "judgement: 10 % on the drag slope"
  cm:
    distribution: normal
    kind: additive
    sd: 0.005
    source: "judgement: 0.005 bias on Cm (on c) [ORB, X43 use pitching-moment biases]"
  cm_alpha:
    distribution: normal
    kind: additive
    sd: 0.01
    source: >-
      judgement: 0.01 /rad, a neutral-point uncertainty of ~0.5 % of l (CN_alpha ~0.6/rad,
      dx = 0.36 m, c = 22.9 m); GHAME's own Cm_alpha is only -0.0056/rad at 45 deg
  cm_q:
    distribution: normal
    kind: multiplicative
    sd: 0.30
    source: "judgement: 30 % on pitch damping (engineering methods; dynamic derivatives are the least known)"
  cy_beta:
    distribution: normal
    kind: multiplicative
    sd: 0.10
    source: "judgement: 10 % on side force"
  cl_beta:
    distribution: normal
    kind: multiplicative
    sd: 0.20
    source: "judgement: 20 % on the dihedral effect"
  cn_beta:
    distribution: normal
    kind: multiplicative
    sd: 0.20
    scale_vs_mach: [[0.4, 1.0], [6.0, 1.0], [24.0, 1.5]]
    source: "judgement: 20 %, x1.5 hypersonic (directional stability is the least certain there [ORB])"
  cl_p:
    distribution: normal
    kind: multiplicative
    sd: 0.30
    source: "judgement: 30 % on roll damping"
  cl_r:
    distribution: normal
    kind: multiplicative
    sd: 0.50
    source: "judgement: 50 % on the cross derivative Cl_r"
  cn_p:
    distribution: normal
    kind: multiplicative
    sd: 0.50
    source: "judgement: 50 % on the cross derivative Cn_p"
  cn_r:
    distribution: normal
    kind: multiplicative
    sd: 0.30
    source: "judgement: 30 % on yaw damping"
  mass:
    distribution: normal
    kind: multiplicative
    sd: 0.01
    truncate_sd: 3
    source: "judgement: 1 % on the burn-out mass (120,000 lbm, Table 2.1)"
  ixx:
    distribution: normal
    kind: multiplicative
    sd: 0.05
    truncate_sd: 3
    source: "judgement: 5 % on each moment of inertia (conceptual mass model)"
  iyy:
    distribution: normal
    kind: multiplicative
    sd: 0.05
    truncate_sd: 3
    source: "judgement: 5 %"
  izz:
    distribution: normal
    kind: multiplicative
    sd: 0.05
    truncate_sd: 3
    source: "judgement: 5 %"
  cg_x:
    distribution: normal
    kind: additive
    sd: 0.25
    source: "judgement: 0.25 m (0.35 % of l = 71.1 m) longitudinal CG, aft positive [X43 disperses the CG]"
correlations:
  - between: [cl, cl_alpha]
    rho: 0.5
    source: "judgement: a lift prediction error shows in its level and its slope"
  - between: [iyy, izz]
    rho: 0.8
    source: "judgement: for a slender body Iyy and Izz come from the same length-wise mass distribution"
