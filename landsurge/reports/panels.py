"""Particle panels: the water's particles coloured by speed, the slide, the ground and the water's surface line,
as the snapshot pages, the animation and the benchmarks draw them."""
from __future__ import annotations


import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize

from landsurge.reports.landslide_plots import SPEED_CMAP, _ground, colorbar_beside
from landsurge.runs.surface import free_surface_lines
from landsurge.reports.pages import GROUND_FILL, GROUND_LINE, SLIDE_COLOR, SURFACE_COLOR, WATER_ALPHA_LIGHT


# ----------------------------------------------------------------------------- particle panels
def _marker_size(ax, limits, spacing, n):
    """Scatter marker area (pt^2): 0.8 of the particle spacing at the scale of ``ax`` (equal aspect), or from
    the particle count when the scale is unknown."""
    if limits is None or not spacing:
        return float(np.clip(4000.0 / max(n, 1), 0.15, 8.0))
    (x0, x1), (z0, z1) = limits
    fig = ax.figure
    width_in, height_in = ax.bbox.width / fig.dpi, ax.bbox.height / fig.dpi
    pt_per_m = 72.0 * min(width_in / max(x1 - x0, 1e-12), height_in / max(z1 - z0, 1e-12))
    return float(np.clip((0.8 * spacing * pt_per_m) ** 2, 0.05, 60.0))


def _draw_ground(ax, scene, ground, size):
    """The ground: the filled profile of a valley (and its still-water line), else the ground particles."""
    if scene is not None and scene.valley is not None:
        _, gx, gz = _ground(scene)
        low = gz.min() - 0.05 * (gz.max() - gz.min() + 1e-9)
        ax.fill_between(gx, gz, low, color=GROUND_FILL, lw=0, zorder=1)
        ax.plot(gx, gz, color=GROUND_LINE, lw=1.0, zorder=2)
        ax.axhline(scene.valley.water_level_m, color="#3b78b5", lw=0.6, ls="--", zorder=1)
    elif ground is not None and len(ground[0]):
        ax.scatter(ground[0], ground[1], s=size, c="#8f8f8f", lw=0, rasterized=True, zorder=1)


def _draw_moving(ax, data, *, lines, vmax, size, light=False, animated=False, cmap=SPEED_CMAP):
    """Water particles coloured by speed, slide particles and the surface lines; returns the artists (the
    water scatter first). ``light``: the water a little transparent, so that the surface line reads over it
    (not so pale that the speeds merge into one colour)."""
    x, z = np.asarray(data["x"]), np.asarray(data["z"])
    kind, body = np.asarray(data["kind"]), np.asarray(data["body"])
    speed = np.asarray(data["speed"], dtype=np.float64)
    fluid = kind == 0
    slide = (kind != 0) & (body > 0)
    sc = ax.scatter(x[fluid], z[fluid], s=size, c=speed[fluid], cmap=cmap, norm=Normalize(0.0, max(vmax, 1e-9)),
                    lw=0, alpha=WATER_ALPHA_LIGHT if light else 1.0, rasterized=True, zorder=2,
                    animated=animated)
    artists = [sc]
    if slide.any():
        artists.append(ax.scatter(x[slide], z[slide], s=size * 1.3, c=SLIDE_COLOR, lw=0, rasterized=True,
                                  zorder=3, animated=animated))
    if lines:
        lc = LineCollection(lines, colors=SURFACE_COLOR, linewidths=1.3, zorder=4, animated=animated)
        ax.add_collection(lc, autolim=False)
        artists.append(lc)
    return artists


def draw_particles(ax, data, *, lines=None, vmax=None, colorbar=False, scene=None, ground=None, light=False,
                   spacing=None, limits=None):
    """Particles coloured by speed, the slide, the ground (filled profile when ``scene`` is a valley, else the
    wall particles of ``data`` or the static ``ground`` (x, z)) and the free-surface ``lines`` on ``ax``, to
    scale. ``data``: x, z, speed, kind (0 water, 1 wall/slide), body (0 ground, > 0 slide); ``limits``:
    ((x0, x1), (z0, z1)) in metres; with ``spacing`` (m) the markers are drawn at the particles' size.
    Returns the water scatter (for a colour bar)."""
    kind, body = np.asarray(data["kind"]), np.asarray(data["body"])
    fluid = kind == 0
    if limits is not None:
        ax.set_xlim(*limits[0])
        ax.set_ylim(*limits[1])
    ax.set_aspect("equal")
    size = _marker_size(ax, limits, spacing, int(fluid.sum()))
    if ground is None and (scene is None or scene.valley is None):
        wall = (kind != 0) & (body == 0)
        ground = (np.asarray(data["x"])[wall], np.asarray(data["z"])[wall])
    _draw_ground(ax, scene, ground, size)
    speed = np.asarray(data["speed"], dtype=np.float64)
    if vmax is None:
        vmax = float(np.nanmax(speed[fluid])) if fluid.any() else 1.0
    sc = _draw_moving(ax, data, lines=lines, vmax=vmax, size=size, light=light)[0]
    if limits is not None:
        ax.set_xlim(*limits[0])
        ax.set_ylim(*limits[1])
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    if colorbar:
        colorbar_beside(ax.figure, ax, sc, label="water speed (m/s)")
    return sc


def _surface(data, spacing):
    kind = np.asarray(data["kind"])
    fluid = kind == 0
    if not fluid.any():
        return []
    solid = (np.asarray(data["x"])[~fluid], np.asarray(data["z"])[~fluid])
    return free_surface_lines(np.asarray(data["x"])[fluid], np.asarray(data["z"])[fluid], spacing, solid=solid,
                              min_length=2.0 * spacing)


def _valley_limits(scene, extra_z=None):
    xs = [p[0] for p in scene.valley.profile_m]
    zs = [p[1] for p in scene.valley.profile_m]
    top = max(max(zs), scene.valley.water_level_m)
    if extra_z is not None and len(extra_z):
        top = max(top, float(np.nanmax(extra_z)))
    pad = 0.03 * (max(xs) - min(xs))
    return (min(xs) - pad, max(xs) + pad), (min(zs) - 0.05 * (top - min(zs)), top + 0.08 * (top - min(zs)))
