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

from landsurge.output.files import atomic_path
from landsurge.scenes.schema import Scene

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
    from landsurge.landslide.path import GroundPath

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


# one colour scale for the water speed of every snapshot (PNGs and report pages) and every animation frame of
# a run: this percentile of the water speeds pooled over all of them, so that a few splash particles do not
# wash the rest out; faster water takes the top colour (the colour bar's arrow)
SPEED_PERCENTILE = 99.5
SPEED_CMAP = "viridis"


def water_speed_scale(speeds, percentile: float = SPEED_PERCENTILE) -> float:
    """The top of the speed colour scale (m/s) shared by all snapshots and frames of a run: the ``percentile``
    of the water speeds of all of them pooled (``speeds``: one array per snapshot or frame); the largest speed
    where that percentile is 0, 1 m/s where there is no moving water."""
    arrays = [np.asarray(s, dtype=np.float64).ravel() for s in speeds]
    pooled = np.concatenate(arrays) if arrays else np.zeros(0)
    pooled = pooled[np.isfinite(pooled)]
    if pooled.size == 0:
        return 1.0
    top = float(np.percentile(pooled, percentile))
    if top <= 0.0:
        top = float(pooled.max())
    return top if top > 0.0 else 1.0


def run_water_speeds(out_dir) -> list:
    """The water speeds of a result folder's animation frames (frames.npz) and snapshots (snapshots/t_*.npz),
    one array per frame or snapshot: what :func:`water_speed_scale` pools."""
    out_dir = Path(out_dir)
    speeds = []
    frames = out_dir / "frames.npz"
    if frames.is_file():
        with np.load(frames) as fr:
            if "speed" in fr.files and "offsets" in fr.files:
                off = np.asarray(fr["offsets"], dtype=np.int64)
                water = np.asarray(fr["kind"]) == 0
                speed = np.asarray(fr["speed"], dtype=np.float64)
                speeds += [speed[a:b][water[a:b]] for a, b in zip(off[:-1], off[1:])]
    folder = out_dir / "snapshots"
    for path in sorted(folder.glob("t_*.npz")) if folder.is_dir() else []:
        with np.load(path) as d:
            speeds.append(np.asarray(d["speed"], dtype=np.float64)[np.asarray(d["kind"]) == 0])
    return speeds


def run_speed_scale(out_dir) -> float:
    """:func:`water_speed_scale` of a result folder's frames and snapshots."""
    return water_speed_scale(run_water_speeds(out_dir))


def speed_label(vmax: float, percentile: float = SPEED_PERCENTILE) -> str:
    """The colour bar's label: the quantity and the top of the run's shared scale (the percentile of the water
    speeds of all its snapshots and frames, :func:`water_speed_scale`)."""
    return f"water speed (m/s)\ntop {vmax:.3g} m/s = {percentile:g}th percentile"


def colorbar_beside(fig, axes, mappable, *, label, pad_in=0.08, width_in=0.13, fontsize=8.0):
    """A colour bar as tall as ``axes`` (one Axes or a list, stacked), just right of them: with an equal aspect
    the axes are smaller than their grid cells, and a bar fitted to the cells would be taller than the plot.
    Faster values than the scale's top take its top colour (the arrow). Returns the colour bar."""
    axes = list(axes) if isinstance(axes, (list, tuple)) else [axes]
    for ax in axes:
        ax.apply_aspect()
    boxes = [ax.get_position() for ax in axes]
    x1 = max(b.x1 for b in boxes)
    y0, y1 = min(b.y0 for b in boxes), max(b.y1 for b in boxes)
    width_px, dpi = fig.bbox.width, fig.dpi
    cax = fig.add_axes((x1 + pad_in * dpi / width_px, y0, width_in * dpi / width_px, y1 - y0))
    bar = fig.colorbar(mappable, cax=cax, extend="max")
    bar.set_label(label, fontsize=fontsize)
    bar.ax.tick_params(labelsize=fontsize)
    return bar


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
    snaps = sorted((out_dir / "snapshots").glob("t_*.npz")) if (out_dir / "snapshots").is_dir() else []
    if snaps:
        vmax = run_speed_scale(out_dir)
        try:
            spacing = json.loads((out_dir / "summary.json").read_text()).get("dx_m")
        except (OSError, ValueError):
            spacing = None
        for snap in snaps:
            made.append(plot_snapshot(scene, snap, out_dir / f"snapshot_{snap.stem}.png", vmax=vmax,
                                      spacing=spacing))
    return made


def _label_offsets(fig, labels, gap_pt=1.0):
    """Vertical offsets (points) that lift each of ``labels`` (texts placed in order) clear of the ones before
    it: a label whose box meets an earlier one goes up by that one's height, until it meets none."""
    renderer = FigureCanvasAgg(fig).get_renderer()
    placed, lifts = [], []
    to_pt = 72.0 / fig.dpi
    for text in labels:
        lift = 0.0
        for _ in range(len(placed) + 1):
            box = text.get_window_extent(renderer).translated(0.0, lift / to_pt)
            hits = [b for b in placed if box.overlaps(b)]
            if not hits:
                break
            lift = max(b.y1 for b in hits) * to_pt - box.y0 * to_pt + lift + gap_pt
        placed.append(text.get_window_extent(renderer).translated(0.0, lift / to_pt))
        lifts.append(lift)
    return lifts


def plot_slide_path(scene, sl, path_png):
    """The slide's outline at six times over the run on the valley, to scale, each with its time; labels that
    would overlap (a slide that slows down or stops) are lifted clear of each other, with a leader line."""
    from landsurge.scenes.slide import make_body

    path, gx, gz = _ground(scene)
    body = make_body(scene, path)
    fig = Figure(figsize=(8.0, 3.6), dpi=DPI)
    ax = fig.add_subplot(111)
    _draw_valley(ax, scene, gx, gz)
    times = np.linspace(sl["time_s"].iloc[0], sl["time_s"].iloc[-1], 6)
    anchors, labels = [], []
    for k, t in enumerate(times):
        s = float(np.interp(t, sl["time_s"], sl["s_m"])) + scene.slide.start_s_m
        ox, oz = body.outline(s, 8)
        ax.fill(ox, oz, color="#8c510a", alpha=0.25 + 0.6 * k / max(len(times) - 1, 1), lw=0.5, ec="k")
        anchors.append((float(np.mean(ox)), float(np.max(oz))))
    ax.plot(sl["centre_x_m"], sl["centre_z_m"], color="k", lw=0.8, ls=":", label="centre of the slide")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title(f"{scene.name}: slide path (outline at the times marked)", fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    ax.apply_aspect()
    for (x, z), t in zip(anchors, times):
        labels.append(ax.annotate(f"{t:.3g} s", (x, z), xytext=(0, 2), textcoords="offset points", fontsize=7,
                                  ha="center", va="bottom"))
    for text, lift, (x, z) in zip(labels, _label_offsets(fig, labels), anchors):
        if lift > 0.0:
            text.remove()
            ax.annotate(text.get_text(), (x, z), xytext=(0, 2 + lift), textcoords="offset points", fontsize=7,
                        ha="center", va="bottom", arrowprops=dict(arrowstyle="-", lw=0.5, color="0.3",
                                                                  shrinkA=0, shrinkB=0))
    return _save(fig, path_png)


def plot_envelope(scene, env, path_png):
    """The highest water surface over the run on the valley; its peak is marked and named in the legend, which
    stands under the plot (a note beside the mark ran off the figure or over the legend)."""
    _, gx, gz = _ground(scene)
    fig = Figure(figsize=(8.0, 3.6))
    ax = fig.add_subplot(111)
    _draw_valley(ax, scene, gx, gz)
    level = scene.valley.water_level_m
    ax.plot(env["x_m"], level + env["max_elevation_m"], color="tab:red", lw=1.2, label="highest water surface")
    k = int(np.argmax(env["max_elevation_m"]))
    ax.plot(env["x_m"].iloc[k], level + env["max_elevation_m"].iloc[k], "v", color="k", ls="none", clip_on=False,
            label=f"its peak: {env['max_elevation_m'].iloc[k]:.3g} m above still water at "
                  f"x = {env['x_m'].iloc[k]:.3g} m, t = {env['time_of_max_s'].iloc[k]:.3g} s")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title(f"{scene.name}: maximum water surface over the run", fontsize=10)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)  # clear of all
    return _save(fig, path_png)


def snapshot_figure(scene, data, *, vmax=None, spacing=None) -> Figure:
    """One snapshot as a figure: the water coloured by speed on the shared scale ``vmax`` (m/s; the snapshot's
    own largest speed when None), the slide, the ground and the free surface, to scale, as on the report's
    snapshot pages; the colour bar as tall as the plot."""
    from landsurge.reports.panels import _surface, _valley_limits, draw_particles

    spacing = float(spacing or scene.resolution.dx_m)
    fig = Figure(figsize=(8.0, 3.6), dpi=DPI)
    ax = fig.add_axes((0.08, 0.14, 0.78, 0.74))
    fluid = np.asarray(data["kind"]) == 0
    if vmax is None:
        vmax = water_speed_scale([np.asarray(data["speed"])[fluid]], 100.0)
    limits = _valley_limits(scene, np.asarray(data["z"])[fluid]) if scene.valley is not None else None
    sc = draw_particles(ax, data, lines=_surface(data, spacing), vmax=vmax,
                        scene=scene if scene.valley is not None else None, spacing=spacing, limits=limits)
    colorbar_beside(fig, ax, sc, label=speed_label(vmax))
    ax.set_title(f"{scene.name}: t = {float(data['time_s']):.3f} s", fontsize=10)
    return fig


def plot_snapshot(scene, npz_path, path_png, *, vmax=None, spacing=None):
    with np.load(npz_path) as npz:
        data = {k: npz[k] for k in npz.files}
    return _save(snapshot_figure(scene, data, vmax=vmax, spacing=spacing), path_png)
