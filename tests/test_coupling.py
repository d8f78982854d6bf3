"""The plug-in points for the landslide: a moving wall set from outside, its fluid force read back,
and the open boundary that removes and counts fluid leaving the domain."""
import math

import numpy as np
import pytest

from conftest import STUDIES
from landsurge.scenes.loading import load_scene
from landsurge.runs.simulation import Simulation
from landsurge.sph import layout as L


def small_tank(wall, extra=()):
    scene = load_scene(STUDIES / "still_tank.yaml", ["resolution.dx_m=0.1", "output.snapshot_interval_s=null",
                                                     f"solver.walls.name={wall}", *extra])
    sim = Simulation(scene)
    sim.solver.compile()
    return scene, sim


@pytest.mark.parametrize("wall", ["adami", "dynamic", "lennard_jones"])
def test_moving_wall_pushes_water_and_reads_back_force(wall):
    """Make the left wall body 1 and drive it into the water at 0.5 m/s for 0.1 s, step by step."""
    scene, sim = small_tank(wall)
    s = sim.solver
    left = (s.kind == L.WALL) & (s.fields[L.F_X] < 0.0)
    s.body[left] = 1
    s.n_bodies = 1
    ids = np.sort(s.pid[left])
    x0 = s.fields[L.F_X, np.argsort(s.pid)][ids].copy()
    y0 = s.fields[L.F_Y, np.argsort(s.pid)][ids].copy()
    speed = 0.5
    forces = []
    while s.time_s < 0.1:
        shift = speed * s.time_s
        s.set_wall_motion(1, x0 + shift, y0, speed, 0.0)
        s.advance(math.inf, max_steps=1)
        forces.append(s.body_forces()[1, 0])
    moved = s.fields[L.F_X, (s.body == 1) & (s.kind == L.WALL)]
    assert np.allclose(np.sort(moved), np.sort(x0 + speed * s.time_s), atol=speed * 2 * s.dt_s)
    fluid = s.kind == L.FLUID
    assert s.fields[L.F_VX, fluid].mean() > 0.0  # the water is pushed to the right
    assert (s.fields[L.F_X, fluid] > s.fields[L.F_X, (s.body == 1) & (s.kind == L.WALL)].max()).all()
    # hydrostatic thrust on the left wall (per metre) is about rho g H^2 / 2, pointing into the wall (-x)
    thrust = 0.5 * 1000.0 * 9.81 * 1.0**2
    mean_force = np.mean(forces[len(forces) // 2:])
    # dummy and dynamic walls carry the thrust (measured 0.97 of it for adami at dx = 0.1 m); Lennard-Jones
    # walls hold the fluid off at r0 and do not enter the SPH sums, so they carry less (0.32 measured)
    low = 0.2 if wall == "lennard_jones" else 0.6
    assert -2.0 * thrust < mean_force < -low * thrust


def test_open_boundary_removes_and_counts():
    """Five droplets above the open top flying upward leave the domain: removed, counted, never lost."""
    scene, sim = small_tank("adami")
    s = sim.solver
    fluid = np.flatnonzero(s.kind == L.FLUID)
    drops = fluid[:5]
    s.fields[L.F_X, drops] = np.linspace(0.5, 1.5, 5)
    s.fields[L.F_Y, drops] = 2.5  # isolated, above the water; the domain ends at 1.5 x tank height + 4h
    s.fields[L.F_VY, drops] = 10.0
    n0 = fluid.size
    s.advance(0.3)
    assert s.n_removed == 5
    assert s.count(L.FLUID) + s.n_removed == n0
    assert s.count(L.REMOVED) == 5
