"""The files a valley run leaves for reports and animations (frames.npz, surface.npz/.csv), the provenance
in its summary, and the live view: each checked against what the run itself measured."""
import json

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from conftest import STUDIES
from landsurge.runs.live import LiveView
from landsurge.workflows.runner import run_scene
from landsurge.scenes.loading import load_scene

T_END = 2.0
FRAMES = 10


@pytest.fixture(scope="module")
def coarse_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reservoir_dx4")
    scene = load_scene(STUDIES / "reservoir_landslide.yaml", [
        "resolution.dx_m=4.0", f"time.t_end_s={T_END}", "output.snapshot_times_s=[]",
        f"output.animation_frames={FRAMES}", "time.output_interval_s=0.1"])
    # no throttle (every output redraws): with max_share = 1 a slow first redraw (cold caches on a busy machine)
    # could hold the next one past the end of this short run; the throttle has its own test
    view = LiveView(out, every_s=0.0, max_share=1e9, window=False)
    result = run_scene(scene, out, progress=False, plots=False, live=view)
    return out, result, view


def test_frames_hold_every_moving_particle(coarse_run):
    out, result, _ = coarse_run
    s = result.summary
    d = np.load(out / "frames.npz")
    t = d["time_s"]
    assert len(t) == FRAMES + 1
    assert t[0] == 0.0 and t[-1] == pytest.approx(T_END, abs=0.02)
    assert np.all(np.diff(t) > 0)
    offsets = d["offsets"]
    assert offsets[0] == 0 and offsets[-1] == len(d["x"]) == len(d["speed"]) == len(d["kind"])
    for k in range(len(t)):
        kind = d["kind"][offsets[k]:offsets[k + 1]]
        body = d["body"][offsets[k]:offsets[k + 1]]
        assert np.count_nonzero(kind == 0) == s["n_fluid_particles"]  # none removed in this run
        assert np.count_nonzero((kind == 1) & (body > 0)) == s["n_slide_particles"]
    assert s["fluid_particles_removed"] == 0
    # the ground is stored once: every wall particle that is not the slide
    assert len(d["ground_x"]) == s["n_wall_particles"] - s["n_slide_particles"]
    assert float(d["spacing_m"]) == pytest.approx(4.0)


def test_surface_series_matches_the_gauges(coarse_run):
    """The gauges are read off the same surface profile: G = max of the 3 bins around the gauge - level."""
    out, result, _ = coarse_run
    d = np.load(out / "surface.npz")
    ts = pd.read_csv(out / "timeseries.csv")
    assert d["z_m"].shape == (len(ts), len(d["x_m"]))
    assert np.allclose(d["time_s"], ts["time_s"])
    scene = load_scene(STUDIES / "reservoir_landslide.yaml")
    x0, sp, level = d["x_m"][0] - 2.0, 4.0, float(d["level_m"])
    for g in scene.gauges:
        k = int(np.clip((g.x_m - x0) / sp, 0, len(d["x_m"]) - 1))
        window = d["z_m"][:, max(k - 1, 0):k + 2]
        expected = np.nanmax(window, axis=1) - level
        assert np.allclose(ts[f"{g.name}_m"], expected, atol=1e-9, equal_nan=True)
    csv = pd.read_csv(out / "surface.csv")
    assert list(csv.columns[:2]) == ["time_s", f"z_at_x_{d['x_m'][0]:.6g}_m"]
    assert np.allclose(csv.iloc[:, 1:].to_numpy(), d["z_m"], rtol=1e-5, equal_nan=True)
    # still water at t = 0: the surface is the still-water level where the valley is wet
    wet = np.isfinite(d["z_m"][0])
    assert wet.sum() > 10
    assert np.allclose(d["z_m"][0][wet], level, atol=0.5 * sp + 1e-9)


def test_summary_provenance(coarse_run):
    out, result, _ = coarse_run
    s = json.loads((out / "summary.json").read_text())
    assert s["finished_at"][:4].isdigit() and "T" in s["finished_at"]
    # the revision is the checkout's own (tests run from a checkout); None only where git cannot read it
    import subprocess
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=STUDIES.parent, capture_output=True, text=True)
    if head.returncode != 0:
        assert s["git_revision"] is None
    else:
        assert s["git_revision"].split("+")[0] == head.stdout.strip()


def test_live_view_writes_its_png_and_its_cost(coarse_run):
    out, result, view = coarse_run
    assert view.redraws >= 2
    png = out / "live.png"
    assert png.is_file()
    img = np.asarray(Image.open(png).convert("L"))
    assert img.std() > 10 and len(np.unique(img)) > 20  # a drawing, not a blank page
    assert result.summary["live_time_s"] >= view.render_time_s > 0.0


def test_live_view_throttles_itself():
    """After a redraw of r seconds the next waits max(every_s, r / max_share): the share stays bounded."""
    calls = []

    class Slow(LiveView):
        def draw(self, sim, columns):
            calls.append(1)

    view = Slow("/nonexistent", every_s=3600.0, window=False)
    for _ in range(100):
        view.update(None, {})
    assert len(calls) == 1


def test_max_amplitude_is_taken_over_open_water(coarse_run):
    """max_wave_amplitude_m is the envelope's maximum where the still water is at least 0.2 H deep (nearer
    the shores the height above the level is swash, reported as run-up)."""
    from landsurge.scenes.slide import make_path

    out, result, _ = coarse_run
    s = result.summary
    scene = load_scene(STUDIES / "reservoir_landslide.yaml")
    env = pd.read_csv(out / "envelope.csv")
    depth = scene.valley.water_level_m - make_path(scene).elevation(env["x_m"].to_numpy())
    deep = depth >= 0.2 * scene.water_depth_m
    assert s["wave_amplitude_min_depth_m"] == pytest.approx(10.0)
    k = env["max_elevation_m"].where(deep).idxmax()
    assert s["max_wave_amplitude_m"] == pytest.approx(env["max_elevation_m"][k], abs=1e-9)
    assert s["x_of_max_wave_amplitude_m"] == pytest.approx(env["x_m"][k], abs=1e-9)
