"""The free-surface line of a particle snapshot, from the SPH colour field.

Method: the colour function of SPH (Morris 2000, "Simulating surface tension with smoothed particle
hydrodynamics", Int. J. Numer. Meth. Fluids 33; Müller, Charypar & Gross 2003, "Particle-based fluid
simulation for interactive applications", SCA 2003, sec. 4.4) is c(r) = sum_j (m_j / rho_j) W(r - r_j): 1 inside
the water, 0 outside, and 1/2 on the surface. Here it is evaluated on a grid: every particle deposits its area
(spacing squared) onto a grid of cell = spacing / 2 by cloud-in-cell (bilinear) weights, which keeps the
particles' centroid exactly, the deposit is smoothed by a Gaussian of standard deviation 0.53 h (the same second
moment as the Wendland C2 kernel of support 2 h; h = 2 spacing unless given), and the free surface is the
``level`` (0.5) contour of the result, traced by ``contourpy`` (marching squares). A full lattice gives
c = 1 inside, so the contour of a water body at rest lies on the body's edge, half a spacing beyond the outer
particles. Overturning waves, cavities and detached splashes come out as several lines; a cluster of fewer than
about four particles stays below 1/2 and draws no line.

Walls: when the ground and slide particles are given (``solid``), the contour is taken on the colour field of
water and solid together, and only the parts of it where the water's own colour exceeds the solid's are kept:
the water-solid interface is no free surface, and the line ends where it meets the ground (the shore line).
"""
from __future__ import annotations

import numpy as np
from scipy import ndimage

#: Gaussian standard deviation over the smoothing length: the second moment of the Wendland C2 kernel in 2D
#: (support 2h), sigma^2 = <r^2>/2 = (0.527 h)^2.
SIGMA_OVER_H = 0.527
_MAX_CELLS = 16_000_000


def _deposit(x, z, area, x0, z0, nx, nz, cell):
    """Cloud-in-cell deposit of ``area`` per particle onto cell centres x0 + (i + 1/2) cell; returns (nz, nx)
    area fractions (a full lattice of particles of area ``area`` gives 1). Particles outside are dropped."""
    fx = (x - x0) / cell - 0.5
    fz = (z - z0) / cell - 0.5
    i0 = np.floor(fx).astype(np.int64)
    j0 = np.floor(fz).astype(np.int64)
    tx = fx - i0
    tz = fz - j0
    inside = (i0 >= 0) & (i0 < nx - 1) & (j0 >= 0) & (j0 < nz - 1)
    if not inside.all():
        i0, j0, tx, tz = i0[inside], j0[inside], tx[inside], tz[inside]
    w = area / (cell * cell)
    base = j0 * nx + i0
    grid = np.bincount(base, (1 - tx) * (1 - tz) * w, minlength=nx * nz)
    grid += np.bincount(base + 1, tx * (1 - tz) * w, minlength=nx * nz)
    grid += np.bincount(base + nx, (1 - tx) * tz * w, minlength=nx * nz)
    grid += np.bincount(base + nx + 1, tx * tz * w, minlength=nx * nz)
    return grid.reshape(nz, nx)


def colour_field(x, z, spacing, *, h=None, solid=None, cell=None):
    """The smoothed colour field of the water (and of the solid particles, when given) on a grid.

    Returns ``(xc, zc, c_water, c_solid)``: cell-centre coordinates (nx,), (nz,) in metres and the fields
    (nz, nx); ``c_solid`` is None without ``solid``. The grid covers the water particles plus a margin of
    four standard deviations of the smoothing kernel.
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    z = np.asarray(z, dtype=np.float64).ravel()
    spacing = float(spacing)
    if spacing <= 0.0:
        raise ValueError(f"spacing must be > 0 m, got {spacing}")
    h = 2.0 * spacing if h is None else float(h)
    sigma = SIGMA_OVER_H * h
    cell = 0.5 * spacing if cell is None else float(cell)
    pad = 4.0 * sigma + 2.0 * cell
    x0, z0 = x.min() - pad, z.min() - pad
    width, height = x.max() + pad - x0, z.max() + pad - z0
    while (width / cell + 2) * (height / cell + 2) > _MAX_CELLS:   # a far splash must not blow up the grid
        cell *= 1.5
    nx, nz = int(np.ceil(width / cell)) + 2, int(np.ceil(height / cell)) + 2
    area = spacing * spacing

    def smooth(px, pz):
        grid = _deposit(px, pz, area, x0, z0, nx, nz, cell)
        return ndimage.gaussian_filter(grid, sigma / cell, mode="constant", truncate=3.5)

    c_water = smooth(x, z)
    c_solid = None
    if solid is not None:
        sx = np.asarray(solid[0], dtype=np.float64).ravel()
        sz = np.asarray(solid[1], dtype=np.float64).ravel()
        near = (sx > x0) & (sx < x0 + nx * cell) & (sz > z0) & (sz < z0 + nz * cell)
        c_solid = smooth(sx[near], sz[near])
    xc = x0 + (np.arange(nx) + 0.5) * cell
    zc = z0 + (np.arange(nz) + 0.5) * cell
    return xc, zc, c_water, c_solid


def _sample(field, xc, zc, pts):
    """Bilinear value of a grid field at points (n, 2)."""
    cell = xc[1] - xc[0]
    coords = np.vstack([(pts[:, 1] - zc[0]) / cell, (pts[:, 0] - xc[0]) / cell])
    return ndimage.map_coordinates(field, coords, order=1, mode="nearest")


def _runs(line, keep):
    """The pieces of ``line`` made of consecutive kept vertices (a closed line wraps round)."""
    if keep.all():
        return [line]
    if not keep.any():
        return []
    closed = len(line) > 2 and np.allclose(line[0], line[-1])
    if closed:   # start at a dropped vertex so that a piece crossing the closing point stays whole
        line, keep = line[:-1], keep[:-1]
        first = int(np.argmin(keep))
        line, keep = np.roll(line, -first, axis=0), np.roll(keep, -first)
    edges = np.diff(np.concatenate([[0], keep.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [line[a:b] for a, b in zip(starts, stops)]


def line_length(line) -> float:
    """Arc length of a polyline (n, 2) in metres."""
    line = np.asarray(line)
    if len(line) < 2:
        return 0.0
    return float(np.hypot(*np.diff(line, axis=0).T).sum())


def free_surface_lines(x, z, spacing, *, level=0.5, solid=None, h=None, min_length=0.0):
    """The free-surface line(s) of water particles at (x, z), longest first.

    x, z: water (fluid) particle positions in metres; spacing: their initial spacing dx (m), each particle
    stands for an area dx^2. level: the colour-field value traced (0.5, the surface of a body at rest).
    solid: optional (x, z) of the ground, wall and slide particles; the water-solid interface is then left
    out and the lines end at the shore. h: the smoothing length (m, default 2 dx; the Gaussian's standard
    deviation is 0.527 h). min_length: drop lines shorter than this (m), e.g. small splashes.

    Returns a list of arrays (n, 2) of (x, z) points in metres; closed loops (a droplet, or the whole body's
    outline without ``solid``) repeat their first point at the end. Empty input gives []. The method (SPH
    colour function, Morris 2000; Müller et al. 2003) is described in the module docstring.
    """
    import contourpy

    x = np.asarray(x, dtype=np.float64).ravel()
    z = np.asarray(z, dtype=np.float64).ravel()
    ok = np.isfinite(x) & np.isfinite(z)
    x, z = x[ok], z[ok]
    if x.size == 0:
        return []
    xc, zc, cw, cs = colour_field(x, z, spacing, h=h, solid=solid)
    field = cw if cs is None else cw + cs
    gen = contourpy.contour_generator(xc, zc, field, line_type=contourpy.LineType.Separate)
    lines = [np.asarray(p, dtype=np.float64) for p in gen.lines(level) if len(p) >= 2]
    if cs is not None:
        pieces = []
        for line in lines:
            keep = _sample(cw, xc, zc, line) >= _sample(cs, xc, zc, line)
            pieces.extend(p for p in _runs(line, keep) if len(p) >= 2)
        lines = pieces
    lengths = [line_length(p) for p in lines]
    order = np.argsort(lengths)[::-1]
    return [lines[k] for k in order if lengths[k] >= min_length and lengths[k] > 0.0]


def _bin_edges(centres):
    c = np.asarray(centres, dtype=np.float64).ravel()
    if c.size < 2 or np.any(np.diff(c) <= 0):
        raise ValueError("x_bins must be at least two increasing bin centres")
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def height_profile(lines, x_bins):
    """The highest surface elevation z (m) in each x bin, from polylines such as :func:`free_surface_lines`.

    x_bins: increasing bin centres (m), at least two; each bin reaches half way to its neighbours (the outer
    ones as far out as inwards). The maximum is exact for the piecewise-linear lines: it is taken over the
    lines' vertices in the bin and their crossings of the bin's edges. Returns an array like x_bins, NaN in
    bins that no line reaches (dry, or outside the water).
    """
    edges = _bin_edges(x_bins)
    nb = len(edges) - 1
    out = np.full(nb, -np.inf)
    for line in lines:
        line = np.asarray(line, dtype=np.float64)
        if len(line) == 0:
            continue
        px, pz = line[:, 0], line[:, 1]
        k = np.searchsorted(edges, px, side="right") - 1
        inb = (k >= 0) & (k < nb)
        np.maximum.at(out, k[inb], pz[inb])
        if len(line) < 2:
            continue
        xa, xb, za, zb = px[:-1], px[1:], pz[:-1], pz[1:]
        lo, hi = np.minimum(xa, xb), np.maximum(xa, xb)
        i0 = np.searchsorted(edges, lo, side="left")
        i1 = np.searchsorted(edges, hi, side="right")
        counts = i1 - i0
        total = int(counts.sum())
        if total == 0:
            continue
        seg = np.repeat(np.arange(len(xa)), counts)
        first = np.cumsum(counts) - counts
        e = i0[seg] + (np.arange(total) - first[seg])
        dxs = xb[seg] - xa[seg]
        flat = dxs == 0.0
        t = np.where(flat, 0.0, (edges[e] - xa[seg]) / np.where(flat, 1.0, dxs))
        ze = np.where(flat, np.maximum(za[seg], zb[seg]), za[seg] + t * (zb[seg] - za[seg]))
        for kk in (e - 1, e):   # an edge point belongs to the bins on both sides
            ok = (kk >= 0) & (kk < nb)
            np.maximum.at(out, kk[ok], ze[ok])
    out[~np.isfinite(out)] = np.nan
    return out


def synthetic_water_body(n=100_000, spacing=1.0, seed=0):
    """A basin of water on a lattice (about n particles, jittered) with a steep wave and a splash, its ground
    and walls (three layers), and speeds: a stand-in snapshot for benchmarks and tests. Returns a dict with
    x, z, speed, kind (0 water, 1 wall), body (0 ground)."""
    rng = np.random.default_rng(seed)
    width = 2.0 * np.sqrt(n) * spacing
    depth = 0.5 * np.sqrt(n) * spacing
    gx = np.arange(0.5 * spacing, width, spacing)
    gz = np.arange(0.5 * spacing, 1.6 * depth, spacing)
    X, Z = np.meshgrid(gx, gz)
    top = depth * (1.0 + 0.12 * np.sin(2 * np.pi * X / (0.5 * width)) + 0.25 * np.exp(-((X - 0.7 * width)
                                                                                         / (0.04 * width)) ** 2))
    fluid = Z < top
    splash = (np.hypot(X - 0.85 * width, Z - 1.45 * depth) < 3.0 * spacing)
    xf = X[fluid | splash] + rng.normal(0.0, 0.08 * spacing, (fluid | splash).sum())
    zf = Z[fluid | splash] + rng.normal(0.0, 0.08 * spacing, (fluid | splash).sum())
    layers = np.arange(3) + 0.5
    wx, wz = [], []
    bx = np.arange(-3 * spacing + 0.5 * spacing, width + 3 * spacing, spacing)
    for d in layers:
        wx.append(bx)
        wz.append(np.full_like(bx, -d * spacing))
        for side in (-d * spacing, width + d * spacing):
            wx.append(np.full_like(gz, side))
            wz.append(gz)
    wx, wz = np.concatenate(wx), np.concatenate(wz)
    speed = np.sqrt(np.maximum(zf, 0.0) / depth) * (1.0 + np.sin(xf / width * 6.0))
    return {"x": np.concatenate([xf, wx]), "z": np.concatenate([zf, wz]),
            "speed": np.concatenate([speed, np.zeros_like(wx)]),
            "kind": np.concatenate([np.zeros(xf.size, np.int8), np.ones(wx.size, np.int8)]),
            "body": np.zeros(xf.size + wx.size, np.int16), "spacing_m": spacing}
