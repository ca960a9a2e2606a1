"""GHAME stability along an entry: P, modal roots and handling-quality Levels (Ch. 4-7).

``vehicle`` (Table 2.1), ``ghame_aero`` (the aero deck and its extrapolation), ``longitudinal``
(Eqs. 4.8-4.11, 4.29, App. A), ``lateral`` (Eqs. 6.7, 6.12-6.15), ``modes`` (mode identification,
turning points), ``handling_qualities`` (MIL-F-8785C Levels), ``model`` (``StabilityModel``: the
per-sample and whole-trajectory analysis). The checks of these models against nonlinear
simulation are studies in ``reentry_gms.validation`` (``linearisation_check*``).
Imports: the base modules, ``atmosphere`` and ``io``; nothing from ``gms``, ``trajectory``,
``analysis`` or ``advisory``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from reentry_gms.stability.model import (
        SampleResult,
        StabilityModel,
        TrajectoryAnalysis,
        load_model,
    )

__all__ = ["SampleResult", "StabilityModel", "TrajectoryAnalysis", "load_model"]


def __getattr__(name: str):
    """The model on first use: a node that needs only a constant of ``modes`` (the player, the
    recorders) does not pay for the model's scipy imports (~1.5 s of CPU at each start)."""
    if name in __all__:
        return getattr(importlib.import_module("reentry_gms.stability.model"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
