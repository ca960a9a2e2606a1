# Handling-quality Levels per mode and overall; Level-3-or-worse regions now and ahead.
# Published by hq_monitor on /reentry/handling_qualities, one per modes message.

builtin_interfaces/Time stamp   # stamp of the flight state this answers
uint32 sequence                 # sequence of the flight state this answers
float64 mission_time            # [s]
ModeLevel[] modes
int8 overall_level              # worst per-mode level (1..4; 0 = not assessed)
bool level3_or_worse            # overall level 3 or worse now (debounced)
float64 region_start_time       # [s] start of the current overall Level-3-or-worse region (0 if none)
HqRegion[] predicted            # next predicted Level-3-or-worse region per mode inside the 60 s look-ahead
