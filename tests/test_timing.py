"""Where a run's time goes: the stage clock in summary.json and `landsurge bench --answer`'s breakdown."""
import json

import pytest

from landsurge.runs.timing import StageClock
from landsurge.scenes.loading import load_scene
from landsurge.workflows.runner import run_scene
from landsurge.workflows.validate import study_path

# stages of the loop: what loop_wall_time_s is made of, besides the schedule's and the progress bar's own work
LOOP_STAGES = ("SPH steps", "slide coupling", "checks", "outputs", "animation frames", "VTK snapshots",
               "npz snapshots")


def test_stage_clock_adds_seconds_and_calls():
    clock = StageClock()
    clock.add("a", 1.5)
    clock.add("a", 0.5, calls=3)
    with clock.stage("b"):
        pass
    other = StageClock()
    other.add("a", 1.0)
    clock.merge(other)
    assert clock.seconds["a"] == 3.0 and clock.calls["a"] == 5
    assert clock.calls["b"] == 1 and 0.0 <= clock.seconds["b"] < 0.1
    assert list(clock.as_dict()) == ["a", "b"]


def test_valley_run_reports_its_stages_and_whole_loop_time(tmp_path):
    scene = load_scene(study_path("wedge_slide"), ["resolution.dx_m=0.05", "time.t_end_s=0.1",
                                                    "output.progress=false", "output.animation_frames=4"])
    clock = StageClock()
    result = run_scene(scene, tmp_path, progress=False, plots=False, clock=clock)
    s = json.loads((tmp_path / "summary.json").read_text())
    stages = s["time_breakdown_s"]
    for name in ("particle build", "slide load table", "compilation", "SPH steps", "slide coupling", "checks",
                 "outputs", "animation frames", "result files"):
        assert stages[name] >= 0.0, name
    # every step is counted once, and the outputs once per output time
    assert clock.calls["SPH steps"] == s["n_steps"] == clock.calls["checks"]
    assert clock.calls["outputs"] == len(result.columns["time_s"])
    # run_time_s is the advances (the SPH steps and the slide's coupling); the whole loop also has the checks and
    # the outputs, and the stages account for it but for the schedule's own bookkeeping
    assert stages["SPH steps"] + stages["slide coupling"] == pytest.approx(s["run_time_s"], rel=1e-9)
    in_loop = sum(stages.get(name, 0.0) for name in LOOP_STAGES)
    assert s["loop_wall_time_s"] > s["run_time_s"]
    assert in_loop <= s["loop_wall_time_s"] * (1 + 1e-9)
    assert s["loop_wall_time_s"] - in_loop < 0.1 * s["loop_wall_time_s"] + 0.05


def test_bench_answer_accounts_for_the_wall_time():
    from landsurge.workflows.bench import answer_breakdown

    r = answer_breakdown("wedge_slide", cold=False, overrides=["resolution.dx_m=0.05", "time.t_end_s=0.05",
                                                               "output.animation_frames=3"])
    table = r["table"].set_index("stage")
    for name in ("start-up (interpreter, imports)", "scene", "particle build", "compilation", "SPH steps",
                 "slide coupling", "checks", "outputs", "result files", "plots", "animation", "report", "exit"):
        assert name in table.index, name
    assert r["summary"]["status"] == "ok"
    assert table.loc["SPH steps", "calls"] == r["summary"]["n_steps"]
    # the stages are timed inside the job; what is left over is the interpreter's exit, under a second or two
    assert 0.0 <= table.loc["exit", "seconds"] < 3.0
    assert table.loc["end to end", "seconds"] == pytest.approx(r["wall_s"])
    assert table.loc["start-up (interpreter, imports)", "seconds"] > 0.05  # numpy, numba, pandas at least


# ---------------------------------------------------------------- threads: the CPUs a run may use, shared fairly
def test_fair_threads_shares_the_usable_cpus():
    from landsurge.runs.threads import fair_threads

    assert fair_threads(2, 1, 2) == 2
    assert fair_threads(2, 2, 2) == 1
    assert fair_threads(2, 5, 2) == 1  # never fewer than one
    assert fair_threads(16, 3, 8) == 5 and fair_threads(16, 1, 8) == 8  # at most numba's pool


def test_cgroup_quota_is_read_from_v2_and_v1_files(tmp_path):
    from landsurge.runs.threads import cgroup_cpu_quota

    root = tmp_path / "cg"
    (root / "job" / "step").mkdir(parents=True)
    (root / "cpu.max").write_text("max 100000\n")
    (root / "job" / "cpu.max").write_text("150000 100000\n")
    (root / "job" / "step" / "cpu.max").write_text("max 100000\n")
    proc = tmp_path / "cgroup"
    proc.write_text("0::/job/step\n")
    assert cgroup_cpu_quota(root, proc) == pytest.approx(1.5)  # the parent's limit holds for its children
    (root / "job" / "cpu.max").write_text("max 100000\n")
    assert cgroup_cpu_quota(root, proc) is None
    v1 = tmp_path / "v1"
    (v1 / "cpu,cpuacct").mkdir(parents=True)
    (v1 / "cpu,cpuacct" / "cpu.cfs_quota_us").write_text("200000\n")
    (v1 / "cpu,cpuacct" / "cpu.cfs_period_us").write_text("100000\n")
    proc.write_text("4:cpu,cpuacct:/\n")
    assert cgroup_cpu_quota(v1, proc) == pytest.approx(2.0)
    (v1 / "cpu,cpuacct" / "cpu.cfs_quota_us").write_text("-1\n")
    assert cgroup_cpu_quota(v1, proc) is None


def test_active_runs_count_live_processes_only(tmp_path):
    import subprocess
    import sys

    from landsurge.runs.threads import ActiveRuns

    runs = ActiveRuns(tmp_path)
    assert runs.count() == 1  # not registered: itself
    runs.register()
    assert runs.count() == 1
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (tmp_path / str(other.pid)).touch()
        assert runs.count() == 2
    finally:
        other.kill()
        other.wait()
    assert runs.count() == 1  # the ended process's file is dropped
    assert not (tmp_path / str(other.pid)).exists()
    # a file whose pid now belongs to another process (a different start time) is stale
    (tmp_path / "1").write_text("-1")  # pid 1 exists, and no process starts at tick -1
    assert runs.count() == 1 and not (tmp_path / "1").exists()
    runs.unregister()
    assert not any(tmp_path.iterdir())


CHILD = """
import json, os, subprocess, sys
import numba
from landsurge.runs.threads import ActiveRuns, ThreadShare
folder = sys.argv[1]
other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
open(os.path.join(folder, str(other.pid)), "w").close()
seen = {"pool": numba.get_num_threads()}
share = ThreadShare(ActiveRuns(folder))
share.usable = 2
with share:
    seen["beside_another"] = numba.get_num_threads()
    seen["registered"] = os.path.exists(os.path.join(folder, str(os.getpid())))
    other.kill(); other.wait()
    seen["alone_again"] = share.update(force=True)
seen["after"] = numba.get_num_threads()
seen["summary"] = share.summary()
os.environ["LANDSURGE_THREADS"] = "1"
with ThreadShare(ActiveRuns(folder)) as fixed:
    seen["fixed"] = numba.get_num_threads()
seen["fixed_summary"] = fixed.summary()
print(json.dumps(seen))
"""


def test_a_run_takes_its_share_and_gives_it_back(tmp_path):
    """In a process with a 2-thread pool (the tests themselves run with one): beside another registered run it
    takes one thread, alone again both, and numba's count is restored after it."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, NUMBA_NUM_THREADS="2")
    env.pop("LANDSURGE_THREADS", None)
    out = subprocess.run([sys.executable, "-c", CHILD, str(tmp_path)], env=env, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    seen = json.loads(out.stdout.strip().splitlines()[-1])
    assert seen["pool"] == 2
    assert seen["beside_another"] == 1 and seen["registered"]
    assert seen["alone_again"] == 2
    assert seen["after"] == 2
    assert seen["summary"]["concurrent_runs_max"] == 2 and seen["summary"]["threads_min"] == 1
    assert seen["summary"]["threads_max"] == 2 and not seen["summary"]["threads_fixed"]
    assert seen["fixed"] == 1 and seen["fixed_summary"]["threads_fixed"]
    assert not any(tmp_path.iterdir())  # every run unregistered


def test_a_report_without_the_animation(tmp_path):
    """animation=False (batch --no-animation): the report is built, the frames are kept for a later
    `landsurge report`, and no animation is made."""
    scene = load_scene(study_path("wedge_slide"), ["resolution.dx_m=0.05", "time.t_end_s=0.05",
                                                    "output.progress=false", "output.animation_frames=3"])
    clock = StageClock()
    run_scene(scene, tmp_path, progress=False, clock=clock, animation=False)
    assert (tmp_path / "report.pdf").is_file() and (tmp_path / "frames.npz").is_file()
    assert not (tmp_path / "animation.mp4").exists() and not (tmp_path / "animation.gif").exists()
    assert "animation" not in clock.seconds and clock.seconds["report"] > 0.0
