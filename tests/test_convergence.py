"""Convergence study and fidelity presets: orders and extrapolation against analytic sequences, the level
table and its reuse on a small tank, presets resolving to spacings, target errors and screening-only runs."""
from __future__ import annotations

import json
import math

import pandas as pd
import pytest
from click.testing import CliRunner

from landsurge.scenes import fidelity
from landsurge.cli import main
from landsurge.workflows.convergence import ConvergenceMeasure, analyse, observed_orders, richardson, run_convergence
from landsurge.scenes.loading import load_scene
from landsurge.scenes.schema import SceneError
from landsurge.workflows.validate import study_path


# ----------------------------------------------------------------------------- analysis oracles
@pytest.mark.parametrize("order", [1.0, 2.0, 1.5])
def test_observed_order_and_richardson_exact_for_power_law(order):
    dx = [0.4, 0.2, 0.1, 0.05]
    values = [3.0 + 0.7 * h ** order for h in dx]
    for p in observed_orders(values):
        assert p == pytest.approx(order, rel=1e-9)
    extrap, p = richardson(values)
    assert p == pytest.approx(order, rel=1e-9)
    assert extrap == pytest.approx(3.0, abs=1e-12)


def test_observed_order_refuses_oscillating_or_growing_differences():
    assert observed_orders([1.0, 2.0, 1.5]) == [None]          # differences change sign
    assert observed_orders([1.0, 1.1, 1.3]) == [None]          # differences grow
    assert richardson([1.0, 2.0, 1.5]) == (None, None)
    assert richardson([1.0, 1.5]) == (None, None)              # two levels: no order


def _measure(key, experiment=None):
    return ConvergenceMeasure(key, key, "m", lambda d, s: math.nan,
                              (lambda: experiment) if experiment is not None else None, "exp")


def test_analyse_errors_against_experiment_richardson_and_finest():
    levels = [{"status": "ok", "a": 1.2, "b": 3.0 + 0.4, "c": 1.0},
              {"status": "ok", "a": 1.1, "b": 3.0 + 0.1, "c": 2.0},
              {"status": "ok", "a": 1.05, "b": 3.0 + 0.025, "c": 1.5}]
    rows, summaries = analyse(levels, [_measure("a", experiment=1.0), _measure("b"), _measure("c")])
    by_key = {s["key"]: s for s in summaries}
    assert by_key["a"]["reference_kind"] == "experiment"
    assert rows[0]["a_error"] == pytest.approx(0.2)
    assert rows[2]["a_error"] == pytest.approx(0.05)
    assert by_key["b"]["reference_kind"] == "richardson"
    assert by_key["b"]["observed_order"] == pytest.approx(2.0)
    assert by_key["b"]["reference"] == pytest.approx(3.0)
    assert rows[1]["b_error"] == pytest.approx(0.1 / 3.0)
    # c oscillates: reference is the finest level, whose own error is bounded by its last change
    assert by_key["c"]["reference_kind"] == "finest"
    assert by_key["c"]["observed_order"] is None
    assert rows[2]["c_error"] == 0.0
    assert rows[2]["c_error_bound"] == pytest.approx(0.5 / 1.5)
    # and a coarser level's by its difference from the finest plus that bound (the triangle inequality)
    assert rows[1]["c_error"] == pytest.approx(0.5 / 1.5)
    assert rows[1]["c_error_bound"] == pytest.approx(1.0 / 1.5)
    assert rows[0]["c_error_bound"] == pytest.approx(1.0 / 1.5)
    assert "a_error_bound" not in rows[0] and "b_error_bound" not in rows[0]


def test_bound_against_the_finest_level_covers_a_first_order_error(monkeypatch):
    """For f = 12 - 2 dx (first order) compared with the finest level (Richardson switched off, as for a
    series whose order is not trusted), the bound of each level is at least its true error and within 30 % of
    it: the finest level's last change estimates its own first-order error."""
    import landsurge.workflows.convergence as conv

    dxs = [1.0, 0.5, 0.25, 0.125]
    levels = [{"status": "ok", "f": 12.0 - 2.0 * dx} for dx in dxs]
    monkeypatch.setattr(conv, "richardson", lambda vals: (None, None))
    rows, summaries = analyse(levels, [_measure("f")])
    assert summaries[0]["reference_kind"] == "finest"
    for row, dx in zip(rows, dxs):
        true = 2.0 * dx / 12.0
        assert row["f_error_bound"] >= true * (1 - 1e-12)
        assert row["f_error_bound"] <= 1.3 * true


def test_a_result_whose_changes_do_not_halve_gets_no_bound_and_a_lower_bound_where_monotone(monkeypatch):
    """For f = 30 - 10 dx^0.15 (order 0.15: each halving of dx changes f by 0.9 times the change before), the
    finest level's last change is far below its true error (which is 10 * 0.125^0.15 = 7.3, against a last change
    of 0.7): no bound is quoted, the result is marked not converged, and each coarser level's difference from the
    finest level is quoted as what it is, a lower bound of its true error.  The presets then say 'at least' at the
    measured levels and 'unknown' at the finest level and beyond; a target cannot be met in it.  The lower bound needs
    the last two changes to have one sign, and a coarser level on the other side of the finest level from the trend."""
    dxs = [1.0, 0.5, 0.25, 0.125]
    levels = [{"status": "ok", "level": 1.0 / dx, "f": 30.0 - 10.0 * dx ** 0.15, "g": 12.0 - 2.0 * dx}
              for dx in dxs]
    rows, summaries = analyse(levels, [_measure("f"), _measure("g")])
    by_key = {m["key"]: m for m in summaries}
    assert by_key["f"]["reference_kind"] == "finest" and "do not halve" in by_key["f"]["not_converged"]
    assert "not_converged" not in by_key["g"] and by_key["g"]["reference_kind"] == "richardson"
    assert not any("f_error_bound" in row for row in rows)
    for row, dx in zip(rows[:-1], dxs):
        true = 10.0 * dx ** 0.15 / 30.0
        assert row["f_error_lower"] == pytest.approx(abs(row["f_error"]))
        assert row["f_error_lower"] < true        # a lower bound
    assert "f_error_lower" not in rows[-1]
    data = {"scene": "synthetic", "measures": summaries, "levels": rows}
    monkeypatch.setattr(fidelity, "reference_data", lambda kind, solver=None: data)
    at = {lv: next(e for e in fidelity.expected_errors("slide", lv) if e["key"] == "f") for lv in (1.0, 4.0, 8.0, 16.0)}
    assert at[1.0]["qualifier"] == ">=" and at[1.0]["error"] == pytest.approx(rows[0]["f_error_lower"])
    assert at[4.0]["qualifier"] == ">=" and at[4.0]["error"] == pytest.approx(rows[2]["f_error_lower"])
    assert by_key["f"]["trend"] == 1 and at[4.0]["direction"] == "low"    # f rises as dx shrinks: the coarse are low
    assert fidelity.format_error(at[4.0]).startswith("at least ") and " % low (not converged" in \
        fidelity.format_error(at[4.0])
    for lv in (8.0, 16.0):
        assert math.isnan(at[lv]["error"]) and fidelity.format_error(at[lv]).startswith("unknown (not converged")
    assert fidelity.level_for_target("slide", 0.5)["measures"] == ["g"]
    with pytest.raises(fidelity.FidelityError, match="does not know its error.*do not halve"):
        fidelity.level_for_target("slide", 0.5, "f")
    # last two changes of opposite signs: no lower bound either
    osc = [{"status": "ok", "level": 1.0 / dx, "f": v} for dx, v in zip(dxs, (19.8, 23.2, 23.9, 23.0))]
    rows, summaries = analyse(osc, [_measure("f")])
    assert summaries[0]["not_converged"] and not any("f_error_lower" in row or "f_error_bound" in row for row in rows)
    # a coarse level on the far side of the finest level from the trend (15.0 > 14.7, while the trend rises) has no
    # lower bound; those below it have theirs
    dip = [{"status": "ok", "level": 1.0 / dx, "f": v} for dx, v in zip(dxs, (15.0, 11.9, 13.4, 14.7))]
    rows, summaries = analyse(dip, [_measure("f")])
    assert summaries[0]["not_converged"] and "f_error_lower" not in rows[0]
    assert rows[1]["f_error_lower"] == pytest.approx(2.8 / 14.7) and rows[2]["f_error_lower"] == pytest.approx(1.3 / 14.7)


# ----------------------------------------------------------------------------- the command on a small tank
def test_convergence_study_on_a_still_tank_writes_table_and_reuses_levels(tmp_path):
    over = ["time.t_end_s=0.15", "output.snapshot_interval_s=null", "time.output_interval_s=0.01"]
    out = tmp_path / "conv"
    result = run_convergence(study_path("still_tank"), out, levels=3, dx_coarse=0.25, overrides=over, plots=False,
                             progress=False, echo=lambda *_: None)
    for name in ("convergence.csv", "convergence_orders.csv", "convergence.xlsx", "convergence.json",
                 "convergence.md", "convergence.png"):
        assert (out / name).is_file(), name
    table = pd.read_csv(out / "convergence.csv")
    assert list(table["dx_m"]) == [0.25, 0.125, 0.0625]
    assert list(table["status"]) == ["ok"] * 3
    # particles grow 4x per halving (the 2 m x 1 m water block on the lattice)
    assert list(table["n_fluid_particles"]) == [32, 128, 512]
    assert (table["n_steps"].diff().dropna() > 0).all()
    assert {"max_bottom_Pa", "max_bottom_Pa_error"} <= set(table.columns)
    assert json.loads((out / "convergence.json").read_text())["scene"] == "still_tank"
    # a second call reuses every finished level (same resolved scenes) and gives the same table
    again = run_convergence(study_path("still_tank"), out, levels=3, dx_coarse=0.25, overrides=over, plots=False,
                            progress=False, echo=lambda *_: None)
    assert all(lv["reused"] for lv in again["levels"])
    assert [lv["max_bottom_Pa"] for lv in again["levels"]] == [lv["max_bottom_Pa"] for lv in result["levels"]]


def test_convergence_refuses_a_level_the_scene_cannot_take(tmp_path):
    runner = CliRunner()
    res = runner.invoke(main, ["convergence", str(study_path("still_tank")), "--levels", "2", "--dx-coarse", "0.5",
                               "--out", str(tmp_path / "c")])
    assert res.exit_code == 2
    assert "resolution.dx_m" in res.output and "at least 4 particles" in res.output
    assert not (tmp_path / "c").exists() or not any((tmp_path / "c").iterdir())


# ----------------------------------------------------------------------------- fidelity presets
def test_presets_resolve_to_the_smaller_of_depth_and_thickness_spacings():
    # reservoir: H = 50 m, T = 10 m: min(50/40, 10/10) = 1 m is standard
    for name, dx in (("draft", 2.0), ("standard", 1.0), ("fine", 0.5)):
        scene = load_scene(study_path("reservoir_landslide"), [f"resolution.fidelity={name}"])
        assert scene.resolution.dx_m == pytest.approx(dx)
        assert scene.resolution.fidelity == name
    # a tank (no slide): H/40
    scene = load_scene(study_path("dam_break_zhou"), ["resolution.fidelity=standard"])
    assert scene.resolution.dx_m == pytest.approx(0.6 / 40)
    assert fidelity.scene_level(scene) == pytest.approx(1.0)


def test_spacing_and_fidelity_replace_each_other_and_both_in_a_file_is_an_error(tmp_path):
    scene = load_scene(study_path("dam_break_zhou"), ["resolution.fidelity=fine", "resolution.dx_m=0.05"])
    assert scene.resolution.dx_m == 0.05 and scene.resolution.fidelity is None
    text = study_path("dam_break_zhou").read_text().replace("resolution: {dx_m: 0.015}",
                                                            "resolution: {dx_m: 0.015, fidelity: draft}")
    bad = tmp_path / "both.yaml"
    bad.write_text(text)
    with pytest.raises(SceneError, match=r"both.yaml: field resolution: give dx_m .* not both"):
        load_scene(bad)
    with pytest.raises(SceneError, match="'screening' needs a slide scene"):
        load_scene(study_path("dam_break_zhou"), ["resolution.fidelity=screening"])


def test_interpolated_expected_error_and_target_choice(monkeypatch):
    data = {"scene": "synthetic", "measures": [{"key": "a", "label": "a", "reference_kind": "richardson"}],
            "levels": [{"level": 0.25, "a_error": 0.16}, {"level": 0.5, "a_error": 0.04},
                       {"level": 1.0, "a_error": 0.01}, {"level": 2.0, "a_error": 0.0025}]}
    monkeypatch.setattr(fidelity, "reference_data", lambda kind, solver=None: data)
    e = fidelity.expected_errors("slide", 0.5 * math.sqrt(2.0))[0]     # half-way in log r: geometric mean
    assert e["qualifier"] == "~" and e["error"] == pytest.approx(0.02)
    assert fidelity.expected_errors("slide", 0.1)[0]["qualifier"] == ">="
    assert fidelity.expected_errors("slide", 4.0)[0]["qualifier"] == "<="
    assert fidelity.level_for_target("slide", 0.05)["level"] == 0.5
    assert fidelity.level_for_target("slide", 0.01)["level"] == 1.0
    with pytest.raises(fidelity.FidelityError, match=r"does not meet 0.1 %.*reaches 0.25 %"):
        fidelity.level_for_target("slide", 0.001)


def test_shipped_convergence_data_answers_a_target_consistently():
    """The chosen level meets the target in the stored study, and the next coarser level does not."""
    data = fidelity.reference_data("slide")
    if data is None:
        pytest.fail("landsurge/data/convergence/reservoir_landslide.json is not shipped")
    rows = sorted(data["levels"], key=lambda r: r["level"])
    # a cut-off or not converged result has no known error
    keys = [m["key"] for m in data["measures"] if not m.get("invalid_reason") and not m.get("not_converged")]
    worst = [max(abs(r[f"{k}_error"]) for k in keys) for r in rows if all(
        r.get(f"{k}_error") is not None for k in keys)]
    target = sorted(worst)[len(worst) // 2] * 1.01
    choice = fidelity.level_for_target("slide", target)
    k = [r["level"] for r in rows].index(choice["level"])
    assert choice["error"] <= target
    assert all(w > target for w in worst[:k])


def test_cli_run_rejects_two_resolution_requests():
    res = CliRunner().invoke(main, ["run", str(study_path("dam_break_zhou")), "--dx", "0.05", "--fidelity", "draft"])
    assert res.exit_code == 2 and "give one of --dx, --fidelity and --target-error" in res.output


def test_screening_fidelity_runs_no_sph_and_keeps_sph_keys_absent(tmp_path):
    from landsurge.workflows.runner import run_scene

    scene = load_scene(study_path("reservoir_landslide"), ["resolution.fidelity=screening"])
    result = run_scene(scene, tmp_path / "s", progress=False, plots=False)
    s = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert result.ok and s["fidelity"] == "screening" and s["n_steps"] == 0
    assert s["screen_amplitude_max_m"] == pytest.approx(5.72, abs=0.01)
    assert "max_wave_amplitude_m" not in s and "max_runup_m" not in s
    assert (tmp_path / "s" / "screening.json").is_file()


def test_expected_errors_say_when_the_solver_differs_from_the_studys():
    """The shipped errors were measured with the reference study's solver: a run whose solver differs says
    which settings differ and that the errors are not its own; the shipped studies' runs say nothing."""
    from landsurge.scenes.fidelity import accuracy_lines, solver_differences

    for name in ("dam_break_zhou", "dam_break_martin_moyce", "still_tank", "reservoir_landslide", "wedge_slide"):
        assert solver_differences(load_scene(study_path(name))) == [], name
    scene = load_scene(study_path("dam_break_zhou"), ["solver.density_diffusion.name=fourtakas",
                                                      "solver.viscosity.alpha=0.05"])
    assert solver_differences(scene) == ["density_diffusion.name ('fourtakas', the study 'antuono')",
                                         "viscosity.alpha (0.05, the study 0.01)"]
    lines = accuracy_lines(scene, {"run_time_s": 10.0})
    caution = [line for line in lines if line.startswith("Caution")]
    assert len(caution) == 1 and "density_diffusion.name" in caution[0] and "landsurge convergence" in caution[0]
    # a scene other than the reference study says that the errors are the reference's, not its own
    for name, own in (("dam_break_zhou", True), ("still_tank", False), ("dam_break_martin_moyce", False),
                      ("reservoir_landslide", True), ("wedge_slide", False)):
        text = " ".join(accuracy_lines(load_scene(study_path(name)), {"run_time_s": 10.0}))
        assert ("not a measure of this scene's" in text) != own, name
    # a valley of the user's own with the default c0 rule: its difference from the reservoir study is named
    valley = load_scene(study_path("reservoir_landslide"), ["solver.eos.sound_speed_coefficient=1000"])
    assert solver_differences(valley) == ["eos.sound_speed_coefficient (1000.0, the study 200.0)"]


def test_solver_differences_compare_with_the_settings_the_study_ran_with(monkeypatch):
    """The study's solver is read from its convergence.json, not re-derived from today's presets: a study run
    with other defaults than today's is named as different even for the shipped scene itself."""
    import copy

    data = copy.deepcopy(fidelity.reference_data("tank"))
    assert data["solver"]["density_diffusion"]["name"] == "antuono"
    monkeypatch.setattr(fidelity, "reference_data", lambda kind, solver=None: data)
    scene = load_scene(study_path("dam_break_zhou"))
    assert fidelity.solver_differences(scene) == []
    data["solver"]["density_diffusion"]["name"] = "fourtakas"
    data["solver"]["kernel"]["h_over_dx"] = 1.3
    assert fidelity.solver_differences(scene) == ["density_diffusion.name ('antuono', the study 'fourtakas')",
                                                  "kernel.h_over_dx (2.0, the study 1.3)"]
    # a setting the study does not record (added to the schema after it was run) counts at its default: the
    # shipped scene matches (above), a run that changes it is named
    assert "verlet_steps" not in data["solver"]["integrator"]
    changed = scene.model_copy(update={"solver": scene.solver.model_copy(update={
        "integrator": scene.solver.integrator.model_copy(update={"verlet_steps": 50})})})
    assert "integrator.verlet_steps (50, the study 40)" in fidelity.solver_differences(changed)
    # a study file that does not record its solver vouches for no run's solver
    del data["solver"]
    assert fidelity.solver_differences(scene) == [
        "all settings (the study's convergence.json does not record its solver)"]


def test_a_run_reads_the_study_measured_with_its_own_solver(monkeypatch, tmp_path):
    """Where the reference study is also shipped run with another preset (``<study>.<preset>.json``), a run with
    that preset's solver reads its errors and has no caution; the default's run reads the default's study; a run
    matching neither reads the default's and is told how it differs."""
    import copy

    base = fidelity.reference_data("tank")
    default = copy.deepcopy(base)
    fast = copy.deepcopy(base)
    fast["overrides"] = ["preset=fast"]
    fast["solver"] = load_scene(study_path("dam_break_zhou"), ["preset=fast"]).solver.model_dump(mode="json")
    for row in fast["levels"]:
        for m in fast["measures"]:
            if row.get(f"{m['key']}_error") is not None:
                row[f"{m['key']}_error"] = 0.5     # a value neither study has, to see which one is read
    files = []
    for name, data in (("dam_break_zhou.json", default), ("dam_break_zhou.fast.json", fast)):
        path = tmp_path / name
        path.write_text(json.dumps(data))
        files.append(path)
    monkeypatch.setattr(fidelity, "_reference_files", lambda kind: files)
    plain = load_scene(study_path("dam_break_zhou"))
    quick = load_scene(study_path("dam_break_zhou"), ["preset=fast"])
    assert fidelity.reference_data("tank") == default
    assert fidelity.reference_data("tank", plain.solver.model_dump(mode="json")) == default
    assert fidelity.reference_data("tank", quick.solver.model_dump(mode="json")) == fast
    assert fidelity.solver_differences(plain) == [] and fidelity.solver_differences(quick) == []
    level = fidelity.scene_level(quick)
    errors = fidelity.expected_errors("tank", level, solver=quick.solver.model_dump(mode="json"))
    assert {e["error"] for e in errors if math.isfinite(e["error"])} == {0.5}
    assert {e["study"] for e in errors} == {"dam_break_zhou (preset=fast)"}
    text = " ".join(fidelity.accuracy_lines(quick, {"run_time_s": 10.0}))
    assert "convergence study of dam_break_zhou (preset=fast)" in text and "Caution" not in text
    assert "Caution" not in " ".join(fidelity.accuracy_lines(plain, {"run_time_s": 10.0}))
    # neither study's solver: the default's study, with the differences named
    other = load_scene(study_path("dam_break_zhou"), ["preset=fast", "solver.viscosity.alpha=0.05"])
    assert fidelity.reference_data("tank", other.solver.model_dump(mode="json")) == default
    assert "viscosity.alpha (0.05, the study 0.01)" in fidelity.solver_differences(other)
    assert any(d.startswith("integrator.name ('verlet'") for d in fidelity.solver_differences(other))
