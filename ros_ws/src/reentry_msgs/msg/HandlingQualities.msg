# Handling-quality Levels per mode and overall; Level-3-or-worse regions now and ahead.
# Published by hq_monitor on /reentry/handling_qualities, one per modes message.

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
ModeLevel[] modes
int8 overall_level              # worst per-mode level (1..4; 0 = not assessed)
bool assessed                   # the Levels apply here (ModalState.hq_assessed); false: every level 0
string not_assessed_reason      # "" when assessed, else ModalState.hq_reason ("not assessed: reaction-control regime (...)")

# The stability verdict, from the roots of the linear model (not from P, which is the thesis'
# second-order parameter, Eq. 4.29): unstable wherever any root has Re > 0. A slow divergence can
# still meet a Level (a spiral doubling in >= 20 s is Level 1): the verdict and the Level are both
# stated, neither replaces the other.
bool unstable                   # any root of the modes answered has Re > 0
string unstable_mode            # the fastest-diverging mode ("" if stable; "roll_spiral" for a coupled pair)
float64 unstable_time_to_double # [s] ln 2 / Re k of that mode (0 if stable)
string verdict                  # e.g. "unstable: short period diverges (time to double 17.8 s)" or "stable: ..."
bool level3_or_worse            # overall level 3 or worse now (debounced)
float64 region_start_time       # [s] start of the current overall Level-3-or-worse region (0 if none)
HqRegion[] predicted            # next predicted Level-3-or-worse region per mode inside the 60 s look-ahead

# Dispersion: from the plan's `reentry-gms dispersion` summary.json, parameter
# dispersion_summary of hq_monitor (docs/dispersion.md). "How likely is Level 3 or worse within
# the look-ahead, given the aero and mass-property uncertainty?" Without a summary, or while the
# plan received is not the trajectory dispersed: has_dispersion false and the numbers 0 (never NaN).
bool has_dispersion                       # a dispersion summary of this plan is applied
uint32 dispersion_draws                   # Monte Carlo draws behind the probability
bool level3_probability_valid             # the dispersion covers some of now .. +look_ahead_s
float64 level3_probability_ahead          # [-] largest fraction of draws with overall Level 3 or worse over now .. +look_ahead_s
float64 level3_probability_ahead_time     # [s] mission time where it is first reached
# The same per mode, element k for the k-th name of StabilityAdvisory.MODE_NAMES (the overall is
# 1 wherever one mode is Level 3 or worse in every draw); fixed size, invalid elements 0 with
# their valid flag false.
float64[5] level3_probability_ahead_mode      # [-] 0..1: largest fraction of draws with that mode at Level 3 or worse over now .. +look_ahead_s
float64[5] level3_probability_ahead_mode_time # [s] mission time where it is first reached
bool[5] level3_probability_ahead_mode_valid   # the summary gives that mode and covers some of the look-ahead
