"""Probe figures built from a run's result files alone (timeseries.csv + scene.json)."""
from __future__ import annotations

import json
import math
from pathlib import Path


from landsurge.output.files import read_timeseries
from landsurge.reports.plots import plot_probe
from landsurge.scenes.schema import Scene
from landsurge.scenes.validation_data import experiment_series


def scalings(exp, scene: Scene):
    """(time factor, value factor, time label, value label) of an experiment's dimensionless axes."""
    g = scene.gravity_mps2
    length = exp.length_scale_m
    sym = exp.length_symbol
    if exp.time_scaling == "t*sqrt(g/L)":
        tf, tl = math.sqrt(g / length), f"t sqrt(g/{sym})"
    else:
        tf, tl = math.sqrt(2.0 * g / length), f"t sqrt(2g/{sym})"
    if exp.value_scaling == "p/(rho*g*L)":
        vf, vl = 1.0 / (scene.water.density_kgm3 * g * length), f"p / (rho g {sym})"
    else:
        vf, vl = 1.0 / length, f"x / {sym}"
    return tf, vf, f"{tl}  ({sym} = {length:g} m)", vl


def experiment_in_si(exp, scene: Scene):
    """The experiment's (t [s], value [SI]) for overlaying on a probe."""
    tf, vf, _, _ = scalings(exp, scene)
    t, v = experiment_series(exp.dataset, exp.time_column, exp.value_column, where=exp.where)
    return t / tf, v / vf


def plot_probes(out_dir) -> list[Path]:
    """One PNG per probe column of out_dir/timeseries.csv, overlaid on the scene's experiments."""
    out_dir = Path(out_dir)
    scene = Scene.model_validate(json.loads((out_dir / "scene.json").read_text()))
    frame = read_timeseries(out_dir)
    written = []
    for probe in scene.probes:
        if probe.column not in frame:
            continue
        exps = [e for e in scene.experiments if e.probe == probe.name]
        experiment, normalise, label, extra = None, None, "experiment", []
        if exps:
            exp = exps[0]
            experiment = experiment_in_si(exp, scene)
            tf, vf, tl, vl = scalings(exp, scene)
            normalise = {"time_factor": tf, "value_factor": vf, "x_label": tl, "y_label": f"{probe.name}: {vl}"}
            label = exp.label
            extra = [(*experiment_in_si(e, scene), e.label) for e in exps[1:]]
        path = out_dir / f"probe_{probe.name}.png"
        plot_probe(frame["time_s"].to_numpy(), frame[probe.column].to_numpy(dtype=float), name=probe.name,
                   unit=probe.unit, out_png=path, experiment=experiment, experiment_label=label,
                   title=f"{scene.name}: {probe.name} (dx = {scene.resolution.dx_m:g} m)", normalise=normalise,
                   extra_experiments=extra)
        written.append(path)
    return written
