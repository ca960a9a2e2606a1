"""reentry_gms: GHAME re-entry dynamics, stability and handling qualities by GMS theory.

The ROS-free core of the reentry advisory suite (thesis: J. J. Araki, MIT 1992). SI units in every
API (REP 103); imperial thesis and GHAME data are converted once, at the config boundary (units.py).
"""

__version__ = "0.1.0"
