"""The shipped landslide studies: a coarse CI run with an analytic check of the dry phase, and the long
validation runs (marked) whose figures docs/landslides.md quotes."""
import math

import numpy as np
import pandas as pd
import pytest

from conftest import STUDIES
from landsurge.workflows.runner import run_scene
from landsurge.scenes.loading import load_scene


def test_reservoir_study_coarse(tmp_path):
    """dx = 4 m, to t = 6 s: on the dry bank the slide accelerates uniformly at g (sin 20 - mu cos 20) and its
    front meets the water at t = 4 s by design (start_s_m); no water enters the slide or the ground."""
    scene = load_scene(STUDIES / "reservoir_landslide.yaml", ["resolution.dx_m=4.0", "time.t_end_s=6.0",
                                                               "output.snapshot_times_s=[5.0]", "output.progress=false"])
    result = run_scene(scene, tmp_path, progress=False)
    s = result.summary
    assert s["status"] == "ok"
    assert s["fluid_particles_inside_slide"] == 0 and s["fluid_particles_below_ground"] == 0
    assert s["fluid_particles_accounted"]
    theta = math.atan2(72.0 - 42.0, 82.42)  # the dry bank, 20.0 degrees (profile points to 0.01 m)
    a_dry = 9.81 * (math.sin(theta) - math.tan(math.radians(12.0)) * math.cos(theta))
    # the front point of the soil slide touches the level first; the step is ~5 ms
    assert s["impact_time_s"] == pytest.approx(4.0, abs=0.02)
    assert s["impact_speed_mps"] == pytest.approx(a_dry * s["impact_time_s"], rel=2e-3)
    slide = pd.read_csv(tmp_path / "slide.csv")
    dry = slide[slide["time_s"] < 3.9]
    assert np.allclose(dry["a_mps2"], a_dry, rtol=1e-6)
    assert np.allclose(dry["s_m"], 0.5 * a_dry * dry["time_s"] ** 2, rtol=1e-6, atol=1e-9)
    assert (tmp_path / "snapshot_t_0005.000s.png").is_file()


@pytest.mark.validation
@pytest.mark.parametrize("kind", ["rigid", "soil"])
def test_wedge_motion_converges(tmp_path, kind):
    """Coupled wedge at dx = 0.05 and 0.025 m: it approaches a terminal speed on the slope (its acceleration
    over 0.6-0.85 s, before the slope ends, is below a quarter of the first 0.1 s's) and its motion changes
    little when dx halves.  Measured: acceleration ratio rigid 0.09 / 0.16, soil -0.10 / 0.04; max speed
    rigid 1.218 -> 1.200 m/s (1.5 %), soil 1.052 -> 0.982 m/s (7.1 %) in these 1 s runs; s(0.5 s) 0.342 -> 0.306 m (11 %) and
    0.330 -> 0.294 m (11 %)."""
    runs = {}
    for dx in (0.05, 0.025):
        scene = load_scene(STUDIES / "wedge_slide.yaml", [f"resolution.dx_m={dx}", f"slide.kind={kind}",
                                                          "time.t_end_s=1.0", "output.snapshot_times_s=[]",
                                                          "output.progress=false"])
        result = run_scene(scene, tmp_path / f"dx{dx}", progress=False, plots=False)
        assert result.summary["fluid_particles_inside_slide"] == 0
        assert result.summary["fluid_particles_below_ground"] == 0
        runs[dx] = (result.summary, pd.read_csv(tmp_path / f"dx{dx}" / "slide.csv"))
    coarse, fine = runs[0.05], runs[0.025]
    v_coarse, v_fine = coarse[0]["max_slide_speed_mps"], fine[0]["max_slide_speed_mps"]
    change = abs(v_fine - v_coarse) / v_fine
    print(f"{kind}: max speed {v_coarse:.3f} -> {v_fine:.3f} m/s ({100 * change:.1f} %)")
    assert change < 0.10
    t = fine[1]["time_s"].to_numpy()
    v = fine[1]["v_mps"].to_numpy()
    s_half = np.interp(0.5, coarse[1]["time_s"], coarse[1]["s_m"]), np.interp(0.5, t, fine[1]["s_m"])
    assert abs(s_half[1] - s_half[0]) / s_half[1] < 0.15
    first = np.interp(0.1, t, v) / 0.1
    late = (np.interp(0.85, t, v) - np.interp(0.6, t, v)) / 0.25
    assert abs(late) < 0.25 * first


@pytest.mark.validation
def test_reservoir_study_timeline(tmp_path):
    """The paper's dx = 1 m study (about 10 minutes on 2 cores): the designed timeline and the clean run."""
    scene = load_scene(STUDIES / "reservoir_landslide.yaml", ["output.progress=false"])
    result = run_scene(scene, tmp_path, progress=False)
    s = result.summary
    assert s["status"] == "ok"
    assert s["fluid_particles_inside_slide"] == 0 and s["fluid_particles_below_ground"] == 0
    assert s["impact_time_s"] == pytest.approx(4.0, abs=0.01)
    slide = pd.read_csv(tmp_path / "slide.csv")
    late = slide[slide["time_s"] > 5.0]
    t_peak = float(late["time_s"].iloc[int(np.argmax(late["a_mps2"]))])
    assert 9.0 < t_peak < 12.0  # the paper: about 11 s
    assert s["max_slide_speed_mps"] == pytest.approx(17.6, rel=0.1)  # the paper: 17.6 m/s
    assert s["max_wave_amplitude_m"] > 2.0 and s["max_runup_m"] > 1.0
