"""Throughput benchmark: the Zhou dam break scaled to several particle counts.

Compile time (first call, or cache load) is reported separately from run time.  Particle-steps per
second count fluid particles times time steps (each step is two rate evaluations).
"""
from __future__ import annotations

import io
import math
import time

import numpy as np
import pandas as pd

from landsurge.scenes.loading import load_scene
from landsurge.runs.simulation import Simulation
from landsurge.workflows.validate import study_path


def dx_for_particles(n_fluid: int, area=1.2 * 0.6) -> float:
    return math.sqrt(area / n_fluid)


def run_benchmark(sizes, steps=200, threads=None, overrides=()) -> pd.DataFrame:
    import numba

    if threads:
        numba.set_num_threads(int(threads))
    rows = []
    for n in sizes:
        dx = dx_for_particles(n)
        scene = load_scene(study_path("dam_break_zhou"), [f"resolution.dx_m={dx!r}", "output.snapshot_interval_s=null",
                                                          "output.progress=false", *overrides])
        sim = Simulation(scene)
        solver = sim.solver
        compile_s = solver.compile()
        # a few steps to let the flow start, then the timed steps
        solver.advance(math.inf, max_steps=10)
        builds = solver.list_builds
        start = time.perf_counter()
        taken = solver.advance(math.inf, max_steps=steps)
        elapsed = time.perf_counter() - start
        builds = solver.list_builds - builds
        total_particles = sim.n_fluid + sim.n_wall
        rows.append({
            "fluid_particles": sim.n_fluid,
            "wall_particles": sim.n_wall,
            "dx_m": dx,
            "h_over_dx": scene.solver.kernel.h_over_dx,
            "steps": taken,
            "run_time_s": elapsed,
            "compile_time_s": compile_s,
            "particle_steps_per_s": sim.n_fluid * taken / elapsed,
            "time_per_step_ms": 1000.0 * elapsed / max(taken, 1),
            "time_per_step_per_particle_ns": 1e9 * elapsed / max(taken, 1) / total_particles,
            "bytes_per_particle": state_bytes(solver) / total_particles,
            "list_builds_per_step": builds / max(taken, 1),
            "threads": numba.get_num_threads(),
        })
    return pd.DataFrame(rows)


def state_bytes(solver) -> int:
    """Memory held by the solver's per-particle and per-cell arrays."""
    return sum(v.nbytes for v in vars(solver).values() if isinstance(v, np.ndarray))


def thread_scaling(sizes, steps=200, overrides=()) -> pd.DataFrame:
    """The throughput table at 1 thread and at every thread numba has: speed-up and parallel efficiency."""
    import numba

    most = int(numba.config.NUMBA_NUM_THREADS)
    tables = [run_benchmark(sizes, steps=steps, threads=t, overrides=overrides) for t in sorted({1, most})]
    numba.set_num_threads(most)
    out = pd.concat(tables, ignore_index=True)
    one = out[out["threads"] == 1].set_index("fluid_particles")["particle_steps_per_s"]
    out["speedup_vs_1_thread"] = [r.particle_steps_per_s / one.get(r.fluid_particles, math.nan)
                                  for r in out.itertuples()]
    out["parallel_efficiency"] = out["speedup_vs_1_thread"] / out["threads"]
    return out


# the cases of the "model only what a scene needs" comparison: (label, study, overrides)
TERM_CASES = [
    ("dam break, default", "dam_break_zhou", []),
    ("dam break, no viscosity", "dam_break_zhou", ["solver.viscosity.name=none"]),
    ("dam break, no density diffusion", "dam_break_zhou", ["solver.density_diffusion.name=none"]),
    ("dam break, fourtakas diffusion", "dam_break_zhou", ["solver.density_diffusion.name=fourtakas"]),
    ("still tank, default", "still_tank", []),
]


def term_costs(n_fluid=20_000, steps=100, repeats=5) -> pd.DataFrame:
    """Time per particle-step of scenes that enable different terms, at about the same particle count: a
    term a scene switches off, or water at rest, must not cost more per particle than the dam break.  The cases
    are timed in turn, ``repeats`` blocks of ``steps`` steps each, and each keeps its fastest block (timings on
    a shared virtual machine vary by 20 %; interleaving exposes every case to the same noise).  The cost is
    given per particle, per water particle and per wet particle (water, and walls with water near them)."""
    from landsurge.sph.layout import S_DRY_WALLS

    sims = []
    for label, study, over in TERM_CASES:
        scene0 = load_scene(study_path(study), ["output.snapshot_interval_s=null"])
        area = sum((b.x_max_m - b.x_min_m) * (b.y_max_m - b.y_min_m) for b in scene0.water.blocks)
        dx = math.sqrt(area / n_fluid)
        scene = load_scene(study_path(study), [f"resolution.dx_m={dx!r}", "output.snapshot_interval_s=null",
                                               "output.progress=false", *over])
        sim = Simulation(scene)
        sim.solver.compile()
        sim.solver.advance(math.inf, max_steps=10)
        sims.append((label, sim))
    best = [math.inf] * len(sims)
    for _ in range(max(repeats, 1)):
        for k, (_, sim) in enumerate(sims):
            start = time.perf_counter()
            done = sim.solver.advance(math.inf, max_steps=steps)
            best[k] = min(best[k], (time.perf_counter() - start) / max(done, 1))
    rows = []
    for (label, sim), per_step in zip(sims, best):
        n = sim.n_fluid + sim.n_wall
        rows.append({"case": label, "fluid_particles": sim.n_fluid, "wall_particles": sim.n_wall,
                     "dry_wall_particles": int(sim.solver.scalars[S_DRY_WALLS]), "steps": steps,
                     "best_time_per_step_ms": 1e3 * per_step, "ns_per_particle_step": 1e9 * per_step / n,
                     "ns_per_fluid_particle_step": 1e9 * per_step / sim.n_fluid,
                     # per particle with water near it: the dam break's dry walls cost almost nothing, and the
                     # still tank has a third more wet wall per water particle
                     "ns_per_wet_particle_step": 1e9 * per_step / (n - int(sim.solver.scalars[S_DRY_WALLS]))})
    return pd.DataFrame(rows)


def time_to_solution(presets=("draft", "standard"), studies=("dam_break_zhou", "reservoir_landslide"),
                     out_dir="reports/bench_solution") -> pd.DataFrame:
    """Full runs of each study at each fidelity preset: particles, steps, run and compile time, and the
    expected error of the preset from the shipped convergence data."""
    from pathlib import Path

    from landsurge.scenes.fidelity import expected_errors, format_error, scene_kind, scene_level
    from landsurge.workflows.runner import run_scene

    rows = []
    for study in studies:
        for preset in presets:
            scene = load_scene(study_path(study), [f"resolution.fidelity={preset}", "output.snapshot_interval_s=null"])
            start = time.perf_counter()
            result = run_scene(scene, Path(out_dir) / f"{study}_{preset}", progress=False, snapshots=False,
                               plots=False)
            wall = time.perf_counter() - start
            s = result.summary
            errs = expected_errors(scene_kind(scene), scene_level(scene))
            rows.append({"study": study, "preset": preset, "dx_m": scene.resolution.dx_m,
                         "fluid_particles": s.get("n_fluid_particles"), "steps": s.get("n_steps"),
                         "simulated_time_s": s.get("simulated_time_s"), "run_time_s": s.get("run_time_s"),
                         "compile_time_s": s.get("compile_time_s"), "wall_time_s": wall, "status": s.get("status"),
                         "expected_error": "; ".join(f"{e['label']} {format_error(e)}" for e in errs)})
    return pd.DataFrame(rows)


def bench_render(n=100_000, repeats=3) -> dict:
    """Time the free-surface extraction and the rendering of one snapshot figure (particles coloured by
    speed, ground, surface line; PNG at the report's resolution) on a synthetic water body of about n
    particles. Returns seconds (best of ``repeats``) and the sizes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from landsurge.reports.panels import draw_particles
    from landsurge.runs.surface import free_surface_lines, synthetic_water_body

    data = synthetic_water_body(n)
    fluid = data["kind"] == 0
    solid = (data["x"][~fluid], data["z"][~fluid])
    extract, render = [], []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        lines = free_surface_lines(data["x"][fluid], data["z"][fluid], data["spacing_m"], solid=solid)
        t1 = time.perf_counter()
        fig = Figure(figsize=(10.0, 3.6))
        FigureCanvasAgg(fig)
        ax = fig.add_subplot(111)
        pad = 3.0 * data["spacing_m"]
        limits = ((data["x"].min() - pad, data["x"].max() + pad), (data["z"].min() - pad, data["z"].max() + pad))
        draw_particles(ax, data, lines=lines, vmax=float(data["speed"].max()), colorbar=True, light=True,
                       spacing=data["spacing_m"], limits=limits)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=150)
        t2 = time.perf_counter()
        extract.append(t1 - t0)
        render.append(t2 - t1)
    return {"n_particles": int(fluid.sum()), "n_wall_particles": int((~fluid).sum()), "n_lines": len(lines),
            "extract_s": min(extract), "render_s": min(render), "total_s": min(extract) + min(render)}
