"""PDF reports read as a reader would: pages, the numbers on them, pictures that show something."""
import json
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from PIL import Image
from pypdf import PdfReader

from conftest import STUDIES
from landsurge.cli import report_command
from landsurge.reports.batch_report import build_batch_report
from landsurge.reports.case import build_case_report, sound_speed_advice
from landsurge.reports.pages import fmt
from landsurge.workflows.runner import run_scene
from landsurge.scenes.loading import load_scene
from landsurge.runs.surface import free_surface_lines, height_profile

SCREENING = {
    "F": 0.8, "S": 0.2, "M": 1.3, "P": 0.55, "alpha_deg": 32.0, "impact_speed_mps": 6.1,
    "wave_height_max_m": 17.0, "amplitude_max_m": 11.2, "x_of_max_m": 60.0, "period_max_s": 9.5,
    "runup_m": 21.0, "synolakis_runup_m": 18.0,
    "validity": {"F": {"value": 0.8, "range": [0.86, 6.83], "inside": False},
                 "S": {"value": 0.2, "range": [0.09, 1.64], "inside": True}},
    "inside_validity": False,
    "references": ["Heller, V. and Hager, W. H. (2010) Impulse product parameter in landslide generated impulse "
                   "waves. J. Waterway, Port, Coastal, Ocean Eng. 136(3)."],
}


def _frames_from_snapshots(folder):
    """frames.npz in the lead's format, from the run's snapshots (until every run writes its own)."""
    snaps = sorted((folder / "snapshots").glob("t_*.npz"))
    parts, times, ground = [], [], None
    for path in snaps:
        d = np.load(path)
        moving = (d["kind"] == 0) | (d["body"] > 0)
        parts.append({k: d[k][moving] for k in ("x", "z", "speed", "kind", "body")})
        times.append(float(d["time_s"]))
        ground = (d["x"][~moving], d["z"][~moving])
    offsets = np.concatenate([[0], np.cumsum([len(p["x"]) for p in parts])]).astype(np.int64)
    cat = {k: np.concatenate([p[k] for p in parts]) for k in ("x", "z", "speed", "kind", "body")}
    np.savez_compressed(folder / "frames.npz", time_s=np.array(times), offsets=offsets,
                        x=cat["x"].astype(np.float32), z=cat["z"].astype(np.float32),
                        speed=cat["speed"].astype(np.float16), kind=cat["kind"].astype(np.int8),
                        body=cat["body"].astype(np.int16), ground_x=ground[0].astype(np.float32),
                        ground_z=ground[1].astype(np.float32), spacing_m=4.0)


def _surface_from_snapshots(folder, level):
    snaps = sorted((folder / "snapshots").glob("t_*.npz"))
    xb = np.arange(2.0, 342.0, 4.0)
    rows, times = [], []
    for path in snaps:
        d = np.load(path)
        fl = d["kind"] == 0
        lines = free_surface_lines(d["x"][fl], d["z"][fl], 4.0, solid=(d["x"][~fl], d["z"][~fl]))
        rows.append(height_profile(lines, xb))
        times.append(float(d["time_s"]))
    np.savez_compressed(folder / "surface.npz", time_s=np.array(times), x_m=xb, z_m=np.array(rows), level_m=level)


@pytest.fixture(scope="module")
def valley_run(tmp_path_factory):
    """A tiny real valley run (about 5 s) with frames.npz, surface.npz and screening.json."""
    out = tmp_path_factory.mktemp("valley") / "reservoir_landslide"
    scene = load_scene(STUDIES / "reservoir_landslide.yaml",
                       ["resolution.dx_m=4.0", "time.t_end_s=2.0", "output.snapshot_times_s=[1.0, 2.0]"])
    run_scene(scene, out, progress=False)
    if not (out / "frames.npz").is_file():
        _frames_from_snapshots(out)
    if not (out / "surface.npz").is_file():
        _surface_from_snapshots(out, scene.valley.water_level_m)
    if not (out / "screening.json").is_file():
        (out / "screening.json").write_text(json.dumps(SCREENING))
    return out


@pytest.fixture(scope="module")
def valley_report(valley_run, tmp_path_factory):
    folder = tmp_path_factory.mktemp("built") / "case"
    shutil.copytree(valley_run, folder)
    pdf = build_case_report(folder)
    return folder, pdf


def _texts(pdf):
    return [page.extract_text() or "" for page in PdfReader(str(pdf)).pages]


def _not_blank(path, min_colours=30):
    img = Image.open(path).convert("RGB")
    img.thumbnail((600, 600))
    arr = np.asarray(img).astype(np.int32)
    colours = len(np.unique((arr[..., 0] << 16) | (arr[..., 1] << 8) | arr[..., 2]))
    non_white = (arr.min(axis=2) < 235).mean()
    return colours >= min_colours and non_white > 0.02


def test_fmt_significant_figures_and_units():
    assert fmt(13.578214809212845, "m") == "13.6 m"
    assert fmt(169.43699778183267, "m") == "169 m"
    assert fmt(0.030165807786869836) == "0.0302"
    assert fmt(2186815346.1, "J") == "2.19e+09 J"
    assert fmt(9.996) == "10.0"
    assert fmt(None, "m") == "n/a" and fmt(float("nan")) == "n/a"


def test_case_report_pages_in_order_with_the_key_numbers(valley_report):
    folder, pdf = valley_report
    assert pdf == folder / "report.pdf"
    summary = json.loads((folder / "summary.json").read_text())
    texts = _texts(pdf)
    titles = ["summary", "Scene and inputs", "Slide motion", "Wave snapshots", "Wave gauges and run-up",
              "Maximum-elevation envelope", "Water surface in space and time", "Solver diagnostics",
              "Empirical screening next to the SPH results", "Empirical screening: validity and references",
              "Provenance"]
    assert len(texts) == len(titles)
    for k, (text, title) in enumerate(zip(texts, titles), start=1):
        assert title in text, (k, title)
        assert f"page {k} of {len(titles)}" in text
        assert "reservoir_landslide" in text                       # the case name in every footer
    first = texts[0]
    assert "Status: ok" in first
    assert fmt(summary["max_wave_amplitude_m"], "m") in first
    assert fmt(summary["max_slide_speed_mps"], "m/s") in first
    assert fmt(summary["max_runup_m"], "m") in first
    assert "dx = 4.00 m" in first and f"{summary['n_fluid_particles']} water" in first
    screening = json.loads((folder / "screening.json").read_text())
    assert fmt(screening["amplitude_max_m"], "m") in first         # the screening value next to it ...
    ratio = screening["amplitude_max_m"] / summary["max_wave_amplitude_m"]
    assert fmt(ratio, "", 2) in first                               # ... and the ratio
    if not screening["inside_validity"]:
        assert "outside the empirical formulas' validity range" in first
    assert summary["scene_hash"][:16] in texts[-1]
    assert fmt(screening["wave_height_max_m"], "m") in texts[8]
    assert "Heller" in texts[9] and ("OUTSIDE" in texts[9]) == (not all(
        v["inside"] for v in screening["validity"].values()))


def test_case_report_pictures_show_something(valley_report, tmp_path):
    folder, pdf = valley_report
    pngs = sorted((folder / "report").glob("*.png"))
    names = {p.name for p in pngs}
    assert {"scene.png", "slide_motion.png", "snapshots_1.png", "gauges_runup.png", "envelope.png",
            "diagnostics.png", "surface_xt.png"} <= names
    for png in pngs:
        assert _not_blank(png), png.name
    subprocess.run(["pdftoppm", "-png", "-r", "40", "-f", "4", "-l", "4", str(pdf), str(tmp_path / "page")],
                   check=True)
    (page,) = tmp_path.glob("page*.png")
    assert _not_blank(page)


def test_animation_has_moving_frames(valley_report):
    folder, _ = valley_report
    anim = folder / "animation.gif"
    assert anim.is_file()
    with Image.open(anim) as gif:
        assert gif.n_frames > 1
        gif.seek(0)
        first = np.asarray(gif.convert("RGB")).copy()
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB"))
    assert (first != last).any()
    assert _not_blank(anim)


def test_missing_optional_files_are_skipped_not_faked(valley_run, tmp_path):
    folder = tmp_path / "case"
    shutil.copytree(valley_run, folder)
    for name in ("screening.json", "frames.npz", "surface.npz", "envelope.csv"):
        (folder / name).unlink()
    (folder / "animation.gif").unlink(missing_ok=True)   # made by the run's own report
    shutil.rmtree(folder / "snapshots")
    texts = _texts(build_case_report(folder))
    joined = "\n".join(texts)
    assert "Screening not available" in joined
    assert "screening.json" in texts[0]                    # the warning on the title page
    assert "Wave snapshots" not in joined and "Maximum-elevation envelope" not in joined
    assert "Water surface in space and time" not in joined
    assert not (folder / "animation.gif").exists()
    assert len(texts) == 7


def test_warnings_on_the_title_page(valley_run, tmp_path):
    folder = tmp_path / "case"
    shutil.copytree(valley_run, folder)
    summary = json.loads((folder / "summary.json").read_text())
    summary.update(status="diverged at step 12", fluid_particles_inside_slide=3,
                   first_time_fluid_inside_slide_s=1.25, fluid_particles_below_ground=2, max_density_error=0.034,
                   max_density_error_time_s=0.76, max_density_error_x_m=1.25, max_density_error_y_m=0.4,
                   max_density_error_kind="compression", density_error_p99_max=0.012,
                   time_of_max_runup_s=0.99 * summary["simulated_time_s"], runup_status="not_peaked")
    (folder / "summary.json").write_text(json.dumps(summary))
    scene = json.loads((folder / "scene.json").read_text())
    scene["description"] = "slide volume $400 m^2$ per metre, costs $5 and $6"   # dollars are not mathtext
    (folder / "scene.json").write_text(json.dumps(scene))
    pages = _texts(build_case_report(folder, animation=False))
    # these eight warnings do not fit under the summary: they get the next page, and the summary says so
    assert "Warnings (8): on the next page" in pages[0] and "reservoir_landslide: warnings" in pages[1]
    assert "$400 m^2$ per metre, costs $5 and $6" in pages[0]
    first = pages[1]
    assert "Run status is not ok: diverged at step 12" in first
    assert "3 water particle(s) found inside the slide (first at t = 1.25 s)" in first
    assert "2 water particle(s) found below the ground" in first
    # where, when and how the largest density error arose, and the bulk error beside it
    flat = " ".join(first.split())
    assert ("Maximum density error 3.4 % (compression at t = 0.760 s, x = 1.25 m, y = 0.400 m; 99 % of the water "
            "within 1.2 % at every output) exceeds 3 % (the bound the default preset is validated to)") in flat
    assert "1 % of the water is compressed or stretched by more than 1.2 % at some output" in flat
    # the advice: c0 x 0.034 / 0.025 = 1.36 c0 (the first-order scaling), the rule's coefficient x 1.36^2
    factor = 0.034 / 0.025
    k = scene["solver"]["eos"]["sound_speed_coefficient"]
    rule = summary.get("c0_rule_mps") or summary["c0_mps"]
    assert f"raise the sound speed about {factor:.2f} times, to " in flat
    assert f"(solver.eos.sound_speed_coefficient = {k * (factor * summary['c0_mps'] / rule) ** 2:.0f})" in flat
    assert f"which takes {factor:.2f} times as long" in flat
    # a lone impact spike above 1 % within the validated bound, with the bulk of the water below 1 %: no warning
    summary.update(max_density_error=0.024, density_error_p99_max=0.003)
    (folder / "summary.json").write_text(json.dumps(summary))
    flat = " ".join(" ".join(_texts(build_case_report(folder, animation=False))[:2]).split())
    assert "Run status is not ok: diverged at step 12" in flat  # the other warnings stay
    assert "exceeds 3 %" not in flat and "compressed or stretched" not in flat
    assert "The maximum run-up occurs at t = " in first and "it may not have peaked" in first


def _lowest_text(draw):
    """The lowest point of any text a page's draw(fig) puts on the page, as a fraction of its height."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from landsurge.reports.pages import PAGE

    fig = Figure(figsize=PAGE)
    renderer = FigureCanvasAgg(fig).get_renderer()
    draw(fig)
    return min(t.get_window_extent(renderer).y0 for t in fig.texts) / fig.bbox.height


def test_summary_page_text_stays_above_the_footer(valley_run, tmp_path):
    """Nothing on the summary page runs into the footer (its rule at 0.045 of the page height): a few warnings
    are drawn there in the largest type that fits, many go on a page of their own."""
    from landsurge.reports.case import _Case, _title_page

    folder = tmp_path / "case"
    shutil.copytree(valley_run, folder)
    summary = json.loads((folder / "summary.json").read_text())
    for extra, spills in (({}, False),
                          (dict(status="diverged at step 12", fluid_particles_inside_slide=3,
                                fluid_particles_below_ground=2, max_density_error=0.034, density_error_p99_max=0.012,
                                dt_capped_steps=5, fluid_particles_removed=4,
                                time_of_max_runup_s=0.99 * summary["simulated_time_s"],
                                runup_status="not_peaked"), True)):
        (folder / "summary.json").write_text(json.dumps({**summary, **extra}))
        draw = _title_page(_Case(folder))
        assert (draw.warnings_page is not None) == spills
        assert _lowest_text(draw) >= 0.045
        if spills:
            assert 0.045 <= _lowest_text(draw.warnings_page)


def test_sound_speed_advice_names_a_setting_the_scene_accepts():
    """c0 x err / 0.025 (the first-order scaling the Zhou impacts followed or beat), as the rule's coefficient (k
    scales as c0^2, from the rule's c0 also where a slide raised it) or the explicit c0, and a target beyond what
    a scene allows is said to be so instead of printed as a setting that would be refused."""
    zhou = STUDIES / "dam_break_zhou.yaml"
    # the default preset's Zhou run at H/dx = 120: 4.2 %; the advice, c0 x 1.68, is k = 2822 (k = 2000 measured 2.85 %)
    text = sound_speed_advice(load_scene(zhou), {"c0_mps": 76.72}, 0.042)
    assert text.startswith("raise the sound speed about 1.68 times, to 129 m/s "
                           "(solver.eos.sound_speed_coefficient = 2822), which takes 1.68 times as long and should "
                           "bring it to about 2.5 %")
    # a slide scene whose c0 was raised above its rule: the coefficient that lifts the rule above the target
    text = sound_speed_advice(load_scene(zhou), {"c0_mps": 200.0, "c0_rule_mps": 100.0}, 0.05)
    assert "to 400 m/s (solver.eos.sound_speed_coefficient = 16000, above the 10000 a scene allows)" in text
    explicit = ["solver.eos.sound_speed_rule=explicit", "solver.eos.c0_mps=1500"]
    assert "to 1800 m/s (solver.eos.c0_mps = 1800)" in sound_speed_advice(load_scene(zhou, explicit),
                                                                         {"c0_mps": 1500.0}, 0.03)
    assert "(above the 2000 m/s that solver.eos.c0_mps allows)" in sound_speed_advice(load_scene(zhou, explicit),
                                                                                     {"c0_mps": 1500.0}, 0.04)


def test_tank_report_builds_from_its_own_files(tmp_path):
    folder = tmp_path / "tank"
    scene = load_scene(STUDIES / "dam_break_martin_moyce.yaml", ["resolution.dx_m=0.01", "time.t_end_s=0.05"])
    run_scene(scene, folder, progress=False)
    texts = _texts(build_case_report(folder))
    assert len(texts) == 5
    for text, title in zip(texts, ["summary", "Scene and inputs", "Probes", "Solver diagnostics", "Provenance"]):
        assert title in text
    joined = "\n".join(texts)
    assert "dam_break_martin_moyce" in texts[0] and "Slide" not in joined and "screening" not in joined.lower()
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["scene_hash"][:16] in texts[-1]
    for png in (folder / "report").glob("*.png"):
        assert _not_blank(png)


def make_batch(folder, n=6, failed=(3,)):
    """A batch folder of fake summary rows (no case folders needed for the report)."""
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(1)
    rows = []
    for i in range(n):
        length, thick, kind = [30.0, 40.0, 50.0][i % 3], [8.0, 10.0][i % 2], ["rigid", "soil"][i % 2]
        ok = i not in failed
        v = 4 + 0.05 * length * thick / 10
        amp = 0.9 * v + rng.normal(0, 0.5)
        row = {"case_id": f"case_{i:02d}", "slide_length": length, "slide_thickness": thick, "slide_kind": kind,
               "status": "ok" if ok else "slide dynamics diverged at step 120, t = 0.6 s: negative mass",
               "scene_hash": f"{i:02d}" * 32, "n_fluid_particles": 400, "dx_m": 4.0, "run_time_s": 8.0 + i,
               "compile_time_s": 0.3, "wall_time_s": 9.0 + i}
        res = {"max_slide_speed_mps": 15.0 + i, "time_of_max_slide_speed_s": 11.0, "impact_speed_mps": v,
               "slide_distance_m": 160.0 + i, "max_wave_amplitude_m": amp, "x_of_max_wave_amplitude_m": 280.0,
               "time_of_max_wave_amplitude_s": 19.0, "max_wave_height_m": 1.4 * amp, "max_runup_m": 1.5 * amp,
               "max_density_error": 0.02, "fluid_particles_inside_slide": 0, "screen_P": 0.5,
               "screen_impact_speed_mps": 1.1 * v, "screen_wave_height_max_m": 1.2 * amp,
               "screen_amplitude_max_m": 0.8 * amp, "screen_x_of_max_m": 60.0, "screen_runup_m": 1.3 * amp,
               "screen_inside_validity": bool(i % 2), "ratio_amplitude_screen_to_sph": 0.8,
               "ratio_height_screen_to_sph": 1.2 / 1.4, "ratio_runup_screen_to_sph": 1.3 / 1.5}
        row.update(res if ok else {k: np.nan for k in res})
        row["result_dir"] = f"cases/case_{i:02d}"
        rows.append(row)
    pd.DataFrame(rows).to_csv(folder / "summary.csv", index=False)
    batch = {"table": "studies/slide_sizes.csv", "base_scene": "studies/reservoir_landslide.yaml",
             "input_columns": ["slide.length_m", "slide.thickness_m", "slide.kind"],
             "input_column_labels": ["slide_length", "slide_thickness", "slide_kind"],
             "cases": [{"case_id": r["case_id"], "status": "ok" if r["status"] == "ok" else "failed",
                        "error": None if r["status"] == "ok" else r["status"]} for r in rows],
             "started": "2026-12-13T05:00:00+00:00", "finished": "2026-12-13T05:02:10+00:00", "workers": 2,
             "scheduler": "process pool", "wall_time_s": 130.4}
    (folder / "batch.json").write_text(json.dumps(batch))
    return rows


def test_batch_report(tmp_path):
    folder = tmp_path / "slide_sizes"
    rows = make_batch(folder)
    pdf = build_batch_report(folder)
    texts = _texts(pdf)
    titles = ["Batch slide_sizes: summary", "Results of every case (1 of 1)", "Results against slide_length",
              "Results against slide_thickness", "Results against slide_kind",
              "Wave amplitude and run-up against the impact speed", "Empirical screening against SPH"]
    assert len(texts) == len(titles)
    for k, (text, title) in enumerate(zip(texts, titles), start=1):
        assert title in text and f"page {k} of {len(titles)}" in text and "slide_sizes" in text
    assert "6: 5 ok, 1 failed" in texts[0] and "130 s" in texts[0]
    table = texts[1]
    for r in rows:
        assert r["case_id"] in table
    assert "FAILED" in table and "negative mass" in table
    assert fmt(rows[0]["max_wave_amplitude_m"]) in table
    assert "rigid" in texts[4] and "soil" in texts[4]              # a categorical input as categories
    assert "slide cross-section" in texts[5]                        # coloured by length x thickness
    for png in (folder / "report").glob("*.png"):
        assert _not_blank(png), png.name


def test_long_batch_table_splits_over_pages(tmp_path):
    folder = tmp_path / "big"
    make_batch(folder, n=60, failed=(5, 17))
    texts = _texts(build_batch_report(folder))
    table_pages = [t for t in texts if "Results of every case" in t]
    assert len(table_pages) >= 2
    joined = "\n".join(table_pages)
    assert all(f"case_{i:02d}" in joined for i in range(60))


def test_report_command(valley_run, tmp_path):
    case = tmp_path / "case"
    shutil.copytree(valley_run, case)
    for made in ("report.pdf", "animation.gif"):      # made by the run's own report: rebuild from scratch
        (case / made).unlink(missing_ok=True)
    runner = CliRunner()
    result = runner.invoke(report_command, [str(case), "--no-animation"])
    assert result.exit_code == 0, result.output
    assert (case / "report.pdf").is_file() and not (case / "animation.gif").exists()
    batch = tmp_path / "batch"
    make_batch(batch, n=3, failed=())
    result = runner.invoke(report_command, [str(batch)])
    assert result.exit_code == 0 and (batch / "report.pdf").is_file()
    empty = tmp_path / "empty"
    empty.mkdir()
    result = runner.invoke(report_command, [str(empty)])
    assert result.exit_code == 2
    assert "neither a case result folder" in result.output
