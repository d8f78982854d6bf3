"""The absorbing end of a valley: the far part is not modelled (fewer particles), a damping zone absorbs the
wave before the end wall, and the results say that the far bank was not modelled.

Oracle: the wedge's wave in a 12 m channel (no reflection reaches the gauges within the run) against the same
channel cut at x = 6 m, once with the damping zone and once with a bare end wall (a negligible damping rate).
The gauge records after the reflection from x = 6 m has come back (t > 1.5 s) must differ from the long
channel's by clearly less with the damping zone than with the bare wall.  Measured at dx = 0.1 m: late RMS
differences 0.0151 / 0.0128 m (gauges at 2.5 / 3.0 m) with damping, 0.0270 / 0.0264 m with the bare wall,
and 0.0077 / 0.0031 m between the long channel and one cut at 11 m (the floor: runs with different particle
sets diverge in the splash).

The SPH runs at the measured settings (dx = 0.1 m channels, the wave packets, the still water for 10 s, the
wavemaker at kd = 0.8 and 1.6) are marked ``validation`` (run with ``pytest -m validation``; unchanged: same
settings, assertions and tolerances).  Each has a CI variant, cheaper by construction (a coarser spacing, a shorter
channel, fewer periods, a lower sound speed or no time stepping at all), asserting what would fail if the feature
were broken, with a tolerance from what was measured at the variant's own settings (stated in its docstring).  The
pure-function tests run in CI as they are."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml

from landsurge.workflows.runner import run_scene
from landsurge.scenes.loading import scene_from_dict
from landsurge.scenes.schema import SceneError
from landsurge.workflows.validate import study_path


def _scene(end=None, dx=0.1, t_end=3.5, **valley):
    d = yaml.safe_load(study_path("wedge_slide").read_text())
    d["valley"]["profile_m"] = [[0.0, 1.6], [1.6, 0.0], [12.0, 0.0], [14.0, 1.4]]
    d["valley"].update(valley)
    d["resolution"] = {"dx_m": dx}
    d["time"] = {"t_end_s": t_end, "output_interval_s": 0.01}
    d["gauges"] = [{"name": "G1", "x_m": 2.5}, {"name": "G2", "x_m": 3.0}]
    d["output"] = {"snapshot_times_s": [], "animation_frames": 0, "progress": False}
    if end is not None:
        d["valley"]["absorbing_end"] = end
    return scene_from_dict(d, "channel")


def _channel_cases(root, dx=0.1, t_end=3.5, cases=("long", "absorbing", "wall", "piston"), **valley):
    """The long channel, and the channel cut at 6 m with a damping zone, a bare wall and the piston (those of
    them named in ``cases``), at spacing dx for t_end seconds."""
    ends = {"long": None, "absorbing": {"x_m": 6.0, "damping_length_m": 2.5},
            "wall": {"x_m": 6.0, "damping_length_m": 2.5, "damping_rate_per_s": 1e-6},
            "piston": {"x_m": 6.0, "damping_length_m": 2.5, "active": True}}
    out = {}
    for name in cases:
        result = run_scene(_scene(ends[name], dx, t_end, **valley), root / name, progress=False, plots=False)
        out[name] = (result.summary, pd.read_csv(root / name / "timeseries.csv"))
    return out


@pytest.fixture(scope="module")
def channel_runs(tmp_path_factory):
    return _channel_cases(tmp_path_factory.mktemp("absorb"))


# The channels' CI spacing: 2.4 particles across the wedge (the scene allows down to 2), 2/3 of the time steps and
# 0.3 of the particle-steps of dx = 0.1 m (four runs of 2,700 steps, 527 and 3 x 210 water particles).
COARSE_DX = 0.15


@pytest.fixture(scope="module")
def channel_runs_coarse(tmp_path_factory):
    return _channel_cases(tmp_path_factory.mktemp("absorb_coarse"), dx=COARSE_DX)


def _late_rms(a, b, t, after=1.5):
    n = min(len(a), len(b))
    late = t[:n] > after
    return float(np.sqrt(np.nanmean((a[:n][late] - b[:n][late]) ** 2)))


def _late_errors(runs, gauge, cases=("piston", "absorbing", "wall")):
    """Late RMS difference of each case's record at ``gauge`` from the long channel's."""
    ref = runs["long"][1]
    t = ref["time_s"].to_numpy()
    return [_late_rms(runs[c][1][gauge].to_numpy(), ref[gauge].to_numpy(), t) for c in cases]


@pytest.mark.validation
def test_damping_zone_absorbs_the_reflection(channel_runs):
    for gauge in ("G1_m", "G2_m"):
        damped, wall = _late_errors(channel_runs, gauge, ("absorbing", "wall"))
        assert damped < 0.7 * wall, (gauge, damped, wall)


def test_damping_zone_absorbs_the_reflection_coarse(channel_runs_coarse):
    """CI variant of test_damping_zone_absorbs_the_reflection: the same channels at dx = 0.15 m.  Measured late
    RMS differences from the long channel (gauges at 2.5 / 3.0 m): damping zone 0.0163 / 0.0155 m, bare wall
    0.0230 / 0.0285 m, i.e. 0.71 / 0.54 of the wall's; asserted below 0.85 of it (a zone that damped nothing would
    be the bare wall, whose damping rate alone differs: a ratio of 1)."""
    for gauge in ("G1_m", "G2_m"):
        damped, wall = _late_errors(channel_runs_coarse, gauge, ("absorbing", "wall"))
        assert damped < 0.85 * wall, (gauge, damped, wall)


@pytest.mark.validation
def test_absorbing_piston_takes_out_the_reflection(channel_runs):
    """The end wall moving with the velocity that cancels the reflection of the water's elevation against it
    (active absorption, the linear-wave gain), with no damping zone: measured late RMS differences from the long
    channel 0.0045 / 0.0036 m, against 0.0162 / 0.0133 m with the damping zone and 0.0278 / 0.0251 m with the
    bare wall (dx = 0.1 m; with the long-wave gain 0.0039 / 0.0031 m: both at the floor of two differing particle
    sets, 0.0077 / 0.0031 m)."""
    for gauge in ("G1_m", "G2_m"):
        piston, damped, wall = _late_errors(channel_runs, gauge)
        assert piston < 0.35 * wall and piston < 0.5 * damped, (gauge, piston, damped, wall)
    # the wave pushed the piston out (measured 0.113 m) and it came back once the wave had passed (6.006 m)
    _check_piston_run(channel_runs, back_within_m=0.05)


def _check_piston_run(runs, back_within_m):
    """The piston run finished clean, without a slide leak, a removed particle or a run-up (no far bank), went
    out 0.05-0.3 m and came back to within ``back_within_m`` of its start at x = 6 m."""
    s = runs["piston"][0]
    assert s["status"] == "ok" and s["absorbing_end_active"] is True and s["piston_held_steps"] == 0
    assert s["fluid_particles_inside_slide"] == 0 and s["fluid_particles_below_ground"] == 0
    assert s["fluid_particles_removed"] == 0 and s["max_runup_m"] is None
    assert 0.05 < s["piston_travel_out_m"] < 0.3 and s["piston_travel_in_m"] <= 0.0
    assert abs(s["piston_final_x_m"] - 6.0) < back_within_m
    assert runs["absorbing"][0]["absorbing_end_active"] is False


def test_absorbing_piston_takes_out_the_reflection_coarse(channel_runs_coarse):
    """CI variant of test_absorbing_piston_takes_out_the_reflection: the same channels at dx = 0.15 m.  Measured
    late RMS differences from the long channel: piston 0.0071 / 0.0083 m, damping zone 0.0163 / 0.0155 m, bare
    wall 0.0230 / 0.0285 m: the piston leaves 0.31 / 0.29 of the wall's and 0.43 / 0.54 of the damping zone's;
    asserted below 0.45 and 0.7 of them.  The piston went out 0.084 m and came back to 0.046 m inside its start
    (asserted: 0.05-0.3 m out, back within 0.08 m of 6 m)."""
    for gauge in ("G1_m", "G2_m"):
        piston, damped, wall = _late_errors(channel_runs_coarse, gauge)
        assert piston < 0.45 * wall and piston < 0.7 * damped, (gauge, piston, damped, wall)
    _check_piston_run(channel_runs_coarse, back_within_m=0.08)


DEEP_PROFILE = [[0.0, 1.6], [2.6, -1.0], [12.0, -1.0], [14.0, 1.4]]  # the same channel with 2 m of water


@pytest.fixture(scope="module")
def deep_channel_runs(tmp_path_factory):
    return _channel_cases(tmp_path_factory.mktemp("absorb_deep"), profile_m=DEEP_PROFILE)


@pytest.fixture(scope="module")
def deep_channel_runs_coarse(tmp_path_factory):
    return _channel_cases(tmp_path_factory.mktemp("absorb_deep_coarse"), dx=COARSE_DX,
                          cases=("long", "wall", "piston"), profile_m=DEEP_PROFILE)


@pytest.mark.validation
def test_absorbing_piston_takes_out_shorter_waves(deep_channel_runs):
    """The same wedge in 2 m of water: its waves are short for the depth (the long channel's record at
    x = 5.5 m, in front of the cut, has its spectral energy at a mean kh of 1.6, a third of it beyond kh = 2,
    against 0.8 in 1 m of water).  Measured late RMS differences from the long channel (dx = 0.1 m, gauges at
    2.5 / 3.0 m): piston 0.0076 / 0.0085 m (with the long-wave gain 0.0086 / 0.0084), damping zone 0.0238 /
    0.0218 m, bare wall 0.0358 / 0.0299 m, so it still takes out three quarters of the bare wall's reflection (in
    1 m of water: 85 %).  The measure's own floor, the long channel against itself with the slide's start moved
    by 1e-6 m, is 0.0025 / 0.0028 m at this spacing.  At dx = 0.05 m (not run here: 5 minutes) the piston gives
    0.0198 / 0.0155 m (long-wave gain 0.0188 / 0.0154), the damping zone 0.0333 / 0.0184 m and the bare wall
    0.0418 / 0.0276 m, but the same perturbation there moves the long channel by 0.0182-0.0233 / 0.0075-0.0150 m
    (the splash where the slide reaches the bed amplifies it): the piston's residual is within that noise, so this
    measure cannot resolve it at that spacing; the wave packet test below measures the piston's reflection."""
    for gauge in ("G1_m", "G2_m"):
        piston, damped, wall = _late_errors(deep_channel_runs, gauge)
        assert piston < 0.35 * wall and piston < 0.5 * damped, (gauge, piston, damped, wall)
    for s, _ in deep_channel_runs.values():
        assert s["status"] == "ok" and s["fluid_particles_removed"] == 0
        assert s["fluid_particles_inside_slide"] == 0 and s["fluid_particles_below_ground"] == 0
    assert deep_channel_runs["piston"][0]["piston_held_steps"] == 0


def test_absorbing_piston_takes_out_shorter_waves_coarse(deep_channel_runs_coarse):
    """CI variant of test_absorbing_piston_takes_out_shorter_waves: the same 2 m deep channels at dx = 0.15 m,
    without the damping zone's run (three runs of 3,800 steps).  Measured late RMS differences from the long
    channel: piston 0.0103 / 0.0108 m, bare wall 0.0320 / 0.0303 m: the piston leaves 0.32 / 0.36 of the wall's;
    asserted below 0.5 of it (the damping zone, run once to measure: 0.0213 / 0.0183 m)."""
    for gauge in ("G1_m", "G2_m"):
        piston, wall = _late_errors(deep_channel_runs_coarse, gauge, ("piston", "wall"))
        assert piston < 0.5 * wall, (gauge, piston, wall)
    for s, _ in deep_channel_runs_coarse.values():
        assert s["status"] == "ok" and s["fluid_particles_removed"] == 0
        assert s["fluid_particles_inside_slide"] == 0 and s["fluid_particles_below_ground"] == 0
    assert deep_channel_runs_coarse["piston"][0]["piston_held_steps"] == 0


def _still_water(root, dx=0.1, t_end=10.0):
    """Still water (no slide) against the piston at 6 m; returns the scene, the summary and the gauge's record."""
    d = yaml.safe_load(study_path("wedge_slide").read_text())
    d.pop("slide")
    d["valley"]["profile_m"] = [[0.0, 1.6], [1.6, 0.0], [12.0, 0.0], [14.0, 1.4]]
    d["valley"]["absorbing_end"] = {"x_m": 6.0, "damping_length_m": 2.5, "active": True}
    d["resolution"] = {"dx_m": dx}
    d["time"] = {"t_end_s": t_end, "output_interval_s": 0.1}
    d["gauges"] = [{"name": "G1", "x_m": 2.5}]
    d["output"] = {"snapshot_times_s": [], "animation_frames": 0, "progress": False}
    scene = scene_from_dict(d, "still")
    s = run_scene(scene, root / "still", progress=False, plots=False).summary
    return scene, s, pd.read_csv(root / "still" / "timeseries.csv")["G1_m"].to_numpy()


@pytest.mark.validation
def test_absorbing_piston_leaves_still_water_still(tmp_path):
    """Still water against the piston for 10 s: it follows the water's settling by 0.025 m in (measured) and
    the water stays still (max speed at the end 0.0038 m/s, the gauge within 4.3 mm)."""
    scene, s, eta = _still_water(tmp_path)
    assert s["status"] == "ok" and s["piston_held_steps"] == 0
    assert s["final_max_speed_mps"] < 0.01 * np.sqrt(9.81 * scene.water_depth_m)
    assert -0.05 < s["piston_travel_in_m"] <= 0.0 and 0.0 <= s["piston_travel_out_m"] < 0.01
    assert np.nanmax(np.abs(eta)) < 0.01


def test_absorbing_piston_leaves_still_water_still_coarse(tmp_path):
    """CI variant of test_absorbing_piston_leaves_still_water_still: the same 10 s at dx = 0.15 m (7,400 steps of
    222 water particles).  Measured: the piston follows the settling 0.034 m in (0.0002 m out, never held), max speed
    at the end 0.0041 m/s, the gauge within 7.0 mm; asserted within the validation run's bounds, which these meet
    with a margin of 1.4 or more: under 0.05 m in, 0.01 m out, 0.031 m/s (1 % of sqrt(g d)), 10 mm.  A piston
    reading its level wrong by half a spacing would drift at sqrt(g / d) x 0.075 m = 0.23 m/s, past the 0.05 m
    bound within a second."""
    scene, s, eta = _still_water(tmp_path, dx=COARSE_DX)
    assert s["status"] == "ok" and s["piston_held_steps"] == 0
    assert s["final_max_speed_mps"] < 0.01 * np.sqrt(9.81 * scene.water_depth_m)
    assert -0.05 < s["piston_travel_in_m"] <= 0.0 and 0.0 <= s["piston_travel_out_m"] < 0.01
    assert np.nanmax(np.abs(eta)) < 0.01


def _check_cut_valley(runs):
    long_s = runs["long"][0]
    cut_s = runs["absorbing"][0]
    for s in (long_s, cut_s):
        assert s["status"] == "ok"
        assert s["fluid_particles_inside_slide"] == 0 and s["fluid_particles_below_ground"] == 0
        assert s["fluid_particles_removed"] == 0
    assert cut_s["n_fluid_particles"] < 0.5 * long_s["n_fluid_particles"]
    assert cut_s["max_runup_m"] is None and cut_s["far_bank_modelled"] is False
    assert cut_s["absorbing_end_x_m"] == 6.0 and cut_s["damping_zone_start_x_m"] == 3.5
    assert long_s["max_runup_m"] is not None
    # the amplitude is measured over open water only, before the damping zone
    assert cut_s["x_of_max_wave_amplitude_m"] < 3.5


@pytest.mark.validation
def test_cut_valley_is_cheaper_and_says_the_far_bank_is_not_modelled(channel_runs):
    _check_cut_valley(channel_runs)


def test_cut_valley_is_cheaper_and_says_the_far_bank_is_not_modelled_coarse(channel_runs_coarse):
    """CI variant: the same checks on the dx = 0.15 m channels (measured: 209 water particles cut against 527 long,
    the largest amplitude at 1.275 m, the long channel's run-up 0.014 m)."""
    _check_cut_valley(channel_runs_coarse)


def test_absorbing_end_refusals():
    with pytest.raises(SceneError, match=r"gauges.1.x_m: 3 m lies in or beyond the damping zone"):
        _scene({"x_m": 5.0, "damping_length_m": 2.5})
    with pytest.raises(SceneError, match=r"damping_length_m: 0.5 m is under 10 particle spacings"):
        _scene({"x_m": 6.0, "damping_length_m": 0.5})
    with pytest.raises(SceneError, match=r"field valley.absorbing_end.piston_gain: must be one of: linear_wave, long_wave "
                                         r"\(got 'fast'\)"):
        _scene({"x_m": 6.0, "damping_length_m": 2.5, "active": True, "piston_gain": "fast"})
    with pytest.raises(SceneError, match=r"the damping zone \[11, 15\] m must lie inside the profile"):
        _scene({"x_m": 15.0, "damping_length_m": 4.0})
    with pytest.raises(SceneError, match="in or beyond the damping zone"):
        d = yaml.safe_load(study_path("wedge_slide").read_text())
        d["valley"]["absorbing_end"] = {"x_m": 2.5, "damping_length_m": 1.5}
        d["gauges"] = []
        scene_from_dict(d, "channel")


def test_absorbing_piston_refuses_shallow_water():
    with pytest.raises(SceneError, match=r"absorbing_end.active: the water at x_m = 13.5 m is 0 m deep; an absorbing "
                                         r"piston needs at least 4 particle spacings"):
        _scene({"x_m": 13.5, "damping_length_m": 2.5, "active": True})


def test_piston_model_profile_runs_on_a_flat_bed_beyond_the_end():
    scene = _scene({"x_m": 6.0, "damping_length_m": 2.5, "active": True})
    r = scene.valley.corner_radius_m  # the closing corner's fillet lies beyond the piston's travel
    assert scene.valley.model_profile_m == [(0.0, 1.6), (1.6, 0.0), (6.0, 0.0), (8.5 + r, 0.0), (8.5 + r, 1.6)]
    assert scene.valley.absorbing_end.damped is False
    assert _scene({"x_m": 6.0, "damping_length_m": 2.5, "active": True, "damping_rate_per_s": 5.0}).valley.absorbing_end.damped


def test_model_profile_is_cut_with_a_vertical_end_wall():
    scene = _scene({"x_m": 6.0, "damping_length_m": 2.5})
    assert scene.valley.model_profile_m == [(0.0, 1.6), (1.6, 0.0), (6.0, 0.0), (6.0, 1.6)]
    assert json.loads(json.dumps(scene.model_dump(mode="json")))["valley"]["profile_m"][-1] == [14.0, 1.4]


# ----------------------------------------------------------------------------- the piston's gain against linear theory
def test_piston_transfer_factor_against_linear_wavemaker_theory():
    """omega / F(kd) relative to sqrt(g/d), with F = H/S = 2 (cosh 2kd - 1) / (sinh 2kd + 2kd) the piston
    wavemaker's height-to-stroke ratio (Dean & Dalrymple 1991, sec. 6.2), computed here from kd directly (the
    function under test gets omega and solves the dispersion relation itself)."""
    from landsurge.sph.absorbers import piston_transfer_factor
    for kd in (0.05, 0.3, 0.8, 1.2, 1.6, 1.8, 2.4, 3.0, 3.9):
        omega_nd = np.sqrt(kd * np.tanh(kd))
        height_per_stroke = 2.0 * (np.cosh(2.0 * kd) - 1.0) / (np.sinh(2.0 * kd) + 2.0 * kd)
        assert piston_transfer_factor(omega_nd) == pytest.approx(omega_nd / height_per_stroke, rel=1e-9), kd
    assert piston_transfer_factor(0.0) == 1.0 and piston_transfer_factor(1e-4) == pytest.approx(1.0, abs=1e-8)
    assert piston_transfer_factor(np.sqrt(1.6 * np.tanh(1.6))) == pytest.approx(0.8309, abs=1e-4)
    # bounded: never faster than the long-wave velocity, never below 0.82 (the minimum, near kd = 1.8)
    factors = [piston_transfer_factor(w) for w in np.linspace(0.0, 50.0, 2001)]
    assert max(factors) == 1.0 and 0.82 < min(factors) < 0.83
    assert piston_transfer_factor(1e9) == 1.0 and piston_transfer_factor(np.inf) == 1.0


def _omega_record(t, eta, band):
    from landsurge.sph.layout import N_SCALARS
    from landsurge.sph.absorbers import piston_wave_omega, reset_piston_wave
    scalars = np.zeros(N_SCALARS)
    reset_piston_wave(scalars)
    return np.array([piston_wave_omega(e, ti, scalars, band, 0.0) for ti, e in zip(t, eta)])


def test_piston_wave_frequency_from_the_extrema():
    t = np.arange(0.0, 20.0, 0.001)
    # a sine of period 2 s arriving at t = 1 s: a quarter period to the first crest, then half periods
    eta = np.where(t > 1.0, 0.05 * np.sin(np.pi * (t - 1.0)), 0.0)
    omega = _omega_record(t, eta, band=0.005)
    assert (omega[t < 1.0] == 0.0).all()  # still water: the long-wave gain
    assert np.allclose(omega[t > 4.0], np.pi, rtol=0.01)  # 2 pi / T
    # before its first extremum a wave is taken as long as it has lasted: pi / (2 x the time since it left the
    # band, at 0.05 sin(pi (t - 1)) = 0.005)
    departure = 1.0 + np.arcsin(0.1) / np.pi
    rising = (t > 1.2) & (t < 1.45)
    assert np.allclose(omega[rising], np.pi / (2.0 * (t[rising] - departure)), rtol=0.01)
    # short waves (period 0.5 s) riding on a long crest (period 16 s) that crosses no zero are found
    eta = 0.2 * np.sin(np.pi * t / 8.0) ** 2 + 0.02 * np.sin(4.0 * np.pi * t)
    omega = _omega_record(t, eta, band=0.005)
    assert np.allclose(omega[(t > 3.0) & (t < 5.0)], 4.0 * np.pi, rtol=0.03)  # measured within 2.1 %
    # noise whose peak-to-peak is under the band makes no departure and no extremum: still water keeps the long-wave
    # gain; the same noise on a wave leaves its frequency
    rng = np.random.default_rng(1)
    noise = rng.uniform(-0.002, 0.002, t.size)
    assert (_omega_record(t, noise, band=0.005) == 0.0).all()
    eta = np.where(t > 1.0, 0.05 * np.sin(np.pi * (t - 1.0)), 0.0) + noise
    assert np.allclose(_omega_record(t, eta, band=0.005)[t > 4.0], np.pi, rtol=0.03)


def _flat_channel(name, x_end, dx, absorbing_end, depth=1.0, solver=None):
    """A coupled model of a flat channel ``depth`` deep without a slide, cut at x_end with ``absorbing_end``
    (its flat bed continues 6 m beyond, then a bank): the packet's and the wavemaker's tank."""
    from landsurge.runs.coupling import CoupledLandslide

    d = yaml.safe_load(study_path("wedge_slide").read_text())
    d.pop("slide")
    d["valley"] = {"profile_m": [[0.0, 1.6], [0.0, 0.0], [x_end + 6.0, 0.0], [x_end + 8.0, 1.4]],
                   "water_level_m": depth, "corner_radius_m": 0.3, "absorbing_end": {"x_m": x_end, **absorbing_end}}
    d["solver"] = solver or {}
    d["resolution"] = {"dx_m": dx}
    d["output"] = {"snapshot_times_s": [], "animation_frames": 0, "progress": False}
    return CoupledLandslide(scene_from_dict(d, name))


def _packet_reflection(piston_gain, kd=1.6, dx=0.1, amplitude=0.04, near_field=True):
    """A linear wave packet (two wavelengths, sin^2 envelope, kd given, in 1 m of water), its particles'
    positions, velocities and pressures from linear theory (Dean & Dalrymple 1991, ch. 3), travels to the
    valley's end and back past a gauge; returns the RMS of the gauge's oscillation (its record less its running
    mean over one period) after the incident packet has passed, i.e. the reflected packet's."""
    import math

    from landsurge.sph import layout as L
    from landsurge.sph.diagnostics import surface_elevation
    from landsurge.sph.layout import S_LIST_VALID
    from landsurge.scenes.tank import hydrostatic_density

    depth, g = 1.0, 9.81
    k = kd / depth
    omega = math.sqrt(g * k * math.tanh(kd))
    wavelength = 2.0 * math.pi / k
    c_group = 0.5 * (1.0 + 2.0 * kd / math.sinh(2.0 * kd)) * omega / k
    x0, x1 = 1.0, 1.0 + 2.0 * wavelength
    x_gauge = x1 + 1.0
    x_end = x_gauge + wavelength + 2.0
    if piston_gain == "wall":
        end = {"damping_length_m": 2.5, "damping_rate_per_s": 1e-6}
    else:
        end = {"damping_length_m": 2.5, "active": True, "piston_gain": piston_gain, "piston_near_field": near_field}
    model = _flat_channel("packet", x_end, dx, end, depth)
    sv = model.solver
    f = sv.fields
    fluid = sv.kind == L.FLUID
    x, y = f[L.F_X, fluid].copy(), f[L.F_Y, fluid].copy()
    envelope = np.sin(np.pi * np.clip((x - x0) / (x1 - x0), 0.0, 1.0)) ** 2
    a = amplitude * envelope
    ch, sh = np.cosh(k * y) / math.sinh(kd), np.sinh(k * y) / math.sinh(kd)
    phase = k * x  # eta = a cos(kx - omega t) at t = 0, travelling towards +x
    f[L.F_X, fluid] = x - a * ch * np.sin(phase)
    f[L.F_Y, fluid] = y + a * sh * np.cos(phase)
    f[L.F_VX, fluid] = a * omega * ch * np.cos(phase)
    f[L.F_VY, fluid] = a * omega * sh * np.sin(phase)
    y_new = f[L.F_Y, fluid]
    # p = rho0 g (d - y + a cosh(ky) / cosh(kd) cos(kx)): the hydrostatic density of that pressure head
    head = depth - y_new + a * np.cosh(k * y_new) / math.cosh(kd) * np.cos(phase)
    f[L.F_RHO, fluid] = hydrostatic_density(head, model.params[L.P_RHO0], model.c0, model.params[L.P_GAMMA], g)
    sv.scalars[S_LIST_VALID] = 0.0
    t_split = 0.5 * ((x_gauge - x0) + (2.0 * x_end - x_gauge - x1)) / c_group  # incident gone, reflection coming
    t_end = (2.0 * x_end - x_gauge - x0) / c_group + 1.0
    interval = 0.02
    times = np.arange(interval, t_end, interval)
    spacing = model.particles.spacing
    eta = []
    for t_out in times:
        sv.advance(t_out)
        top = surface_elevation(sv.fields, sv.kind, x_gauge, 2.0 * spacing)
        eta.append(top + 0.5 * spacing - depth)
    assert sv.status_code == 0  # ran to the end
    eta = np.array(eta)
    n = int(round(2.0 * math.pi / omega / interval))
    oscillation = eta - np.convolve(eta, np.ones(n) / n, mode="same")
    late = times > t_split + 1.0
    late[-n:] = False
    return float(np.sqrt(np.mean(oscillation[late] ** 2)))


@pytest.fixture(scope="module")
def packet_reflections():
    out = {case: _packet_reflection(case) for case in ("wall", "long_wave", "linear_wave")}
    out["linear_wave_as_read"] = _packet_reflection("linear_wave", near_field=False)
    return out


@pytest.mark.validation
def test_piston_reflects_less_with_the_linear_wave_gain(packet_reflections):
    """Oracle: linear theory.  A packet at kd = 1.6 (period 1.65 s, 39 spacings per wavelength): the bare wall
    returns it whole, a piston at the long-wave velocity is 1.20 times too fast for it (a reflection coefficient
    of (1.20 - 1) / (1.20 + 1) = 0.09 in theory from the gain alone), the linear-wave gain omega / F(kd) is right
    for it.  Measured (dx = 0.1 m): reflected RMS 0.00492 m (wall), 0.00098 m (long-wave gain: 0.198 of the
    wall's), 0.00087 m (linear-wave gain, eta as read: 0.177), 0.00076 m (linear-wave gain with the near field
    out, the default: 0.154); at dx = 0.05 m, eta as read, 0.165 and 0.145; a packet at kd = 0.8 (dx = 0.1 m)
    0.108 and 0.084.  The part the gain does not explain is mostly the piston's near field (the evanescent
    modes its uniform motion makes, which the eta it reads includes: next test) and the reading of eta from the
    water's top particle."""
    r = packet_reflections
    assert r["wall"] > 0.004  # the packet arrived and came back
    assert r["linear_wave"] < 0.2 * r["wall"] and r["long_wave"] < 0.25 * r["wall"]
    assert r["linear_wave"] < 0.95 * r["long_wave"], r


@pytest.mark.validation
def test_piston_reflects_less_with_its_near_field_taken_out(packet_reflections):
    """Oracle: linear wavemaker theory.  The piston's uniform motion makes, besides its progressive wave,
    evanescent modes that raise the water at its face by E(kd) times its displacement (absorbers.piston_near_field:
    0.247 at kd = 1.6, against the progressive F = 1.461): read as part of the incident wave, they alone would
    reflect E / F = 0.17 of it.  Taking them out of eta lowers the packet's reflection.  Measured (kd = 1.6): dx =
    0.1 m 0.000869 m as read, 0.000756 m with the near field out (0.177 and 0.154 of the bare wall's), dx =
    0.05 m 0.00122 and 0.00103 m; kd = 0.8, dx = 0.1 m 0.084 and 0.074.  Less than the 0.17 that theory puts on
    it: a piston driven at a prescribed stroke in still water (kd = 1.6) shows the near field's part of eta 2.6
    (dx = 0.1 m) and 1.7 (dx = 0.05 m) times the theory's, in phase with the displacement, while the progressive
    part matches F within 1 %; the excess falls with the spacing (a wall effect on the top particle); why it is not
    corrected: docs/decisions.md, The absorbing piston."""
    r = packet_reflections
    assert r["linear_wave"] < 0.93 * r["linear_wave_as_read"], r


def _driven_piston(piston_gain, near_field=True, kd=1.6, amplitude=0.04, stroke=0.02, offset=0.4, periods=4):
    """A flat channel 1 m deep cut at 6.5 m with the piston (dx = 0.2 m: nothing is time-stepped, only built),
    whose absorber, absorbers.piston_velocity as each time step calls it, is driven directly every 0.002 s: all the
    water raised by eta = a sin(omega t) (omega for kd), the piston's face put at S sin(omega t - pi/2 + offset)
    from its start (its motion lags the displacement's, as the near field's part of eta offsets it:
    test_piston_mean_face_follows_the_oscillation_centre).  Returns the records t, eta, face displacement and the
    velocity the absorber gave the piston, and sqrt(g / d), F's factor omega / F(kd) / sqrt(g / d)
    (absorbers.piston_transfer_factor) and the near field E(kd) (absorbers.piston_near_field) at omega."""
    import math

    from landsurge.sph import layout as L
    from landsurge.sph.absorbers import piston_near_field, piston_transfer_factor, piston_velocity

    depth, g = 1.0, 9.81
    omega = math.sqrt(g * kd / depth * math.tanh(kd))
    end = {"damping_length_m": 2.5, "active": True, "piston_gain": piston_gain, "piston_near_field": near_field}
    model = _flat_channel("driven", 6.5, 0.2, end, depth)
    sv = model.solver
    f, kind, body = sv.fields, sv.kind, sv.body
    fluid = kind == L.FLUID
    piston = (kind == L.WALL) & (body == L.PISTON_BODY)
    y0, x0 = f[L.F_Y, fluid].copy(), f[L.F_X, piston].copy()
    rows = []
    for t in np.arange(0.002, periods * 2.0 * math.pi / omega, 0.002):
        eta = amplitude * math.sin(omega * t)
        shift = stroke * math.sin(omega * t - 0.5 * math.pi + offset)
        f[L.F_Y, fluid] = y0 + eta
        f[L.F_X, piston] = x0 + shift
        piston_velocity(f, kind, body, f.shape[1], model.params, sv.scalars, t)
        rows.append((t, eta, shift, f[L.F_VX, piston].mean()))
    omega_nd = omega * math.sqrt(depth / g)
    return np.array(rows).T, math.sqrt(g / depth), piston_transfer_factor(omega_nd), piston_near_field(omega_nd)


def test_piston_applies_the_linear_wave_gain_and_takes_out_its_near_field():
    """CI variant of the two packet tests above (validation: 15 s of SPH each, four runs): what they measure the
    effect of, checked in the absorber itself with no time stepping.  A coarser packet does not test it: at dx =
    0.15 m (still 24,400 steps a run) eta at the piston never departs from its first value by more than the
    extremum band (a tenth of a spacing), so the piston keeps the long-wave gain throughout, and the long-wave,
    linear-wave and eta-as-read reflections agree to all digits (0.206 of the bare wall's; at dx = 0.2 m 0.335).
    Oracle: G eta for the long-wave gain, G F eta for the linear-wave gain (G = sqrt(g / d), F the transfer factor
    at the driving frequency, kd = 1.6: 0.831), G F (eta + E S sin(...)) with the near field taken out (E = 0.247;
    mean face - face = -S sin(...)), from two periods on (the frequency and the mean face from eta's extrema).
    Measured: each within 3e-5 G a of its own oracle (long-wave 4e-15, linear-wave 3e-6, near field out 2e-5: the
    frequency from the extrema of a record sampled every 0.002 s) and 0.10-0.17 G a from the others'; asserted
    within 0.01 G a of its own and over 0.05 G a from the others'."""
    import math

    period = 2.0 * math.pi / math.sqrt(9.81 * 1.6 * math.tanh(1.6))
    for gain, near_field in (("long_wave", True), ("linear_wave", False), ("linear_wave", True)):
        (t, eta, shift, u), g_long, factor, near = _driven_piston(gain, near_field)
        late = t > 2.0 * period
        expected = {"long": g_long * eta, "linear": g_long * factor * eta,
                    "near field out": g_long * factor * (eta + near * shift)}
        own = "long" if gain == "long_wave" else "near field out" if near_field else "linear"
        off = {k: float(np.max(np.abs(u[late] - e[late]))) / (g_long * 0.04) for k, e in expected.items()}
        assert off[own] < 0.01, (gain, near_field, off)
        assert all(v > 0.05 for k, v in off.items() if k != own), (gain, near_field, off)


def _near_field_reference(kd, modes=400):
    """The piston's evanescent modes at its face, summed from Dean & Dalrymple's coefficients (1991, sec. 6.2):
    phi_n = C_n cos(k_n (z + d)) exp(-k_n x) with C_n = -U 4 sin(k_n d) / (k_n (2 k_n d + sin 2 k_n d)) for a
    paddle velocity U = i omega X, eta = -(1 / g) d phi / dt; the roots of omega^2 = -g k_n tan(k_n d) by
    bisection (scipy's brentq) in each ((n - 1/2) pi, n pi)."""
    import math

    from scipy.optimize import brentq

    w2 = kd * math.tanh(kd)  # omega^2 d / g
    total = 0.0
    for n in range(1, modes + 1):
        y = brentq(lambda y: y * math.tan(y) + w2, (n - 0.5) * math.pi + 1e-12, n * math.pi - 1e-15, xtol=1e-15)
        c_per_velocity = 4.0 * math.sin(y) / (y * (2.0 * y + math.sin(2.0 * y)))  # -C_n k_n... per U d
        # eta_n / X = -(omega^2 d / g) c cos(k_n d): U = i omega X, eta = -(i omega / g) C_n cos(k_n d)
        total += -w2 * c_per_velocity * math.cos(y)
    return total


def test_piston_near_field_against_wavemaker_theory():
    """Oracle: linear wavemaker theory, summed independently (400 modes, scipy's roots, the coefficients' own
    form rather than the engine's tan-substituted one)."""
    import math

    from landsurge.sph.absorbers import piston_near_field
    for kd in (0.1, 0.3, 0.8, 1.2, 1.6, 2.0, 2.4, 3.0, 3.5, 3.99):
        omega_nd = math.sqrt(kd * math.tanh(kd))
        assert piston_near_field(omega_nd) == pytest.approx(_near_field_reference(kd), rel=1e-5), kd
    # in phase with the displacement, 0.026 / 0.247 of it at kd = 0.8 / 1.6, against the progressive wave's
    # F = 0.794 / 1.461: a reflection of 0.033 / 0.17 if the absorber took it for the incident wave
    assert piston_near_field(math.sqrt(0.8 * math.tanh(0.8))) == pytest.approx(0.02611, abs=1e-5)
    assert piston_near_field(math.sqrt(1.6 * math.tanh(1.6))) == pytest.approx(0.24741, abs=1e-5)
    # long waves: none, growing as (kd)^4; held beyond omega^2 d / g = 4 (kd = 4.0) at 1.1758
    small = [piston_near_field(math.sqrt(kd * math.tanh(kd))) for kd in (0.05, 0.1)]
    assert small[1] / small[0] == pytest.approx(16.0, rel=0.02)
    assert piston_near_field(0.0) == 0.0
    assert piston_near_field(2.0) == pytest.approx(1.1758, abs=1e-4)
    assert piston_near_field(5.0) == piston_near_field(2.0) == piston_near_field(np.inf)


def test_piston_mean_face_follows_the_oscillation_centre():
    """A face oscillating about a drifting centre, its phase offset from eta's extrema (as the near field's
    own part of eta offsets them): the mean from the last two extrema cancels the offset, the crest-to-crest
    drift carries it on.  Oracle: the centre the face was built from."""
    from landsurge.sph.layout import N_SCALARS, S_PISTON_EXTREMA
    from landsurge.sph.absorbers import piston_mean_face, piston_wave_omega, reset_piston_wave
    scalars = np.zeros(N_SCALARS)
    reset_piston_wave(scalars)
    t = np.arange(0.0, 12.0, 0.001)
    omega, drift, stroke, offset = np.pi, 0.004, 0.02, 0.4  # rad/s, m/s, m, rad
    eta = np.where(t > 1.0, 0.05 * np.sin(omega * (t - 1.0)), 0.0)
    centre = 6.0 - drift * t
    face = centre + np.where(t > 1.0, stroke * np.sin(omega * (t - 1.0) - 0.5 * np.pi + offset), 0.0)
    means, counts = [], []
    for ti, e, f in zip(t, eta, face):
        piston_wave_omega(e, ti, scalars, 0.005, f)
        means.append(piston_mean_face(scalars, ti))
        counts.append(scalars[S_PISTON_EXTREMA])
    means, counts = np.array(means), np.array(counts)
    ready = counts >= 3
    assert ready[t > 4.0].all()
    err = np.abs(means - centre)[ready]
    assert err.max() < 0.02 * stroke, err.max()  # the offset alone would put it 0.39 x the stroke off
    # one extremum: that extremum's face, off by stroke sin(offset) (and the drift over the band's confirmation lag)
    one = counts == 1
    first = np.argmax(one)
    assert abs(means[first] - centre[first]) == pytest.approx(stroke * np.sin(offset), rel=0.1)


def _piston_wavemaker(kd, dx=0.1, stroke_amplitude=0.02, periods=6, x_end=None, solver=None):
    """The valley's end piston driven at a prescribed sinusoidal stroke X = A sin(omega t) into still water 1 m
    deep (the absorbing gain off, the piston particles' velocity set each 0.002 s, ramped over the first
    period).  Returns, per unit A, the parts of eta at the face (read as the absorber reads it) in phase with the
    piston's velocity and with its displacement, and the wave amplitude a wavelength in front of the face, each
    fitted over the last two periods (the ramped wave front has passed the gauge by then)."""
    import math

    from landsurge.sph import layout as L
    from landsurge.sph.diagnostics import surface_elevation

    depth, g = 1.0, 9.81
    omega = math.sqrt(g * kd / depth * math.tanh(kd))
    period, wavelength = 2.0 * math.pi / omega, 2.0 * math.pi * depth / kd
    if x_end is None:
        x_end = 12.0 + 3.0 * wavelength  # the wave's reflection from the far end does not come back in the run
    model = _flat_channel("wavemaker", x_end, dx, {"damping_length_m": 2.5, "active": True}, depth, solver)
    sv, params, spacing = model.solver, model.params, model.particles.spacing
    params[L.P_PISTON_GAIN] = 0.0  # no absorption: the piston moves as it is told
    x_gauge = x_end - wavelength
    t, h, rows = 0.0, 0.002, []
    while t < periods * period:
        piston = (sv.kind == L.WALL) & (sv.body == L.PISTON_BODY)
        ramp = min(1.0, t / period)
        sv.fields[L.F_VX, piston] = -stroke_amplitude * omega * math.cos(omega * t) * ramp  # into the water: -x
        sv.fields[L.F_VY, piston] = 0.0
        t += h
        sv.advance(t)
        f = sv.fields
        piston = (sv.kind == L.WALL) & (sv.body == L.PISTON_BODY)
        face = f[L.F_X, piston].min() - 0.5 * spacing
        near = (sv.kind == L.FLUID) & (f[L.F_X] <= face) & (f[L.F_X] >= face - 2.0 * spacing)
        rows.append((t, f[L.F_Y, near].max() + 0.5 * spacing - params[L.P_PISTON_LEVEL],
                     surface_elevation(f, sv.kind, x_gauge, 2.0 * spacing) + 0.5 * spacing - depth))
    assert sv.status_code == 0
    tt, eta_face, eta_gauge = np.array(rows).T
    late = tt > (periods - 2) * period
    basis = np.c_[np.ones(late.sum()), np.sin(omega * tt[late]), np.cos(omega * tt[late])]
    _, with_displacement, with_velocity = np.linalg.lstsq(basis, eta_face[late], rcond=None)[0] / stroke_amplitude
    _, gs, gc = np.linalg.lstsq(basis, eta_gauge[late], rcond=None)[0] / stroke_amplitude
    return with_velocity, with_displacement, math.hypot(gs, gc)


@pytest.mark.validation
@pytest.mark.parametrize("kd", [0.8, 1.6])
def test_piston_wavemaker_makes_the_linear_theory_wave(kd):
    """Oracle: linear wavemaker theory (Biesel & Suquet 1951; Dean & Dalrymple 1991, sec. 6.2).  A piston of
    stroke amplitude A makes a progressive wave of amplitude F(kd) A, F = 4 sinh^2 kd / (sinh 2kd + 2kd), in
    phase with its velocity at the face; its near field adds E(kd) A (absorbers.piston_near_field, E > 0: the water
    piles up as it is pushed in) in phase with its displacement.  This tests the moving wall that the slide and
    the piston use against the classic wavemaker result.  Measured (dx = 0.1 m, A = 0.02 m, periods 4-6): the
    part in phase with the velocity 0.782 at kd = 0.8 (F = 0.794, -1.5 %) and 1.484 at kd = 1.6 (F = 1.461,
    +1.5 %).  A wavelength out the wave is smaller, 0.703 and 1.190 (-11 % and -19 %), of the order of what the
    artificial viscosity's damping of amplitude at the rate 2 nu k^2 (Lamb 1932, art. 348), nu = alpha h c0 / 8
    = 0.025 m^2/s here (alpha 0.01, h 0.2 m, c0 99 m/s), takes over the time the wave needs to get there, a
    wavelength at the group velocity: -10 % at kd = 0.8, -28 % at kd = 1.6.  SPH's own wave damping at this
    spacing, not asserted here.
    The displacement part at the face is larger than the theory's E, 0.131 against 0.026 (kd 0.8) and 0.623
    against 0.247 (kd 1.6; 0.413 at dx = 0.05 m): the excess falls with the spacing (the top particle at a
    moving wall), and taking it out in the absorber reflects more (docs/decisions.md, The absorbing piston)."""
    import math

    with_velocity, with_displacement, _ = _piston_wavemaker(kd)
    height_per_stroke = 4.0 * math.sinh(kd) ** 2 / (math.sinh(2.0 * kd) + 2.0 * kd)
    assert with_velocity == pytest.approx(height_per_stroke, rel=0.03)
    assert with_displacement > 0.0


def test_piston_wavemaker_makes_the_linear_theory_wave_short():
    """CI variant of test_piston_wavemaker_makes_the_linear_theory_wave: kd = 1.6 only, dx = 0.1 m, 4 periods
    (fitted over periods 2-4) in a channel cut at 10.5 m instead of 23.8 m, and the sound speed of the paper's rule,
    c0 = sqrt(200 g H) = 44 m/s, instead of the preset's sqrt(1000 g H) = 99 m/s (2.2 times fewer steps; the
    piston moves at 0.1 m/s): 7,300 steps of 1,050 water particles against about 24,600 of 2,400.  The fastest part
    of the ramped start, the long waves at sqrt(g d) = 3.1 m/s, comes back from the far wall to the face after
    6.7 s, after the run's 6.6 s (cut at 7 m, with the preset's c0, it came back within the fit, which read
    1.558).  Measured: the part of eta at the face in phase with the piston's velocity 1.484 (F = 1.461, +1.6 %),
    with its displacement 0.560; asserted within 5 % of F (a wall that did not push the water would give 0) and the
    displacement part positive."""
    import math

    kd = 1.6
    with_velocity, with_displacement, _ = _piston_wavemaker(kd, periods=4, x_end=10.5,
                                                            solver={"eos": {"sound_speed_coefficient": 200.0}})
    height_per_stroke = 4.0 * math.sinh(kd) ** 2 / (math.sinh(2.0 * kd) + 2.0 * kd)
    assert with_velocity == pytest.approx(height_per_stroke, rel=0.05)
    assert with_displacement > 0.0
