# The cockpit stability advisory (thesis Sec. 4.5, Figs. 4-17 to 4-19): the GMS stability
# parameter P = CL_alpha - CD_trim - sigma * Cm_alpha (Eq. 4.29) now, over the last 30 s and
# over the next 60 s. Published by gms_analyzer on /reentry/stability, one per flight state.
# Invalid values are never NaN: they are 0 with the matching valid flag false.

uint8 SOURCE_HISTORY = 0        # window sample computed live from a received flight state
uint8 SOURCE_NOW = 1            # the current sample
uint8 SOURCE_PLAN = 2           # look-ahead sample taken from the plan
uint8 SOURCE_PREDICTOR = 3      # look-ahead sample from the 3-DOF predictor

builtin_interfaces/Time stamp   # stamp of the flight state this answers
uint32 sequence                 # sequence of the flight state this answers
float64 mission_time            # [s]
float64 xi                      # [-]
bool valid                      # false: p is not to be used; see invalid_reason
string invalid_reason           # empty when valid
float64 p                       # [-] stability parameter P now (Eq. 4.29); > 0 means stable
bool aero_extrapolated          # aerodynamics evaluated outside the tabulated alpha/Mach range
bool turning_point              # a modal root pair is at or near a turning point
float64[] window_time           # [s] window sample times relative to now (-30 .. +60)
float64[] window_p              # [-] P at those times
bool[] window_valid             # per window sample
uint8[] window_source           # per window sample, SOURCE_* above
float64 window_min_p            # [-] minimum valid P in the window
float64 window_min_time         # [s] relative time of that minimum
string look_ahead               # "plan" or "predictor"
