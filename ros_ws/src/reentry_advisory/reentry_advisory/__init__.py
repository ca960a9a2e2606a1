"""Thin rclpy nodes of the reentry advisory suite over the reentry_gms core library."""

import os as _os

if _os.environ.get("REENTRY_STANDBY") == "1":  # a warm spare: see standby.catch_early_signals
    from reentry_advisory import standby as _standby

    _standby.catch_early_signals()
