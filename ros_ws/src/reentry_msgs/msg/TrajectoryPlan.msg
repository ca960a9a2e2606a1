# The whole planned trajectory (the thesis assumes it is known before flight, Sec. 4.5).
# Published latched (transient-local, reliable) on /reentry/plan. Arrays all have the same length,
# one entry per trajectory sample; units as in FlightState.

# header.stamp: mission time of the plan's first sample; header.frame_id: "earth" (REP 105: the
#   positions are geodetic, on a spherical Earth).
std_msgs/Header header
string source                   # trajectory file or problem name
float64 reference_length        # [m] the l used for xi
float64[] mission_time          # [s]
float64[] xi                    # [-]
float64[] altitude              # [m]
float64[] speed                 # [m/s]
float64[] flight_path_angle     # [rad]
float64[] heading               # [rad]
float64[] latitude              # [rad]
float64[] longitude             # [rad]
float64[] alpha                 # [rad]
float64[] bank                  # [rad]
float64[] mach                  # [-]
float64[] density               # [kg/m^3]
float64[] dynamic_pressure      # [Pa]
float64[] heat_rate             # [W/m^2]
float64[] load_factor           # [-]

# Run identity (docs/recording.md, "Run identity"): the launch that published this plan and the
# first 16 hex digits of the SHA-256 over reference_length and the arrays
# (reentry_gms.advisory.run_identity.plan_digest). A plan whose digest does not match its arrays,
# of another run or from another writer than the run's trajectory_player is refused.
string run_id
string plan_digest
