"""Empirical impulse-wave screening: the manual's worked examples, analytic limits, the reservoir scene, the CLI.

The manual's printed figures used as oracles are those of Evers et al. (2019), VAW-Mitteilungen 254
(Examples 1 to 3), as recorded by public transcriptions of the manual (the manual itself could not be read
here; see landsurge/screening.py).
"""
import json
import math

import pytest
from click.testing import CliRunner

from conftest import STUDIES
from landsurge.cli import screening_command
from landsurge.landslide.dynamics import energy_line_speed
from landsurge.scenes.loading import load_scene
from landsurge.screening.adapter import screen_scene
from landsurge.screening.equations import (RANGES_2D, ScreeningInputError, ScreeningInputs, impulse_product,
                                           koerner_speed, max_wave_2d, runup_synolakis, screen, synolakis_limit)

G = 9.81
# the manual's Example 1: rockfall of 220 000 m3, 12 m thick, 100 m wide, 1700 kg/m3, 58 m/s, 40 deg, h = 80 m
EXAMPLE_1 = dict(slide_speed_mps=58.0, slide_volume_m3=220_000.0, slide_thickness_m=12.0, slide_width_m=100.0,
                 slide_density_kgm3=1700.0, slope_angle_deg=40.0, water_depth_m=80.0)
# Example 2: icefall of 600 000 m3, 40 m thick, 120 m wide, 500 kg/m3, 32 m/s, 35 deg, h = 100 m
EXAMPLE_2 = dict(slide_speed_mps=32.0, slide_volume_m3=600_000.0, slide_thickness_m=40.0, slide_width_m=120.0,
                 slide_density_kgm3=500.0, slope_angle_deg=35.0, water_depth_m=100.0)
# Example 3, Lake Askja 2014 (2D): 2e10 kg, 35.5 m thick, 550 m wide, 30.1 m/s, 10.4 deg, h = 138 m
ASKJA = dict(slide_speed_mps=30.1, slide_volume_m3=2.0e10 / 1700.0, slide_thickness_m=35.5, slide_width_m=550.0,
             slide_density_kgm3=1700.0, slope_angle_deg=10.4, water_depth_m=138.0)


def run(**kw):
    return screen(ScreeningInputs(**kw))


# ----------------------------------------------------------------------------- worked examples
def test_example_1_impulse_product_and_dimensionless_numbers():
    r = run(**EXAMPLE_1)
    assert abs(r["P"] - 0.64) <= 0.005
    # the manual's Table 5-3: F = 2.07, S = 0.15, D = 1.7, V = 0.34, M = 0.58, B = 1.25
    assert r["F"] == pytest.approx(2.07, abs=0.005)
    assert r["S"] == pytest.approx(0.15, abs=1e-12)
    assert r["D"] == pytest.approx(1.7, abs=1e-12)
    assert r["V"] == pytest.approx(0.34, abs=0.005)
    assert r["M"] == pytest.approx(0.58, abs=0.005)
    assert r["B"] == pytest.approx(1.25, abs=1e-12)
    assert r["inside_validity"] is True


def test_example_1_three_dimensional_generation():
    # the manual prints a_0,c1 = 14.4 m, a_0,t1 = 22.7 m, a_0,c2 = 10.1 m (Eqs. 3.26-3.28)
    d3 = run(**EXAMPLE_1)["3d"]
    assert d3["first_crest_at_impact_zone_m"] == pytest.approx(14.4, abs=0.05)
    assert d3["first_trough_at_impact_zone_m"] == pytest.approx(22.7, abs=0.05)
    assert d3["second_crest_at_impact_zone_m"] == pytest.approx(10.1, abs=0.05)


def test_example_1_impact_speed_over_two_slopes():
    # 100 m of centroid drop at 70 deg, then 150 m at 40 deg, delta = 20 deg: 41.3 m/s, then 58.0 m/s
    v1 = koerner_speed(100.0, 70.0, 20.0)
    assert v1 == pytest.approx(41.3, abs=0.05)
    assert koerner_speed(150.0, 40.0, 20.0, v0_mps=v1) == pytest.approx(58.0, abs=0.05)


def test_example_2_generation_and_propagation():
    r = run(**EXAMPLE_2, distance_m=730.0, angle_deg=0.0)
    assert abs(r["P"] - 0.43) <= 0.005
    d3 = r["3d"]
    assert d3["first_crest_at_impact_zone_m"] == pytest.approx(14.4, abs=0.05)
    assert d3["first_trough_at_impact_zone_m"] == pytest.approx(23.3, abs=0.05)
    assert d3["second_crest_at_impact_zone_m"] == pytest.approx(11.4, abs=0.05)
    assert d3["impact_zone_radius_axis_m"] == pytest.approx(204.0, abs=0.5)
    assert d3["impact_zone_radius_lateral_m"] == pytest.approx(177.0, abs=0.5)
    # section A-B: r = 730 m, gamma = 0, r* = 526 m
    assert d3["r_star_m"] == pytest.approx(526.0, abs=0.5)
    assert d3["first_crest_m"] == pytest.approx(2.8, abs=0.05)
    assert d3["first_trough_m"] == pytest.approx(5.6, abs=0.05)
    assert d3["second_crest_m"] == pytest.approx(7.4, abs=0.05)
    # section A-C: r = 1100 m, gamma = 80 deg, r_0(80) = 178 m, r* = 922 m
    d3 = run(**EXAMPLE_2, distance_m=1100.0, angle_deg=80.0)["3d"]
    assert d3["impact_zone_radius_m"] == pytest.approx(178.0, abs=0.5)
    assert d3["r_star_m"] == pytest.approx(922.0, abs=0.5)
    assert d3["first_crest_m"] == pytest.approx(0.5, abs=0.05)
    assert d3["first_trough_m"] == pytest.approx(0.9, abs=0.05)
    assert d3["second_crest_m"] == pytest.approx(2.2, abs=0.05)


def test_example_2_impact_speed():
    # 110 m of centroid drop at 35 deg, delta = 20 deg: 32.2 m/s
    assert koerner_speed(110.0, 35.0, 20.0) == pytest.approx(32.2, abs=0.05)


def test_example_2_density_outside_its_range():
    # the manual's limitations table for Example 2: D = 0.50 against 0.59-1.72, "No"
    r = run(**EXAMPLE_2)
    assert r["validity"]["D"]["inside"] is False and r["validity"]["3d_D"]["inside"] is False
    assert r["inside_validity"] is False


def test_askja_two_dimensional_maximum():
    # the manual prints F = 0.82, S = 0.26, M = 1.91 and from them P = 0.49, then H_M = 43.3 m at x_M = 531 m
    r = run(**ASKJA)
    assert r["F"] == pytest.approx(0.82, abs=0.005)
    assert r["S"] == pytest.approx(0.26, abs=0.005)
    assert r["M"] == pytest.approx(1.91, abs=0.005)
    assert round(impulse_product(0.82, 0.26, 1.91, 10.4), 2) == 0.49
    assert abs(r["P"] - 0.49) <= 0.01          # unrounded F, S, M: P = 0.485
    printed = max_wave_2d(0.49, 138.0)
    assert printed["H"] == pytest.approx(43.3, abs=0.05)
    assert printed["x"] == pytest.approx(531.0, abs=0.5)
    assert r["wave_height_max_m"] == pytest.approx(43.3, rel=0.01)
    assert r["x_of_max_m"] == pytest.approx(531.0, rel=0.01)
    assert r["validity"]["alpha_deg"]["inside"] is False and r["validity"]["F"]["inside"] is False


# ----------------------------------------------------------------------------- analytic limits
def test_impulse_product_scaling():
    base = run(**EXAMPLE_1)["P"]
    assert run(**{**EXAMPLE_1, "slide_speed_mps": 2 * 58.0})["P"] == pytest.approx(2 * base, rel=1e-12)   # P ~ F
    assert run(**{**EXAMPLE_1, "slide_thickness_m": 4 * 12.0})["P"] == pytest.approx(2 * base, rel=1e-12)  # ~ S^1/2
    assert run(**{**EXAMPLE_1, "slide_volume_m3": 16 * 220_000.0})["P"] == pytest.approx(2 * base, rel=1e-12)  # ~ M^1/4
    # steeper impact, smaller cos(6/7 alpha)^(1/2)
    ratio = run(**{**EXAMPLE_1, "slope_angle_deg": 70.0})["P"] / base
    assert ratio == pytest.approx(math.sqrt(math.cos(math.radians(60.0)) / math.cos(math.radians(240.0 / 7.0))),
                                  rel=1e-12)


def test_maximum_wave_relations():
    r = run(**EXAMPLE_1)
    P, h = r["P"], 80.0
    assert r["wave_height_max_m"] / r["amplitude_max_m"] == pytest.approx(5 / 4, rel=1e-12)
    assert r["x_of_max_m"] == pytest.approx(5.5 * math.sqrt(P) * h, rel=1e-12)
    assert r["period_max_s"] * math.sqrt(G / h) == pytest.approx(9 * math.sqrt(P), rel=1e-12)


def test_at_distance_values_decay_with_distance():
    rows = [run(**EXAMPLE_1, distance_m=x) for x in (400.0, 800.0, 1600.0, 3200.0)]
    H = [r["wave_height_at_distance_m"] for r in rows]
    a = [r["amplitude_at_distance_m"] for r in rows]
    T = [r["period_at_distance_s"] for r in rows]
    assert all(H[i + 1] < H[i] for i in range(3)) and all(a[i + 1] < a[i] for i in range(3))
    assert all(T[i + 1] > T[i] for i in range(3))   # the wave train lengthens
    for r in rows:
        assert r["amplitude_at_distance_m"] / r["wave_height_at_distance_m"] == pytest.approx(0.8, rel=1e-12)
        c = math.sqrt(G * (80.0 + r["amplitude_at_distance_m"]))
        assert r["celerity_at_distance_mps"] == pytest.approx(c, rel=1e-12)
    # H ~ x^(-4/15): doubling the distance scales H by 2^(-4/15)
    assert H[1] / H[0] == pytest.approx(2 ** (-4 / 15), rel=1e-12)
    assert T[1] / T[0] == pytest.approx(2 ** (5 / 16), rel=1e-12)


def test_without_distance_or_far_bank():
    r = run(**EXAMPLE_1)
    for key in ("wave_height_at_distance_m", "amplitude_at_distance_m", "period_at_distance_s",
                "celerity_at_distance_mps", "runup_m", "synolakis_runup_m", "synolakis_non_breaking"):
        assert r[key] is None
    assert r["3d"]["first_crest_m"] is None and r["3d"]["first_trough_m"] is None
    assert r["3d"]["second_crest_m"] is None
    json.dumps(r, allow_nan=False)


def test_synolakis_by_hand():
    # beta = 30 deg: cot = 1.7320508; h = 10 m, a = 1 m: R = 2.831 * 1.316074 * 0.1^1.25 * 10 = 2.0952 m
    assert runup_synolakis(1.0, 10.0, 30.0) == pytest.approx(2.0952, abs=2e-4)
    # non-breaking limit 0.8183 * 1.7320508^(-10/9) = 0.4445
    assert synolakis_limit(30.0) == pytest.approx(0.4445, abs=2e-4)
    # 45 deg: cot = 1, R/h = 2.831 (H/h)^(5/4), limit 0.8183
    assert runup_synolakis(2.0, 10.0, 45.0) == pytest.approx(2.831 * 0.2 ** 1.25 * 10.0, rel=1e-9)
    assert synolakis_limit(45.0) == pytest.approx(0.8183, rel=1e-9)


def test_synolakis_non_breaking_flag():
    small = run(**{**EXAMPLE_1, "slide_speed_mps": 5.0}, distance_m=2000.0, far_bank_angle_deg=45.0)
    assert small["synolakis_non_breaking"] is True
    big = run(**EXAMPLE_1, far_bank_angle_deg=5.0)   # a_M/h = 0.31 on a 5 deg bank: limit 0.0545
    assert big["amplitude_max_m"] / 80.0 > synolakis_limit(5.0)
    assert big["synolakis_non_breaking"] is False
    assert big["runup_basis"].startswith("maximum wave")


def test_runup_uses_wave_at_distance():
    r = run(**EXAMPLE_1, distance_m=800.0, far_bank_angle_deg=30.0)
    H, L = r["wave_height_at_distance_m"], r["wavelength_at_distance_m"]
    assert L == pytest.approx(r["period_at_distance_s"] * r["celerity_at_distance_mps"], rel=1e-12)
    expected = 1.25 * (90 / 30) ** 0.2 * (H / 80) ** 1.25 * (H / L) ** (-0.15) * 80
    assert r["runup_m"] == pytest.approx(expected, rel=1e-12)
    assert r["synolakis_runup_m"] == pytest.approx(runup_synolakis(r["amplitude_at_distance_m"], 80.0, 30.0))


@pytest.mark.parametrize("name, lo, hi", [("F", 0.86, 6.83), ("S", 0.09, 1.64), ("alpha_deg", 30.0, 90.0)])
def test_validity_flags_flip_at_range_ends(name, lo, hi):
    assert RANGES_2D[name] == (lo, hi)
    h = 80.0

    def value_at(v):
        kw = dict(EXAMPLE_1)
        if name == "F":
            kw["slide_speed_mps"] = v * math.sqrt(G * h)
        elif name == "S":
            kw["slide_thickness_m"] = v * h
        else:
            kw["slope_angle_deg"] = v
        return run(**kw)["validity"][name]

    eps = 1e-6
    assert value_at(lo * (1 + eps))["inside"] is True
    assert value_at(lo * (1 - eps))["inside"] is False
    assert value_at(hi * (1 - eps))["inside"] is True
    if name != "alpha_deg":   # alpha cannot exceed 90 deg
        assert value_at(hi * (1 + eps))["inside"] is False
    entry = value_at(lo * (1 - eps))
    assert entry["range"] == [lo, hi]


def test_validity_of_distance_and_inside_flag():
    r = run(**EXAMPLE_1, distance_m=100.0)   # x/h = 1.25 < 2.7 and x < x_M
    assert r["validity"]["X"]["inside"] is False and r["validity"]["x_over_x_M"]["inside"] is False
    assert r["inside_validity"] is False
    assert run(**EXAMPLE_1, distance_m=800.0)["inside_validity"] is True


def test_koerner_limits():
    for alpha in (20.0, 45.0, 80.0):
        # delta = alpha: friction holds the slide
        assert koerner_speed(100.0, alpha, alpha) == pytest.approx(0.0, abs=1e-6)
        # delta > alpha: no motion, not an imaginary speed
        assert koerner_speed(100.0, alpha, alpha + 5.0) == 0.0
        # frictionless: free fall over the vertical drop, whatever the slope
        assert koerner_speed(100.0, alpha, 0.0) == pytest.approx(math.sqrt(2 * G * 100.0), rel=1e-12)
    # an initial speed adds in energy
    assert koerner_speed(50.0, 45.0, 0.0, v0_mps=10.0) == pytest.approx(math.sqrt(100 + 2 * G * 50), rel=1e-12)
    # on a straight slope the energy line is Koerner's relation: dx = dz / tan(alpha)
    dz, a, d = 30.0, 35.0, 15.0
    assert energy_line_speed(dz, dz / math.tan(math.radians(a)), math.tan(math.radians(d))) == pytest.approx(
        koerner_speed(dz, a, d), rel=1e-12)


def test_three_d_inside_impact_zone_and_symmetry():
    r = run(**EXAMPLE_2, distance_m=150.0)   # r < r_0 = 204 m
    assert r["3d"]["inside_impact_zone"] is True and r["3d"]["first_crest_m"] is None
    plus = run(**EXAMPLE_2, distance_m=900.0, angle_deg=40.0)["3d"]
    minus = run(**EXAMPLE_2, distance_m=900.0, angle_deg=-40.0)["3d"]
    axis = run(**EXAMPLE_2, distance_m=900.0, angle_deg=0.0)["3d"]
    assert plus["first_crest_m"] == pytest.approx(minus["first_crest_m"], rel=1e-12)
    assert plus["first_crest_m"] < axis["first_crest_m"]
    far = run(**EXAMPLE_2, distance_m=1500.0)["3d"]
    assert far["first_crest_m"] < axis["first_crest_m"] and far["second_crest_m"] < axis["second_crest_m"]


def test_submerged_slide_amplitude_by_hand():
    # b = 1000 m, T = 50 m, theta = 10 deg, d = 500 m, gamma = 1.85:
    # a0 = g sin(theta) 0.85/2.85 = 0.5081 m/s2, u_t = (g b sin(theta) pi 0.85/2)^(1/2) = 47.69 m/s,
    # s0 = u_t^2/a0 = 4477 m, eta = 4477 (0.0574 - 0.0431 sin10) (0.05) (0.3473)^1.25 (1 - e^-1.87) = 2.520 m
    r = run(slide_speed_mps=0.0, slide_volume_m3=50_000.0, slide_thickness_m=50.0, slide_width_m=1.0,
            slide_density_kgm3=1850.0, slope_angle_deg=10.0, water_depth_m=600.0, slide_length_m=1000.0,
            submergence_m=500.0)
    w = r["submerged_slide"]
    assert w["acceleration_mps2"] == pytest.approx(0.5081, abs=1e-4)
    assert w["terminal_speed_mps"] == pytest.approx(47.69, abs=0.01)
    assert w["amplitude_m"] == pytest.approx(2.520, abs=0.002)
    assert w["inside_validity"] is True
    assert r["validity"]["watts_T_over_b"]["value"] == pytest.approx(0.05)
    steep = run(slide_speed_mps=0.0, slide_volume_m3=50_000.0, slide_thickness_m=50.0, slide_width_m=1.0,
                slide_density_kgm3=1850.0, slope_angle_deg=40.0, water_depth_m=600.0, slide_length_m=1000.0,
                submergence_m=500.0)
    assert steep["validity"]["watts_slope_deg"]["inside"] is False
    # a slide at rest above water makes no 2D wave: all zero, no NaN
    assert r["P"] == 0.0 and r["wave_height_max_m"] == 0.0
    json.dumps(r, allow_nan=False)


def test_bad_input_names_the_field():
    with pytest.raises(ScreeningInputError) as err:
        run(**{**EXAMPLE_1, "water_depth_m": -5.0})
    assert err.value.field == "water_depth_m" and "> 0" in str(err.value)
    with pytest.raises(ScreeningInputError) as err:
        run(**{**EXAMPLE_1, "slope_angle_deg": 95.0})
    assert err.value.field == "slope_angle_deg" and "90" in str(err.value)


# ----------------------------------------------------------------------------- the reservoir scene
def profile_angle_at_level(profile, level):
    """Downslope angle of the first profile segment that crosses the water level (from the points)."""
    for (x1, z1), (x2, z2) in zip(profile[:-1], profile[1:]):
        if z1 > level >= z2:
            return math.degrees(math.atan2(z1 - z2, x2 - x1)), x1 + (z1 - level) / (z1 - z2) * (x2 - x1)
    raise AssertionError("no crossing")


def test_reservoir_scene_screens():
    scene = load_scene(STUDIES / "reservoir_landslide.yaml")
    r = screen_scene(scene)
    json.dumps(r, allow_nan=False)
    for key in ("F", "S", "M", "P", "wave_height_max_m", "amplitude_max_m", "x_of_max_m", "period_max_s",
                "wave_height_at_distance_m", "amplitude_at_distance_m", "period_at_distance_s",
                "celerity_at_distance_mps", "runup_m", "synolakis_runup_m", "impact_speed_mps"):
        assert isinstance(r[key], float) and math.isfinite(r[key]) and r[key] > 0.0, key
    inp = r["inputs"]
    assert inp["water_depth_m"] == pytest.approx(50.0)
    assert inp["slide_thickness_m"] == pytest.approx(10.0)
    assert inp["slide_volume_m3"] == pytest.approx(400.0)
    assert inp["slide_width_m"] == 1.0
    profile = [tuple(p) for p in scene.valley.profile_m]
    alpha, x_wl = profile_angle_at_level(profile, 50.0)
    assert alpha == pytest.approx(20.0, abs=0.01)
    assert inp["slope_angle_deg"] == pytest.approx(alpha, abs=0.01)
    # far bank: from its toe (164.42, 0) to its crest (411.93, 100), the slope at the water line
    assert inp["far_bank_angle_deg"] == pytest.approx(math.degrees(math.atan(100.0 / (411.93 - 164.42))), abs=1e-6)
    assert inp["distance_m"] == pytest.approx(164.42 - x_wl, abs=0.05)
    assert isinstance(r["distance_basis"], str) and "toe" in r["distance_basis"]
    # impact speed: the start centroid of the 40 x 10 m block on the straight 20 deg bank, dropped to z = 50 m
    s_mid = scene.slide.start_s_m + 20.0
    t = math.radians(20.0)
    z_start = 72.0 - s_mid * math.sin(t) + 5.0 * math.cos(t)
    d = r["derivation"]
    assert d["centroid_drop_m"] == pytest.approx(z_start - 50.0, abs=1e-3)
    assert r["impact_speed_mps"] == pytest.approx(
        math.sqrt(2 * G * (d["centroid_drop_m"] - math.tan(math.radians(12.0)) * d["centroid_run_m"])), rel=1e-9)
    # the centroid path is at least as steep as the bank: faster than the straight-slope value, slower than free fall
    v_straight = math.sqrt(2 * G * (z_start - 50.0) * (1 - math.tan(math.radians(12.0)) / math.tan(t)))
    assert v_straight <= r["impact_speed_mps"] < math.sqrt(2 * G * (z_start - 50.0))
    assert r["impact_speed_mps"] > d["impact_speed_front_entry_mps"] > 0.0
    assert r["F"] == pytest.approx(r["impact_speed_mps"] / math.sqrt(G * 50.0))
    # a 20 deg bank and rock density are outside the manual's experiments, and say so
    assert r["validity"]["alpha_deg"]["inside"] is False and r["inside_validity"] is False


# ----------------------------------------------------------------------------- command line
FLAGS_1 = ["--slide-speed-mps", "58", "--slide-volume-m3", "220000", "--slide-thickness-m", "12",
           "--slide-width-m", "100", "--slide-density-kgm3", "1700", "--slope-angle-deg", "40",
           "--water-depth-m", "80"]


def test_cli_json_keys():
    res = CliRunner().invoke(screening_command, FLAGS_1 + ["--distance-m", "800", "--far-bank-angle-deg", "30",
                                                           "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    for key in ("F", "S", "M", "P", "alpha_deg", "wave_height_max_m", "amplitude_max_m", "x_of_max_m",
                "period_max_s", "wave_height_at_distance_m", "amplitude_at_distance_m", "period_at_distance_s",
                "celerity_at_distance_mps", "runup_m", "synolakis_runup_m", "synolakis_non_breaking", "3d",
                "validity", "inside_validity", "inputs", "references"):
        assert key in out, key
    for key in ("first_crest_m", "first_trough_m", "second_crest_m"):
        assert isinstance(out["3d"][key], float)
    assert abs(out["P"] - 0.64) <= 0.005


def test_cli_table():
    res = CliRunner().invoke(screening_command, FLAGS_1[:1] + ["700"] + FLAGS_1[2:])   # F = 25 > 6.83
    assert res.exit_code == 0, res.output
    assert "OUTSIDE validity range (F = 25 > 6.83)" in res.output
    assert "inside validity range" in res.output and " m " in res.output


def test_cli_missing_flags():
    res = CliRunner().invoke(screening_command, ["--slide-speed-mps", "58", "--water-depth-m", "80"])
    assert res.exit_code == 2
    for name in ("--slide-volume-m3", "--slide-thickness-m", "--slide-width-m", "--slide-density-kgm3",
                 "--slope-angle-deg"):
        assert name in res.output
    assert "--water-depth-m" not in res.output.split("required:")[1]


def test_cli_bad_value_names_flag():
    args = list(FLAGS_1)
    args[args.index("--water-depth-m") + 1] = "-80"
    res = CliRunner().invoke(screening_command, args)
    assert res.exit_code == 2 and "--water-depth-m" in res.output and "> 0" in res.output
    args = list(FLAGS_1)
    args[args.index("--slope-angle-deg") + 1] = "120"
    res = CliRunner().invoke(screening_command, args)
    assert res.exit_code == 2 and "--slope-angle-deg" in res.output and "90" in res.output


def test_cli_scene_and_override(tmp_path):
    scene = str(STUDIES / "reservoir_landslide.yaml")
    res = CliRunner().invoke(screening_command, [scene, "--json"])
    assert res.exit_code == 0, res.output
    base = json.loads(res.output)
    res = CliRunner().invoke(screening_command, [scene, "--slide-speed-mps", "20", "--json"])
    over = json.loads(res.output)
    assert over["inputs"]["slide_speed_mps"] == 20.0 and over["impact_speed_mps"] == 20.0
    assert over["P"] == pytest.approx(base["P"] * 20.0 / base["impact_speed_mps"], rel=1e-9)
    assert over["inputs"]["water_depth_m"] == base["inputs"]["water_depth_m"]
    res = CliRunner().invoke(screening_command, [str(tmp_path / "missing.yaml")])
    assert res.exit_code == 2 and "scene file not found" in res.output


def test_the_heller_range_study_lies_inside_every_2d_validity_range():
    """studies/granular_slide_heller_range.yaml is the scene where SPH is compared with the screening inside
    the screening's own ranges (issue 22, part 3): F, S, M, P, alpha, D and V all inside Heller et al.'s 2D
    ranges, the gauge G2 at the screening's x_M."""
    from landsurge.scenes.loading import load_scene
    from landsurge.screening.adapter import screen_scene
    from landsurge.screening.equations import INSIDE_VALIDITY_KEYS
    from landsurge.workflows.validate import study_path
    from landsurge.workflows.wave_validation import HELLER_RANGE

    scene = load_scene(study_path(HELLER_RANGE))
    out = screen_scene(scene)
    assert out["inside_validity"] is True
    assert all(out["validity"][k]["inside"] for k in INSIDE_VALIDITY_KEYS)
    impact_x = out["derivation"]["impact_point_x_m"]
    g2 = next(g.x_m for g in scene.gauges if g.name == "G2")
    assert g2 - impact_x == pytest.approx(out["x_of_max_m"], abs=0.02)


def test_sph_beside_the_screening_reads_the_run_as_heller_measured(tmp_path):
    """wave_validation.screening_comparison on a run folder made by hand: the screening's values as
    `landsurge screen` gives them (at its own impact speed and at SPH's), SPH's values from summary.json, and the
    maximum from x/h = 2.7 on read from envelope.csv (a higher crest in the impact zone before it left out)."""
    import json

    import numpy as np
    import pandas as pd

    from landsurge.scenes.loading import load_scene
    from landsurge.screening.adapter import screen_scene
    from landsurge.workflows.validate import study_path
    from landsurge.workflows.wave_validation import HELLER_RANGE, HELLER_X_MIN, screening_comparison

    scene = load_scene(study_path(HELLER_RANGE))
    (tmp_path / "scene.json").write_text(json.dumps(scene.model_dump(mode="json")))
    (tmp_path / "summary.json").write_text(json.dumps({
        "impact_speed_mps": 2.5, "max_wave_amplitude_m": 0.5, "max_wave_height_m": 0.45,
        "x_of_max_wave_amplitude_m": 2.0, "max_runup_m": 0.7}))
    own = screen_scene(scene)
    impact = own["derivation"]["impact_point_x_m"]
    x = np.arange(0.0, 8.6, 0.01)
    z = np.where(x < impact + HELLER_X_MIN * 0.4, 0.5, 0.2 + 0.01 * (x - 3.0))   # rising to the toe at 5 m
    pd.DataFrame({"x_m": x, "max_elevation_m": z, "time_of_max_s": 1.0}).to_csv(tmp_path / "envelope.csv", index=False)
    table = screening_comparison(tmp_path).set_index("quantity")
    assert table.loc["maximum wave amplitude a_M [m]", "screening"] == pytest.approx(own["amplitude_max_m"])
    assert table.loc["maximum wave amplitude a_M [m]", "sph"] == 0.5
    assert table.loc["slide impact speed Vs [m/s]", "screening"] == pytest.approx(own["impact_speed_mps"])
    slower = table.loc["maximum wave amplitude a_M [m]", "screening_at_sph_impact_speed"]
    assert slower < own["amplitude_max_m"]   # 2.5 m/s is below the energy line's speed
    far = table.loc[f"maximum wave amplitude from x/h = {HELLER_X_MIN} on [m]"]
    assert far["sph"] == pytest.approx(0.2 + 0.01 * 2.0, abs=1e-3)   # at the toe, x = 5 m
    assert table.loc["its distance from the impact [m]", "sph"] == pytest.approx(5.0 - impact, abs=0.011)
