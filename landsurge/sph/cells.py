"""Cell-linked-list neighbour search (Monaghan & Lattanzio 1985; Dominguez et al. 2011, Int. J. Numer. Meth. Fluids 67)
and Verlet neighbour lists built from it (Verlet 1967, Phys. Rev. 159; the cell-linked Verlet list of
Dominguez et al. 2011, sec. 3).

Particles are binned into square cells on a fixed grid and counting-sorted by cell, so that the particles
of one cell, and of a row of neighbouring cells, are contiguous in memory.  A query scans one contiguous
range per cell row: O(N).  :func:`build_neighbour_list` stores, for each particle, every particle within
2h + skin; the rate loops then visit only those, and the lists (and the sort) are rebuilt only when some
particle has moved half the skin since (see ``engine.run_steps``).  The module knows nothing of physics.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from landsurge.sph.layout import FLUID, REMOVED


@njit(cache=True)
def cell_of(x, y, xmin, ymin, cell_size, ncx, ncy):
    """Cell coordinates (cx, cy) of a point; (-1, -1) outside the grid."""
    cx = int(np.floor((x - xmin) / cell_size))
    cy = int(np.floor((y - ymin) / cell_size))
    if cx < 0 or cy < 0 or cx >= ncx or cy >= ncy:
        return -1, -1
    return cx, cy


@njit(cache=True)
def sort_by_cell(x, y, kind, xmin, ymin, cell_size, ncx, ncy, order, cell_start, cell_end):
    """Counting sort of particles by cell index (row-major); REMOVED particles go last.

    Fills ``order`` (new position k holds old particle order[k]) and the
    ``cell_start``/``cell_end`` ranges in the new order; returns the number of
    particles kept (inside the grid and not removed).  Allocates its scratch; the time loop calls
    :func:`sort_by_cell_into`, which allocates nothing.
    """
    cell_index = np.empty(x.shape[0], dtype=np.int64)
    cell_fluid = np.empty(ncx * ncy, dtype=np.int64)
    return sort_by_cell_into(x, y, kind, xmin, ymin, cell_size, ncx, ncy, order, cell_start, cell_end,
                             cell_index, cell_fluid)


@njit(cache=True)
def sort_by_cell_into(x, y, kind, xmin, ymin, cell_size, ncx, ncy, order, cell_start, cell_end, cell_index,
                      cell_fluid):
    """:func:`sort_by_cell` with caller-owned scratch: ``cell_index`` (n) and ``cell_fluid`` (ncx ncy), which
    receives the number of fluid particles in each cell (used to skip wall particles with no water near).
    The counts are gathered in ``cell_end`` and turned into insertion pointers in place, so the order is the
    stable one (by cell, then by old index; particles outside the grid or removed last)."""
    n = x.shape[0]
    ncell = ncx * ncy
    for c in range(ncell):
        cell_end[c] = 0
        cell_fluid[c] = 0
    outside = 0
    for i in range(n):
        c = ncell
        if kind[i] != REMOVED:
            cx, cy = cell_of(x[i], y[i], xmin, ymin, cell_size, ncx, ncy)
            if cx >= 0:
                c = cy * ncx + cx
        cell_index[i] = c
        if c < ncell:
            cell_end[c] += 1
            if kind[i] == FLUID:
                cell_fluid[c] += 1
        else:
            outside += 1
    offset = 0
    for c in range(ncell):
        cnt = cell_end[c]
        cell_start[c] = offset
        cell_end[c] = offset  # insertion pointer; ends at offset + cnt
        offset += cnt
    n_active = offset
    k_out = n_active
    for i in range(n):
        c = cell_index[i]
        if c < ncell:
            order[cell_end[c]] = i
            cell_end[c] += 1
        else:
            order[k_out] = i
            k_out += 1
    return n_active


@njit(cache=True, parallel=True)
def permute_rows(array2d, order, n_rows, scratch, first_row=0):
    """Reorder rows first_row .. first_row + n_rows - 1 of a [rows, n] array in place: a[:, k] <- a[:, order[k]]
    (``scratch`` holds at least n_rows rows)."""
    n = order.shape[0]
    for k in prange(n):
        src = order[k]
        for r in range(n_rows):
            scratch[r, k] = array2d[first_row + r, src]
    for k in prange(n):
        for r in range(n_rows):
            array2d[first_row + r, k] = scratch[r, k]


@njit(cache=True, parallel=True)
def permute_ints(values, order, scratch):
    """Reorder an int array in place: v[k] <- v[order[k]]."""
    n = order.shape[0]
    for k in prange(n):
        scratch[k] = values[order[k]]
    for k in prange(n):
        values[k] = scratch[k]


@njit(cache=True)
def neighbour_ranges(x, y, xmin, ymin, cell_size, ncx, ncy, cell_start, cell_end, reach, ranges):
    """Fill ranges[2 reach + 1, 2] with the contiguous particle index ranges of the rows of
    (2 reach + 1)^2 cells around (x, y), the scan the solver's rate loops make (options[O_CELL_REACH]).

    Returns the number of valid rows (0 when the point is outside the grid).
    """
    cx, cy = cell_of(x, y, xmin, ymin, cell_size, ncx, ncy)
    if cx < 0:
        return 0
    lo = max(cx - reach, 0)
    hi = min(cx + reach, ncx - 1)
    m = 0
    for row in range(max(cy - reach, 0), min(cy + reach, ncy - 1) + 1):
        ranges[m, 0] = cell_start[row * ncx + lo]
        ranges[m, 1] = cell_end[row * ncx + hi]
        m += 1
    return m


@njit(cache=True, parallel=True)
def build_neighbour_list(x, y, kind, skip, n_active, radius, xmin, ymin, cell_size, ncx, ncy, reach, cell_start,
                         cell_end, nbr, nbr_fluid, nbr_wall):
    """Verlet lists from the cells: every particle j != i within ``radius`` of i (valid while radius <= reach *
    cell_size).  The FLUID neighbours of i are nbr[i, :nbr_fluid[i]] in the cells' order, its wall neighbours
    nbr[i, width - nbr_wall[i]:] (a wall particle lists FLUID neighbours only: the only pairs a wall's sums use),
    so that the fluid-fluid sums run over a plain index range.  A particle with skip[i] == 1 (a dry wall,
    ``F_DRY``) lists none.  Returns the largest nbr_fluid + nbr_wall: where it exceeds the lists' width, the
    counts are true but the lists are not complete, and the caller must widen them and build again."""
    width = nbr.shape[1]
    r2max = radius * radius
    for i in prange(n_active):
        n_f = 0
        n_w = 0
        ki = kind[i]
        if skip[i] != 1.0:
            xi = x[i]
            yi = y[i]
            cx, cy = cell_of(xi, yi, xmin, ymin, cell_size, ncx, ncy)
            if cx >= 0:
                lo = max(cx - reach, 0)
                hi = min(cx + reach, ncx - 1)
                for row in range(max(cy - reach, 0), min(cy + reach, ncy - 1) + 1):
                    for j in range(cell_start[row * ncx + lo], cell_end[row * ncx + hi]):
                        if j == i:
                            continue
                        fluid_j = kind[j] == FLUID
                        if ki != FLUID and not fluid_j:
                            continue
                        dx = xi - x[j]
                        dy = yi - y[j]
                        if dx * dx + dy * dy < r2max:
                            if fluid_j:
                                if n_f + n_w < width:
                                    nbr[i, n_f] = j
                                n_f += 1
                            else:
                                n_w += 1
                                if n_f + n_w <= width:
                                    nbr[i, width - n_w] = j
        nbr_fluid[i] = n_f
        nbr_wall[i] = n_w
    largest = 0
    for i in range(n_active):
        if nbr_fluid[i] + nbr_wall[i] > largest:
            largest = nbr_fluid[i] + nbr_wall[i]
    return largest


@njit(cache=True)
def count_neighbours_cells(x, y, n_active, radius, xmin, ymin, cell_size, ncx, ncy, cell_start, cell_end, reach=1):
    """Number of particles within ``radius`` (excluding self) for each sorted particle, via the cells
    (valid while radius <= reach * cell_size)."""
    out = np.zeros(n_active, dtype=np.int64)
    ranges = np.empty((2 * reach + 1, 2), dtype=np.int64)
    r2max = radius * radius
    for i in range(n_active):
        m = neighbour_ranges(x[i], y[i], xmin, ymin, cell_size, ncx, ncy, cell_start, cell_end, reach, ranges)
        for row in range(m):
            for j in range(ranges[row, 0], ranges[row, 1]):
                if j != i:
                    dx = x[i] - x[j]
                    dy = y[i] - y[j]
                    if dx * dx + dy * dy < r2max:
                        out[i] += 1
    return out


class CellGrid:
    """A fixed grid of square cells covering the domain; owns the sort buffers."""

    def __init__(self, xmin, ymin, xmax, ymax, cell_size, n_particles):
        if cell_size <= 0:
            raise ValueError("cell size must be positive")
        self.xmin, self.ymin = float(xmin), float(ymin)
        self.cell_size = float(cell_size)
        self.ncx = max(1, int(np.ceil((xmax - xmin) / cell_size)))
        self.ncy = max(1, int(np.ceil((ymax - ymin) / cell_size)))
        self.xmax = self.xmin + self.ncx * self.cell_size
        self.ymax = self.ymin + self.ncy * self.cell_size
        self.cell_start = np.zeros(self.ncx * self.ncy, dtype=np.int64)
        self.cell_end = np.zeros(self.ncx * self.ncy, dtype=np.int64)
        self.order = np.arange(n_particles, dtype=np.int64)

    def sort(self, x, y, kind):
        """Bin and sort; returns (order, n_active)."""
        n_active = sort_by_cell(x, y, kind, self.xmin, self.ymin, self.cell_size, self.ncx, self.ncy,
                                self.order, self.cell_start, self.cell_end)
        return self.order, n_active
