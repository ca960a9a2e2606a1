# A Level-3-or-worse interval of one mode.

string mode                     # mode name, or "overall"
int8 level                      # worst level inside the region (3 or 4)
float64 start_time              # [s] mission time
float64 end_time                # [s] mission time (the look-ahead horizon if still open there)
bool open_ended                 # the region continues past end_time
bool predicted                  # from the look-ahead (plan or predictor), not yet flown
