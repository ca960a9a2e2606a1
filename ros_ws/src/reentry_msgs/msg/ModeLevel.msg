# Handling-quality verdict of one mode (MIL-F-8785C, Class III, Category B).

string name                     # short_period, phugoid, roll, spiral, dutch_roll
int8 level                      # 1..3, 4 = worse than Level 3, 0 = not assessed (Mode.LEVEL_*)
bool level3_or_worse            # level is 3 or 4 after debouncing
bool in_region                  # inside a Level-3-or-worse region now
float64 region_start_time       # [s] mission time at which the current region started (0 if not in_region)
string reason                   # the criterion that set the level, e.g. "zeta 0.05 < 0.15 (L3 min)"
