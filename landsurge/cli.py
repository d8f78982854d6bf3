"""The ``landsurge`` command line: run, validate, bench."""
from __future__ import annotations

import sys
from pathlib import Path

import click

from landsurge.presets import PRESETS

# heavy modules (pydantic, numpy, numba, matplotlib, dask) are imported by the command that needs them, so that
# `landsurge --help` answers at once


def _fail(message: str) -> None:
    click.echo(f"error: {message}", err=True)
    sys.exit(2)


def _fix_threads(threads: int) -> int:
    """--threads N: every run of this process uses N numba threads, at most the usable cores (a warning says
    when N was more)."""
    import os

    from landsurge.runs.threads import THREADS_ENV, usable_cpus

    cores = usable_cpus()
    if threads > cores:
        click.echo(f"warning: --threads {threads} exceeds the {cores} usable CPU core(s) of this machine; "
                   f"oversubscribed parallel loops run far slower than the sharing explains: using {cores}", err=True)
        threads = cores
    os.environ[THREADS_ENV] = str(threads)
    return threads


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="landsurge")
def main():
    """landsurge: landslide impulse waves with a 2D SPH water solver."""


@main.command()
@click.argument("scene_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="result folder (default reports/<scene name>/)")
@click.option("--dx", "dx_m", type=float, default=None, help="particle spacing in metres (overrides resolution.dx_m)")
@click.option("--t-end", "t_end_s", type=float, default=None, help="end time in seconds (overrides time.t_end_s)")
@click.option("--set", "assignments", multiple=True, metavar="KEY=VALUE",
              help="override any scene field by its dotted path, e.g. --set solver.kernel.name=quadratic")
@click.option("--fidelity", type=click.Choice(["screening", "draft", "standard", "fine"]), default=None,
              help="a named resolution instead of a spacing: dx = min(H/40, T/10) / r, r = 0.5, 1, 2 "
              "(screening: the empirical equations only, no SPH)")
@click.option("--target-error", "target_error", type=click.FloatRange(0.0, 1.0, min_open=True), default=None,
              help="relative error wanted (e.g. 0.05): the coarsest spacing the convergence data says meets it")
@click.option("--target-measure", "target_measure", default=None,
              help="the result --target-error applies to (default: all of the reference study's results)")
@click.option("--progress/--no-progress", default=True, help="show a progress bar")
@click.option("--live", is_flag=True, help="watch the run: a matplotlib window, or headless DIR/live.png "
              "rewritten every few seconds (costs at most 5 % of the run time; reported as live_time_s)")
@click.option("--live-every", "live_every_s", type=float, default=3.0, show_default=True,
              help="seconds of wall time between live redraws (at least)")
@click.option("--threads", type=click.IntRange(min=1), default=None,
              help="numba threads (default: this run's share of the usable cores among the landsurge runs on the "
              "machine, rechecked as they start and end); more than the cores is corrected with a warning")
def run(scene_file, out_dir, dx_m, t_end_s, assignments, fidelity, target_error, target_measure, progress, live,
        live_every_s, threads):
    """Run SCENE_FILE and write summary.json, timeseries.csv/.xlsx, probe PNGs and VTK snapshots."""
    from landsurge.scenes.loading import load_scene
    from landsurge.scenes.schema import SceneError

    if threads is not None:
        _fix_threads(threads)

    given = [name for name, v in (("--dx", dx_m), ("--fidelity", fidelity), ("--target-error", target_error))
             if v is not None]
    if len(given) > 1:
        _fail(f"give one of --dx, --fidelity and --target-error (got {' and '.join(given)})")
    if target_measure is not None and target_error is None:
        _fail("--target-measure needs --target-error")
    overrides = list(assignments)
    if dx_m is not None:
        overrides.append((f"resolution.dx_m={dx_m!r}", f"--dx {dx_m:g}"))
    if fidelity is not None:
        overrides.append((f"resolution.fidelity={fidelity}", f"--fidelity {fidelity}"))
    if t_end_s is not None:
        overrides.append((f"time.t_end_s={t_end_s!r}", f"--t-end {t_end_s:g}"))
    try:
        scene = load_scene(scene_file, overrides)
        if target_error is not None:
            scene = _scene_for_target(scene_file, overrides, scene, target_error, target_measure)
    except SceneError as err:
        _fail(str(err))
    from landsurge.workflows.runner import default_out_dir, run_scene

    view = None
    if live:
        from landsurge.runs.live import LiveView

        view = LiveView(out_dir if out_dir is not None else default_out_dir(scene), every_s=live_every_s)
        click.echo("live view: " + ("a matplotlib window" if view.window else f"{view.out_png} (rewritten every "
                                    f"{live_every_s:g} s or more)"))
    result = run_scene(scene, out_dir, progress=progress, live=view)
    s = result.summary
    if s.get("fidelity") == "screening":
        click.echo(f"{scene.name}: {s['status']}; the empirical screening only (no SPH run), {s['run_time_s']:.1f} s; "
                   f"results in {result.out_dir}")
        for line in _screening_lines(s, result.out_dir):
            click.echo(f"  {line}")
    else:
        click.echo(f"{scene.name}: {s['status']}; {s['n_fluid_particles']} fluid + {s['n_wall_particles']} wall "
                   f"particles, {s['n_steps']} steps to t = {s['simulated_time_s']:.4g} s in {s['run_time_s']:.1f} s "
                   f"(+{s['compile_time_s']:.1f} s compile); results in {result.out_dir}")
    if "max_slide_speed_mps" in s:
        def fmt(key, unit):
            value = s.get(key)
            return "n/a" if value is None else f"{value:.3g} {unit}"
        click.echo(f"  slide: max speed {fmt('max_slide_speed_mps', 'm/s')} at {fmt('time_of_max_slide_speed_s', 's')}, "
                   f"distance {fmt('slide_distance_m', 'm')}, impact speed {fmt('impact_speed_mps', 'm/s')}; "
                   f"wave: max amplitude {fmt('max_wave_amplitude_m', 'm')} at x = {fmt('x_of_max_wave_amplitude_m', 'm')}, "
                   f"max height {fmt('max_wave_height_m', 'm')} (one wave, at gauge {s.get('max_wave_height_gauge') or 'n/a'}"
                   f"{_over_slide_note(s, fmt)}), "
                   f"max run-up {fmt('max_runup_m', 'm')}{_runup_note(s)}; "
                   f"fluid inside slide {s['fluid_particles_inside_slide']}, below ground {s['fluid_particles_below_ground']}")
    if s.get("dt_capped_steps"):
        click.echo(f"  note: the requested time step solver.integrator.dt_fixed_s = "
                   f"{scene.solver.integrator.dt_fixed_s:g} s exceeded the stable limit in {s['dt_capped_steps']} of "
                   f"{s['n_steps']} steps; those steps used the stable step (largest taken {s['dt_max_s']:.3g} s)")
    from landsurge.scenes.fidelity import accuracy_lines

    for line in accuracy_lines(scene, s):
        click.echo(f"  {line}")
    if view is not None:
        share = s["live_time_s"] / max(s["run_time_s"], 1e-9)
        click.echo(f"  live view: {view.redraws} redraws, {s['live_time_s']:.2f} s = {100 * share:.1f} % of the run time")
    if not result.ok:
        sys.exit(1)


@main.command()
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=Path("reports/validation"),
              help="report folder (default reports/validation)")
@click.option("--quick", is_flag=True, help="coarser, shorter runs (the CI set); not the published figures")
@click.option("--preset", "presets", multiple=True, type=click.Choice(list(PRESETS)), default=("default",),
              help="solver preset(s) to validate (repeatable)")
def validate(out_dir, quick, presets):
    """Run the validation studies and write one report (table + overlay plots)."""
    from landsurge.workflows.validate import run_validation

    table = run_validation(out_dir, quick=quick, presets=list(presets))
    click.echo(table.to_string(index=False))
    click.echo(f"report: {out_dir / 'validation.md'}")
    if not table["pass"].dropna().astype(bool).all():  # reported rows (None) are not targets
        sys.exit(1)


@main.command()
@click.option("--sizes", default="5000,20000,80000,300000", help="comma-separated fluid particle counts")
@click.option("--steps", default=200, type=int, help="time steps per size")
@click.option("--threads", default=None, type=int, help="numba threads (default: all cores)")
@click.option("--set", "assignments", multiple=True, metavar="KEY=VALUE",
              help="override a scene field, e.g. --set solver.kernel.h_over_dx=1.3 (with --answer: of the main "
              "job, e.g. --set preset=fast)")
@click.option("--out", "out_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="also write the table as CSV")
@click.option("--render", is_flag=True, help="instead: time the free-surface extraction and the snapshot "
              "rendering of a synthetic water body of --render-n particles")
@click.option("--render-n", default=100_000, type=int, show_default=True, help="particles for --render")
@click.option("--scaling", is_flag=True, help="also run the sizes at 1 thread: speed-up and parallel efficiency")
@click.option("--terms", is_flag=True, help="instead: time per particle-step of the dam break with terms switched "
              "off and of the still tank (a scene pays only for what it enables)")
@click.option("--solution", "solution", default=None, metavar="PRESETS",
              help="instead: time to solution, full runs of the dam break and the reservoir landslide at each "
              "fidelity preset (comma-separated, e.g. draft,standard)")
@click.option("--answer", is_flag=True, help="instead: the README's main job end to end in a fresh process, split "
              "into start-up, set-up, compilation (cold and cached), steps, checks, outputs, files, plots, report "
              "and animation")
@click.option("--cold/--no-cold", default=True, show_default=True,
              help="--answer: compile into an empty cache first (the cold figure), then time the job on it")
@click.option("--fairness", is_flag=True, help="instead: the reservoir landslide at draft spacing alone and two "
              "runs at once (sharing the cores, and each on all of them as before): fair is at most 2.3x alone")
def bench(sizes, steps, threads, assignments, out_file, render, render_n, scaling, terms, solution, answer, cold,
          fairness):
    """Dam-break throughput at several particle counts (compile time reported separately)."""
    from landsurge.scenes.schema import SceneError

    if fairness:
        from landsurge.workflows.bench import fairness_benchmark

        table = fairness_benchmark(modes=("shared", "oversubscribed", "passive"))
        click.echo(table.to_string(index=False, formatters={"loop_wall_s": "{:.1f}".format,
                                                            "ratio_to_alone": "{:.2f}".format}))
        if out_file:
            table.to_csv(out_file, index=False)
        return

    if answer:
        from landsurge.workflows.bench import MAIN_JOB_STUDY, answer_breakdown

        r = answer_breakdown(cold=cold, overrides=tuple(assignments))
        table = r["table"]
        click.echo(table.to_string(index=False, formatters={"seconds": "{:.2f}".format, "share": "{:.1%}".format}))
        s = r["summary"]
        click.echo(f"{MAIN_JOB_STUDY}{' with ' + ', '.join(assignments) if assignments else ''}: "
                   f"{s.get('n_fluid_particles')} fluid particles, {s.get('n_steps')} steps to "
                   f"t = {s.get('simulated_time_s') or 0:.4g} s, status {s.get('status')}, run-up "
                   f"{s.get('runup_status')}, {s.get('threads')} thread(s); end to end {r['wall_s']:.1f} s"
                   + (f"; compilation into an empty cache {r['cold_compile_s']:.1f} s" if r["cold_compile_s"]
                      else ""))
        if s.get("stop_reason"):
            click.echo(f"  run ended: {s['stop_reason']}")
        if out_file:
            table.to_csv(out_file, index=False)
        return
    if terms or solution:
        from landsurge.workflows.bench import term_costs, time_to_solution

        if terms:
            table = term_costs(steps=min(steps, 100))
        else:
            table = time_to_solution([p for p in solution.split(",") if p])
        click.echo(table.to_string(index=False))
        if out_file:
            table.to_csv(out_file, index=False)
        return
    if render:
        from landsurge.workflows.bench import bench_render

        r = bench_render(n=render_n)
        click.echo(f"{r['n_particles']} water + {r['n_wall_particles']} wall particles: surface extraction "
                   f"{r['extract_s']:.3f} s, snapshot figure {r['render_s']:.3f} s, total {r['total_s']:.3f} s "
                   f"({r['n_lines']} surface line(s); best of 3)")
        return
    from landsurge.workflows.bench import run_benchmark

    try:
        size_list = [int(s) for s in sizes.split(",") if s]
        if scaling:
            from landsurge.workflows.bench import thread_scaling

            table = thread_scaling(size_list, steps=steps, overrides=list(assignments))
        else:
            table = run_benchmark(size_list, steps=steps, threads=threads, overrides=list(assignments))
    except SceneError as err:
        _fail(str(err))
    click.echo(table.to_string(index=False))
    if out_file:
        table.to_csv(out_file, index=False)


# the values of a screening run (--fidelity screening), summary keys in words: (key, template)
SCREENING_VALUES = (("screen_impact_speed_mps", "impact speed {} m/s"),
                    ("screen_amplitude_max_m", "maximum wave amplitude {} m"),
                    ("screen_wave_height_max_m", "maximum wave height {} m"),
                    ("screen_x_of_max_m", "the maximum {} m from the impact"),
                    ("screen_runup_m", "run-up on the far bank {} m"),
                    ("screen_impulse_product_P", "impulse product parameter P = {}"))


def _screening_lines(summary, out_dir) -> list:
    """What a screening run found, in words: the values, and whether the 2D relations were used inside their
    validity ranges, with the inputs outside them (from screening.json)."""
    import json

    from landsurge.screening.text import validity_verdict

    values = [template.format(f"{summary[key]:.3g}") for key, template in SCREENING_VALUES
              if isinstance(summary.get(key), (int, float)) and not isinstance(summary.get(key), bool)]
    lines = ["empirical estimates: " + ", ".join(values)] if values else []
    try:
        screen = json.loads((Path(out_dir) / "screening.json").read_text())
    except (OSError, ValueError):
        screen = None
    if isinstance(screen, dict) and "inside_validity" in screen:
        verdict = validity_verdict(screen)
    elif summary.get("inside_validity") is not None:
        verdict = "yes" if summary["inside_validity"] else "no"
    else:
        verdict = "not known (no screening.json)"
    lines.append(f"inside the formulas' validity ranges: {verdict}")
    return lines


def _runup_note(summary) -> str:
    """The run-up's status beside its value where it is not a plain peak (valley_simulation.RUNUP_STATUS)."""
    status = summary.get("runup_status")
    notes = {"overtopped": " (OVERTOPPED: the water went over the top of the modelled far bank, so this is a lower "
                           "bound; raise the bank)",
             "not_peaked": " (still rising at the end of the run: run longer)"}
    return notes.get(status, "")


def _over_slide_note(s, fmt) -> str:
    """', over the slide's path; beyond it H at G' where the largest wave height is at a gauge the slide passes
    under (its crest and trough are the slide's passage, not a travelling wave), else ''."""
    from landsurge.runs.wave_records import headline_wave_over_slide

    if not headline_wave_over_slide(s):
        return ""
    far = s.get("max_wave_height_beyond_slide_gauge")
    return ", over the slide's path; beyond it " + (f"{fmt('max_wave_height_beyond_slide_m', 'm')} at gauge {far}"
                                                    if far else "no gauge recorded a whole wave")


def _scene_for_target(scene_file, overrides, scene, target, measure):
    """The scene at the coarsest resolution level the convergence data says meets ``target``."""
    from landsurge.scenes.fidelity import FidelityError, dx_for_level, level_for_target, scene_kind, scene_lengths
    from landsurge.scenes.loading import load_scene
    from landsurge.scenes.schema import SceneError

    try:
        choice = level_for_target(scene_kind(scene), target, measure, scene.solver.model_dump(mode="json"))
    except FidelityError as err:
        raise SceneError(str(err)) from None
    depth, thickness = scene_lengths(scene)
    dx = dx_for_level(depth, thickness, choice["level"])
    picked = load_scene(scene_file, [*overrides, (f"resolution.dx_m={dx!r}", f"--target-error {target:g} (dx = {dx:.4g} m)")])
    preset = f" (preset '{choice['preset']}')" if choice["preset"] else ""
    click.echo(f"target error {100 * target:.3g} % in {', '.join(choice['measures'])}: the convergence study of "
               f"{choice['study']} meets it at resolution level r = {choice['level']:g}{preset} with "
               f"{100 * choice['error']:.2g} %; this scene runs at dx = {dx:.4g} m")
    return picked


# study commands: batches of cases, case tables, convergence, reports, screening


@main.command("batch")
@click.argument("table", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="batch folder (default reports/<table stem>/)")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="cases run at once (default: the number of cores; with --scheduler: the cluster's threads)")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="run on a running Dask cluster, e.g. tcp://10.0.0.5:8786 (needs a shared file system)")
@click.option("--progress/--no-progress", default=True, help="show the batch bar and the per-case solver bars")
@click.option("--plots/--no-plots", default=True,
              help="write each case's PNG figures and report.pdf, and the batch report.pdf")
@click.option("--force", is_flag=True, help="rerun every case, even the unchanged ones")
@click.option("--threads", type=click.IntRange(min=1), default=None,
              help="numba threads per case (default: each run's share of the cores among the landsurge runs on "
              "the machine); workers x threads above the cores is corrected with a warning")
@click.option("--animation/--no-animation", default=True,
              help="each case's particle animation in its report (--no-animation: `landsurge report CASE_DIR` "
              "makes it later)")
def batch_command(table, out_dir, workers, scheduler, progress, plots, force, threads, animation):
    """Run every row of TABLE (.xlsx or .csv) as a case; summary.csv/.xlsx in the batch folder.

    The table has a case_id column, a base scene (a base_scene column, or a 'settings' sheet with a
    'base_scene | path' row; relative to the table's folder) and one column per scene field to vary,
    named by its dotted path (slide.friction_angle_deg, valley.water_level_m, ...) or an alias
    (dx_m, t_end_s, water.level_m).  Empty cells keep the base scene's value.  Unchanged cases that
    ended ok are skipped on a rerun.  Exit code 0: all ok; 1: a case failed; 2: table error.
    """
    import signal

    from landsurge.workflows.batch import run_batch
    from landsurge.workflows.table import TableError

    previous = None
    if hasattr(signal, "SIGTERM"):
        def _terminate(signum, frame):
            raise KeyboardInterrupt

        try:
            previous = signal.signal(signal.SIGTERM, _terminate)
        except ValueError:  # not the main thread
            previous = None
    try:
        result = run_batch(table, out_dir, workers=workers, scheduler=scheduler, progress=progress, plots=plots,
                           force=force, echo=click.echo, threads=threads, animation=animation)
    except TableError as err:
        _fail(str(err))
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    if result.interrupted:
        sys.exit(130)
    sys.exit(result.exit_code)


@main.command("template")
@click.argument("scene_file", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("table_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--force", is_flag=True, help="overwrite TABLE_FILE if it exists")
def template_command(scene_file, table_file, force):
    """Write a case table (TABLE_FILE, .xlsx) for SCENE_FILE: sheet 'cases' with one example row of the
    scene's values, 'columns' documenting every settable column, 'settings' with the base scene."""
    from landsurge.scenes.schema import SceneError
    from landsurge.workflows.table import ALIASES, write_template

    if table_file.exists() and not force:
        _fail(f"{table_file} exists (use --force to overwrite it)")
    if table_file.suffix.lower() not in (".xlsx", ".csv"):
        _fail(f"{table_file}: the table must be .xlsx (or .csv)")
    try:
        write_template(scene_file, table_file)
    except SceneError as err:
        _fail(str(err))
    click.echo(f"template: {table_file} (sheets cases, columns, settings; base scene {scene_file}); "
               f"aliases: {', '.join(f'{k} = {v}' for k, v in ALIASES.items())}")


@main.command("convergence")
@click.argument("scene_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--levels", default=4, show_default=True, type=click.IntRange(2, 8), help="number of spacings")
@click.option("--dx-coarse", "dx_coarse", type=float, default=None,
              help="spacing of the coarsest level in metres (default: the scene's dx is the finest level)")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="result folder (default reports/convergence/<scene name>/)")
@click.option("--set", "assignments", multiple=True, metavar="KEY=VALUE", help="override a scene field")
@click.option("--force", is_flag=True, help="rerun levels that already have a finished run")
@click.option("--plots/--no-plots", default=True, help="plots and report.pdf of each level's run")
@click.option("--progress/--no-progress", default=True)
def convergence_command(scene_file, levels, dx_coarse, out_dir, assignments, force, plots, progress):
    """Run SCENE_FILE at LEVELS successively halved spacings; write convergence.csv/.xlsx/.json/.md/.png."""
    from landsurge.scenes.schema import SceneError
    from landsurge.workflows.convergence import markdown, run_convergence

    try:
        result = run_convergence(scene_file, out_dir, levels=levels, dx_coarse=dx_coarse, overrides=assignments,
                                 force=force, plots=plots, progress=progress, echo=click.echo)
    except SceneError as err:
        click.echo(f"error: {err}", err=True)
        sys.exit(2)
    out = Path(out_dir) if out_dir is not None else Path("reports") / "convergence" / result["scene"]
    click.echo(markdown(result))
    click.echo(f"written: {out / 'convergence.csv'}, convergence.xlsx, convergence.json, convergence.md, convergence.png")
    if any(lv.get("status") != "ok" for lv in result["levels"]):
        sys.exit(1)


@main.command("report")
@click.argument("result_dir", type=click.Path(file_okay=False, path_type=Path))
@click.option("--no-animation", is_flag=True, help="skip the particle animation (case folders)")
def report_command(result_dir, no_animation):
    """Rebuild the PDF report of a case folder (summary.json + scene.json) or of a batch folder (batch.json)
    from its result files, without rerunning anything."""
    from landsurge.reports.batch_report import build_batch_report
    from landsurge.reports.case import build_case_report

    result_dir = Path(result_dir)
    if (result_dir / "batch.json").is_file():
        if not (result_dir / "summary.csv").is_file():
            click.echo(f"error: {result_dir} is a batch folder without summary.csv (no case has finished yet)",
                       err=True)
            sys.exit(2)
        pdf = build_batch_report(result_dir)
    elif (result_dir / "summary.json").is_file() and (result_dir / "scene.json").is_file():
        pdf = build_case_report(result_dir, animation=not no_animation)
    else:
        click.echo(f"error: {result_dir} is neither a case result folder (summary.json and scene.json) nor a "
                   "batch folder (batch.json and summary.csv)", err=True)
        sys.exit(2)
    click.echo(f"report: {pdf}")


def _option(field, help_text):
    return click.option("--" + field.replace("_", "-"), field, type=float, default=None, help=help_text)


@main.command("screen")
@click.argument("scene_file", required=False, type=click.Path(dir_okay=False))
@_option("slide_speed_mps", "slide impact speed Vs (m/s)")
@_option("slide_volume_m3", "slide volume V (m^3)")
@_option("slide_thickness_m", "slide thickness s (m)")
@_option("slide_width_m", "slide width b (m)")
@_option("slide_density_kgm3", "slide bulk density (kg/m^3)")
@_option("slope_angle_deg", "slide impact (slope) angle alpha (deg, 0-90)")
@_option("water_depth_m", "still water depth h (m)")
@_option("distance_m", "distance x (2D) / radial distance r (3D) from the impact (m)")
@_option("angle_deg", "3D wave propagation angle gamma (deg, 0 = slide direction)")
@_option("far_bank_angle_deg", "far-bank (run-up) slope angle beta (deg, 0-90)")
@click.option("--3d/--no-3d", "three_d", default=None,
              help="print the manual's 3D relations (a slide into a wide basin); default: off for a scene file "
              "(a 2D cross-section), on for a slide given by flags")
@click.option("--json", "as_json", is_flag=True, help="print the full result as JSON")
def screening_command(scene_file, as_json, three_d, **values):
    """Empirical impulse-wave screening (Heller et al. 2009; Evers et al. 2019) of SCENE_FILE or of the given
    slide; flags override the values derived from the scene."""
    import dataclasses
    import json
    import math

    from landsurge.scenes.loading import load_scene
    from landsurge.scenes.schema import SceneError
    from landsurge.screening.adapter import scene_inputs
    from landsurge.screening.equations import ScreeningInputError, ScreeningInputs, _finite, screen
    from landsurge.screening.text import CLI_FIELDS, REQUIRED_WITHOUT_SCENE, flag, format_table

    info = {}
    given = {k: v for k, v in values.items() if v is not None}
    if scene_file is not None:
        try:
            scene = load_scene(scene_file)
            base, info = scene_inputs(scene)
        except SceneError as err:
            click.echo(f"error: {err}", err=True)
            raise SystemExit(2)
        if not math.isfinite(base.slide_speed_mps):
            raise click.UsageError("the scene gives no finite impact speed")
        try:
            inputs = dataclasses.replace(base, **given)
        except TypeError as err:  # pragma: no cover
            raise click.UsageError(str(err))
        if given:
            info["overridden"] = sorted(flag(k) for k in given)
    else:
        missing = [flag(k) for k in REQUIRED_WITHOUT_SCENE if k not in given]
        if missing:
            raise click.UsageError("without a scene file these flags are required: " + ", ".join(missing))
        inputs = ScreeningInputs(**{k: v for k, v in given.items()})
    try:
        result = screen(inputs)
    except ScreeningInputError as err:
        name = flag(err.field) if err.field in CLI_FIELDS else err.field
        raise click.UsageError(f"{name}: {err.detail}")
    result.update(_finite(info))
    if info:
        result["impact_speed_mps"] = result["inputs"]["slide_speed_mps"]
        if "distance_m" in given:
            result["distance_basis"] = "given (--distance-m overrides the scene's)"
    if as_json:
        click.echo(json.dumps(result, indent=2))
    else:
        click.echo(format_table(result, three_d=(scene_file is None) if three_d is None else three_d))


if __name__ == "__main__":  # pragma: no cover
    main()
