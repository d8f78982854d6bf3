"""The compiled per-step checks that no water entered the ground or the slide, against numpy and matplotlib."""

import numpy as np
from matplotlib.path import Path as MplPath

from landsurge.sph import layout as L
from landsurge.sph.checks import count_fluid_in_cells, count_fluid_in_polygon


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
