"""Analytic checks of the 1-DOF landslide equation of motion and the prescribed-motion reader.

Closed forms: block on an incline with Coulomb friction (constant acceleration); block stopping on a
flat bed (v0^2 / (2 mu g)); submerged block with drag and added mass, s(t) = s0 ln cosh(t / t0)
(Watts 1998 eqs. 1-5; Grilli & Watts 2005 eq. 2-4).
"""
import math

import numpy as np
import pytest

from landsurge.landslide.dynamics import SlideDynamics, SlideLoads
from landsurge.landslide.prescribed import PrescribedDynamics, PrescribedMotion

G = 9.81
RHO_W = 1000.0


# ---------------------------------------------------------------- closed-form geometry
def incline_loads(mass_kg, theta_rad, *, submerged=False, density_kgm3=2000.0, frontal_height_m=0.5):
    """Rigid block on a straight incline, dry or fully submerged (same loads at every s)."""
    volume = mass_kg / density_kgm3 if submerged else 0.0
    loads = SlideLoads(
        mass_kg=mass_kg,
        gravity_along_N=mass_kg * G * math.sin(theta_rad),
        gravity_normal_N=mass_kg * G * math.cos(theta_rad),
        mass_curvature_kg_per_m=0.0,
        submerged_area_m2=volume,
        buoyancy_along_N=RHO_W * G * volume * math.sin(theta_rad),
        buoyancy_normal_N=RHO_W * G * volume * math.cos(theta_rad),
        frontal_height_m=frontal_height_m if submerged else 0.0,
    )
    return lambda s: loads


def kink_loads(mass_kg, length_m, theta0_rad, s_kink_m, transition_m):
    """Dry block of uniform mass per length, centred at s, on an incline that turns into a flat bed:
    the angle falls linearly from theta0 to 0 over [s_kink - w/2, s_kink + w/2]. Integrals are exact."""
    x1, x2 = s_kink_m - 0.5 * transition_m, s_kink_m + 0.5 * transition_m
    rate = theta0_rad / transition_m  # -d(theta)/dx = path curvature in the transition (concave up)

    def theta(x):
        return theta0_rad if x <= x1 else (0.0 if x >= x2 else rate * (x2 - x))

    def integrals(lo, hi):
        sin_int = cos_int = 0.0
        a, b = lo, min(hi, x1)
        if b > a:
            sin_int += math.sin(theta0_rad) * (b - a)
            cos_int += math.cos(theta0_rad) * (b - a)
        a, b = max(lo, x1), min(hi, x2)
        if b > a:
            sin_int += (math.cos(theta(b)) - math.cos(theta(a))) / rate
            cos_int += (math.sin(theta(a)) - math.sin(theta(b))) / rate
        a, b = max(lo, x2), hi
        if b > a:
            cos_int += b - a
        return sin_int, cos_int

    def loads(s):
        lo, hi = s - 0.5 * length_m, s + 0.5 * length_m
        sin_int, cos_int = integrals(lo, hi)
        per_m = mass_kg / length_m
        return SlideLoads(mass_kg, per_m * G * sin_int, per_m * G * cos_int, per_m * (theta(lo) - theta(hi)),
                          0.0, 0.0, 0.0, 0.0)

    return loads


def make(loads_at, *, mode="empirical", mu=0.0, cd=0.0, cm=0.0, **kw):
    return SlideDynamics(loads_at, mode=mode, friction_coefficient=mu, drag_coefficient=cd,
                         added_mass_coefficient=cm, water_density_kgm3=RHO_W, **kw)


def run_until_stopped(slide, dt, t_max):
    while slide.time_s < t_max:
        slide.step(dt)
        if slide.is_static:
            return
    raise AssertionError(f"slide still moving at t = {slide.time_s} s (v = {slide.speed_mps})")


# ---------------------------------------------------------------- 1-3: Coulomb friction
@pytest.mark.parametrize("theta_deg, mu", [(30.0, 0.2), (45.0, 0.5), (15.0, 0.0), (60.0, 1.0)])
def test_dry_incline_constant_acceleration(theta_deg, mu):
    th = math.radians(theta_deg)
    slide = make(incline_loads(1000.0, th), mu=mu, s0_m=2.0)
    a_exact = G * (math.sin(th) - mu * math.cos(th))
    worst = 0.0
    for _ in range(3000):
        slide.step(1e-3)
        exact = 0.5 * a_exact * slide.time_s ** 2
        worst = max(worst, abs(slide.position_m - 2.0 - exact) / exact)
    assert worst < 1e-6  # measured 1.2e-10: midpoint rule exact for constant a; round-off of s0 + tiny s
    assert slide.acceleration_mps2 == pytest.approx(a_exact, rel=1e-12)
    assert slide.speed_mps == pytest.approx(a_exact * 3.0, rel=1e-9)


def test_no_motion_when_tan_theta_below_mu():
    th = math.radians(20.0)  # tan = 0.364 < 0.5
    slide = make(incline_loads(500.0, th), mu=0.5, s0_m=1.25)
    for _ in range(2000):
        slide.step(1e-3)
        assert slide.position_m == 1.25 and slide.speed_mps == 0.0
    f = slide.forces()
    assert slide.is_static and slide.record()["is_static"] == 1
    assert f["friction_N"] == pytest.approx(-500.0 * G * math.sin(th), rel=1e-12)
    assert f["net_N"] == 0.0 and slide.energy_budget_error() == 0.0


@pytest.mark.parametrize("v0", [5.0, -3.0])
def test_flat_bed_stopping_distance(v0):
    mu = 0.3
    slide = make(incline_loads(800.0, 0.0), mu=mu, s0_m=1.0, v0_mps=v0)
    run_until_stopped(slide, 1e-3, 5.0)
    travel = slide.position_m - 1.0
    exact = math.copysign(v0 ** 2 / (2 * mu * G), v0)
    assert abs(travel - exact) / abs(exact) < 1e-9  # measured 3.7e-14 and 1.8e-14
    stopped_at = slide.position_m
    for _ in range(500):
        slide.step(1e-3)
    assert slide.position_m == stopped_at and slide.speed_mps == 0.0
    assert slide.energy_budget_error() < 1e-12


def test_incline_onto_flat_bed():
    mu, length, s_kink, width = 0.2, 1.0, 6.0, 0.5
    loads = kink_loads(1000.0, length, math.radians(20.0), s_kink, width)
    slide = make(loads, mu=mu, s0_m=0.5)
    s_full = s_kink + 0.5 * width + 0.5 * length  # rear edge past the transition
    while slide.position_m < s_full:
        slide.step(1e-3)
        assert slide.time_s < 10.0
    s_f, v_f = slide.position_m, slide.speed_mps
    run_until_stopped(slide, 1e-3, 20.0)
    exact = v_f ** 2 / (2 * mu * G)
    assert v_f > 1.0
    assert abs(slide.position_m - s_f - exact) / exact < 1e-6  # measured 6.6e-14
    assert slide.energy_budget_error() < 1e-3


def test_thrown_upslope_stops_then_slides_back():
    th, mu, v0 = math.radians(30.0), 0.3, -4.0  # tan 30 = 0.577 > mu: cannot stay up there
    slide = make(incline_loads(100.0, th), mu=mu, v0_mps=v0)
    a_up = G * (math.sin(th) + mu * math.cos(th))
    a_down = G * (math.sin(th) - mu * math.cos(th))
    t_stop = -v0 / a_up
    for _ in range(2000):
        slide.step(1e-3)
        t = slide.time_s
        if t <= t_stop:
            exact = v0 * t + 0.5 * a_up * t ** 2
        else:
            exact = -v0 ** 2 / (2 * a_up) + 0.5 * a_down * (t - t_stop) ** 2
        assert slide.position_m == pytest.approx(exact, rel=1e-9, abs=1e-12)
    assert slide.speed_mps > 0.0 and slide.energy_budget_error() < 1e-9


# ---------------------------------------------------------------- 4: submerged block (Watts 1998)
@pytest.mark.parametrize("gamma, cm, cd", [(1.5, 0.5, 1.0), (2.0, 1.0, 2.0), (2.7, 0.5, 2.0)])
def test_submerged_block_ln_cosh(gamma, cm, cd):
    th, volume, front = math.radians(20.0), 1.0, 0.5
    mass = gamma * RHO_W * volume
    slide = make(incline_loads(mass, th, submerged=True, density_kgm3=gamma * RHO_W, frontal_height_m=front),
                 cd=cd, cm=cm)
    # M_eff a = (rho_s - rho_w) g V sin th - 0.5 C_d rho_w S v^2 with M_eff = (gamma + C_m) rho_w V
    a0 = G * math.sin(th) * (gamma - 1.0) / (gamma + cm)
    u_t = math.sqrt(2.0 * (gamma - 1.0) * G * volume * math.sin(th) / (cd * front))
    s0, t0 = u_t ** 2 / a0, u_t / a0
    worst = 0.0
    while slide.time_s < 5.0 * t0:
        slide.step(1e-3)
        if slide.time_s >= 0.5 * t0:
            exact = s0 * math.log(math.cosh(slide.time_s / t0))
            worst = max(worst, abs(slide.position_m - exact) / exact)
    assert worst < 5e-3  # measured 3.6e-8, 6.5e-8, 9.7e-8 for the three sets
    assert slide.speed_mps == pytest.approx(u_t * math.tanh(slide.time_s / t0), rel=1e-6)


# ---------------------------------------------------------------- 5: energy budget
def _budget_dry_incline(dt):
    slide = make(incline_loads(1000.0, math.radians(35.0)), mu=0.4)
    for _ in range(round(2.0 / dt)):
        slide.step(dt)
    return slide


def _budget_submerged(dt):
    slide = make(incline_loads(2000.0, math.radians(25.0), submerged=True), mu=0.1, cd=1.5, cm=1.0)
    for _ in range(round(4.0 / dt)):
        slide.step(dt)
    return slide


def _budget_kink(dt):
    slide = make(kink_loads(1000.0, 1.0, math.radians(25.0), 4.0, 0.8), mu=0.25, s0_m=0.5)
    for _ in range(round(6.0 / dt)):
        slide.step(dt)
    return slide


def _budget_coupled_damper(dt, k=300.0):
    slide = make(incline_loads(1000.0, math.radians(30.0)), mode="coupled", mu=0.2)
    for _ in range(round(3.0 / dt)):
        slide.step(dt, fluid_along_N=-k * slide.speed_mps)
    return slide


@pytest.mark.parametrize("case", [_budget_dry_incline, _budget_submerged, _budget_kink, _budget_coupled_damper])
def test_energy_budget_closes(case):
    slide = case(1e-3)
    w = slide.work()
    assert slide.energy_budget_error() < 1e-3  # measured 1e-14, 2.8e-9, 1.0e-8, 1.7e-15 (Q held per step)
    assert w["work_gravity_J"] > 0.0 and w["work_friction_J"] < 0.0
    if case is _budget_kink:  # stopped on the flat: all potential energy went into friction
        assert slide.is_static and w["kinetic_energy_J"] == 0.0
    if case is _budget_submerged:
        assert w["work_drag_J"] < 0.0 and w["work_buoyancy_J"] < 0.0 and w["work_added_mass_J"] < 0.0
        # second order: halving dt divides the residual by ~4
        assert case(2e-3).energy_budget_error() > 3.0 * slide.energy_budget_error()
    if case is _budget_coupled_damper:
        assert w["work_fluid_J"] < 0.0 and w["work_drag_J"] == 0.0


# ---------------------------------------------------------------- 6: static start and normal lift
def test_static_friction_threshold():
    mu = 0.5
    below = make(incline_loads(100.0, math.atan(0.999 * mu)), mu=mu)
    above = make(incline_loads(100.0, math.atan(1.001 * mu)), mu=mu)
    th = math.atan(1.001 * mu)
    a_exact = G * (math.sin(th) - mu * math.cos(th))
    for _ in range(1000):
        below.step(1e-3)
        above.step(1e-3)
    assert below.position_m == 0.0 and below.is_static
    assert above.position_m == pytest.approx(0.5 * a_exact * above.time_s ** 2, rel=1e-9)
    assert above.speed_mps > 0.0 and not above.is_static


@pytest.mark.parametrize("lift_fraction, via", [(0.5, "fluid"), (0.5, "uplift"), (1.5, "fluid")])
def test_coupled_normal_lift_reduces_friction(lift_fraction, via):
    th, mu, mass = math.atan(0.3), 0.4, 200.0  # static without lift (0.3 < 0.4)
    base = incline_loads(mass, th)(0.0)
    lift = lift_fraction * base.gravity_normal_N
    if via == "uplift":
        loads_at = (lambda s, L=SlideLoads(**{**base.__dict__, "base_uplift_N": lift}): L)
        q_normal = 0.0
    else:
        loads_at, q_normal = (lambda s: base), lift
    held = make(lambda s: base, mode="coupled", mu=mu)
    held.step(1e-3)
    assert held.is_static
    slide = make(loads_at, mode="coupled", mu=mu)
    for _ in range(500):
        slide.step(1e-3, fluid_normal_N=q_normal)
    normal = max(base.gravity_normal_N - lift, 0.0)
    a_exact = (base.gravity_along_N - mu * normal) / mass
    assert slide.acceleration_mps2 == pytest.approx(a_exact, rel=1e-12)
    assert slide.position_m == pytest.approx(0.5 * a_exact * slide.time_s ** 2, rel=1e-9)
    assert slide.forces()["normal_N"] == pytest.approx(base.gravity_normal_N - lift, rel=1e-12)


# ---------------------------------------------------------------- 7: prescribed motion
def test_prescribed_spline_through_samples_and_derivatives():
    t = np.linspace(0.0, 2.0, 50)
    accel = 1.7
    motion = PrescribedMotion(t, 0.5 * accel * t ** 2)
    assert np.max(np.abs(motion.position_m(t) - 0.5 * accel * t ** 2)) < 1e-12
    rng = np.random.default_rng(3)
    t_irregular = np.sort(rng.uniform(0.0, 5.0, 40))
    s_irregular = np.cumsum(rng.uniform(0.0, 1.0, 40))
    irregular = PrescribedMotion(t_irregular, s_irregular)
    assert np.max(np.abs(irregular.position_m(t_irregular) - s_irregular)) < 1e-12
    inner = np.linspace(0.1, 1.9, 400)
    assert np.max(np.abs(motion.speed_mps(inner) - accel * inner)) < 1e-6
    assert np.max(np.abs(motion.acceleration_mps2(inner) - accel)) < 1e-6
    assert motion.position_m(-1.0) == 0.0 and motion.speed_mps(-1.0) == 0.0
    assert motion.position_m(3.0) == pytest.approx(0.5 * accel * 4.0, abs=1e-12)
    assert motion.speed_mps(3.0) == 0.0 and motion.acceleration_mps2(3.0) == 0.0
    assert isinstance(motion.position_m(0.5), float)


@pytest.mark.parametrize("suffix", [".csv", ".xlsx"])
def test_prescribed_from_file_round_trip(tmp_path, suffix):
    import pandas as pd

    t = np.linspace(0.0, 1.0, 11)
    table = pd.DataFrame({"note": ["x"] * 11, "time_s": t, "s_m": t ** 3})
    path = tmp_path / f"motion{suffix}"
    table.to_csv(path, index=False) if suffix == ".csv" else table.to_excel(path, index=False)
    motion = PrescribedMotion.from_file(path)
    assert np.max(np.abs(motion.position_m(t) - t ** 3)) < 1e-12
    assert motion.speed_mps(0.5) == pytest.approx(0.75, rel=1e-9)  # a cubic is reproduced exactly


def test_prescribed_file_errors(tmp_path):
    import pandas as pd

    path = tmp_path / "bad.csv"
    pd.DataFrame({"t": [0.0, 1.0], "s_m": [0.0, 1.0]}).to_csv(path, index=False)
    with pytest.raises(ValueError, match=r"bad\.csv.*'time_s'.*present.*'t'.*'s_m'"):
        PrescribedMotion.from_file(path)
    path = tmp_path / "order.xlsx"
    pd.DataFrame({"time_s": [0.0, 0.1, 0.2, 0.2, 0.3], "s_m": [0.0] * 5}).to_excel(path, index=False)
    with pytest.raises(ValueError, match=r"order\.xlsx: row 5: time"):  # data index 3 + 2
        PrescribedMotion.from_file(path)
    path = tmp_path / "text.csv"
    path.write_text("time_s,s_m\n0,0\n1,abc\n")
    with pytest.raises(ValueError, match=r"text\.csv: row 3: column 's_m' value 'abc'"):
        PrescribedMotion.from_file(path)
    with pytest.raises(ValueError, match="row 2"):
        PrescribedMotion([0.0, 0.0], [0.0, 1.0], source="inline")
    with pytest.raises(ValueError, match="at least 2"):
        PrescribedMotion([0.0], [0.0])


def test_prescribed_dynamics_follows_motion():
    t = np.linspace(0.0, 2.0, 41)
    motion = PrescribedMotion(t, 0.5 * 2.0 * t ** 2)
    slide = PrescribedDynamics(incline_loads(300.0, 0.3), motion)
    for _ in range(1000):
        slide.step(1e-3, fluid_along_N=-50.0, fluid_normal_N=10.0)
    assert slide.position_m == pytest.approx(1.0, rel=1e-12)
    assert slide.speed_mps == pytest.approx(2.0, rel=1e-9)
    row = slide.record()
    assert row["net_N"] == pytest.approx(600.0, rel=1e-9) and row["fluid_along_N"] == -50.0
    assert row["friction_N"] == 0.0 and row["fluid_normal_N"] == 10.0
    assert slide.work()["work_fluid_J"] == pytest.approx(-50.0, rel=1e-9)
    assert slide.energy_budget_error() < 1e-9


# ---------------------------------------------------------------- 8: validation
@pytest.mark.parametrize("kwargs, name", [
    ({"mode": "both"}, "mode"), ({"friction_coefficient": -0.1}, "friction_coefficient"),
    ({"drag_coefficient": -1.0}, "drag_coefficient"), ({"added_mass_coefficient": -0.5}, "added_mass_coefficient"),
    ({"water_density_kgm3": 0.0}, "water_density_kgm3"), ({"friction_coefficient": float("nan")}, "friction"),
])
def test_invalid_input_raises(kwargs, name):
    args = dict(mode="empirical", friction_coefficient=0.1, drag_coefficient=1.0, added_mass_coefficient=1.0,
                water_density_kgm3=RHO_W)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        SlideDynamics(incline_loads(1.0, 0.1), **args)
    with pytest.raises(ValueError, match="dt_s"):
        make(incline_loads(1.0, 0.1)).step(0.0)


def test_non_finite_state_raises():
    bad = SlideLoads(1.0, float("nan"), 1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    slide = make(lambda s: bad, t0_s=0.25)
    with pytest.raises(FloatingPointError, match="0.25"):
        slide.step(1e-3)
