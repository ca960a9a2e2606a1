"""Independent checks of the stability model against other tools (JSBSim) and against
nonlinear simulation of the equations it linearises.

``jsbsim_aircraft``: the project's GHAME (vehicle file + aero code) written as a JSBSim aircraft;
``jsbsim_run``: JSBSim driven from a flight state (initial conditions, the project's atmosphere,
time histories, its own finite-difference linearisation); ``modal_fit``: modes from free
responses (eigensystem realization); ``jsbsim_check``: the comparison at points of the entry;
``linearisation_check`` (Eq. 4.8 against the nonlinear planar Eqs. 4.1-4.6),
``linearisation_check_fourth`` (the consistent fourth-order model against the same) and
``linearisation_check_sixdof`` (the 6-DOF Jacobian against the nonlinear 6-DOF simulation):
studies with their own ``main()`` (``python -m``), tables in docs/stability.md.
"""
