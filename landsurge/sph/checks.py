"""Per-step checks that no water has entered a solid: compiled passes over the fluid particles in place.

The valley runs check after every step that no fluid particle's centre lies inside the discretised ground
or inside the slide (issue 5: "no fluid particle inside a wall or the slide"); done with numpy each step
needed a copy of the fluid coordinates and a polygon test object per step, a tenth of a coupled step.
"""
from __future__ import annotations

from numba import njit

from landsurge.sph import layout as L


@njit(cache=True, inline="always")
def _in_cells(x, z, cells, x0, z0, spacing):
    """Whether (x, z) lies in a True cell of ``cells`` (square cells of side ``spacing`` from (x0, z0))."""
    nx, nz = cells.shape
    fi = (x - x0) / spacing
    fj = (z - z0) / spacing
    if not (fi >= 0.0 and fj >= 0.0 and fi < nx and fj < nz):  # also false for NaN
        return False
    return cells[int(fi), int(fj)]


@njit(cache=True, inline="always")
def _in_polygon(x, z, px, pz, xmin, xmax, zmin, zmax):
    """Whether (x, z) lies strictly inside the bounding box and inside the closed polygon (px, pz) by the
    even-odd rule."""
    if not (x > xmin and x < xmax and z > zmin and z < zmax):
        return False
    n = px.size
    inside = False
    j = n - 1
    for i in range(n):
        if (pz[i] > z) != (pz[j] > z):
            if x < px[i] + (px[j] - px[i]) * (z - pz[i]) / (pz[j] - pz[i]):
                inside = not inside
        j = i
    return inside


@njit(cache=True, inline="always")
def _bounding_box(px, pz):
    xmin, xmax, zmin, zmax = px[0], px[0], pz[0], pz[0]
    for k in range(1, px.size):
        xmin, xmax = min(xmin, px[k]), max(xmax, px[k])
        zmin, zmax = min(zmin, pz[k]), max(zmax, pz[k])
    return xmin, xmax, zmin, zmax


@njit(cache=True)
def count_fluid_in_cells(fields, kind, cells, x0, z0, spacing):
    """Fluid particles whose centre lies in a True cell of ``cells`` (square cells of side ``spacing``,
    cell (i, j) covering [x0 + i spacing, x0 + (i + 1) spacing) x [z0 + j spacing, z0 + (j + 1) spacing))."""
    count = 0
    for p in range(kind.size):
        if kind[p] == L.FLUID and _in_cells(fields[L.F_X, p], fields[L.F_Y, p], cells, x0, z0, spacing):
            count += 1
    return count


@njit(cache=True)
def count_fluid_in_polygon(fields, kind, px, pz):
    """Fluid particles whose centre lies strictly inside the bounding box of the closed polygon (px, pz)
    and inside the polygon by the even-odd (crossing-number) rule: a horizontal ray from the point crosses
    its edges an odd number of times (Shimrat 1962, algorithm 112)."""
    if px.size < 3:
        return 0
    xmin, xmax, zmin, zmax = _bounding_box(px, pz)
    count = 0
    for p in range(kind.size):
        if kind[p] == L.FLUID and _in_polygon(fields[L.F_X, p], fields[L.F_Y, p], px, pz, xmin, xmax, zmin, zmax):
            count += 1
    return count


@njit(cache=True)
def count_fluid_in_cells_and_polygon(fields, kind, cells, x0, z0, spacing, px, pz):
    """Both counts of a valley step's checks in one pass over the particles: (fluid in the ground's cells,
    fluid inside the slide's polygon), as :func:`count_fluid_in_cells` and :func:`count_fluid_in_polygon`
    count them."""
    polygon = px.size >= 3
    xmin = xmax = zmin = zmax = 0.0
    if polygon:
        xmin, xmax, zmin, zmax = _bounding_box(px, pz)
    below = 0
    inside = 0
    for p in range(kind.size):
        if kind[p] != L.FLUID:
            continue
        x = fields[L.F_X, p]
        z = fields[L.F_Y, p]
        if _in_cells(x, z, cells, x0, z0, spacing):
            below += 1
        if polygon and _in_polygon(x, z, px, pz, xmin, xmax, zmin, zmax):
            inside += 1
    return below, inside
