"""Inputs are read as written or refused with a message naming the file, the field (or the table's row, column and
cell) and what is allowed: formula cells without a stored value, duplicate YAML keys, bad prescribed-motion files,
and the wording of scene errors (--set origin, the field's own words, the template's geometric ranges)."""
import re
import zipfile

import openpyxl
import pytest
import yaml
from click.testing import CliRunner

from conftest import STUDIES
from landsurge.workflows.batch import prepare_cases
from landsurge.cli import main
from landsurge.scenes.loading import load_scene
from landsurge.scenes.schema import SceneError
from landsurge.workflows.table import TableError, arithmetic_formula_value, read_case_table, write_template
from test_batch import write_xlsx  # a workbook as openpyxl writes it: formulas without a stored value

BASE = STUDIES / "reservoir_landslide.yaml"
WEDGE = STUDIES / "wedge_slide.yaml"


def store_formula_result(path, cell, value):
    """Give the formula in ``cell`` of the first sheet a stored result, as Excel does when it saves."""
    with zipfile.ZipFile(path) as src:
        items = {name: src.read(name) for name in src.namelist()}
    name = "xl/worksheets/sheet1.xml"
    xml = items[name].decode()
    new = re.sub(rf'(<c r="{cell}"[^>]*><f>[^<]*</f>)<v\s*/>', rf"\g<1><v>{value}</v>", xml)
    assert new != xml, "the formula cell was not found"
    items[name] = new.encode()
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as dst:
        for key, data in items.items():
            dst.writestr(key, data)


def density_table(tmp_path, cells):
    """A case table on the reservoir scene: one row per density cell, in column E (slide.density_kgm3)."""
    header = ["case_id", "base_scene", "dx_m", "t_end_s", "slide.density_kgm3"]
    rows = [[f"c{k + 1}", str(BASE), 4.0, 1.0, cell] for k, cell in enumerate(cells)]
    return write_xlsx(tmp_path / "t.xlsx", header, rows)


# ----------------------------------------------------------------------------- 6: formula cells
def test_arithmetic_formula_without_a_stored_value_is_evaluated(tmp_path):
    """openpyxl stores =2000*1.1 with no value: the case gets 2200, not the base scene's 2600."""
    cases = prepare_cases(read_case_table(density_table(tmp_path, ["=2000*1.1"])), tmp_path / "out")
    assert cases[0].valid, cases[0].error
    assert cases[0].scene.slide.density_kgm3 == 2200.0
    assert load_scene(BASE).slide.density_kgm3 == 2600.0  # the value a silently dropped cell would give


def test_reference_formula_without_a_stored_value_refuses_its_row_only(tmp_path):
    cases = prepare_cases(read_case_table(density_table(tmp_path, ["=2000*1.1", "=B2*2"])), tmp_path / "out")
    good, bad = cases
    assert good.valid and good.scene.slide.density_kgm3 == 2200.0
    assert not bad.valid
    error = bad.error
    assert error.startswith("t.xlsx row 3 (case c2), column slide.density_kgm3:"), error
    assert "cell E3 of sheet 'cases'" in error and "=B2*2" in error
    assert "Excel or LibreOffice" in error and "type the value" in error


def test_formula_with_a_stored_value_keeps_that_value(tmp_path):
    """A workbook saved by Excel stores each formula's result: that result is used, the formula is not read."""
    path = density_table(tmp_path, ["=B2*2"])
    store_formula_result(path, "E2", 2300)
    cases = prepare_cases(read_case_table(path), tmp_path / "out")
    assert cases[0].valid, cases[0].error
    assert cases[0].scene.slide.density_kgm3 == 2300.0


def test_excel_error_value_refuses_the_row(tmp_path):
    """#REF! used to read as a YAML comment, i.e. null, which cleared the friction angle (mu = 0)."""
    header = ["case_id", "base_scene", "dx_m", "slide.friction_angle_deg"]
    path = write_xlsx(tmp_path / "t.xlsx", header, [["c1", str(BASE), 4.0, "#REF!"]])
    case = prepare_cases(read_case_table(path), tmp_path / "out")[0]
    assert not case.valid
    assert "column slide.friction_angle_deg" in case.error and "cell D2" in case.error and "#REF!" in case.error


def test_comment_text_in_a_cell_is_not_a_null(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text(f"case_id,base_scene,slide.friction_angle_deg\nc1,{BASE},# about 12\nc2,{BASE},null\n")
    first, second = prepare_cases(read_case_table(path), tmp_path / "out")
    assert not first.valid and "column slide.friction_angle_deg" in first.error and "write null" in first.error
    assert second.valid and second.scene.slide.friction_angle_deg is None  # an explicit null still clears


def test_base_scene_formula_in_the_settings_sheet_is_a_table_error(tmp_path):
    path = write_xlsx(tmp_path / "t.xlsx", ["case_id", "dx_m"], [["c1", 4.0]],
                      settings={"base_scene": '=CONCATENATE("res", ".yaml")'})
    with pytest.raises(TableError) as err:
        read_case_table(path)
    text = str(err.value)
    assert "t.xlsx" in text and "cell B2 of sheet 'settings'" in text and "CONCATENATE" in text


@pytest.mark.parametrize("formula, value", [
    ("=2000*1.1", 2200), ("=(3+4)/2^3", 0.875), ("=2^-1", 0.5), ("=-(2^2)", -4), ("=(-2)^2", 4),
    ("=(2^3)^2", 64), ("=2^(3^2)", 512), ("= 2 * ( 3 + 4 )", 14), ("=1E3", 1000), ("=2*-3", -6),
])
def test_arithmetic_formulas_follow_excel(formula, value):
    assert arithmetic_formula_value(formula) == value


@pytest.mark.parametrize("formula, reason", [
    ("=A1*2", "not plain arithmetic"), ("=SUM(1,2)", "not plain arithmetic"), ("=2**3", "not plain arithmetic"),
    ("=1/0", "divides by zero"), ("=10^400", "too large"), ("=(-8)^(1/3)", "not a finite real number"),
    ("=-2^2", "(-2)^2 = 4 in Excel"), ("=2^3^2", "(2^3)^2 = 64 in Excel"), ("=__import__('os')", "not plain"),
])
def test_other_formulas_are_refused_with_the_reason(formula, reason):
    with pytest.raises(ValueError, match=re.escape(reason)):
        arithmetic_formula_value(formula)


# ----------------------------------------------------------------------------- 7: duplicate YAML keys
def test_duplicate_key_in_a_scene_file_names_its_path_and_both_lines(tmp_path):
    lines = BASE.read_text().splitlines()
    at = next(k for k, line in enumerate(lines) if line.strip().startswith("density_kgm3:"))
    lines.insert(at + 1, "  density_kgm3: 2000.0")
    path = tmp_path / "dup.yaml"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(SceneError) as err:
        load_scene(path)
    text = str(err.value)
    assert "dup.yaml" in text and "field slide.density_kgm3" in text
    assert f"lines {at + 1} and {at + 2}" in text


def test_duplicate_key_inside_a_list_item(tmp_path):
    text = BASE.read_text().replace("  - {name: G2, x_m: 170.0}", "  - {name: G2, x_m: 170.0, x_m: 175.0}")
    assert text != BASE.read_text()
    path = tmp_path / "dup.yaml"
    path.write_text(text)
    with pytest.raises(SceneError, match=r"dup\.yaml: field gauges\.1\.x_m: given twice, on lines (\d+) and \1"):
        load_scene(path)


def test_duplicate_key_in_a_table_cell_refuses_the_row(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text(f'case_id,base_scene,gauges\nc1,{BASE},"[{{name: G1, name: G2, x_m: 110.0}}]"\n')
    case = prepare_cases(read_case_table(path), tmp_path / "out")[0]
    assert not case.valid
    assert case.error.startswith("t.csv row 2 (case c1), column gauges:") and "gauges.0.name" in case.error


def test_duplicate_key_in_a_set_value():
    with pytest.raises(SceneError, match=r"--set .*field gauges\.0\.name: key given twice"):
        load_scene(BASE, ["gauges=[{name: G1, name: G2, x_m: 110.0}]"])


def test_yaml_merge_keys_may_still_override():
    from landsurge.scenes.loading import load_yaml_text

    assert load_yaml_text("base: &b {a: 1, b: 2}\nx: {<<: *b, a: 3}\n")["x"] == {"a": 3, "b": 2}


# ----------------------------------------------------------------------------- 8: prescribed-motion files
def prescribed_scene(tmp_path, motion_text):
    """The reservoir scene (small) with its slide's motion prescribed by motion.csv next to it."""
    data = yaml.safe_load(BASE.read_text())
    data["slide"].update(mode="prescribed", prescribed={"file": "motion.csv"})
    data["resolution"]["dx_m"] = 4.0
    data["time"]["t_end_s"] = 1.0
    data["output"]["snapshot_times_s"] = []
    (tmp_path / "motion.csv").write_text(motion_text)
    path = tmp_path / "presc.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_good_prescribed_file_loads(tmp_path):
    scene = load_scene(prescribed_scene(tmp_path, "time_s,s_m\n0,0\n1,2\n2,8\n"))
    assert scene.slide.prescribed.file == str((tmp_path / "motion.csv").resolve())


@pytest.mark.parametrize("motion, where", [
    ("time_s,x\n0,0\n1,2\n", "column 's_m' not found (columns present: 'time_s', 'x')"),
    ("time_s,s_m\n0,0\n1,abc\n", "row 3: column 's_m' value 'abc' is not a finite number"),
    ("time_s,s_m\n0,0\n1,\n", "row 3: column 's_m' is empty"),
    ("time_s,s_m\n0,0\n1,2\n0.5,3\n", "row 4: time 0.5 s (column 'time_s') is not after the previous sample's 1.0 s"),
    ("", "cannot read the file as CSV"),
    ("time_s,s_m\n0,0\n1,5000\n", "row 3: column 's_m' value 5000 m moves the slide's front beyond the end of the "
                                  "profile (allowed s_m <="),
])
def test_a_bad_prescribed_file_is_a_scene_error(tmp_path, motion, where):
    with pytest.raises(SceneError) as err:
        load_scene(prescribed_scene(tmp_path, motion))
    text = str(err.value)
    assert text.startswith(f"{tmp_path / 'presc.yaml'}: field slide.prescribed.file: "), text
    assert "motion.csv" in text and where in text, text


def test_run_with_a_bad_prescribed_file_exits_2_and_writes_nothing(tmp_path):
    scene = prescribed_scene(tmp_path, "time_s,s_m\n0,0\n1,2\n0.5,3\n")
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["run", str(scene), "--out", str(out), "--no-progress"])
    assert result.exit_code == 2, result.output
    assert "error:" in result.output and "field slide.prescribed.file" in result.output and "row 4" in result.output
    assert not (out / "scene.json").exists() and not (out / "screening.json").exists()


# ----------------------------------------------------------------------------- 9: messages
def test_a_slide_longer_than_the_profile_says_it_does_not_fit():
    with pytest.raises(SceneError) as err:
        load_scene(WEDGE, ["slide.length_m=20", "slide.start_s_m=0"])
    text = str(err.value)
    assert "field slide.length_m" in text and "does not fit on the profile" in text and "20 m long" in text
    path_length = float(re.search(r"arc length of ([0-9.]+) m", text).group(1))
    longer = float(re.search(r"long, ([0-9.]+) m longer than", text).group(1))
    assert longer == pytest.approx(20 - path_length, abs=1e-3)
    assert "<= -" not in text  # no impossible range


def test_an_error_from_set_names_the_set_option():
    with pytest.raises(SceneError) as err:
        load_scene(BASE, ["slide.density_kgm3=50"])
    assert "field slide.density_kgm3 (from --set slide.density_kgm3=50): " in str(err.value)
    with pytest.raises(SceneError) as err:  # a geometry check too
        load_scene(BASE, ["slide.start_s_m=5000"])
    assert "field slide.start_s_m (from --set slide.start_s_m=5000): " in str(err.value)


def test_an_error_in_the_file_does_not_name_an_unrelated_set(tmp_path):
    data = yaml.safe_load(BASE.read_text())
    data["slide"]["density_kgm3"] = 50.0
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SceneError) as err:
        load_scene(path, ["slide.friction_angle_deg=10"])
    assert "field slide.density_kgm3: must be greater than or equal to 100" in str(err.value)
    assert "--set" not in str(err.value)


def test_batch_errors_name_the_row_and_column_not_set(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text(f"case_id,base_scene,slide.density_kgm3\nc1,{BASE},50\n")
    case = prepare_cases(read_case_table(path), tmp_path / "out")[0]
    assert case.error.startswith("t.csv row 2 (case c1), column slide.density_kgm3:") and "--set" not in case.error


@pytest.mark.parametrize("override, expected", [
    ("slide.prescribed=5", "field slide.prescribed (from --set slide.prescribed=5): must be a mapping with file, "
                           "time_column, position_column, stop_duration_s (got a number)"),
    ("slide.density_kgm3=heavy", "field slide.density_kgm3 (from --set slide.density_kgm3=heavy): must be a number "
                                 "(allowed 100 <= value <= 20000 kg/m^3) (got 'heavy')"),
    ("slide.kind=hard", "must be one of: rigid, soil (got 'hard')"),
    ("gauges={G1: 110}", "field gauges (from --set gauges={G1: 110}): must be a list (got a mapping with G1)"),
    ("valley.profile_m=[[0, 1]]", "must have at least 2 entries (got a list of 1 entry)"),
])
def test_messages_use_the_fields_own_words(override, expected):
    with pytest.raises(SceneError) as err:
        load_scene(BASE, [override])
    text = str(err.value)
    assert expected in text, text
    assert "Input should" not in text and "valid dictionary" not in text


def test_a_section_error_does_not_echo_the_whole_section(tmp_path):
    data = yaml.safe_load(BASE.read_text())
    del data["slide"]["length_m"]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SceneError) as err:
        load_scene(path)
    text = str(err.value)
    assert "field slide: a rectangle slide needs length_m and thickness_m" in text
    assert "density_kgm3" not in text and "Value error" not in text


def test_template_states_the_geometric_ranges_check_valley_enforces(tmp_path):
    """The columns sheet's range of each geometry-limited field is the one loading a case enforces: its bound
    loads, just beyond it is refused for that field."""
    table = write_template(BASE, tmp_path / "t.xlsx")
    allowed = {r[0]: r[3] for r in openpyxl.load_workbook(table)["columns"].iter_rows(min_row=2, values_only=True)}
    profile = yaml.safe_load(BASE.read_text())["valley"]["profile_m"]
    zs = [z for _, z in profile]
    number = r"(-?[0-9.]+)"
    level = re.match(rf"{number} < value < {number} ", allowed["valley.water_level_m"])
    assert level, allowed["valley.water_level_m"]
    assert float(level.group(1)) == min(zs) and float(level.group(2)) == min(zs[0], zs[-1])
    assert allowed["water.level_m"] == allowed["valley.water_level_m"]
    assert f"each x_m: {profile[0][0]:g} < x_m < {profile[-1][0]:g}" in allowed["gauges"]
    start_max = float(re.match(rf"0 <= value <= {number} ", allowed["slide.start_s_m"]).group(1))
    dx_max = float(re.match(rf"0 < value <= {number} ", allowed["resolution.dx_m"]).group(1))
    for field, inside, outside in (("valley.water_level_m", float(level.group(2)) - 0.01, float(level.group(2))),
                                   ("slide.start_s_m", start_max, start_max + 0.01),
                                   ("resolution.dx_m", dx_max, dx_max + 0.01)):
        load_scene(BASE, [f"{field}={inside!r}"])
        with pytest.raises(SceneError, match=f"field {re.escape(field)} "):
            load_scene(BASE, [f"{field}={outside!r}"])


def test_an_error_from_a_cli_flag_names_the_flag_not_set(tmp_path):
    """--dx, --t-end and --fidelity are applied as overrides: an error they cause names the flag the user typed."""
    from click.testing import CliRunner

    from landsurge.cli import main

    res = CliRunner().invoke(main, ["run", str(STUDIES / "reservoir_landslide.yaml"), "--dx", "30",
                                    "--out", str(tmp_path / "out")])
    assert res.exit_code == 2 and "field resolution.dx_m (from --dx 30):" in res.output, res.output
    assert "--set resolution.dx_m" not in res.output
    res = CliRunner().invoke(main, ["run", str(STUDIES / "reservoir_landslide.yaml"), "--t-end", "-1",
                                    "--out", str(tmp_path / "out")])
    assert res.exit_code == 2 and "field time.t_end_s (from --t-end -1):" in res.output, res.output
    assert not (tmp_path / "out").exists()
