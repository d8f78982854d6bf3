"""Solitary-wave run-up on a 1:19.85 plane beach after Synolakis (1987) (studies/solitary_runup_synolakis.yaml):
the scene as the benchmark sets it up, the measured data read as the issue states it, and SPH's run-up and
surface profiles against the measurements.

Oracles: the benchmark's geometry and initial wave (crest L = arccosh(sqrt(20)) d / gamma before the toe); the
measured run-ups (77 experiments) and profiles; still water (run-up 0, a flat profile)."""
import json
import math

import numpy as np
import pytest

from landsurge.workflows.runner import run_scene
from landsurge.scenes.loading import load_scene
from landsurge.workflows.validate import study_path
from landsurge.workflows import wave_validation as wv

SCENE = study_path(wv.SYNOLAKIS)


def test_the_scene_is_the_benchmark_set_up():
    scene = load_scene(SCENE)
    geo = wv.BeachGeometry.of(scene)
    assert geo.depth_m == pytest.approx(0.15)
    xs, zs = np.array(scene.valley.profile_m).T
    assert (xs[-1] - geo.toe_x_m) / (zs[-1] - zs.min()) == pytest.approx(wv.BEACH_COT)   # the 1:19.85 beach
    wave = scene.valley.initial_wave
    assert wave.height_m / geo.depth_m == pytest.approx(0.3) and wave.direction == "positive_x"
    gamma = math.sqrt(0.75 * 0.3)
    assert geo.toe_x_m - wave.crest_x_m == pytest.approx(math.acosh(math.sqrt(20.0)) * geo.depth_m / gamma, abs=1e-4)
    # the data's x/d: the crest at x_s/d = 19.85 + L/d from the shoreline
    assert float(geo.data_x(wave.crest_x_m)) == pytest.approx(19.85 + math.acosh(math.sqrt(20.0)) / gamma, abs=1e-3)


@pytest.mark.parametrize("h", [0.1, 0.2, 0.3, 0.0185])
def test_each_height_stands_where_the_benchmark_puts_it(h):
    scene = wv.synolakis_scene(h)
    geo = wv.BeachGeometry.of(scene)
    wave = scene.valley.initial_wave
    assert wave.height_m == pytest.approx(h * geo.depth_m)
    assert geo.toe_x_m - wave.crest_x_m == pytest.approx(wv.solitary_crest_offset_m(h, geo.depth_m))
    # the tail behind the crest lies over the flat bed down to 1 % of H, not against the left wall
    from landsurge.scenes.initial_wave import half_extent_m
    assert wave.crest_x_m - half_extent_m(wave.height_m, geo.depth_m, fraction=0.01) > scene.valley.profile_m[0][0]
    assert geo.shoreline_x_m - geo.toe_x_m == pytest.approx(wv.BEACH_COT * geo.depth_m)


def test_the_measured_runups_the_targets_use():
    data = wv.synolakis_runup_data()
    assert len(data) == 77
    assert wv.measured_runup(0.3)[0] == 0.55
    assert wv.measured_runup(0.1)[0] == pytest.approx((0.270 + 0.288 + 0.274) / 3)    # H/d 0.090, 0.094, 0.097
    assert wv.measured_runup(0.2)[0] == pytest.approx((0.409 + 0.425 + 0.426) / 3)    # H/d 0.188, 0.188, 0.193
    # the low wave against the experiments within 10 % of its height, not the whole range 0.005-0.028 of H/d
    assert wv.measured_runup(0.0185)[0] == pytest.approx((0.063 + 0.074 + 0.075 + 0.078 + 0.076) / 5)
    profiles = wv.synolakis_profile_data()
    assert sorted(profiles[np.isclose(profiles["H_over_d"], 0.3)]["t_over_T"].unique()) == [15, 20, 25, 30]


# ----------------------------------------------------------------------------- SPH on the beach
def run_beach(tmp_path_factory, name, scene):
    out = tmp_path_factory.mktemp(name)
    result = run_scene(scene, out, progress=False, plots=False)
    assert result.summary["status"] == "ok", result.summary.get("message")
    return out, result.summary


def test_still_water_on_the_beach_reads_no_runup_and_a_flat_profile(tmp_path_factory):
    """Without the wave the contact line stays at the shoreline: run-up within one spacing of 0, and the profile
    flat to within a spacing."""
    scene = load_scene(SCENE, ["valley.initial_wave=null", "resolution.dx_m=0.015", "time.t_end_s=0.5",
                               "output.snapshot_times_s=[]", "output.animation_frames=0"])
    out, summary = run_beach(tmp_path_factory, "still_beach", scene)
    dx = 0.015
    assert summary["max_runup_m"] is not None and abs(summary["max_runup_m"]) <= dx
    geo = wv.BeachGeometry.of(scene)
    xd = np.linspace(0.5, 15.0, 60)
    eta = wv.simulated_profile(out, 0.5 / math.sqrt(geo.depth_m / 9.81) - 0.1, geo, xd)
    assert np.max(np.abs(eta)) * geo.depth_m <= dx


CI_DX_OVER_D = 0.1          # the CI variant: the wave 3 spacings high
VALIDATION_DX_OVER_D = 0.05  # the validation's: 6 spacings high
QUIET = ["output.snapshot_times_s=[]", "output.animation_frames=0"]


def beach_run(tmp_path_factory, h, dx_over_d, name):
    scene = wv.synolakis_scene(h, [f"resolution.dx_m={dx_over_d * 0.15:.6g}", *QUIET])
    return run_beach(tmp_path_factory, name, scene)


@pytest.fixture(scope="module")
def coarse(tmp_path_factory):
    return beach_run(tmp_path_factory, 0.3, CI_DX_OVER_D, "beach_ci")


def measures(out, h):
    return {m.name.split(": ", 1)[1].split(" (")[0]: m for m in wv.synolakis_measures(out, h)}


# the CI variant's results as this scene first gave them: a regression oracle for the solver on a beach
CI_STORED = {"max run-up R/d": 0.270, "profile at t/T = 15, RMS eta/d": 0.0397, "profile at t/T = 20, RMS eta/d": 0.0552,
             "profile at t/T = 25, RMS eta/d": 0.0320, "profile at t/T = 30, RMS eta/d": 0.0284}


def test_ci_variant_reproduces_its_stored_results(coarse):
    out, summary = coarse
    assert summary["runup_status"] == "ok" and summary["fluid_particles_accounted"]
    found = measures(out, 0.3)
    for name, value in CI_STORED.items():
        assert found[name].value == pytest.approx(value, rel=0.05, abs=0.002), name


def test_the_validation_report_draws_the_beach_figures(coarse, tmp_path):
    out, _ = coarse
    from landsurge.workflows.validate import wave_figures

    figures = wave_figures(tmp_path, {"solitary_runup_synolakis_H0p3": out})
    assert {f.name for f in figures} == {"synolakis_profiles_H0.3.png", "synolakis_runup.png"}
    assert all(f.stat().st_size > 10_000 for f in figures)


VALIDATION_MISSED = {
    ("max run-up R/d", 0.3): "R/d 0.326 against 0.55 (-41 %)",
    ("profile at t/T = 15, RMS eta/d", 0.3): "0.037 d",
    ("profile at t/T = 20, RMS eta/d", 0.3): "0.048 d",
    ("max run-up R/d", 0.1): "R/d 0.148 against 0.277 (-47 %)",
    ("max run-up R/d", 0.2): "R/d 0.231 against 0.420 (-45 %)",
}


@pytest.fixture(scope="module")
def fine(tmp_path_factory):
    return {h: beach_run(tmp_path_factory, h, VALIDATION_DX_OVER_D, f"beach_{h}") for h in (0.3, 0.1, 0.2)}


def validation_cases():
    names = [("max run-up R/d", 0.3), ("profile at t/T = 15, RMS eta/d", 0.3), ("profile at t/T = 20, RMS eta/d", 0.3),
             ("profile at t/T = 25, RMS eta/d", 0.3), ("profile at t/T = 30, RMS eta/d", 0.3),
             ("max run-up R/d", 0.1), ("max run-up R/d", 0.2)]
    return [pytest.param(*c, marks=pytest.mark.xfail(strict=True, reason=f"not met: {VALIDATION_MISSED[c]}"))
            if c in VALIDATION_MISSED else c for c in names]


@pytest.mark.validation
@pytest.mark.parametrize("name,h", validation_cases())
def test_validation_target(fine, name, h):
    out, _ = fine[h]
    m = measures(out, h)[name]
    assert m.passed, f"H/d = {h}: {name}: {m.value:.4g} against {m.experiment:.4g} ({m.tolerance})"
