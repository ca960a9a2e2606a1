# GHAME (Generic Hypersonic Aerodynamic Model Example) at fuel burn-out, as used by the thesis.
# Imperial, exactly as tabulated; reentry_gms.stability.vehicle converts to SI once, with units.py constants.
# Source: Araki (1992), thesis Table 2.1. The chord is 75 ft (the table, and GHAME6 [ZIP, MUE, PRT]);
# the text's "70 ft" is a typo. Burn-out mass 120,000 lbm = 300,000 lbm take-off - 180,000 lbm fuel
# (facts note section 9, [DER]). Table 2.1 inertias equal the GHAME6 burn-out values
# (0.87e6 slug ft^2 = 1.18e6 kg m^2 etc., [ZIP]).
name: GHAME
source: "Araki 1992, Table 2.1"
length_ft: 233.4              # l: overall length; reference length of xi and of the Vinh-Laitone equation
reference_area_ft2: 6000.0    # S
span_ft: 80.0                 # b: roll/yaw moment reference length
chord_ft: 75.0                # c: pitch moment reference length
mass_lbm: 120000.0            # burn-out mass
inertia_slug_ft2:
  ixx: 0.87e6
  iyy: 14.2e6
  izz: 14.9e6
  ixz: 0.28e6                 # Ixz = integral x z dm (Etkin; body x fwd, z down), tensor entry -Ixz: stability/vehicle.py.
                              # Not used by the thesis' Eq. 6.7; used by models consistent and sixdof
aero:
  deck: ../aero/ghame_aero_tables.json   # relative to this file
  # Least-squares extrapolation in alpha beyond the tabulated -3..21 deg (thesis Sec. 4.3):
  # per Mach column, a polynomial of this degree in alpha [deg] fitted to all 9 tabulated values of
  # the quantity, anchored to the table's edge value (see ghame_aero.py for the formula).
  fit_degree:
    CL: 2      # total lift: lift-curve slope grows with alpha (Newtonian-like)
    CD: 2      # total drag: induced drag ~ alpha^2
    CM: 1      # total pitching moment: linear within the table
    derivatives: 1   # CMQ and the lateral-directional derivatives
  # Inputs outside these ranges are refused (result marked invalid), inside but outside the table
  # they are extrapolated and flagged.
  alpha_valid_deg: [-10.0, 60.0]
  mach_valid: [0.2, 40.0]    # above the table's Mach 24 the Mach-24 column is held (Mach independence)
