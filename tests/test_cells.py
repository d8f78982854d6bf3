"""Cell-linked lists: the counting sort and the neighbour counts against brute force."""
import numpy as np
import pytest

from landsurge.sph.cells import CellGrid, count_neighbours_cells, permute_ints, permute_rows, sort_by_cell
from landsurge.sph.layout import FLUID, REMOVED, WALL
from landsurge.sph.scheme import CELL_OVER_H, CELL_REACH


def random_particles(rng, n, box, removed_fraction=0.1, outside=0):
    """n particles uniformly in box = (xmin, ymin, xmax, ymax), some REMOVED; ``outside`` more off the grid."""
    xmin, ymin, xmax, ymax = box
    x = rng.uniform(xmin, xmax, n)
    y = rng.uniform(ymin, ymax, n)
    kind = rng.choice([FLUID, WALL], size=n).astype(np.int64)
    kind[rng.random(n) < removed_fraction] = REMOVED
    if outside:
        idx = rng.choice(n, size=outside, replace=False)
        kind[idx] = FLUID
        x[idx[: outside // 2]] = xmax + rng.uniform(0.01, 1.0, outside // 2) * (xmax - xmin)
        y[idx[outside // 2:]] = ymin - rng.uniform(0.01, 1.0, outside - outside // 2) * (ymax - ymin)
    return x, y, kind


def brute_force_counts(x, y, radius):
    d2 = (x[:, None] - x[None, :]) ** 2 + (y[:, None] - y[None, :]) ** 2
    np.fill_diagonal(d2, np.inf)
    return (d2 < radius * radius).sum(axis=1)


def check_sort(x, y, kind, grid, order, n_active):
    n = x.size
    ncell = grid.ncx * grid.ncy
    # order is a permutation: every particle appears exactly once
    assert np.array_equal(np.sort(order), np.arange(n))
    cx = np.floor((x - grid.xmin) / grid.cell_size).astype(np.int64)
    cy = np.floor((y - grid.ymin) / grid.cell_size).astype(np.int64)
    on_grid = (cx >= 0) & (cy >= 0) & (cx < grid.ncx) & (cy < grid.ncy)
    kept = (kind != REMOVED) & on_grid
    assert n_active == kept.sum()
    # kept particles first, the others (removed or off the grid) last
    assert np.all(kept[order[:n_active]])
    assert not np.any(kept[order[n_active:]])
    # cell ranges partition [0, n_active) in row-major cell order
    start, end = grid.cell_start, grid.cell_end
    assert start[0] == 0 and end[ncell - 1] == n_active
    assert np.all(end >= start)
    assert np.array_equal(start[1:], end[:-1])
    # each particle sits in its cell
    cell_of = cy * grid.ncx + cx
    for c in range(ncell):
        members = order[start[c]:end[c]]
        assert np.all(cell_of[members] == c)
    counts = np.bincount(cell_of[kept], minlength=ncell)
    assert np.array_equal(end - start, counts)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("cell_over_h,reach", [(CELL_OVER_H / CELL_REACH, CELL_REACH), (CELL_OVER_H, 1), (2.0, 1),
                                               (3.1, 1), (1.0, 2)])
def test_sort_and_neighbour_counts_match_brute_force(seed, cell_over_h, reach):
    """Counting sort and the (2 reach + 1)^2-cell scan (the solver's: CELL_OVER_H / CELL_REACH, CELL_REACH)."""
    rng = np.random.default_rng(seed)
    h = 0.013
    box = (-0.05, 0.02, 0.21, 0.17)
    x, y, kind = random_particles(rng, 300, box, removed_fraction=0.12, outside=6 if seed else 0)
    grid = CellGrid(*box, cell_over_h * h, x.size)
    assert grid.ncx * grid.cell_size >= box[2] - box[0] and grid.ncy * grid.cell_size >= box[3] - box[1]
    order, n_active = grid.sort(x, y, kind)
    check_sort(x, y, kind, grid, order, n_active)

    xs, ys = x[order], y[order]
    counts = count_neighbours_cells(xs, ys, n_active, 2.0 * h, grid.xmin, grid.ymin, grid.cell_size,
                                    grid.ncx, grid.ncy, grid.cell_start, grid.cell_end, reach)
    expected = brute_force_counts(xs[:n_active], ys[:n_active], 2.0 * h)
    assert counts.shape == (n_active,)
    assert expected.sum() > 2 * n_active  # the test exercises real neighbourhoods
    np.testing.assert_array_equal(counts, expected)


def test_sort_by_cell_function_and_permutation_helpers():
    rng = np.random.default_rng(7)
    h = 0.02
    cell = CELL_OVER_H * h
    xmin, ymin = 0.0, 0.0
    ncx, ncy = 7, 5
    n = 200
    x = rng.uniform(xmin, xmin + ncx * cell, n)
    y = rng.uniform(ymin, ymin + ncy * cell, n)
    kind = np.full(n, FLUID, dtype=np.int64)
    kind[::9] = REMOVED
    order = np.empty(n, dtype=np.int64)
    start = np.empty(ncx * ncy, dtype=np.int64)
    end = np.empty(ncx * ncy, dtype=np.int64)
    n_active = sort_by_cell(x, y, kind, xmin, ymin, cell, ncx, ncy, order, start, end)
    assert n_active == n - len(range(0, n, 9))
    assert np.all(kind[order[n_active:]] == REMOVED)

    # permute_rows / permute_ints reorder in place as documented: a[:, k] <- a[:, order[k]]
    fields = rng.normal(size=(5, n))
    expect = fields[:3, order].copy()
    tail = fields[3:].copy()
    permute_rows(fields, order, 3, np.empty((3, n)))
    np.testing.assert_array_equal(fields[:3], expect)
    np.testing.assert_array_equal(fields[3:], tail)
    values = np.arange(n, dtype=np.int64) * 3
    permute_ints(values, order, np.empty(n, dtype=np.int64))
    np.testing.assert_array_equal(values, order * 3)

    # neighbour counting on the sorted set equals brute force at the solver's cell size
    xs, ys = x[order], y[order]
    counts = count_neighbours_cells(xs, ys, n_active, 2.0 * h, xmin, ymin, cell, ncx, ncy, start, end)
    np.testing.assert_array_equal(counts, brute_force_counts(xs[:n_active], ys[:n_active], 2.0 * h))


def test_all_removed_and_single_cell():
    x = np.array([0.1, 0.2, 0.3])
    y = np.array([0.1, 0.1, 0.1])
    kind = np.full(3, REMOVED, dtype=np.int64)
    grid = CellGrid(0.0, 0.0, 1.0, 1.0, 1.0, 3)
    assert grid.ncx == grid.ncy == 1
    order, n_active = grid.sort(x, y, kind)
    assert n_active == 0 and sorted(order) == [0, 1, 2]
    kind[:] = FLUID
    order, n_active = grid.sort(x, y, kind)
    assert n_active == 3
    counts = count_neighbours_cells(x[order], y[order], n_active, 0.15, grid.xmin, grid.ymin, grid.cell_size,
                                    grid.ncx, grid.ncy, grid.cell_start, grid.cell_end)
    np.testing.assert_array_equal(counts, brute_force_counts(x[order], y[order], 0.15))
