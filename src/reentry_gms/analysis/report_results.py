"""The result objects of `reentry-gms report`: the analysed entry every stage reads, what each
stage finds (P minimum per model, alpha and lateral sensitivities, handling qualities), what
report.md states (``ReportData``) and what ``build_report`` returns (``ReportResult``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from reentry_gms.analysis import model_comparison
from reentry_gms.analysis.report_figures import AxesLabels
from reentry_gms.io.trajectory_file import Trajectory
from reentry_gms.stability.model import TrajectoryAnalysis


@dataclass
class ReportResult:
    out_dir: Path
    report: Path
    figures: list[Path] = field(default_factory=list)
    metrics: dict = field(default_factory=dict)
    seconds: float = 0.0
    axes: dict[str, list[AxesLabels]] = field(default_factory=dict)
    models: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Entry:
    """The analysed entry every section reads: ``an`` (the thesis model's analysis), its valid
    samples ``ok`` and there the mission time t [s] and vehicle lengths xi [-]; ``default`` the
    same trajectory analysed by the advisory's default model."""

    traj: Trajectory
    an: TrajectoryAnalysis
    default: TrajectoryAnalysis
    ok: np.ndarray
    t: np.ndarray
    xi: np.ndarray

    @property
    def c(self):
        return self.an.coefficients

    @property
    def so(self):
        return self.an.coefficients.second_order


@dataclass(frozen=True)
class PMinimum:
    """The minimum of P (Eq. 4.29) over the valid samples of one model: p [-], t [s]."""

    model: str
    p: float
    t: float

    @classmethod
    def of(cls, a: TrajectoryAnalysis) -> PMinimum:
        p, t = a.p_minimum()
        return cls(a.model.model_name, p, t)


@dataclass(frozen=True)
class AlphaSensitivity:
    """Sec. 4.4: per (parameter, case) the peak |d alpha / dp| and its time [s], the relative
    errors against the two finite differences, and the ratios of the peaks (Cm_a/Cm_q,
    Cm_a/CL_a) per case and of the slow solution."""

    peak: dict
    peak_t: dict
    fd_checks: dict
    ratios: dict


@dataclass(frozen=True)
class LateralSensitivity:
    """Sec. 6.5: per derivative the peak |dy/dp| per mode (SI), and the cross-checks: App. B's
    chain and FD of the roots against dk/dp, Eq. 6.27 against FD of the numerical solution."""

    peak: dict
    appendix_b_max_rel_error: float
    root_fd_max_rel_error: float
    full_fd_rel_error: float


@dataclass(frozen=True)
class HandlingQualitySummary:
    """Sec. 7.2 on the valid samples: Level per mode, roll time constant and spiral time to
    double [s]."""

    levels: dict[str, np.ndarray]
    roll_time_constant: np.ndarray
    spiral_time_to_double: np.ndarray


@dataclass(frozen=True)
class ReportData:
    """Everything report.md states."""

    entry: Entry
    comparison: model_comparison.Comparison
    cases: dict
    alpha: AlphaSensitivity
    lateral: LateralSensitivity
    hq: HandlingQualitySummary
    study: list
    p_minima: tuple[PMinimum, PMinimum]
    metrics: dict
