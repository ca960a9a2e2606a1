"""The canvas reader of the browser tests (``tests/ros/screen_text.py``) on a real screenshot of
the web viewer, docs/review_web_live.png (1600x900, the blueprint's current layout, a real run
940-1120 s), without a browser: it reads every flight-context plot's y tick labels, and reads
none once those labels are erased from the same pixels or over the plots' titles and lines."""

from __future__ import annotations

import io

import pytest
from PIL import Image

from tests.ros import screen_text
from tests.ros.harness import ROOT
from tests.ros.test_live_view import FLIGHT_PANES, READOUT_BOX, TOP_BAR_BOX, _px, _tick_labels

SHOT = ROOT / "docs" / "review_web_live.png"


@pytest.fixture(scope="module")
def png() -> bytes:
    if reason := screen_text.ocr_problem():
        pytest.skip(f"the canvas text cannot be read here: {reason}")
    return SHOT.read_bytes()


@pytest.fixture(scope="module")
def labels(png) -> dict[str, screen_text.AxisLabels]:
    return _tick_labels(png)


def test_every_flight_plot_of_the_screenshot_reads_as_a_y_axis(labels):
    assert set(labels) == set(FLIGHT_PANES)
    assert all(lab.is_axis for lab in labels.values()), {
        k: lab.raw for k, lab in labels.items() if not lab.is_axis
    }
    # Rerun groups thousands with a thin space: "3 000" is one label
    assert labels["heat rate"].values == [3000.0, 2000.0, 1000.0]
    assert labels["flight-path angle"].values == [0.1, 0.0, -0.1, -0.2, -0.3]


def test_erased_tick_labels_and_the_plots_titles_and_lines_read_as_no_axis(png, labels):
    """The same pixels with only the label column painted white: no axis in any plot (the
    check depends on the labels, not on the frame, grid, lines, title or legend); a strip of the
    same size over each plot's title bar, line and legend: no axis either."""
    im = Image.open(io.BytesIO(png)).convert("RGB")
    for lab in labels.values():
        x0, y0, x1, y1 = lab.strip
        im.paste((255, 255, 255), (x0, y0, x1 + 1, y1 + 1))
    buf = io.BytesIO()
    im.save(buf, "PNG")
    erased = _tick_labels(buf.getvalue())
    assert not any(lab.is_axis for lab in erased.values()), {
        k: lab.values for k, lab in erased.items()
    }
    assert all(lab.strip == labels[k].strip for k, lab in erased.items())  # frames found again
    for name, lab in labels.items():
        x0, y0, x1, y1 = lab.strip
        pane = _px(png, FLIGHT_PANES[name])
        control = screen_text.numbers_in(png, (x1 + 20, pane[1] - 28, 2 * x1 - x0 + 20, y1))
        assert not control.is_axis, (name, control)


def test_the_readout_time_and_the_latency_badge_are_read(png):
    assert screen_text.shown_time(screen_text.text(png, _px(png, READOUT_BOX))) == 1023.0
    assert screen_text.latency_badge(screen_text.text(png, _px(png, TOP_BAR_BOX))) == 191.5


def test_ocr_misreads_of_units_and_dashes():
    # strings Tesseract returned from the viewer's canvas
    assert screen_text.shown_time("ELAPSED TIME T+ 1039.0 $s") == 1039.0
    assert screen_text.latency_badge("A Software rasterizer 228.6 5 latency < - Q~") == 228.6
    assert screen_text.latency_badge("A Software rasterizer --98.6 s latency") == 98.6
    assert screen_text.latency_badge("& Software rasterizer 61.3. s latency < - Q~") == 61.3
    assert screen_text.latency_badge("A Software rasterizer 65.15 latency < - Q~") == 65.1
    assert screen_text.latency_badge("A Software rasterizer = 5.4.7 s latency < - Q~") == 54.7
    assert screen_text.latency_badge("A Software rasterizer Q~ Search command") is None
    assert screen_text.number("\u22120.5") == -0.5
    assert screen_text.number("2:2") is None and screen_text.number("#0") is None
    words = [screen_text.Word("000", 20, 101, 90.0), screen_text.Word("3", 10, 100, 90.0)]
    assert screen_text._lines(words) == [(100, "3000")]
    axis = screen_text.AxisLabels([7.5, 7.4], [10, 50], (0, 0, 1, 1), [])
    assert axis.is_axis
    assert not screen_text.AxisLabels([7.5, 74.0], [10, 50], (0, 0, 1, 1), []).is_axis
    assert not screen_text.AxisLabels([7.5], [10], (0, 0, 1, 1), []).is_axis
