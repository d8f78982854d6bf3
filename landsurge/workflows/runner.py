"""Run one scene into a result folder: resolved scene, results, plots."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from landsurge.output.files import atomic_write_text, to_json_safe
from landsurge.scenes.schema import Scene
from landsurge.runs.simulation import RunResult, Simulation
from landsurge.runs.timing import StageClock, stage


def default_out_dir(scene: Scene) -> Path:
    return Path("reports") / scene.name


def run_scene(scene: Scene, out_dir=None, *, progress=None, snapshots=True, plots=True, live=None,
              clock: StageClock | None = None, animation: bool = True) -> RunResult:
    """Build, run and plot a scene; the resolved scene is written first, so results are always traceable.
    ``live``: a :class:`landsurge.runs.live.LiveView` to watch it.  ``clock``: a
    :class:`landsurge.runs.timing.StageClock` that receives the wall time of every stage, the run's own (set-up,
    compilation, steps, checks, outputs, result files) and the screening, plots, report and animation.
    ``animation``: False builds the report without the particle animation (``landsurge report DIR`` makes it)."""
    out_dir = Path(out_dir) if out_dir is not None else default_out_dir(scene)
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out_dir / "scene.json", json.dumps(scene.model_dump(mode="json"), indent=2))
    if scene.resolution.fidelity == "screening":
        return run_screening_only(scene, out_dir, report=plots)
    if scene.valley is not None:
        from landsurge.runs.valley_simulation import ValleySimulation

        pre_run = []
        if scene.slide is not None:
            with stage(clock, "screening"):
                bank = far_bank_warning(scene, write_screening(scene, out_dir))
            if bank:
                print(f"warning: {bank}", file=sys.stderr)
                pre_run.append(bank)
        simulation = ValleySimulation(scene)
        result = simulation.run(out_dir, progress=progress, snapshots=snapshots, live=live)
        result.summary["pre_run_warnings"] = pre_run
    else:
        simulation = Simulation(scene)
        result = simulation.run(out_dir, progress=progress, snapshots=snapshots, live=live)
    if clock is not None:
        clock.merge(simulation.clock)
    with stage(clock, "summary"):
        annotate_resolution(scene, out_dir, result.summary)
    if plots:
        with stage(clock, "plots"):
            if scene.valley is not None:
                from landsurge.reports.landslide_plots import plot_valley_results

                plot_valley_results(out_dir)
            else:
                from landsurge.reports.probe_plots import plot_probes

                plot_probes(out_dir)
        _report(out_dir, clock, animation=animation)
    return result


def _report(out_dir, clock: StageClock | None = None, animation: bool = True) -> None:
    """report.pdf of a finished run; a report that cannot be built never loses the run's results: the
    reason goes to report_error.txt and stderr, and `landsurge report DIR` retries.  With a clock: its
    "animation" and "report" stages."""
    import sys
    import time
    import traceback

    from landsurge.reports.case import build_case_report

    start = time.perf_counter()
    before = clock.seconds.get("animation", 0.0) if clock is not None else 0.0
    try:
        build_case_report(out_dir, clock=clock, animation=animation)
        if clock is not None:
            clock.add("report", time.perf_counter() - start - (clock.seconds.get("animation", 0.0) - before))
        (Path(out_dir) / "report_error.txt").unlink(missing_ok=True)
    except Exception as err:
        atomic_write_text(Path(out_dir) / "report_error.txt", traceback.format_exc())
        print(f"warning: report.pdf of {out_dir} not built ({type(err).__name__}: {err}); "
              f"see report_error.txt", file=sys.stderr)


# the far bank should rise at least this many times the screening's run-up estimate above the still water: the SPH
# waves of the shipped slope-profile study are 2-2.5 times the screening's amplitude (docs: studies)
BANK_OVER_SCREENING_RUNUP = 2.5


def far_bank_warning(scene: Scene, screening: dict) -> str | None:
    """A warning, before the run, when the modelled far bank may be too low for the scene's own wave: its crest
    above the still water under BANK_OVER_SCREENING_RUNUP times the screening's larger run-up estimate.  A run
    whose water goes over the top of the bank reports its run-up as a lower bound (runup_status 'overtopped')."""
    valley = scene.valley
    if valley is None or valley.absorbing_end is not None or not isinstance(screening, dict):
        return None
    estimates = [v for v in (screening.get("runup_m"), screening.get("synolakis_runup_m"))
                 if isinstance(v, (int, float)) and v > 0]
    if not estimates:
        return None
    runup = max(estimates)
    x_end, z_end = valley.profile_m[-1]
    crest = float(z_end) - valley.water_level_m
    if crest >= BANK_OVER_SCREENING_RUNUP * runup:
        return None
    return (f"the far bank's crest (x = {x_end:g} m) is {crest:.3g} m above the still water, less than "
            f"{BANK_OVER_SCREENING_RUNUP:g} times the screening's run-up estimate of {runup:.3g} m (SPH waves are "
            f"often 2-2.5 times the screening's): the water may go over the top of the model, and a run-up that "
            f"reaches it is only a lower bound; extend valley.profile_m up the far bank to at least "
            f"z = {valley.water_level_m + BANK_OVER_SCREENING_RUNUP * runup:.4g} m")


def write_screening(scene: Scene, out_dir) -> dict:
    """screening.json: the empirical impulse-wave estimate of the scene (Heller et al. 2009), written before
    the SPH run so that it exists also when the run fails.  A scene the equations cannot describe gets
    {"error": reason} instead of numbers."""
    from landsurge.screening.adapter import screen_scene

    try:
        result = screen_scene(scene)
    except Exception as err:  # the screening must never stop the SPH run
        result = {"error": f"{type(err).__name__}: {err}"}
    atomic_write_text(Path(out_dir) / "screening.json", json.dumps(to_json_safe(result), indent=2))
    return result


def annotate_resolution(scene: Scene, out_dir, summary: dict) -> dict:
    """Add the run's resolution level, preset and expected errors (landsurge.scenes.fidelity) to summary.json."""
    from landsurge.scenes.fidelity import (expected_errors, level_of, preset_for_level, scene_kind, scene_lengths,
                                           solver_differences)
    from landsurge.output.files import write_summary_json

    import numba

    depth, thickness = scene_lengths(scene)
    dx = scene.resolution.dx_m
    level = level_of(depth, thickness, dx)
    summary.setdefault("threads", numba.get_num_threads())  # a run reports the threads it ran with
    summary["fidelity"] = scene.resolution.fidelity or preset_for_level(level)
    summary["resolution_level"] = level
    summary["water_depth_over_dx"] = depth / dx
    summary["slide_thickness_over_dx"] = None if thickness is None else thickness / dx
    summary["expected_errors"] = {e["key"]: {"error": e["error"], "qualifier": e["qualifier"],
                                             "against": e["reference_kind"], "study": e["study"],
                                             **({"not_converged": e["not_converged"], "direction": e["direction"]}
                                                if e.get("not_converged") else {})}
                                  for e in expected_errors(scene_kind(scene), level,
                                                           scene.slide.mode if scene.slide is not None else None,
                                                           scene.solver.model_dump(mode="json"))}
    # the expected errors hold for the solver they were measured with: say where this run's differs
    summary["expected_errors_solver_differences"] = solver_differences(scene) if summary["expected_errors"] else []
    write_summary_json(Path(out_dir) / "summary.json", summary)
    return summary


def run_screening_only(scene: Scene, out_dir, *, report=True) -> RunResult:
    """Fidelity 'screening': the empirical impulse-wave equations only (seconds, no SPH).  summary.json holds
    the screening values under screen_* keys; the SPH result keys are absent, so no screening number can pass
    for an SPH one."""
    import time

    from landsurge.output.files import write_summary_json

    start = time.perf_counter()
    screen = write_screening(scene, out_dir)
    elapsed = time.perf_counter() - start
    summary = {"status": "ok" if "error" not in screen else f"screening failed: {screen['error']}",
               "fidelity": "screening", "method": "empirical screening (Heller, Hager & Minor 2009; Evers et al. "
               "2019); no SPH run", "n_fluid_particles": 0, "n_wall_particles": 0, "n_steps": 0,
               "simulated_time_s": 0.0, "run_time_s": elapsed, "compile_time_s": 0.0,
               "inside_validity": screen.get("inside_validity")}
    for key, name in (("impact_speed_mps", "screen_impact_speed_mps"), ("amplitude_max_m", "screen_amplitude_max_m"),
                      ("wave_height_max_m", "screen_wave_height_max_m"), ("x_of_max_m", "screen_x_of_max_m"),
                      ("runup_m", "screen_runup_m"), ("P", "screen_impulse_product_P")):
        if key in screen:
            summary[name] = screen[key]
    write_summary_json(Path(out_dir) / "summary.json", summary)
    if report:
        _report(out_dir)
    return RunResult(Path(out_dir), summary)
