"""The batch report and the batch's case reports say what each plot and page really shows.

Plots of a result against one input use only the cases that differ from the base in that input alone; ranges of
the varied inputs leave out rows that failed validation; a colour scale over one value is stated, not drawn; a
batch case's report is titled with its case id and the inputs its row changed.  Most tests build a batch folder
with the batch's own writers (no runs); one runs a tiny batch (dx = 4 m to t = 1 s, 2-3 s a case)."""
import csv
import json

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure
from pypdf import PdfReader

from conftest import STUDIES
from landsurge.reports import batch_report, pages
from landsurge.workflows.batch import CASE_INPUTS_FILE, prepare_cases, run_batch, summary_columns, write_summary
from landsurge.output.files import write_summary_json
from landsurge.reports.batch_report import RESULTS, build_batch_report, cases_varying_only, most_common_values
from landsurge.reports.case import build_case_report
from landsurge.workflows.table import read_case_table

BASE = STUDIES / "reservoir_landslide.yaml"
DENSITY, FRICTION, LENGTH, THICKNESS = ("slide.density_kgm3", "slide.friction_angle_deg", "slide.length_m",
                                        "slide.thickness_m")
PATHS = ["description", DENSITY, FRICTION, LENGTH, THICKNESS]
# the base scene's values (studies/reservoir_landslide.yaml)
BASE_INPUTS = {"description": "base", DENSITY: 2600.0, FRICTION: 12.0, LENGTH: 40.0, THICKNESS: 10.0}
FILLED = "the base case and the cases that vary only slide.density_kgm3"
FADED = "cases that also vary other inputs"


def amplitude(inputs):
    """A made-up result: density raises the wave, friction lowers it steeply (so a friction case drawn at the
    base density would look like a density effect)."""
    return (2.0 + 0.002 * (inputs[DENSITY] - 2600.0) - 0.4 * (inputs[FRICTION] - 12.0)
            + 0.05 * (inputs[LENGTH] * inputs[THICKNESS] - 400.0))


def case_row(case_id, status="ok", **changes):
    """A summary row as the batch writes it: the base inputs with ``changes`` (scene path -> value)."""
    inputs = dict(BASE_INPUTS, description=f"case {case_id}", **{
        {"density": DENSITY, "friction": FRICTION, "length": LENGTH, "thickness": THICKNESS}[k]: v
        for k, v in changes.items()})
    row = {"case_id": case_id, **inputs, "status": status, "n_fluid_particles": 400, "dx_m": 4.0,
           "run_time_s": 2.0, "wall_time_s": 3.0, "numba_threads": 1, "result_dir": f"cases/{case_id}"}
    if status == "ok":
        amp = amplitude(inputs)
        row.update(max_slide_speed_mps=15.0 + 0.001 * inputs[DENSITY], impact_speed_mps=8.0 + 0.1 * amp,
                   max_wave_amplitude_m=amp, max_wave_height_m=1.4 * amp, max_runup_m=1.5 * amp,
                   screen_amplitude_max_m=0.8 * amp, screen_wave_height_max_m=1.2 * amp, screen_runup_m=1.3 * amp,
                   screen_impact_speed_mps=9.0, screen_inside_validity=True)
    return row


def write_batch_folder(folder, rows, *, base_inputs=BASE_INPUTS):
    """summary.csv/xlsx and batch.json as run_batch writes them; ``base_inputs=None``: an older batch.json
    without the base scene's values."""
    folder.mkdir(parents=True, exist_ok=True)
    write_summary(folder, summary_columns(PATHS), rows)
    batch = {"table": str(folder / "study.csv"), "base_scene": str(BASE), "input_columns": PATHS,
             "input_column_labels": PATHS, "cases": [r["case_id"] for r in rows], "started": "s", "finished": "f",
             "workers": 1, "numba_threads": 1, "scheduler": None, "wall_time_s": 12.0}
    if base_inputs is not None:
        batch["base_inputs"] = base_inputs
    write_summary_json(folder / "batch.json", batch)
    return folder


def captured_drawings(monkeypatch, folder):
    """Build the batch report of ``folder`` and return {PNG name: the draw function of that graphic}, to draw
    again on a Figure and read its data."""
    drawings = {}
    place = pages._Graphics.place

    def recording_place(self, fig, rect, draw, png_name):
        drawings[png_name] = draw
        return place(self, fig, rect, draw, png_name)

    monkeypatch.setattr(pages._Graphics, "place", recording_place)
    pdf = build_batch_report(folder)
    return drawings, pdf


def drawn(draw):
    fig = Figure(figsize=pages.PAGE)
    draw(fig)
    return fig


def line(ax, label):
    hits = [ln for ln in ax.get_lines() if ln.get_label() == label]
    assert len(hits) == 1, [ln.get_label() for ln in ax.get_lines()]
    return np.asarray(hits[0].get_xdata(), dtype=float), np.asarray(hits[0].get_ydata(), dtype=float)


def texts(pdf):
    return [page.extract_text() or "" for page in PdfReader(str(pdf)).pages]


def page_with(pages, title):
    hits = [t for t in pages if title in t]
    assert len(hits) == 1, title
    return hits[0]


# ----------------------------------------------------------------------------- item 4: one input at a time
def test_cases_varying_only_keeps_the_base_and_the_cases_that_vary_that_input_alone():
    table = pd.DataFrame([case_row("base"), case_row("dense", density=2200.0), case_row("rough", friction=16.0),
                          case_row("both", density=2200.0, friction=16.0),
                          case_row("near_base", density=2600.0 * (1 + 1e-12)),      # equal within 1e-9
                          case_row("off_base", friction=12.0 * (1 + 1e-6))])         # not equal
    inputs = [DENSITY, FRICTION, LENGTH, THICKNESS]           # the description is free text, never an input
    density_alone = cases_varying_only(table, DENSITY, BASE_INPUTS, inputs)
    assert list(table["case_id"][density_alone]) == ["base", "dense", "near_base"]
    friction_alone = cases_varying_only(table, FRICTION, BASE_INPUTS, inputs)
    assert list(table["case_id"][friction_alone]) == ["base", "rough", "near_base", "off_base"]
    # read back from summary.csv (numbers as text, a list cell as YAML) they compare the same way
    text = table.astype(str)
    assert list(text["case_id"][cases_varying_only(text, DENSITY, BASE_INPUTS, inputs)]) == \
        ["base", "dense", "near_base"]
    lists = pd.DataFrame({"case_id": ["a", "b"], "profile": ["[[0.0, 72.0], [82.42, 42.0]]", "[[0, 72], [80, 42]]"],
                          DENSITY: [2600, 3000]})
    assert list(cases_varying_only(lists, DENSITY, {"profile": [[0, 72], [82.42, 42]], DENSITY: 2600},
                                   ["profile", DENSITY])) == [True, False]


def test_most_common_values_is_the_fallback_base_over_the_valid_rows():
    table = pd.DataFrame({"case_id": list("abcde"), DENSITY: [2600.0, 2200.0, 2600.0, -500.0, -500.0],
                          FRICTION: [12.0, 8.0, 16.0, 12.0, 12.0],
                          "status": ["ok", "ok", "ok", "invalid: row 5", "invalid: row 6"]})
    # -500 twice, but only in rows that failed validation; a tie (12, 8, 16 once each) goes to the earliest row
    assert most_common_values(table, [DENSITY, FRICTION]) == {DENSITY: 2600.0, FRICTION: 12.0}


def test_the_density_plot_leaves_a_friction_case_out_of_its_trend(tmp_path, monkeypatch):
    rows = [case_row("base"), case_row("dense", density=2200.0), case_row("rough", friction=16.0)]
    folder = write_batch_folder(tmp_path / "study", rows)
    drawings, pdf = captured_drawings(monkeypatch, folder)
    fig = drawn(drawings["against_slide_density_kgm3.png"])
    amplitude_axes = fig.axes[0]
    assert amplitude_axes.get_ylabel() == RESULTS[0][1]
    x, y = line(amplitude_axes, FILLED)                       # the trend: base and density case only
    assert x.tolist() == [2200.0, 2600.0]
    assert y == pytest.approx([amplitude(dict(BASE_INPUTS, **{DENSITY: 2200.0})), amplitude(BASE_INPUTS)])
    fx, fy = line(amplitude_axes, FADED)                      # the friction case, at the base density, faded
    assert fx.tolist() == [2600.0] and fy == pytest.approx([amplitude(dict(BASE_INPUTS, **{FRICTION: 16.0}))])
    runup_axes = fig.axes[1]
    assert line(runup_axes, FILLED)[0].tolist() == [2200.0, 2600.0] and runup_axes.get_ylabel() == RESULTS[1][1]
    friction = drawn(drawings["against_slide_friction_angle_deg.png"]).axes[0]
    assert line(friction, "the base case and the cases that vary only slide.friction_angle_deg")[0].tolist() == \
        [12.0, 16.0]
    page = page_with(texts(pdf), "Results against slide.density_kgm3")
    assert f"filled: {FILLED}; faded: {FADED}" in " ".join(page.split())
    assert "base: the base scene's values" in page
    assert (folder / "report" / "against_slide_density_kgm3.png").is_file()


def test_without_recorded_base_values_the_most_common_values_are_the_base(tmp_path, monkeypatch):
    rows = [case_row("base"), case_row("base_again"), case_row("dense", density=2200.0),
            case_row("rough", friction=16.0)]
    folder = write_batch_folder(tmp_path / "older", rows, base_inputs=None)
    drawings, pdf = captured_drawings(monkeypatch, folder)
    axes = drawn(drawings["against_slide_density_kgm3.png"]).axes[0]
    assert sorted(line(axes, FILLED)[0].tolist()) == [2200.0, 2600.0, 2600.0]
    assert line(axes, FADED)[0].tolist() == [2600.0]
    page = " ".join(page_with(texts(pdf), "Results against slide.density_kgm3").split())
    assert "base: the most common value of each input among the valid cases" in page
    assert "batch.json does not record the base scene's values" in page


def test_an_input_varied_only_together_with_others_says_no_trend_can_be_read(tmp_path, monkeypatch):
    """The shipped study's small_soil varies length, thickness (and start) together: the thickness plot has
    no case that varies the thickness alone."""
    rows = [case_row("base"), case_row("small", length=30.0, thickness=8.0), case_row("large", length=50.0)]
    drawings, pdf = captured_drawings(monkeypatch, write_batch_folder(tmp_path / "sizes", rows))
    axes = drawn(drawings["against_slide_thickness_m.png"]).axes[0]
    assert line(axes, "the base case and the cases that vary only slide.thickness_m")[0].tolist() == [10.0]
    assert line(axes, FADED)[0].tolist() == [8.0, 10.0]             # small (with its length) and large
    page = " ".join(page_with(texts(pdf), "Results against slide.thickness_m").split())
    assert "No two ok cases differ in slide.thickness_m alone" in page
    length = " ".join(page_with(texts(pdf), "Results against slide.length_m").split())
    assert "No two ok cases differ" not in length                       # base and large differ in length alone


# ----------------------------------------------------------------------------- item 5b: ranges of valid rows
def test_varied_input_ranges_leave_out_rows_that_failed_validation(tmp_path):
    rows = [case_row("base"), case_row("dense", density=3000.0), case_row("light", density=2200.0),
            case_row("negative", status="invalid: study.csv row 5 (case negative), column slide.density_kgm3: "
                                         "Input should be greater than 0", density=-500.0)]
    pages = texts(build_batch_report(write_batch_folder(tmp_path / "study", rows)))
    summary = " ".join(pages[0].split())
    assert "2200 to 3000" in summary and "-500" not in summary
    assert "the 1 row(s) that failed validation are left out" in summary
    assert "4: 3 ok, 1 failed (1 invalid)" in summary
    assert "-500" in page_with(pages, "Results of every case")             # the rejected value is still listed


# ----------------------------------------------------------------------------- item 5c: one colour value
def test_a_colour_over_one_value_is_stated_not_drawn(tmp_path, monkeypatch):
    rows = [case_row("base"), case_row("dense", density=3000.0), case_row("light", density=2200.0)]
    drawings, pdf = captured_drawings(monkeypatch, write_batch_folder(tmp_path / "same_size", rows))
    fig = drawn(drawings["amplitude_vs_impact.png"])
    assert len(fig.axes) == 2                                  # the two scatter plots, no colour bar
    assert fig.get_suptitle() == "all cases: slide cross-section 400 m² (slide.length_m × slide.thickness_m)"
    page = page_with(texts(pdf), "Wave amplitude and run-up against the impact speed")
    assert "all cases: slide cross-section 400 m" in page and "401" not in page
    # different cross-sections: a colour bar from the smallest to the largest
    table = pd.DataFrame([case_row("base"), case_row("small", length=30.0, thickness=8.0),
                          case_row("large", length=50.0)])
    colour = batch_report._volume(table, {"input_columns": PATHS})
    fig = drawn(batch_report._draw_amplitude_vs_impact(table, *colour, [(DENSITY, DENSITY)]))
    assert len(fig.axes) == 3 and fig.get_suptitle() == ""
    colours = fig.axes[0].collections[0]
    assert (colours.norm.vmin, colours.norm.vmax) == (240.0, 500.0)
    assert sorted(colours.get_array().tolist()) == [240.0, 400.0, 500.0]


# ----------------------------------------------------------------------------- items 4 and 5a: a real batch
TINY = {"dx_m": "4.0", "t_end_s": "1.0", "output.snapshot_times_s": "[]"}


@pytest.fixture(scope="module")
def density_batch(tmp_path_factory):
    root = tmp_path_factory.mktemp("density_batch")
    table = root / "density.csv"
    with open(table, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["case_id", "base_scene", *TINY, "description", DENSITY])
        writer.writerow(["base", str(BASE), *TINY.values(), "", ""])
        writer.writerow(["dense", str(BASE), *TINY.values(), "a denser slide", "2200"])
        writer.writerow(["negative", str(BASE), *TINY.values(), "", "-500"])
    result = run_batch(table, root / "out", workers=1, progress=False, plots=False, echo=lambda text: None)
    return {"table": table, "out": root / "out", "result": result}


def test_batch_json_records_the_base_scene_values(density_batch):
    info = json.loads((density_batch["out"] / "batch.json").read_text())
    cases = prepare_cases(read_case_table(density_batch["table"]), density_batch["out"])
    assert info["base_inputs"] == {"resolution.dx_m": 1.0, "time.t_end_s": 60.0,
                                   "output.snapshot_times_s": [4.0, 8.0, 10.0, 12.0, 14.2, 18.0, 25.0],
                                   "description": cases[0].scene.description, DENSITY: 2600.0}
    assert info["base_inputs_by_scene"] is None


def test_each_case_folder_records_its_case_id_and_the_inputs_its_row_set(density_batch):
    out = density_batch["out"]
    assert [r["status"] for r in density_batch["result"].rows][:2] == ["ok", "ok"]
    record = json.loads((out / "cases" / "dense" / CASE_INPUTS_FILE).read_text())
    assert record["case_id"] == "dense" and record["row"] == 3
    assert record["base_scene"] == str(BASE.resolve())
    by_path = {item["path"]: item for item in record["inputs"]}
    assert by_path[DENSITY] == {"label": DENSITY, "path": DENSITY, "value": 2200.0, "base_value": 2600.0}
    assert by_path["resolution.dx_m"] == {"label": "dx_m", "path": "resolution.dx_m", "value": 4.0,
                                          "base_value": 1.0}
    base = json.loads((out / "cases" / "base" / CASE_INPUTS_FILE).read_text())
    assert DENSITY not in {item["path"] for item in base["inputs"]}     # a blank cell sets nothing


def test_a_batch_case_report_names_its_case_and_its_varied_inputs(density_batch, tmp_path):
    folder = density_batch["out"] / "cases" / "dense"
    pdf = build_case_report(folder, animation=False)
    reader = PdfReader(str(pdf))
    first = " ".join((reader.pages[0].extract_text() or "").split())
    assert "dense: summary" in first
    assert "Scene reservoir_landslide (batch table density.csv, row 3): a denser slide" in first
    assert "Varied inputs: resolution.dx_m = 4 (base 1); time.t_end_s = 1 (base 60); output.snapshot_times_s = " \
           "[] (base [4.0, 8.0, 10.0, 12.0, 14.2, 18.0, 25.0]); slide.density_kgm3 = 2200 (base 2600)" in first
    assert "description =" not in first                  # the row's description is shown, not listed as varied
    for page in reader.pages:
        assert "landsurge case report: dense" in (page.extract_text() or "")
    assert reader.metadata.title == "landsurge case report: dense"
    # the same folder outside a batch (no case_inputs.json): titled with the scene's name as before
    alone = tmp_path / "alone"
    alone.mkdir()
    for name in ("scene.json", "summary.json"):
        (alone / name).write_text((folder / name).read_text())
    first = PdfReader(str(build_case_report(alone, animation=False))).pages[0].extract_text()
    assert "reservoir_landslide: summary" in first and "landsurge case report: reservoir_landslide" in first
    assert "Varied inputs" not in first and "case dense" not in first and "dense:" not in first


def test_the_real_batch_report_leaves_the_rejected_density_out(density_batch):
    pages = texts(build_batch_report(density_batch["out"]))
    summary = " ".join(pages[0].split())
    assert "2200 to 2600" in summary and "-500" not in summary
    assert "the 1 row(s) that failed validation are left out" in summary
    page = " ".join(page_with(pages, "Results against slide.density_kgm3").split())
    assert f"filled: {FILLED}; faded: {FADED} (0)" in page
    assert "base: the base scene's values (recorded in batch.json)" in page
