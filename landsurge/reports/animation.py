"""The particle animation of a valley run (``animation.mp4`` where matplotlib finds ffmpeg, else
``animation.gif``) from its ``frames.npz``."""
from __future__ import annotations

import json
from pathlib import Path

import matplotlib
import matplotlib.cm
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from landsurge.reports.landslide_plots import SPEED_CMAP, run_speed_scale, speed_label
from landsurge.output.files import atomic_path
from landsurge.scenes.schema import Scene
from landsurge.runs.surface import free_surface_lines
from landsurge.reports.pages import RC
from landsurge.reports.panels import _draw_ground, _draw_moving, _marker_size, _valley_limits


# ----------------------------------------------------------------------------- animation
def write_animation(result_dir, *, fps=12, dpi=100, out_stem="animation", max_gif_frames=600):
    """The particle animation from result_dir/frames.npz: water coloured by speed, the slide, the ground and
    the free-surface line, one frame per stored time; ``animation.mp4`` when matplotlib finds ffmpeg (the
    frames are piped to it), else ``animation.gif`` (at most ``max_gif_frames`` frames, evenly picked).
    Returns the path, or None when frames.npz is absent or holds no frame."""
    import subprocess

    from matplotlib import animation
    from PIL import Image

    result_dir = Path(result_dir)
    path = result_dir / "frames.npz"
    if not path.is_file():
        return None
    scene = Scene.model_validate(json.loads((result_dir / "scene.json").read_text()))
    with np.load(path) as npz:
        fr = {k: npz[k] for k in npz.files}
    times, off = np.asarray(fr["time_s"], dtype=float), np.asarray(fr["offsets"], dtype=np.int64)
    if times.size == 0:
        return None
    spacing = float(fr["spacing_m"]) if "spacing_m" in fr else scene.resolution.dx_m
    x_all, z_all = np.asarray(fr["x"], dtype=float), np.asarray(fr["z"], dtype=float)
    kind_all, body_all = np.asarray(fr["kind"]), np.asarray(fr["body"])
    speed_all = np.asarray(fr["speed"], dtype=np.float64)
    fl = kind_all == 0
    vmax = run_speed_scale(result_dir)  # the scale of the snapshots too: all frames and snapshots pooled
    ground = (np.asarray(fr.get("ground_x", np.zeros(0)), dtype=float),
              np.asarray(fr.get("ground_z", np.zeros(0)), dtype=float))
    if scene.valley is not None:
        limits = _valley_limits(scene, z_all[fl] if fl.any() else None)
    else:
        allx, allz = np.concatenate([x_all, ground[0]]), np.concatenate([z_all, ground[1]])
        pad = 2 * spacing
        limits = ((allx.min() - pad, allx.max() + pad), (allz.min() - pad, allz.max() + pad))
    # axes to the aspect of the domain: 7 in wide (at most 6 in tall), margins for labels and the colour bar
    aspect = (limits[1][1] - limits[1][0]) / max(limits[0][1] - limits[0][0], 1e-12)
    ax_w = 7.0 if 7.0 * aspect <= 6.0 else 6.0 / aspect
    ax_h = float(np.clip(ax_w * aspect, 1.2, 6.0))
    fig_w, fig_h = ax_w + 1.9, ax_h + 0.95
    figsize = (fig_w, fig_h)
    ax_rect = (0.75 / fig_w, 0.55 / fig_h, ax_w / fig_w, ax_h / fig_h)
    cax_rect = ((0.75 + ax_w + 0.15) / fig_w, 0.55 / fig_h, 0.15 / fig_w, ax_h / fig_h)
    use_mp4 = animation.writers.is_available("ffmpeg")
    frames = np.arange(times.size)
    if not use_mp4 and frames.size > max_gif_frames:
        frames = np.unique(np.linspace(0, times.size - 1, max_gif_frames).round().astype(int))
    with matplotlib.rc_context(RC):
        fig = Figure(figsize=figsize, dpi=dpi)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_axes(ax_rect)
        ax.set_xlim(*limits[0])
        ax.set_ylim(*limits[1])
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
        size = _marker_size(ax, limits, spacing, int(fl.sum() / times.size))
        _draw_ground(ax, scene, ground, size)
        mappable = matplotlib.cm.ScalarMappable(Normalize(0.0, max(vmax, 1e-9)), SPEED_CMAP)
        bar = fig.colorbar(mappable, cax=fig.add_axes(cax_rect), extend="max")
        bar.set_label(speed_label(vmax), fontsize=7)
        bar.ax.tick_params(labelsize=7)
        title = fig.text(ax_rect[0], 1.0 - 0.2 / fig_h, "", fontsize=10, va="center", animated=True)
        canvas.draw()
        background = canvas.copy_from_bbox(fig.bbox)

        def render(k):
            a, b = int(off[k]), int(off[k + 1])
            d = {"x": x_all[a:b], "z": z_all[a:b], "speed": speed_all[a:b], "kind": kind_all[a:b],
                 "body": body_all[a:b]}
            fluid = d["kind"] == 0
            solid = (np.concatenate([ground[0], d["x"][~fluid]]), np.concatenate([ground[1], d["z"][~fluid]]))
            lines = free_surface_lines(d["x"][fluid], d["z"][fluid], spacing, solid=solid, min_length=2 * spacing)
            canvas.restore_region(background)
            artists = _draw_moving(ax, d, lines=lines, vmax=vmax, size=size, animated=True)
            for art in artists:
                ax.draw_artist(art)
            title.set_text(f"{scene.name}: t = {times[k]:.2f} s")
            fig.draw_artist(title)
            rgb = np.asarray(canvas.buffer_rgba())[..., :3].copy()
            for art in artists:
                art.remove()
            return rgb

        out = result_dir / f"{out_stem}.{'mp4' if use_mp4 else 'gif'}"
        if use_mp4:
            try:
                first = render(int(frames[0]))
                h, w = (first.shape[0] // 2) * 2, (first.shape[1] // 2) * 2
                with atomic_path(out) as tmp:
                    cmd = [animation.FFMpegWriter.bin_path(), "-y", "-loglevel", "error", "-f", "rawvideo",
                           "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", str(fps), "-i", "-", "-pix_fmt", "yuv420p",
                           "-vcodec", "libx264", "-f", "mp4", str(tmp)]
                    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE)
                    proc.stdin.write(first[:h, :w].tobytes())
                    for k in frames[1:]:
                        proc.stdin.write(render(int(k))[:h, :w].tobytes())
                    proc.stdin.close()
                    if proc.wait() != 0:
                        raise RuntimeError("ffmpeg failed")
                return out
            except (OSError, RuntimeError):
                out = result_dir / f"{out_stem}.gif"
        rgb = [render(int(k)) for k in frames]
    # one palette for all frames (from the first, middle and last), so that colours do not flicker
    sample = np.concatenate([rgb[0], rgb[len(rgb) // 2], rgb[-1]], axis=0)
    palette = Image.fromarray(sample).quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in rgb]
    del rgb
    with atomic_path(out) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=int(round(1000 / fps)),
                       loop=0)
    return out
