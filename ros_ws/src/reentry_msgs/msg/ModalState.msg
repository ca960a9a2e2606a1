# Modal roots and figures per mode. Published by gms_analyzer on /reentry/modes, one per flight state.

builtin_interfaces/Time stamp   # stamp of the flight state this answers
uint32 sequence                 # sequence of the flight state this answers
float64 mission_time            # [s]
float64 xi                      # [-]
bool valid
string invalid_reason
Mode[] modes
