# One sample of the vehicle's flight state along the entry. SI units (REP 103).
# Published by trajectory_player on /reentry/flight_state.

# header.stamp: ROS time of the sample = mission time on the player's /clock (follows /clock in
#   replay). header.frame_id: "base_link" (REP 105: the vehicle; alpha and bank are its attitude
#   to the air). Position: latitude/longitude/altitude on a spherical Earth (REP 105 "earth";
#   the same position is on /reentry/fix as sensor_msgs/NavSatFix for map panels).
std_msgs/Header header
# Run identity (docs/recording.md, "Run identity"): the launch this belongs to (the player's
# run_id parameter; "" for a player started by hand) and the plan flown (TrajectoryPlan.plan_digest).
# Consumers answer and record only their own run's messages.
# Right after the header: a recorder reads run_id without decoding the rest (run_identity.py).
string run_id
string plan_digest

uint32 sequence                 # sample counter of the player; restarts at 0 on seek or loop
float64 mission_time            # [s] time since entry interface (t = 0 of the trajectory)
float64 xi                      # [-] vehicle lengths flown, xi = (1/l) * integral V dt (thesis Eq. 4.7)
float64 reference_length        # [m] the l used for xi
float64 altitude                # [m] geometric altitude above the spherical Earth
float64 speed                   # [m/s] speed relative to the (non-rotating) Earth
float64 flight_path_angle       # [rad] gamma, positive climbing
float64 heading                 # [rad] azimuth of the velocity, from north, positive east
float64 latitude                # [rad]
float64 longitude               # [rad]
float64 alpha                   # [rad] angle of attack
float64 bank                    # [rad] bank angle, positive right wing down
float64 mach                    # [-] Mach number
float64 density                 # [kg/m^3] air density
float64 dynamic_pressure        # [Pa] 0.5 * density * speed^2
float64 heat_rate               # [W/m^2] stagnation-point heat flux of the planned vehicle
float64 load_factor             # [-] aerodynamic acceleration / g0

# What the vehicle must do on this plan sample (reentry_gms.trajectory.path_following.flyability,
# computed once per plan for GHAME with its 6-DOF trim; between plan samples the continuous fields
# are interpolated and the flags of both neighbouring samples combined).
float64 elevon                  # [rad] elevon of the trim (held at its limit where untrimmable)
float64 elevon_needed           # [rad] elevon the trim needs (beyond +-20 deg: untrimmable)
float64 lift_residual           # [m/s^2] trimmed L/m minus the |L|/m the path needs (+: surplus)
float64 drag_residual           # [m/s^2] trimmed D/m minus the D/m the path needs (+: surplus)
bool flyable                    # trimmed within the limits and both residuals within tolerance
uint8 unflyable_code            # bits: 1 elevon beyond limit, 2 alpha at limit, 4 lift, 8 drag residual
string unflyable_reason         # "plan not flyable: ..." ("" when flyable)
