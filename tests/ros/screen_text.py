"""Text read back from a screenshot of the Rerun web viewer, whose canvas holds all its text
(tick labels, the latency badge, the readout): Debian's Tesseract (``tesseract`` CLI, 5.3)
on crops of the PNG. Pixel boxes are (x0, y0, x1, y1) in screenshot pixels."""

from __future__ import annotations

import io
import re
import shutil
import subprocess
from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageOps

TESSERACT = "tesseract"
SCALE = 3  # upscaling before OCR: the viewer's 11-12 px glyphs read best at 3x, thresholded
THRESHOLD = 200  # grey level [0-255] below which a pixel is ink
PAD = 8  # white border [px], Tesseract misses glyphs that touch the image edge
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?")
DASHES = str.maketrans({"\u2212": "-", "\u2013": "-", "\u2014": "-"})  # Rerun draws U+2212


def ocr_problem() -> str:
    """Why the canvas cannot be read here ('' when it can)."""
    if shutil.which(TESSERACT) is None:
        return "no tesseract (apt-get install -y tesseract-ocr; make setup does)"
    return ""


@dataclass(frozen=True)
class Word:
    text: str
    x: int  # left edge [px in the screenshot]
    y: int  # vertical centre [px in the screenshot]
    conf: float  # Tesseract's confidence [0, 100]


def words(png: bytes | Image.Image, box: tuple[int, int, int, int], psm: int = 6) -> list[Word]:
    """Tesseract's words in ``box`` of the screenshot, in screenshot coordinates."""
    im = png if isinstance(png, Image.Image) else Image.open(io.BytesIO(png))
    crop = ImageOps.expand(im.convert("L").crop(box), border=PAD, fill=255)
    crop = crop.resize((crop.width * SCALE, crop.height * SCALE), Image.LANCZOS)
    # the labels are light grey (~165 on 255), anti-aliased: black on white reads better
    crop = crop.point(lambda v: 0 if v < THRESHOLD else 255)
    buf = io.BytesIO()
    crop.save(buf, "PNG")
    tsv = subprocess.run(
        [TESSERACT, "stdin", "stdout", "--psm", str(psm), "tsv"],
        input=buf.getvalue(), capture_output=True, check=True, timeout=60,
    ).stdout.decode()  # fmt: skip
    out = []
    for line in tsv.splitlines()[1:]:
        f = line.split("\t")
        if len(f) == 12 and f[11].strip():
            left, top = (int(f[i]) // SCALE - PAD for i in (6, 7))
            y = box[1] + top + int(f[9]) // SCALE // 2
            out.append(Word(f[11].strip(), box[0] + left, y, float(f[10])))
    return out


def text(png: bytes, box: tuple[int, int, int, int]) -> str:
    """The words in ``box`` joined by spaces (top to bottom, left to right as Tesseract reads)."""
    return " ".join(w.text for w in words(png, box)).translate(DASHES)


def shown_time(readout: str) -> float | None:
    """The mission time [s] of the cockpit readout's "ELAPSED TIME T+ 39.5 s" (its "s" is read as
    "$" or "5" at times, so the unit is not required), or None."""
    m = re.search(r"T\+\s*(-?\d+(?:\.\d+)?)", readout)
    return float(m.group(1)) if m else None


def latency_badge(top_bar: str) -> float | None:
    """The seconds of the viewer's top-bar badge "61.8 s latency" (one decimal), or None."""
    # between number and word: the unit and what Tesseract makes of it ("s", "5", "$", ". s");
    # in the number, a stray dot ("5.4.7" for 54.7): the last dot is the decimal point
    m = re.search(r"(\d[\d.]*\.\d)\d*[\s.,:;'$sS5]{0,6}latency", top_bar)
    if not m:
        return None
    whole, _, tenths = m.group(1).rpartition(".")
    return float(f"{whole.replace('.', '')}.{tenths}")


def number(word: str) -> float | None:
    """The word as a number when it is one whole (a tick label), else None."""
    w = word.translate(DASHES)
    return float(w) if NUMBER.fullmatch(w) else None


@dataclass(frozen=True)
class AxisLabels:
    """Numbers read in a plot's y-axis label column, top to bottom."""

    values: list[float]
    ys: list[int]  # their vertical centres [px]
    strip: tuple[int, int, int, int]  # the column read [px]; empty when no plot frame was found
    raw: list[str]  # every word read there

    @property
    def is_axis(self) -> bool:
        """At least two numbers, each lower on the screen smaller: a y axis' tick labels."""
        return len(self.values) >= 2 and all(np.diff(self.values) < 0)


def plot_frame(gray: np.ndarray, box: tuple[int, int, int, int]) -> tuple[int, int, int] | None:
    """The left edge of a time-series plot's frame inside ``box``: (x, top, bottom) [px] of the
    first column whose pixels are non-white over most of the box' middle rows (the frame line
    runs the plot's height; labels, titles and data lines cover a fraction), or None."""
    x0, y0, x1, y1 = box
    h = y1 - y0
    mid = gray[y0 + h // 4 : y1 - h // 4, x0:x1] < 250
    cols = np.flatnonzero(mid.mean(axis=0) > 0.9)
    if cols.size == 0:
        return None
    x = x0 + int(cols[0])
    line = gray[y0:y1, x] < 250
    top = bottom = h // 2  # the frame line's run through the middle row
    while top > 0 and line[top - 1]:
        top -= 1
    while bottom < h - 1 and line[bottom + 1]:
        bottom += 1
    return x, y0 + top, y0 + bottom


def y_axis_labels(png: bytes, box: tuple[int, int, int, int]) -> AxisLabels:
    """The numbers left of the plot frame found in ``box`` (a plot view's pane below its title
    bar): the column from the pane's left edge to the frame, from half a label above the
    frame's top to half a label below its bottom (the x-axis labels are further down)."""
    im = Image.open(io.BytesIO(png))
    gray = np.asarray(im.convert("L")).astype(int)
    frame = plot_frame(gray, box)
    if frame is None or frame[0] - box[0] < 6:
        return AxisLabels([], [], (box[0], box[1], box[0], box[1]), [])
    x, top, bottom = frame
    strip = (box[0], max(box[1], top - 8), x - 1, min(box[3], bottom + 7))
    # a tick label is centred on its tick, within the frame's height; the x-axis labels below
    # the frame begin where the lowest tick label ends
    return numbers_in(im, strip, (top - 3, bottom + 3))


def numbers_in(
    png: bytes | Image.Image, strip: tuple[int, int, int, int], rows: tuple[int, int] | None = None
) -> AxisLabels:
    """The whole-word numbers read in ``strip``, top to bottom (only those centred within
    ``rows`` [px] when given)."""
    im = png if isinstance(png, Image.Image) else Image.open(io.BytesIO(png))
    top, bottom = rows if rows is not None else (strip[1], strip[3])
    lines = _lines([w for w in words(im, strip) if w.conf >= 30])
    nums = [(y, v) for y, t in lines if top <= y <= bottom and (v := number(t)) is not None]
    return AxisLabels([v for _, v in nums], [y for y, _ in nums], strip, [t for _, t in lines])


def _lines(ws: list[Word], dy: int = 4) -> list[tuple[int, str]]:
    """Words on one line (centres within ``dy`` px) joined without spaces, top to bottom: Rerun
    groups thousands with a thin space ("3 000"), which Tesseract reads as two words."""
    out: list[tuple[int, list[Word]]] = []
    for w in sorted(ws, key=lambda w: w.y):
        if out and w.y - out[-1][0] <= dy:
            out[-1][1].append(w)
        else:
            out.append((w.y, [w]))
    return [(y, "".join(w.text for w in sorted(g, key=lambda w: w.x))) for y, g in out]
