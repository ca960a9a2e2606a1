"""The plan as a node takes it (gms_analyzer and hq_monitor, one rule).

A plan is converted and checked (a malformed plan is counted and dropped, the previous one
stays), refused when it is another run's (RunGuard), and then sets the node's stamp gate and
mission clock to its span. The band of a `reentry-gms dispersion` summary is applied only while
the plan received is the trajectory dispersed (its digest); otherwise the node reports why on
/diagnostics, logs it once and publishes no band.

Each node then analyses the plan with its own model in a thread: the analyzer for P along the
plan, the monitor for the plan's Level regions. Both are the same core call
(``StabilityModel.analyze``); it runs twice because the two are separate processes (either may be
restarted alone and must rebuild what it needs from the latched plan).
"""

from __future__ import annotations

from reentry_advisory.ros import conversions
from reentry_gms.advisory.dispersion_band import DispersionBand, DispersionSummaryError
from reentry_gms.errors import InputError
from reentry_gms.io.trajectory_file import Trajectory, check_trajectory


def take_plan(node, msg, info: dict) -> Trajectory | None:
    """The plan of ``msg`` if the node takes it, with the node's ``gate``, ``mission`` and
    ``band`` set for it and ``plans_received`` counted; None (the node keeps its plan) if it is
    malformed (counted ``plans_rejected``) or not this run's (RunGuard counts it).

    ``node`` has ``diag``, ``runs``, ``gate``, ``mission``, ``band_file`` and ``band``."""
    try:
        traj = conversions.plan_trajectory(msg)
        check_trajectory("/reentry/plan", traj.data, traj.reference_length)
    except InputError as exc:
        node.diag.problem("plans_rejected", str(exc))
        node.get_logger().error(f"plan rejected: {exc}")
        return None
    verdict = node.runs.plan(msg, info, traj)  # another run's or writer's: refused
    if not verdict.accept or verdict.repeat:
        return None
    span = float(traj.t[0]), float(traj.t[-1])
    node.gate.set_plan_span(*span)
    node.mission.set_plan_span(*span)
    node.band = plan_band(node, node.band_file, traj)
    node.diag.count("plans_received")
    return traj


def plan_band(node, band_file: DispersionBand | None, plan: Trajectory) -> DispersionBand | None:
    """``band_file`` if it is a dispersion of ``plan``; else a diagnostic (counter
    ``dispersion_rejected``, key ``dispersion``) and None. ``node`` has ``diag``."""
    if band_file is None:
        return None
    try:
        band_file.check_plan(plan, f"the plan ({plan.source or 'unnamed'})")
    except DispersionSummaryError as exc:
        node.diag.problem("dispersion_rejected", str(exc))
        node.diag.set("dispersion", f"not applied: {exc}")
        node.get_logger().error(f"dispersion not applied: {exc}")
        return None
    node.diag.set("dispersion", f"applied: {band_file.describe()}")
    return band_file
