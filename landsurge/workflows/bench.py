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
            errs = expected_errors(scene_kind(scene), scene_level(scene), solver=scene.solver.model_dump(mode="json"))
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


# the README's main job, which `bench --answer` times end to end
MAIN_JOB_STUDY = "reservoir_landslide"


def _answer_child(scene_file: str, out_dir: str, result_json: str, compile_only: bool, overrides=()) -> None:
    """The main job in a fresh process (the one `landsurge run` would be): start-up (imports, scene), the run
    with its clock, the plots, the report and the animation; the stages' seconds go to ``result_json``.
    ``compile_only``: set-up and compilation, nothing else (the cold-cache figure)."""
    entered = time.time()
    start = time.perf_counter()
    import json
    from pathlib import Path

    from landsurge.runs.timing import StageClock
    from landsurge.workflows.runner import run_scene

    scene = load_scene(Path(scene_file), ["output.progress=false", *overrides])
    clock = StageClock()
    clock.add("scene", time.perf_counter() - start)
    summary = {}
    if compile_only:
        from landsurge.runs.valley_simulation import ValleySimulation

        sim = ValleySimulation(scene)
        clock.merge(sim.clock)
        clock.add("compilation", sim.solver.compile())
    else:
        summary = run_scene(scene, Path(out_dir), progress=False, clock=clock).summary
    Path(result_json).write_text(json.dumps({
        "entered_epoch_s": entered, "seconds": clock.seconds, "calls": clock.calls,
        "summary": {k: summary.get(k) for k in ("status", "n_fluid_particles", "n_wall_particles", "n_steps",
                                                "simulated_time_s", "run_time_s", "loop_wall_time_s",
                                                "particle_steps_per_s", "threads", "runup_status", "stop_reason",
                                                "max_runup_m", "time_of_max_runup_s")}}))


def answer_breakdown(study: str = MAIN_JOB_STUDY, *, cold: bool = True, out_dir=None, overrides=()) -> dict:
    """Where the time of an answer goes: the README's main job (``landsurge run studies/<study>.yaml``) end to
    end, in a fresh process with its own compilation cache, split into its stages (runs.timing).  With
    ``cold``, first a process with an empty cache compiles the time loop (the first run on a machine), then the
    timed job loads it from the cache; without, the job's compilation is whatever the cache gives.  Returns
    {"table": DataFrame of stage, seconds, share, calls; "wall_s", "cold_compile_s", "summary"}.  ``overrides``:
    scene assignments (key=value), for a shorter job."""
    import json
    import os
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    scene_file = str(study_path(study))
    with tempfile.TemporaryDirectory(prefix="landsurge_answer_") as tmp:
        env = dict(os.environ)
        if cold:  # an empty cache of its own, filled by the first process, loaded by the timed one
            env["NUMBA_CACHE_DIR"] = str(Path(tmp) / "numba_cache")
        out = str(Path(out_dir) if out_dir is not None else Path(tmp) / "run")
        cold_s = None

        def child(compile_only):
            result = str(Path(tmp) / f"stages_{int(compile_only)}.json")
            code = (f"from landsurge.workflows.bench import _answer_child; "
                    f"_answer_child({scene_file!r}, {out!r}, {result!r}, {compile_only!r}, {list(overrides)!r})")
            spawned = time.time()
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], env=env, check=True)
            wall = time.perf_counter() - t0
            data = json.loads(Path(result).read_text())
            data["start_up_s"] = data["entered_epoch_s"] - spawned
            return wall, data

        if cold:
            _, first = child(True)
            cold_s = first["seconds"].get("compilation")
        wall, data = child(False)
    seconds = {"start-up (interpreter, imports)": data["start_up_s"], **data["seconds"]}
    calls = {"start-up (interpreter, imports)": 1, **data["calls"]}
    seconds["exit"] = max(wall - sum(seconds.values()), 0.0)
    calls["exit"] = 1
    rows = [{"stage": name, "seconds": s, "share": s / wall, "calls": calls.get(name, 0)}
            for name, s in seconds.items()]
    rows.append({"stage": "end to end", "seconds": wall, "share": 1.0, "calls": 1})
    return {"table": pd.DataFrame(rows), "wall_s": wall, "cold_compile_s": cold_s, "summary": data["summary"]}


# the case `bench --fairness` runs alone and two at once: the reservoir landslide at draft spacing
FAIRNESS_STUDY = "reservoir_landslide"
FAIRNESS_OVERRIDES = ("resolution.fidelity=draft",)


def _fairness_child(scene_file: str, overrides: list, out_dir: str, result_json: str) -> None:
    """One run of the fairness benchmark (no plots, snapshots or report): its loop's wall time and threads."""
    import json
    from pathlib import Path

    from landsurge.workflows.runner import run_scene

    scene = load_scene(Path(scene_file), ["output.progress=false", *overrides])
    start = time.perf_counter()
    s = run_scene(scene, Path(out_dir), progress=False, snapshots=False, plots=False).summary
    Path(result_json).write_text(json.dumps({"wall_s": time.perf_counter() - start, "status": s.get("status"),
                                             "loop_wall_time_s": s.get("loop_wall_time_s"),
                                             "threads_min": s.get("threads_min"), "threads_max": s.get("threads_max"),
                                             "concurrent_runs_max": s.get("concurrent_runs_max")}))


def fairness_benchmark(study: str = FAIRNESS_STUDY, overrides=FAIRNESS_OVERRIDES, *,
                       modes=("shared", "oversubscribed")) -> pd.DataFrame:
    """Two runs started together against one alone, in separate processes (compiled code from the cache, warmed
    by a first run): the loop's wall time of each, and its ratio to the run alone.  Modes: ``shared`` (the
    default: each run takes its share of the cores among the landsurge runs, landsurge.runs.threads),
    ``oversubscribed`` (each fixed at all the usable cores, as every run did before the sharing) and
    ``passive`` (oversubscribed, with OpenMP's waiting threads sleeping instead of spinning:
    OMP_WAIT_POLICY=PASSIVE).  Fair means two at once take at most 2.3 times the time alone."""
    import json
    import os
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    from landsurge.runs.threads import THREADS_ENV, usable_cpus

    scene_file = str(study_path(study))
    cores = usable_cpus()
    rows = []
    with tempfile.TemporaryDirectory(prefix="landsurge_fairness_") as tmp:
        def start(tag, env):
            result = str(Path(tmp) / f"{tag}.json")
            code = (f"from landsurge.workflows.bench import _fairness_child; "
                    f"_fairness_child({scene_file!r}, {list(overrides)!r}, {str(Path(tmp) / tag)!r}, {result!r})")
            return subprocess.Popen([sys.executable, "-c", code], env=env), result

        def finish(procs):
            out = []
            for proc, result in procs:
                if proc.wait() != 0:
                    raise RuntimeError(f"a fairness run failed (exit code {proc.returncode})")
                out.append(json.loads(Path(result).read_text()))
            return out

        base = dict(os.environ)
        base.pop(THREADS_ENV, None)
        base["LANDSURGE_ACTIVE_RUNS_DIR"] = str(Path(tmp) / "active")  # these runs share with each other only
        finish([start("warm", base)])  # compiles into the cache, so that every timed run loads it
        alone = finish([start("alone", base)])[0]
        rows.append({"mode": "alone", "run": 1, "loop_wall_s": alone["loop_wall_time_s"], "ratio_to_alone": 1.0,
                     "threads": f"{alone['threads_min']}-{alone['threads_max']}", "status": alone["status"]})
        for mode in modes:
            env = dict(base)
            if mode in ("oversubscribed", "passive"):
                env[THREADS_ENV] = str(cores)
            if mode == "passive":
                env["OMP_WAIT_POLICY"] = "PASSIVE"
            pair = finish([start(f"{mode}_a", env), start(f"{mode}_b", env)])
            for k, r in enumerate(pair, 1):
                rows.append({"mode": mode, "run": k, "loop_wall_s": r["loop_wall_time_s"],
                             "ratio_to_alone": r["loop_wall_time_s"] / alone["loop_wall_time_s"],
                             "threads": f"{r['threads_min']}-{r['threads_max']}", "status": r["status"]})
    return pd.DataFrame(rows)
