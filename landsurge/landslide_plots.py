"""Figures of a valley run, built from its result files alone (scene.json, slide.csv, timeseries.csv,
envelope.csv, snapshots/*.npz): slide acceleration and velocity against time (Miao et al. Figs. 5-6), the
slide's path, gauge records, run-up, the maximum-elevation envelope and particle snapshots (Fig. 7)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .output.files import atomic_path
from .scene import Scene

DPI = 150


def _save(fig: Figure, path: Path) -> Path:
    FigureCanvasAgg(fig)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=DPI, format="png", bbox_inches="tight")
    return path


def _series_plot(t, ys, labels, ylabel, title, path):
    fig = Figure(figsize=(7.0, 3.8))
    ax = fig.add_subplot(111)
    for y, label in zip(ys, labels):
        ax.plot(t, y, lw=1.4, label=label)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    if len(ys) > 1:
        ax.legend(fontsize=8)
    return _save(fig, path)


def _ground(scene: Scene):
    from .landslide.path import GroundPath

    path = GroundPath(scene.valley.model_profile_m, scene.valley.corner_radius_m)
    _, x, z, _, _ = path.sample(max(path.length_m / 2000.0, 1e-3))
    return path, x, z


def _draw_valley(ax, scene, gx, gz):
    level = scene.valley.water_level_m
    ax.fill_between(gx, gz, gz.min() - 0.05 * (gz.max() - gz.min() + 1e-9), color="#c8b89a", lw=0)
    ax.plot(gx, gz, color="#6b5a3e", lw=1.2)
    wet = gz < level
    end = scene.valley.absorbing_end
    if end is not None and end.active:  # the water ends at the piston's face; the bed beyond is its travel
        wet &= gx <= end.x_m
        z_end = scene.valley.end_bed_z_m
        ax.plot([end.x_m, end.x_m], [z_end, max(gz.max(), level)], color="0.35", lw=3, solid_capstyle="butt")
        ax.text(end.x_m, max(gz.max(), level), " absorbing piston", fontsize=7, color="0.35", ha="left", va="top")
    ax.fill_between(gx, gz, level, where=wet, color="#a9cbe8", alpha=0.5, lw=0)
    ax.axhline(level, color="#3b78b5", lw=0.6, ls="--")


def plot_valley_results(out_dir) -> list[Path]:
    out_dir = Path(out_dir)
    scene = Scene.model_validate(json.loads((out_dir / "scene.json").read_text()))
    made = []
    name = scene.name
    if (out_dir / "slide.csv").is_file():
        sl = pd.read_csv(out_dir / "slide.csv")
        t = sl["time_s"].to_numpy()
        mode = f"{scene.slide.kind}, {scene.slide.mode}"
        made.append(_series_plot(t, [sl["a_mps2"]], ["a"], "slide acceleration a (m/s$^2$)",
                                 f"{name}: slide acceleration ({mode})", out_dir / "slide_acceleration.png"))
        made.append(_series_plot(t, [sl["v_mps"]], ["v"], "slide velocity v (m/s)",
                                 f"{name}: slide velocity ({mode})", out_dir / "slide_velocity.png"))
        made.append(_series_plot(t, [sl["s_m"]], ["s"], "distance along the ground s (m)",
                                 f"{name}: slide distance", out_dir / "slide_distance.png"))
        made.append(plot_slide_path(scene, sl, out_dir / "slide_path.png"))
    ts = pd.read_csv(out_dir / "timeseries.csv")
    gauges = [c for c in ts.columns if c.endswith("_m") and c != "runup_m"]
    if gauges:
        made.append(_series_plot(ts["time_s"], [ts[c] for c in gauges], [c[:-2] for c in gauges],
                                 "surface elevation above still water (m)", f"{name}: wave gauges",
                                 out_dir / "gauges.png"))
    if "runup_m" in ts:
        made.append(_series_plot(ts["time_s"], [ts["runup_m"]], ["run-up"], "run-up above still water (m)",
                                 f"{name}: run-up on the far bank", out_dir / "runup.png"))
    if (out_dir / "envelope.csv").is_file():
        made.append(plot_envelope(scene, pd.read_csv(out_dir / "envelope.csv"), out_dir / "envelope.png"))
    for snap in sorted((out_dir / "snapshots").glob("t_*.npz")) if (out_dir / "snapshots").is_dir() else []:
        made.append(plot_snapshot(scene, snap, out_dir / f"snapshot_{snap.stem}.png"))
    return made


def plot_slide_path(scene, sl, path_png):
    from .coupling import make_body

    path, gx, gz = _ground(scene)
    body = make_body(scene, path)
    fig = Figure(figsize=(8.0, 3.6))
    ax = fig.add_subplot(111)
    _draw_valley(ax, scene, gx, gz)
    times = np.linspace(sl["time_s"].iloc[0], sl["time_s"].iloc[-1], 6)
    for k, t in enumerate(times):
        s = float(np.interp(t, sl["time_s"], sl["s_m"])) + scene.slide.start_s_m
        ox, oz = body.outline(s, 8)
        ax.fill(ox, oz, color="#8c510a", alpha=0.25 + 0.6 * k / max(len(times) - 1, 1), lw=0.5, ec="k")
        ax.annotate(f"{t:.2f} s", (float(np.mean(ox)), float(np.max(oz))), fontsize=7, ha="center", va="bottom")
    ax.plot(sl["centre_x_m"], sl["centre_z_m"], color="k", lw=0.8, ls=":", label="centre of the slide")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title(f"{scene.name}: slide path", fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    return _save(fig, path_png)


def plot_envelope(scene, env, path_png):
    _, gx, gz = _ground(scene)
    fig = Figure(figsize=(8.0, 3.6))
    ax = fig.add_subplot(111)
    _draw_valley(ax, scene, gx, gz)
    level = scene.valley.water_level_m
    ax.plot(env["x_m"], level + env["max_elevation_m"], color="tab:red", lw=1.2, label="highest water surface")
    k = int(np.argmax(env["max_elevation_m"]))
    ax.plot(env["x_m"].iloc[k], level + env["max_elevation_m"].iloc[k], "v", color="tab:red")
    ax.annotate(f"{env['max_elevation_m'].iloc[k]:.3g} m at t = {env['time_of_max_s'].iloc[k]:.3g} s",
                (env["x_m"].iloc[k], level + env["max_elevation_m"].iloc[k]), fontsize=8,
                xytext=(5, 5), textcoords="offset points")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title(f"{scene.name}: maximum water surface over the run", fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    return _save(fig, path_png)


def plot_snapshot(scene, npz_path, path_png):
    data = np.load(npz_path)
    fig = Figure(figsize=(8.0, 3.6))
    ax = fig.add_subplot(111)
    kind, body = data["kind"], data["body"]
    fluid = kind == 0
    wall = (kind == 1) & (body == 0)
    slide = (kind == 1) & (body > 0)
    size = max(0.5, min(6.0, 3000.0 / max(fluid.sum(), 1)))
    ax.scatter(data["x"][wall], data["z"][wall], s=size, c="#8f8f8f", lw=0)
    ax.scatter(data["x"][slide], data["z"][slide], s=size, c="#8c510a", lw=0)
    sc = ax.scatter(data["x"][fluid], data["z"][fluid], s=size, c=data["speed"][fluid], cmap="viridis", lw=0)
    fig.colorbar(sc, ax=ax, label="speed (m/s)", shrink=0.8)
    ax.axhline(scene.valley.water_level_m, color="#3b78b5", lw=0.5, ls="--")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title(f"{scene.name}: t = {float(data['time_s']):.3f} s", fontsize=10)
    return _save(fig, path_png)
