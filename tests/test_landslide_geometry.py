"""Ground path, slide bodies and the valley particles, against closed-form geometry; and the whole chain
path -> body -> tabulated loads -> equation of motion against the analytic slide solutions."""
import math

import numpy as np
import pytest

from landsurge.runs.coupling import LoadsTable
from landsurge.landslide.body import SlideBody, SlideShape, clip_below, polygon_area
from landsurge.landslide.dynamics import SlideDynamics
from landsurge.landslide.path import GroundPath, PathError

G = 9.81


def incline(theta_deg, length=200.0, flat=0.0, radius=0.0):
    t = math.radians(theta_deg)
    pts = [(0.0, length * math.sin(t)), (length * math.cos(t), 0.0)]
    if flat:
        pts.append((length * math.cos(t) + flat, 0.0))
    return GroundPath(pts, radius)


# ----------------------------------------------------------------------------- path
def test_path_is_arc_length_parametrised_and_smooth():
    path = GroundPath([(0, 30), (30, 5), (60, 0), (90, 0), (110, 25)], 8.0)
    s = np.linspace(0.0, path.length_m, 40001)
    x, z = path.point(s)
    step = np.hypot(np.diff(x), np.diff(z))
    assert np.allclose(step, np.diff(s), rtol=1e-6)
    phi = path.tangent_angle(s)
    assert np.max(np.abs(np.diff(phi))) < 1e-3  # no kink: the fillets make the slope continuous
    # curvature is 1/R on the fillets, with the sign of the turn, 0 elsewhere
    kap = path.curvature(s)
    assert set(np.round(np.unique(np.abs(kap)), 9)) == {0.0, round(1.0 / 8.0, 9)}
    assert path.curvature(path.arc_length_of_x(60.0)) > 0.0  # valley floor: concave
    assert np.allclose(path.point(0.0), (0, 30)) and np.allclose(path.point(path.length_m), (110, 25))
    # derivative of the point is the unit tangent
    ds = 1e-6
    for q in np.linspace(1, path.length_m - 1, 17):
        xa, za = path.point(q - ds)
        xb, zb = path.point(q + ds)
        p = path.tangent_angle(q)
        assert math.isclose((xb - xa) / (2 * ds), math.cos(p), abs_tol=1e-6)
        assert math.isclose((zb - za) / (2 * ds), math.sin(p), abs_tol=1e-6)


def test_path_elevation_and_normal():
    path = GroundPath([(0, 10), (10, 0), (20, 0)], 0.0)
    assert np.allclose(path.elevation([0, 2.5, 10, 15]), [10, 7.5, 0, 0])
    nx, nz = path.normal(1.0)
    assert math.isclose(nx, math.sqrt(0.5)) and math.isclose(nz, math.sqrt(0.5))  # away from the ground


def test_fillet_shrinks_on_short_segments():
    path = GroundPath([(0, 10), (10, 0), (12, 0), (22, 10)], 50.0)
    # a 50 m fillet cannot fit: each uses at most half of the 2 m bed
    assert path.length_m > 0 and path.min_radius_m < 50.0


@pytest.mark.parametrize("points, message", [
    ([(0, 0)], "at least two"),
    ([(0, 0), (0, 0), (1, 0)], "coincide"),
    ([(0, 0), (2, 0), (1, 1)], "must not decrease"),
])
def test_bad_profiles(points, message):
    with pytest.raises(PathError, match=message):
        GroundPath(points)


# ----------------------------------------------------------------------------- bodies
def test_polygon_clipping():
    xs, zs = np.array([0.0, 2.0, 2.0, 0.0]), np.array([0.0, 0.0, 1.0, 1.0])
    cx, cz = clip_below(xs, zs, 0.25)
    assert math.isclose(polygon_area(cx, cz), 0.5)
    assert clip_below(xs, zs, -1.0)[0].size == 0


@pytest.mark.parametrize("kind", ["rigid", "soil"])
def test_loads_on_a_straight_incline(kind):
    theta = 30.0
    path = incline(theta)
    body = SlideBody(SlideShape.rectangle(10.0, 2.0), path, kind=kind, density_kgm3=2000.0, water_level_m=50.0,
                     water_density_kgm3=1000.0, gravity_mps2=G)
    s = 40.0
    loads = body.loads(s)
    m = 2000.0 * 20.0
    t = math.radians(theta)
    assert math.isclose(loads.gravity_along_N, m * G * math.sin(t), rel_tol=1e-6)
    assert math.isclose(loads.gravity_normal_N, m * G * math.cos(t), rel_tol=1e-6)
    assert abs(loads.mass_curvature_kg_per_m) < 1e-6 * m
    # the still water at z = 50 m: 100 m of slope are 50 m high, so the block at s = 40..50 is under water
    # where its points lie below z = 50
    x, z = body.outline(s, 4)
    cx, cz = clip_below(np.asarray(x), np.asarray(z), 50.0)
    expected = abs(polygon_area(cx, cz)) if cx.size else 0.0
    assert math.isclose(loads.submerged_area_m2, expected, rel_tol=1e-6, abs_tol=1e-9)
    deep = body.loads(150.0)
    assert math.isclose(deep.submerged_area_m2, 20.0, rel_tol=1e-9)
    assert math.isclose(deep.buoyancy_along_N, 1000.0 * G * 20.0 * math.sin(t), rel_tol=1e-6)
    assert math.isclose(deep.frontal_height_m, 2.0, rel_tol=1e-9)
    assert body.loads(0.0).submerged_area_m2 == 0.0


def test_rigid_orientation_follows_mean_slope_smoothly():
    path = GroundPath([(0, 20), (20, 0), (60, 0)], 10.0)
    body = SlideBody(SlideShape.rectangle(6.0, 2.0), path, kind="rigid", density_kgm3=2000.0, water_level_m=-1.0,
                     water_density_kgm3=1000.0, gravity_mps2=G)
    s = np.linspace(0.0, path.length_m - 6.0, 3000)
    angle = np.array([math.atan2(body.frame(q)[3], body.frame(q)[2]) for q in s])
    assert math.isclose(angle[0], -math.pi / 4, rel_tol=1e-9) and abs(angle[-1]) < 1e-12
    # no jump: the chord turns at a rate of the order of the fillet's curvature 1/R (at most 1.5/R here,
    # while one end is still on the straight and the other on the arc)
    assert np.max(np.abs(np.diff(angle)) / np.diff(s)) < 1.5 / 10.0
    # the base rests on the ground: nowhere above it (no water trapped under it), touching it somewhere, and
    # sinking into it at most by the chord's sagitta over the fillet, L^2 / 8R
    for q in s[::50]:
        xr, zr, tx, tz, nx, nz = body.frame(q)
        u = np.linspace(0.0, 6.0, 61)
        gaps = (zr + u * tz) - path.elevation(xr + u * tx)
        assert gaps.max() < 1e-3 and np.abs(gaps).min() < 1e-3  # 1 mm on a 6 m block (37 sampled points)
        assert gaps.min() > -6.0 ** 2 / (8 * 10.0) / math.cos(math.pi / 4) - 1e-3


def test_soil_slide_bends_to_the_ground_and_keeps_its_mass():
    path = GroundPath([(0, 40), (40, 0), (100, 0), (140, 20)], 15.0)
    shape = SlideShape.polygon([(0, 0), (20, 0), (20, 2), (10, 5), (0, 4)])
    body = SlideBody(shape, path, kind="soil", density_kgm3=1900.0, water_level_m=-10.0, water_density_kgm3=1000.0,
                     gravity_mps2=G, n_slices=60)
    a0 = shape.area_m2
    assert math.isclose(body.mass_kg, 1900.0 * a0) and math.isclose(float(np.sum(body.slice_mass)), body.mass_kg)
    areas = []
    for s in np.linspace(0.0, path.length_m - 20.0, 41):
        # the occupied area follows the material area; layers thicken with the curvature averaged over the
        # slide's thickness (smooth motion), not the local one, which leaves 0.8 % of area change over a bend
        # of radius 3 thicknesses (measured -0.78 % to +0.46 %)
        areas.append(body.area_at(s))
        assert math.isclose(areas[-1], a0, rel_tol=1e-2)
        # every base point lies on the ground, slices share their edges (contact, no gap, no overlap)
        xb, zb = body.place(np.linspace(0, 20, 11), np.zeros(11), s)
        assert np.allclose(zb, path.elevation(xb), atol=1e-6)
        polys = body._slice_polygons(s)
        for (x1, z1), (x2, z2) in zip(polys[:-1], polys[1:]):
            # neighbours share the base point and the side line (the ground normal there)
            assert np.allclose([x1[4], z1[4]], [x2[0], z2[0]], atol=1e-9)
            d1 = np.array([x1[5] - x1[4], z1[5] - z1[4]])
            d2 = np.array([x2[9] - x2[0], z2[9] - z2[0]])
            assert abs(d1[0] * d2[1] - d1[1] * d2[0]) < 1e-9 * np.hypot(*d1) * np.hypot(*d2)
        assert math.isclose(sum(abs(polygon_area(x, z)) for x, z in polys), areas[-1], rel_tol=2e-3)
    assert math.isclose(areas[0], a0, rel_tol=1e-6)  # on the straight slope: exact



@pytest.mark.parametrize("kind", ["rigid", "soil"])
def test_velocity_factors_are_the_central_differences_of_place(kind):
    """Oracle: the three separate placements the factors are defined from.  (The soil slide places all three
    path positions in one call; the numbers must be the same to the bit.)"""
    path = GroundPath([(0, 40), (40, 0), (100, 0), (140, 20)], 15.0)
    shape = SlideShape.polygon([(0, 0), (20, 0), (20, 2), (10, 5), (0, 4)])
    body = SlideBody(shape, path, kind=kind, density_kgm3=1900.0, water_level_m=-10.0, water_density_kgm3=1000.0,
                     gravity_mps2=G, n_slices=60)
    rng = np.random.default_rng(3)
    xi, eta = rng.uniform(0.0, 20.0, 200), rng.uniform(0.0, 4.0, 200)
    for s in (0.0, 31.7, 50.0, path.length_m - 20.0):
        ds = 1e-4 * body.length_m
        (xm, zm), (x0, z0), (xp, zp) = (body.place(xi, eta, q) for q in (s - ds, s, s + ds))
        expected = (x0, z0, (xp - xm) / (2 * ds), (zp - zm) / (2 * ds), (xp - 2 * x0 + xm) / (ds * ds),
                    (zp - 2 * z0 + zm) / (ds * ds))
        for got, want in zip(body.velocity_factors(xi, eta, s), expected):
            np.testing.assert_array_equal(got, want)



def test_compiled_soil_placement_is_the_path_formula():
    """Oracle: the soil placement written with the path's own numpy evaluations (base point, ground normal,
    curvature averaged over the thickness, area-keeping height); the compiled loop must give the same numbers
    to the bit, for arrays, broadcast path positions, scalars and positions beyond both ends of the path."""
    path = GroundPath([(0, 40), (40, 0), (100, 0), (140, 20)], 15.0)
    shape = SlideShape.polygon([(0, 0), (20, 0), (20, 2), (10, 5), (0, 4)])
    body = SlideBody(shape, path, kind="soil", density_kgm3=1900.0, water_level_m=-10.0, water_density_kgm3=1000.0,
                     gravity_mps2=G)

    def reference(xi, eta, s):
        sp = s + xi
        bx, bz = path.point(sp)
        nx, nz = path.normal(sp)
        w = shape.thickness_m
        kap = (path.tangent_angle(sp + 0.5 * w) - path.tangent_angle(sp - 0.5 * w)) / w
        eta_world = 2.0 * eta / (1.0 + np.sqrt(np.maximum(1.0 - 2.0 * kap * eta, 0.0)))
        return bx + eta_world * nx, bz + eta_world * nz

    rng = np.random.default_rng(5)
    xi, eta = rng.uniform(0.0, 20.0, 500), rng.uniform(0.0, 5.0, 500)
    for s in (-30.0, 0.0, 17.3, 44.0, 60.0, 98.5, path.length_m - 5.0, path.length_m + 10.0):
        for got, want in zip(body.place(xi, eta, s), reference(xi, eta, s)):
            np.testing.assert_array_equal(got, want)
    s3 = np.array([10.0, 45.0, 101.0])[:, None]
    for got, want in zip(body.place(xi, eta, s3), reference(xi, eta, s3)):
        assert got.shape == (3, 500)
        np.testing.assert_array_equal(got, want)
    x, z = body.place(20.0, 0.0, 45.0)
    assert np.ndim(x) == 0 and (x, z) == tuple(float(v) for v in reference(np.float64(20.0), 0.0, 45.0))
    # the outline's cached edge points are those of a fresh subdivision
    t = np.linspace(0.0, 1.0, 8, endpoint=False)
    n = shape.xi.size
    oxi = np.concatenate([shape.xi[i] + t * (shape.xi[(i + 1) % n] - shape.xi[i]) for i in range(n)])
    oeta = np.concatenate([shape.eta[i] + t * (shape.eta[(i + 1) % n] - shape.eta[i]) for i in range(n)])
    for _ in range(2):
        for got, want in zip(body.outline(52.0, 8), reference(oxi, oeta, 52.0)):
            np.testing.assert_array_equal(got, want)


# ----------------------------------------------------------------------------- full chain: path -> body -> loads -> motion
@pytest.mark.parametrize("kind", ["rigid", "soil"])
@pytest.mark.parametrize("theta, mu", [(30.0, 0.2), (45.0, 0.0)])
def test_dry_block_on_incline_through_the_geometry(kind, theta, mu):
    path = incline(theta, 400.0)
    body = SlideBody(SlideShape.rectangle(10.0, 2.0), path, kind=kind, density_kgm3=2000.0, water_level_m=-1.0,
                     water_density_kgm3=1000.0, gravity_mps2=G)
    loads = LoadsTable(body, 0.0, 390.0, 0.5)
    dyn = SlideDynamics(loads, mode="empirical", friction_coefficient=mu, drag_coefficient=1.0,
                        added_mass_coefficient=1.0, water_density_kgm3=1000.0, s0_m=5.0)
    t = math.radians(theta)
    a = G * (math.sin(t) - mu * math.cos(t))
    for _ in range(3000):
        dyn.step(1e-3)
    exact = 0.5 * a * dyn.time_s ** 2
    assert abs((dyn.position_m - 5.0) - exact) / exact < 1e-6


def test_block_running_onto_a_flat_bed_stops_after_v2_over_2mu_g():
    path = incline(30.0, 60.0, flat=400.0, radius=5.0)
    body = SlideBody(SlideShape.rectangle(8.0, 2.0), path, kind="rigid", density_kgm3=2000.0, water_level_m=-1.0,
                     water_density_kgm3=1000.0, gravity_mps2=G)
    loads = LoadsTable(body, 0.0, path.length_m - 8.0, 0.05)
    mu = 0.4
    dyn = SlideDynamics(loads, mode="empirical", friction_coefficient=mu, drag_coefficient=1.0,
                        added_mass_coefficient=1.0, water_density_kgm3=1000.0, s0_m=0.0)
    s_flat = path.arc_length_of_x(60.0 * math.cos(math.radians(30.0)) + 5.0)  # beyond the fillet
    v_flat = None
    while dyn.speed_mps > 0.0 or dyn.time_s < 1.0:
        dyn.step(1e-3)
        if v_flat is None and dyn.position_m >= s_flat:
            v_flat, s_at = dyn.speed_mps, dyn.position_m
    assert v_flat is not None and v_flat > 5.0
    assert math.isclose(dyn.position_m - s_at, v_flat ** 2 / (2 * mu * G), rel_tol=2e-3)
    assert dyn.energy_budget_error() < 0.01


@pytest.mark.parametrize("kind", ["rigid", "soil"])
def test_energy_budget_closes_on_a_curved_wet_profile(kind):
    path = GroundPath([(0, 60), (50, 20), (90, 0), (150, 0), (200, 40)], 30.0)
    body = SlideBody(SlideShape.wedge(20.0, 6.0, 0.3), path, kind=kind, density_kgm3=2200.0, water_level_m=30.0,
                     water_density_kgm3=1000.0, gravity_mps2=G)
    loads = LoadsTable(body, 0.0, path.length_m - 20.0, 0.1)
    dyn = SlideDynamics(loads, mode="empirical", friction_coefficient=math.tan(math.radians(12.0)),
                        drag_coefficient=1.5, added_mass_coefficient=0.5, water_density_kgm3=1000.0, s0_m=2.0)
    for _ in range(8000):
        dyn.step(2e-3)
    w = dyn.work()
    assert w["work_buoyancy_J"] < 0.0 and w["work_drag_J"] < 0.0 and w["work_friction_J"] < 0.0
    assert dyn.energy_budget_error() < 0.01
    # gravity's work is the loss of potential energy of the centre of mass (within the table's interpolation)
    drop = body.mass_kg * G * (body.mass_centre_height(2.0) - body.mass_centre_height(dyn.position_m))
    assert math.isclose(w["work_gravity_J"], drop, rel_tol=1e-3)


def test_load_table_fills_where_the_slide_goes_and_interpolates_as_numpy():
    """Oracle: numpy.interp over every column of the fully evaluated table, at grid points, between them, at
    and beyond both ends; the table evaluates only the blocks asked for."""
    path = GroundPath([(0, 60), (50, 20), (90, 0), (150, 0), (200, 40)], 30.0)
    body = SlideBody(SlideShape.wedge(20.0, 6.0, 0.3), path, kind="soil", density_kgm3=2200.0, water_level_m=30.0,
                     water_density_kgm3=1000.0, gravity_mps2=G)
    lazy = LoadsTable(body, 0.0, path.length_m - 20.0, 0.5)
    lazy(3.0)
    assert lazy._filled.sum() == 1  # one block of the table so far
    full = LoadsTable(body, 0.0, path.length_m - 20.0, 0.5).table
    rng = np.random.default_rng(4)
    grid = lazy.s
    queries = np.concatenate([rng.uniform(-3.0, path.length_m, 400), grid[::5], [grid[0], grid[-1], grid[-1] + 2.0]])
    for q in queries:
        got = lazy(float(q))
        for name in LoadsTable.FIELDS:
            assert getattr(got, name) == float(np.interp(q, grid, full[name])), (name, q)
    assert got.mass_kg == body.mass_kg


def test_compiled_base_normals_are_the_path_normals():
    """Oracle: GroundPath.normal (numpy) at s + xi for the soil slide, the base normal of the frame for the
    rigid one, to the last bit (the water's force on the slide is resolved along them every step)."""
    path = GroundPath([(0, 60), (50, 20), (90, 0), (150, 0), (200, 40)], 30.0)
    rng = np.random.default_rng(6)
    xi = rng.uniform(0.0, 20.0, 300)
    for kind in ("soil", "rigid"):
        body = SlideBody(SlideShape.wedge(20.0, 6.0, 0.3), path, kind=kind, density_kgm3=2200.0, water_level_m=30.0,
                         water_density_kgm3=1000.0, gravity_mps2=G)
        nx, nz = np.empty(xi.size), np.empty(xi.size)
        for s in np.concatenate([rng.uniform(-2.0, path.length_m, 200), [0.0, path.length_m - 20.0]]):
            body.base_normals_into(xi, float(s), nx, nz)
            if kind == "soil":
                want = path.normal(s + xi)
            else:
                frame = body.frame(float(s))
                want = (np.full(xi.size, frame[4]), np.full(xi.size, frame[5]))
            np.testing.assert_array_equal(nx, want[0])
            np.testing.assert_array_equal(nz, want[1])
