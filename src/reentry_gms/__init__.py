"""reentry_gms: GHAME re-entry dynamics, stability and handling qualities by GMS theory.

The ROS-free core of the reentry advisory suite (thesis: J. J. Araki, MIT 1992). SI units in every
API (REP 103); imperial thesis and GHAME data are converted once, at the config boundary (units.py).

Subpackages, in import order (a package may import those above it, never those below;
tests/core/test_layering.py enforces it):

- base modules: ``units``, ``errors``, ``paths``, ``atmosphere`` (USSA76 and Betts' model)
- ``io``: file formats (the trajectory CSV)
- ``gms``: the GMS theory itself, for any slowly varying linear ODE (Ch. 3)
- ``stability``: the GHAME stability model: P, roots, Levels (Ch. 4-7)
- ``trajectory``: the entry trajectory by optimal control (Ch. 2), for the Orbiter and for GHAME
  (whose trimmed aerodynamics it takes from ``stability``)
- ``advisory``: the live cockpit advisory's logic (window, HQ regions, input checks, the bar
  graph's geometry), no ROS
- ``analysis``: GMS applied to the entry, the root-path study, the report (its cockpit figures
  are drawn with the advisory's bar graph, as the live cockpit)
- ``review``: the Rerun review's content without Rerun (steps, look, roots-view geometry with the
  MIL-F-8785C boundaries, the advisory log's transitions, the cockpit frame rule)
- ``dispersion``: Monte Carlo of the model's parameters along an entry (on Dask distributed)
- ``validation``: independent checks of the stability model (JSBSim 6-DOF)
- ``commands``, ``cli``: the ``reentry-gms`` command line
"""

__version__ = "0.1.0"
