"""Compiled two-stage integrators: observed order of accuracy on a test ODE, and the documented stage formulas."""
import math

import numba
import numpy as np
import pytest

from landsurge.scenes.schema import SolverConfig
from landsurge.sph import layout as L
from landsurge.sph.integrators import INTEGRATORS, corrector_stage, predictor_stage, save_start_of_step
from landsurge.sph.scheme import Domain, build_scheme

NAMES = sorted(INTEGRATORS)
OMEGA = 2.0 * math.pi * 0.8
K_RHO = 3.0
RHO_REF = 1000.0


def scheme(name, walls="adami", xsph=0.0):
    solver = SolverConfig.model_validate(dict(integrator=dict(name=name), walls=dict(name=walls),
                                              xsph=dict(epsilon=xsph)))
    params, options, _ = build_scheme(solver, dx=0.01, spacing=0.01, rho0=RHO_REF, c0=20.0, gravity=9.81,
                                      water_depth=0.1, domain=Domain(-1.0, -1.0, 1.0, 1.0))
    assert options[L.O_INTEGRATOR] == INTEGRATORS[name].integrator_id
    return params, options


def oscillator_rates(fields, rates, n):
    """Each particle an independent oscillator a = -omega^2 r; relaxation d rho/dt = -k (rho - rho_ref)."""
    rates[:] = 0.0
    rates[L.R_AX, :n] = -OMEGA**2 * fields[L.F_X, :n]
    rates[L.R_AY, :n] = -OMEGA**2 * fields[L.F_Y, :n]
    rates[L.R_DRHO, :n] = -K_RHO * (fields[L.F_RHO, :n] - RHO_REF)


def initial_state():
    x0 = np.array([0.3, -0.2, 0.05, 0.0])
    y0 = np.array([0.1, 0.25, -0.15, 0.2])
    vx0 = np.array([0.0, 0.4, -0.3, 1.0])
    vy0 = np.array([-0.5, 0.1, 0.2, 0.0])
    rho0 = RHO_REF * np.array([1.03, 0.98, 1.01, 1.05])
    return x0, y0, vx0, vy0, rho0


def exact(t):
    x0, y0, vx0, vy0, rho0 = initial_state()
    c, s = math.cos(OMEGA * t), math.sin(OMEGA * t)
    x = x0 * c + vx0 / OMEGA * s
    y = y0 * c + vy0 / OMEGA * s
    vx = -x0 * OMEGA * s + vx0 * c
    vy = -y0 * OMEGA * s + vy0 * c
    rho = RHO_REF + (rho0 - RHO_REF) * math.exp(-K_RHO * t)
    return x, y, vx, vy, rho


def integrate(name, dt, t_end):
    params, options = scheme(name)
    params[L.P_XSPH_EPS] = 0.0
    x0, y0, vx0, vy0, rho0 = initial_state()
    n = x0.size
    fields = np.zeros((L.N_FIELDS, n))
    fields[L.F_X], fields[L.F_Y], fields[L.F_VX], fields[L.F_VY], fields[L.F_RHO] = x0, y0, vx0, vy0, rho0
    fields[L.F_MASS] = 0.1
    kind = np.full(n, L.FLUID, dtype=np.int64)
    body = np.zeros(n, dtype=np.int64)
    rates = np.zeros((L.N_RATES, n))
    steps = int(round(t_end / dt))
    assert abs(steps * dt - t_end) < 1e-12
    for _ in range(steps):
        save_start_of_step(fields, n)
        oscillator_rates(fields, rates, n)
        predictor_stage(fields, kind, body, rates, n, dt, params, options)
        oscillator_rates(fields, rates, n)
        corrector_stage(fields, kind, body, rates, n, dt, params, options)
    return fields


@pytest.fixture
def one_thread():
    """Hundreds of tiny stage calls: run them on one thread (a busy machine makes each parallel launch slow)."""
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


@pytest.mark.parametrize("name", NAMES)
def test_observed_order_of_accuracy(name, one_thread):
    spec = INTEGRATORS[name]
    t_end = 1.0
    ex, ey, evx, evy, erho = exact(t_end)
    errors = {"x": [], "v": [], "rho": []}
    for dt in (0.025, 0.0125, 0.00625):
        f = integrate(name, dt, t_end)
        errors["x"].append(max(np.max(np.abs(f[L.F_X] - ex)), np.max(np.abs(f[L.F_Y] - ey))))
        errors["v"].append(max(np.max(np.abs(f[L.F_VX] - evx)), np.max(np.abs(f[L.F_VY] - evy))))
        errors["rho"].append(np.max(np.abs(f[L.F_RHO] - erho)))
    for var, e in errors.items():
        assert e[0] < 0.05 * (1.0 if var != "rho" else RHO_REF), (name, var, e)  # converging to the solution
        orders = [math.log2(e[0] / e[1]), math.log2(e[1] / e[2])]
        for p in orders:
            assert abs(p - spec.order) < 0.2, f"{name}: observed order of {var} = {orders}, errors {e}"
        print(name, var, ["%.3f" % p for p in orders])


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("walls", ["dynamic", "adami"])
def test_stage_formulas_one_step(name, walls):
    """One step with arbitrary rates against the formulas of the integrators' docstring, including XSPH,
    moving walls (kinematic), fixed walls, dynamic-wall density with its floor rho >= rho0, and inactive tail."""
    rng = np.random.default_rng(11)
    eps = 0.3
    params, options = scheme(name, walls=walls, xsph=eps)
    assert params[L.P_XSPH_EPS] == eps
    n, n_active = 9, 8
    kind = np.array([L.FLUID] * 4 + [L.WALL] * 4 + [L.REMOVED], dtype=np.int64)
    body = np.array([0, 0, 0, 0, 1, 1, 0, 0, 0], dtype=np.int64)
    fields = np.zeros((L.N_FIELDS, n))
    for row in (L.F_X, L.F_Y, L.F_VX, L.F_VY):
        fields[row] = rng.normal(size=n)
    fields[L.F_RHO] = RHO_REF * (1.0 + rng.uniform(-0.02, 0.02, n))
    fields[L.F_RHO, 7] = RHO_REF * 1.0001  # a dynamic wall particle that the floor will catch
    start = fields.copy()
    r1 = rng.normal(size=(L.N_RATES, n))
    r2 = rng.normal(size=(L.N_RATES, n))
    r1[L.R_DRHO] *= 50.0
    r2[L.R_DRHO] *= 50.0
    r1[L.R_DRHO, 7] = r2[L.R_DRHO, 7] = -80.0
    dt = 0.01
    half = 0.5 * dt

    save_start_of_step(fields, n_active)
    for a, b in ((L.F_X0, L.F_X), (L.F_Y0, L.F_Y), (L.F_VX0, L.F_VX), (L.F_VY0, L.F_VY), (L.F_RHO0, L.F_RHO)):
        np.testing.assert_array_equal(fields[a, :n_active], start[b, :n_active])
    predictor_stage(fields, kind, body, r1, n_active, dt, params, options)
    pred = fields.copy()
    fl = slice(0, 4)
    # predictor (same for both): phi^(n+1/2) = phi^n + dt/2 R^n; positions move with v + eps XSPH
    np.testing.assert_allclose(pred[L.F_X, fl], start[L.F_X, fl] + half * (start[L.F_VX, fl] + eps * r1[L.R_XSPH_X, fl]),
                               rtol=1e-14)
    np.testing.assert_allclose(pred[L.F_Y, fl], start[L.F_Y, fl] + half * (start[L.F_VY, fl] + eps * r1[L.R_XSPH_Y, fl]),
                               rtol=1e-14)
    np.testing.assert_allclose(pred[L.F_VX, fl], start[L.F_VX, fl] + half * r1[L.R_AX, fl], rtol=1e-14)
    np.testing.assert_allclose(pred[L.F_VY, fl], start[L.F_VY, fl] + half * r1[L.R_AY, fl], rtol=1e-14)
    np.testing.assert_allclose(pred[L.F_RHO, fl], start[L.F_RHO, fl] + half * r1[L.R_DRHO, fl], rtol=1e-14)
    corrector_stage(fields, kind, body, r2, n_active, dt, params, options)
    end = fields

    vx1 = start[L.F_VX, fl] + dt * r2[L.R_AX, fl]
    vy1 = start[L.F_VY, fl] + dt * r2[L.R_AY, fl]
    np.testing.assert_allclose(end[L.F_VX, fl], vx1, rtol=1e-14)
    np.testing.assert_allclose(end[L.F_VY, fl], vy1, rtol=1e-14)
    if name == "symplectic":
        x1 = pred[L.F_X, fl] + half * (vx1 + eps * r2[L.R_XSPH_X, fl])
        y1 = pred[L.F_Y, fl] + half * (vy1 + eps * r2[L.R_XSPH_Y, fl])
        e = -r2[L.R_DRHO, fl] / pred[L.F_RHO, fl] * dt
        rho1 = start[L.F_RHO, fl] * (2.0 - e) / (2.0 + e)
    else:
        # phi^(n+1) = 2 phi_c^(n+1/2) - phi^n = phi^n + dt R(phi^(n+1/2))
        x1 = start[L.F_X, fl] + dt * (pred[L.F_VX, fl] + eps * r2[L.R_XSPH_X, fl])
        y1 = start[L.F_Y, fl] + dt * (pred[L.F_VY, fl] + eps * r2[L.R_XSPH_Y, fl])
        rho1 = start[L.F_RHO, fl] + dt * r2[L.R_DRHO, fl]
    np.testing.assert_allclose(end[L.F_X, fl], x1, rtol=1e-13)
    np.testing.assert_allclose(end[L.F_Y, fl], y1, rtol=1e-13)
    np.testing.assert_allclose(end[L.F_RHO, fl], rho1, rtol=1e-14)

    # moving walls (body >= 1): advected with their prescribed velocity; fixed walls stay put
    mv = slice(4, 6)
    np.testing.assert_allclose(pred[L.F_X, mv], start[L.F_X, mv] + half * start[L.F_VX, mv], rtol=1e-14)
    np.testing.assert_allclose(end[L.F_X, mv], start[L.F_X, mv] + dt * start[L.F_VX, mv], rtol=1e-14)
    np.testing.assert_allclose(end[L.F_Y, mv], start[L.F_Y, mv] + dt * start[L.F_VY, mv], rtol=1e-14)
    fixed = slice(6, 8)
    np.testing.assert_array_equal(end[L.F_X, fixed], start[L.F_X, fixed])
    np.testing.assert_array_equal(end[L.F_Y, fixed], start[L.F_Y, fixed])
    walls_sl = slice(4, 8)
    np.testing.assert_array_equal(end[L.F_VX, walls_sl], start[L.F_VX, walls_sl])  # prescribed, not integrated
    if walls == "dynamic":
        wrho_pred = np.maximum(start[L.F_RHO, walls_sl] + half * r1[L.R_DRHO, walls_sl], RHO_REF)
        np.testing.assert_allclose(pred[L.F_RHO, walls_sl], wrho_pred, rtol=1e-14)
        if name == "symplectic":
            e = -r2[L.R_DRHO, walls_sl] / wrho_pred * dt
            wrho = start[L.F_RHO, walls_sl] * (2.0 - e) / (2.0 + e)
        else:
            wrho = start[L.F_RHO, walls_sl] + dt * r2[L.R_DRHO, walls_sl]
        np.testing.assert_allclose(end[L.F_RHO, walls_sl], np.maximum(wrho, RHO_REF), rtol=1e-14)
        assert end[L.F_RHO, 7] == RHO_REF  # the floor acted
    else:
        np.testing.assert_array_equal(end[L.F_RHO, walls_sl], start[L.F_RHO, walls_sl])
    # particles beyond n_active are not touched
    np.testing.assert_array_equal(end[:, n_active:], start[:, n_active:])
