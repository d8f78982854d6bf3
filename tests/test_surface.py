"""The free-surface line from particles (landsurge.runs.surface): lattice bodies with known surfaces."""
import numpy as np
import pytest

from landsurge.runs.surface import free_surface_lines, height_profile, line_length, synthetic_water_body
from landsurge.workflows.bench import bench_render

DX = 0.5


def lattice(x0, x1, z0, z1, dx=DX):
    """Particles at the centres of the dx cells filling [x0, x1] x [z0, z1]."""
    xs = np.arange(x0 + dx / 2, x1, dx)
    zs = np.arange(z0 + dx / 2, z1, dx)
    X, Z = np.meshgrid(xs, zs)
    return X.ravel(), Z.ravel()


def tank_walls(length, height, dx=DX, layers=3):
    """Wall particles: a floor and two side walls, ``layers`` thick, outside [0, length] x [0, height]."""
    xs, zs = [], []
    for k in range(layers):
        d = (k + 0.5) * dx
        fx = np.arange(-layers * dx + dx / 2, length + layers * dx, dx)
        xs += [fx]
        zs += [np.full_like(fx, -d)]
        wz = np.arange(dx / 2, height, dx)
        xs += [np.full_like(wz, -d), np.full_like(wz, length + d)]
        zs += [wz, wz]
    return np.concatenate(xs), np.concatenate(zs)


def test_rectangle_in_a_tank_gives_one_line_at_its_top():
    x, z = lattice(0.0, 20.0, 0.0, 6.0)
    lines = free_surface_lines(x, z, DX, solid=tank_walls(20.0, 10.0))
    assert len(lines) == 1
    line = lines[0]
    top = 6.0                                   # the body's top edge: top particles + dx/2
    assert np.abs(line[:, 1] - top).max() < DX / 2
    middle = (line[:, 0] > 2.0) & (line[:, 0] < 18.0)
    assert np.abs(line[middle, 1] - top).max() < 0.1 * DX
    # from wall to wall: the water-wall interfaces are left out, the line ends at the walls
    assert line[:, 0].min() < 1.5 and line[:, 0].max() > 18.5


def test_rectangle_without_walls_is_its_closed_outline():
    x, z = lattice(0.0, 20.0, 0.0, 6.0)
    lines = free_surface_lines(x, z, DX)
    assert len(lines) == 1
    line = lines[0]
    assert np.allclose(line[0], line[-1])      # closed
    assert abs(line[:, 1].max() - 6.0) < DX / 2
    assert abs(line[:, 1].min() - 0.0) < DX / 2
    assert abs(line[:, 0].min() - 0.0) < DX / 2 and abs(line[:, 0].max() - 20.0) < DX / 2


def test_sloping_surface():
    x, z = lattice(0.0, 30.0, 0.0, 20.0)
    surface = 4.0 + 0.3 * x
    keep = z < surface - DX / 2 + 1e-9          # particles whose cells lie below the sloping line
    x, z = x[keep], z[keep]
    lines = free_surface_lines(x, z, DX, solid=tank_walls(30.0, 20.0))
    assert len(lines) == 1
    bins = np.arange(3.0, 27.0, 1.0)
    profile = height_profile(lines, bins)
    exact = 4.0 + 0.3 * bins
    # the staircase of lattice cells lies within dx/2 of the sloping line
    assert np.abs(profile - exact).max() < DX / 2


def test_detached_droplet_gets_its_own_line_or_is_dropped_by_min_length():
    x, z = lattice(0.0, 20.0, 0.0, 6.0)
    dx_, dz_ = lattice(9.0, 10.5, 9.0, 10.5)   # a 3 x 3 droplet, 3 m above the surface
    x, z = np.concatenate([x, dx_]), np.concatenate([z, dz_])
    walls = tank_walls(20.0, 12.0)
    lines = free_surface_lines(x, z, DX, solid=walls)
    assert len(lines) == 2
    drop = lines[1]                             # longest first: the droplet's loop is second
    assert np.allclose(drop[0], drop[-1])
    assert 9.0 < drop[:, 1].mean() < 10.5 and 9.0 < drop[:, 0].mean() < 10.5
    assert line_length(drop) < line_length(lines[0])
    kept = free_surface_lines(x, z, DX, solid=walls, min_length=5.0)
    assert len(kept) == 1 and np.abs(kept[0][:, 1] - 6.0).max() < DX / 2


def test_overturning_wave_has_two_surfaces_over_one_x():
    # a block with an overhang: water over 10 < x < 16 at 8 < z < 10 with air beneath it
    x1, z1 = lattice(0.0, 10.0, 0.0, 10.0)
    x2, z2 = lattice(10.0, 16.0, 8.0, 10.0)
    x, z = np.concatenate([x1, x2]), np.concatenate([z1, z2])
    lines = free_surface_lines(x, z, DX, solid=tank_walls(30.0, 15.0))
    assert len(lines) == 1
    line = lines[0]
    near = np.abs(line[:, 0] - 13.0) < 0.3
    zs = np.sort(line[near, 1])
    assert zs.min() < 8.3 and zs.max() > 9.7    # under side and top of the overhang
    assert height_profile(lines, np.array([12.0, 13.0, 14.0]))[1] == pytest.approx(10.0, abs=DX / 2)


def test_empty_and_tiny_input():
    assert free_surface_lines([], [], DX) == []
    assert free_surface_lines(np.array([1.0]), np.array([1.0]), DX) == []   # one particle: below the level
    with pytest.raises(ValueError):
        free_surface_lines([0.0], [0.0], 0.0)


def test_height_profile_is_exact_for_polylines():
    v = np.array([[0.0, 2.0], [2.0, 0.0], [4.0, 2.0]])
    prof = height_profile([v], np.array([-1.0, 1.0, 3.0, 5.0]))   # bins [-2,0], [0,2], [2,4], [4,6]
    assert prof[1] == pytest.approx(2.0) and prof[2] == pytest.approx(2.0)
    assert prof[0] == pytest.approx(2.0)        # the end point at x = 0 lies on the bin edge
    prof2 = height_profile([v], np.array([0.5, 1.5, 2.5]))        # bins [0,1], [1,2], [2,3]
    assert prof2 == pytest.approx([2.0, 1.0, 1.0])
    assert np.isnan(height_profile([v], np.array([10.0, 11.0]))).all()
    assert np.isnan(height_profile([], np.array([0.0, 1.0]))).all()


def test_bench_render_reports_its_parts():
    """The benchmark behind `landsurge bench --render` (its timings are reported, not asserted: speed is
    measured by benchmarks): it builds the requested water body and finds its surface."""
    result = bench_render(n=20_000, repeats=1)
    data = synthetic_water_body(20_000)
    fluid = data["kind"] == 0
    assert result["n_particles"] == int(fluid.sum()) and result["n_wall_particles"] == int((~fluid).sum())
    sp = data["spacing_m"]
    lines = free_surface_lines(data["x"][fluid], data["z"][fluid], sp, solid=(data["x"][~fluid], data["z"][~fluid]))
    assert result["n_lines"] == len(lines) >= 2  # the water's surface and the splash droplet's outline
    assert result["extract_s"] > 0.0 and result["render_s"] > 0.0
    # the surface it times is the body's own: the top of the synthetic water, within a spacing, where the surface
    # is gentle (before the steep bump at 0.7 of the width and the splash at 0.85)
    width = 2.0 * np.sqrt(20_000) * sp
    depth = 0.5 * np.sqrt(20_000) * sp
    xs = np.linspace(0.05, 0.6, 40) * width
    top = depth * (1.0 + 0.12 * np.sin(2 * np.pi * xs / (0.5 * width)) + 0.25 * np.exp(-((xs - 0.7 * width)
                                                                                          / (0.04 * width)) ** 2))
    assert np.abs(height_profile(lines, xs) - top).max() <= sp
