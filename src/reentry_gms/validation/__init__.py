"""Independent checks of the stability model against other tools (JSBSim).

``jsbsim_aircraft``: the project's GHAME (vehicle file + aero code) written as a JSBSim aircraft;
``jsbsim_run``: JSBSim driven from a flight state (initial conditions, the project's atmosphere,
time histories, its own finite-difference linearisation); ``modal_fit``: modes from free
responses (eigensystem realization); ``jsbsim_check``: the comparison at points of the entry.
"""
