"""Compiled rate equations, wall pressure and density filters against the all-pairs numpy reference."""
import itertools

import numpy as np
import pytest

import naive
from landsurge.scenes.schema import SolverConfig
from landsurge.sph import layout as L
from landsurge.sph.cells import build_neighbour_list, sort_by_cell
from landsurge.sph.corrections import reinitialise_density
from landsurge.sph.kernels import KERNELS
from landsurge.sph.rates import adami_wall_pressure, compute_pressure, compute_rates, evaluate
from landsurge.sph.choices import DIFFUSIONS, REINITS, VISCOSITIES, WALLS
from landsurge.sph.scheme import Domain, build_scheme

DX = 0.01
RHO0 = 1000.0
C0 = 20.0
GRAVITY = 9.81
DEPTH = 0.1
DOMAIN = Domain(-0.06, -0.06, 0.25, 0.2)
ROWS = {"drho": L.R_DRHO, "ax": L.R_AX, "ay": L.R_AY, "xsph_x": L.R_XSPH_X, "xsph_y": L.R_XSPH_Y,
        "div_r": L.R_DIV_R, "visc_dt": L.R_VISC_DT, "neighbours": L.R_NEIGHBOURS, "grad_rho_x": L.R_GRAD_RHO_X,
        "grad_rho_y": L.R_GRAD_RHO_Y, "grad_c_x": L.R_GRAD_C_X, "grad_c_y": L.R_GRAD_C_Y}
assert set(ROWS) == set(naive.RATE_NAMES) and len(ROWS) == L.N_RATES


def solver_config(kernel="wendland_c2", viscosity="artificial", walls="adami", diffusion="fourtakas",
                  slip="no_slip", h_over_dx=1.3, gamma=7.0, alpha=0.1, nu=1e-3, delta=0.1, xsph=0.0,
                  clamp=True, reinit="none", fs_reset=False, contact=None, diffusion_walls=False, shifting=0.0):
    return SolverConfig.model_validate(dict(
        kernel=dict(name=kernel, h_over_dx=h_over_dx),
        viscosity=dict(name=viscosity, alpha=alpha, nu_m2s=nu),
        eos=dict(gamma=gamma),
        walls=dict(name=walls, slip=slip, pressure_clamp=clamp, viscosity_factor=0.7, contact_distance_factor=contact),
        density_diffusion=dict(name=diffusion, delta=delta, walls=diffusion_walls),
        density_reinit=dict(name=reinit),
        xsph=dict(epsilon=xsph),
        free_surface=dict(reset_density=fs_reset, threshold=1.5),
        shifting=dict(coefficient=shifting),
    ))


def scheme(solver):
    kw = dict(dx=DX, spacing=DX, rho0=RHO0, c0=C0, gravity=GRAVITY, water_depth=DEPTH)
    params, options, h = build_scheme(solver, domain=DOMAIN, **kw)
    return params, options, h, naive.physics_from_config(solver, **kw)


def make_particles(seed=0, nx=14, ny=9, wall_layers=3, jitter=0.15, n_removed=5):
    """Jittered lattice of fluid above a few layers of wall particles; random v, rho; some REMOVED; one loner."""
    rng = np.random.default_rng(seed)
    fx, fy = np.meshgrid((np.arange(nx) + 0.5) * DX, (np.arange(ny) + 0.5) * DX)
    fx = fx.ravel() + rng.uniform(-jitter, jitter, fx.size) * DX
    fy = fy.ravel() + rng.uniform(-jitter, jitter, fy.size) * DX
    wx, wy = np.meshgrid((np.arange(-3, nx + 3) + 0.5) * DX, -(np.arange(wall_layers) + 0.5) * DX)
    wx, wy = wx.ravel(), wy.ravel()
    # an isolated fluid particle (no neighbours) and removed particles placed inside the fluid
    lone = (np.array([0.22]), np.array([0.17]))
    rx = rng.uniform(0.0, nx * DX, n_removed)
    ry = rng.uniform(0.0, ny * DX, n_removed)
    x = np.concatenate([fx, wx, lone[0], rx])
    y = np.concatenate([fy, wy, lone[1], ry])
    kind = np.concatenate([np.full(fx.size, L.FLUID), np.full(wx.size, L.WALL), [L.FLUID],
                           np.full(n_removed, L.REMOVED)]).astype(np.int64)
    n = x.size
    # shuffle so that the cell sort really permutes
    perm = rng.permutation(n)
    x, y, kind = x[perm], y[perm], kind[perm]
    fields = np.zeros((L.N_FIELDS, n))
    fields[L.F_X] = x
    fields[L.F_Y] = y
    fields[L.F_VX] = rng.normal(0.0, 0.3, n)
    fields[L.F_VY] = rng.normal(0.0, 0.3, n)
    fields[L.F_RHO] = RHO0 * (1.0 + rng.uniform(-0.01, 0.01, n))
    fields[L.F_MASS] = RHO0 * DX * DX * (1.0 + rng.uniform(-0.05, 0.05, n))
    wall = kind == L.WALL
    # moving walls: prescribed velocities and accelerations (Adami eq. 27 uses g - a_w)
    fields[L.F_VX, wall] = rng.normal(0.0, 0.1, wall.sum())
    fields[L.F_VY, wall] = 0.0
    fields[L.F_AXW, wall] = rng.normal(0.0, 2.0, wall.sum())
    fields[L.F_AYW, wall] = rng.normal(0.0, 2.0, wall.sum())
    # the density gradients of a previous evaluation (read by Antuono's diffusion only)
    fields[L.F_GRAD_RHO_X] = rng.normal(0.0, 50.0, n)
    fields[L.F_GRAD_RHO_Y] = rng.normal(0.0, 50.0, n)
    # rows the rate code must not read
    fields[L.F_X0:L.F_RHO0 + 1] = np.nan
    fields[L.F_P] = np.nan
    body = np.where(wall, 1, 0).astype(np.int64)
    return fields, kind, body


def sorted_state(fields, kind, body, params, options):
    n = kind.size
    ncell = options[L.O_NCX] * options[L.O_NCY]
    order = np.empty(n, dtype=np.int64)
    cell_start = np.zeros(ncell, dtype=np.int64)
    cell_end = np.zeros(ncell, dtype=np.int64)
    n_active = sort_by_cell(fields[L.F_X], fields[L.F_Y], kind, params[L.P_XMIN], params[L.P_YMIN],
                            params[L.P_CELL], options[L.O_NCX], options[L.O_NCY], order, cell_start, cell_end)
    fields = np.ascontiguousarray(fields[:, order])
    kind = np.ascontiguousarray(kind[order])
    body = np.ascontiguousarray(body[order])
    assert n_active == np.count_nonzero(kind != L.REMOVED)
    assert np.all(kind[:n_active] != L.REMOVED)
    return fields, kind, body, n_active, cell_start, cell_end


def lists(fields, kind, n_active, cell_start, cell_end, params, options, width=None):
    """The Verlet lists the solver's loops read (every pair within 2h + skin), built from the cells; dry walls
    (F_DRY == 1) list nothing, as in the solver."""
    n = kind.size
    width = width or n
    nbr = np.full((n, width), -1, dtype=np.int32)
    n_fluid = np.zeros(n, dtype=np.int32)
    n_wall = np.zeros(n, dtype=np.int32)
    skip = np.where(fields[L.F_DRY] == 1.0, 1.0, 0.0)
    largest = build_neighbour_list(fields[L.F_X], fields[L.F_Y], kind, skip, n_active,
                                   2.0 * params[L.P_H] + params[L.P_SKIN], params[L.P_XMIN], params[L.P_YMIN],
                                   params[L.P_CELL], options[L.O_NCX], options[L.O_NCY], options[L.O_CELL_REACH],
                                   cell_start, cell_end, nbr, n_fluid, n_wall)
    assert largest <= width
    return nbr, n_fluid, n_wall


def reference(fields, kind, n_active, ph, gradients=None):
    """``gradients``: the F_GRAD_RHO rows as they were before the evaluation (the last evaluation's; read by
    Antuono's diffusion only)."""
    if gradients is None:
        gradients = np.zeros((2, kind.size))
    f = fields[:, :n_active]
    k = kind[:n_active]
    p, rho = naive.pressures(f[L.F_X], f[L.F_Y], f[L.F_RHO], k, f[L.F_AXW], f[L.F_AYW], ph)
    ref = naive.rates_reference(f[L.F_X], f[L.F_Y], f[L.F_VX], f[L.F_VY], rho, f[L.F_MASS], p, k, ph,
                                (gradients[0, :n_active], gradients[1, :n_active]))
    return p, rho, ref


def assert_rates_match(rates, ref, n_active, label=""):
    for name, row in ROWS.items():
        got = rates[row, :n_active]
        want = ref[name]
        if name == "neighbours":
            np.testing.assert_array_equal(got, want, err_msg=f"{label} {name}")
            continue
        scale = np.max(np.abs(want)) if want.size else 0.0
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * scale + 1e-300,
                                   err_msg=f"{label} rate row {name}")


def run_case(solver, seed=0, **particle_kw):
    params, options, h, ph = scheme(solver)
    fields, kind, body = make_particles(seed, **particle_kw)
    fields, kind, body, n_active, cs, ce = sorted_state(fields, kind, body, params, options)
    gradients = fields[L.F_GRAD_RHO_X:L.F_GRAD_RHO_Y + 1].copy()
    rates = np.full((L.N_RATES, kind.size), np.nan)
    pack = np.zeros((kind.size, L.N_PACK))
    nb = lists(fields, kind, n_active, cs, ce, params, options)
    evaluate(fields, kind, n_active, *nb, params, options, rates, pack)
    p, rho, ref = reference(fields, kind, n_active, ph, gradients)
    if options[L.O_DIFFUSION] == L.DIFF_ANTUONO:  # the gradients are kept for the next evaluation
        np.testing.assert_array_equal(fields[L.F_GRAD_RHO_X:L.F_GRAD_RHO_Y + 1, :n_active],
                                      rates[L.R_GRAD_RHO_X:L.R_GRAD_RHO_Y + 1, :n_active])
    return fields, kind, n_active, rates, p, rho, ref


COMBOS = list(itertools.product(sorted(KERNELS), sorted(VISCOSITIES), sorted(WALLS), sorted(DIFFUSIONS),
                                ["free_slip", "no_slip"]))


@pytest.mark.parametrize("kernel,viscosity,walls,diffusion,slip", COMBOS)
def test_rates_match_reference(kernel, viscosity, walls, diffusion, slip):
    solver = solver_config(kernel, viscosity, walls, diffusion, slip)
    fields, kind, n_active, rates, p, rho, ref = run_case(solver, seed=COMBOS.index(
        (kernel, viscosity, walls, diffusion, slip)) % 4)
    label = f"{kernel}/{viscosity}/{walls}/{diffusion}/{slip}"
    # pressures (Tait; Adami walls extrapolated) and the wall densities they imply
    np.testing.assert_allclose(fields[L.F_P, :n_active], p, rtol=1e-11, atol=1e-11 * np.max(np.abs(p)),
                               err_msg=label + " pressure")
    np.testing.assert_allclose(fields[L.F_RHO, :n_active], rho, rtol=1e-12, err_msg=label + " density")
    assert_rates_match(rates, ref, n_active, label)
    # the set really exercises the terms: walls have fluid neighbours, fluid feels the walls
    wall = kind[:n_active] == L.WALL
    assert np.any(np.abs(ref["ay"][wall]) > 0.0)
    assert ref["neighbours"].max() >= 8


@pytest.mark.parametrize("kernel", sorted(KERNELS))
@pytest.mark.parametrize("walls", sorted(WALLS))
@pytest.mark.parametrize("variant", ["xsph", "no_clamp_gamma", "wide_h", "contact", "wall_diffusion_antuono",
                                     "wall_diffusion_molteni", "shifting_antuono", "shifting_fourtakas"])
def test_rates_other_options(kernel, walls, variant):
    if variant.startswith("shifting"):  # the concentration gradient; the SIMD loop's full and lean variants
        solver = solver_config(kernel, "artificial", walls, variant.split("_")[-1], "no_slip", shifting=2.0)
    elif variant.startswith("wall_diffusion"):
        solver = solver_config(kernel, "artificial", walls, variant.split("_")[-1], "no_slip", diffusion_walls=True)
    elif variant == "contact":  # the contact repulsion of dummy and dynamic walls (valley scenes), r_c = dx
        solver = solver_config(kernel, "artificial", walls, "antuono", "no_slip", contact=1.0)
    elif variant == "xsph":
        solver = solver_config(kernel, "laminar+artificial", walls, "molteni", "no_slip", xsph=0.5)
    elif variant == "no_clamp_gamma":
        solver = solver_config(kernel, "artificial", walls, "fourtakas", "free_slip", gamma=1.5, clamp=False)
    else:
        solver = solver_config(kernel, "laminar", walls, "fourtakas", "no_slip", h_over_dx=2.0, xsph=0.3)
    params, options, _, _ = scheme(solver)
    assert options[L.O_XSPH] == int(variant in ("xsph", "wide_h"))
    assert options[L.O_WALL_CONTACT] == int(variant == "contact" and walls != "lennard_jones")
    fields, kind, n_active, rates, p, rho, ref = run_case(solver, seed=5)
    label = f"{kernel}/{walls}/{variant}"
    np.testing.assert_allclose(fields[L.F_P, :n_active], p, rtol=1e-11, atol=1e-11 * np.max(np.abs(p)),
                               err_msg=label + " pressure")
    assert_rates_match(rates, ref, n_active, label)
    if variant in ("xsph", "wide_h"):
        assert np.max(np.abs(ref["xsph_x"])) > 0.0
    if options[L.O_WALL_CONTACT]:  # some fluid particle is within the contact distance of a wall
        x, y = fields[L.F_X, :n_active], fields[L.F_Y, :n_active]
        f, w = kind[:n_active] == L.FLUID, kind[:n_active] == L.WALL
        d = np.hypot(x[f][:, None] - x[w][None, :], y[f][:, None] - y[w][None, :])
        assert np.any(d < params[L.P_CONTACT_R0])
    if variant == "no_clamp_gamma" and walls == "adami":
        assert np.any(p[kind[:n_active] == L.WALL] < 0.0)  # the clamp-off branch is exercised
    if variant.startswith("shifting"):  # a jittered lattice has a concentration gradient, walls none
        fluid = kind[:n_active] == L.FLUID
        size = np.abs(ref["grad_c_x"]) + np.abs(ref["grad_c_y"])
        full = fluid & (ref["div_r"] >= solver.shifting.full_divergence)  # the whole gradient
        surface = fluid & (ref["div_r"] < solver.free_surface.threshold)  # none
        assert full.sum() >= 10 and surface.sum() >= 10
        assert np.all(size[full] > 0.0) and np.all(size[surface] == 0.0)
        assert np.all(rates[L.R_GRAD_C_X, :n_active][~fluid] == 0.0)
    if variant.startswith("wall_diffusion"):  # the fluid-wall term is on, and changes the fluid's density rates
        assert options[L.O_DIFFUSION_WALLS] == int(walls == "adami")
        off = run_case(solver.model_copy(update={"density_diffusion": solver.density_diffusion.model_copy(
            update={"walls": False})}), seed=5)[3]
        fluid = kind[:n_active] == L.FLUID
        changed = np.any(off[L.R_DRHO, :n_active][fluid] != rates[L.R_DRHO, :n_active][fluid])
        assert changed == (walls == "adami")


@pytest.mark.parametrize("clamp", [True, False])
def test_adami_wall_pressure_separately(clamp):
    """adami_wall_pressure alone, on top of compute_pressure, against eq. 27."""
    solver = solver_config("cubic_spline", walls="adami", clamp=clamp)
    params, options, h, ph = scheme(solver)
    fields, kind, body = make_particles(3)
    fields, kind, body, n_active, cs, ce = sorted_state(fields, kind, body, params, options)
    compute_pressure(fields, kind, n_active, params)
    f = fields[:, :n_active]
    np.testing.assert_allclose(f[L.F_P], naive.tait_pressure(f[L.F_RHO], ph), rtol=1e-11,
                               atol=1e-11 * ph.b_coeff)
    p_tait = f[L.F_P].copy()
    rho_before = f[L.F_RHO].copy()
    nb = lists(fields, kind, n_active, cs, ce, params, options)
    adami_wall_pressure(fields, kind, n_active, *nb[:2], params, options)
    k = kind[:n_active]
    p, rho = naive.adami_wall_state(f[L.F_X], f[L.F_Y], rho_before, p_tait, k, f[L.F_AXW], f[L.F_AYW], ph)
    np.testing.assert_allclose(fields[L.F_P, :n_active], p, rtol=1e-11, atol=1e-11 * np.max(np.abs(p)))
    np.testing.assert_allclose(fields[L.F_RHO, :n_active], rho, rtol=1e-12)
    fluid = k == L.FLUID
    np.testing.assert_array_equal(fields[L.F_P, :n_active][fluid], p_tait[fluid])  # fluid untouched
    wall = k == L.WALL
    assert np.any(p[wall] == 0.0) and np.any(p[wall] > 0.0)  # deep walls have no fluid neighbour
    # compute_rates alone on the same state
    rates = np.full((L.N_RATES, kind.size), np.nan)
    pack = np.zeros((kind.size, L.N_PACK))
    nb = lists(fields, kind, n_active, cs, ce, params, options)
    compute_rates(fields, kind, n_active, *nb, params, options, rates, pack)
    ref = naive.rates_reference(f[L.F_X], f[L.F_Y], f[L.F_VX], f[L.F_VY], rho, f[L.F_MASS], p, k, ph)
    assert_rates_match(rates, ref, n_active, f"adami clamp={clamp}")


def test_hydrostatic_column_physics():
    """A sanity oracle independent of the reference: a fluid at rest with the hydrostatic Fourtakas correction
    has (almost) no density diffusion, and interior particles see div r ~ 2 (2D)."""
    solver = solver_config("wendland_c2", "artificial", "adami", "fourtakas", "no_slip")
    params, options, h, ph = scheme(solver)
    fields, kind, body = make_particles(1, jitter=0.0, n_removed=0)
    fluid = kind == L.FLUID
    y = fields[L.F_Y]
    fields[L.F_VX] = 0.0
    fields[L.F_VY] = 0.0
    # hydrostatic density from p = rho0 g (H - y) (first order: rho = rho0 + p / c0^2)
    top = 9 * DX
    fields[L.F_RHO, fluid] = RHO0 + RHO0 * GRAVITY * (top - y[fluid]) / C0**2
    fields[L.F_RHO, ~fluid] = RHO0
    fields[L.F_MASS] = fields[L.F_RHO] * DX * DX  # particle volumes dx^2
    fields, kind, body, n_active, cs, ce = sorted_state(fields, kind, body, params, options)
    rates = np.zeros((L.N_RATES, kind.size))
    pack = np.zeros((kind.size, L.N_PACK))
    nb = lists(fields, kind, n_active, cs, ce, params, options)
    evaluate(fields, kind, n_active, *nb, params, options, rates, pack)
    k = kind[:n_active]
    x, y = fields[L.F_X, :n_active], fields[L.F_Y, :n_active]
    interior = (k == L.FLUID) & (x > 3 * h) & (x < 14 * DX - 3 * h) & (y > 3 * h) & (y < top - 3 * h)
    assert interior.sum() >= 4
    # full-support particles on a square lattice: the lattice sum of -V_j r_ij . grad W_ij, which tends to 2
    i, j = np.meshgrid(np.arange(-5, 6), np.arange(-5, 6))
    r = np.hypot(i, j).ravel() * DX
    r = r[r > 0]
    lattice_sum = np.sum(-DX * DX * naive.kernel_f(r, h, "wendland_c2") * r * r)
    assert abs(lattice_sum - 2.0) < 0.06
    np.testing.assert_allclose(rates[L.R_DIV_R, :n_active][interior], lattice_sum, rtol=1e-6)
    surface = (k == L.FLUID) & (y > top - 0.6 * DX)
    assert np.all(rates[L.R_DIV_R, :n_active][surface] < 1.5)  # free-surface detection (Lee et al. 2008)
    # no motion: continuity is zero; the linear hydrostatic profile is removed by Fourtakas' term
    assert np.max(np.abs(rates[L.R_DRHO, :n_active][interior])) < 1e-9 * RHO0


@pytest.mark.parametrize("kernel", sorted(KERNELS))
def test_antuono_diffusion_vanishes_for_a_linear_density_also_at_the_surface(kernel):
    """Oracle: the renormalized density gradient of a linear density field on a jittered lattice is exact at every
    particle with neighbours, also where the free surface and the wall cut the kernel, so from the second
    evaluation on (the first finds the gradients) the diffusion vanishes everywhere; Molteni & Colagrossi's term
    does not vanish there (nor, on the jittered lattice, inside)."""
    out = {}
    for diffusion in ("antuono", "molteni"):
        solver = solver_config(kernel, "artificial", "adami", diffusion, "free_slip")
        params, options, h, ph = scheme(solver)
        fields, kind, body = make_particles(4, jitter=0.15, n_removed=0)
        fields[L.F_VX] = 0.0
        fields[L.F_VY] = 0.0
        fluid = kind == L.FLUID
        fields[L.F_RHO, fluid] = RHO0 * (1.0 + 0.004 * fields[L.F_X, fluid] / DX - 0.003 * fields[L.F_Y, fluid] / DX)
        fields, kind, body, n_active, cs, ce = sorted_state(fields, kind, body, params, options)
        rates = np.zeros((L.N_RATES, kind.size))
        pack = np.zeros((kind.size, L.N_PACK))
        nb = lists(fields, kind, n_active, cs, ce, params, options)
        evaluate(fields, kind, n_active, *nb, params, options, rates, pack)
        evaluate(fields, kind, n_active, *nb, params, options, rates, pack)
        k = kind[:n_active]
        fl = (k == L.FLUID) & (rates[L.R_NEIGHBOURS, :n_active] >= 3)
        if diffusion == "antuono":
            np.testing.assert_allclose(fields[L.F_GRAD_RHO_X, :n_active][fl], 0.004 * RHO0 / DX, rtol=1e-9)
            np.testing.assert_allclose(fields[L.F_GRAD_RHO_Y, :n_active][fl], -0.003 * RHO0 / DX, rtol=1e-9)
        out[diffusion] = (rates[L.R_DRHO, :n_active][k == L.FLUID], rates[L.R_DIV_R, :n_active][k == L.FLUID])
    mc, div_r = out["molteni"]
    antuono = out["antuono"][0]
    surface = div_r < 1.5
    assert surface.sum() >= 10
    scale = np.max(np.abs(mc[surface]))
    assert scale > 1e-2 * RHO0  # the plain term diffuses the linear field at the surface
    np.testing.assert_allclose(antuono, 0.0, atol=1e-9 * scale)


@pytest.mark.parametrize("kernel", sorted(KERNELS))
@pytest.mark.parametrize("method", sorted(REINITS))
@pytest.mark.parametrize("fs_reset", [False, True])
def test_density_filters_match_reference(kernel, method, fs_reset):
    solver = solver_config(kernel, walls="dynamic", reinit=method, fs_reset=fs_reset)
    params, options, h, ph = scheme(solver)
    assert options[L.O_REINIT] == REINITS[method].option_id
    fields, kind, body = make_particles(2)
    fields, kind, body, n_active, cs, ce = sorted_state(fields, kind, body, params, options)
    rates = np.zeros((L.N_RATES, kind.size))
    pack = np.zeros((kind.size, L.N_PACK))
    nb = lists(fields, kind, n_active, cs, ce, params, options)
    evaluate(fields, kind, n_active, *nb, params, options, rates, pack)
    f = fields[:, :n_active]
    k = kind[:n_active]
    rho_before = f[L.F_RHO].copy()
    want = naive.reinit_reference(f[L.F_X], f[L.F_Y], rho_before, f[L.F_MASS], k, rates[L.R_DIV_R, :n_active], ph)
    work = np.zeros(kind.size)
    reinitialise_density(fields, kind, n_active, *nb[:2], params, options, rates, work)
    np.testing.assert_allclose(fields[L.F_RHO, :n_active], want, rtol=1e-11)
    np.testing.assert_array_equal(fields[L.F_RHO, :n_active][k != L.FLUID], rho_before[k != L.FLUID])
    if method != "none":
        assert np.max(np.abs(want - rho_before)) > 1e-3  # the filter changed something
    if fs_reset and method != "none":
        surface = (k == L.FLUID) & (rates[L.R_DIV_R, :n_active] < 1.5)
        assert surface.any() and np.all(fields[L.F_RHO, :n_active][surface] == RHO0)


def test_filters_reproduce_uniform_and_linear_density():
    """Shepard keeps a uniform density exactly; MLS (first order) reproduces a linear density field,
    including at the free surface, where Shepard does not."""
    for method in ("shepard", "mls"):
        solver = solver_config("wendland_c2", walls="dynamic", reinit=method)
        params, options, h, ph = scheme(solver)
        fields, kind, body = make_particles(4, n_removed=0)
        x, y = fields[L.F_X], fields[L.F_Y]
        # volumes fixed, density linear in y: m = rho V
        rho_lin = RHO0 * (1.0 + 0.02 * (y - 0.05) / 0.1 + 0.01 * x / 0.1)
        fields[L.F_RHO] = rho_lin
        fields[L.F_MASS] = rho_lin * DX * DX
        fields, kind, body, n_active, cs, ce = sorted_state(fields, kind, body, params, options)
        rates = np.zeros((L.N_RATES, kind.size))
        target = fields[L.F_RHO].copy()
        nb = lists(fields, kind, n_active, cs, ce, params, options)
        reinitialise_density(fields, kind, n_active, *nb[:2], params, options, rates, np.zeros(kind.size))
        k = kind[:n_active]
        has_neigh = (k == L.FLUID)
        err = np.abs(fields[L.F_RHO, :n_active] - target[:n_active])[has_neigh]
        if method == "mls":
            assert err.max() < 1e-9 * RHO0
        else:
            assert err.max() > 1e-4 * RHO0  # Shepard is only zeroth order
    # uniform density: Shepard exact
    solver = solver_config("quadratic", walls="dynamic", reinit="shepard")
    params, options, h, ph = scheme(solver)
    fields, kind, body = make_particles(4)
    fields[L.F_RHO] = RHO0
    fields, kind, body, n_active, cs, ce = sorted_state(fields, kind, body, params, options)
    nb = lists(fields, kind, n_active, cs, ce, params, options)
    reinitialise_density(fields, kind, n_active, *nb[:2], params, options, np.zeros((L.N_RATES, kind.size)),
                         np.zeros(kind.size))
    np.testing.assert_allclose(fields[L.F_RHO, :n_active], RHO0, rtol=1e-13)


def test_build_scheme_maps_names_and_constants():
    solver = solver_config("cubic_spline", "laminar+artificial", "lennard_jones", "molteni", "free_slip",
                           h_over_dx=1.5, gamma=7.0, xsph=0.25)
    params, options, h, ph = scheme(solver)
    assert h == pytest.approx(1.5 * DX)
    assert options[L.O_KERNEL] == KERNELS["cubic_spline"].kernel_id
    assert options[L.O_VISCOSITY] == L.VISC_LAMINAR_ARTIFICIAL
    assert options[L.O_WALL] == L.WALL_LENNARD_JONES
    assert options[L.O_DIFFUSION] == L.DIFF_MOLTENI
    assert options[L.O_WALL_NO_SLIP] == 0 and options[L.O_XSPH] == 1
    assert params[L.P_KERNEL_NORM] == pytest.approx(10.0 / (7.0 * np.pi) / h**2)
    assert params[L.P_B] == pytest.approx(ph.b_coeff)
    assert params[L.P_LJ_D] == pytest.approx(ph.lj_d)
    assert params[L.P_ETA2] == pytest.approx(0.01 * h * h)
    assert params[L.P_CELL] * options[L.O_CELL_REACH] >= 2.0 * h  # the scanned cells cover the support
    assert options[L.O_NCX] * params[L.P_CELL] >= DOMAIN.xmax - DOMAIN.xmin
    assert options[L.O_NCY] * params[L.P_CELL] >= DOMAIN.ymax - DOMAIN.ymin


@pytest.mark.parametrize("walls", ["adami", "dynamic"])
def test_dry_wall_skip_changes_nothing(walls):
    """Wall particles with no fluid in their neighbour cells are marked dry and their sums skipped
    (mark_dry_walls): the rates and wall pressures still equal the all-pairs reference, and no dry wall
    particle has a fluid particle within the kernel support (brute force)."""
    from landsurge.sph.cells import sort_by_cell_into
    from landsurge.sph.rates import mark_dry_walls

    params, options, h, ph = scheme(solver_config(walls=walls))
    fields, kind, body = make_particles(3)
    # a dry wall block, far from the water, and its copy in the arrays
    gx, gy = np.meshgrid(np.arange(0.0, 0.06, DX), np.arange(0.15, 0.195, DX))
    extra = gx.size
    add = np.zeros((L.N_FIELDS, extra))
    add[L.F_X], add[L.F_Y] = gx.ravel(), gy.ravel()
    add[L.F_RHO], add[L.F_MASS] = RHO0, RHO0 * DX * DX
    add[L.F_X0:L.F_RHO0 + 1] = np.nan
    add[L.F_P] = np.nan
    fields = np.concatenate([fields, add], axis=1)
    kind = np.concatenate([kind, np.full(extra, L.WALL)]).astype(np.int64)
    n = kind.size
    ncell = options[L.O_NCX] * options[L.O_NCY]
    order, cs, ce = np.empty(n, np.int64), np.zeros(ncell, np.int64), np.zeros(ncell, np.int64)
    cell_index, cell_fluid = np.empty(n, np.int64), np.zeros(ncell, np.int64)
    n_active = sort_by_cell_into(fields[L.F_X], fields[L.F_Y], kind, params[L.P_XMIN], params[L.P_YMIN],
                                 params[L.P_CELL], options[L.O_NCX], options[L.O_NCY], order, cs, ce, cell_index,
                                 cell_fluid)
    fields = np.ascontiguousarray(fields[:, order])
    kind = np.ascontiguousarray(kind[order])
    assert cell_fluid.sum() == np.count_nonzero(kind[:n_active] == L.FLUID)
    body = np.concatenate([body, np.ones(extra, dtype=np.int64)])[order]  # moving walls: their sums are kept
    dry = mark_dry_walls(fields, kind, body, n_active, cell_fluid, params, options)
    is_dry = fields[L.F_DRY, :n_active] != 0.0
    assert dry == is_dry.sum() >= extra // 2
    assert np.all(kind[:n_active][is_dry] == L.WALL)
    assert not np.any(fields[L.F_DRY, :n_active] == 2.0)  # no fixed walls in this set
    fl = kind[:n_active] == L.FLUID
    fx, fy = fields[L.F_X, :n_active][fl], fields[L.F_Y, :n_active][fl]
    for i in np.flatnonzero(is_dry):
        r2 = (fields[L.F_X, i] - fx) ** 2 + (fields[L.F_Y, i] - fy) ** 2
        assert r2.min() >= (2.0 * h) ** 2
    rates = np.full((L.N_RATES, n), np.nan)
    pack = np.zeros((n, L.N_PACK))
    nb = lists(fields, kind, n_active, cs, ce, params, options)
    evaluate(fields, kind, n_active, *nb, params, options, rates, pack)
    p, rho, ref = reference(fields, kind, n_active, ph)
    assert_rates_match(rates, ref, n_active, f"dry skip {walls}")
    if walls == "adami":
        np.testing.assert_allclose(fields[L.F_P, :n_active], p, rtol=1e-9, atol=1e-6)


def test_fixed_wall_force_sums_skipped_without_changing_the_fluid():
    """Wet fixed-wall particles (body 0, not dynamic) are marked 2: their pressure is still extrapolated, their own
    rate sums (a force nobody reads) are skipped, and every fluid rate still equals the all-pairs reference."""
    from landsurge.sph.cells import sort_by_cell_into
    from landsurge.sph.rates import mark_dry_walls

    params, options, h, ph = scheme(solver_config(walls="adami"))
    fields, kind, body = make_particles(5)
    n = kind.size
    ncell = options[L.O_NCX] * options[L.O_NCY]
    order, cs, ce = np.empty(n, np.int64), np.zeros(ncell, np.int64), np.zeros(ncell, np.int64)
    n_active = sort_by_cell_into(fields[L.F_X], fields[L.F_Y], kind, params[L.P_XMIN], params[L.P_YMIN],
                                 params[L.P_CELL], options[L.O_NCX], options[L.O_NCY], order, cs, ce,
                                 np.empty(n, np.int64), np.zeros(ncell, np.int64))
    fields = np.ascontiguousarray(fields[:, order])
    kind = np.ascontiguousarray(kind[order])
    fixed = np.zeros(n, dtype=np.int64)          # every wall particle belongs to the fixed walls
    cell_fluid = np.zeros(ncell, np.int64)
    for i in range(n_active):
        if kind[i] == L.FLUID:
            c = int((fields[L.F_Y, i] - params[L.P_YMIN]) // params[L.P_CELL]) * options[L.O_NCX] + \
                int((fields[L.F_X, i] - params[L.P_XMIN]) // params[L.P_CELL])
            cell_fluid[c] += 1
    mark_dry_walls(fields, kind, fixed, n_active, cell_fluid, params, options)
    wall = kind[:n_active] == L.WALL
    assert np.all(fields[L.F_DRY, :n_active][wall] > 0.0) and np.any(fields[L.F_DRY, :n_active] == 2.0)
    rates = np.full((L.N_RATES, n), np.nan)
    pack = np.zeros((n, L.N_PACK))
    nb = lists(fields, kind, n_active, cs, ce, params, options)
    evaluate(fields, kind, n_active, *nb, params, options, rates, pack)
    p, rho, ref = reference(fields, kind, n_active, ph)
    fl = kind[:n_active] == L.FLUID
    for name, row in ROWS.items():
        want = ref[name][fl]
        scale = np.max(np.abs(want)) if want.size else 0.0
        np.testing.assert_allclose(rates[row, :n_active][fl], want, rtol=1e-9, atol=1e-9 * scale + 1e-300,
                                   err_msg=name)
    np.testing.assert_allclose(fields[L.F_P, :n_active], p, rtol=1e-9, atol=1e-6)
    assert np.all(rates[L.R_AX, :n_active][wall] == 0.0)
