"""The report pages' layout: A4 landscape pages of matplotlib figures (no pyplot state) with TrueType fonts,
so the PDF's text can be searched and copied; the page's regions, tables, wrapped paragraphs and numbers as a
report prints them.  Shared by the case and the batch report."""
from __future__ import annotations

import math
import re
import textwrap
from pathlib import Path

from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from landsurge.reports.landslide_plots import _save
from landsurge.output.files import atomic_path


PAGE = (11.69, 8.27)            # A4 landscape, inches
CONTENT = (0.05, 0.075, 0.97, 0.895)   # left, bottom, right, top of a page's content (figure fraction)
RC = {"pdf.fonttype": 42, "ps.fonttype": 42, "font.size": 9.0, "axes.titlesize": 10.0, "axes.labelsize": 9.0,
      "xtick.labelsize": 8.0, "ytick.labelsize": 8.0, "legend.fontsize": 8.0, "axes.grid": False}
SURFACE_COLOR = "#08306b"
SLIDE_COLOR = "#8c510a"
GROUND_FILL = "#c8b89a"
GROUND_LINE = "#6b5a3e"
SNAPSHOTS_PER_PAGE = 3
WATER_ALPHA_LIGHT = 0.9  # the water of the snapshot pages: the surface line reads over it, the speeds apart
# density-error warnings: the largest |rho/rho0 - 1| of a run above the bound the default preset is validated to
# (docs/validation.md), or the bulk (99th percentile over the water at an output) above the weakly compressible
# design target of 1 % (c0 >= 10 x the fastest flow, Monaghan 1994); a lone impact spike above 1 % is neither
DENSITY_ERROR_LIMIT = 0.03
DENSITY_ERROR_BULK_LIMIT = 0.01
DENSITY_ERROR_TARGET = 0.025  # what the sound-speed advice aims at: the bound with a margin


# ----------------------------------------------------------------------------- numbers
def fmt(value, unit: str = "", sig: int = 3) -> str:
    """``value`` to ``sig`` significant figures with its unit: 13.578 m -> '13.6 m', 169.4 -> '169',
    0.0302 -> '0.0302'; plain decimals from 0.001 to 10^6, else e-notation; None/NaN -> 'n/a'."""
    if value is None or isinstance(value, str):
        return "n/a" if value is None else value
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(v):
        return "n/a"
    if v == 0.0:
        text = "0"
    else:
        v = float(f"{v:.{sig}g}")
        mag = math.floor(math.log10(abs(v)))
        text = f"{v:.{max(sig - 1 - mag, 0)}f}" if -3 <= mag < 6 else f"{v:.{sig - 1}e}"
    return f"{text} {unit}".strip() if unit else text


def _pct(value, sig=2):
    return "n/a" if value is None else fmt(100.0 * float(value), "%", sig)


def _ratio(num, den):
    try:
        num, den = float(num), float(den)
    except (TypeError, ValueError):
        return None
    if not (math.isfinite(num) and math.isfinite(den)) or den == 0.0:
        return None
    return num / den


def _get(d, key):
    value = d.get(key) if isinstance(d, dict) else None
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


# ----------------------------------------------------------------------------- page layout
class _Pages:
    """Pages collected as (title, draw(fig)) and written at the end, so that each footer knows the count."""

    def __init__(self, name: str, kind: str):
        self.name, self.kind = name, kind
        self.items = []

    def add(self, title, draw):
        self.items.append((title, draw))

    def write(self, pdf_path: Path, subject: str) -> Path:
        n = len(self.items)
        meta = {"Title": f"{self.kind}: {self.name}", "Subject": subject, "Creator": "landsurge report"}
        with atomic_path(pdf_path) as tmp, PdfPages(tmp, metadata=meta) as pdf:
            for k, (title, draw) in enumerate(self.items, start=1):
                fig = Figure(figsize=PAGE)
                fig.text(0.05, 0.945, title, fontsize=15, weight="bold", va="center")
                fig.add_artist(Line2D([0.05, 0.97], [0.918, 0.918], color="#3b78b5", lw=1.0,
                                                       transform=fig.transFigure))
                fig.add_artist(Line2D([0.05, 0.97], [0.045, 0.045], color="#999999", lw=0.5,
                                                       transform=fig.transFigure))
                fig.text(0.05, 0.027, f"{self.kind}: {self.name}", fontsize=8, color="#444444", va="center")
                fig.text(0.97, 0.027, f"page {k} of {n}", fontsize=8, color="#444444", ha="right", va="center")
                draw(fig)
                pdf.savefig(fig, dpi=150)
        return pdf_path


def _region(fig, rect):
    """A subfigure over ``rect`` = (left, bottom, right, top) in page fractions."""
    left, bottom, right, top = rect
    gs = fig.add_gridspec(3, 3, width_ratios=[max(left, 1e-6), right - left, max(1.0 - right, 1e-6)],
                          height_ratios=[max(1.0 - top, 1e-6), top - bottom, max(bottom, 1e-6)], wspace=0, hspace=0)
    return fig.add_subfigure(gs[1, 1])


class _Graphics:
    """Draws a graphic into a page region and, once, into a PNG of the same size under report/."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.written: list[Path] = []

    def place(self, fig, rect, draw, png_name):
        draw(_region(fig, rect))
        path = self.folder / png_name
        if path not in self.written:
            size = ((rect[2] - rect[0]) * PAGE[0], (rect[3] - rect[1]) * PAGE[1])
            png = Figure(figsize=size)
            draw(png)
            _save(png, path)
            self.written.append(path)


def _wrap(text, width_frac, fontsize, fig_width_in=PAGE[0], bold=False):
    """``text`` wrapped to the width of a table column (page fraction); returns its lines."""
    chars = max(4, int((width_frac - 0.008) * fig_width_in * 72.0 / ((0.68 if bold else 0.6) * fontsize)))
    out = []
    for part in str(text).split("\n"):
        words = []
        for word in part.split(" "):   # a long dotted path or name breaks after its dots and underscores
            if len(word) <= chars:
                words.append(word)
                continue
            line = ""
            for piece in re.split(r"(?<=[._/])", word):
                if line and len(line) + len(piece) > chars:
                    words.append(line)
                    line = ""
                line += piece
            words.append(line)
        lines, line = [], ""
        for word in words:
            if len(word) > chars:
                if line:
                    lines.append(line)
                pieces = textwrap.wrap(word, chars, break_long_words=True)
                lines.extend(pieces[:-1])
                line = pieces[-1]
            elif not line:
                line = word
            elif len(line) + 1 + len(word) <= chars:   # (pieces of a broken word never fit beside each other)
                line += " " + word
            else:
                lines.append(line)
                line = word
        lines.append(line)
        out.extend(lines or [""])
    return out


def _plain(text):
    """Text shown as typed: a '$' in a description or an error message must not start mathtext."""
    return str(text).replace("$", r"\$")


def _row_heights(rows, widths, fontsize):
    line_h = fontsize * 1.32 / 72.0 / PAGE[1]
    return [max(len(_wrap(c, w, fontsize, bold=(r == 0))) for c, w in zip(row, widths)) * line_h + 0.4 * line_h
            for r, row in enumerate(rows)], line_h


def _table(fig, x0, y_top, widths, header, rows, *, fontsize=9.0, aligns=None, row_colors=None,
           bold_first=False):
    """A ruled table in page fractions from (x0, y_top) down; returns the y of its bottom."""
    aligns = aligns or ["left"] * len(widths)
    total = sum(widths)
    heights, line_h = _row_heights([header] + list(rows), widths, fontsize)
    y = y_top
    for r, (row, hgt) in enumerate(zip([header] + list(rows), heights)):
        if r == 0:
            fig.add_artist(Rectangle((x0, y - hgt), total, hgt, transform=fig.transFigure, facecolor="#dde6f0",
                                     edgecolor="none", zorder=0))
        elif r % 2 == 0:
            fig.add_artist(Rectangle((x0, y - hgt), total, hgt, transform=fig.transFigure, facecolor="#f4f6f8",
                                     edgecolor="none", zorder=0))
        x = x0
        color = "black" if r == 0 or row_colors is None else (row_colors[r - 1] or "black")
        for c, (cell, w, align) in enumerate(zip(row, widths, aligns)):
            lines = _wrap(cell, w, fontsize, bold=(r == 0))
            tx = x + 0.004 if align == "left" else x + w - 0.004
            weight = "bold" if r == 0 or (bold_first and c == 0) else "normal"
            fig.text(tx, y - 0.2 * line_h, _plain("\n".join(lines)), fontsize=fontsize, ha=align, va="top",
                     weight=weight, color=color, linespacing=1.15)
            x += w
        y -= hgt
        if r == 0:
            fig.add_artist(Line2D([x0, x0 + total], [y, y], color="#555555", lw=0.8,
                                                   transform=fig.transFigure))
    fig.add_artist(Line2D([x0, x0 + total], [y, y], color="#555555", lw=0.8,
                                           transform=fig.transFigure))
    fig.add_artist(Line2D([x0, x0 + total], [y_top, y_top], color="#555555", lw=0.8,
                                           transform=fig.transFigure))
    return y


def _line_height(fontsize):
    """The height :func:`_paragraphs` gives a line, as a fraction of the page height."""
    return fontsize * 1.45 / 72.0 / PAGE[1]


def _paragraphs_height(items, *, width, fontsize):
    """The height :func:`_paragraphs` takes for ``items``, as a fraction of the page height."""
    return sum((len(_wrap(item, width, fontsize)) + 0.25) * _line_height(fontsize) for item in items)


def _paragraphs(fig, x, y, items, *, width=0.9, fontsize=10.0, color="black", bullet=""):
    """Wrapped lines from (x, y) down; returns the y below them."""
    line_h = _line_height(fontsize)
    for item in items:
        lines = _wrap(item, width, fontsize)
        text = "\n".join((bullet + lines[0],) + tuple(" " * len(bullet) * 2 + ln for ln in lines[1:]))
        fig.text(x, y, _plain(text), fontsize=fontsize, va="top", color=color, linespacing=1.25)
        y -= (len(lines) + 0.25) * line_h
    return y


def _note(fig, text, y=0.5):
    fig.text(0.5, y, text, ha="center", va="center", fontsize=12, color="#444444", wrap=True)
