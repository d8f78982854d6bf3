"""Particles for a rectangular tank scene: fluid lattice, wall layers, hydrostatic initial state.

The wall face is the geometric boundary (x = 0, x = L, y = 0); fluid particles start half a
spacing inside it.  Wall particles depend on the wall model:

* ``adami``/``dynamic``: ``layers`` rows of particles on the same lattice beyond the face,
  enough to fill the kernel support 2h (Adami et al. 2012; Crespo et al. 2007);
* ``lennard_jones``: two staggered rows (Miao et al.; Monaghan 1994), the first half a spacing
  outside the face, so the cut-off r0 equals the initial fluid-wall distance.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from landsurge.sph.layout import FLUID, WALL
from landsurge.sph.scheme import Domain


@dataclass
class ParticleSet:
    x: np.ndarray
    y: np.ndarray
    kind: np.ndarray
    mass: np.ndarray
    rho: np.ndarray
    body: np.ndarray
    spacing: float  # nearest row spacing s of the lattice
    volume: float  # area per fluid particle
    domain: Domain
    vx: np.ndarray | None = None  # initial velocities (None: at rest)
    vy: np.ndarray | None = None

    @property
    def n_fluid(self) -> int:
        return int(np.count_nonzero(self.kind == FLUID))

    @property
    def n_wall(self) -> int:
        return int(np.count_nonzero(self.kind == WALL))


def lattice_block(x0, x1, y0, y1, dx, lattice):
    """Particle centres filling [x0, x1] x [y0, y1].

    square: spacing dx, centres half a spacing from the edges.
    hexagonal: the close-packed lattice with the same area per particle, dx^2 (nearest spacing
    dx (2/sqrt 3)^(1/2), rows sqrt(3)/2 of that apart, alternate rows shifted by half a spacing),
    stretched slightly to fit the block; it is the equilibrium arrangement of SPH particles in 2D,
    so a hydrostatic start does not rearrange (a square lattice under pressure does, at small h/dx).
    staggered: rows dx/2 apart, alternate rows shifted by dx/2 (Miao et al.'s set-up: 1,580
    particles for a 1.2 m x 0.6 m column at dx = 0.03 m).
    """
    eps = 1e-9 * dx
    if lattice == "square":
        nx = int(math.floor((x1 - x0) / dx + 0.5 + 1e-9))
        ny = int(math.floor((y1 - y0) / dx + 0.5 + 1e-9))
        xs = x0 + (np.arange(nx) + 0.5) * dx
        ys = y0 + (np.arange(ny) + 0.5) * dx
        gx, gy = np.meshgrid(xs, ys)
        return gx.ravel(), gy.ravel()
    if lattice == "hexagonal":
        spacing = dx * math.sqrt(2.0 / math.sqrt(3.0))
        nx = max(int(round((x1 - x0) / spacing)), 1)
        ny = max(int(round((y1 - y0) / (0.5 * math.sqrt(3.0) * spacing))), 1)
        step_x = (x1 - x0) / nx
        step_y = (y1 - y0) / ny
        xs_all, ys_all = [], []
        for k in range(ny):
            offset = 0.25 * step_x if k % 2 == 0 else 0.75 * step_x
            xs = x0 + offset + np.arange(nx) * step_x
            xs_all.append(xs)
            ys_all.append(np.full(xs.shape, y0 + (k + 0.5) * step_y))
        return np.concatenate(xs_all), np.concatenate(ys_all)
    row = 0.5 * dx
    ny = int(math.floor((y1 - y0) / row + 0.5 + 1e-9))
    xs_all, ys_all = [], []
    for k in range(ny):
        y = y0 + (k + 0.5) * row
        start = x0 + (0.5 * dx if k % 2 == 0 else dx)
        xs = np.arange(start, x1 - 0.25 * dx + eps, dx)
        xs_all.append(xs)
        ys_all.append(np.full(xs.shape, y))
    return np.concatenate(xs_all), np.concatenate(ys_all)


def hydrostatic_density(depth, rho0, c0, gamma, gravity):
    """rho from p = rho0 g depth through the inverse Tait equation (hydrostatic start, Gomez-Gesteira et al. 2010)."""
    b_coeff = rho0 * c0 * c0 / gamma
    p = rho0 * gravity * np.maximum(depth, 0.0)
    return rho0 * (p / b_coeff + 1.0) ** (1.0 / gamma)


def surface_above(x, blocks):
    """Water surface height above each x (the highest block containing x), NaN where dry."""
    top = np.full(np.shape(x), np.nan)
    for b in blocks:
        inside = (x >= b.x_min_m) & (x <= b.x_max_m)
        top = np.where(inside & ~(top >= b.y_max_m), b.y_max_m, top)
    return top


def _along(a, b, s, shift=0.0):
    """Points from a to b spaced about s (adjusted to fit exactly), half a spacing from each end, shifted."""
    n = max(int(round((b - a) / s)), 1)
    step = (b - a) / n
    pts = a + (np.arange(n) + 0.5) * step + shift * step / s
    return pts[pts < b]


def tank_walls(length, height, s, layers, model):
    """Wall particle centres for the left, right and bottom walls of a tank, corners filled.

    Returns (x, y, thickness) with thickness the distance of the outermost row from the wall face.
    """
    if model == "lennard_jones":
        rows = [(0.5 * s, 0.0), (s, 0.5 * s)]  # (distance outside the face, shift along the wall)
    else:
        rows = [((k + 0.5) * s, 0.0) for k in range(layers)]
    thickness = rows[-1][0]
    xs, ys = [], []
    for out, shift in rows:
        side = _along(0.0, height, s, shift)
        xs += [np.full(side.shape, -out), np.full(side.shape, length + out)]
        ys += [side, side]
        bottom = _along(0.0, length, s, shift)
        xs.append(bottom)
        ys.append(np.full(bottom.shape, -out))
    if model != "lennard_jones":
        corner = (np.arange(layers) + 0.5) * s
        cx, cy = np.meshgrid(corner, corner)
        xs += [-cx.ravel(), length + cx.ravel()]
        ys += [-cy.ravel(), -cy.ravel()]
    return np.concatenate(xs), np.concatenate(ys), thickness


def build_tank_particles(scene, dx, c0):
    """Fluid and wall particles of a tank scene, with hydrostatic density and mass rho0 * volume."""
    solver = scene.solver
    lattice = solver.lattice
    rho0 = scene.water.density_kgm3
    g = scene.gravity_mps2
    s = 0.5 * dx if lattice == "staggered" else dx  # wall-normal row spacing of the wall lattice
    volume = 0.5 * dx * dx if lattice == "staggered" else dx * dx
    h = solver.kernel.h_over_dx * dx
    layers = solver.walls.layers or int(math.ceil(2.0 * h / s - 1e-9))
    fx, fy = [], []
    for b in scene.water.blocks:
        bx, by = lattice_block(b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m, dx, lattice)
        fx.append(bx)
        fy.append(by)
    fx = np.concatenate(fx)
    fy = np.concatenate(fy)
    # blocks may overlap: keep one particle per lattice site
    keys = np.round(np.stack([fx, fy], axis=1) / (0.25 * s)).astype(np.int64)
    _, unique_idx = np.unique(keys, axis=0, return_index=True)
    unique_idx.sort()
    fx, fy = fx[unique_idx], fy[unique_idx]
    wx, wy, thickness = tank_walls(scene.tank.length_m, scene.tank.height_m, s, layers, solver.walls.name)
    n_f, n_w = fx.size, wx.size
    x = np.concatenate([fx, wx])
    y = np.concatenate([fy, wy])
    kind = np.concatenate([np.full(n_f, FLUID), np.full(n_w, WALL)]).astype(np.int64)
    depth_f = surface_above(fx, scene.water.blocks) - fy
    depth_w = np.nan_to_num(surface_above(np.clip(wx, 0.0, scene.tank.length_m), scene.water.blocks) - wy, nan=0.0)
    if solver.walls.name != "dynamic":
        depth_w = np.zeros_like(depth_w)
    gamma = solver.eos.gamma
    rho = np.concatenate([hydrostatic_density(depth_f, rho0, c0, gamma, g),
                          hydrostatic_density(depth_w, rho0, c0, gamma, g)])
    mass = np.full(x.size, rho0 * volume)
    margin = thickness + 4.0 * h
    top = scene.tank.height_m + (0.5 * scene.tank.height_m + 4.0 * h if scene.tank.open_top else margin)
    domain = Domain(-margin, -margin, scene.tank.length_m + margin, top)
    return ParticleSet(x=x, y=y, kind=kind, mass=mass, rho=rho, body=np.zeros(x.size, dtype=np.int64),
                       spacing=s, volume=volume, domain=domain)
