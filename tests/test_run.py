"""A short run through the command line writes every promised file with the promised names."""
import json
import subprocess
import sys

import numpy as np
import pandas as pd

from conftest import STUDIES

SUMMARY_KEYS = ["n_fluid_particles", "n_wall_particles", "n_steps", "simulated_time_s", "run_time_s",
                "compile_time_s", "fluid_particles_removed", "max_density_error", "energy_rise",
                "final_max_speed_mps", "status"]


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "landsurge.cli", *args], capture_output=True, text=True)


def test_run_writes_results(tmp_path):
    out = tmp_path / "db"
    proc = run_cli("run", str(STUDIES / "dam_break_zhou.yaml"), "--out", str(out), "--dx", "0.04", "--t-end", "0.3",
                   "--set", "output.snapshot_interval_s=0.1", "--no-progress")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    for key in SUMMARY_KEYS:
        assert key in summary
    assert summary["status"] == "ok"
    assert summary["simulated_time_s"] >= 0.3 - 1e-9
    assert summary["n_fluid_particles"] == 30 * 15
    assert summary["fluid_particles_removed"] == 0 and summary["fluid_particles_accounted"]
    frame = pd.read_csv(out / "timeseries.csv")
    assert list(frame.columns) == ["time_s", "P1_Pa", "P2_Pa", "front_m"]
    assert np.isfinite(frame.to_numpy()).all()
    assert abs(frame["front_m"].iloc[0] - 1.2) < 1e-9  # leading edge of the column at the start
    xlsx = pd.read_excel(out / "timeseries.xlsx")
    assert list(xlsx.columns) == list(frame.columns) and len(xlsx) == len(frame)
    for name in ("P1", "P2", "front"):
        assert (out / f"probe_{name}.png").stat().st_size > 10_000
    diag = pd.read_csv(out / "diagnostics.csv")
    assert list(diag.columns) == ["time_s", "dt_s", "step", "max_density_error", "density_error_p99", "energy_J_per_m",
                                  "max_speed_mps", "fluid_particles_removed"]
    assert len(diag) == len(frame) and diag["max_density_error"].max() <= summary["max_density_error"] + 1e-12
    # the bulk error beside the largest, and where and when the largest was reached
    assert np.all(diag["density_error_p99"] <= diag["max_density_error"] + 1e-15)
    assert summary["density_error_p99_max"] == diag["density_error_p99"].max()
    assert 0.0 < summary["max_density_error_time_s"] <= summary["simulated_time_s"]
    assert summary["max_density_error_kind"] in ("compression", "tension")
    assert 0.0 <= summary["max_density_error_x_m"] <= 3.22 and 0.0 <= summary["max_density_error_y_m"] <= 0.6
    assert 0 <= summary["max_density_error_particle"] < summary["n_fluid_particles"] + summary["n_wall_particles"]
    assert diag["step"].iloc[-1] == summary["n_steps"]
    pvd = (out / "particles.pvd").read_text()
    assert pvd.count("<DataSet") == 4  # t = 0, 0.1, 0.2, 0.3


def test_run_diverging_stops_with_message_and_keeps_files(tmp_path):
    """A sound speed far too low for the water depth compresses the water past the density check at once."""
    out = tmp_path / "bad"
    proc = run_cli("run", str(STUDIES / "dam_break_zhou.yaml"), "--out", str(out), "--dx", "0.04", "--t-end", "1.0",
                   "--set", "solver.eos.sound_speed_rule=explicit", "--set", "solver.eos.c0_mps=0.5",
                   "--set", "output.snapshot_interval_s=null", "--no-progress")
    assert proc.returncode == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"].startswith("diverged at step 1, t =")
    assert "density out of range" in summary["status"]
    frame = pd.read_csv(out / "timeseries.csv")
    assert len(frame) >= 1 and (out / "probe_P1.png").exists()


def test_requested_step_above_cfl_is_capped(tmp_path):
    out = tmp_path / "cap"
    proc = run_cli("run", str(STUDIES / "still_tank.yaml"), "--out", str(out), "--dx", "0.1", "--t-end", "0.05",
                   "--set", "solver.integrator.dt_fixed_s=0.01", "--set", "output.snapshot_interval_s=null",
                   "--no-progress")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["dt_capped_steps"] == summary["n_steps"] > 0
    assert summary["dt_max_s"] < 0.01
    # and it says so: on the command line and on the report's first page
    assert (f"dt_fixed_s = 0.01 s exceeded the stable limit in {summary['n_steps']} of {summary['n_steps']} steps"
            in proc.stdout)
    from pypdf import PdfReader

    first = PdfReader(str(out / "report.pdf")).pages[0].extract_text()
    assert "The requested time step was above the stable limit" in " ".join(first.split())


def test_max_density_error_names_its_particle_time_and_place():
    """Oracle: a still tank with one water particle compressed by 4 % (its neighbours at rest, hydrostatic): after
    one step the run's largest density error is that particle's, at its place, at the first step's time."""
    from landsurge.scenes.loading import load_scene
    from landsurge.runs.simulation import Simulation
    from landsurge.sph import layout as L

    sim = Simulation(load_scene(STUDIES / "still_tank.yaml", ["resolution.dx_m=0.05", "output.progress=false"]))
    s = sim.solver
    fluid = np.flatnonzero(s.kind == L.FLUID)
    k = fluid[np.argmin(np.hypot(s.fields[L.F_X, fluid] - 1.0, s.fields[L.F_Y, fluid] - 0.5))]
    pid, x, y = int(s.pid[k]), float(s.fields[L.F_X, k]), float(s.fields[L.F_Y, k])
    s.fields[L.F_RHO, k] = 1.04 * sim.params[L.P_RHO0]
    assert s.max_density_error_where() == {}
    s.advance(np.inf, max_steps=1)
    where = s.max_density_error_where()
    assert where["particle"] == pid and where["time_s"] == s.time_s > 0.0
    assert abs(where["x_m"] - x) < 0.01 * 0.05 and abs(where["y_m"] - y) < 0.01 * 0.05
    assert where["deviation"] == s.max_density_error > 0.035  # compression, relaxed little in one step
