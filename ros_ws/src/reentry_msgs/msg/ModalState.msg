# Modal roots and figures per mode. Published by gms_analyzer on /reentry/modes, one per flight state.

# header: stamp and frame_id ("base_link", REP 105: body-axis modes) of the flight state answered
std_msgs/Header header
# Run identity (docs/recording.md, "Run identity"): the launch this belongs to (the player's
# run_id parameter; "" for a player started by hand) and the plan flown (TrajectoryPlan.plan_digest).
# Consumers answer and record only their own run's messages.
# Right after the header: a recorder reads run_id without decoding the rest (run_identity.py).
string run_id
string plan_digest

uint32 sequence                 # sequence of the flight state this answers
float64 mission_time            # [s]
float64 xi                      # [-]
bool valid
string invalid_reason
Mode[] modes

# Handling-quality applicability (config/handling_qualities/mil_f_8785c.yaml, applicability): below
# its minimum dynamic pressure (10 psf = 478.8 Pa) the vehicle flies on reaction control, the
# MIL-F-8785C criteria do not apply and every Mode.level is Mode.LEVEL_NOT_ASSESSED.
float64 dynamic_pressure        # [Pa] 0.5 * density * speed^2 of the state analysed (0 if not valid)
bool hq_assessed                # the Levels apply (false also when not valid)
string hq_reason                # "" when assessed, else e.g. "not assessed: reaction-control regime (qbar 12.3 Pa < 478.8 Pa = 10 psf)"

# Every root of the linear model and the mode of each, what the stability verdict counts
# (reentry_gms.stability.verdict): model sixdof the nine eigenvalues of the Jacobian, the height
# mode included ("" = a root no eigenvector names); the other models the roots of `modes`.
string[] root_modes
float64[] all_roots_real        # [1/s]
float64[] all_roots_imag        # [1/s]
