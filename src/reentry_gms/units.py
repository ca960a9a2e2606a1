"""Unit conversions: the one place imperial thesis/GHAME/Betts data becomes SI."""

import math

FT = 0.3048  # [m] per foot (exact)
NMI = 1852.0  # [m] per nautical mile (exact)
LBM = 0.45359237  # [kg] per pound mass (exact)
SLUG = 14.5939029372  # [kg] per slug
SLUG_FT2 = SLUG * FT**2  # [kg m^2] per slug ft^2
LBF = 4.4482216152605  # [N] per pound force
PSF = LBF / FT**2  # [Pa] per pound force per square foot
G0 = 9.80665  # [m/s^2] standard gravity (exact)
BTU = 1055.05585262  # [J] per International Table BTU
BTU_PER_FT2_S = BTU / FT**2  # [W/m^2] per BTU/(ft^2 s)
SLUG_PER_FT3 = SLUG / FT**3  # [kg/m^3] per slug/ft^3
DEG = math.pi / 180.0  # [rad] per degree
