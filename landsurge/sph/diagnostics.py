"""Compiled measurements on the particle state: energy, pressure probes, water front, elevation."""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from landsurge.sph.kernels import kernel_shape
from landsurge.sph.layout import F_MASS, F_P, F_RHO, F_VX, F_VY, F_X, F_Y, FLUID


@njit(cache=True)
def total_energy(fields, kind, gx, gy, rho0, b_coeff, gamma):
    """Kinetic + potential + elastic energy of the fluid (J per metre of width).

    Elastic energy per unit mass of the Tait fluid: e(rho) = int_rho0^rho p/rho'^2 drho'
    = B [ (rho^(gamma-1)/rho0^gamma - 1/rho0)/(gamma - 1) + 1/rho - 1/rho0 ] (Monaghan 2005, Rep. Prog. Phys. 68, sec. 2.5).
    Potential energy is -m g.r (zero on the line y = 0 for vertical gravity).
    """
    kinetic = 0.0
    potential = 0.0
    elastic = 0.0
    for i in range(fields.shape[1]):
        if kind[i] != FLUID:
            continue
        m = fields[F_MASS, i]
        rho = fields[F_RHO, i]
        kinetic += 0.5 * m * (fields[F_VX, i] ** 2 + fields[F_VY, i] ** 2)
        potential -= m * (gx * fields[F_X, i] + gy * fields[F_Y, i])
        e = b_coeff * ((rho ** (gamma - 1.0) / rho0 ** gamma - 1.0 / rho0) / (gamma - 1.0) + 1.0 / rho - 1.0 / rho0)
        elastic += m * e
    return kinetic, potential, elastic


@njit(cache=True)
def probe_pressure(fields, kind, px, py, h, kernel_id, kernel_norm, gx, gy, min_kernel_sum):
    """Pressure at a point, extrapolated from the fluid like a dummy wall particle.

    p = [sum_f p_f W + g . sum_f rho_f (r - r_f) W] / sum_f W (Adami et al. 2012, eq. 27 with a_w = 0),
    so a probe on a wall face reads the wall pressure, hydrostatically corrected for the distance to the
    fluid.  A probe whose kernel sum sum_f V_f W (1 inside the fluid, 0.5 on a wall face) is below
    ``min_kernel_sum`` is dry and reads 0.  ``kernel_norm`` is alpha_D = c/h^2.
    """
    inv_h = 1.0 / h
    support2 = 4.0 * h * h
    sum_w = 0.0
    sum_p = 0.0
    sum_rx = 0.0
    sum_ry = 0.0
    sum_vw = 0.0
    for j in range(fields.shape[1]):
        if kind[j] != FLUID:
            continue
        dx = px - fields[F_X, j]
        dy = py - fields[F_Y, j]
        r2 = dx * dx + dy * dy
        if r2 >= support2:
            continue
        w = kernel_shape(math.sqrt(r2) * inv_h, kernel_id)
        sum_w += w
        sum_p += fields[F_P, j] * w
        sum_rx += fields[F_RHO, j] * dx * w
        sum_ry += fields[F_RHO, j] * dy * w
        sum_vw += fields[F_MASS, j] / fields[F_RHO, j] * w * kernel_norm
    if sum_w <= 0.0 or sum_vw < min_kernel_sum:
        return 0.0
    return (sum_p + gx * sum_rx + gy * sum_ry) / sum_w


@njit(cache=True)
def water_front(fields, kind, x_origin, y_bed, band, gap):
    """Leading edge of the water along the bed: the largest x of fluid within ``band`` of the bed that is
    joined to the main body (no gap wider than ``gap`` behind it), measured from ``x_origin``."""
    n = fields.shape[1]
    xs = np.empty(n)
    m = 0
    for i in range(n):
        if kind[i] == FLUID and fields[F_Y, i] - y_bed < band:
            xs[m] = fields[F_X, i]
            m += 1
    if m == 0:
        return 0.0
    xs = np.sort(xs[:m])
    front = xs[0]
    for k in range(1, m):
        if xs[k] - xs[k - 1] > gap:
            break
        front = xs[k]
    return front - x_origin


@njit(cache=True)
def surface_elevation(fields, kind, px, width):
    """Highest fluid particle within +-width/2 of x = px (NaN when dry)."""
    top = -np.inf
    for i in range(fields.shape[1]):
        if kind[i] == FLUID and abs(fields[F_X, i] - px) <= 0.5 * width:
            if fields[F_Y, i] > top:
                top = fields[F_Y, i]
    if top == -np.inf:
        return np.nan
    return top


@njit(cache=True)
def max_fluid_speed(fields, kind):
    best = 0.0
    for i in range(fields.shape[1]):
        if kind[i] == FLUID:
            v2 = fields[F_VX, i] ** 2 + fields[F_VY, i] ** 2
            if v2 > best:
                best = v2
    return math.sqrt(best)


@njit(cache=True)
def neighbour_counts(x, z, radius, out):
    """out[i] = the points j (i itself included) with (x_i - x_j)^2 + (z_i - z_j)^2 <= radius^2, found through
    square cells a little wider than ``radius`` (the 3 x 3 cells around a point then hold every point within
    radius, also one exactly at it whose cell index rounds up): the count scipy's
    cKDTree.query_ball_point(..., return_length=True) returns, the same squared distance compared with the same
    bound, in a tenth of its time."""
    n = x.size
    if n == 0:
        return
    r2 = radius * radius
    radius = radius * (1.0 + 1e-6)
    x0 = x[0]
    z0 = z[0]
    x1 = x[0]
    z1 = z[0]
    for i in range(n):
        x0 = min(x0, x[i])
        x1 = max(x1, x[i])
        z0 = min(z0, z[i])
        z1 = max(z1, z[i])
    ncx = int((x1 - x0) / radius) + 1
    ncz = int((z1 - z0) / radius) + 1
    cell = np.empty(n, dtype=np.int64)
    start = np.zeros(ncx * ncz + 1, dtype=np.int64)
    for i in range(n):
        c = min(int((x[i] - x0) / radius), ncx - 1) * ncz + min(int((z[i] - z0) / radius), ncz - 1)
        cell[i] = c
        start[c + 1] += 1
    for c in range(ncx * ncz):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    members = np.empty(n, dtype=np.int64)
    for i in range(n):
        members[fill[cell[i]]] = i
        fill[cell[i]] += 1
    for i in range(n):
        cx = cell[i] // ncz
        cz = cell[i] % ncz
        count = 0
        for a in range(max(cx - 1, 0), min(cx + 2, ncx)):
            for b in range(max(cz - 1, 0), min(cz + 2, ncz)):
                c = a * ncz + b
                for k in range(start[c], start[c + 1]):
                    j = members[k]
                    dx = x[i] - x[j]
                    dz = z[i] - z[j]
                    if dx * dx + dz * dz <= r2:
                        count += 1
        out[i] = count
