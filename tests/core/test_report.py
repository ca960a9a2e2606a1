"""`reentry-gms report` on a window of the real reference trajectory (the full run takes ~30 s)."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms.cli import main
from reentry_gms.paths import default_trajectory


@pytest.fixture(scope="module")
def report_result(tmp_path_factory):
    from reentry_gms.analysis.report import build_report

    return build_report(default_trajectory(), tmp_path_factory.mktemp("report"), window=(0, 700))


@pytest.fixture(scope="module")
def report_dir(report_result):
    return report_result.out_dir


def test_report_writes_figures_and_markdown(report_dir):
    pngs = sorted(report_dir.glob("fig_*.png"))
    assert len(pngs) == 16
    for p in pngs:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000
    md = (report_dir / "report.md").read_text()
    for needle in (
        "Cm_alpha / Cm_q",
        "Cm_alpha / CL_alpha",
        "frozen solution diverges after",
        "Turning points",
        "App. B",
        "Case 12",
    ):
        assert needle in md
    for p in pngs:
        assert f"]({p.name})" in md


def test_report_validation_rows_are_within_bounds(report_dir):
    md = (report_dir / "report.md").read_text()
    rows = [
        r
        for r in md.splitlines()
        if r.startswith("| ") and "(Fig" in r and r.rstrip().endswith(("| yes |", "| NO |"))
    ]
    assert len(rows) == 10
    assert all(r.rstrip().endswith("| yes |") for r in rows), [r for r in rows if "NO" in r]


def test_report_bad_input_exit_code_2(tmp_path, capsys):
    assert main(["report", str(tmp_path / "missing.csv"), "--out", str(tmp_path)]) == 2
    assert "missing.csv" in capsys.readouterr().err


def test_every_report_figure_has_labelled_axes(report_result):
    """Walks the Matplotlib axes of every figure the report built (colour bars apart): each has
    an x label (its own or, for sharex panels, the shared axis') and a y label; the new
    trajectory and cockpit figures are there."""
    names = {p.name for p in report_result.figures}
    assert set(report_result.axes) == names
    unlabelled = [
        (name, a.title)
        for name, axes in report_result.axes.items()
        for a in axes
        if not (a.xlabel.strip() and a.ylabel.strip())
    ]
    assert not unlabelled, unlabelled
    for name in ("fig_2_2_trajectory.png", "fig_4_17_to_4_19_cockpit_display.png"):
        assert name in names
    assert len(report_result.axes["fig_4_17_to_4_19_cockpit_display.png"]) == 6  # two models
    assert len(report_result.axes["fig_2_2_trajectory.png"]) == 10


def test_dense_oscillation_is_drawn_as_its_envelope():
    import matplotlib.pyplot as plt

    from reentry_gms.analysis.report_figures import plot_dense

    x = np.linspace(0.0, 1000.0, 20_000)
    fig, ax = plt.subplots()
    plot_dense(ax, x, np.exp(-x / 500) * np.sin(2.0 * x), "k-", label="y")
    plot_dense(ax, x, np.sin(0.01 * x), "r-", label="slow")
    lines = ax.get_lines()
    assert [ln.get_label() for ln in lines][:1] == ["y (envelope)"] and len(lines) == 3
    np.testing.assert_allclose(lines[0].get_ydata()[0], 1.0, atol=0.01)  # upper envelope
    np.testing.assert_allclose(lines[1].get_ydata()[0], -1.0, atol=0.01)  # lower envelope
    assert lines[2].get_label() == "slow" and len(lines[2].get_xdata()) == x.size
    plt.close(fig)


def test_shared_x_label_counts_for_every_panel_of_the_column():
    import matplotlib.pyplot as plt

    from reentry_gms.analysis.report_figures import shared_xlabel

    fig, ax = plt.subplots(3, 2, sharex="col")
    ax[-1, 0].set_xlabel("t [s]")
    assert [shared_xlabel(a) for a in ax[:, 0]] == ["t [s]"] * 3
    assert [shared_xlabel(a) for a in ax[:, 1]] == [""] * 3  # unlabelled column: caught
    plt.close(fig)


@pytest.fixture(scope="module")
def default_analysis():
    """The advisory's default model on the report's window, analysed apart from the report."""
    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.stability.model import DEFAULT_MODEL, StabilityModel

    traj = load_trajectory(default_trajectory()).window(0, 700)
    return StabilityModel.default(model=DEFAULT_MODEL).analyze(traj)


def test_every_figure_names_its_model(report_result):
    """Each figure is stamped with the model(s) it shows; the figures of P, the cockpit and
    Figs. 7-1/7-2 name both the thesis model and the advisory's default model."""
    from reentry_gms.analysis.report_figures import MODEL_STAMPS, STAMP_NO_MODEL, STAMP_STUDY
    from reentry_gms.stability.model import DEFAULT_MODEL

    names = {p.name for p in report_result.figures}
    assert set(report_result.models) == names
    known = (*MODEL_STAMPS.values(), STAMP_NO_MODEL, STAMP_STUDY)
    for name, stamp in report_result.models.items():
        parts = stamp.split(" vs ")
        assert parts and all(p in known for p in parts), (name, stamp)
    both = f"{MODEL_STAMPS['thesis']} vs {MODEL_STAMPS[DEFAULT_MODEL]}"
    for name in (
        "fig_4_15_4_16_stability_parameter.png",
        "fig_4_17_to_4_19_cockpit_display.png",
        "fig_7_1_7_2_hq.png",
    ):
        assert report_result.models[name] == both
    cockpit = [a.title for a in report_result.axes["fig_4_17_to_4_19_cockpit_display.png"]]
    assert sum(MODEL_STAMPS["thesis"] in t for t in cockpit) == 3
    assert sum(MODEL_STAMPS[DEFAULT_MODEL] in t for t in cockpit) == 3


def test_report_states_p_minimum_of_both_models(report_result, report_dir, default_analysis):
    """The P minimum of the thesis model and of the advisory's default model (the latter
    computed here apart from the report) stand side by side in report.md, each named."""
    from reentry_gms.stability.model import DEFAULT_MODEL

    p_def, t_def = default_analysis.p_minimum()
    by_model = report_result.metrics["p_min_by_model"]
    assert by_model[DEFAULT_MODEL][0] == pytest.approx(p_def, abs=1e-9)
    assert by_model[DEFAULT_MODEL][1] == pytest.approx(t_def, abs=1e-9)
    p_th, t_th = by_model["thesis"]
    assert (p_th, t_th) == pytest.approx(report_result.metrics["p_min"][:2], abs=1e-12)
    md = (report_dir / "report.md").read_text()
    row = next(r for r in md.splitlines() if r.startswith("| P minimum"))
    assert f"{p_th:.3f} at {t_th:.0f} s" in row and f"{p_def:.3f} at {t_def:.0f} s" in row
    assert f"model: {DEFAULT_MODEL} (advisory)" in md
    assert f"P = {p_def:.3f}, model: {DEFAULT_MODEL}" in md
    for heading in [h for h in md.splitlines() if h.startswith("## ") and h[3].isdigit()]:
        assert "model" in heading, heading


def test_entry_paths_of_figs_7_1_7_2_carry_time_marks(report_result, default_analysis):
    """Each panel marks both models' paths every ENTRY_MARK_STEP s: the default model's marks
    (analysed here apart from the report) are exactly its finite (zeta, omega_n) points at
    those times, and the thesis model's path is marked too."""
    from reentry_gms.analysis.report_figures import ENTRY_MARK_STEP

    a = default_analysis
    times = np.arange(0.0, 700.0 + 1e-9, ENTRY_MARK_STEP)
    for panel, mode in zip(
        report_result.axes["fig_7_1_7_2_hq.png"], ("short_period", "dutch_roll"), strict=True
    ):
        t = a.t[a.valid]
        zeta, wn = a.mode_array(mode, "zeta")[a.valid], a.mode_array(mode, "omega_n")[a.valid]
        want = []
        for tm in times:
            i = int(np.argmin(np.abs(t - tm)))
            if np.isfinite(zeta[i]) and np.isfinite(wn[i]):
                want.append((t[i], zeta[i], wn[i]))
        got = [(m.t, m.x, m.y) for m in panel.time_marks]
        on_default = [m for m in got if any(m == pytest.approx(w, rel=1e-9) for w in want)]
        assert len(on_default) == len(want) >= 1, (got, want)
        assert len(got) - len(on_default) >= 1  # the thesis model's path


def test_time_marks_sit_on_the_path_and_skip_gaps():
    import matplotlib.pyplot as plt

    from reentry_gms.analysis.report_figures import time_marks

    t = np.arange(0.0, 101.0)
    x, y = np.cos(t / 50), np.sin(t / 50)
    y[50] = np.nan
    fig, ax = plt.subplots()
    marks = time_marks(ax, t, x, y, 25.0)
    assert [m.t for m in marks] == [0.0, 25.0, 75.0, 100.0]
    assert all((m.x, m.y) == (x[int(m.t)], y[int(m.t)]) for m in marks)
    assert [tx.get_text() for tx in ax.texts] == ["0 s", "25 s", "75 s", "100 s"]
    assert ax.report_time_marks == marks
    plt.close(fig)


def test_study_root_paths_carry_time_marks(report_result):
    """Figs. 7-3/7-7/7-9 mark the root of each drawn case every STUDY_MARK_STEP s over
    0..100 s, on the case's own root path."""
    from reentry_gms.analysis import root_paths as rps
    from reentry_gms.analysis.report_figures import STUDY_MARK_STEP

    (panel,) = report_result.axes["fig_7_3_7_7_7_9_root_paths.png"]
    per_case = int(round(rps.T_END / STUDY_MARK_STEP)) + 1
    assert len(panel.time_marks) == 4 * per_case
    spec = next(s for s in rps.CASES if s.number == 11)
    path = rps.root_path(spec, np.arange(0.0, rps.T_END + rps.DT / 2, rps.DT))
    marks_11 = panel.time_marks[2 * per_case : 3 * per_case]
    for m in marks_11:
        k = path.k[int(np.argmin(np.abs(path.t - m.t)))]
        assert (m.x, m.y) == pytest.approx((k.real, k.imag), rel=1e-9, abs=1e-12)
