# MIL-F-8785C handling-quality limits, Class III (large, heavy, low-to-medium manoeuvrability),
# Flight Phase Category B (thesis Sec. 7.2). Every number is taken from
# shared/reference/handling-qualities-and-ghame-facts.md; "source" names its section and the
# source keys given there ([MW] MathWorks Aerospace Blockset, [CEA] CEASIOMpy, [PYC] MILF8587C
# class, [REG] Regan CapCrit/ShortPeriodCrit, [SID] SIDPAC milstd.m, [TXT] textbook tables).
# A requirement is met when the value is >= its minimum / <= its maximum (boundaries included).
# A mode failing the Level-3 limits is rated 4 = "worse than Level 3" (facts note section 7:
# a convention, the spec defines Levels 1-3 only).
spec: MIL-F-8785C
aircraft_class: III
flight_phase_category: B

# Where the criteria apply (the Level of a mode needs aerodynamic flight): below this dynamic
# pressure an entry vehicle is flown on its reaction-control jets, not by its aerodynamic
# surfaces, so the open-loop airframe modes are not what the crew flies and MIL-F-8785C (written
# for aerodynamically controlled aircraft) does not apply: no mode gets a Level there
# ("not assessed: reaction-control regime"). 10 psf (478.8 Pa) is where the Space Shuttle
# Orbiter's entry flight control turns its roll jets off and rolls on the elevons alone (elevon
# trim from 0.5 psf, primary roll and pitch from 2 psf, pitch jets off at 20-40 psf, yaw jets
# until Mach 1; Shuttle Crew Operations Manual, entry DAP, as summarised in
# space.stackexchange.com/questions/50371). Not in shared/reference (GHAME has no RCS data).
# Imperial as the source states it; converted once (units.PSF). 0 rates every sample.
applicability:
  source: "Orbiter entry DAP: roll jets off at qbar = 10 psf [SCOM, via space.stackexchange 50371]"
  min_dynamic_pressure_psf: 10.0

short_period:
  # facts note section 1 (8785C 3.2.2.1.2): Cat B damping ratio; MW, CEA, REG agree.
  # Conflict noted there: REG uses 0.10 for Level 3; we follow MW and CEA (0.15).
  zeta:
    source: "facts note sec. 1, Cat B [MW, CEA, REG, SID]"
    level1: {min: 0.30, max: 2.00}
    level2: {min: 0.20, max: 2.00}
    level3: {min: 0.15, max: null}
  # facts note section 2 (8785C 3.2.2.1.1): CAP = omega_n^2 / (n/alpha) [1/(g s^2)], Cat B;
  # Level 3 shares the Level-2 lower line and has no upper line; no omega_n floor for Cat B.
  cap:
    source: "facts note sec. 2, Cat B [REG, CEA]"
    level1: {min: 0.085, max: 3.6}
    level2: {min: 0.038, max: 10.0}
    level3: {min: 0.038, max: null}
  min_omega_n: null

dutch_roll:
  # facts note section 3 (8785C 3.3.1.1): Cat B, all Classes; Level 2 and 3 all Categories.
  source: "facts note sec. 3 [MW, CEA, PYC, TXT]; Level 3 zeta 0 [MW, CEA, PYC] (TXT: 0.02)"
  level1: {zeta_min: 0.08, zeta_omega_n_min: 0.15, omega_n_min: 0.4}
  level2: {zeta_min: 0.02, zeta_omega_n_min: 0.05, omega_n_min: 0.4}
  level3: {zeta_min: 0.0, zeta_omega_n_min: null, omega_n_min: 0.4}

roll:
  # facts note section 4 (8785C 3.3.1.2): maximum roll-mode time constant T_R [s], Cat B.
  source: "facts note sec. 4 [MW, CEA, PYC, TXT]"
  time_constant_max_s: {level1: 1.4, level2: 3.0, level3: 10.0}

spiral:
  # facts note section 5 (8785C 3.3.1.3): minimum time to double bank angle T2 [s], Class III Cat B.
  # Conflict: TXT gives Level 2 = 12 s; we follow MW, CEA, PYC (8 s). A stable spiral meets all
  # Levels [MW, CEA].
  source: "facts note sec. 5 [MW, CEA, PYC]"
  time_to_double_min_s: {level1: 20.0, level2: 8.0, level3: 4.0}

phugoid:
  # facts note section 6 (8785C 3.2.1.2), all Classes and Categories.
  source: "facts note sec. 6 [MW, CEA]"
  level1: {zeta_min: 0.04}
  level2: {zeta_min: 0.0}
  level3: {time_to_double_min_s: 55.0}

# Overall Level = worst (highest number) of the assessed per-mode Levels (facts note sec. 7:
# a convention). The thesis (Sec. 7.2) does not rate the phugoid ("quite abnormal"); set
# include_phugoid_in_overall to true to include it.
overall:
  include_phugoid_in_overall: false
