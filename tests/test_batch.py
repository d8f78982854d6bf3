"""Batch studies: case tables (xlsx/csv), row validation, parallel runs (local processes and Dask), skipping
unchanged cases, crash safety of the summary files, templates and the shipped slope-profile study.

Every run here is the reservoir landslide at dx = 4 m to t = 1 s (about 400 particles, 2-3 s a case)."""
import csv
import json
import os
import shutil

import openpyxl
import pytest
import yaml
from click.testing import CliRunner

from conftest import STUDIES
from landsurge.cli import batch_command, template_command
from landsurge.workflows.batch import (RESULT_COLUMNS, SCREEN_COLUMNS, prepare_cases, run_batch, run_case,
                                       summary_columns)
from landsurge.workflows.runner import run_scene
from landsurge.scenes.loading import load_scene
from landsurge.scenes.schema import Scene
from landsurge.workflows.table import TableError, read_case_table

BASE = STUDIES / "reservoir_landslide.yaml"
TINY = {"dx_m": "4.0", "t_end_s": "1.0", "output.snapshot_times_s": "[]"}
TINY_OVERRIDES = ["resolution.dx_m=4.0", "time.t_end_s=1.0", "output.snapshot_times_s=[]"]
# summary numbers that depend on the machine (its load, the threads a run got), not on the inputs
TIMING_KEYS = {"run_time_s", "compile_time_s", "particle_steps_per_s", "wall_time_s", "loop_wall_time_s", "threads",
               "threads_min", "threads_max", "usable_cpus", "concurrent_runs_max"}


def write_csv(path, header, rows):
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)
    return path


def write_xlsx(path, header, rows, settings=None):
    book = openpyxl.Workbook()
    sheet = book.active
    sheet.title = "cases"
    sheet.append(header)
    for row in rows:
        sheet.append(row)
    if settings is not None:
        extra = book.create_sheet("settings")
        extra.append(["key", "value"])
        for key, value in settings.items():
            extra.append([key, value])
    book.save(path)
    return path


def read_summary_csv(path):
    with open(path, newline="") as handle:
        return {row["case_id"]: row for row in csv.DictReader(handle)}


def numeric_items(summary):
    return {k: v for k, v in summary.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool) and k not in TIMING_KEYS}


def assert_same_numbers(a, b, rel=1e-12):
    na, nb = numeric_items(a), numeric_items(b)
    assert na.keys() == nb.keys()
    for key in na:
        assert na[key] == pytest.approx(nb[key], rel=rel, abs=1e-300), key


# ----------------------------------------------------------------------------- table reading (no runs)
def test_xlsx_settings_sheet_and_csv_column_give_the_same_scenes(tmp_path):
    """Base scene from a settings sheet (relative path) and from a base_scene column; aliases; blank cells
    keep the base value: each row's scene equals load_scene(base, the row's non-blank cells)."""
    shutil.copy(BASE, tmp_path / "base.yaml")
    header = ["case_id", "dx_m", "t_end_s", "water.level_m", "slide.kind", "slide.friction_angle_deg"]
    rows = [["c1", 4.0, 1.0, None, None, 10.0],        # blank water level and kind: the base's
            ["c2", 4.0, 1.5, 45.0, "rigid", None]]
    xlsx = write_xlsx(tmp_path / "t.xlsx", header, rows, settings={"base_scene": "base.yaml"})
    csv_path = write_csv(tmp_path / "t.csv", ["base_scene"] + header,
                         [["base.yaml"] + ["" if v is None else v for v in r] for r in rows])
    expected = {
        "c1": load_scene(BASE, ["resolution.dx_m=4.0", "time.t_end_s=1.0", "slide.friction_angle_deg=10.0"]),
        "c2": load_scene(BASE, ["resolution.dx_m=4.0", "time.t_end_s=1.5", "valley.water_level_m=45.0",
                                "slide.kind=rigid"]),
    }
    for path in (xlsx, csv_path):
        table = read_case_table(path)
        assert table.labels == header[1:]
        assert table.paths == ["resolution.dx_m", "time.t_end_s", "valley.water_level_m", "slide.kind",
                               "slide.friction_angle_deg"]
        assert table.base_scenes == [(tmp_path / "base.yaml").resolve()]
        assert [r.row for r in table.rows] == [2, 3]
        cases = prepare_cases(table, tmp_path / "out")
        for case in cases:
            assert case.valid, case.error
            assert case.scene_hash == expected[case.case_id].content_hash()
        c1 = cases[0]
        assert c1.inputs["valley.water_level_m"] == 50.0 and c1.inputs["slide.kind"] == "soil"  # the base's
        assert c1.scene.slide.friction_angle_deg == 10.0


def test_unknown_column_names_it_and_suggests_the_path(tmp_path):
    path = write_csv(tmp_path / "t.csv", ["case_id", "base_scene", "slide.friction_angle"], [["a", str(BASE), "10"]])
    with pytest.raises(TableError) as err:
        read_case_table(path)
    text = str(err.value)
    assert "t.csv" in text and "'slide.friction_angle'" in text and "did you mean slide.friction_angle_deg" in text
    result = CliRunner().invoke(batch_command, [str(path), "--out", str(tmp_path / "out"), "--no-progress"])
    assert result.exit_code == 2
    assert "slide.friction_angle_deg" in result.output
    assert not (tmp_path / "out" / "summary.csv").exists()


@pytest.mark.parametrize("header,rows,message", [
    (["case_id", "base_scene"], [["a", str(BASE)], ["a", str(BASE)]], "duplicate case id 'a' (also in row 2)"),
    (["case_id", "base_scene"], [["a/b", str(BASE)]], "not usable as a folder name"),
    (["name", "base_scene"], [["a", str(BASE)]], "no 'case_id' column"),
    (["case_id", "dx_m"], [["a", "4"]], "no base scene"),
    (["case_id", "base_scene"], [["a", "missing.yaml"]], "base scene 'missing.yaml' not found"),
    (["case_id", "dx_m", "resolution.dx_m"], [["a", "4", "4"]], "both set resolution.dx_m"),
])
def test_table_level_errors(tmp_path, header, rows, message):
    path = write_csv(tmp_path / "t.csv", header, rows)
    with pytest.raises(TableError) as err:
        read_case_table(path)
    assert message in str(err.value) and "t.csv" in str(err.value)


def test_missing_table_exits_2(tmp_path):
    result = CliRunner().invoke(batch_command, [str(tmp_path / "none.xlsx")])
    assert result.exit_code == 2 and "none.xlsx: table file not found" in result.output


def test_worker_never_raises(tmp_path):
    out = tmp_path / "case"
    result = run_case({"name": "broken"}, str(out), case_id="broken")
    assert result["status"].startswith("error: ValidationError")
    assert "Traceback" in (out / "error.txt").read_text()
    assert json.loads((out / "case.json").read_text())["status"] == result["status"]


# ----------------------------------------------------------------------------- a real batch
@pytest.fixture(scope="module")
def tiny_batch(tmp_path_factory):
    """Two good rows and two bad ones, run on two local worker processes."""
    root = tmp_path_factory.mktemp("batch")
    header = ["case_id", "base_scene", *TINY, "slide.kind", "slide.friction_angle_deg", "water.level_m"]
    rows = [["a", str(BASE), *TINY.values(), "", "", ""],
            ["b", str(BASE), *TINY.values(), "rigid", "10", ""],
            ["bad_friction", str(BASE), *TINY.values(), "", "95", ""],
            ["bad_water", str(BASE), *TINY.values(), "", "", "80"]]
    table = write_csv(root / "tiny.csv", header, rows)
    messages = []
    result = run_batch(table, root / "out", workers=2, progress=False, plots=False, echo=messages.append)
    return {"table": table, "out": root / "out", "result": result, "messages": messages, "root": root}


def test_bad_rows_are_reported_and_the_others_run(tiny_batch):
    result, messages = tiny_batch["result"], tiny_batch["messages"]
    status = {r["case_id"]: r["status"] for r in result.rows}
    assert status["a"] == "ok" and status["b"] == "ok"
    bad = status["bad_friction"]
    assert bad.startswith("invalid: tiny.csv row 4 (case bad_friction), column slide.friction_angle_deg:")
    assert "less than 90" in bad
    water = status["bad_water"]
    assert water.startswith("invalid: tiny.csv row 5 (case bad_water), column water.level_m:")
    assert "below both ends of the profile" in water
    assert any("row 4" in m and "slide.friction_angle_deg" in m for m in messages)
    assert result.exit_code == 1 and result.n_invalid == 2 and result.n_run == 2 and result.n_failed == 2
    assert not (tiny_batch["out"] / "cases" / "bad_friction").exists()


def test_batch_results_equal_a_direct_run(tiny_batch, tmp_path):
    out = tiny_batch["out"]
    info = json.loads((out / "batch.json").read_text())
    assert info["cases"] == ["a", "b", "bad_friction", "bad_water"]
    assert info["input_columns"] == ["resolution.dx_m", "time.t_end_s", "output.snapshot_times_s", "slide.kind",
                                     "slide.friction_angle_deg", "valley.water_level_m"]
    assert info["input_column_labels"] == ["dx_m", "t_end_s", "output.snapshot_times_s", "slide.kind",
                                           "slide.friction_angle_deg", "water.level_m"]
    assert info["workers"] == 2 and info["numba_threads"] >= 1 and info["scheduler"] is None
    assert info["finished"] is not None and info["wall_time_s"] > 0 and info["base_scene"] == str(BASE)
    table = read_summary_csv(out / "summary.csv")
    assert list(table) == ["a", "b", "bad_friction", "bad_water"]
    with open(out / "summary.csv", newline="") as handle:
        assert next(csv.reader(handle)) == summary_columns(info["input_columns"])
    book = openpyxl.load_workbook(out / "summary.xlsx")
    sheet_rows = list(book["summary"].iter_rows(values_only=True))
    assert list(sheet_rows[0]) == summary_columns(info["input_columns"]) and len(sheet_rows) == 5
    expected_scene = {"a": load_scene(BASE, TINY_OVERRIDES),
                      "b": load_scene(BASE, TINY_OVERRIDES + ["slide.kind=rigid", "slide.friction_angle_deg=10"])}
    for case_id, scene in expected_scene.items():
        folder = out / "cases" / case_id
        case_summary = json.loads((folder / "summary.json").read_text())
        assert case_summary["scene_hash"] == scene.content_hash() == table[case_id]["scene_hash"]
        assert Scene.model_validate(json.loads((folder / "scene.json").read_text())).content_hash() == \
            scene.content_hash()
        direct = run_scene(scene, tmp_path / case_id, progress=False, plots=False).summary
        assert_same_numbers(case_summary, direct)
        row = table[case_id]
        for key in RESULT_COLUMNS + ["n_fluid_particles", "dx_m"]:
            if direct.get(key) is None:
                assert row[key] == ""
            elif isinstance(direct[key], str):  # runup_status, the gauge of the largest wave
                assert row[key] == direct[key], key
            else:
                assert float(row[key]) == pytest.approx(direct[key], rel=1e-12), key
        assert row["result_dir"] == f"cases/{case_id}" and float(row["numba_threads"]) >= 1
    # screening columns: filled for every valid row once landsurge.screening.equations exists; ratios = screening / SPH
    from landsurge.workflows.batch import _screening_function

    if _screening_function() is not None:
        for case_id, scene in expected_scene.items():
            row = table[case_id]
            assert set(SCREEN_COLUMNS) <= set(row) and row["screen_P"] != ""
            if row["max_wave_amplitude_m"] and row["screen_amplitude_max_m"] and float(row["max_wave_amplitude_m"]):
                assert float(row["ratio_amplitude_screen_to_sph"]) == pytest.approx(
                    float(row["screen_amplitude_max_m"]) / float(row["max_wave_amplitude_m"]), rel=1e-12)
            else:   # no wave over open water yet (a 1 s run): no ratio rather than a division by zero
                assert row["ratio_amplitude_screen_to_sph"] == ""
        assert table["bad_friction"]["screen_P"] == ""
    # the inputs: the table's values, the base's for blank cells
    assert table["a"]["slide.kind"] == "soil" and float(table["a"]["slide.friction_angle_deg"]) == 12.0
    assert table["b"]["slide.kind"] == "rigid" and float(table["b"]["valley.water_level_m"]) == 50.0
    assert float(table["bad_friction"]["slide.friction_angle_deg"]) == 95.0


def test_summary_xlsx_is_formatted(tiny_batch):
    book = openpyxl.load_workbook(tiny_batch["out"] / "summary.xlsx")
    assert book.sheetnames == ["summary", "columns"]
    sheet = book["summary"]
    header = [c.value for c in sheet[1]]
    assert sheet.freeze_panes == "A2"
    assert all(cell.font.b for cell in sheet[1])
    for index, name in enumerate(header, start=1):
        width = sheet.column_dimensions[openpyxl.utils.get_column_letter(index)].width
        assert width >= min(len(name) + 2, 60), name
    status_col = header.index("status") + 1
    fills = {sheet.cell(row=r, column=1).value: sheet.cell(row=r, column=status_col).fill.fgColor.rgb
             for r in range(2, sheet.max_row + 1)}
    assert fills["bad_friction"].endswith("FFC7CE") and fills["a"].endswith("C6EFCE")
    speed_col = header.index("max_slide_speed_mps") + 1
    assert sheet.cell(row=2, column=speed_col).number_format.startswith("0.")
    assert sheet.cell(row=2, column=header.index("n_fluid_particles") + 1).number_format == "0"
    described = {r[0]: r for r in book["columns"].iter_rows(min_row=2, values_only=True)}
    assert set(described) == set(header)
    assert described["max_slide_speed_mps"][2] == "m/s" and described["valley.water_level_m"][2] == "m"


def test_rerun_skips_unchanged_cases_and_reruns_a_changed_one(tiny_batch, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(tiny_batch["out"], out)  # copy2: the files keep their mtimes
    folder_a, folder_b = out / "cases" / "a", out / "cases" / "b"
    before = {p: p.stat().st_mtime_ns for p in (folder_a, folder_a / "summary.json", folder_b / "summary.json")}
    messages = []
    result = run_batch(tiny_batch["table"], out, workers=2, progress=False, plots=False, echo=messages.append)
    assert result.n_skipped == 2 and result.n_run == 0
    assert any("2 skipped (unchanged, ok), 0 to run, 2 invalid" in m for m in messages)
    assert {p: p.stat().st_mtime_ns for p in before} == before
    assert [r["status"] for r in result.rows][:2] == ["ok", "ok"]
    assert read_summary_csv(out / "summary.csv")["a"]["wall_time_s"] != ""   # kept from case.json

    # one changed cell: only that case runs again
    lines = tiny_batch["table"].read_text().splitlines()
    lines[2] = lines[2].replace(",rigid,10,", ",rigid,11,")
    table = tmp_path / "tiny.csv"
    table.write_text("\n".join(lines) + "\n")
    messages.clear()
    result = run_batch(table, out, workers=2, progress=False, plots=False, echo=messages.append)
    assert result.n_skipped == 1 and result.n_run == 1
    assert any("1 skipped (unchanged, ok), 1 to run" in m for m in messages)
    assert folder_a.stat().st_mtime_ns == before[folder_a]
    assert (folder_a / "summary.json").stat().st_mtime_ns == before[folder_a / "summary.json"]
    summary_b = json.loads((folder_b / "summary.json").read_text())
    assert summary_b["scene_hash"] == load_scene(BASE, TINY_OVERRIDES + ["slide.kind=rigid",
                                                                          "slide.friction_angle_deg=11"]).content_hash()
    assert float(read_summary_csv(out / "summary.csv")["b"]["slide.friction_angle_deg"]) == 11.0


def dying_worker(scene, out_dir, *, case_id=None, **options):
    """A worker process that is killed (no cleanup, no result) while running case 'c2'."""
    if case_id == "c2":
        os._exit(9)
    return run_case(scene, out_dir, case_id=case_id, **options)


def test_a_killed_worker_never_corrupts_the_summary_and_is_rerun(tmp_path):
    table = write_csv(tmp_path / "t.csv", ["case_id", "base_scene", *TINY],
                      [["c1", str(BASE), *TINY.values()], ["c2", str(BASE), *TINY.values()]])
    out = tmp_path / "out"
    result = run_batch(table, out, workers=1, progress=False, plots=False, worker=dying_worker, echo=lambda m: None)
    assert result.exit_code == 1
    book = openpyxl.load_workbook(out / "summary.xlsx")  # loads: written atomically
    rows = {r[0]: r for r in book["summary"].iter_rows(min_row=2, values_only=True)}
    header = [c.value for c in book["summary"][1]]
    status = header.index("status")
    assert rows["c1"][status] == "ok"
    assert rows["c2"][status].startswith("error: worker failed: BrokenProcessPool")
    assert "BrokenProcessPool" in (out / "cases" / "c2" / "error.txt").read_text()
    assert not list(out.glob(".*tmp*"))  # no temporary files left behind
    c1_mtime = (out / "cases" / "c1" / "summary.json").stat().st_mtime_ns

    messages = []
    result = run_batch(table, out, workers=1, progress=False, plots=False, echo=messages.append)
    assert result.exit_code == 0 and result.n_skipped == 1 and result.n_run == 1
    assert any("1 skipped (unchanged, ok), 1 to run" in m for m in messages)
    assert (out / "cases" / "c1" / "summary.json").stat().st_mtime_ns == c1_mtime
    assert not (out / "cases" / "c2" / "error.txt").exists()
    assert [r["status"] for r in result.rows] == ["ok", "ok"]


def test_dask_cluster_gives_the_local_results(tiny_batch, tmp_path):
    distributed = pytest.importorskip("distributed")
    table = write_csv(tmp_path / "t.csv", ["case_id", "base_scene", *TINY], [["a", str(BASE), *TINY.values()]])
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        messages = []
        result = run_batch(table, tmp_path / "out", scheduler=cluster.scheduler_address, progress=False,
                           plots=False, echo=messages.append)
    assert result.exit_code == 0 and result.n_run == 1
    assert any("Dask cluster" in m for m in messages)
    info = json.loads((tmp_path / "out" / "batch.json").read_text())
    assert info["scheduler"] == cluster.scheduler_address and info["workers"] == 1
    remote = json.loads((tmp_path / "out" / "cases" / "a" / "summary.json").read_text())
    local = json.loads((tiny_batch["out"] / "cases" / "a" / "summary.json").read_text())
    assert remote["scene_hash"] == local["scene_hash"]
    assert_same_numbers(remote, local)
    assert result.rows[0]["numba_threads"] >= 1


# ----------------------------------------------------------------------------- templates and the shipped study
def test_template_writes_three_sheets_and_its_table_runs(tmp_path):
    data = yaml.safe_load(BASE.read_text())
    data["resolution"]["dx_m"] = 4.0
    data["time"]["t_end_s"] = 1.0
    data["output"]["snapshot_times_s"] = []
    scene_file = tmp_path / "tiny.yaml"
    scene_file.write_text(yaml.safe_dump(data))
    table = tmp_path / "tiny_table.xlsx"
    runner = CliRunner()
    result = runner.invoke(template_command, [str(scene_file), str(table)])
    assert result.exit_code == 0, result.output
    assert runner.invoke(template_command, [str(scene_file), str(table)]).exit_code == 2  # no overwrite
    book = openpyxl.load_workbook(table)
    assert book.sheetnames == ["cases", "columns", "settings"]
    cases = list(book["cases"].iter_rows(values_only=True))
    assert cases[0][:2] == ("case_id", "base_scene") and "slide.friction_angle_deg" in cases[0]
    assert len(cases) == 2 and cases[1][0] == "case_01" and cases[1][1] == "tiny.yaml"
    settings = {r[0]: r[1] for r in book["settings"].iter_rows(min_row=2, values_only=True)}
    assert settings["base_scene"] == "tiny.yaml"
    documented = {r[0]: r for r in book["columns"].iter_rows(min_row=2, values_only=True)}
    for name in ("dx_m", "t_end_s", "water.level_m", "slide.friction_angle_deg", "valley.profile_m"):
        assert name in documented
    friction = documented["slide.friction_angle_deg"]
    assert friction[2] == "deg" and friction[3].startswith("0 <= value < 90") and friction[5] == 12
    assert "one of: rigid, soil" in documented["slide.kind"][3]
    assert "YAML list" in documented["valley.profile_m"][3]
    # round trip: the example row is the scene itself
    prepared = prepare_cases(read_case_table(table), tmp_path / "o")
    assert prepared[0].valid and prepared[0].scene_hash == load_scene(scene_file).content_hash()
    result = runner.invoke(batch_command, [str(table), "--out", str(tmp_path / "out"), "--workers", "1",
                                           "--no-plots"])
    assert result.exit_code == 0, result.output
    row = read_summary_csv(tmp_path / "out" / "summary.csv")["case_01"]
    assert row["status"] == "ok" and row["scene_hash"] == load_scene(scene_file).content_hash()


def test_shipped_slope_profile_study(tmp_path):
    """Every row builds at the base scene's dx = 1 m; one case runs at dx = 4 m to t = 2 s."""
    table = read_case_table(STUDIES / "slope_profile_study.xlsx")
    assert table.base_scenes == [BASE.resolve()]
    cases = prepare_cases(table, tmp_path)
    assert len(cases) >= 8 and all(c.valid for c in cases), [c.error for c in cases if not c.valid]
    base = load_scene(BASE)
    for case in cases:
        assert case.scene.resolution.dx_m == 1.0
        assert case.scene.output.snapshot_times_s == base.output.snapshot_times_s
    varied = {path: {json.dumps(c.inputs[path]) for c in cases} for path in table.paths}
    for path in ("slide.kind", "slide.length_m", "slide.thickness_m", "slide.friction_angle_deg",
                 "valley.water_level_m"):
        assert len(varied[path]) >= 2, path
    smoke = next(c for c in cases if c.case_id == "water_56")
    overrides = [f"{p}={json.dumps(v)}" for p, v in smoke.inputs.items()] + ["resolution.dx_m=4.0",
                                                                             "time.t_end_s=2.0"]
    scene = load_scene(BASE, overrides)
    result = run_case(scene.model_dump(mode="json"), str(tmp_path / "smoke"), case_id="water_56", plots=False)
    assert result["status"] == "ok"
    summary = result["summary"]
    assert summary["fluid_particles_inside_slide"] == 0 and summary["fluid_particles_below_ground"] == 0
    assert summary["max_slide_speed_mps"] > 0


def test_longest_cases_start_first():
    """The cost estimate behind the batch's longest-first order: its particle count matches what the runs
    built (the shipped study at dx = 1 m: 4,340, 6,365 and 7,825 water particles at levels 40, 50, 56 m)
    within 5 %, and the cost orders the cases by particles x steps."""
    from landsurge.workflows.batch import estimated_cost, estimated_particles

    built = {40.0: 4340, 50.0: 6365, 56.0: 7825}
    scenes = {level: load_scene(STUDIES / "reservoir_landslide.yaml", [f"valley.water_level_m={level}",
                                                                        "slide.start_s_m=0.0"])
              for level in built}
    for level, n in built.items():
        assert estimated_particles(scenes[level]) == pytest.approx(n, rel=0.05)
    costs = [estimated_cost(scenes[level]) for level in (40.0, 50.0, 56.0)]
    assert costs[0] < costs[1] < costs[2]
    coarse = load_scene(STUDIES / "reservoir_landslide.yaml", ["resolution.dx_m=2.0"])
    # half the spacing: 4x the particles and 2x the steps (c0 = sqrt(200 g H) does not depend on dx)
    assert estimated_cost(scenes[50.0]) == pytest.approx(8.0 * estimated_cost(coarse), rel=0.02)


def test_workers_are_limited_by_the_memory_of_the_largest_cases():
    """Any cases may run at once, so the k largest estimated peaks must fit together in the usable share of
    the available memory; one worker always runs."""
    from landsurge.scenes import limits
    from landsurge.workflows.batch import memory_limited_workers

    scenes = [load_scene(BASE, [*TINY_OVERRIDES, f"resolution.dx_m={dx}"]) for dx in (4.0, 2.0, 1.0)]
    peaks = sorted((limits.estimate(s)["bytes"] for s in scenes), reverse=True)
    usable = limits.USABLE_FRACTION
    assert memory_limited_workers(scenes, 3, available=sum(peaks) / usable * 1.01) == (3, None)
    workers, note = memory_limited_workers(scenes, 3, available=(peaks[0] + peaks[1]) / usable * 1.01)
    assert workers == 2 and "running 2 worker(s) instead of 3" in note and "3 cases at once" in note
    assert memory_limited_workers(scenes, 3, available=peaks[0] / usable * 1.01)[0] == 1
    assert memory_limited_workers(scenes, 3, available=peaks[0] / usable * 0.5)[0] == 1  # never 0
    assert memory_limited_workers(scenes, 1, available=1.0) == (1, None)
    assert memory_limited_workers(scenes[:1], 4, available=peaks[0] / usable * 1.01) == (4, None)


def test_batch_runs_fewer_workers_when_the_cases_do_not_fit_together(tmp_path, monkeypatch):
    from landsurge.scenes import limits

    table = write_csv(tmp_path / "t.csv", ["case_id", "base_scene", *TINY],
                      [["m1", str(BASE), *TINY.values()], ["m2", str(BASE), *TINY.values()]])
    peak = limits.estimate(load_scene(BASE, TINY_OVERRIDES))["bytes"]
    monkeypatch.setattr(limits, "available_memory_bytes", lambda: 1.5 * peak / limits.USABLE_FRACTION)
    messages = []
    result = run_batch(table, tmp_path / "out", workers=2, progress=False, plots=False, echo=messages.append)
    assert result.exit_code == 0 and result.workers == 1
    assert any("running 1 worker(s) instead of 2" in m for m in messages)
    info = json.loads((tmp_path / "out" / "batch.json").read_text())
    assert info["workers"] == 1 and "instead of 2" in info["workers_limited_by_memory"]


def test_more_workers_or_threads_than_cores_are_corrected_with_a_warning(tmp_path, monkeypatch):
    """Oversubscribed parallel loops slow each other far more than sharing explains (docs/performance.md): a
    batch asking more workers, or workers x threads, than the usable cores runs fewer, and says so."""
    import landsurge.workflows.batch as batch

    monkeypatch.setattr(batch, "available_cores", lambda: 2)
    header = ["case_id", "base_scene", *TINY, "slide.friction_angle_deg"]
    table = write_csv(tmp_path / "bad.csv", header, [["only_bad", str(BASE), *TINY.values(), "95"]])
    messages = []
    result = run_batch(table, tmp_path / "out1", workers=5, progress=False, plots=False, echo=messages.append)
    assert result.workers == 1  # the one case (invalid: nothing runs)
    assert any("--workers 5 exceeds the 2 usable CPU core(s)" in m and "running 2 at once" in m for m in messages)
    messages.clear()
    rows = [[f"c{k}", str(BASE), *TINY.values(), "12"] for k in range(2)]
    table = write_csv(tmp_path / "two.csv", header, rows)
    result = run_batch(table, tmp_path / "out2", workers=2, threads=2, progress=False, plots=False,
                       echo=messages.append)
    info = json.loads((tmp_path / "out2" / "batch.json").read_text())
    assert any("2 worker(s) x --threads 2 exceeds the 2 usable CPU core(s); running 1 thread(s) per worker" in m
               for m in messages)
    assert info["numba_threads"] == 1 and info["numba_threads_fixed"]
    assert result.n_failed == 0 and all(r["numba_threads"] == 1 for r in result.rows)
