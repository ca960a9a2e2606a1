"""The live advisory's calls into the stability model: received states in order (one at a time
or as a batch when the reader fell behind) and the predictor's look-ahead as a P series."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from reentry_gms.advisory.window import SeriesP
from reentry_gms.io.trajectory_file import COLUMNS, Trajectory


def evaluate_samples(
    model, samples: Sequence[Mapping[str, float]], reference_lengths: Sequence[float]
) -> list:
    """SampleResults of the samples (trajectory-column mappings, SI), in order.

    One sample: ``model.evaluate`` (Python floats: cheaper than numpy for one); more (a node
    catching up): ``model.analyze_states`` once per run of equal reference length [m] (0 = the
    vehicle's own), the vectorised array path (roots, modes and Levels array-at-a-time), which
    gives evaluate()'s numbers sample by sample (tests/core/test_advisory_evaluation.py)."""
    if len(samples) == 1:
        return [model.evaluate(dict(samples[0]), reference_lengths[0] or None)]
    out: list = []
    i = 0
    while i < len(samples):
        j = i + 1
        while j < len(samples) and reference_lengths[j] == reference_lengths[i]:
            j += 1
        data = {c: np.array([s[c] for s in samples[i:j]], dtype=float) for c in COLUMNS}
        ref = reference_lengths[i] or model.vehicle.length
        out += model.analyze_states(Trajectory(data, ref))
        i = j
    return out


def prediction_series(
    model,
    predict: Callable[..., Trajectory],
    sample: Mapping[str, float],
    plan: Trajectory,
    horizon: float,
    dt: float,
) -> SeriesP:
    """P along ``predict(sample, ...)`` (reentry_gms.trajectory.dynamics.predict: 3-DOF from the
    current state) flown for ``horizon`` [s] every ``dt`` [s] with the plan's alpha and bank
    schedule (linear in mission time), analysed by the model (P only: ``model.p_along``, the
    numbers of analyze().p and .valid without the modes)."""
    pt, alpha, bank = plan.t, plan.data["alpha"], plan.data["bank"]
    traj = predict(
        dict(sample),
        horizon=horizon,
        dt=dt,
        alpha_of_t=lambda t: float(np.interp(t, pt, alpha)),
        bank_of_t=lambda t: float(np.interp(t, pt, bank)),
        reference_length=float(plan.reference_length) or 1.0,
    )
    return SeriesP.from_analysis(model.p_along(traj))
