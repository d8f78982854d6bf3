"""The absorbing end of a valley: the far part is not modelled (fewer particles), a damping zone absorbs the
wave before the end wall, and the results say that the far bank was not modelled.

Oracle: the wedge's wave in a 12 m channel (no reflection reaches the gauges within the run) against the same
channel cut at x = 6 m, once with the damping zone and once with a bare end wall (a negligible damping rate).
The gauge records after the reflection from x = 6 m has come back (t > 1.5 s) must differ from the long
channel's by clearly less with the damping zone than with the bare wall.  Measured at dx = 0.1 m: late RMS
differences 0.0151 / 0.0128 m (gauges at 2.5 / 3.0 m) with damping, 0.0270 / 0.0264 m with the bare wall,
and 0.0077 / 0.0031 m between the long channel and one cut at 11 m (the floor: runs with different particle
sets diverge in the splash)."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml

from landsurge.runner import run_scene
from landsurge.scene import SceneError, scene_from_dict
from landsurge.validate import study_path


def _scene(end=None, **valley):
    d = yaml.safe_load(study_path("wedge_slide").read_text())
    d["valley"]["profile_m"] = [[0.0, 1.6], [1.6, 0.0], [12.0, 0.0], [14.0, 1.4]]
    d["valley"].update(valley)
    d["resolution"] = {"dx_m": 0.1}
    d["time"] = {"t_end_s": 3.5, "output_interval_s": 0.01}
    d["gauges"] = [{"name": "G1", "x_m": 2.5}, {"name": "G2", "x_m": 3.0}]
    d["output"] = {"snapshot_times_s": [], "animation_frames": 0, "progress": False}
    if end is not None:
        d["valley"]["absorbing_end"] = end
    return scene_from_dict(d, "channel")


def _channel_cases(root, **valley):
    """The long channel, and the channel cut at 6 m with a damping zone, a bare wall and the piston."""
    cases = {"long": None, "absorbing": {"x_m": 6.0, "damping_length_m": 2.5},
             "wall": {"x_m": 6.0, "damping_length_m": 2.5, "damping_rate_per_s": 1e-6},
             "piston": {"x_m": 6.0, "damping_length_m": 2.5, "active": True}}
    out = {}
    for name, end in cases.items():
        result = run_scene(_scene(end, **valley), root / name, progress=False, plots=False)
        out[name] = (result.summary, pd.read_csv(root / name / "timeseries.csv"))
    return out


@pytest.fixture(scope="module")
def channel_runs(tmp_path_factory):
    return _channel_cases(tmp_path_factory.mktemp("absorb"))


def _late_rms(a, b, t, after=1.5):
    n = min(len(a), len(b))
    late = t[:n] > after
    return float(np.sqrt(np.nanmean((a[:n][late] - b[:n][late]) ** 2)))


def _late_errors(runs, gauge, cases=("piston", "absorbing", "wall")):
    """Late RMS difference of each case's record at ``gauge`` from the long channel's."""
    ref = runs["long"][1]
    t = ref["time_s"].to_numpy()
    return [_late_rms(runs[c][1][gauge].to_numpy(), ref[gauge].to_numpy(), t) for c in cases]


def test_damping_zone_absorbs_the_reflection(channel_runs):
    for gauge in ("G1_m", "G2_m"):
        damped, wall = _late_errors(channel_runs, gauge, ("absorbing", "wall"))
        assert damped < 0.7 * wall, (gauge, damped, wall)


def test_absorbing_piston_takes_out_the_reflection(channel_runs):
    """The end wall moving with the long-wave velocity of the water against it, u = eta sqrt(g/d) (active
    absorption), with no damping zone: measured late RMS differences from the long channel 0.0042 / 0.0036 m,
    against 0.0162 / 0.0133 m with the damping zone and 0.0278 / 0.0251 m with the bare wall (dx = 0.1 m)."""
    for gauge in ("G1_m", "G2_m"):
        piston, damped, wall = _late_errors(channel_runs, gauge)
        assert piston < 0.35 * wall and piston < 0.5 * damped, (gauge, piston, damped, wall)
    s = channel_runs["piston"][0]
    assert s["status"] == "ok" and s["absorbing_end_active"] is True and s["piston_held_steps"] == 0
    assert s["fluid_particles_inside_slide"] == 0 and s["fluid_particles_below_ground"] == 0
    assert s["fluid_particles_removed"] == 0 and s["max_runup_m"] is None
    # the wave pushed the piston out (measured 0.118 m) and it came back once the wave had passed (6.005 m)
    assert 0.05 < s["piston_travel_out_m"] < 0.3 and s["piston_travel_in_m"] <= 0.0
    assert abs(s["piston_final_x_m"] - 6.0) < 0.05
    assert channel_runs["absorbing"][0]["absorbing_end_active"] is False


DEEP_PROFILE = [[0.0, 1.6], [2.6, -1.0], [12.0, -1.0], [14.0, 1.4]]  # the same channel with 2 m of water


@pytest.fixture(scope="module")
def deep_channel_runs(tmp_path_factory):
    return _channel_cases(tmp_path_factory.mktemp("absorb_deep"), profile_m=DEEP_PROFILE)


def test_absorbing_piston_takes_out_shorter_waves(deep_channel_runs):
    """The same wedge in 2 m of water: its waves are short for the depth (the long channel's record at
    x = 5.5 m, in front of the cut, has its spectral energy at a mean kh of 1.6, a third of it beyond kh = 2,
    against 0.8 in 1 m of water), where the long-wave velocity u = eta sqrt(g/d) the piston moves with is too
    fast: the depth-averaged velocity of a linear wave is eta c/d, and c0/c = sqrt(kh/tanh kh) = 1.3 at kh = 1.6.  Measured late RMS differences from the long channel (dx = 0.1 m, gauges at
    2.5 / 3.0 m): piston 0.0086 / 0.0084 m, damping zone 0.0238 / 0.0218 m, bare wall 0.0358 / 0.0299 m, so it
    still takes out three quarters of the bare wall's reflection (in 1 m of water: 85 %).  At dx = 0.05 m (not
    run here: 5 minutes) it takes out less, 0.0188 / 0.0150 m against 0.0350 / 0.0207 and 0.0468 / 0.0273 m
    (ratios to the bare wall 0.40 / 0.55, above this test's 0.35; still below the damping zone's)."""
    for gauge in ("G1_m", "G2_m"):
        piston, damped, wall = _late_errors(deep_channel_runs, gauge)
        assert piston < 0.35 * wall and piston < 0.5 * damped, (gauge, piston, damped, wall)
    for s, _ in deep_channel_runs.values():
        assert s["status"] == "ok" and s["fluid_particles_removed"] == 0
        assert s["fluid_particles_inside_slide"] == 0 and s["fluid_particles_below_ground"] == 0
    assert deep_channel_runs["piston"][0]["piston_held_steps"] == 0


def test_absorbing_piston_leaves_still_water_still(tmp_path):
    """Still water against the piston for 10 s: it follows the water's settling by 0.025 m in (measured) and
    the water stays still (max speed at the end 0.0038 m/s, the gauge within 4.3 mm)."""
    d = yaml.safe_load(study_path("wedge_slide").read_text())
    d.pop("slide")
    d["valley"]["profile_m"] = [[0.0, 1.6], [1.6, 0.0], [12.0, 0.0], [14.0, 1.4]]
    d["valley"]["absorbing_end"] = {"x_m": 6.0, "damping_length_m": 2.5, "active": True}
    d["resolution"] = {"dx_m": 0.1}
    d["time"] = {"t_end_s": 10.0, "output_interval_s": 0.1}
    d["gauges"] = [{"name": "G1", "x_m": 2.5}]
    d["output"] = {"snapshot_times_s": [], "animation_frames": 0, "progress": False}
    scene = scene_from_dict(d, "still")
    s = run_scene(scene, tmp_path / "still", progress=False, plots=False).summary
    assert s["status"] == "ok" and s["piston_held_steps"] == 0
    assert s["final_max_speed_mps"] < 0.01 * np.sqrt(9.81 * scene.water_depth_m)
    assert -0.05 < s["piston_travel_in_m"] <= 0.0 and 0.0 <= s["piston_travel_out_m"] < 0.01
    eta = pd.read_csv(tmp_path / "still" / "timeseries.csv")["G1_m"].to_numpy()
    assert np.nanmax(np.abs(eta)) < 0.01


def test_cut_valley_is_cheaper_and_says_the_far_bank_is_not_modelled(channel_runs):
    long_s = channel_runs["long"][0]
    cut_s = channel_runs["absorbing"][0]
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


def test_absorbing_end_refusals():
    with pytest.raises(SceneError, match=r"gauges.1.x_m: 3 m lies in or beyond the damping zone"):
        _scene({"x_m": 5.0, "damping_length_m": 2.5})
    with pytest.raises(SceneError, match=r"damping_length_m: 0.5 m is under 10 particle spacings"):
        _scene({"x_m": 6.0, "damping_length_m": 0.5})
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
