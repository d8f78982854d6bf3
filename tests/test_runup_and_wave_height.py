"""Answers that must not look right when they are not: the height of one wave (not the crest of one wave and the
trough of another), a run-up cut off by the end of the modelled far bank, the slide's submerged fraction and the
fastest water explained."""
import json
import math

import numpy as np
import pytest
from pypdf import PdfReader

from conftest import STUDIES
from landsurge.landslide.body import SlideBody
from landsurge.reports.case import build_case_report
from landsurge.workflows.runner import far_bank_warning, run_scene, write_screening
from landsurge.scenes.loading import load_scene
from landsurge.runs.wave_records import highest_wave, hysteresis_band, zero_upcrossing_waves

BASE = STUDIES / "reservoir_landslide.yaml"


def lobes(t, pieces):
    """A record of half-sine lobes: (start, end, signed amplitude) each, zero elsewhere; the extremes are exact."""
    eta = np.zeros_like(t)
    for a, b, amp in pieces:
        inside = (t >= a) & (t <= b)
        eta[inside] += amp * np.sin(np.pi * (t[inside] - a) / (b - a))
    return eta


# crest 12.65 m at 13 s and its trough -3 m at 16 s; a second wave, crest 4 m at 18 s and trough -9.41 m at 21 s:
# the record's maximum minus its minimum (22.06 m) takes the crest of the first and the trough of the second
T = np.linspace(0.0, 30.0, 6001)
TWO_WAVES = [(11.0, 15.0, 12.65), (15.0, 17.0, -3.0), (17.0, 19.0, 4.0), (19.0, 23.0, -9.41)]


def test_one_wave_height_is_a_crest_and_the_trough_after_it():
    eta = lobes(T, TWO_WAVES)
    wave = highest_wave(T, eta, spacing_m=0.5)
    assert wave["height_m"] == pytest.approx(12.65 + 3.0, abs=1e-3)
    assert wave["crest_m"] == pytest.approx(12.65, abs=1e-3) and wave["crest_time_s"] == pytest.approx(13.0, abs=0.01)
    assert wave["trough_m"] == pytest.approx(-3.0, abs=1e-3) and wave["trough_time_s"] == pytest.approx(16.0, abs=0.01)
    assert wave["elevation_range_m"] == pytest.approx(12.65 + 9.41, abs=1e-3)  # the old figure, two waves
    waves = zero_upcrossing_waves(T, eta, hysteresis_band(eta, 0.5))
    assert [round(w.height_m, 3) for w in waves] == [15.65, 13.41]


def test_ripples_about_the_level_do_not_split_a_crest_from_its_trough():
    rng = np.random.default_rng(3)
    eta = lobes(T, TWO_WAVES) + 0.1 * np.sin(2 * np.pi * T / 0.23) + 0.02 * rng.standard_normal(T.size)
    assert len(zero_upcrossing_waves(T, eta, 0.0)) > 10  # without the band every ripple is a "wave"
    wave = highest_wave(T, eta, spacing_m=0.5)
    assert wave["n_waves"] == 2
    assert wave["height_m"] == pytest.approx(15.65, abs=0.3)


def test_a_record_ending_before_its_trough_has_no_wave_and_a_leading_trough_is_not_paired_backwards():
    crest_only = lobes(T, [(20.0, 28.0, 2.0)])
    assert highest_wave(T, crest_only)["height_m"] is None
    # a drawdown first (trough), then a crest and its trough: the height is the crest's with the trough after it
    eta = lobes(T, [(2.0, 6.0, -5.0), (6.0, 9.0, 3.0), (9.0, 12.0, -1.0)])
    wave = highest_wave(T, eta)
    assert wave["height_m"] == pytest.approx(4.0, abs=1e-3) and wave["complete"] is True
    # the run ends in the trough: a wave all the same, marked incomplete (its trough may go deeper)
    cut = T <= 10.5
    wave = highest_wave(T[cut], eta[cut])
    assert wave["complete"] is False and wave["height_m"] == pytest.approx(3.0 + 1.0 * math.sin(math.pi * 1.5 / 3), abs=1e-3)


def test_submerged_fraction_never_exceeds_one_and_is_one_under_water():
    """Over the slide's whole path, directly and through the interpolated load table the run uses."""
    scene = load_scene(BASE)
    from landsurge.scenes.slide import make_body, make_path

    path = make_path(scene)
    body = make_body(scene, path)
    assert isinstance(body, SlideBody)
    fractions = []
    for s in np.linspace(scene.slide.start_s_m, path.length_m - body.length_m, 60):
        loads = body.loads(s)
        fractions.append(loads.submerged_area_m2 / loads.area_m2)
        _, oz = body.outline(s, 32)
        if float(np.max(oz)) < scene.valley.water_level_m - 1.0:
            assert fractions[-1] == pytest.approx(1.0, rel=1e-9)
    assert max(fractions) <= 1.0 + 1e-12
    from landsurge.runs.coupling import LoadsTable

    table = LoadsTable(body, 0.0, path.length_m - body.length_m, 0.37)
    between = [table(q) for q in np.linspace(scene.slide.start_s_m, path.length_m - body.length_m, 997)]
    assert max(q.submerged_area_m2 / q.area_m2 for q in between) <= 1.0 + 1e-12
    # over the 40 m bends the placed slices hold more area than the nominal shape: the old ratio passed 1
    s_bend = max(np.linspace(scene.slide.start_s_m, path.length_m - body.length_m, 60),
                 key=lambda q: body.loads(q).submerged_area_m2 / body.shape.area_m2)
    assert body.loads(s_bend).submerged_area_m2 / body.shape.area_m2 > 1.0


LOW_BANK = ["valley.profile_m=[[0.0, 72.0], [82.42, 42.0], [124.42, 0.0], [164.42, 0.0], [307.96, 58.0]]",
            "gauges=[{name: G1, x_m: 110.0}, {name: G2, x_m: 170.0}, {name: G3, x_m: 205.0}]", "resolution.dx_m=4.0", "time.t_end_s=20.0", "output.snapshot_times_s=[]", "output.animation_frames=0"]


@pytest.fixture(scope="module")
def low_bank_run(tmp_path_factory):
    """The reservoir slide against a far bank only 8 m above the still water (20 s simulated)."""
    out = tmp_path_factory.mktemp("lowbank") / "case"
    scene = load_scene(BASE, LOW_BANK)
    result = run_scene(scene, out, progress=False)
    return scene, out, result.summary


def test_a_low_far_bank_is_warned_of_before_the_run(low_bank_run, tmp_path):
    scene, out, summary = low_bank_run
    assert far_bank_warning(scene, json.loads((out / "screening.json").read_text())) in summary["pre_run_warnings"]
    assert "8 m above the still water" in summary["pre_run_warnings"][0]
    shipped = load_scene(BASE)
    assert far_bank_warning(shipped, write_screening(shipped, tmp_path)) is None  # the shipped bank is high enough


def test_run_up_over_the_top_of_the_modelled_bank_is_a_lower_bound(low_bank_run):
    scene, out, s = low_bank_run
    assert s["runup_status"] == "overtopped"
    assert s["far_bank_crest_above_level_m"] == pytest.approx(8.0)
    assert s["overtopping_first_time_s"] is not None and 0.0 < s["overtopping_first_time_s"] <= s["simulated_time_s"]
    assert s["fluid_particles_beyond_far_bank_max"] > 0  # water went over the crest, beyond the profile's end
    # the contact line is measured on the bank only: never above its crest by more than the film it counts
    assert s["max_runup_m"] <= 8.0 + 2.0 * scene.resolution.dx_m
    first = PdfReader(str(out / "report.pdf")).pages[0].extract_text()
    assert "RUN-UP CUT OFF BY THE END OF THE MODEL" in first and "lower bound" in first
    assert "≥" in first


def test_a_gauge_the_slide_passes_under_is_named_and_the_travelling_waves_highest_is_reported(low_bank_run):
    """The slide enters the water under G1 and runs on under G2: there the crest is the water it pushes ahead and
    the trough its drawdown as it passes, not a travelling wave.  The summary names the gauges inside the x-range
    the slide's body swept (checked against its front and centre in slide.csv); G3, beyond it, has not seen a whole
    wave in these 20 s, so there is no wave beyond the slide to report, and page 1 of the report says so."""
    import pandas as pd

    scene, out, s = low_bank_run
    slide = pd.read_csv(out / "slide.csv", comment="#")
    lo, hi = s["slide_swept_x_m"]
    assert lo <= slide["centre_x_m"].min() and hi >= slide["front_x_m"].max() - 1e-9
    assert hi <= slide["front_x_m"].max() + scene.resolution.dx_m   # the body's most downslope point is its front
    over = s["wave_gauges_over_slide"]
    assert over == [g.name for g in scene.gauges if lo <= g.x_m <= hi] == ["G1", "G2"]
    assert s["max_wave_height_gauge"] in over and s["wave_height_by_gauge_m"]["G3"] is None
    assert s["max_wave_height_beyond_slide_m"] is None and s["max_wave_height_beyond_slide_gauge"] is None
    pages = PdfReader(str(out / "report.pdf")).pages
    first = " ".join(pages[0].extract_text().split())
    assert f"at gauge {s['max_wave_height_gauge']}, over the slide's path" in first
    # the warnings: on page 1, or, where they do not fit there, on the page after it
    warned = first if "Warnings (" in first and "on the next page" not in first else \
        " ".join(pages[1].extract_text().split())
    assert "is at a gauge the slide passes under" in warned and "no gauge beyond the slide's path recorded" in warned


def test_the_wave_beyond_the_slide_gets_its_own_row_warning_and_command_line_note():
    """With the headline at a gauge the slide passes under and a lower wave beyond it: page 1's key results give the
    wave beyond the slide a row with the screening's height beside it (not beside the headline), a warning names
    both, and the command line's note gives the wave beyond; a headline beyond the slide adds none of these."""
    from types import SimpleNamespace

    from landsurge.cli import _over_slide_note
    from landsurge.reports.case import _key_rows, _warnings

    waves = {"G1": {"height_m": 42.2, "crest_time_s": 8.6, "trough_time_s": 10.15},
             "G3": {"height_m": 17.6, "crest_time_s": 16.6, "trough_time_s": 26.65}}
    s = {"status": "ok", "max_wave_height_m": 42.2, "max_wave_height_gauge": "G1", "highest_wave_by_gauge": waves,
         "wave_height_by_gauge_m": {"G1": 42.2, "G3": 17.6}, "wave_gauges_over_slide": ["G1"],
         "max_wave_height_beyond_slide_m": 17.6, "max_wave_height_beyond_slide_gauge": "G3"}
    case = SimpleNamespace(summary=s, screening={"wave_height_max_m": 8.8}, valley=False, scene=None)
    rows = {r[0]: r for r in _key_rows(case)}
    head, far = rows["Maximum wave height (one wave: a crest and the trough after it)"], \
        rows["Maximum wave height beyond the slide's path"]
    assert head[1].startswith("42.2") and "at gauge G1, over the slide's path" in head[2] and head[3] == "—"
    assert far[1].startswith("17.6") and far[2].startswith("at gauge G3: crest t = 16.6")
    assert far[3].startswith("8.8") and far[4] == "0.50"
    warning = [w for w in _warnings(case) if "passes under" in w]
    assert len(warning) == 1 and "42.2 m at gauge G1" in warning[0] and "17.6 m at gauge G3" in warning[0]
    fmt = lambda key, unit: f"{s[key]:.3g} {unit}"   # noqa: E731 - the command line's format
    assert _over_slide_note(s, fmt) == ", over the slide's path; beyond it 17.6 m at gauge G3"
    beyond = {**s, "wave_gauges_over_slide": []}
    case = SimpleNamespace(summary=beyond, screening={"wave_height_max_m": 8.8}, valley=False, scene=None)
    assert "Maximum wave height beyond the slide's path" not in {r[0] for r in _key_rows(case)}
    assert not [w for w in _warnings(case) if "passes under" in w] and _over_slide_note(beyond, fmt) == ""


def test_still_water_runs_up_nowhere():
    """Still water in the valley (no slide): the contact line stays at the still level, within the particle
    record's resolution, and no gauge sees a wave."""
    scene = load_scene(BASE, ["resolution.dx_m=4.0", "time.t_end_s=1.0", "output.snapshot_times_s=[]",
                              "output.animation_frames=0"])
    data = scene.model_dump(mode="json")
    data["slide"] = None
    from landsurge.scenes.loading import scene_from_dict

    still = scene_from_dict(data, "still")
    from landsurge.runs.valley_simulation import ValleySimulation
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        s = ValleySimulation(still).run(tmp, progress=False, snapshots=False).summary
    assert s["runup_status"] == "ok"
    assert abs(s["max_runup_m"]) <= 0.5 * still.resolution.dx_m
    for height in s["wave_height_by_gauge_m"].values():
        assert height is None or height <= 0.25 * still.resolution.dx_m


def test_a_cut_off_run_up_has_no_expected_error(monkeypatch):
    """A convergence study whose run-ups were cut off (overtopped or still rising) does not quote an error for
    them: the differences between bounds are not an error.  The shipped reservoir study runs on the raised bank
    to its answer: none of its levels is cut off, so its run-up is not marked so."""
    from landsurge.scenes import fidelity
    from landsurge.workflows.convergence import VALLEY_MEASURES, analyse

    levels = [{"level": lv, "dx_m": 4.0 / lv, "status": "ok", "max_wave_amplitude_m": a, "max_runup_m": r,
               "max_slide_speed_mps": 16.8} for lv, a, r in ((0.25, 12.3, 19.8), (0.5, 12.1, 23.2), (1.0, 13.3, 23.9))]
    levels[1]["max_runup_m_cut_off"] = "the water went over the top of the modelled far bank (a lower bound)"
    _, measures = analyse(levels, VALLEY_MEASURES)
    by_key = {m["key"]: m for m in measures}
    assert "dx = 8 m: the water went over" in by_key["max_runup_m"]["invalid_reason"]
    assert "invalid_reason" not in by_key["max_wave_amplitude_m"]
    data = {"scene": "synthetic", "measures": measures, "levels": levels}
    monkeypatch.setattr(fidelity, "reference_data", lambda kind, solver=None: data)
    runup = next(e for e in fidelity.expected_errors("slide", 1.0) if e["key"] == "max_runup_m")
    assert math.isnan(runup["error"]) and "lower bounds" in fidelity.format_error(runup)
    assert "max_runup_m" not in fidelity.level_for_target("slide", 1.0)["measures"]
    with pytest.raises(fidelity.FidelityError, match="does not know its error"):
        fidelity.level_for_target("slide", 1.0, "max_runup_m")
    monkeypatch.undo()
    shipped = fidelity.reference_data("slide")
    assert "invalid_reason" not in {m["key"]: m for m in shipped["measures"]}["max_runup_m"]
    assert not any(row.get("max_runup_m_cut_off") for row in shipped["levels"])


def test_the_batch_report_marks_an_overtopped_run_up_as_a_lower_bound(tmp_path):
    from test_batch_report import case_row, write_batch_folder

    from landsurge.reports.batch_report import build_batch_report

    rows = [case_row("base"), case_row("dense", density=3000.0)]
    rows[1]["runup_status"] = "overtopped"
    rows[0]["runup_status"] = "ok"
    text = "\n".join(page.extract_text() or "" for page in
                     PdfReader(str(build_batch_report(write_batch_folder(tmp_path / "batch", rows)))).pages)
    assert "overtopped" in text and "≥" in text
    assert "Run-up cut off by the end of the modelled far bank in 1 case(s) (dense)" in text


def test_a_jet_over_air_is_not_read_as_the_wave_crest():
    """The surface in a bin is the top of the water column rising from its bottom without a gap of more than
    SURFACE_GAP_SPACINGS spacings: a plunging jet or splash sheet above air (here 0.5 m above a column 1 m deep)
    is left out, a column with ordinary lattice spacing is read to its top, and a dry bin is NaN (a naive maximum
    would read the jet)."""
    from landsurge.runs.valley_simulation import SURFACE_GAP_SPACINGS, surface_profile

    dx = 0.1
    col = np.linspace(0.0, 1.0, 11)
    x = np.concatenate([np.full(11, 0.05), [0.05, 0.05, 0.05], np.full(6, 0.15), np.full(11, 0.35)])
    jet = [1.0 + SURFACE_GAP_SPACINGS * dx + 0.3, 1.6, 1.7]
    z = np.concatenate([col, jet, np.linspace(0.0, 0.5, 6), col + 0.01 * np.arange(11)])
    top = surface_profile(x, z, np.ones(x.size, bool), 0.0, dx, 4)
    assert top[0] == pytest.approx(1.0) and top[1] == pytest.approx(0.5) and np.isnan(top[2])
    assert top[3] == pytest.approx(1.1)
    # a gap just under the limit joins the column
    near = np.concatenate([col, [1.0 + 0.99 * SURFACE_GAP_SPACINGS * dx]])
    assert surface_profile(np.full(12, 0.05), near, np.ones(12, bool), 0.0, dx, 1)[0] == pytest.approx(near[-1])
