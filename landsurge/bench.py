"""Throughput benchmark: the Zhou dam break scaled to several particle counts.

Compile time (first call, or cache load) is reported separately from run time.  Particle-steps per
second count fluid particles times time steps (each step is two rate evaluations).
"""
from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd

from .scene import load_scene
from .simulation import Simulation
from .validate import study_path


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
        start = time.perf_counter()
        taken = solver.advance(math.inf, max_steps=steps)
        elapsed = time.perf_counter() - start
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
            "threads": numba.get_num_threads(),
        })
    return pd.DataFrame(rows)


def state_bytes(solver) -> int:
    """Memory held by the solver's per-particle and per-cell arrays."""
    return sum(v.nbytes for v in vars(solver).values() if isinstance(v, np.ndarray))
