"""Particles for a valley scene: ground wall layers along the profile, water filling the valley below its
level, and the slide's boundary particles (in the slide's material coordinates, placed by the coupling).

Water and ground walls share one lattice: wall particles are the sites under the ground line to the depth
of the kernel support 2h (Adami et al. 2012; DualSPHysics fills boundaries the same way), water the sites
above it and below the still-water level, outside the slide.  The slide's particles are layers that follow
its outline (it moves, so it cannot stay on the lattice).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from landsurge.landslide.body import SlideBody
from landsurge.landslide.path import GroundPath
from landsurge.sph.layout import FLUID, PISTON_BODY, SLIDE_BODY, WALL
from landsurge.sph.scheme import Domain
from landsurge.scenes.tank import ParticleSet, hydrostatic_density, lattice_block


def offset_layers(x, z, nx, nz, distances, spacing):
    """Points on the curves offset from a dense curve (x, z) by each distance along its unit normals
    (nx, nz) (pointing into the material), resampled ``spacing`` apart.  Where an offset folds over
    itself (inside a bend tighter than the offset), points closer to the curve than the offset are
    dropped; near-duplicates (< 0.55 spacing) are merged."""
    tree = cKDTree(np.column_stack([x, z]))
    out = []
    for d in distances:
        ox, oz = x + d * nx, z + d * nz
        seg = np.hypot(np.diff(ox), np.diff(oz))
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        total = cum[-1]
        n = max(int(round(total / spacing)), 1)
        targets = (np.arange(n) + 0.5) * total / n
        px, pz = np.interp(targets, cum, ox), np.interp(targets, cum, oz)
        dist, _ = tree.query(np.column_stack([px, pz]))
        keep = dist >= d - 0.3 * spacing
        out.append(np.column_stack([px[keep], pz[keep]]))
    pts = np.concatenate(out) if out else np.zeros((0, 2))
    return dedupe(pts, 0.55 * spacing)


def dedupe(pts, radius):
    """Drop every point within ``radius`` of an earlier kept point."""
    if pts.shape[0] == 0:
        return pts
    tree = cKDTree(pts)
    keep = np.ones(pts.shape[0], dtype=bool)
    for i, j in sorted(tree.query_pairs(radius)):
        if keep[i] and keep[j]:
            keep[j] = False
    return pts[keep]


def dense_polygon(xi, eta, spacing):
    """Closed polygon densified ``spacing``/10 apart with inward unit normals (counter-clockwise input);
    at reflex corners a fan of normals fills the offset's gap."""
    n = xi.size
    px, pz, nx, nz = [], [], [], []
    edges = []
    for i in range(n):
        a = np.array([xi[i], eta[i]])
        b = np.array([xi[(i + 1) % n], eta[(i + 1) % n]])
        d = b - a
        length = float(np.hypot(*d))
        if length <= 0.0:
            continue
        t = d / length
        edges.append((a, b, length, np.array([-t[1], t[0]])))  # left normal = inward for CCW
    for k, (a, b, length, normal) in enumerate(edges):
        m = max(int(math.ceil(10.0 * length / spacing)), 1)
        u = np.arange(m) / m
        px.append(a[0] + u * (b[0] - a[0]))
        pz.append(a[1] + u * (b[1] - a[1]))
        nx.append(np.full(m, normal[0]))
        nz.append(np.full(m, normal[1]))
        nxt = edges[(k + 1) % len(edges)][3]
        turn = math.atan2(normal[0] * nxt[1] - normal[1] * nxt[0], float(np.dot(normal, nxt)))
        if turn < -1e-9:  # a right turn of a CCW boundary: reflex corner, inward offsets part
            angles = np.linspace(math.atan2(normal[1], normal[0]), math.atan2(normal[1], normal[0]) + turn, 12)
            px.append(np.full(12, b[0]))
            pz.append(np.full(12, b[1]))
            nx.append(np.cos(angles))
            nz.append(np.sin(angles))
    px, pz = np.concatenate(px), np.concatenate(pz)
    nx, nz = np.concatenate(nx), np.concatenate(nz)
    return np.append(px, px[0]), np.append(pz, pz[0]), np.append(nx, nx[0]), np.append(nz, nz[0])


def face_rows(xi, eta, dx):
    """The first row under each face, 0.5 dx inside and dx apart, right up to the corners (the offset
    layers, trimmed where they come closer to the other face, leave the tips of acute corners bare)."""
    n = xi.size
    out = []
    for i in range(n):
        a = np.array([xi[i], eta[i]])
        b = np.array([xi[(i + 1) % n], eta[(i + 1) % n]])
        length = float(np.hypot(*(b - a)))
        if length <= 0.0:
            continue
        t = (b - a) / length
        normal = np.array([-t[1], t[0]])
        m = max(int(round(length / dx)), 1)
        u = (np.arange(m) + 0.5) * length / m
        out.append(a + np.outer(u, t) + 0.5 * dx * normal)
    return np.concatenate(out) if out else np.zeros((0, 2))


def corner_points(xi, eta, dx):
    """Points along the bisector of each acute corner, where the offset layers (which start
    0.5 dx / sin(alpha/2) from the tip) leave the tip bare, so water cannot creep into it."""
    n = xi.size
    out = []
    for i in range(n):
        p = np.array([xi[i], eta[i]])
        a = np.array([xi[i - 1], eta[i - 1]]) - p
        b = np.array([xi[(i + 1) % n], eta[(i + 1) % n]]) - p
        la, lb = np.hypot(*a), np.hypot(*b)
        if la == 0.0 or lb == 0.0:
            continue
        a, b = a / la, b / lb
        cross = a[0] * b[1] - a[1] * b[0]
        alpha = math.acos(float(np.clip(np.dot(a, b), -1.0, 1.0)))
        if cross >= 0.0 or alpha >= math.radians(100.0):  # reflex or blunt corners are covered by the layers
            continue
        bis = (a + b) / np.hypot(*(a + b))
        r_max = 0.5 * dx / math.sin(0.5 * alpha)
        for r in np.arange(0.35 * dx, r_max + 0.3 * dx, 0.6 * dx):
            out.append(p + r * bis)
    return np.array(out).reshape(-1, 2)


def slide_material_points(body: SlideBody, dx, layers):
    """Material coordinates of the slide's particles: inward layers of its outline dx apart, through its
    whole thickness (a hollow slide, walled only to the kernel's depth, let water into its core through any
    gap that opened at a bend)."""
    shape = body.shape
    xi, eta = shape.xi, shape.eta
    layers = max(layers, int(math.ceil(shape.thickness_m / dx)))
    dense = dense_polygon(xi, eta, dx)
    distances = (np.arange(layers) + 0.5) * dx
    pts = offset_layers(*dense, distances, dx)
    pts = dedupe(np.concatenate([face_rows(xi, eta, dx), pts, corner_points(xi, eta, dx)]), 0.55 * dx)
    from matplotlib.path import Path as MplPath

    inside = MplPath(np.column_stack([xi, eta])).contains_points(pts)
    pts = pts[inside]
    # one more row on the base itself: between it and the ground's lattice sites (at most one spacing below
    # the ground line) no water particle fits, so the slide cannot ride over water caught in the staircase's
    # steps and trap it under its base (at 13 m/s that blew a reservoir run up); the row half a spacing
    # above stays, or the faces would have a gap at their foot
    length = float(xi.max() - xi.min())
    m = max(int(round(length / dx)), 1)
    base = np.column_stack([xi.min() + (np.arange(m) + 0.5) * length / m, np.zeros(m)])
    pts = np.concatenate([pts, base])
    return pts[:, 0], pts[:, 1]


def ground_signed_distance(path: GroundPath, x, z, spacing):
    """Distance of points to the ground curve, > 0 above it (on the side of its normal), < 0 below."""
    _, gx, gz, gnx, gnz = path.sample(0.1 * spacing)
    tree = cKDTree(np.column_stack([gx, gz]))
    dist, idx = tree.query(np.column_stack([x, z]))
    side = (x - gx[idx]) * gnx[idx] + (z - gz[idx]) * gnz[idx]
    return np.where(side >= 0.0, dist, -dist)


def build_valley_particles(scene, dx, c0, path: GroundPath, body: SlideBody | None):
    """Fluid, ground-wall and slide particles of a valley scene.

    Returns (ParticleSet, slide_xi, slide_eta): the slide's particles are the last ones (body SLIDE_BODY), their
    material coordinates in the same order; the coupling places them at the slide's position.
    """
    solver = scene.solver
    lattice = solver.lattice
    rho0 = scene.water.density_kgm3
    g = scene.gravity_mps2
    level = scene.valley.water_level_m
    s = 0.5 * dx if lattice == "staggered" else dx
    volume = 0.5 * dx * dx if lattice == "staggered" else dx * dx
    h = solver.kernel.h_over_dx * dx
    layers = solver.walls.layers or int(math.ceil(2.0 * h / s - 1e-9))
    if solver.walls.name == "lennard_jones":
        distances = np.array([0.5 * s, s])
    else:
        distances = (np.arange(layers) + 0.5) * s
    # one lattice for water and ground: wall particles are the lattice sites under the ground, within the
    # layers' depth of it (DualSPHysics' boundary fill).  Against a sloping bed a lattice staircase keeps
    # every fluid particle's neighbourhood on the lattice, so sum_j V_j grad W = 0 and still water stays still;
    # wall layers bent to the slope (off the fluid lattice) made the irregular fluid-wall spacing push a
    # 0.4 m/s wall jet up a 35 degree bank in 1 m of still water (the p_i sum_j m_j/rho_j^2 grad W error).
    profile = scene.valley.model_profile_m
    xs = np.array([p[0] for p in profile])
    zmin = float(min(p[1] for p in profile))
    depth_walls = distances[-1] + 0.5 * s
    rows = math.ceil((level - (zmin - depth_walls)) / dx - 1e-9)
    cols = math.ceil(depth_walls / dx + 1e-9)
    lx, lz = lattice_block(xs.min() - cols * dx, xs.max() + cols * dx, level - rows * dx, level, dx, lattice)
    zmax = float(max(p[1] for p in profile))
    ux, uz = lattice_block(xs.min() - cols * dx, xs.max() + cols * dx, level, zmax + dx, dx, lattice)
    ax, az = np.concatenate([lx, ux]), np.concatenate([lz, uz])
    dist = ground_signed_distance(path, ax, az, s)
    is_wall = (dist < 0.0) & (dist > -depth_walls)
    wave = scene.valley.initial_wave
    surface = np.full(ax.shape, level)
    if wave is not None:  # the lattice sites under the wave's surface are water (the lattice stays uniform)
        surface = level + wave_surface(scene, ax)
    water = (dist > 0.0) & (az < surface)
    end = scene.valley.absorbing_end
    piston = np.zeros_like(is_wall)
    if end is not None and end.active:
        # the absorbing piston (body PISTON_BODY): the lattice sites behind its face at x_m, above the flat bed
        # that continues beyond it, as deep as the wall layers; the water lies in front of the face
        piston = (ax > end.x_m) & (ax < end.x_m + depth_walls) & (az > scene.valley.end_bed_z_m) & ~is_wall
        water &= ax < end.x_m
    wall = np.column_stack([np.concatenate([ax[is_wall], ax[piston]]), np.concatenate([az[is_wall], az[piston]])])
    wall_body = np.concatenate([np.zeros(int(is_wall.sum()), dtype=np.int64),
                                np.full(int(piston.sum()), PISTON_BODY, dtype=np.int64)])
    fx, fz = ax[water], az[water]
    slide_xi = slide_eta = np.zeros(0)
    sx = sz = np.zeros(0)
    if body is not None:
        slide_xi, slide_eta = slide_material_points(body, s, layers)
        sx, sz = body.place(slide_xi, slide_eta, scene.slide.start_s_m)
        ox, oz = body.outline(scene.slide.start_s_m, 16)
        from matplotlib.path import Path as MplPath

        outline = MplPath(np.column_stack([ox, oz]))
        inside = outline.contains_points(np.column_stack([fx, fz]))  # points on the outline: dropped below
        dense_x, dense_z = dense_polygon(np.asarray(ox), np.asarray(oz), s)[:2]
        near, _ = cKDTree(np.column_stack([dense_x, dense_z])).query(np.column_stack([fx, fz]))
        keep = ~inside & (near >= 0.5 * s * (1.0 - 1e-6))
        fx, fz = fx[keep], fz[keep]
    # no fluid particle starts closer to a wall particle than 0.9 spacings (the contact repulsion acts within
    # 0.85): at corners and at the slide's tips the distance to the face alone does not ensure it
    walls_xy = np.concatenate([wall, np.column_stack([sx, sz])])
    gap, _ = cKDTree(walls_xy).query(np.column_stack([fx, fz]))
    keep = gap >= 0.9 * s
    fx, fz = fx[keep], fz[keep]
    n_f, n_w, n_s = fx.size, wall.shape[0], sx.size
    x = np.concatenate([fx, wall[:, 0], sx])
    y = np.concatenate([fz, wall[:, 1], sz])
    kind = np.concatenate([np.full(n_f, FLUID), np.full(n_w + n_s, WALL)]).astype(np.int64)
    # hydrostatic under the local surface (the still level, or the wave's)
    depth = np.concatenate([(level + wave_surface(scene, fx) if wave is not None else level) - fz,
                            np.zeros(n_w + n_s)])
    if solver.walls.name == "dynamic":
        depth[n_f:] = np.maximum(level - y[n_f:], 0.0)
    rho = hydrostatic_density(depth, rho0, c0, solver.eos.gamma, g)
    mass = np.full(x.size, rho0 * volume)
    bodies = np.concatenate([np.zeros(n_f, dtype=np.int64), wall_body, np.full(n_s, SLIDE_BODY, dtype=np.int64)])
    margin = depth_walls + 4.0 * h
    zs = np.array([p[1] for p in profile])
    top = max(zs.max(), level) + 0.5 * (zs.max() - zmin) + 4.0 * h
    domain = Domain(xs.min() - margin, zmin - margin, xs.max() + margin, top)
    vx = vy = None
    if wave is not None:
        vx, vy = np.zeros(x.size), np.zeros(x.size)
        vx[:n_f], vy[:n_f] = wave_velocity(scene, fx, fz, path)
    return (ParticleSet(x=x, y=y, kind=kind, mass=mass, rho=rho, body=bodies, spacing=s, volume=volume,
                        domain=domain, vx=vx, vy=vy), slide_xi, slide_eta)


def _wave_depth(scene) -> float:
    """Still-water depth under the initial wave's crest."""
    profile = scene.valley.model_profile_m
    bed = float(np.interp(scene.valley.initial_wave.crest_x_m, [p[0] for p in profile], [p[1] for p in profile]))
    return scene.valley.water_level_m - bed


def wave_surface(scene, x):
    """Elevation of the scene's initial wave above the still level at x (landsurge.scenes.initial_wave)."""
    from landsurge.scenes.initial_wave import surface

    wave = scene.valley.initial_wave
    return surface(x, wave.height_m, _wave_depth(scene), wave.crest_x_m)


def wave_velocity(scene, x, z, path: GroundPath):
    """(u, w) of the initial wave's water at (x, z) (landsurge.scenes.initial_wave.velocity), over the bed under x."""
    from landsurge.scenes.initial_wave import velocity

    wave = scene.valley.initial_wave
    profile = scene.valley.model_profile_m
    bed = np.interp(x, [p[0] for p in profile], [p[1] for p in profile])
    sign = -1.0 if wave.direction == "negative_x" else 1.0
    return velocity(x, z, bed, wave.height_m, _wave_depth(scene), wave.crest_x_m, sign, wave.velocity,
                    scene.gravity_mps2)

