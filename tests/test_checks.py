"""The compiled per-step checks that no water entered the ground or the slide, against numpy and matplotlib."""

import numpy as np
from matplotlib.path import Path as MplPath

from landsurge.sph import layout as L
from landsurge.sph.checks import count_fluid_in_cells, count_fluid_in_cells_and_polygon, count_fluid_in_polygon


def particles(rng, n):
    fields = np.zeros((L.N_FIELDS, n))
    fields[L.F_X] = rng.uniform(-2.0, 12.0, n)
    fields[L.F_Y] = rng.uniform(-2.0, 8.0, n)
    kind = rng.choice([L.FLUID, L.WALL], size=n, p=[0.7, 0.3]).astype(np.int64)
    return fields, kind


def test_fluid_in_cells_equals_the_numpy_floor_lookup():
    rng = np.random.default_rng(11)
    fields, kind = particles(rng, 20000)
    fields[L.F_X, :5] = np.nan  # a non-finite particle is in no cell
    cells = rng.random((37, 23)) < 0.4
    x0, z0, sp = -0.7, -1.3, 0.31
    fluid = kind == L.FLUID
    x, z = fields[L.F_X, fluid], fields[L.F_Y, fluid]
    ok = np.isfinite(x)
    ix = np.floor((x[ok] - x0) / sp).astype(np.int64)
    iz = np.floor((z[ok] - z0) / sp).astype(np.int64)
    inside = (ix >= 0) & (ix < cells.shape[0]) & (iz >= 0) & (iz < cells.shape[1])
    expected = int(np.count_nonzero(cells[ix[inside], iz[inside]]))
    assert expected > 100
    assert count_fluid_in_cells(fields, kind, cells, x0, z0, sp) == expected


def test_fluid_in_polygon_equals_matplotlib_contains_points():
    """A non-convex polygon (a star with a notch, as a bent soil outline can be) and a curved outline."""
    rng = np.random.default_rng(12)
    fields, kind = particles(rng, 20000)
    fluid = kind == L.FLUID
    pts = np.column_stack([fields[L.F_X, fluid], fields[L.F_Y, fluid]])
    a = np.linspace(0.0, 2.0 * np.pi, 23, endpoint=False)
    r = np.where(np.arange(a.size) % 2 == 0, 4.0, 1.5)
    star = (5.0 + r * np.cos(a), 3.0 + 0.8 * r * np.sin(a))
    u = np.linspace(0.0, np.pi, 64)
    arch = (np.concatenate([5.0 + 5.0 * np.cos(u), 5.0 + 3.0 * np.cos(u[::-1])]),
            np.concatenate([5.0 * np.sin(u), 3.0 * np.sin(u[::-1])]))
    for px, pz in (star, arch):
        expected = int(np.count_nonzero(MplPath(np.column_stack([px, pz])).contains_points(pts)))
        assert expected > 100
        assert count_fluid_in_polygon(fields, kind, np.ascontiguousarray(px), np.ascontiguousarray(pz)) == expected
    assert count_fluid_in_polygon(fields, kind, np.array([0.0, 1.0]), np.array([0.0, 1.0])) == 0


def test_one_pass_counts_are_the_two_separate_counts():
    """The valley step's fused check counts what the ground-cell and polygon checks count one by one."""
    rng = np.random.default_rng(13)
    fields, kind = particles(rng, 20000)
    fields[L.F_X, :3] = np.nan
    cells = rng.random((37, 23)) < 0.4
    a = np.linspace(0.0, 2.0 * np.pi, 23, endpoint=False)
    r = np.where(np.arange(a.size) % 2 == 0, 4.0, 1.5)
    px, pz = np.ascontiguousarray(5.0 + r * np.cos(a)), np.ascontiguousarray(3.0 + 0.8 * r * np.sin(a))
    below, inside = count_fluid_in_cells_and_polygon(fields, kind, cells, -0.7, -1.3, 0.31, px, pz)
    assert below == count_fluid_in_cells(fields, kind, cells, -0.7, -1.3, 0.31) > 100
    assert inside == count_fluid_in_polygon(fields, kind, px, pz) > 100
    assert count_fluid_in_cells_and_polygon(fields, kind, cells, -0.7, -1.3, 0.31, px[:2], pz[:2])[1] == 0


def test_neighbour_counts_equal_the_kd_tree_counts():
    """Oracle: scipy's cKDTree.query_ball_point(return_length=True), which the connected-water mask used
    before; on exact lattices (pairs at exactly the radius, where a cell index can round up), jittered ones
    and scattered droplets, at several spacings and offsets."""
    from scipy.spatial import cKDTree

    from landsurge.sph.diagnostics import neighbour_counts

    rng = np.random.default_rng(14)
    compared = 0
    for trial in range(120):
        sp = [1.0, 0.05, 0.01, 0.3, 0.1, 2.0][trial % 6]
        nx, nz = rng.integers(5, 60), rng.integers(3, 30)
        x = (np.repeat(np.arange(nx), nz) + 0.5) * sp + 3.7 * trial * sp
        z = (np.tile(np.arange(nz), nx) + 0.5) * sp - 1.3
        jitter = [0.0, 1e-3, 0.2, 1e-12][trial % 4] if trial % 3 else 0.0
        x = x + jitter * sp * rng.standard_normal(x.size)
        z = z + jitter * sp * rng.standard_normal(z.size)
        if trial % 5 == 0:
            x = np.concatenate([x, rng.uniform(x.min(), x.max(), 50)])
            z = np.concatenate([z, rng.uniform(z.min(), z.max() + 5 * sp, 50)])
        pts = np.column_stack([x, z])
        expected = cKDTree(pts).query_ball_point(pts, 2.0 * sp, return_length=True)
        got = np.empty(x.size, dtype=np.int64)
        neighbour_counts(x, z, 2.0 * sp, got)
        np.testing.assert_array_equal(got, expected)
        compared += x.size
    assert compared > 50000
