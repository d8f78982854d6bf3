"""Batch studies: one scene run per row of a case table, in parallel, with a summary table.

``landsurge batch TABLE.xlsx`` reads the table (:mod:`landsurge.workflows.table`), builds and validates every
row's scene before anything runs (a bad row is reported with its spreadsheet row number, column and
reason, and marked failed), then runs the valid cases in parallel: on local worker processes
(:class:`concurrent.futures.ProcessPoolExecutor`, the default) or on a running Dask cluster
(``--scheduler ADDRESS``), through the same function, :func:`execute_cases`, which only needs a
:class:`concurrent.futures.Executor`.

Layout of the batch folder (default ``reports/<table stem>/``)::

    batch.json          table, base scene, input columns and the base scene's value of each (base_inputs),
                        case ids, start/finish times, workers, scheduler
    summary.csv         one row per finished case (same columns as summary.xlsx)
    summary.xlsx        sheet "summary" (formatted) and sheet "columns" (what each column is, its unit)
    cases/<case_id>/    the case's run: scene.json, summary.json, timeseries.csv, slide.csv, PNGs,
                        case_inputs.json (case id, table row, the inputs the row set and their base values),
                        case.json (worker, threads, wall time) and error.txt when it failed

Both summary files are rewritten atomically from the in-memory table as each case ends, so a crash
or a kill never leaves a broken file and loses no finished case.  Running the same command again
skips every case whose resolved scene has the same hash (``Scene.content_hash()``) as the one its
folder's summary.json was computed from and whose status was ``ok``; new, changed and failed cases
run again.

Local workers are fewer than asked when the largest cases would not fit in memory together
(:func:`memory_limited_workers`): the batch says so and records it in batch.json.
"""
from __future__ import annotations

import json
import math
import multiprocessing
import os
import platform
import re
import shutil
import signal
import socket
import sys
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, Executor, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Optional

from landsurge.output.files import CASE_INPUTS_FILE, atomic_write_text, to_json_safe, write_summary_json
from landsurge.workflows.table import (BLANK, CASE_ID, CaseTable, TableError, coerce_cell, lookup, read_case_table,
                                       settable_columns, write_workbook, yaml_value)

# ----------------------------------------------------------------------------- summary columns
RUN_COLUMNS = ["status", "scene_hash", "n_fluid_particles", "dx_m", "run_time_s", "compile_time_s",
               "wall_time_s", "numba_threads"]
RESULT_COLUMNS = ["max_slide_speed_mps", "time_of_max_slide_speed_s", "impact_speed_mps", "slide_distance_m",
                  "max_wave_amplitude_m", "x_of_max_wave_amplitude_m", "time_of_max_wave_amplitude_s",
                  "max_wave_height_m", "max_wave_height_gauge", "max_wave_height_beyond_slide_m",
                  "max_wave_height_beyond_slide_gauge", "max_runup_m", "runup_status", "time_of_max_runup_s",
                  "max_water_speed_mps", "max_density_error", "fluid_particles_inside_slide", "simulated_time_s",
                  "stop_reason"]
# summary column -> key of landsurge.screening.equations.screen_scene's result
SCREEN_COLUMNS = {
    "screen_P": "P",
    "screen_impact_speed_mps": "impact_speed_mps",
    "screen_wave_height_max_m": "wave_height_max_m",
    "screen_amplitude_max_m": "amplitude_max_m",
    "screen_x_of_max_m": "x_of_max_m",
    "screen_runup_m": "runup_m",
    "screen_inside_validity": "inside_validity",
}
# ratio column -> (screening column, SPH column)
RATIO_COLUMNS = {
    "ratio_amplitude_screen_to_sph": ("screen_amplitude_max_m", "max_wave_amplitude_m"),
    "ratio_height_screen_to_sph": ("screen_wave_height_max_m", "max_wave_height_m"),
    "ratio_runup_screen_to_sph": ("screen_runup_m", "max_runup_m"),
}
TAIL_COLUMNS = ["result_dir"]

COLUMN_MEANINGS = {
    CASE_ID: ("case name (the table's case_id; also the case folder's name)", ""),
    "status": ("ok, or why the case failed: 'invalid: row, column, reason' for a row whose scene does not "
               "build, the solver's stop reason, or 'error: ...' (traceback in the case's error.txt)", ""),
    "scene_hash": ("SHA-256 of the resolved scene; a rerun skips a case whose hash is unchanged and whose "
                   "status was ok", ""),
    "n_fluid_particles": ("water particles at t = 0", "-"),
    "dx_m": ("particle spacing of the run", "m"),
    "run_time_s": ("time spent stepping the solver (without compilation)", "s"),
    "compile_time_s": ("numba compilation / cache loading time", "s"),
    "wall_time_s": ("wall-clock time of the case in its worker: build, run, files and plots", "s"),
    "numba_threads": ("numba threads the case ran with (workers x threads <= cores)", "-"),
    "simulated_time_s": ("the time the run reached: t_end_s, or where its answer was known (time.stop: "
                         "answer_known)", "s"),
    "stop_reason": ("why the run ended there (with time.stop: answer_known, the criteria met or still open)", ""),
    "max_slide_speed_mps": ("largest slide speed", "m/s"),
    "time_of_max_slide_speed_s": ("time of the largest slide speed", "s"),
    "impact_speed_mps": ("slide speed when it first touches the water", "m/s"),
    "slide_distance_m": ("distance the slide's rear travelled along the ground", "m"),
    "max_wave_amplitude_m": ("largest water-surface elevation above the still level over the water", "m"),
    "x_of_max_wave_amplitude_m": ("x of the largest elevation", "m"),
    "time_of_max_wave_amplitude_s": ("time of the largest elevation", "s"),
    "max_wave_height_m": ("largest height of one wave at the gauges: a crest and the trough after it (zero "
                          "up-crossing)", "m"),
    "max_wave_height_gauge": ("the gauge of the largest wave height", ""),
    "max_wave_height_beyond_slide_m": ("largest one-wave height at the gauges the slide does not pass under (at a "
                                       "gauge it passes under, the crest and trough are the slide's passage)", "m"),
    "max_wave_height_beyond_slide_gauge": ("the gauge of that height", ""),
    "max_runup_m": ("largest run-up on the far bank above the still level (a lower bound when runup_status is "
                    "overtopped)", "m"),
    "runup_status": ("ok (peaked below the top of the modelled bank), overtopped (the water went over the top of "
                     "the modelled far bank: max_runup_m is a lower bound), not_peaked (still rising at the end: run "
                     "longer), not_modelled (absorbing end), no_water", ""),
    "time_of_max_runup_s": ("time of the largest run-up", "s"),
    "max_water_speed_mps": ("fastest water particle of the run (often a thin jet; the case report gives the "
                            "bulk speed beside it)", "m/s"),
    "max_density_error": ("largest relative density deviation of the water (compressibility check)", "-"),
    "fluid_particles_inside_slide": ("most water particles found inside the slide at once (should be 0)", "-"),
    "screen_P": ("impulse product parameter P of the empirical screening (landsurge.screening.equations)", "-"),
    "screen_impact_speed_mps": ("slide impact speed of the screening", "m/s"),
    "screen_wave_height_max_m": ("largest wave height predicted by the screening", "m"),
    "screen_amplitude_max_m": ("largest wave amplitude predicted by the screening", "m"),
    "screen_x_of_max_m": ("x of the largest amplitude of the screening", "m"),
    "screen_runup_m": ("run-up predicted by the screening", "m"),
    "screen_inside_validity": ("the case lies inside the screening formulas' range of validity", ""),
    "ratio_amplitude_screen_to_sph": ("screen_amplitude_max_m / max_wave_amplitude_m", "-"),
    "ratio_height_screen_to_sph": ("screen_wave_height_max_m / max_wave_height_m", "-"),
    "ratio_runup_screen_to_sph": ("screen_runup_m / max_runup_m", "-"),
    "result_dir": ("the case's result folder, relative to the batch folder", ""),
}


def summary_columns(input_paths: list[str]) -> list[str]:
    """Column order of summary.csv / summary.xlsx for a table with these input columns (scene paths)."""
    return [CASE_ID, *input_paths, *RUN_COLUMNS, *RESULT_COLUMNS, *SCREEN_COLUMNS, *RATIO_COLUMNS, *TAIL_COLUMNS]


# ----------------------------------------------------------------------------- cases
@dataclass
class Case:
    """One row of the table, validated."""

    case_id: str
    row: int
    base_scene: Path
    out_dir: Path
    inputs: dict[str, Any]                  # scene path -> the value used (the base value for a blank cell)
    scene: Any = None                       # the resolved Scene, None when the row is invalid
    error: Optional[str] = None             # why the row is invalid
    screening: dict = field(default_factory=dict)
    base_inputs: dict[str, Any] = field(default_factory=dict)   # scene path -> the base scene's value
    set_labels: dict[str, str] = field(default_factory=dict)    # scene path -> column label, non-blank cells

    @property
    def set_inputs(self) -> list[dict]:
        """The inputs the row's own cells set (blank cells keep the base value and are not listed): label, scene
        path, the value the case ran with and the base scene's value."""
        return [{"label": label, "path": path, "value": self.inputs.get(path), "base_value": self.base_inputs.get(path)}
                for path, label in self.set_labels.items()]

    def inputs_record(self, table_path: Path) -> dict:
        """What the case's folder records about where it came from (CASE_INPUTS_FILE): its case id, table row,
        base scene and the inputs its row set, so the case's own report names the case, not the base scene."""
        return {"case_id": self.case_id, "table": str(table_path), "row": self.row,
                "base_scene": str(self.base_scene), "inputs": self.set_inputs}

    @property
    def valid(self) -> bool:
        return self.scene is not None

    @property
    def scene_hash(self) -> Optional[str]:
        return self.scene.content_hash() if self.scene is not None else None


def _screening_function():
    """``landsurge.screening.equations.screen_scene`` when that module exists, else None."""
    try:
        from landsurge.screening.adapter import screen_scene
    except (ImportError, AttributeError):
        return None
    return screen_scene


def screening_columns(scene) -> dict[str, Any]:
    """The screen_* columns of a scene (empty when the screening is not available or does not apply)."""
    screen = _screening_function()
    if screen is None or scene is None:
        return {}
    try:
        result = to_json_safe(screen(scene))
    except Exception:  # noqa: BLE001 - a screening that cannot treat a case leaves its columns blank
        return {}
    return {column: result.get(key) for column, key in SCREEN_COLUMNS.items() if isinstance(result, dict)}


def _error_columns(message: str, labels: list[str], paths: list[str]) -> list[str]:
    """The table columns that the fields named in a SceneError message belong to."""
    fields = re.findall(r"field ([A-Za-z0-9_.]+)", message)
    hits = []
    for name in fields:
        for label, path in zip(labels, paths):
            if (name == path or name.startswith(path + ".") or path.startswith(name + ".")) and label not in hits:
                hits.append(label)
    return hits


def prepare_cases(table: CaseTable, out_dir: Path) -> list[Case]:
    """Build every row's scene (base scene + the row's cells); a row whose scene does not build is kept
    with its error (row number, column, reason) and no scene."""
    from landsurge.scenes.loading import load_scene
    from landsurge.scenes.schema import SceneError

    specs = settable_columns()
    base_data: dict[Path, Optional[dict]] = {}
    cases = []
    for row in table.rows:
        if row.base_scene not in base_data:
            try:
                base_data[row.base_scene] = load_scene(row.base_scene).model_dump(mode="json")
            except SceneError:
                base_data[row.base_scene] = None
        base = base_data[row.base_scene] or {}
        overrides, values, problems, set_labels = [], {}, [], {}
        for label, path in zip(table.labels, table.paths):
            try:
                value = coerce_cell(row.cells[label], specs[path])
            except ValueError as err:
                problems.append(f"column {label}: {err}")
                values[path] = row.cells[label]
                set_labels[path] = label
                continue
            if value is BLANK:
                values[path] = lookup(base, path)
                continue
            values[path] = value
            set_labels[path] = label
            overrides.append(f"{path}={yaml_value(value)}")
        case = Case(case_id=row.case_id, row=row.row, base_scene=row.base_scene,
                    out_dir=out_dir / "cases" / row.case_id, inputs=values,
                    base_inputs={path: lookup(base, path) for path in table.paths}, set_labels=set_labels)
        where = f"{table.path.name} row {row.row} (case {row.case_id})"
        if problems:
            case.error = f"{where}, " + "; ".join(problems)
        else:
            try:
                # the error names the row and column below, not --set
                case.scene = load_scene(row.base_scene, overrides, override_source=None)
            except SceneError as err:
                columns = _error_columns(str(err), table.labels, table.paths)
                column_text = (f"column {', '.join(columns)}" if columns else
                               "no table column (the base scene's own value)")
                reason = "; ".join(line.strip() for line in str(err).splitlines() if line.strip())
                case.error = f"{where}, {column_text}: {reason}"
        if case.valid:
            dumped = case.scene.model_dump(mode="json")
            case.inputs = {path: lookup(dumped, path) for path in table.paths}
        case.screening = screening_columns(case.scene)
        cases.append(case)
    return cases


# ----------------------------------------------------------------------------- the worker
def estimated_particles(scene) -> float:
    """Water particles a scene will have, from its water area over dx^2 (valley: the area under the still
    water level above the profile; tank: the water blocks)."""
    import numpy as np

    dx = scene.resolution.dx_m
    if scene.valley is not None:
        pts = np.asarray(scene.valley.model_profile_m, dtype=float)
        x = np.linspace(pts[0, 0], pts[-1, 0], 4001)
        depth = np.maximum(scene.valley.water_level_m - np.interp(x, pts[:, 0], pts[:, 1]), 0.0)
        area = float(np.sum(0.5 * (depth[1:] + depth[:-1]) * np.diff(x)))
    else:
        area = sum((b.x_max_m - b.x_min_m) * (b.y_max_m - b.y_min_m) for b in scene.water.blocks)
    return area / (dx * dx)


def estimated_cost(scene) -> float:
    """Relative cost of a case: particles x time steps, the steps from the acoustic CFL condition
    (dt proportional to dx / c0): N t_end c0 / dx.  Used only to order the cases."""
    return estimated_particles(scene) * scene.time.t_end_s * scene.sound_speed_mps() / scene.resolution.dx_m


def memory_limited_workers(scenes, n_workers: int, available: Optional[float] = None) -> tuple[int, Optional[str]]:
    """The most workers, at most ``n_workers``, whose cases fit in memory together: any cases may run at once,
    so the ``k`` largest estimated peaks (:func:`landsurge.scenes.limits.estimate`) must fit together in the share of
    the available memory that one run may use.  One worker always runs (each case alone was checked against
    the machine when its scene was loaded).  Returns (workers, the reason when fewer than asked, else None)."""
    from landsurge.scenes import limits

    available = limits.available_memory_bytes() if available is None else available
    if available is None or n_workers <= 1 or not scenes:
        return n_workers, None
    budget = limits.USABLE_FRACTION * available
    peaks = sorted((limits.estimate(s)["bytes"] for s in scenes), reverse=True)
    k = 1
    while k < n_workers and k < len(peaks) and sum(peaks[:k + 1]) <= budget:
        k += 1
    if k >= min(n_workers, len(peaks)):
        return n_workers, None
    together = sum(peaks[:min(n_workers, len(peaks))])
    return k, (f"memory: {min(n_workers, len(peaks))} cases at once would need up to {together / 1e9:.2f} GB "
               f"(the largest cases' estimated peaks); this machine has {available / 1e9:.2f} GB available and a "
               f"batch may use {limits.USABLE_FRACTION:.0%} of it: running {k} worker(s) instead of {n_workers}")


def available_cores() -> int:
    """The CPUs this process may use: affinity mask and cgroup quota (landsurge.runs.threads.usable_cpus)."""
    from landsurge.runs.threads import usable_cpus

    return usable_cpus()


def _set_numba_threads(requested: Optional[int]) -> int:
    """Set numba's threads for this worker: ``requested``, or the cores shared by the tasks a Dask worker
    runs at once (one task: all cores)."""
    import numba

    if requested is None:
        slots = 1
        if "distributed" in sys.modules:
            try:
                from distributed import get_worker

                slots = max(1, int(get_worker().state.nthreads))
            except Exception:  # noqa: BLE001 - not inside a Dask worker
                slots = 1
        requested = max(1, available_cores() // slots)
    n = max(1, min(int(requested), int(numba.config.NUMBA_NUM_THREADS)))
    numba.set_num_threads(n)
    return n


#: written into a case folder by the batch before the run: the case id and the inputs its table row set
_CASE_FILES = {"scene.json", "summary.json", "error.txt", "case.json", CASE_INPUTS_FILE}


def _clear_case_dir(out: Path) -> None:
    """Empty a case folder before its run, so no file of an earlier run survives next to the new ones;
    refuses a non-empty folder that does not look like a case folder."""
    if out.is_dir():
        names = {p.name for p in out.iterdir()}
        if names and not names & _CASE_FILES:
            raise RuntimeError(f"{out} is not empty and holds no case files; not clearing it")
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)


def run_case(scene: dict, out_dir: str, *, case_id: Optional[str] = None, progress=False,
             numba_threads: Optional[int] = None, plots: bool = True, snapshots: bool = True,
             case_inputs: Optional[dict] = None, animation: bool = True) -> dict:
    """Run one case in a worker: plain data in (the resolved scene as a dict, the case folder), a plain dict
    out.  Never raises: an exception becomes status ``"error: ..."`` with its traceback in error.txt.
    ``case_inputs`` (:meth:`Case.inputs_record`) is written to the folder as CASE_INPUTS_FILE before the run,
    so that the case's report.pdf is titled with the case id and the inputs its row varied.

    The returned dict has ``case_id``, ``status``, ``summary`` (the run's summary.json, or None),
    ``wall_time_s``, ``numba_threads``, ``pid`` and ``host``."""
    start = time.perf_counter()
    started = _now()
    out = Path(out_dir)
    result: dict[str, Any] = {"case_id": case_id, "status": None, "summary": None, "wall_time_s": None,
                              "numba_threads": None, "pid": os.getpid(), "host": socket.gethostname()}
    try:
        _clear_case_dir(out)
        if case_inputs is not None:
            write_summary_json(out / CASE_INPUTS_FILE, case_inputs)
        from landsurge.runs.threads import THREADS_ENV

        # threads the batch fixed (--threads) hold for the whole run; otherwise the run takes its share of the
        # cores among the landsurge runs on the machine (landsurge.runs.threads)
        if numba_threads is not None:
            os.environ[THREADS_ENV] = str(int(numba_threads))
        else:
            os.environ.pop(THREADS_ENV, None)
        result["numba_threads"] = _set_numba_threads(numba_threads)
        from landsurge.workflows.runner import run_scene
        from landsurge.scenes.schema import Scene

        model = Scene.model_validate(scene)
        run = run_scene(model, out, progress=progress, snapshots=snapshots, plots=plots, animation=animation)
        result["summary"] = to_json_safe(run.summary)
        result["status"] = str(run.summary.get("status"))
        result["numba_threads"] = run.summary.get("threads", result["numba_threads"])
    except KeyboardInterrupt:
        result["status"] = "interrupted"
    except Exception as err:  # noqa: BLE001 - the worker reports, never raises
        result["status"] = f"error: {type(err).__name__}: {err}"
        try:
            atomic_write_text(out / "error.txt", traceback.format_exc())
        except Exception:  # noqa: BLE001
            pass
    result["wall_time_s"] = time.perf_counter() - start
    try:
        write_summary_json(out / "case.json", {
            "case_id": case_id, "status": result["status"], "scene_hash": (result["summary"] or {}).get("scene_hash"),
            "started": started, "finished": _now(), "wall_time_s": result["wall_time_s"],
            "numba_threads": result["numba_threads"], "pid": result["pid"], "host": result["host"]})
    except Exception:  # noqa: BLE001
        pass
    return result


# ----------------------------------------------------------------------------- running on an executor
@dataclass
class Job:
    case_id: str
    scene: dict
    out_dir: Path
    case_inputs: Optional[dict] = None      # passed to the worker as case_inputs= when set


def execute_cases(executor: Executor, jobs: list[Job], *, slots: int, on_done: Callable[[Job, dict], None],
                  worker: Callable = run_case, worker_options: Optional[dict] = None, local_bars: bool = False,
                  on_tick: Optional[Callable[[int, int], None]] = None, poll_s: float = 0.5) -> None:
    """Run ``jobs`` on any :class:`concurrent.futures.Executor`, at most ``slots`` at a time, calling
    ``on_done(job, result)`` as each ends (in this process).  A job whose future fails (the worker process
    died, the executor broke) gets a result with status ``"error: ..."``.  With ``local_bars`` each job
    gets the solver's tqdm bar on line slot + 1.  ``on_tick(running, queued)`` is called while waiting."""
    options = dict(worker_options or {})
    queue = list(jobs)
    free = list(range(max(1, slots)))
    running: dict = {}
    try:
        while queue or running:
            while queue and free:
                job = queue.pop(0)
                slot = free.pop(0)
                progress = {"position": slot + 1, "leave": False, "desc": job.case_id} if local_bars else False
                job_options = dict(options, case_inputs=job.case_inputs) if job.case_inputs is not None else options
                try:
                    future = executor.submit(worker, job.scene, str(job.out_dir), case_id=job.case_id,
                                             progress=progress, **job_options)
                except Exception as err:  # noqa: BLE001 - a broken executor fails the job, not the batch
                    free.append(slot)
                    on_done(job, _failed_result(job, err))
                    continue
                running[future] = (job, slot)
            if not running:
                continue
            done, _ = wait(list(running), timeout=poll_s, return_when=FIRST_COMPLETED)
            for future in done:
                job, slot = running.pop(future)
                free.append(slot)
                free.sort()
                try:
                    result = future.result()
                    if not isinstance(result, dict):
                        raise TypeError(f"the worker returned {type(result).__name__}, not a dict")
                except Exception as err:  # noqa: BLE001
                    result = _failed_result(job, err)
                on_done(job, result)
            if on_tick is not None:
                on_tick(len(running), len(queue))
    except BaseException:
        for future in running:
            future.cancel()
        raise


def _failed_result(job: Job, err: BaseException) -> dict:
    text = "".join(traceback.format_exception(type(err), err, err.__traceback__))
    try:
        atomic_write_text(job.out_dir / "error.txt", f"the worker failed for case {job.case_id}:\n{text}")
    except Exception:  # noqa: BLE001
        pass
    return {"case_id": job.case_id, "status": f"error: worker failed: {type(err).__name__}: {err}",
            "summary": None, "wall_time_s": None, "numba_threads": None}


# ----------------------------------------------------------------------------- summary files
def _now() -> str:
    return datetime.now(timezone.utc).astimezone().isoformat(timespec="seconds")


def _number(value) -> Optional[float]:
    if isinstance(value, bool) or value is None:
        return None
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def summary_row(case: Case, status: str, summary: Optional[dict], *, wall_time_s=None, numba_threads=None) -> dict:
    """The summary table's row of a case."""
    summary = summary or {}
    row: dict[str, Any] = {CASE_ID: case.case_id}
    for path, value in case.inputs.items():
        row[path] = value
    row.update(status=status, scene_hash=case.scene_hash, n_fluid_particles=summary.get("n_fluid_particles"),
               dx_m=summary.get("dx_m"), run_time_s=summary.get("run_time_s"),
               compile_time_s=summary.get("compile_time_s"), wall_time_s=wall_time_s, numba_threads=numba_threads)
    for key in RESULT_COLUMNS:
        row[key] = summary.get(key)
    for column in SCREEN_COLUMNS:
        row[column] = case.screening.get(column)
    for column, (screen, sph) in RATIO_COLUMNS.items():
        a, b = _number(row.get(screen)), _number(row.get(sph))
        row[column] = a / b if a is not None and b not in (None, 0.0) else None
    row["result_dir"] = f"cases/{case.case_id}" if case.valid else None
    return row


def _csv_text(columns: list[str], rows: list[dict]) -> str:
    import pandas as pd

    def cell(v):
        if isinstance(v, (list, tuple, dict)):
            return yaml_value(to_json_safe(v))
        return v

    # object columns: whole numbers stay whole, a missing value is an empty cell
    frame = pd.DataFrame([[cell(r.get(c)) for c in columns] for r in rows], columns=columns, dtype=object)
    return frame.to_csv(index=False, lineterminator="\n")


def _columns_rows(columns: list[str]) -> list[list]:
    specs = settable_columns()
    out = []
    for column in columns:
        if column in specs:
            spec = specs[column]
            out.append([column, f"input (scene path): {spec.meaning}", spec.unit])
        else:
            meaning, unit = COLUMN_MEANINGS.get(column, ("", ""))
            out.append([column, meaning, unit])
    return out


def write_summary(out_dir: Path, columns: list[str], rows: list[dict]) -> None:
    """Rewrite summary.csv and summary.xlsx (atomically) from the rows."""
    atomic_write_text(out_dir / "summary.csv", _csv_text(columns, rows))
    body = [[r.get(c) for c in columns] for r in rows]
    write_workbook(out_dir / "summary.xlsx", [
        ("summary", columns, body, "status"),
        ("columns", ["column", "meaning", "unit"], _columns_rows(columns), None),
    ])


def previous_result(case: Case) -> Optional[dict]:
    """The case folder's summary.json when it was computed from the same resolved scene and ended ok."""
    if not case.valid:
        return None
    path = case.out_dir / "summary.json"
    if not path.is_file() or (case.out_dir / "error.txt").exists():
        return None
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if summary.get("scene_hash") != case.scene_hash or summary.get("status") != "ok":
        return None
    return summary


def _case_record(case: Case) -> dict:
    try:
        return json.loads((case.out_dir / "case.json").read_text())
    except (OSError, ValueError):
        return {}


# ----------------------------------------------------------------------------- the batch
@dataclass
class BatchResult:
    out_dir: Path
    rows: list[dict]
    n_skipped: int
    n_run: int
    n_invalid: int
    n_failed: int
    workers: int
    numba_threads: Optional[int]
    interrupted: bool = False

    @property
    def ok(self) -> bool:
        return self.n_failed == 0 and not self.interrupted

    @property
    def exit_code(self) -> int:
        return 0 if self.ok else 1


def _stop_workers(executor: ProcessPoolExecutor, timeout_s: float = 15.0) -> None:
    """Interrupt the local workers (SIGINT: a running case stops and writes its files, status
    'interrupted ...'), drop the queued cases, and wait for the processes, so none outlives the batch."""
    processes = [p for p in (getattr(executor, "_processes", None) or {}).values() if p.is_alive()]
    for process in processes:
        try:
            if hasattr(signal, "SIGINT") and os.name == "posix":
                os.kill(process.pid, signal.SIGINT)
            else:
                process.terminate()
        except OSError:
            pass
    executor.shutdown(wait=False, cancel_futures=True)
    deadline = time.monotonic() + timeout_s
    for process in processes:
        process.join(max(0.0, deadline - time.monotonic()))
        if process.is_alive():
            process.terminate()


def _fmt_duration(seconds: Optional[float]) -> str:
    if seconds is None or not math.isfinite(seconds):
        return "?"
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


def default_batch_dir(table_path) -> Path:
    return Path("reports") / Path(table_path).stem


def run_batch(table_path, out_dir=None, *, workers: Optional[int] = None, scheduler: Optional[str] = None,
              progress: bool = True, plots: bool = True, snapshots: bool = True, force: bool = False,
              worker: Callable = run_case, echo: Callable[[str], None] = print,
              threads: Optional[int] = None, animation: bool = True) -> BatchResult:
    """Run every case of a table; see the module docstring.  Raises :class:`TableError` for table-level
    problems (nothing runs).  ``worker`` is the module-level function each case runs in (default
    :func:`run_case`).  ``threads``: numba threads of each case (default: each run's share of the cores
    among the landsurge runs on the machine); local workers times threads above the usable cores are
    corrected, with a warning, because oversubscribed parallel loops slow each other far more than the
    sharing explains (landsurge.runs.threads).  ``animation``: False leaves each case's particle animation out of
    its report (the case's frames.npz stays, and ``landsurge report DIR`` makes it)."""
    table_path = Path(table_path)
    table = read_case_table(table_path)
    out_dir = Path(out_dir) if out_dir is not None else default_batch_dir(table_path)
    out_dir = out_dir.resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    wall_start = time.perf_counter()
    started = _now()
    cases = prepare_cases(table, out_dir)
    base_inputs = {case.base_scene: case.base_inputs for case in cases}
    columns = summary_columns(table.paths)
    rows: dict[str, dict] = {}
    order = [c.case_id for c in cases]

    def flush():
        write_summary(out_dir, columns, [rows[k] for k in order if k in rows])

    for case in cases:
        if not case.valid:
            echo(f"invalid row: {case.error}")
            rows[case.case_id] = summary_row(case, f"invalid: {case.error}", None)
    to_run, skipped = [], 0
    for case in cases:
        if not case.valid:
            continue
        previous = None if force else previous_result(case)
        if previous is not None:
            record = _case_record(case)
            rows[case.case_id] = summary_row(case, "ok", previous, wall_time_s=record.get("wall_time_s"),
                                             numba_threads=record.get("numba_threads"))
            skipped += 1
        else:
            to_run.append(case)
    flush()

    cores = available_cores()
    client = None
    memory_note = None
    if scheduler:
        try:
            from distributed import Client
        except ImportError as err:
            raise TableError(f"--scheduler {scheduler}: the 'distributed' package is not installed ({err})") from None
        try:
            client = Client(scheduler, timeout="20s")
        except Exception as err:  # noqa: BLE001 - an unreachable scheduler is a batch-level error
            raise TableError(f"--scheduler {scheduler}: cannot connect to the Dask scheduler: {err}") from None
        total = sum(int(w.get("nthreads", 1)) for w in client.scheduler_info().get("workers", {}).values())
        n_workers = max(1, min(workers or total or 1, max(1, len(to_run))))
        # each Dask worker shares its own cores between the tasks it runs at once, unless --threads fixes them
        where = (f"the Dask cluster at {scheduler} ({total} worker threads), numba threads = "
                 + (f"{threads}" if threads is not None else "cores per task"))
    else:
        if workers and workers > cores:
            echo(f"warning: --workers {workers} exceeds the {cores} usable CPU core(s) of this machine: more cases "
                 f"at once than cores slow each other far more than the sharing explains; running {cores} at once")
            workers = cores
        n_workers = max(1, min(workers or cores, max(1, len(to_run))))
        n_workers, memory_note = memory_limited_workers([c.scene for c in to_run], n_workers)
        if memory_note:
            echo(memory_note)
        if threads is not None and n_workers * threads > cores:
            fair = max(1, cores // n_workers)
            echo(f"warning: {n_workers} worker(s) x --threads {threads} exceeds the {cores} usable CPU core(s); "
                 f"running {fair} thread(s) per worker")
            threads = fair
        shown = threads if threads is not None else max(1, cores // n_workers)
        where = (f"{n_workers} local worker process(es) x {shown} numba thread(s) ({cores} cores"
                 + (")" if threads is not None else "; each run's share of the cores among the landsurge runs here)"))

    batch_info = {
        "table": str(table_path.resolve()),
        "base_scene": (str(table.base_scenes[0]) if len(table.base_scenes) == 1
                       else [str(p) for p in table.base_scenes]),
        "input_columns": list(table.paths),
        "input_column_labels": list(table.labels),
        # the base scene's value of every input column, so the report can tell which cases differ from the
        # base in one input alone (with several base scenes: per base scene, and no single base)
        "base_inputs": base_inputs[table.base_scenes[0]] if len(base_inputs) == 1 else None,
        "base_inputs_by_scene": ({str(scene): values for scene, values in base_inputs.items()}
                                 if len(base_inputs) > 1 else None),
        "cases": order,
        "started": started,
        "finished": None,
        "workers": n_workers,
        "workers_limited_by_memory": memory_note,
        "numba_threads": threads if threads is not None else (max(1, cores // n_workers) if not scheduler else None),
        "numba_threads_fixed": threads is not None,
        "scheduler": scheduler,
        "wall_time_s": None,
        "skipped": skipped,
        "to_run": len(to_run),
        "invalid": sum(not c.valid for c in cases),
        "landsurge_machine": platform.platform(),
    }
    write_summary_json(out_dir / "batch.json", batch_info)
    echo(f"{table_path.name}: {len(cases)} cases: {skipped} skipped (unchanged, ok), {len(to_run)} to run, "
         f"{batch_info['invalid']} invalid; results in {out_dir}")
    if to_run:
        echo(f"running {len(to_run)} case(s) on {where}")

    bar = None
    if progress and to_run:
        from tqdm import tqdm

        bar = tqdm(total=len(cases), initial=len(cases) - len(to_run), desc="batch", unit="case", position=0,
                   leave=True, dynamic_ncols=True, bar_format="{l_bar}{bar}| {n}/{total} cases [{elapsed}]{postfix}")
    say = (lambda text: bar.write(text)) if bar is not None else echo
    state = {"failed": sum(not c.valid for c in cases), "done": 0, "t0": time.perf_counter(), "running": 0,
             "queued": len(to_run)}

    def postfix():
        if bar is None:
            return
        done, left = state["done"], len(to_run) - state["done"]
        elapsed = time.perf_counter() - state["t0"]
        eta = elapsed / done * left if done else None
        bar.set_postfix_str(f"failed {state['failed']}, running {state['running']}, left ~{_fmt_duration(eta)}")

    by_id = {c.case_id: c for c in cases}

    def on_done(job: Job, result: dict):
        case = by_id[job.case_id]
        status = str(result.get("status"))
        rows[case.case_id] = summary_row(case, status, result.get("summary"), wall_time_s=result.get("wall_time_s"),
                                         numba_threads=result.get("numba_threads"))
        flush()
        state["done"] += 1
        if status != "ok":
            state["failed"] += 1
            say(f"case {case.case_id} failed: {status}")
        if bar is not None:
            bar.update(1)
            postfix()

    def on_tick(running, queued):
        state["running"], state["queued"] = running, queued
        postfix()

    interrupted = False
    # the longest cases start first (longest-processing-time order), so that no long case starts last and
    # runs alone while the other workers idle; the summary keeps the table's order
    jobs = [Job(case_id=c.case_id, scene=c.scene.model_dump(mode="json"), out_dir=c.out_dir,
                case_inputs=to_json_safe(c.inputs_record(table_path.resolve())))
            for c in sorted(to_run, key=lambda c: -estimated_cost(c.scene))]
    options = {"numba_threads": threads, "plots": plots, "snapshots": snapshots}
    if not animation:  # only when asked, so that a worker function without the option still runs
        options["animation"] = False
    try:
        if jobs:
            postfix()
            if client is not None:
                executor = client.get_executor(pure=False)
                try:
                    execute_cases(executor, jobs, slots=n_workers, on_done=on_done, worker=worker,
                                  worker_options=options, local_bars=False, on_tick=on_tick)
                finally:
                    executor.shutdown(wait=False)
            else:
                executor = ProcessPoolExecutor(max_workers=n_workers, mp_context=multiprocessing.get_context("spawn"))
                try:
                    execute_cases(executor, jobs, slots=n_workers, on_done=on_done, worker=worker,
                                  worker_options=options, local_bars=progress, on_tick=on_tick)
                except BaseException:
                    _stop_workers(executor)
                    raise
                executor.shutdown(wait=True)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if bar is not None:
            bar.close()
        if client is not None:
            client.close()
        batch_info["wall_time_s"] = time.perf_counter() - wall_start
        batch_info["finished"] = None if interrupted else _now()
        batch_info["interrupted"] = interrupted
        write_summary_json(out_dir / "batch.json", batch_info)

    ordered = [rows[k] for k in order if k in rows]
    n_failed = sum(r["status"] != "ok" for r in ordered) + (len(order) - len(ordered))
    result = BatchResult(out_dir=out_dir, rows=ordered, n_skipped=skipped, n_run=state["done"],
                         n_invalid=batch_info["invalid"], n_failed=n_failed, workers=n_workers,
                         numba_threads=batch_info["numba_threads"],
                         interrupted=interrupted)
    if plots and ordered:
        _batch_report(out_dir, echo)
    if interrupted:
        echo(f"interrupted: {state['done']} case(s) finished in this run are kept; run the same command again "
             f"to run the rest")
    else:
        echo(f"done: {len(ordered) - n_failed} ok, {n_failed} failed ({batch_info['invalid']} invalid), "
             f"{skipped} skipped, {state['done']} run in {_fmt_duration(batch_info['wall_time_s'])}; "
             f"summary: {out_dir / 'summary.xlsx'}")
    return result


def _batch_report(out_dir: Path, echo) -> None:
    """The batch's report.pdf; a report that cannot be built never loses the batch's results (the reason is
    printed and written to report_error.txt; `landsurge report DIR` retries)."""
    from landsurge.reports.batch_report import build_batch_report

    try:
        path = build_batch_report(out_dir)
        (out_dir / "report_error.txt").unlink(missing_ok=True)
        echo(f"batch report: {path}")
    except Exception as err:
        atomic_write_text(out_dir / "report_error.txt", traceback.format_exc())
        echo(f"warning: batch report not built ({type(err).__name__}: {err}); see {out_dir / 'report_error.txt'}")
