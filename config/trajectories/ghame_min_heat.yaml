# GHAME's own minimum-heat-load entry to Orbiter 049's entry interface, range targets and
# constraints: the same problem as orbiter049_min_heat.yaml, flown by GHAME with its
# trimmed aerodynamics (trajectory/ghame_point_mass.py: the project's deck with the elevon
# trimming Cm = 0, |elevon| <= 20 deg as a path constraint at every node). Heating: Betts'
# Orbiter stagnation fit for both vehicles (like for like; no GHAME heating data exists).
# Values: "<number> <unit>" (converted to SI once, by reentry_gms.trajectory.problems).
name: ghame_min_heat
description: >
  GHAME minimum stagnation heat-load entry from 400,000 ft to 100,000 ft, 5400 nmi downrange
  and 1100 nmi crossrange, load factor <= 3 g, trimmed by its elevon within +-20 deg.
vehicle:
  model: ghame_trimmed      # GHAME: config/vehicles/ghame.yaml (mass and area must equal it)
  mass: 120000 lb           # burn-out mass (thesis Table 2.1)
  reference_area: 6000 ft^2
atmosphere: ussa76          # US Standard Atmosphere 1976 (pyatmos coesa76) for the dynamics
objective: min_heat_load    # minimise integral of Betts' stagnation heat flux q dt
initial:                    # t0 = 0 at the entry interface
  altitude: 400000 ft
  speed: 25600 ft/s         # 99.6 % of circular speed at 400,000 ft (25,706 ft/s), non-rotating Earth
  # "about 0": at 0.996 circular speed a start at exactly gamma = 0 needs > 1000 s just to reach
  # the sensible atmosphere; we let the optimiser pick gamma0 in [-1.5, 0] deg (the Shuttle's
  # entry interface is about -1.2 deg).
  flight_path_angle: [-1.5 deg, 0 deg]
  heading: 90 deg           # due east along the equator: the initial great circle is the equator
  latitude: 0 deg
  longitude: 0 deg
final:
  altitude: 100000 ft
  # End speed is not in the thesis: 3000 ft/s (about Mach 3 at 100,000 ft), between the
  # Shuttle's typical value at this altitude and Betts' TAEM speed (2500 ft/s at 80,000 ft).
  speed: 3000 ft/s
  flight_path_angle: [-10 deg, 0 deg]
  # Ranges on the initial great circle (reentry_gms.trajectory.dynamics.track_ranges): downrange =
  # Re * along-track angle, crossrange = Re * angular distance from the track, positive to the
  # left (north). With the equatorial eastbound start: downrange = Re*lon, crossrange = Re*lat.
  downrange: 5400 nmi
  crossrange: 1100 nmi
bounds:
  altitude: [0 ft, 410000 ft]
  speed: [500 ft/s, 27000 ft/s]
  flight_path_angle: [-4 deg, 0 deg]
  latitude: [-89 deg, 89 deg]
  heading: [-180 deg, 270 deg]
  final_time: [1500 s, 3000 s]  # wider than the Orbiter's: GHAME's lower wing loading flies longer
controls:
  alpha: [0 deg, 30 deg]    # the elevon constraint (trim) keeps alpha below ~22 deg anyway
  bank: [-90 deg, 90 deg]   # lift never pointed below the horizon
  # Smooth controls: alpha, bank are states; their rates are the NLP controls (piecewise constant
  # per mesh interval) with these limits and a small quadratic rate penalty.
  alpha_rate_max: 1 deg/s
  bank_rate_max: 5 deg/s
  rate_penalty: 0.01        # weight of integral((rate / rate_reference)^2) dt / 1900 s
  rate_reference: 1 deg/s
path_constraints:
  load_factor_max: 3 g      # thesis: the acceleration never exceeds 3 g
  # Plan the trim 1 deg inside the +-20 deg elevon limits: the point mass trims Cm = 0 alone; the
  # 6-DOF trim (steady body rates, gyroscopic moments) needs up to 0.4 deg more where qbar >= 479 Pa
  # (measured on the solution without the margin), and the constraint holds at the nodes only.
  elevon_margin: 1 deg
mesh:
  intervals: 160            # as the Orbiter; solved from the 80-interval solution (a cold
  warm_start: 80            # 160-interval start took > 260 IPOPT iterations without converging)
  degree: 3
guess:                      # straight lines from the initial state to these values
  final_time: 1900 s
  final:
    flight_path_angle: -2 deg
    heading: 70 deg
    latitude: 18.32 deg     # 1100 nmi / Re
    longitude: 89.94 deg    # 5400 nmi / Re
  alpha: 15 deg
  bank: [-60 deg, -30 deg]
output:
  dt: 1 s
  reference_length: 233.4 ft  # GHAME body length (thesis Table 2.1): l of xi in the CSV
