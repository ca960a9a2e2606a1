# The cockpit stability advisory (thesis Sec. 4.5, Figs. 4-17 to 4-19): the GMS stability
# parameter P = CL_alpha - CD_trim - sigma * Cm_alpha (Eq. 4.29) now, over the last 30 s and
# over the next 60 s. Published by gms_analyzer on /reentry/stability, one per flight state.
# Invalid values are never NaN: they are 0 with the matching valid flag false.

uint8 SOURCE_HISTORY = 0        # window sample computed live from a received flight state
uint8 SOURCE_NOW = 1            # the current sample
uint8 SOURCE_PLAN = 2           # look-ahead sample taken from the plan
uint8 SOURCE_PREDICTOR = 3      # look-ahead sample from the 3-DOF predictor

# The modes of the *_mode arrays below, in index order (space-separated; the core's MODE_NAMES)
string MODE_NAMES = "short_period phugoid roll spiral dutch_roll"

# header: stamp and frame_id ("base_link", REP 105) of the flight state this answers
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
bool valid                      # false: p is not to be used; see invalid_reason
string invalid_reason           # empty when valid
float64 p                       # [-] the second-order parameter P now (Eq. 4.29): > 0 means the second-order (alpha) GMS solution decays; NOT the stability verdict (HandlingQualities.unstable, from the roots)
bool aero_extrapolated          # aerodynamics evaluated outside the tabulated alpha/Mach range
bool turning_point              # a modal root pair is at or near a turning point
float64[] window_time           # [s] window sample times relative to now (-30 .. +60)
float64[] window_p              # [-] P at those times
bool[] window_valid             # per window sample
uint8[] window_source           # per window sample, SOURCE_* above
float64 window_min_p            # [-] minimum valid P in the window
float64 window_min_time         # [s] relative time of that minimum
string look_ahead               # "plan" or "predictor"

# Dispersion band: from the plan's `reentry-gms dispersion` summary.json, parameter
# dispersion_summary of gms_analyzer (docs/dispersion.md). Without one, or while the plan received
# is not the trajectory dispersed: has_dispersion false, the arrays of the window's length with
# 0 and false, the numbers 0 (never NaN). Per bar, at the bar's mission time on the plan's
# trajectory. (Never empty arrays: rclpy's serialize_message (rmw_fastrtps' rmw_serialize) sizes
# its buffer with the element alignment of an empty float64[], which Fast CDR does not write, so
# such a message can end in up to 4 uninitialised bytes per field, and rosbags refuses more than
# 3 as a size mismatch; the DDS path sends the exact length. Fixed-size arrays are never empty.)
bool has_dispersion                   # a dispersion summary of this plan is applied
uint32 dispersion_draws               # number of Monte Carlo draws behind the band
float64[] window_p_low                # [-] 5 % percentile of P over the draws (0 where not covered)
float64[] window_p_high               # [-] 95 % percentile of P (0 where not covered)
bool[] window_band_valid              # per bar: the dispersion covers that time (false at a SOURCE_PREDICTOR bar)
float64[] window_level3_probability   # [-] per bar: fraction of draws with overall Level 3 or worse
float64 level3_probability_ahead      # [-] largest of those over now .. +window_future_s (0 if none)
float64 level3_probability_ahead_time # [s] mission time where that largest value is first reached
bool level3_probability_ahead_valid   # the dispersion covers some of the look-ahead

# The same look-ahead per mode, element k for the k-th name of MODE_NAMES. The overall Level is
# the worst mode's, so where one mode is Level 3 or worse in every draw (the GHAME roll mode on
# this entry) the overall probability is 1 and says nothing: these are what the pilot reads.
# Fixed size 5 (never empty, see above); an invalid element is 0 with its valid flag false.
float64[5] level3_probability_ahead_mode      # [-] 0..1: largest fraction of draws with that mode at Level 3 or worse over now .. +window_future_s
float64[5] level3_probability_ahead_mode_time # [s] mission time where that largest value is first reached
bool[5] level3_probability_ahead_mode_valid   # the summary gives that mode and covers some of the look-ahead

uint32 replans                  # re-plans from the run's own player accepted so far (0: the first plan)
