"""Stored-truth regression: short runs of a dam break, a still tank, a coupled valley (rigid and soil slide) and a
valley without a slide reproduce their stored summary values and time series to 1e-12 relative.

The oracle is the stored result of the same run (``tests/truth/regression.json``), so any change in the arithmetic
shows here, also one that moves a figure less than a physics test's tolerance.  A redesign that keeps the physics
keeps these green without regenerating the truth; a change that moves the physics regenerates it in its own commit,
which says which change moved it:

    LANDSURGE_REGRESSION_RECORD=1 python -m pytest tests/test_regression.py

Wall-clock figures (run and compile time, throughput) and provenance (revision, machine, date, hashes of the
scene text) are not behaviour and are not compared.
"""
import json
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import STUDIES
from landsurge.workflows.runner import run_scene
from landsurge.scenes.loading import load_scene

TRUTH = Path(__file__).resolve().parent / "truth" / "regression.json"
RTOL = 1e-12
RECORD = bool(os.environ.get("LANDSURGE_REGRESSION_RECORD"))

# (scene file, overrides): each a fraction of a second of simulated time at a coarse spacing
CASES = {
    "dam_break_zhou": ("dam_break_zhou.yaml", ["resolution.dx_m=0.04", "time.t_end_s=0.3"]),
    "still_tank": ("still_tank.yaml", ["resolution.dx_m=0.05", "time.t_end_s=0.3"]),
    "wedge_rigid_coupled": ("wedge_slide.yaml", ["resolution.dx_m=0.05", "time.t_end_s=0.3"]),
    "wedge_soil_coupled": ("wedge_slide.yaml", ["resolution.dx_m=0.05", "time.t_end_s=0.3", "slide.kind=soil"]),
    # a valley without a slide (its loop advances in compiled chunks between outputs): a solitary wave on a beach
    "beach_solitary_wave": ("solitary_runup_synolakis.yaml", ["resolution.dx_m=0.03", "time.t_end_s=0.5",
                                                              "output.snapshot_times_s=[]"]),
}
# the result files whose every column is compared (those a run writes)
SERIES = ("timeseries.csv", "diagnostics.csv", "slide.csv", "envelope.csv")
# not behaviour: the clock, the build and where and when it ran
VOLATILE = {"run_time_s", "compile_time_s", "particle_steps_per_s", "loop_wall_time_s", "time_breakdown_s",
            "finished_at", "git_revision", "machine", "landsurge_version", "scene_hash", "out_dir", "scene_file",
            "threads_min", "threads_max", "threads_fixed", "usable_cpus", "concurrent_runs_max"}


def flatten(value, prefix=""):
    """The summary's leaves as {'a.b.c': value}, volatile keys left out."""
    if isinstance(value, dict):
        out = {}
        for key, item in value.items():
            if key in VOLATILE:
                continue
            out.update(flatten(item, f"{prefix}{key}."))
        return out
    if isinstance(value, list) and any(isinstance(v, (dict, list)) for v in value):
        out = {}
        for i, item in enumerate(value):
            out.update(flatten(item, f"{prefix}{i}."))
        return out
    return {prefix[:-1]: value}


def run_case(name, out):
    scene_file, overrides = CASES[name]
    scene = load_scene(STUDIES / scene_file, overrides + ["output.progress=false"])
    result = run_scene(scene, out, progress=False, snapshots=False, plots=False)
    series = {}
    for file in SERIES:
        path = Path(out) / file
        if path.exists():
            frame = pd.read_csv(path, comment="#")
            series[file] = {col: frame[col].tolist() for col in frame.columns}
    return {"summary": flatten(result.summary), "series": series}


def same_scalar(got, want):
    if isinstance(want, float) and isinstance(got, (int, float)) and not isinstance(got, bool):
        if math.isnan(want):
            return math.isnan(got)
        return abs(got - want) <= RTOL * abs(want)
    return got == want


def column_deviation(got, want) -> float:
    """The largest difference in units of the column's largest magnitude (columns cross zero)."""
    got = np.asarray(got, dtype=float)
    want = np.asarray(want, dtype=float)
    if got.shape != want.shape:
        return math.inf
    if not np.array_equal(np.isnan(got), np.isnan(want)):
        return math.inf
    ok = ~np.isnan(want)
    scale = float(np.max(np.abs(want[ok]))) if ok.any() else 0.0
    diff = float(np.max(np.abs(got[ok] - want[ok]))) if ok.any() else 0.0
    if scale == 0.0:
        return 0.0 if diff == 0.0 else math.inf
    return diff / scale


@pytest.fixture(scope="module")
def truth():
    if RECORD:
        return None
    return json.loads(TRUTH.read_text())


@pytest.mark.parametrize("name", list(CASES))
def test_stored_truth(name, truth, tmp_path):
    got = run_case(name, tmp_path / name)
    if RECORD:
        stored = json.loads(TRUTH.read_text()) if TRUTH.exists() else {}
        stored[name] = got
        TRUTH.parent.mkdir(parents=True, exist_ok=True)
        TRUTH.write_text(json.dumps(stored, indent=1, sort_keys=True) + "\n")
        pytest.skip(f"truth recorded for {name}")
    want = truth[name]
    bad = [f"{key}: {got['summary'].get(key, '<missing>')!r} != {value!r}" for key, value in want["summary"].items()
           if key not in got["summary"] or not same_scalar(got["summary"][key], value)]
    assert not bad, f"{name}: summary differs from the stored truth:\n" + "\n".join(bad)
    for file, columns in want["series"].items():
        assert file in got["series"], f"{name}: {file} not written"
        for col, values in columns.items():
            assert col in got["series"][file], f"{name}: {file} lost its column {col}"
            dev = column_deviation(got["series"][file][col], values)
            assert dev <= RTOL, f"{name}: {file}[{col}] differs from the stored truth by {dev:.3g} of its range"


def test_comparison_flags_a_change_in_the_last_digits():
    """The oracle's own check: a relative change of 1e-10 in one value fails, the same values pass."""
    want = [0.0, 1.5, -2.25, 3.0]
    assert column_deviation(want, want) == 0.0
    assert column_deviation([0.0, 1.5 * (1 + 1e-10), -2.25, 3.0], want) > RTOL
    assert column_deviation([0.0, 1.5], want) == math.inf
    assert same_scalar(0.1, 0.1) and not same_scalar(0.1 * (1 + 1e-10), 0.1)
    assert flatten({"a": {"b": 1, "run_time_s": 2.0}, "c": [1, 2]}) == {"a.b": 1, "c": [1, 2]}


FRESH_AND_CACHED = """
import json, os, sys, tempfile
sys.path.insert(0, {tests!r})
from test_regression import run_case
print(json.dumps(run_case("beach_solitary_wave", tempfile.mkdtemp())))
"""


def test_fresh_and_cached_compilations_agree(tmp_path):
    """The stored truth holds only if the numbers do not depend on the cache's state: the beach case compiled
    into an empty cache and then loaded from it gives the same summary and series, bit for bit.  (Numba's
    cache-loaded code has differed from its fresh compilation for some forms of the pair loop.)"""
    import os
    import subprocess
    import sys

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), NUMBA_NUM_THREADS="1", MPLBACKEND="Agg")
    code = FRESH_AND_CACHED.format(tests=str(Path(__file__).resolve().parent))
    runs = []
    for _ in range(2):  # compiled, then loaded from the cache the first wrote
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900)
        assert out.returncode == 0, out.stderr[-2000:]
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    assert any((tmp_path / "cache").rglob("*.nbi")), "the first run wrote no cache"
    fresh, cached = runs
    assert fresh["summary"].keys() == cached["summary"].keys()
    # as JSON text: every float to its last digit, and NaN equal to NaN
    for key in fresh["summary"]:
        assert json.dumps(fresh["summary"][key]) == json.dumps(cached["summary"][key]), key
    assert json.dumps(fresh["series"], sort_keys=True) == json.dumps(cached["series"], sort_keys=True)
