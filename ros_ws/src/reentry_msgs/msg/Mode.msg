# One dynamic mode at one instant. Roots are of the characteristic polynomials
# (Eqs. 5.24, 6.16), in 1/s. Unused figures are 0 (never NaN); see kind.

uint8 KIND_OSCILLATORY = 0      # complex pair: zeta, omega_n, zeta_omega_n apply
uint8 KIND_REAL = 1             # one real root: time_constant (stable) or time_to_double (unstable)
uint8 KIND_REAL_PAIR = 2        # a pair split into two real roots (beyond a turning point)

int8 LEVEL_NOT_ASSESSED = 0
int8 LEVEL_WORSE_THAN_3 = 4     # meets no MIL-F-8785C Level

string name                     # short_period, phugoid, roll, spiral, dutch_roll
uint8 kind
float64[] roots_real            # [1/s] real parts (one entry per root; conjugates listed once)
float64[] roots_imag            # [rad/s] imaginary parts (>= 0)
float64 zeta                    # [-] damping ratio -Re k / |k|
float64 omega_n                 # [rad/s] natural frequency |k|
float64 zeta_omega_n            # [1/s]
float64 time_constant           # [s] -1/k of a stable real root, else 0
float64 time_to_double          # [s] ln 2 / Re k of an unstable root, else 0
bool near_turning_point         # the pair is close to turning into real roots (or back)
int8 level                      # MIL-F-8785C Class III Cat B Level 1..3, LEVEL_* above
