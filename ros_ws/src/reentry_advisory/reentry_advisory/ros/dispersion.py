"""The plan's dispersion in a node: the band of a `reentry-gms dispersion` summary is
applied only while the plan received is the trajectory dispersed (its digest); otherwise the node
reports why on /diagnostics, logs it once and publishes no band."""

from __future__ import annotations

from reentry_gms.advisory.dispersion_band import DispersionBand, DispersionSummaryError
from reentry_gms.io.trajectory_file import Trajectory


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
