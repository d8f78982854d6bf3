"""Coupled landslide runs (short, coarse: the CI set): water never enters the slide or the ground, every
fluid particle is accounted for, the slide's motion obeys its mode, and the results have their contract."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from conftest import STUDIES
from landsurge.landslide.dynamics import SlideDynamics
from landsurge.landslide.prescribed import PrescribedMotion
from landsurge.workflows.runner import run_scene
from landsurge.scenes.loading import load_scene
from landsurge.runs.valley_simulation import ValleySimulation

SUMMARY_KEYS = ["max_slide_speed_mps", "time_of_max_slide_speed_s", "max_slide_acceleration_mps2", "slide_distance_m",
                "impact_speed_mps", "max_wave_amplitude_m", "time_of_max_wave_amplitude_s", "x_of_max_wave_amplitude_m",
                "max_wave_height_m", "max_runup_m", "fluid_particles_inside_slide", "slide_mode"]
COARSE = ["resolution.dx_m=0.05", "output.progress=false"]


def wedge(tmp_path_factory, name, extra, t_end=0.6):
    scene = load_scene(STUDIES / "wedge_slide.yaml", COARSE + [f"time.t_end_s={t_end}"] + extra)
    out = tmp_path_factory.mktemp(name)
    result = run_scene(scene, out, progress=False)
    return scene, result


@pytest.fixture(scope="module")
def coupled_rigid(tmp_path_factory):
    return wedge(tmp_path_factory, "rigid", [], t_end=0.8)


@pytest.fixture(scope="module")
def coupled_soil(tmp_path_factory):
    return wedge(tmp_path_factory, "soil", ["slide.kind=soil", "output.snapshot_interval_s=0.25"], t_end=0.5)


def check_clean_run(result):
    s = result.summary
    assert s["status"] == "ok"
    assert s["fluid_particles_inside_slide"] == 0
    assert s["fluid_particles_below_ground"] == 0
    assert s["fluid_particles_accounted"] and s["fluid_particles_removed"] == 0
    assert s["max_density_error"] < 0.05
    for key in SUMMARY_KEYS:
        assert key in s, key


def test_coupled_rigid_wedge(coupled_rigid):
    scene, result = coupled_rigid
    check_clean_run(result)
    s = result.summary
    assert s["slide_mode"] == "computed-coupled"
    # the wedge starts in the water (top face at the still-water level): impact at t = 0 at rest
    assert s["impact_speed_mps"] == 0.0 and s["impact_time_s"] == 0.0
    assert 0.5 < s["max_slide_speed_mps"] < 2.5
    # the water pushed ahead of the wedge rises above the still-water level in front of it
    assert s["max_wave_amplitude_m"] > 0.02 and s["x_of_max_wave_amplitude_m"] > 1.0
    assert s["slide_energy_budget_error"] < 0.01
    out = result.out_dir
    slide = pd.read_csv(out / "slide.csv")
    for col in ("time_s", "s_m", "front_x_m", "front_z_m", "centre_x_m", "centre_z_m", "v_mps", "a_mps2",
                "submerged_fraction", "gravity_N_per_m", "friction_N_per_m", "fluid_along_N_per_m"):
        assert col in slide
    assert np.all(np.diff(slide["s_m"]) >= -1e-12)
    ts = pd.read_csv(out / "timeseries.csv")
    assert list(ts.columns) == ["time_s", "G1_m", "G2_m", "G3_m", "G4_m", "runup_m"]
    assert abs(ts["G4_m"].iloc[0]) < 0.5 * 0.05  # still water reads zero (within half a spacing)
    for png in ("slide_acceleration.png", "slide_velocity.png", "slide_path.png", "gauges.png", "runup.png",
                "envelope.png"):
        assert (out / png).stat().st_size > 5000, png
    assert (out / "envelope.csv").is_file() and json.loads((out / "summary.json").read_text())["slide_kind"] == "rigid"


def test_coupled_water_force_opposes_the_slide(coupled_rigid):
    """Buoyancy, drag and added mass act through the SPH force: while the wedge pushes the water ahead of it
    (0.05-0.7 s) the water's force along the slope opposes its motion at every output time and holds its
    acceleration below the dry g sin(45); over the whole run it brakes the wedge to a fifth of that on average
    (asserted: below a quarter).

    Not at every instant after 0.7 s: the water drawn down behind the wedge falls back onto its horizontal
    top face, and those impacts push it down the slope (measured at dx = 0.05 m with the default preset:
    +558 N/m and a = 7.7 m/s^2 at 0.78 s, one output time, while the pressure on the front face swings low in
    the acoustic oscillation that follows; the former Fourtakas diffusion damped it to -388 N/m)."""
    _, result = coupled_rigid
    slide = pd.read_csv(result.out_dir / "slide.csv")
    dry = 9.81 * math.sin(math.pi / 4)
    pushing = slide[(slide["time_s"] > 0.05) & (slide["time_s"] <= 0.7)]
    assert len(pushing) > 50
    assert (pushing["fluid_along_N_per_m"] < 0.0).all()
    assert pushing["a_mps2"].max() < dry
    later = slide[slide["time_s"] > 0.05]
    assert later["fluid_along_N_per_m"].mean() < 0.0
    assert later["a_mps2"].mean() < 0.25 * dry


def test_coupled_soil_wedge(coupled_soil):
    _, result = coupled_soil
    check_clean_run(result)
    s = result.summary
    assert s["slide_kind"] == "soil"
    assert math.isclose(s["slide_area_final_m2"], s["slide_area_initial_m2"], rel_tol=1e-2)
    assert s["max_slide_speed_mps"] > 0.3
    pvd = (result.out_dir / "particles.pvd").read_text()
    assert pvd.count("<DataSet") == 3 and len(list((result.out_dir / "vtk").glob("*.vtu"))) == 3


def test_empirical_mode_follows_its_own_equation(tmp_path_factory):
    """In computed-empirical mode the water only records the SPH force: the slide's s(t) is the solution of its
    equation of motion, which a separate fine-step integration of the same loads reproduces."""
    scene, result = wedge(tmp_path_factory, "empirical", ["slide.mode=computed-empirical"], t_end=0.5)
    check_clean_run(result)
    slide = pd.read_csv(result.out_dir / "slide.csv")
    sim = ValleySimulation(scene)
    loads = sim.model.loads
    sl = scene.slide
    dyn = SlideDynamics(loads, mode="empirical", friction_coefficient=sl.mu, drag_coefficient=sl.drag_coefficient,
                        added_mass_coefficient=sl.added_mass_coefficient, water_density_kgm3=1000.0,
                        s0_m=sl.start_s_m)
    times, positions = [0.0], [0.0]
    while dyn.time_s < slide["time_s"].iloc[-1]:
        dyn.step(2e-5)
        times.append(dyn.time_s)
        positions.append(dyn.position_m - sl.start_s_m)
    expected = np.interp(slide["time_s"], times, positions)
    assert np.max(np.abs(slide["s_m"] - expected)) < 1e-5 * max(expected.max(), 1e-3) + 1e-7
    assert (slide["fluid_along_N_per_m"].iloc[5:] != 0.0).all()  # the SPH force is still measured


def test_prescribed_motion_is_followed(tmp_path_factory, tmp_path):
    table = tmp_path / "motion.csv"
    t = np.linspace(0.0, 0.6, 13)
    s = 0.5 * 1.5 * t ** 2
    pd.DataFrame({"time_s": t, "s_m": s}).to_csv(table, index=False)
    scene, result = wedge(tmp_path_factory, "prescribed", ["slide.mode=prescribed",
                                                            f"slide.prescribed={{file: {table}}}"], t_end=0.5)
    check_clean_run(result)
    slide = pd.read_csv(result.out_dir / "slide.csv")
    motion = PrescribedMotion(t, s)
    assert np.allclose(slide["s_m"], motion.position_m(slide["time_s"].to_numpy()), atol=1e-12, rtol=0)
    assert np.allclose(slide["v_mps"], 1.5 * slide["time_s"], atol=1e-9)
    assert np.allclose(motion.position_m(t), s, atol=1e-14)  # the spline passes through every sample


def test_slide_particles_move_with_the_body():
    scene = load_scene(STUDIES / "wedge_slide.yaml", COARSE + ["slide.kind=soil"])
    sim = ValleySimulation(scene)
    m = sim.model
    sim.solver.compile()
    for _ in range(30):
        m.step()
    from landsurge.sph import layout as L

    sv = sim.solver
    idx = np.flatnonzero(sv.body == 1)
    idx = idx[np.argsort(sv.pid[idx])]
    # after a step the particles sit where the body's kinematics put them (advected over the step with
    # the start-of-step velocity): within the step's second-order term of the body's exact placement
    x, z = m.body.place(m.slide_xi, m.slide_eta, m.dynamics.position_m)
    dt = sv.dt_s
    tol = 2.0 * abs(m.dynamics.acceleration_mps2) * dt * dt + 1e-9
    assert np.max(np.hypot(sv.fields[L.F_X, idx] - x, sv.fields[L.F_Y, idx] - z)) < tol + 1e-6
    # velocities are dX/ds v: finite differences of the placement
    v = m.dynamics.speed_mps
    x2, z2 = m.body.place(m.slide_xi, m.slide_eta, m.dynamics.position_m + 1e-6)
    m.place_slide()  # what the run sets before the next step
    vx, vz = sv.fields[L.F_VX, idx], sv.fields[L.F_VY, idx]
    assert np.allclose(vx, (x2 - x) / 1e-6 * v, atol=1e-4 * max(v, 1e-3))
    assert np.allclose(vz, (z2 - z) / 1e-6 * v, atol=1e-4 * max(v, 1e-3))


def test_water_force_on_a_slide_at_rest_is_hydrostatic(tmp_path):
    """A submerged wedge held still: the SPH force along the slope is the buoyancy along the slope, and its
    normal component is the pressure on the wetted faces (the base is sealed: uplift minus buoyancy)."""
    table = tmp_path / "rest.csv"
    pd.DataFrame({"time_s": [0.0, 10.0], "s_m": [0.0, 0.0]}).to_csv(table, index=False)
    scene = load_scene(STUDIES / "wedge_slide.yaml", ["resolution.dx_m=0.025", "slide.mode=prescribed",
                                                      f"slide.prescribed={{file: {table}}}", "slide.start_s_m=1.2",
                                                      "valley.corner_radius_m=0.3"])  # all on the straight slope
    sim = ValleySimulation(scene)
    m = sim.model
    sim.solver.compile()
    forces = []
    while sim.solver.time_s < 0.5:
        m.step()
        if sim.solver.time_s > 0.25:
            forces.append(m.last_fluid_force)
    q_along, q_normal, _, _ = np.mean(forces, axis=0)
    loads = m.loads(m.dynamics.position_m)
    assert loads.submerged_area_m2 == pytest.approx(m.body.shape.area_m2, rel=1e-6)
    # measured along / normal, mean over 0.4-0.6 s (default preset): dx = 0.05 m -9.2 % / -6.9 %,
    # dx = 0.025 m -4.3 % / -3.5 %, dx = 0.0125 m -1.0 % / -2.3 % (this test's 0.25-0.5 s at 0.025 m: -4.9 % / -3.3 %):
    # converging from below
    assert q_along == pytest.approx(-loads.buoyancy_along_N, rel=0.08)
    assert q_normal == pytest.approx(-(loads.base_uplift_N - loads.buoyancy_normal_N), rel=0.10)
