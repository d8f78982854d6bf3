"""The report's pages and the screening's text as a reader meets them: no code names, numbers that show the
difference they claim, snapshots on one speed scale and balanced over the pages, things inside their boxes."""
import json
import math
import re

import numpy as np
import pytest
from click.testing import CliRunner
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PathCollection
from matplotlib.figure import Figure

from conftest import STUDIES
from landsurge.cli import main, screening_command
from landsurge.reports.landslide_plots import run_speed_scale, run_water_speeds, snapshot_figure, water_speed_scale
from landsurge.reports.case import _Case, _snapshot_pages, snapshot_page_split
from landsurge.reports.provenance import _provenance_page
from landsurge.reports.screening_pages import _validity_value
from landsurge.reports.pages import PAGE, SNAPSHOTS_PER_PAGE, _Graphics
from landsurge.scenes.schema import Scene
from landsurge.screening.text import distinct_digits, validity_text
from test_report import _texts, valley_report, valley_run  # noqa: F401  (module fixtures: small real runs)

CODE_NAMES = ("inside_validity", "synolakis_H_over_h", "x_over_x_M", "alpha_deg", "3d_F", "_at_impact_zone_m")


def _all_axes(fig):
    """Every Axes of a page, those of its subfigures too, once each."""
    out = list(fig.axes)
    for sub in getattr(fig, "subfigs", []):
        out += [ax for ax in _all_axes(sub) if ax not in out]
    return out


# ----------------------------------------------------------------------------- numbers that show the difference
def test_distinct_digits_show_a_value_apart_from_its_bound():
    assert f"{3.3312:.3g}" == "3.33"                        # what the table printed: 'B = 3.33 > 3.33'
    text = distinct_digits(3.3312, 3.33)
    assert text != "3.33" and float(text) > 3.33 and text.startswith("3.33")
    below = distinct_digits(3.32999, 3.33)
    assert float(below) < 3.33 and below != "3.33"
    assert distinct_digits(25.0, 6.83) == "25"                # no needless digits
    assert distinct_digits(0.5226, 0.86) == "0.523"
    entry = {"value": 3.3312, "range": [0.74, 3.33], "inside": False}
    assert validity_text({"B": entry}, ["B"]) == f"OUTSIDE validity range (B = {text} > 3.33)"
    # the report's validity table: the value against the bound as the page prints it
    shown = _validity_value(entry)
    assert float(shown) > 3.33 and shown != "3.33"
    assert _validity_value({"value": 0.5226, "range": [0.86, 6.83], "inside": False}) == "0.523"


# ----------------------------------------------------------------------------- landsurge screen
def test_screen_of_a_2d_scene_leaves_out_the_3d_rows_and_the_code_names():
    scene = str(STUDIES / "reservoir_landslide.yaml")
    res = CliRunner().invoke(screening_command, [scene])
    assert res.exit_code == 0, res.output
    rows = res.output.splitlines()
    assert not [r for r in rows if r.startswith("3D")], res.output
    for name in CODE_NAMES:
        assert name not in res.output, name
    assert "inside the formulas' validity ranges (2D): no (" in res.output
    assert "x/h: the distance over the depth" in res.output
    assert not re.search(r"\bX = ", res.output)
    with_3d = CliRunner().invoke(screening_command, [scene, "--3d"])
    assert with_3d.exit_code == 0, with_3d.output
    assert [r for r in with_3d.output.splitlines() if r.startswith("3D first crest")]
    assert "inside_validity" not in with_3d.output and "synolakis_H_over_h" not in with_3d.output


def test_run_at_screening_fidelity_says_what_it_did(tmp_path):
    res = CliRunner().invoke(main, ["run", str(STUDIES / "reservoir_landslide.yaml"), "--fidelity", "screening",
                                    "--out", str(tmp_path / "scr"), "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "0 fluid" not in res.output and "0 steps" not in res.output
    assert "empirical screening only (no SPH run)" in res.output
    assert "inside_validity" not in res.output and "screen_" not in res.output
    assert "inside the formulas' validity ranges: no (F = " in res.output
    assert "impact speed " in res.output and " m/s" in res.output


def test_report_pages_hold_no_code_names(valley_report):  # noqa: F811
    folder, pdf = valley_report
    text = " ".join(_texts(pdf))
    for name in CODE_NAMES:
        assert name not in text, name
    screening = json.loads((folder / "screening.json").read_text())
    if any(k.startswith("3d_") for k in screening.get("validity") or {}):
        assert "3D relations" in " ".join(text.split())   # left out, and said so


# ----------------------------------------------------------------------------- snapshot pages
@pytest.mark.parametrize("n", range(1, 11))
def test_snapshot_pages_never_hold_a_lone_snapshot(n):
    counts = snapshot_page_split(n)
    assert sum(counts) == n
    assert len(counts) == math.ceil(n / SNAPSHOTS_PER_PAGE)       # no more pages than needed
    assert max(counts) <= SNAPSHOTS_PER_PAGE and max(counts) - min(counts) <= 1
    assert n == 1 or min(counts) >= 2
    assert snapshot_page_split(7) == [3, 2, 2]


def test_one_speed_scale_for_every_snapshot_and_frame(valley_run, tmp_path):  # noqa: F811
    # the scale pools all snapshots: a splash in one does not set it, nor does the quietest one
    quiet, busy = np.full(1000, 0.1), np.concatenate([np.linspace(0.0, 4.0, 999), [60.0]])
    top = water_speed_scale([quiet, busy])
    assert top == pytest.approx(np.percentile(np.concatenate([quiet, busy]), 99.5))
    assert 3.0 < top < 5.0
    assert water_speed_scale([busy, quiet]) == top           # one value, whatever the order
    assert water_speed_scale([]) == 1.0 and water_speed_scale([np.zeros(5)]) == 1.0
    # a result folder: its frames and snapshots pooled, and the same scale on every report snapshot
    vmax = run_speed_scale(valley_run)
    assert vmax == water_speed_scale(run_water_speeds(valley_run)) and vmax > 0.0
    case = _Case(valley_run)
    snaps = case.snapshots()
    assert snaps
    norms = []
    for draw in _snapshot_pages(case, _Graphics(tmp_path), snaps):
        fig = Figure(figsize=PAGE)
        draw(fig)
        norms += [c.norm.vmax for ax in _all_axes(fig) for c in ax.collections
                  if isinstance(c, PathCollection) and c.get_array() is not None]
    assert len(norms) == len(snaps) and norms == [pytest.approx(vmax)] * len(snaps)
    scene = Scene.model_validate(json.loads((valley_run / "scene.json").read_text()))
    for snap in snaps:
        fig = snapshot_figure(scene, snap, vmax=vmax)
        assert [c.norm.vmax for c in fig.axes[0].collections if c.get_array() is not None] == [pytest.approx(vmax)]


def test_colour_bar_no_taller_than_its_plot(valley_run, tmp_path):  # noqa: F811
    scene = Scene.model_validate(json.loads((valley_run / "scene.json").read_text()))
    case = _Case(valley_run)
    snaps = case.snapshots()
    fig = snapshot_figure(scene, snaps[-1], vmax=run_speed_scale(valley_run))
    FigureCanvasAgg(fig).draw()
    ax, cax = fig.axes[0], fig.axes[-1]
    assert cax is not ax and cax.get_ylabel().startswith("water speed")
    plot, bar = ax.get_position(), cax.get_position()
    assert bar.height <= plot.height + 1e-9
    assert bar.y0 >= plot.y0 - 1e-9 and bar.y1 <= plot.y1 + 1e-9
    assert bar.x0 >= plot.x1                                  # beside the plot, not over it
    # the report's snapshot pages: the bar spans the snapshots drawn, not the empty slots of a short page
    for draw in _snapshot_pages(case, _Graphics(tmp_path), snaps):
        page = Figure(figsize=PAGE)
        draw(page)
        FigureCanvasAgg(page).draw()
        axes = _all_axes(page)
        bars = [a for a in axes if a.get_ylabel().startswith("water speed")]
        plots = [a for a in axes if a not in bars]
        assert len(bars) == 1
        top = max(p.get_position().y1 for p in plots)
        bottom = min(p.get_position().y0 for p in plots)
        assert bars[0].get_position().height <= top - bottom + 1e-9


# ----------------------------------------------------------------------------- provenance
def test_scene_hash_fits_its_cell(valley_run):  # noqa: F811
    case = _Case(valley_run)
    digest = str(case.summary.get("scene_hash") or "")
    if len(digest) < 64:
        digest = "f7a27ec03b0b89701f1887f26e6fa6ea2cb31a3ee6b6d1798a619a8af3f2757a"
        case.summary["scene_hash"] = digest
    fig = Figure(figsize=PAGE)
    renderer = FigureCanvasAgg(fig).get_renderer()
    _provenance_page(case, [])(fig)
    cells = [t for t in fig.texts if digest[:16] in t.get_text().replace("\n", "")]
    assert len(cells) == 1
    assert cells[0].get_text().replace("\n", "") == digest      # all of it, wrapped, nothing lost
    right = (0.05 + 0.13 + 0.33) * fig.bbox.width                # the Run table's right edge
    assert cells[0].get_window_extent(renderer).x1 <= right
    # nothing else in the Run table runs over its edge either
    run_table = [t for t in fig.texts if t.get_position()[0] < 0.5 and t.get_position()[1] < 0.87]
    assert run_table and all(t.get_window_extent(renderer).x1 <= right for t in run_table)


# ----------------------------------------------------------------------------- the summary page
def test_a_few_long_warnings_stay_on_the_summary_page(valley_run, tmp_path):  # noqa: F811
    """The four warnings of the reservoir run at dx = 2 m (a density error with its advice, the bulk error, a
    late run-up, the screening outside its ranges) stay on page 1, above the footer, in readable type."""
    import shutil

    from landsurge.reports.case import WARNING_SIZES, _title_page, _warnings
    from test_report import _lowest_text

    folder = tmp_path / "case"
    shutil.copytree(valley_run, folder)
    summary = json.loads((folder / "summary.json").read_text())
    summary.update(max_density_error=0.050, max_density_error_time_s=12.7, max_density_error_x_m=110.0,
                   max_density_error_y_m=18.1, max_density_error_kind="tension", density_error_p99_max=0.014,
                   time_of_max_runup_s=summary["simulated_time_s"], runup_status="not_peaked",
                   time_of_max_wave_amplitude_s=0.5 * summary["simulated_time_s"])
    (folder / "summary.json").write_text(json.dumps(summary))
    case = _Case(folder)
    assert len(_warnings(case)) == 4
    draw = _title_page(case)
    assert draw.warnings_page is None
    assert _lowest_text(draw) >= 0.045
    fig = Figure(figsize=PAGE)
    draw(fig)
    red = [t for t in fig.texts if t.get_text().startswith("• ")]
    assert len(red) == 4 and min(t.get_fontsize() for t in red) >= min(WARNING_SIZES)
