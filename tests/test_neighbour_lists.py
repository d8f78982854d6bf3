"""Verlet neighbour lists: complete against brute force, reused while valid, widened when too narrow.

Oracles: all-pairs distances for the lists; for the time loop, a run whose lists are built fresh before every
rate evaluation (skin 0: any movement triggers a build), which the list reuse must reproduce to rounding.
"""
import math

import numpy as np
import pytest

from conftest import STUDIES
from landsurge.sph import layout as L
from landsurge.sph.cells import build_neighbour_list, sort_by_cell
from landsurge.sph.layout import S_LIST_NEEDED
from landsurge.sph.layout import FLUID, REMOVED, WALL


def sorted_cloud(rng, n, box, cell):
    xmin, ymin, xmax, ymax = box
    x = rng.uniform(xmin, xmax, n)
    y = rng.uniform(ymin, ymax, n)
    kind = rng.choice([FLUID, WALL], size=n).astype(np.int64)
    kind[rng.random(n) < 0.05] = REMOVED
    ncx = int(math.ceil((xmax - xmin) / cell))
    ncy = int(math.ceil((ymax - ymin) / cell))
    order = np.empty(n, np.int64)
    start, end = np.zeros(ncx * ncy, np.int64), np.zeros(ncx * ncy, np.int64)
    n_active = sort_by_cell(x, y, kind, xmin, ymin, cell, ncx, ncy, order, start, end)
    return x[order].copy(), y[order].copy(), kind[order].copy(), n_active, ncx, ncy, start, end


@pytest.mark.parametrize("reach", [1, 2])
def test_lists_hold_exactly_the_pairs_within_the_radius(reach):
    """Fluid particles list every fluid neighbour in front and every wall neighbour at the back, wall particles
    their fluid neighbours only, skipped (dry) particles nothing; against all-pairs distances."""
    rng = np.random.default_rng(7)
    h = 0.02
    radius = 2.25 * h
    cell = radius / reach
    box = (0.0, 0.0, 0.5, 0.3)
    x, y, kind, n_active, ncx, ncy, start, end = sorted_cloud(rng, 1500, box, cell)
    skip = np.where(kind == WALL, np.where(rng.random(kind.size) < 0.2, 1.0, 2.0), 0.0)  # 2: wet fixed wall
    width = 80
    nbr = np.full((kind.size, width), -1, np.int32)
    n_f, n_w = np.zeros(kind.size, np.int32), np.zeros(kind.size, np.int32)
    largest = build_neighbour_list(x, y, kind, skip, n_active, radius, box[0], box[1], cell, ncx, ncy, reach, start,
                                   end, nbr, n_f, n_w)
    assert largest <= width
    d2 = (x[:n_active, None] - x[None, :n_active]) ** 2 + (y[:n_active, None] - y[None, :n_active]) ** 2
    np.fill_diagonal(d2, np.inf)
    close = d2 < radius * radius
    fluid = kind[:n_active] == FLUID
    for i in range(n_active):
        fluid_list = set(nbr[i, :n_f[i]].tolist())
        wall_list = set(nbr[i, width - n_w[i]:].tolist()) if n_w[i] else set()
        if skip[i] == 1.0:
            assert n_f[i] == n_w[i] == 0
            continue
        assert fluid_list == set(np.flatnonzero(close[i] & fluid).tolist())
        if kind[i] == FLUID:
            assert wall_list == set(np.flatnonzero(close[i] & ~fluid).tolist())
        else:
            assert n_w[i] == 0
    assert largest == int((n_f + n_w).max())
    # too narrow: the true counts come back, and the largest says how much room is needed
    small = np.full((kind.size, 3), -1, np.int32)
    f2, w2 = np.zeros_like(n_f), np.zeros_like(n_w)
    needed = build_neighbour_list(x, y, kind, skip, n_active, radius, box[0], box[1], cell, ncx, ncy, reach, start,
                                  end, small, f2, w2)
    assert needed == largest > 3
    np.testing.assert_array_equal(f2, n_f)
    np.testing.assert_array_equal(w2, n_w)


def zhou(dx, *extra):
    from landsurge.scenes.loading import load_scene
    from landsurge.runs.simulation import Simulation

    scene = load_scene(STUDIES / "dam_break_zhou.yaml", [f"resolution.dx_m={dx}", "output.progress=false",
                                                         "output.snapshot_interval_s=null", *extra])
    return Simulation(scene).solver


def by_pid(solver, row):
    out = np.empty(solver.pid.size)
    out[solver.pid] = solver.fields[row]
    return out


def test_reused_lists_reproduce_fresh_lists_through_the_impact():
    """The Zhou dam break at dx = 0.03 m to t = 0.7 s (past the front's impact on the far wall, the fastest
    flow of the run): with the lists reused while no particle moved half the skin, the positions, velocities
    and densities equal those of a run that builds its lists before every rate evaluation, to rounding (the
    sums are the same pairs in another order), and the run builds its lists in a fraction of its steps."""
    fresh = zhou(0.03)
    fresh.params[L.P_SKIN] = 0.0  # any movement is more than half the skin: a build before every evaluation
    reused = zhou(0.03)
    assert reused.params[L.P_SKIN] == pytest.approx(0.25 * reused.params[L.P_H])
    fresh.advance(0.7)
    reused.advance(0.7)
    assert fresh.status_code == reused.status_code == 0
    assert fresh.n_steps == reused.n_steps
    assert fresh.list_builds >= 2 * fresh.n_steps - 1  # at t^n and t^(n+1/2) (at rest at t = 0: one)
    assert reused.list_builds < 0.5 * reused.n_steps
    fluid = by_pid(fresh, L.F_MASS) > 0.0
    kind = np.empty(fresh.pid.size, np.int64)
    kind[fresh.pid] = fresh.kind
    fluid &= kind == FLUID
    for row, tol in ((L.F_X, 1e-6), (L.F_Y, 1e-6), (L.F_VX, 1e-4), (L.F_VY, 1e-4), (L.F_RHO, 1e-3)):
        diff = np.abs(by_pid(fresh, row) - by_pid(reused, row))[fluid]
        assert diff.max() < tol, (row, diff.max())
    assert abs(fresh.max_density_error - reused.max_density_error) < 1e-4


def test_lists_too_narrow_are_widened_and_the_run_is_unchanged():
    """A solver whose lists start with room for 4 neighbours stops before the first step, widens them and goes
    on: its state after 30 steps equals, bit for bit, that of a solver that had room from the start."""
    wide = zhou(0.04)
    narrow = zhou(0.04)
    narrow.nbr = np.zeros((narrow.pid.size, 4), dtype=np.int32)
    assert wide.advance(math.inf, max_steps=30) == narrow.advance(math.inf, max_steps=30) == 30
    assert narrow.nbr.shape[1] > 4
    np.testing.assert_array_equal(wide.fields[:L.F_RHO + 1], narrow.fields[:L.F_RHO + 1])
    np.testing.assert_array_equal(wide.pid, narrow.pid)


def test_a_list_overflow_in_mid_step_undoes_the_predictor():
    """With a skin so small that every evaluation rebuilds the lists, and lists exactly as wide as the last build
    needed, some step's half-step build needs more room: the loop must then stop with the state of the step's
    start (x, y, v, rho of every particle, by id, exactly) and no step counted; the solver then widens the lists
    and takes that step."""
    s = zhou(0.04)
    s.advance(0.2)  # the column is falling: the lists' counts change from build to build
    s.params[L.P_SKIN] = 1e-9 * s.params[L.P_H]
    rows = (L.F_X, L.F_Y, L.F_VX, L.F_VY, L.F_RHO)
    undone = 0
    for _ in range(200):
        s.nbr = np.zeros((s.pid.size, int((s.nbr_fluid + s.nbr_wall).max())), dtype=np.int32)
        before = [by_pid(s, r) for r in rows]
        steps, builds = s.n_steps, s.list_builds
        taken = s._run(math.inf, 1)
        if taken == 0:
            assert s.scalars[S_LIST_NEEDED] > s.nbr.shape[1]
            if s.list_builds == builds + 2:  # the start-of-step build fitted, the half-step one did not
                undone += 1
                assert s.n_steps == steps
                for r, old in zip(rows, before):
                    np.testing.assert_array_equal(by_pid(s, r), old)
            assert s.advance(math.inf, max_steps=1) == 1  # widened, and the step is taken
        assert s.status_code == 0
        if undone >= 2:
            break
    assert undone >= 2  # (this scene: 2 in 200 steps)
