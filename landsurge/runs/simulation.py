"""A simulation: a scene's water model with its clock, probes, diagnostics and writers.

The model (:class:`~landsurge.sph.solver.WaterSolver`) knows nothing of files.  :meth:`Simulation.run` is the
one run loop of every run (the schedules and callbacks are after Oceananigans' ``Simulation``): callbacks on
schedules record the outputs (probes, energy, diagnostics) and the snapshots, the model advances in compiled
chunks between due times, and timeseries.csv/.xlsx, diagnostics and summary.json are always written, also when
the run stops early.  A valley run (:mod:`landsurge.runs.valley_simulation`) attaches its own callbacks, per-step
checks and writers to the same loop.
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
from landsurge.sph.layout import S_DT_CAPPED_STEPS, S_DT_MAX_SEEN, S_DT_MIN
from landsurge.sph.scheme import build_scheme
from landsurge.sph.solver import WaterSolver
from landsurge.scenes.tank import build_tank_particles
from landsurge.runs.threads import ThreadShare
from landsurge.runs.timing import StageClock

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


# two times closer than this are the same time (an output falls due at the first step at or past it)
TIME_EPS_S = 1e-12


class TimeInterval:
    """Due at 0, T, 2T, ...: once at the first pass at or past each time (a pass late by more than T still runs
    the callback once)."""

    catch_up = False

    def __init__(self, interval_s: float):
        self.interval_s = float(interval_s)
        self.next_time = 0.0

    def due(self, t: float) -> bool:
        return t >= self.next_time - TIME_EPS_S

    def passed(self) -> None:
        self.next_time += self.interval_s


class SpecifiedTimes:
    """Due at each of the given times, each once; a pass past several runs the callback for each."""

    catch_up = True

    def __init__(self, times_s):
        self.times_s = sorted(float(t) for t in times_s)
        self.k = 0

    @property
    def next_time(self) -> float:
        return self.times_s[self.k] if self.k < len(self.times_s) else math.inf

    def due(self, t: float) -> bool:
        return self.k < len(self.times_s) and t >= self.times_s[self.k] - TIME_EPS_S

    def passed(self) -> None:
        self.k += 1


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
    live = None  # the live view of a run, while it runs
    stop_requested = False  # set by a callback when the run's answer is known (time.stop: answer_known)

    def __init__(self, scene: Scene):
        self.scene = scene
        self.clock = StageClock()
        self.dx = scene.resolution.dx_m
        self.c0 = scene.sound_speed_mps()
        with self.clock.stage("particle build"):
            self.particles = build_tank_particles(scene, self.dx, self.c0)
        with self.clock.stage("solver set-up"):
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
        """Run to the end time and write every result file, also when the run stops early.

        The one run loop of landsurge's runs: at the top of each pass every callback whose schedule is due runs
        (recording the outputs, frames and snapshots), then the model advances to the next due time (in one
        compiled call, or one coupled step when the run has per-step work) and the per-step checks run.  What a
        kind of run records is the callbacks, checks and writers it attaches (:meth:`_callbacks`,
        :meth:`_after_advance`, :meth:`_run_summary`, :meth:`_write_results`).  ``live``: a
        :class:`landsurge.runs.live.LiveView`, updated at each output time and closed at the end; its own time
        is reported as live_time_s.

        Timing: run_time_s is the time of the advances (the SPH steps, and with a slide its coupling);
        loop_wall_time_s the whole loop's wall time (advances, checks, outputs, progress bar), and
        time_breakdown_s the seconds of each stage, set-up and result files included (:mod:`landsurge.runs.timing`).
        Threads: the run's share of the usable CPUs among the landsurge runs on the machine, or --threads
        (:mod:`landsurge.runs.threads`)."""
        with ThreadShare() as share:
            return self._run(out_dir, progress, snapshots, live, share)

    def _run(self, out_dir, progress, snapshots, live, share) -> RunResult:
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        scene = self.scene
        s = self.solver
        clock = self.clock
        compile_time = s.compile()
        clock.add("compilation", compile_time)
        t_end = scene.time.t_end_s
        self.live = live
        self.stop_requested = False
        self._start_records()
        callbacks = self._callbacks(out_dir, snapshots)
        bar = _progress_bar(t_end, scene.output.progress if progress is None else progress, scene.name)
        e0 = self.energy()
        status = "ok"
        run_time = 0.0
        loop_start = time.perf_counter()
        try:
            while True:
                for schedule, callback, name in callbacks:
                    while schedule.due(s.time_s):
                        with clock.stage(name):
                            callback(schedule.next_time)
                        schedule.passed()
                        if not schedule.catch_up:
                            break
                if s.time_s >= t_end - TIME_EPS_S or s.status_code != L.STATUS_RUNNING or self.stop_requested:
                    break
                t_next = min([schedule.next_time for schedule, _, _ in callbacks] + [t_end])
                start = time.perf_counter()
                taken = self._advance(t_next)
                run_time += time.perf_counter() - start
                if taken == 0:
                    if s.status_code == L.STATUS_RUNNING:
                        break
                    continue  # a check stopped the solver: record the state it stopped in, then end
                with clock.stage("checks"):
                    self._after_advance()
                share.update()
                if bar is not None and (not self.steps_one_at_a_time or s.n_steps % 50 == 0):
                    bar.update(s.time_s - bar.n)
                    bar.set_postfix_str(f"step {s.n_steps} dt {s.dt_s:.2e}s "
                                        f"{s.n_steps * self.n_fluid / max(run_time, 1e-9) / 1e6:.2f}M particle-steps/s")
        except KeyboardInterrupt:
            status = f"interrupted at step {s.n_steps}, t = {s.time_s:.6g} s"
        except FloatingPointError as err:  # raised by the slide's equation of motion
            status = f"slide dynamics diverged at step {s.n_steps}, t = {s.time_s:.6g} s: {err}"
        finally:
            if bar is not None:
                bar.close()
            loop_wall = time.perf_counter() - loop_start
        self._account_advances(run_time)
        status = divergence_status(s) or status
        if live is not None:
            live.close(self, self.columns)
        energy = np.asarray(self.energy_series)
        summary = self._summary(status, run_time, compile_time, energy, e0)
        summary.update(self._run_summary())
        summary.update(share.summary())
        if live is not None:
            summary["live_time_s"] = live.render_time_s
        with clock.stage("result files"):
            arrays = {name: np.asarray(v, dtype=float) for name, v in self.columns.items()}
            write_timeseries(out_dir, arrays)
            write_timeseries(out_dir, {k: np.asarray(v, dtype=float) for k, v in self.diagnostics.items()},
                             stem="diagnostics")
            self._write_results(out_dir)
        summary["loop_wall_time_s"] = loop_wall
        summary["time_breakdown_s"] = clock.as_dict()
        write_summary_json(out_dir / "summary.json", summary)
        return RunResult(out_dir=out_dir, summary=summary, columns=arrays)

    # what a tank run records; a valley run replaces these (landsurge.runs.valley_simulation)
    steps_one_at_a_time = False

    def _start_records(self) -> None:
        self.columns = {"time_s": [], **{probe.column: [] for probe in self.scene.probes}}
        self.energy_series = []
        self.diagnostics = {name: [] for name in DIAGNOSTIC_COLUMNS}

    def _callbacks(self, out_dir, snapshots) -> list:
        """(schedule, callback(t_nominal), stage name) triples, run in this order whenever due: the outputs, then
        the VTK snapshots."""
        out = [(TimeInterval(self.scene.time.output_interval_s), self._record_output, "outputs")]
        vtk = self._vtk_writer(out_dir, snapshots)
        if vtk is not None:
            out.append((TimeInterval(self.scene.output.snapshot_interval_s), lambda _t: self._snapshot(vtk),
                        "VTK snapshots"))
        return out

    def _vtk_writer(self, out_dir, snapshots):
        if not (snapshots and self.scene.output.snapshot_interval_s):
            return None
        from landsurge.output.vtk import VtkSeriesWriter

        return VtkSeriesWriter(out_dir)

    def _advance(self, t_next: float) -> int:
        """Steps to the first step at or past ``t_next`` in one compiled call; returns the steps taken."""
        return self.solver.advance(t_next - TIME_EPS_S)

    def _after_advance(self) -> None:
        """Checks after each advance (none in a tank)."""

    def _account_advances(self, run_time: float) -> None:
        """The advances' time in the clock: all of it SPH steps in a tank."""
        self.clock.add("SPH steps", run_time, self.solver.n_steps)

    def _run_summary(self) -> dict:
        """Summary keys beyond the water solver's own (none in a tank)."""
        return {}

    def _write_results(self, out_dir) -> None:
        """Result files beyond timeseries, diagnostics and summary (none in a tank)."""

    def _record_output(self, _t_nominal=None) -> None:
        s = self.solver
        self.columns["time_s"].append(s.time_s)
        for name, value in self.sample_probes().items():
            self.columns[name].append(value)
        self._record_energy()
        if self.live is not None:
            self.live.update(self, self.columns)

    def _record_energy(self) -> None:
        energy = self.energy()
        self.energy_series.append(energy)
        self._append_diagnostics(self.diagnostics, energy)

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
            "stop": self.scene.time.stop,
            "stop_reason": f"t_end_s = {self.scene.time.t_end_s:g} s" if s.time_s >= self.scene.time.t_end_s - TIME_EPS_S
            else f"stopped at t = {s.time_s:.4g} s: {status}",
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
