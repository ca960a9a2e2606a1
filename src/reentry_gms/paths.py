"""Where the embedded data lives: config/ at the repository root, or $REENTRY_GMS_CONFIG."""

import os
from pathlib import Path

#: the live advisory's default plan (trajectory_player, ``reentry-advisory launch``): GHAME's own
#: minimum-heat-load entry, the only shipped path GHAME flies trimmed at every sample
#: (docs/trajectory.md, "Which path is the advisory's default")
ADVISORY_TRAJECTORY = "ghame_min_heat"
#: the thesis reproduction's path (report, linearisation checks): the Orbiter's own profile
THESIS_TRAJECTORY = "orbiter049_min_heat"


def config_dir() -> Path:
    """The config directory (vehicle, aero deck, trajectories, HQ spec, node parameters)."""
    env = os.environ.get("REENTRY_GMS_CONFIG")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2] / "config"


def default_trajectory() -> Path:
    """The thesis reproduction's path: the reconstructed Orbiter 049 minimum-heat-load entry."""
    return config_dir() / "trajectories" / f"{THESIS_TRAJECTORY}.csv"


def advisory_trajectory() -> Path:
    """The live advisory's default plan: GHAME's own minimum-heat-load entry."""
    return config_dir() / "trajectories" / f"{ADVISORY_TRAJECTORY}.csv"
