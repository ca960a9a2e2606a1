"""Where the embedded data lives: config/ at the repository root, or $REENTRY_GMS_CONFIG."""

import os
from pathlib import Path


def config_dir() -> Path:
    """The config directory (vehicle, aero deck, trajectories, HQ spec, node parameters)."""
    env = os.environ.get("REENTRY_GMS_CONFIG")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2] / "config"


def default_trajectory() -> Path:
    """The suite's embedded default: the reconstructed Orbiter 049 minimum-heat-load entry."""
    return config_dir() / "trajectories" / "orbiter049_min_heat.csv"
