"""Run one scene into a result folder: resolved scene, results, plots."""
from __future__ import annotations

import json
from pathlib import Path

from .output.files import atomic_write_text
from .scene import Scene
from .simulation import RunResult, Simulation


def default_out_dir(scene: Scene) -> Path:
    return Path("reports") / scene.name


def run_scene(scene: Scene, out_dir=None, *, progress=None, snapshots=True, plots=True) -> RunResult:
    """Build, run and plot a scene; the resolved scene is written first, so results are always traceable."""
    out_dir = Path(out_dir) if out_dir is not None else default_out_dir(scene)
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out_dir / "scene.json", json.dumps(scene.model_dump(mode="json"), indent=2))
    if scene.valley is not None:
        from .valley_simulation import ValleySimulation

        result = ValleySimulation(scene).run(out_dir, progress=progress, snapshots=snapshots)
        if plots:
            from .landslide_plots import plot_valley_results

            plot_valley_results(out_dir)
        return result
    result = Simulation(scene).run(out_dir, progress=progress, snapshots=snapshots)
    if plots:
        from .probe_plots import plot_probes

        plot_probes(out_dir)
    return result
