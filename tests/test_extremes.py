"""Stability at the extremes (issue 5): scenes at the edges of what the tool accepts, each run once to its end at
a coarse spacing, or refused before any work with a message naming the field and the limit.

Every finished run is held to the same checks (:func:`check_clean`):

* no NaN or Inf: the summary status is "ok" (the solver stops with a message on the first non-finite value);
* no water in a wall or the slide: ``fluid_particles_inside_slide`` and ``fluid_particles_below_ground`` are 0
  (counted every step, docs/landslides.md);
* every particle accounted for: fluid particles at the end + removed = at the start, and none removed where
  nothing can leave (every scene here keeps its water inside the domain);
* ``max_density_error`` (the largest abs(rho/rho0 - 1) of any fluid particle at any step) <= 0.03, the bound
  the default preset is held to in the validation (docs/validation.md), here for every default-preset run;
* energy: without a slide, ``energy_rise`` = max E(t)/E(0) - 1 <= 0.01 (the validation's bound); with a slide,
  which does work W(t) on the water (``work_on_water_J_per_m`` in slide.csv, sum of -Q_along ds over the steps),
  the water's energy must not grow by more than that work: max_t [E(t) - E(0) - W(t)] <= 0.01 E(0) + 0.1 max W.
  The 1 % is the still-water bound; the 10 % of W is the tolerance of the work itself, computed from the SPH
  force on the slide's dummy particles, whose pressures are extrapolated from the water rather than integrated,
  so the fluid-wall exchange is not exactly conservative.  It is a coarse-resolution error (on the thin-slide
  basin, 1 m of water: 17 % of W at dx = 0.1 m with the slide 2 dx thick, the case below, which
  passes on the 0.01 E(0) term; 0.6 % at dx = 0.05 m; none at 0.033 m; a 0.4 m slide 4.8 % at 0.1 m, none at 0.05 m).

Run with ``LANDSURGE_EXTREMES_RECORD=path.json`` to write every case's figures (docs/accuracy.md, "Stability at the
extremes" quotes them).
"""
import json
import math
import os
import subprocess
import sys
import time
import tracemalloc

import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import STUDIES
from landsurge.scenes import limits
from landsurge.runs.coupling import SLIDE_SPEED_MACH_FACTOR, valley_sound_speed
from landsurge.scenes.slide import make_body, make_path
from landsurge.landslide.path import GroundPath
from landsurge.workflows.runner import run_scene
from landsurge.scenes.loading import load_scene, scene_from_dict
from landsurge.scenes.schema import SceneError

G = 9.81
DENSITY_BOUND = 0.03  # docs/validation.md: the default preset keeps abs(rho/rho0 - 1) <= 3 %
ENERGY_BOUND = 0.01  # docs/validation.md: energy rise <= 1 % without a slide
WORK_TOLERANCE = 0.10  # with a slide: the SPH work on the water is exact to about 10 % (module docstring)
QUIET = {"animation_frames": 0, "progress": False}
RECORDS = {}


# ----------------------------------------------------------------------------- scenes
def lituya(shape="taper", t_end=3.0, dx=8.0):
    """Lituya Bay 1958 (Fritz et al. 2001: 110 m/s into 122 m of water, F = v / sqrt(g h) = 3.2): a 40 degree
    bank into 122 m of water, a 400 m bed and a far bank; a rigid slide 400 m long and 92 m thick (slide
    thickness over depth 0.75, as Fritz's S), 2,700 kg/m^3, its front at the water line at 110 m/s.
    ``taper``: its front face runs down to the base at 30 degrees (a rock mass's front); ``block``: a
    rectangle, whose front face meets the water square on."""
    t40 = math.tan(math.radians(40.0))
    z0 = 400.0
    x1 = z0 / t40
    x2 = x1 + 400.0
    x3 = x2 + 250.0 / t40
    front_s = (z0 - 122.0) / math.sin(math.radians(40.0))
    slide = {"kind": "rigid", "mode": "computed-coupled", "length_m": 400.0, "density_kgm3": 2700.0,
             "friction_angle_deg": 20.0, "start_s_m": round(front_s - 400.0, 3), "initial_speed_mps": 110.0}
    if shape == "taper":
        slide.update(shape="polygon", vertices_m=[[0, 0], [400, 0], [240, 92], [0, 92]])
    else:
        slide.update(shape="rectangle", thickness_m=92.0)
    return {"name": f"lituya_{shape}",
            "valley": {"profile_m": [[0, z0], [round(x1, 2), 0], [round(x2, 2), 0], [round(x3, 2), 250]],
                       "water_level_m": 122.0, "corner_radius_m": 100.0},
            "slide": slide, "resolution": {"dx_m": dx}, "time": {"t_end_s": t_end, "output_interval_s": 0.05},
            "output": QUIET}


def cliff():
    """A vertical cliff 60 m high (profile points 1 and 2 at x = 0) into 20 m of water, a 10 m fillet at its
    foot: a rigid block 12 m x 6 m falls 20 m freely, then enters the water vertically and turns onto the bed."""
    return {"name": "cliff", "valley": {"profile_m": [[0, 60], [0, 0], [80, 0], [120, 30]], "water_level_m": 20.0,
                                        "corner_radius_m": 10.0},
            "slide": {"kind": "rigid", "mode": "computed-coupled", "shape": "rectangle", "length_m": 12.0,
                      "thickness_m": 6.0, "density_kgm3": 2500.0, "friction_angle_deg": 25.0, "start_s_m": 8.0},
            "resolution": {"dx_m": 2.0}, "time": {"t_end_s": 4.0, "output_interval_s": 0.05}, "output": QUIET}


def shallow(dx=0.05):
    """0.2 m of water (4 spacings at dx = 0.05 m: the depth limit) under a 56 degree bank; a frictionless rigid
    block 0.3 m x 0.1 m (2 spacings: the thickness limit) from the top of the bank crosses the 1 m bed at
    Froude number 3 and runs out of the water up the far bank."""
    return {"name": "shallow", "valley": {"profile_m": [[0, 1.5], [1.0, 0], [2.0, 0], [3.4, 0.5]],
                                          "water_level_m": 0.2, "corner_radius_m": 0.8},
            "slide": {"kind": "rigid", "mode": "computed-coupled", "shape": "rectangle", "length_m": 0.3,
                      "thickness_m": 0.1, "density_kgm3": 2600.0, "friction_angle_deg": 0.0, "start_s_m": 0.0},
            "resolution": {"dx_m": dx}, "time": {"t_end_s": 1.6, "output_interval_s": 0.02}, "output": QUIET}


def basin(name, thickness, density=2000.0, t_end=1.0, dx=0.1, length=1.0):
    """A 45 degree bank into 1 m of water (10 spacings), a 3 m bed, a far bank; a rigid block 1 m long with its
    front at the water line, released at rest (friction angle 15 degrees)."""
    return {"name": name, "valley": {"profile_m": [[0, 2.5], [2.5, 0], [5.5, 0], [7.5, 2.0]], "water_level_m": 1.0,
                                     "corner_radius_m": 1.0},
            "slide": {"kind": "rigid", "mode": "computed-coupled", "shape": "rectangle", "length_m": length,
                      "thickness_m": thickness, "density_kgm3": density, "friction_angle_deg": 15.0,
                      "start_s_m": round(1.5 * math.sqrt(2.0) - length, 4)},
            "resolution": {"dx_m": dx}, "time": {"t_end_s": t_end, "output_interval_s": 0.01}, "output": QUIET}


def still_tank(dx, t_end, interval=0.1):
    data = yaml.safe_load((STUDIES / "still_tank.yaml").read_text())
    data.update(resolution={"dx_m": dx}, time={"t_end_s": t_end, "output_interval_s": interval},
                output={"snapshot_interval_s": None, "progress": False})
    return data


def wall_corner():
    """Still water against a vertical wall meeting the bed at a right angle, corner_radius_m 0 (and a sharp
    45 degree far bank)."""
    return {"name": "wall_corner", "valley": {"profile_m": [[0, 1.5], [0, 0], [3, 0], [4.5, 1.5]],
                                              "water_level_m": 1.0, "corner_radius_m": 0.0},
            "resolution": {"dx_m": 0.1}, "time": {"t_end_s": 2.0, "output_interval_s": 0.02}, "output": QUIET}


def kink():
    """A 40 degree bank that kinks to 30 degrees 0.3 m under water (a 10 degree concave kink) and meets the bed
    at a sharp 30 degree corner, corner_radius_m 0; a rigid block 0.6 m x 0.2 m from the top of the bank."""
    return {"name": "kink", "valley": {"profile_m": [[0, 2.0], [1.549, 0.7], [2.761, 0], [5.5, 0], [7.0, 1.5]],
                                       "water_level_m": 1.0, "corner_radius_m": 0.0},
            "slide": {"kind": "rigid", "mode": "computed-coupled", "shape": "rectangle", "length_m": 0.6,
                      "thickness_m": 0.2, "density_kgm3": 2000.0, "friction_angle_deg": 10.0, "start_s_m": 0.0},
            "resolution": {"dx_m": 0.1}, "time": {"t_end_s": 1.5, "output_interval_s": 0.01}, "output": QUIET}


SCENES = {
    "lituya_taper": lambda: lituya("taper"),
    "lituya_block": lambda: lituya("block", t_end=1.0),
    "cliff": cliff,
    "shallow": shallow,
    "thin": lambda: basin("thin", 0.2),
    "thick": lambda: basin("thick", 1.5),
    "light": lambda: basin("light", 0.4, density=600.0, t_end=2.0),
    "dense": lambda: basin("dense", 0.4, density=3000.0),
    "still_60s": lambda: still_tank(0.1, 60.0),
    "still_60s_fourtakas": lambda: dict(still_tank(0.1, 60.0), solver={"density_diffusion": {"name": "fourtakas"}}),
    "tank_at_limit": lambda: still_tank(0.25, 3.0),
    "wall_corner": wall_corner,
    "kink": kink,
    "dt_capped": lambda: dict(basin("dt_capped", 0.2, t_end=0.3),
                              solver={"integrator": {"dt_fixed_s": 0.01}}),
}


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    """case(name) -> (scene, summary, out_dir): each scene runs once per module, without plots or report."""
    done = {}

    def get(name):
        if name not in done:
            scene = scene_from_dict(SCENES[name](), f"<{name}>")
            out = tmp_path_factory.mktemp(name)
            start = time.perf_counter()
            result = run_scene(scene, out, progress=False, plots=False)
            done[name] = (scene, result.summary, out)
            record(name, scene, result.summary, out, time.perf_counter() - start)
        return done[name]

    yield get
    path = os.environ.get("LANDSURGE_EXTREMES_RECORD")
    if path:
        with open(path, "w") as fh:
            json.dump(RECORDS, fh, indent=1, default=float)


def record(name, scene, s, out, wall_s):
    diag = pd.read_csv(out / "diagnostics.csv")
    rec = {"dx_m": scene.resolution.dx_m, "n_fluid": s["n_fluid_particles"], "n_wall": s["n_wall_particles"],
           "n_steps": s["n_steps"], "run_time_s": s["run_time_s"], "wall_s": wall_s, "status": s["status"],
           "max_density_error": s["max_density_error"], "energy_rise": s["energy_rise"], "c0_mps": s["c0_mps"],
           "max_fluid_speed_mps": float(diag["max_speed_mps"].max()), "final_max_speed_mps": s["final_max_speed_mps"],
           "removed": s["fluid_particles_removed"], "inside_slide": s.get("fluid_particles_inside_slide"),
           "below_ground": s.get("fluid_particles_below_ground"), "dt_capped_steps": s["dt_capped_steps"],
           "dt_max_s": s["dt_max_s"], "simulated_time_s": s["simulated_time_s"]}
    if scene.slide is not None:
        excess, w_max, e0 = energy_excess(out)
        rec.update(max_slide_speed_mps=s["max_slide_speed_mps"], impact_speed_mps=s["impact_speed_mps"],
                   energy_excess_over_E0=excess / e0, work_over_E0=w_max / e0,
                   c0_rule_mps=s.get("c0_rule_mps"), c0_raised=s.get("c0_raised_for_slide_speed"))
    RECORDS[name] = rec


def energy_excess(out):
    """(max_t [E(t) - E(0) - W(t)], max_t W(t), E(0)) from diagnostics.csv and slide.csv (same output times)."""
    energy = pd.read_csv(out / "diagnostics.csv")["energy_J_per_m"].to_numpy()
    work = pd.read_csv(out / "slide.csv")["work_on_water_J_per_m"].to_numpy()
    n = min(energy.size, work.size)
    return float(np.max(energy[:n] - energy[0] - work[:n])), float(np.max(work[:n])), float(energy[0])


def check_clean(scene, s, out, density_bound=DENSITY_BOUND):
    assert s["status"] == "ok", s["status"]
    assert s["fluid_particles_final"] + s["fluid_particles_removed"] == s["n_fluid_particles"]
    assert s["fluid_particles_removed"] == 0  # nothing can leave these domains
    if scene.valley is not None:
        assert s["fluid_particles_below_ground"] == 0
    if scene.slide is not None:
        assert s["fluid_particles_inside_slide"] == 0
        excess, w_max, e0 = energy_excess(out)
        assert excess <= ENERGY_BOUND * e0 + WORK_TOLERANCE * w_max, (excess / e0, w_max / e0)
    else:
        assert s["energy_rise"] <= ENERGY_BOUND
    assert s["max_density_error"] <= density_bound


# ----------------------------------------------------------------------------- 1. a fast slide (Lituya Bay)
def test_fast_slide_lituya_finishes_with_c0_raised(case):
    """110 m/s into 122 m of water: the rule's c0 = sqrt(1000 g H) = 1,094 m/s is less than 10 x the flow
    expected (twice the entry speed: the water thrown ahead of an entering slide), so the tool raises it to
    10 x 2 x 110 = 2,200 m/s and says so in the summary; the run keeps the density within 3 %."""
    scene, s, out = case("lituya_taper")
    check_clean(scene, s, out)
    assert s["impact_speed_mps"] == pytest.approx(110.0)
    assert 3.0 < s["impact_speed_mps"] / math.sqrt(G * 122.0) < 4.0
    assert s["c0_raised_for_slide_speed"] and s["c0_rule_mps"] == pytest.approx(math.sqrt(1000 * G * 122.0))
    assert s["c0_mps"] == pytest.approx(2200.0) and "raised" in s["c0_basis"]
    assert s["c0_mps"] >= SLIDE_SPEED_MACH_FACTOR * s["max_slide_speed_mps"]
    diag = pd.read_csv(out / "diagnostics.csv")
    assert diag["max_speed_mps"].max() <= 0.1 * s["c0_mps"]  # the fastest water stayed below Mach 0.1
    assert s["max_slide_speed_mps"] > 100.0 and s["slide_distance_m"] > 250.0


def test_fast_blunt_block_keeps_water_out(case):
    scene, s, out = case("lituya_block")
    check_clean(scene, s, out, density_bound=1.0)


@pytest.mark.xfail(strict=True, reason="a square front face at 110 m/s: the water thrown up the face separates at "
                   "its top corner at up to 3.2 x the slide's speed and the weakly-compressible water goes into tension "
                   "there: max density error 0.099 at dx = 8 m with the raised c0 = 2,200 m/s (with the former "
                   "fourtakas diffusion 0.067; 0.10 at 1,094 m/s, 0.037 at 3,460, 0.035 at 4,400, 0.023 at 5,500, "
                   "and 0.14 at dx = 4 m with c0 = 2,000 m/s): it grows with resolution (a corner singularity), so no "
                   "spacing meets 0.03 at the tool's c0; the tapered front of the same slide stays at 0.012")
def test_fast_blunt_block_density(case):
    scene, s, out = case("lituya_block")
    assert s["max_density_error"] <= DENSITY_BOUND, s["max_density_error"]


def test_slow_studies_keep_their_sound_speed():
    """The raise applies to fast slides only: the shipped studies keep their rule's c0."""
    for name, overrides in (("reservoir_landslide.yaml", []), ("reservoir_landslide.yaml", ["valley.water_level_m=40"]),
                            ("reservoir_landslide.yaml", ["slide.kind=rigid"]), ("wedge_slide.yaml", []),
                            ("wedge_slide.yaml", ["slide.kind=soil"])):
        scene = load_scene(STUDIES / name, overrides)
        path = make_path(scene)
        info = valley_sound_speed(scene, make_body(scene, path), path)
        assert not info["c0_raised_for_slide_speed"] and info["c0_mps"] == scene.sound_speed_mps(), (name, overrides)


# ----------------------------------------------------------------------------- 2. a vertical cliff
def test_slide_falls_down_a_vertical_cliff(case):
    scene, s, out = case("cliff")
    path = GroundPath(scene.valley.profile_m, scene.valley.corner_radius_m)
    assert scene.valley.profile_m[0][0] == scene.valley.profile_m[1][0]  # a 90 degree face
    assert path.tangent_angle(10.0) == pytest.approx(-math.pi / 2)
    check_clean(scene, s, out)
    slide = pd.read_csv(out / "slide.csv")
    # free fall until the water is within the kernel's reach 2h of its lowest particles
    h = 2.0 * scene.resolution.dx_m
    dry = slide[slide["front_z_m"] > 20.0 + 2.0 * h - scene.resolution.dx_m + 0.1]
    assert len(dry) > 20 and np.allclose(dry["a_mps2"], G, rtol=1e-9)
    assert np.allclose(dry["v_mps"], G * dry["time_s"], rtol=1e-6)
    # it enters the water vertically and ends on the bed; the water (2h = 8 m) brakes it before it touches:
    # measured 16.4 m/s at the water line against 19.8 m/s in free fall
    assert 14.0 < s["impact_speed_mps"] < math.sqrt(2.0 * G * 20.0)
    assert slide["centre_x_m"].iloc[-1] > 5.0 and slide["centre_z_m"].iloc[-1] < 5.0


# ----------------------------------------------------------------------------- 3. very shallow water, run-out
def test_shallow_water_slide_runs_out_onto_the_far_bank(case):
    scene, s, out = case("shallow")
    assert scene.water_depth_m / scene.resolution.dx_m == pytest.approx(4.0)
    check_clean(scene, s, out)
    assert s["c0_raised_for_slide_speed"]  # 4.6 m/s entry: c0 = 10 x 2 x 4.55 = 91 m/s, not sqrt(1000 g H) = 44
    slide = pd.read_csv(out / "slide.csv")
    late = slide[slide["time_s"] > 1.4]
    # out of the water on the far bank (toe at x = 2 m): its whole outline above the still-water level
    assert (late["centre_x_m"] > 2.2).all() and (late["submerged_fraction"] == 0.0).all()
    assert s["max_slide_speed_mps"] / math.sqrt(G * 0.2) > 3.0


# ----------------------------------------------------------------------------- 4. thin and thick slides
def test_slide_much_thinner_than_the_water(case):
    scene, s, out = case("thin")
    assert scene.slide.thickness_m / scene.water_depth_m == pytest.approx(0.2)
    check_clean(scene, s, out)
    assert s["slide_distance_m"] > 1.5  # it reaches the bed


def test_slide_thicker_than_the_water(case):
    scene, s, out = case("thick")
    assert scene.slide.thickness_m / scene.water_depth_m == pytest.approx(1.5)
    check_clean(scene, s, out)
    assert s["slide_distance_m"] > 1.5


# ----------------------------------------------------------------------------- 5. light and dense slides
def test_slide_lighter_than_water_floats_back(case):
    """Density ratio 0.6: the water's force (coupled mode) stops it before the bed and pushes it back up."""
    scene, s, out = case("light")
    check_clean(scene, s, out)
    slide = pd.read_csv(out / "slide.csv")
    assert s["slide_distance_m"] < 1.4  # the bank is 1.41 m long under water
    assert slide["v_mps"].iloc[-1] < 0.0 and slide["s_m"].iloc[-1] < slide["s_m"].max() - 0.05


def test_dense_slide(case):
    scene, s, out = case("dense")
    check_clean(scene, s, out)
    assert s["slide_distance_m"] > 1.5 and s["max_slide_speed_mps"] > 2.5


# ----------------------------------------------------------------------------- 6. 60 s of still water
def still_windows(out):
    ts = pd.read_csv(out / "timeseries.csv")
    diag = pd.read_csv(out / "diagnostics.csv")
    first, last = ts["time_s"] <= 1.0, ts["time_s"] >= ts["time_s"].iloc[-1] - 1.0
    return ts, diag, first, last


def test_still_tank_60_s_stays_still(case):
    """H/dx = 10 for 60 s: at rest at the end (max speed < 0.01 sqrt(gH)), the bottom pressure within 2 % of
    rho g H at the start and at the end, energy and density within their bounds."""
    scene, s, out = case("still_60s")
    check_clean(scene, s, out)
    assert s["simulated_time_s"] >= 60.0 - 1e-9
    assert s["final_max_speed_mps"] < 0.01 * math.sqrt(G * 1.0)
    ts, diag, first, last = still_windows(out)
    rgh = 1000.0 * G * 1.0
    for window in (first, last):
        assert ts["bottom_Pa"][window].mean() == pytest.approx(rgh, rel=0.02)
    # the potential energy M g y_c: the centroid rises by less than 1 % of its height (the energy bound)
    assert diag["energy_J_per_m"][last].mean() / diag["energy_J_per_m"][first].mean() - 1.0 < ENERGY_BOUND


def test_still_tank_60_s_has_no_drift(case):
    """No trend: the centroid (from the potential energy, E = M g y_c to 0.1 %) moves less than 0.05 % of H and
    the bottom pressure less than 0.2 % of rho g H between the first and the last second. The default density
    diffusion is the delta-SPH of Antuono et al. (2010), whose renormalized density gradients make the term
    vanish for a linear density also where the free surface cuts the kernel (measured: the centroid 0.023 mm
    lower and the bottom pressure 0.03 % higher in the last second than in the first; in between they swing by
    up to 0.08 mm and 0.23 %)."""
    scene, s, out = case("still_60s")
    assert scene.solver.density_diffusion.name == "antuono"
    rise, drift = still_drift(out)
    assert abs(rise) < 0.0005 and abs(drift) < 0.002, (rise, drift)


def still_drift(out):
    """(rise of the centroid / H, change of the bottom pressure / rho g H) from the first to the last second."""
    ts, diag, first, last = still_windows(out)
    mass_g = 1000.0 * 2.0 * 1.0 * G
    rise = (diag["energy_J_per_m"][last].mean() - diag["energy_J_per_m"][first].mean()) / mass_g
    drift = (ts["bottom_Pa"][last].mean() - ts["bottom_Pa"][first].mean()) / (1000.0 * G)
    return rise, drift


@pytest.mark.xfail(strict=True, reason="with density_diffusion fourtakas the still tank drifts: from the first to "
                   "the last second of 60 s the water's centroid rises 2.9 mm (0.29 % of H, steadily 0.05 mm/s) and "
                   "the bottom pressure goes from 1.0047 to 1.0113 rho g H; the rate falls as dx^2 (0.0126 mm/s at "
                   "H/dx = 20, order 2.0); the default antuono diffusion does not drift")
def test_still_tank_60_s_has_no_drift_with_fourtakas_diffusion(case):
    """The same 60 s and measure with the Fourtakas et al. (2019) diffusion, the former default (docs/decisions.md).

    Why it fails (measured at H/dx = 10 over 30 s): in the settled state the surface layer holds a density
    excess (rho - rho_H = 4e-5 rho0 against 2e-5 one layer down and < 5e-6 below: the truncated kernel of
    the momentum sum). The diffusion moves density out of it (-2.8e-3 rho0/s) into the two to three layers
    below, which, denser, push up into the surface layer: by 30 s the second layer has risen 14 mm and the
    surface layer sunk 5 mm, while the volume sum m/rho stays constant to 2e-6. The rate is a discretization
    error of second order: the centroid rises 0.0508 mm/s at H/dx = 10 and 0.0126 mm/s at H/dx = 20 (1 - 20 s).
    With density_diffusion none the centroid rises 0.08 mm while settling and then stays within 0.01 mm.
    Tried and rejected: no diffusion between pairs with a free-surface particle (div r < 1.5) turns the rise
    into a sinking at 0.0085 mm/s; a cut-off at div r < 1.95 settles (0.0016 mm/s) but doubles the Zhou dam
    break's density error (0.027 -> 0.067 at H/dx = 40); the hydrostatic term with the Tait slope at the pair's
    density instead of rho0/c0^2 changes the rate by 10 % only (0.045 mm/s)."""
    scene, s, out = case("still_60s_fourtakas")
    assert scene.solver.density_diffusion.name == "fourtakas"
    check_clean(scene, s, out)
    assert s["final_max_speed_mps"] < 0.01 * math.sqrt(G * 1.0)
    rise, drift = still_drift(out)
    assert abs(rise) < 0.0005 and abs(drift) < 0.002, (rise, drift)


# ----------------------------------------------------------------------------- 7. the coarsest and finest spacing
def test_coarsest_tank_spacing_runs(case):
    """4 particles across the water block (1 m deep at dx = 0.25 m), the check_geometry limit."""
    scene, s, out = case("tank_at_limit")
    assert scene.water_depth_m / scene.resolution.dx_m == pytest.approx(4.0)
    check_clean(scene, s, out)
    assert s["final_max_speed_mps"] < 0.01 * math.sqrt(G * 1.0)


def test_coarsest_valley_spacing_is_the_shallow_run():
    """The shallow run-out scene is at both valley limits: 4 particles in the depth, 2 across the slide."""
    scene = scene_from_dict(shallow(), "<shallow>")
    assert scene.water_depth_m / scene.resolution.dx_m == pytest.approx(4.0)
    assert scene.slide.thickness_m / scene.resolution.dx_m == pytest.approx(2.0)


@pytest.mark.parametrize("data, dx, allowed", [
    (lambda: still_tank(0.25, 3.0), 0.26, "allowed dx_m <= 0.25 m (at least 4 particles across)"),
    (shallow, 0.051, "allowed dx_m <= 0.05 m (at least 4 particles in the depth)"),
    (lambda: basin("thin", 0.2), 0.101, "allowed dx_m <= 0.1 m (at least 2 particles across)"),
])
def test_spacing_just_beyond_the_limit_is_refused(data, dx, allowed):
    scene = data()
    scene["resolution"]["dx_m"] = dx
    with pytest.raises(SceneError) as err:
        scene_from_dict(scene, "extreme.yaml")
    message = str(err.value)
    assert "extreme.yaml" in message and "field resolution.dx_m" in message and allowed in message, message


def test_far_too_fine_spacing_is_refused_before_any_work():
    """dx = 1 mm for the reservoir (6.8 billion particles): refused while loading, in well under a second and
    without allocating anything like the particles (tracemalloc peak < 20 MB)."""
    tracemalloc.start()
    start = time.perf_counter()
    with pytest.raises(SceneError) as err:
        load_scene(STUDIES / "reservoir_landslide.yaml", ["resolution.dx_m=0.001"])
    elapsed = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    message = str(err.value)
    assert elapsed < 2.0 and peak < 20e6, (elapsed, peak)
    assert "field resolution.dx_m (from --set resolution.dx_m=0.001): 0.001 m needs about 6,7" in message and "particles" in message, message
    assert "GB; this machine has" in message and "GB available" in message and "allowed dx_m >= " in message


def test_finest_accepted_spacing_is_computed(monkeypatch):
    """With 8 GB available (a run may use 80 %), the message's allowed dx is the smallest spacing whose estimate
    fits: it loads, 1 % finer is refused, and the estimate there straddles the budget."""
    monkeypatch.setattr(limits, "available_memory_bytes", lambda: 8.0e9)
    budget = limits.USABLE_FRACTION * 8.0e9
    for name in ("reservoir_landslide.yaml", "wedge_slide.yaml", "still_tank.yaml"):
        with pytest.raises(SceneError) as err:
            load_scene(STUDIES / name, ["resolution.dx_m=0.0001"])
        message = str(err.value)
        assert "this machine has 8.0 GB available" in message, message
        allowed = float(message.split("allowed dx_m >= ")[1].split(" m")[0])
        scene = load_scene(STUDIES / name, [f"resolution.dx_m={allowed}"])
        assert limits.estimate(scene)["bytes"] <= budget < limits.estimate(scene, allowed * 0.99)["bytes"]
        with pytest.raises(SceneError, match="allowed dx_m >= "):
            load_scene(STUDIES / name, [f"resolution.dx_m={allowed * 0.99}"])


def test_particle_estimate_matches_the_built_particles():
    """The estimate counts within 5 % of what the particle builders make (fluid, walls and slide together)."""
    from landsurge.scenes.tank import build_tank_particles
    from landsurge.scenes.valley import build_valley_particles

    for name, dx in (("reservoir_landslide.yaml", 2.0), ("wedge_slide.yaml", 0.05), ("still_tank.yaml", 0.025),
                     ("dam_break_zhou.yaml", 0.02)):
        scene = load_scene(STUDIES / name, [f"resolution.dx_m={dx}"])
        if scene.valley is not None:
            path = make_path(scene)
            particles = build_valley_particles(scene, dx, 100.0, path, make_body(scene, path) if scene.slide else None)[0]
        else:
            particles = build_tank_particles(scene, dx, 100.0)
        assert limits.estimate(scene)["particles"] == pytest.approx(particles.x.size, rel=0.05), name
    assert limits.TANK_BYTES_PER_PARTICLE >= limits.solver_bytes_per_particle()
    assert limits.VALLEY_BYTES_PER_PARTICLE >= limits.solver_bytes_per_particle()


def test_memory_estimate_bounds_a_real_run(tmp_path):
    """A 130,000-particle tank run in a fresh process: its peak RSS stays below the estimate."""
    code = ("import resource, sys; from landsurge.scenes.loading import load_scene; from landsurge.runs.simulation import Simulation; "
            f"s = load_scene({str(STUDIES / 'still_tank.yaml')!r}, ['resolution.dx_m=0.004', 'time.t_end_s=2e-5', "
            "'time.output_interval_s=1e-5', 'output.snapshot_interval_s=null', 'output.progress=false']); "
            f"Simulation(s).run({str(tmp_path)!r}, progress=False); "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    peak = float(proc.stdout.split()[-1])
    scene = load_scene(STUDIES / "still_tank.yaml", ["resolution.dx_m=0.004"])
    assert peak < limits.estimate(scene)["bytes"], (peak, limits.estimate(scene))


@pytest.mark.validation
@pytest.mark.parametrize("available_gb", [6.0])
def test_the_finest_spacing_that_fits_runs_within_its_memory(tmp_path, monkeypatch, available_gb):
    """The still tank at the finest spacing that the memory check lets through with ``available_gb`` available
    (millions of particles), run for a few steps in a fresh process: it finishes, and its peak RSS is below the
    estimate that admitted it and above 60 % of it (so "the finest that fits" is not far from the truth).
    Reached: dx = 0.717 mm, 3,918,579 particles, peak 4.27 GB against the estimate's 4.79 GB (89 %),
    22 s in all. The run at this machine's own limit (17.6 million particles, 18.05 GB, 92 % of its estimate) is
    recorded in docs/accuracy.md (The finest spacing that fits)."""
    monkeypatch.setattr(limits, "available_memory_bytes", lambda: available_gb * 1e9)
    with pytest.raises(SceneError) as err:
        load_scene(STUDIES / "still_tank.yaml", ["resolution.dx_m=0.0001"])
    allowed = float(str(err.value).split("allowed dx_m >= ")[1].split(" m")[0])
    scene = load_scene(STUDIES / "still_tank.yaml", [f"resolution.dx_m={allowed}"])
    est = limits.estimate(scene)
    assert est["bytes"] <= limits.USABLE_FRACTION * available_gb * 1e9
    code = ("import json, resource; from landsurge.scenes.loading import load_scene; from landsurge.runs.simulation import Simulation; "
            f"s = load_scene({str(STUDIES / 'still_tank.yaml')!r}, ['resolution.dx_m={allowed}', 'time.t_end_s=1e-5', "
            "'time.output_interval_s=5e-6', 'output.snapshot_interval_s=null', 'output.progress=false']); "
            f"r = Simulation(s).run({str(tmp_path)!r}, progress=False); "
            "print(json.dumps([resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024, r.summary['status'], "
            "r.summary['n_steps'], r.summary['n_fluid_particles'] + r.summary['n_wall_particles']]))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=3000)
    assert proc.returncode == 0, proc.stderr[-2000:]
    peak, status, steps, particles = json.loads(proc.stdout.strip().splitlines()[-1])
    assert status == "ok" and steps >= 2
    assert particles == pytest.approx(est["particles"], rel=0.05)
    assert 0.6 * est["bytes"] < peak < est["bytes"], (peak, est)


# ----------------------------------------------------------------------------- 8. a time step above the CFL limit
def test_requested_step_above_the_stable_limit_is_capped(case):
    """dt_fixed_s = 0.01 s, 25 times the stable step: every step is capped, and the step used never exceeds the
    acoustic limit CFL h / c0."""
    scene, s, out = case("dt_capped")
    check_clean(scene, s, out)
    assert s["dt_capped_steps"] == s["n_steps"] > 0
    h = scene.solver.kernel.h_over_dx * scene.resolution.dx_m
    assert s["dt_max_s"] <= scene.solver.integrator.cfl * h / s["c0_mps"] * (1.0 + 1e-12) < 0.01
    assert s["simulated_time_s"] == pytest.approx(0.3, abs=s["dt_max_s"])


# ----------------------------------------------------------------------------- 9. sharp corners
def test_still_water_at_a_vertical_wall_with_sharp_corners(case):
    scene, s, out = case("wall_corner")
    assert scene.valley.corner_radius_m == 0.0
    check_clean(scene, s, out)
    assert s["final_max_speed_mps"] < 0.01 * math.sqrt(G * 1.0)


def test_rigid_slide_over_a_10_degree_kink(case):
    scene, s, out = case("kink")
    path = GroundPath(scene.valley.profile_m, 0.0)
    turn = math.degrees(path.tangent_angle(2.5) - path.tangent_angle(1.0))
    assert turn == pytest.approx(10.0, abs=0.05) and path.min_radius_m == math.inf
    check_clean(scene, s, out)
    assert s["slide_distance_m"] > 2.5  # over the kink and the corner onto the bed


def test_soil_slide_on_sharp_corners_is_refused():
    data = kink()
    data["slide"]["kind"] = "soil"
    with pytest.raises(SceneError, match=r"field valley.corner_radius_m: a soil slide 0.2 m thick needs bends of "
                                         r"radius >= 0.8 m"):
        scene_from_dict(data, "kink.yaml")
