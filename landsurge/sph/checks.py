"""Per-step checks that no water has entered a solid: compiled passes over the fluid particles in place.

The valley runs check after every step that no fluid particle's centre lies inside the discretised ground
or inside the slide (issue 5: "no fluid particle inside a wall or the slide"); done with numpy each step
needed a copy of the fluid coordinates and a polygon test object per step, a tenth of a coupled step.
"""
from __future__ import annotations

from numba import njit

from landsurge.sph import layout as L


@njit(cache=True)
def count_fluid_in_cells(fields, kind, cells, x0, z0, spacing):
    """Fluid particles whose centre lies in a True cell of ``cells`` (square cells of side ``spacing``,
    cell (i, j) covering [x0 + i spacing, x0 + (i + 1) spacing) x [z0 + j spacing, z0 + (j + 1) spacing))."""
    nx, nz = cells.shape
    count = 0
    for p in range(kind.size):
        if kind[p] != L.FLUID:
            continue
        fi = (fields[L.F_X, p] - x0) / spacing
        fj = (fields[L.F_Y, p] - z0) / spacing
        if not (fi >= 0.0 and fj >= 0.0 and fi < nx and fj < nz):  # also false for NaN
            continue
        if cells[int(fi), int(fj)]:
            count += 1
    return count


@njit(cache=True)
def count_fluid_in_polygon(fields, kind, px, pz):
    """Fluid particles whose centre lies strictly inside the bounding box of the closed polygon (px, pz)
    and inside the polygon by the even-odd (crossing-number) rule: a horizontal ray from the point crosses
    its edges an odd number of times (Shimrat 1962, algorithm 112)."""
    n = px.size
    if n < 3:
        return 0
    xmin, xmax, zmin, zmax = px[0], px[0], pz[0], pz[0]
    for k in range(1, n):
        xmin, xmax = min(xmin, px[k]), max(xmax, px[k])
        zmin, zmax = min(zmin, pz[k]), max(zmax, pz[k])
    count = 0
    for p in range(kind.size):
        if kind[p] != L.FLUID:
            continue
        x = fields[L.F_X, p]
        z = fields[L.F_Y, p]
        if not (x > xmin and x < xmax and z > zmin and z < zmax):
            continue
        inside = False
        j = n - 1
        for i in range(n):
            if (pz[i] > z) != (pz[j] > z):
                if x < px[i] + (px[j] - px[i]) * (z - pz[i]) / (pz[j] - pz[i]):
                    inside = not inside
            j = i
        if inside:
            count += 1
    return count
