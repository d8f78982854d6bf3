"""A simulation: a scene's water model with its clock, probes, diagnostics and writers.

The model (:class:`~landsurge.sph.solver.WaterSolver`) knows nothing of files.  This module runs it in
compiled chunks between output times, samples the probes and the energy, writes VTK snapshots on their
schedule, shows progress, and always leaves timeseries.csv/.xlsx, summary.json and the probe plots,
also when the run stops early.
"""
from __future__ import annotations

import datetime
import math
import platform
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from landsurge import __version__
from landsurge.output.files import write_summary_json, write_timeseries
from landsurge.scenes.schema import Scene
from landsurge.sph import layout as L
from landsurge.sph.corrections import free_surface_mask
from landsurge.sph.diagnostics import max_fluid_speed, probe_pressure, surface_elevation, total_energy, water_front
from landsurge.sph.engine import S_DT_CAPPED_STEPS, S_DT_MAX_SEEN, S_DT_MIN
from landsurge.sph.scheme import build_scheme
from landsurge.sph.solver import WaterSolver
from landsurge.scenes.tank import build_tank_particles

DIAGNOSTIC_COLUMNS = ("time_s", "dt_s", "step", "max_density_error", "density_error_p99", "energy_J_per_m",
                      "max_speed_mps", "fluid_particles_removed")
# the bulk density error: this percentile of abs(rho/rho0 - 1) over the water at an output time, beside the maximum
# (which is often one particle hit in an impact)
DENSITY_ERROR_PERCENTILE = 99.0
# a pressure probe is wet when sum_f V_f W >= this (about 1 inside the fluid, 0.5 on a wall face)
WET_KERNEL_SUM = 0.1


def sensor_face_points(probe, dx: float) -> list[tuple[float, float]]:
    """Where a pressure probe is read: its point, or for a sensor face (``face_m`` > 0) the midpoints of n equal
    parts of the face, n = ceil(2 face/dx) (at least 2), whose readings are averaged: the midpoint rule for the
    face's mean pressure, with points half a spacing apart or closer.  A finite sensor reads the mean pressure
    over its face; TrixiParticles' dam-break validation reads its sensors the same way, along the face."""
    if probe.face_m <= 0.0:
        return [(probe.x_m, probe.y_m)]
    n = max(2, math.ceil(2.0 * probe.face_m / dx - 1e-9))
    offsets = [(k + 0.5) / n * probe.face_m - 0.5 * probe.face_m for k in range(n)]
    if probe.face_axis == "y":
        return [(probe.x_m, probe.y_m + o) for o in offsets]
    return [(probe.x_m + o, probe.y_m) for o in offsets]


@dataclass
class RunResult:
    out_dir: Path
    summary: dict
    columns: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.summary.get("status") == "ok"


class Simulation:
    """Builds the particles and the scheme of a scene and runs them to the end time."""

    density_error_p99_max: float | None = None  # the largest 99th percentile of the density error at an output

    def __init__(self, scene: Scene):
        self.scene = scene
        self.dx = scene.resolution.dx_m
        self.c0 = scene.sound_speed_mps()
        self.particles = build_tank_particles(scene, self.dx, self.c0)
        self.params, self.options, self.h = build_scheme(
            scene.solver, dx=self.dx, spacing=self.particles.spacing, rho0=scene.water.density_kgm3,
            c0=self.c0, gravity=scene.gravity_mps2, water_depth=scene.water_depth_m, domain=self.particles.domain)
        p = self.particles
        self.solver = WaterSolver(p.x, p.y, p.kind, p.mass, p.rho, p.body, self.params, self.options)
        self.n_fluid = p.n_fluid
        self.n_wall = p.n_wall
        # where each pressure probe is read (its point, or the points of its sensor face)
        self.probe_points = {probe.name: sensor_face_points(probe, self.dx) for probe in scene.probes
                             if probe.kind == "pressure"}

    # ------------------------------------------------------------------ measurements
    def sample_probes(self) -> dict:
        s = self.solver
        sp = self.particles.spacing
        values = {}
        for probe in self.scene.probes:
            if probe.kind == "pressure":
                v = 0.0
                points = self.probe_points[probe.name]
                for px, py in points:
                    v += probe_pressure(s.fields, s.kind, px, py, self.h, self.options[L.O_KERNEL],
                                        self.params[L.P_KERNEL_NORM], self.params[L.P_GX], self.params[L.P_GY],
                                        WET_KERNEL_SUM)
                v /= len(points)
            elif probe.kind == "front":
                x0 = probe.x_m if probe.x_m is not None else 0.0
                v = water_front(s.fields, s.kind, x0, 0.0, 4.0 * sp, 3.0 * sp) + 0.5 * sp
            else:
                top = surface_elevation(s.fields, s.kind, probe.x_m, 2.0 * sp)
                v = top + 0.5 * sp if np.isfinite(top) else np.nan
            values[probe.column] = float(v)
        return values

    def energy(self) -> float:
        p = self.params
        k, pot, el = total_energy(self.solver.fields, self.solver.kind, p[L.P_GX], p[L.P_GY], p[L.P_RHO0],
                                  p[L.P_B], p[L.P_GAMMA])
        return k + pot + el

    # ------------------------------------------------------------------ running
    def run(self, out_dir, *, progress: bool | None = None, snapshots: bool = True, live=None) -> RunResult:
        """Run to the end time and write every result file.  ``live``: a :class:`landsurge.runs.live.LiveView`,
        updated at each output time and closed at the end; its own time is reported as live_time_s."""
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        scene = self.scene
        s = self.solver
        compile_time = s.compile()
        t_end = scene.time.t_end_s
        interval = scene.time.output_interval_s
        columns = {"time_s": []}
        for probe in scene.probes:
            columns[probe.column] = []
        energy_series = []
        diagnostics = {name: [] for name in DIAGNOSTIC_COLUMNS}
        vtk = None
        next_snapshot = math.inf
        if snapshots and scene.output.snapshot_interval_s:
            from landsurge.output.vtk import VtkSeriesWriter
            vtk = VtkSeriesWriter(out_dir)
            next_snapshot = 0.0
        show = scene.output.progress if progress is None else progress
        bar = _progress_bar(t_end, show, scene.name)
        e0 = self.energy()
        status = "ok"
        run_time = 0.0
        try:
            k = 0
            while True:
                self._record(columns, energy_series, diagnostics)
                if live is not None:
                    live.update(self, columns)
                if vtk is not None and s.time_s >= next_snapshot - 1e-12:
                    self._snapshot(vtk)
                    next_snapshot += scene.output.snapshot_interval_s
                if s.time_s >= t_end - 1e-12 or s.status_code != L.STATUS_RUNNING:
                    break
                k += 1
                target = min(k * interval, t_end)
                start = time.perf_counter()
                steps = s.advance(target)
                elapsed = time.perf_counter() - start
                run_time += elapsed
                if bar is not None:
                    bar.update(s.time_s - bar.n)
                    bar.set_postfix_str(f"step {s.n_steps} dt {s.dt_s:.2e}s "
                                        f"{steps * self.n_fluid / max(elapsed, 1e-9) / 1e6:.2f}M particle-steps/s")
                if steps == 0 and s.status_code == L.STATUS_RUNNING:
                    break
        except KeyboardInterrupt:
            status = f"interrupted at step {s.n_steps}, t = {s.time_s:.6g} s"
        finally:
            if bar is not None:
                bar.close()
        status = divergence_status(s) or status
        if live is not None:
            live.close(self, columns)
        arrays = {name: np.asarray(v, dtype=float) for name, v in columns.items()}
        energy = np.asarray(energy_series)
        summary = self._summary(status, run_time, compile_time, energy, e0)
        if live is not None:
            summary["live_time_s"] = live.render_time_s
        write_timeseries(out_dir, arrays)
        write_timeseries(out_dir, {k: np.asarray(v, dtype=float) for k, v in diagnostics.items()}, stem="diagnostics")
        write_summary_json(out_dir / "summary.json", summary)
        return RunResult(out_dir=out_dir, summary=summary, columns=arrays)

    def _record(self, columns, energy_series, diagnostics):
        s = self.solver
        columns["time_s"].append(s.time_s)
        for name, value in self.sample_probes().items():
            columns[name].append(value)
        energy = self.energy()
        energy_series.append(energy)
        self._append_diagnostics(diagnostics, energy)

    def _append_diagnostics(self, diagnostics, energy):
        """One row of diagnostics.csv: time step, density error (largest and 99th percentile over the water at this
        time), energy, max speed, particles removed."""
        s = self.solver
        err = np.abs(s.fields[L.F_RHO, s.kind == L.FLUID] / self.params[L.P_RHO0] - 1.0)
        p99 = float(np.percentile(err, DENSITY_ERROR_PERCENTILE)) if err.size else 0.0
        self.density_error_p99_max = max(self.density_error_p99_max or 0.0, p99)
        for key, value in (("time_s", s.time_s), ("dt_s", s.dt_s), ("step", s.n_steps),
                           ("max_density_error", float(np.max(err)) if err.size else 0.0),
                           ("density_error_p99", p99),
                           ("energy_J_per_m", energy), ("max_speed_mps", float(max_fluid_speed(s.fields, s.kind))),
                           ("fluid_particles_removed", s.n_removed)):
            diagnostics[key].append(value)

    def _snapshot(self, vtk):
        s = self.solver
        keep = s.kind != L.REMOVED
        f = s.fields
        speed = np.hypot(f[L.F_VX, keep], f[L.F_VY, keep])
        vtk.write(s.time_s, f[L.F_X, keep], f[L.F_Y, keep], {
            "velocity": np.stack([f[L.F_VX, keep], f[L.F_VY, keep]], axis=1),
            "speed": speed, "pressure": f[L.F_P, keep], "density": f[L.F_RHO, keep],
            "kind": s.kind[keep], "id": s.pid[keep],
            "free_surface": free_surface_mask(s.rates[L.R_DIV_R, keep], self.scene.solver.free_surface.threshold)
            & (s.kind[keep] == L.FLUID),
        })

    def _summary(self, status, run_time, compile_time, energy, e0):
        s = self.solver
        n_final = s.count(L.FLUID)
        rise = float(np.max(energy / e0 - 1.0)) if energy.size and e0 != 0 else float("nan")
        steps = s.n_steps
        return {
            "scene": self.scene.name,
            "status": status,
            "n_fluid_particles": self.n_fluid,
            "n_wall_particles": self.n_wall,
            "n_steps": steps,
            "simulated_time_s": s.time_s,
            "run_time_s": run_time,
            "compile_time_s": compile_time,
            "particle_steps_per_s": steps * self.n_fluid / run_time if run_time > 0 else None,
            "fluid_particles_removed": s.n_removed,
            "fluid_particles_final": n_final,
            "fluid_particles_accounted": n_final + s.n_removed == self.n_fluid,
            "max_density_error": s.max_density_error,
            **max_density_error_fields(s.max_density_error_where()),
            "density_error_p99_max": self.density_error_p99_max,
            "energy_rise": rise,
            "energy_initial_J_per_m": e0,
            "energy_final_J_per_m": float(energy[-1]) if energy.size else None,
            "final_max_speed_mps": float(max_fluid_speed(s.fields, s.kind)),
            "dx_m": self.dx,
            "h_m": self.h,
            "c0_mps": self.c0,
            "dt_min_s": float(s.scalars[S_DT_MIN]),
            "dt_max_s": float(s.scalars[S_DT_MAX_SEEN]),
            "dt_capped_steps": int(s.scalars[S_DT_CAPPED_STEPS]),
            "neighbour_list_builds": s.list_builds,
            "water_depth_over_dx": self.scene.water_depth_m / self.dx,
            "preset": self.scene.preset,
            "solver": self.scene.solver.model_dump(mode="json"),
            "scene_hash": self.scene.content_hash(),
            "landsurge_version": __version__,
            "machine": platform.platform(),
            "git_revision": git_revision(),
            "finished_at": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        }


def max_density_error_fields(where: dict) -> dict:
    """Summary keys of where and when the largest density error was reached (None before any step)."""
    dev = where.get("deviation")
    return {"max_density_error_time_s": where.get("time_s"), "max_density_error_x_m": where.get("x_m"),
            "max_density_error_y_m": where.get("y_m"), "max_density_error_particle": where.get("particle"),
            "max_density_error_kind": None if dev is None else ("compression" if dev > 0 else "tension")}


def git_revision() -> str | None:
    """The landsurge checkout's git commit (with "+dirty" when it has uncommitted changes), or None when the
    package is not run from a git checkout or git is absent."""
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5)
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=5)
        return rev.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


def divergence_status(solver) -> str | None:
    """The message of a run the solver's checks stopped (which step, time, check and particle), else None."""
    if solver.status_code == L.STATUS_RUNNING:
        return None
    return (f"diverged at step {solver.n_steps}, t = {solver.time_s:.6g} s: check "
            f"'{L.STATUS_NAMES[solver.status_code]}' failed (particle {solver.status_particle})")


def _progress_bar(total, show, name):
    """The solver's tqdm bar over simulated time; ``show`` is False/None (no bar), True, or a dict of tqdm
    options (for example ``{"position": 2, "leave": False, "desc": "case_03"}`` for a batch worker's bar)."""
    if not show:
        return None
    from tqdm import tqdm
    options = {"desc": name, "leave": True}
    if isinstance(show, dict):
        options.update(show)
    return tqdm(total=total, unit="s sim", bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s "
                "[{elapsed}<{remaining}] {postfix}", **options)
