"""The submarine slide of Zhou & Teng (2010), Case B (studies/submarine_slide_zhou_teng.yaml): the scene as the
paper sets it up, the measured records read as the issue states them, and SPH's leading waves at g1 and g2
against the measured gauges.

Oracles: the paper's geometry (submergence, slide shape, incline); the measured records' extrema as the issue
lists them (g2 +7.8 mm at 0.95 s, -11.3 mm at 1.30 s, the crest after it; g1 -5.4 mm at 0.70 s); the uniform
deceleration's closed form for the slide's stop; the measured gauge records with stated tolerances."""
import math

import numpy as np
import pandas as pd
import pytest

from landsurge.scenes.slide import make_body, make_path
from landsurge.landslide.prescribed import PrescribedMotion
from landsurge.workflows.runner import run_scene
from landsurge.scenes.loading import load_scene
from landsurge.scenes.schema import SceneError
from landsurge.workflows.validate import study_path
from landsurge.scenes.validation_data import dataset_path
from landsurge.workflows import wave_validation as wv

SCENE = study_path(wv.ZHOU_TENG)


def test_the_scene_places_the_slide_as_the_paper_does():
    scene = load_scene(SCENE)
    body = make_body(scene, make_path(scene))
    # its midpoint's top, h0c = 0.045 m under the still water, on a 15 degree incline
    _, z_top = body.place(0.197, 0.019, scene.slide.start_s_m)
    assert scene.valley.water_level_m - float(z_top) == pytest.approx(0.045, abs=2e-4)
    xs, zs = np.array(scene.valley.profile_m).T
    assert math.degrees(math.atan2(zs[0] - zs[1], xs[1] - xs[0])) == pytest.approx(15.0, abs=1e-3)
    assert np.interp(0.0, xs, zs) == pytest.approx(scene.valley.water_level_m, abs=1e-4)   # shoreline at x = 0
    assert body.length_m == pytest.approx(0.394) and body.shape.thickness_m == pytest.approx(0.019)
    # the truncated cosine b = bm/2 (1 + cos(2 pi x / L0)), bm = 0.019 m, L0 = 0.457 m
    xi = np.linspace(0.0, 0.394, 9)
    assert body.shape.thickness_at(xi) == pytest.approx(
        0.0095 * (1.0 + np.cos(2.0 * np.pi * (xi - 0.197) / 0.457)), abs=3e-5)
    assert {g.name: g.x_m for g in scene.gauges} == {"g1": 0.251, "g2": 0.792}


def test_the_scene_prescribes_the_packaged_measured_motion():
    """The study's motion file is the packaged record, header and all (the study reads it from beside itself)."""
    scene = load_scene(SCENE)
    assert open(scene.slide.prescribed.file).read() == dataset_path("zhou_teng_2010_caseB_slide").read_text()


def test_the_measured_records_read_as_the_issue_states_them():
    exp = wv.zhou_teng_gauges()
    waves = wv.leading_waves(exp["time_s"], exp["g1_m"], exp["g2_m"])
    assert waves["g2_crest"].value_m == pytest.approx(0.0078, abs=1e-4) and waves["g2_crest"].time_s == 0.95
    assert waves["g2_trough"].value_m == pytest.approx(-0.0113, abs=1e-4) and waves["g2_trough"].time_s == 1.30
    # the record's crest after the trough: 7.7 mm at 1.65 s (7.2 mm at 1.60 s, one sample earlier)
    assert waves["g2_second_crest"].value_m == pytest.approx(0.0077, abs=1e-4)
    assert waves["g2_second_crest"].time_s == pytest.approx(1.625, abs=0.03)
    assert waves["g1_trough"].value_m == pytest.approx(-0.0054, abs=1e-4) and waves["g1_trough"].time_s == 0.70


def test_the_overlay_shift_and_rms_find_a_known_shift():
    t = np.arange(0.0, 3.0, 0.01)
    wave = lambda s: 0.01 * np.sin(2.0 * np.pi * (s - 0.5) / 0.7) * np.exp(-((s - 1.2) / 0.4) ** 2)
    assert wv.best_lag_s(t, wave(t + 0.2), t, wave(t)) == pytest.approx(0.2, abs=0.006)
    assert wv.rms_over_height(t, wave(t), t, wave(t)) == pytest.approx(0.0, abs=1e-12)


def test_the_slide_stops_uniformly_after_the_record():
    """stop_duration_s: from the record's end speed v to rest in T at a = -v/T (s grows by v T / 2)."""
    t = np.array([0.0, 0.1, 0.2, 0.3])
    motion = PrescribedMotion(t, 0.5 * 2.0 * t ** 2, stop_duration_s=0.2)
    v = motion.end_speed_mps
    assert v == pytest.approx(0.6, rel=1e-9)
    assert motion.speed_mps(0.4) == pytest.approx(0.3) and motion.acceleration_mps2(0.35) == pytest.approx(-3.0)
    assert motion.position_m(0.4) == pytest.approx(0.09 + 0.06 - 0.5 * 3.0 * 0.01)
    assert motion.final_position_m == pytest.approx(0.09 + 0.5 * 0.6 * 0.2)
    assert motion.speed_mps(0.6) == 0.0 and motion.acceleration_mps2(0.6) == 0.0
    # without a stop the slide halts at the last sample
    assert PrescribedMotion(t, t ** 2).position_m(1.0) == pytest.approx(0.09)


def test_a_motion_file_with_comment_lines_names_its_own_rows(tmp_path):
    path = tmp_path / "motion.csv"
    path.write_text("# a source line\n# another\ntime_s,s_m\n0,0\n\n0.1,0.01\n0.1,0.02\n")
    with pytest.raises(ValueError, match=r"row 7: time 0.1 s \(column 'time_s'\) is not after the previous "
                                         r"sample's 0.1 s \(row 6\)"):
        PrescribedMotion.from_file(path)


def test_a_stop_that_runs_the_slide_off_the_profile_is_refused():
    with pytest.raises(SceneError, match="slide.prescribed.stop_duration_s = 9 s"):
        load_scene(SCENE, ["slide.prescribed.stop_duration_s=9"])


# ----------------------------------------------------------------------------- SPH against the gauges
def run_zt(tmp_path_factory, name, scene):
    out = tmp_path_factory.mktemp(name)
    result = run_scene(scene, out, progress=False, plots=False)
    assert result.summary["status"] == "ok", result.summary.get("message")
    return pd.read_csv(out / "timeseries.csv"), result.summary


CI_DX = 0.0095        # the slide two spacings thick: the CI variant
VALIDATION_DX = 0.005  # 3.8 spacings thick, the waves 1-2 spacings high
CI_OVERRIDES = [f"resolution.dx_m={CI_DX}", "output.snapshot_times_s=[]", "output.animation_frames=0"]


@pytest.fixture(scope="module")
def coarse(tmp_path_factory):
    return run_zt(tmp_path_factory, "zt_ci", load_scene(SCENE, CI_OVERRIDES))


def measures_by_name(frame, tol):
    return {m.name: m for m in wv.zhou_teng_measures(frame, tol=tol)}


# The CI variant's leading waves as this scene first gave them (dx = 9.5 mm): a regression oracle, so that a change
# of the solver or of the slide's coupling that moves them shows here, before the validation run
CI_STORED = {"g2_crest": (0.01307, 0.56), "g2_trough": (-0.01396, 0.99), "g2_second_crest": (0.00403, 1.40),
             "g1_trough": (-0.01155, 0.42)}


def test_ci_variant_reproduces_its_stored_leading_waves(coarse):
    frame, _ = coarse
    waves = wv.leading_waves(frame["time_s"], frame["g1_m"], frame["g2_m"])
    for key, (value, time) in CI_STORED.items():
        assert waves[key] is not None, key
        assert waves[key].value_m == pytest.approx(value, rel=0.03), key
        assert waves[key].time_s == pytest.approx(time, abs=0.02), key


def test_ci_variant_is_shifted_by_one_constant_time_against_both_gauges(coarse):
    """SPH's waves come about a quarter second before the measured ones at both gauges, by the same time within
    0.05 s: a constant shift of the clock, not a celerity error (which would grow from g1 to g2).  Reported by
    `landsurge validate`; the data are not shifted."""
    frame, _ = coarse
    m = measures_by_name(frame, wv.ZT_CI)
    lag1 = m["g1 time shift that best overlays the record [s] (> 0: simulated early)"].value
    lag2 = m["g2 time shift that best overlays the record [s] (> 0: simulated early)"].value
    assert abs(lag1 - lag2) <= 0.05 and 0.15 <= lag1 <= 0.4, (lag1, lag2)


# the CI variant's targets (ZT_CI tolerances), each its own test; those SPH does not meet are strict xfails that
# name the value reached (docs/validation_waves.md, section 1), so a fix that meets one shows
CI_MISSED = {
    "g2 leading crest [mm]": "13.1 mm against 7.8 mm (+68 %)",
    "g2 leading crest time [s]": "0.56 s against 0.95 s: the constant shift",
    "g2 trough time [s]": "0.99 s against 1.30 s: the constant shift",
    "g2 crest after the trough [mm]": "4.0 mm against 7.7 mm (-48 %)",
    "g2 crest after the trough time [s]": "1.40 s against 1.65 s: the constant shift",
    "g1 first trough [mm]": "-11.6 mm against -5.4 mm (+113 %)",
    "g1 first trough time [s]": "0.42 s against 0.70 s: the constant shift",
    "g2 crest-to-trough interval [s]": "0.43 s against 0.35 s",
}
CI_TARGETS = ["g2 leading crest [mm]", "g2 leading crest time [s]", "g2 trough [mm]", "g2 trough time [s]",
              "g2 crest after the trough [mm]", "g2 crest after the trough time [s]", "g1 first trough [mm]",
              "g1 first trough time [s]", "g2 crest-to-trough interval [s]", "g2 trough-to-crest interval [s]"]


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=f"not met: {CI_MISSED[n]}")) if n in CI_MISSED else n
    for n in CI_TARGETS])
def test_ci_variant_target(coarse, name):
    frame, summary = coarse
    m = measures_by_name(frame, wv.ZT_CI)[name]
    assert m.passed, f"{name}: {m.value:.4g} against {m.experiment:.4g} ({m.tolerance})"


def test_ci_variant_runs_healthy(coarse):
    _, summary = coarse
    assert summary["fluid_particles_accounted"]
    assert summary["max_density_error"] <= 0.03, summary["max_density_error"]


# ----------------------------------------------------------------------------- the validation run (-m validation)
VALIDATION_MISSED = {
    "g2 leading crest [mm]": "12.6 mm against 7.8 mm (+63 %)",
    "g2 leading crest time [s]": "0.56 s against 0.95 s: the constant shift",
    "g2 trough [mm]": "-14.7 mm against -11.3 mm (+31 %)",
    "g2 trough time [s]": "1.01 s against 1.30 s: the constant shift",
    "g2 crest after the trough [mm]": "5.8 mm against 7.7 mm (-25 %)",
    "g2 crest after the trough time [s]": "1.38 s against 1.65 s: the constant shift",
    "g1 first trough [mm]": "-9.7 mm against -5.4 mm (+78 %)",
    "g1 first trough time [s]": "0.43 s against 0.70 s: the constant shift",
    "g2 crest-to-trough interval [s]": "0.45 s against 0.35 s",
}


@pytest.fixture(scope="module")
def fine(tmp_path_factory):
    return run_zt(tmp_path_factory, "zt_validation", load_scene(SCENE, [f"resolution.dx_m={VALIDATION_DX}",
                                                                       "output.snapshot_times_s=[]",
                                                                       "output.animation_frames=0"]))


@pytest.mark.validation
@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=f"not met: {VALIDATION_MISSED[n]}"))
    if n in VALIDATION_MISSED else n for n in CI_TARGETS])
def test_validation_target(fine, name):
    frame, _ = fine
    m = measures_by_name(frame, wv.ZT_TARGETS)[name]
    assert m.passed, f"{name}: {m.value:.4g} against {m.experiment:.4g} ({m.tolerance})"


@pytest.mark.validation
@pytest.mark.parametrize("choice", ["depth 0.35 m", "stop in 0.06 s"])
def test_the_first_waves_do_not_depend_on_the_choices_the_paper_leaves_open(coarse, tmp_path_factory, choice):
    """Another still-water depth beyond the incline (0.35 m against 0.30 m) or another stopping time (0.06 s
    against 0.03 s) moves each asserted extremum by less than a quarter of its tolerance: 5 % of the measured
    amplitude (6.25 % at g1), 0.025 s in time (at the CI spacing, where each run costs a minute)."""
    frame, _ = coarse
    scene = (wv.zhou_teng_variant(depth_m=0.35, overrides=CI_OVERRIDES) if choice.startswith("depth")
             else wv.zhou_teng_variant(stop_duration_s=0.06, overrides=CI_OVERRIDES))
    other, _ = run_zt(tmp_path_factory, "zt_choice", scene)
    exp = wv.zhou_teng_gauges()
    ref = wv.leading_waves(exp["time_s"], exp["g1_m"], exp["g2_m"])
    a = wv.leading_waves(frame["time_s"], frame["g1_m"], frame["g2_m"])
    b = wv.leading_waves(other["time_s"], other["g1_m"], other["g2_m"])
    for key in a:
        amp_tol = wv.ZT_TARGETS.g1_amplitude if key.startswith("g1") else wv.ZT_TARGETS.g2_amplitude
        assert abs(b[key].value_m - a[key].value_m) <= 0.25 * amp_tol * abs(ref[key].value_m), key
        assert abs(b[key].time_s - a[key].time_s) <= 0.25 * wv.ZT_TARGETS.time_s + 1e-9, key
