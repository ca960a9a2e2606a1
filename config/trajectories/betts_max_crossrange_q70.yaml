# Betts, Practical Methods for Optimal Control ..., 2nd ed. (SIAM 2010), Example 6.1:
# Space Shuttle maximum-crossrange reentry, exactly as in shared/reference/shuttle-entry-problem.md
# (bounds of the Dymos test), with q <= 70 BTU/ft^2/s. Betts: theta(tf) = 30.6255 deg, tf = 2198.67 s.
name: betts_max_crossrange_q70
description: Betts Example 6.1 with the stagnation heating rate q <= 70 BTU/ft^2/s.
vehicle:
  mass: 203000 lb            # w = 203,000 lb, m = w / g0
  reference_area: 2690 ft^2
atmosphere: betts_exponential  # rho0 = 0.002378 slug/ft^3, hr = 23,800 ft
objective: max_final_latitude
initial:
  altitude: 260000 ft
  speed: 25600 ft/s
  flight_path_angle: -1 deg
  heading: 90 deg
  latitude: 0 deg
  longitude: 0 deg
final:                       # TAEM interface; phi, theta, psi free
  altitude: 80000 ft
  speed: 2500 ft/s
  flight_path_angle: -5 deg
bounds:
  altitude: [0 ft, 300000 ft]
  speed: [500 ft/s, 30000 ft/s]
  flight_path_angle: [-89 deg, 89 deg]
  latitude: [-89 deg, 89 deg]
  longitude: [0 deg, 89 deg]
  heading: [0 deg, 90 deg]
  final_time: [500 s, 4000 s]   # free final time (wide bounds, none active)
controls:
  alpha: [-90 deg, 90 deg]
  bank: [-89 deg, 1 deg]
  # Betts' controls are unconstrained functions of time. Our transcription represents them as
  # continuous piecewise-linear functions (rates piecewise constant per interval), with NO rate
  # bound and NO rate penalty: the same problem, discretised.
  alpha_rate_max: unbounded
  bank_rate_max: unbounded
  rate_penalty: 0
mesh:
  intervals: 100
  degree: 3
guess:                       # the Dymos example's linear guess
  final_time: 2000 s
  final:
    longitude: 75 deg
    latitude: 25 deg
    heading: 10 deg
  alpha: 17.4 deg
  bank: [-75 deg, 0 deg]
output:
  dt: 1 s
  reference_length: 233.4 ft
path_constraints:
  heat_rate_max: 70 BTU/ft^2/s   # Betts' heating-rate path constraint
