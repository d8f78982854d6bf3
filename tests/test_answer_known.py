"""time.stop: answer_known: a valley run ends once the slide has settled, the run-up has peaked and receded and
the waves' energy in the open water has fallen below a fraction of its peak."""
import json
import math

import pandas as pd
import pytest

from landsurge.runs.answer import SLIDE_AT_REST_FRACTION, AnswerWatch
from landsurge.scenes.loading import load_scene
from landsurge.scenes.schema import SceneError
from landsurge.workflows.runner import run_scene
from landsurge.workflows.validate import study_path


def watch(**kw):
    args = dict(energy_fraction=0.25, recede_fraction=0.5, spacing_m=0.1, has_slide=True, far_bank=True)
    args.update(kw)
    return AnswerWatch(**args)


def test_all_three_criteria_must_hold_at_once():
    w = watch()
    # the slide accelerates and stops; the wave's energy rises and decays; the run-up peaks at t = 6 and recedes
    energy = [0, 50, 100, 80, 60, 40, 30, 20, 15, 10, 10]
    runup = [0, 0, 0.1, 0.3, 0.6, 0.9, 1.0, 0.8, 0.6, 0.4, 0.3]
    speed = [0, 2, 4, 3, 1, 0.5, 0.01, 0, 0, 0, 0]
    stops = [w.update(float(t), wave_energy=e, runup_m=r, slide_speed=v, slide_max_speed=4.0,
                      slide_has_entered=t > 0) for t, (e, r, v) in enumerate(zip(energy, runup, speed))]
    # t = 7: energy 20 < 25 and the slide at rest, but the run-up 0.8 is above half its maximum 1.0; t = 9: 0.4
    assert stops.index(True) == 9
    assert w.stopped_time == 9.0
    s = w.summary(t_end_s=20.0, t_now_s=9.0)
    assert s["answer_known"] and s["answer_known_time_s"] == 9.0 and s["stop_reason"].startswith("answer known")
    met = s["answer_criteria_met_s"]
    assert met["slide_settled"] == 6.0 and met["wave_energy_below_fraction"] == 7.0 and met["runup_receded"] == 9.0
    assert s["wave_energy_peak_J_per_m"] == 100 and s["wave_energy_peak_time_s"] == 2.0
    assert 0.01 <= SLIDE_AT_REST_FRACTION * 4.0  # the speed 0.01 at t = 6 counts as at rest


def test_a_criterion_that_fails_again_is_no_longer_met():
    w = watch(has_slide=False, far_bank=False)
    assert not w.update(0.0, wave_energy=100.0, runup_m=math.nan)
    assert w.update(1.0, wave_energy=10.0, runup_m=math.nan)  # no slide and no far bank: the energy alone
    w = watch(has_slide=False, far_bank=False)
    w.update(0.0, wave_energy=100.0, runup_m=math.nan)
    w.energy_fraction = 0.05
    assert not w.update(1.0, wave_energy=10.0, runup_m=math.nan)
    assert "wave energy" in w.summary(5.0, 5.0)["stop_reason"] and "t_end_s = 5 s reached" in w.summary(5.0, 5.0)["stop_reason"]


def test_a_slide_that_keeps_moving_or_an_unresolved_runup():
    w = watch()
    for t in range(10):
        assert not w.update(float(t), wave_energy=100.0 if t == 1 else 1.0, runup_m=0.05, slide_speed=3.0,
                            slide_max_speed=4.0, slide_has_entered=True)
    reason = w.summary(10.0, 10.0)["stop_reason"]
    assert "the slide has not come to rest" in reason
    # a run-up under two spacings cannot be seen to peak: over when the waves are (and the slide out of the water)
    assert w.update(10.0, wave_energy=1.0, runup_m=0.05, slide_speed=3.0, slide_max_speed=4.0,
                    slide_in_water=False, slide_has_entered=True)
    # a run that stopped before its end (diverged) says so
    w2 = watch()
    w2.update(0.0, wave_energy=1.0, runup_m=0.0, slide_speed=1.0, slide_max_speed=1.0)
    assert w2.summary(10.0, 3.0)["stop_reason"].startswith("stopped at t = 3 s")


def test_tank_scenes_refuse_answer_known():
    with pytest.raises(SceneError, match="time.stop"):
        load_scene(study_path("dam_break_zhou"), ["time.stop=answer_known"])
    with pytest.raises(SceneError, match="stop_energy_fraction"):
        load_scene(study_path("reservoir_landslide"), ["time.stop_energy_fraction=1.5"])


def test_a_valley_run_stops_when_its_answer_is_known(tmp_path):
    """The beach case without a slide, with criteria met soon after the wave's energy peaks: the run ends at the
    first output where they hold, its files end there, and the written energy shows the criterion was met."""
    scene = load_scene(study_path("solitary_runup_synolakis"),
                       ["resolution.dx_m=0.03", "time.t_end_s=1.0", "output.progress=false", "time.stop=answer_known",
                        "time.stop_energy_fraction=0.98", "time.stop_runup_recede_fraction=0.01"])
    result = run_scene(scene, tmp_path, progress=False, snapshots=False, plots=False)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert result.ok and s["stop"] == "answer_known" and s["answer_known"]
    assert s["simulated_time_s"] < 1.0 - 0.05
    assert s["answer_known_time_s"] == pytest.approx(s["simulated_time_s"])
    diag = pd.read_csv(tmp_path / "diagnostics.csv", comment="#")
    ts = pd.read_csv(tmp_path / "timeseries.csv", comment="#")
    assert ts["time_s"].iloc[-1] == pytest.approx(s["simulated_time_s"])
    energy = diag["wave_energy_J_per_m"].to_numpy()
    assert energy.max() == pytest.approx(s["wave_energy_peak_J_per_m"])
    assert energy[-1] < 0.98 * energy.max()  # the criterion, from the written file
    assert (energy[:-1] >= 0.0).all() and energy.max() > 0.0
    assert s["stop_reason"].startswith(f"answer known at t = {s['simulated_time_s']:.4g} s")


def test_prescribed_slide_has_no_load_table():
    """A prescribed motion reads only the slide's mass: its loads are the body's own, evaluated at the outputs,
    not a table over the path that grows with the resolution."""
    from landsurge.runs.coupling import CoupledLandslide, LoadsTable

    scene = load_scene(study_path("submarine_slide_zhou_teng"), ["resolution.dx_m=0.009", "output.progress=false"])
    model = CoupledLandslide(scene)
    assert not isinstance(model.loads, LoadsTable)
    s = model.dynamics.position_m
    exact = model.body.loads(s)
    assert model.loads(s) == exact
    assert model.dynamics._mass_at(s) == pytest.approx(model.body.mass_kg, rel=0, abs=0)
    computed = load_scene(study_path("wedge_slide"), ["resolution.dx_m=0.05", "output.progress=false"])
    assert isinstance(CoupledLandslide(computed).loads, LoadsTable)


def test_a_runup_that_stays_high_has_passed_once_it_held_as_long_as_it_rose():
    """A film of water left on the bank keeps the contact line near its peak: the run-up has passed its
    maximum when it has stayed under it for as long as it took to rise (here from t = 1, a tenth, to t = 5)."""
    w = watch(has_slide=False)
    runup = [0.0, 0.1, 0.3, 0.6, 0.9, 1.0] + [0.95] * 10
    stops = [w.update(float(t), wave_energy=100.0 if t <= 5 else 1.0, runup_m=r) for t, r in enumerate(runup)]
    assert w.runup_rise_time() == 4.0
    assert stops.index(True) == 9  # 9 - 5 = 4
    assert w.summary(20.0, 9.0)["answer_criteria_met_s"]["runup_receded"] == 9.0


def test_the_report_says_where_the_run_ended_and_whether_its_answer_was_known():
    from landsurge.reports.case import _ended_note, _stop_clause

    known = {"stop": "answer_known", "answer_known": True, "simulated_time_s": 33.95}
    open_ = {"stop": "answer_known", "answer_known": False, "simulated_time_s": 60.0}
    assert _ended_note(known) == ", answer at 34.0 s" and "answer was known" in _stop_clause(known)
    assert _ended_note(open_) == ", answer not known" and "before its answer was known" in _stop_clause(open_)
    assert _ended_note({"stop": "t_end"}) == "" == _stop_clause({})
