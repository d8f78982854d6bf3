"""A solitary wave in the water at t = 0 (valley.initial_wave): its surface, velocity and pressure as the theory
gives them (Synolakis 1987's initial wave), the checks of where it may stand, and that it travels.

Oracles: the sech^2 surface and the velocity formulas of landsurge.scenes.initial_wave evaluated independently here;
mass conservation (a wave of permanent form carries the mass flux c eta); the solitary wave's celerity
c = sqrt(g (d + H))."""
import math

import numpy as np
import pytest

from landsurge.runs.coupling import CoupledLandslide
from landsurge.scenes.loading import scene_from_dict
from landsurge.scenes.schema import SceneError
from landsurge.sph import layout as L

G = 9.81
D, H = 1.0, 0.3


def channel(dx=0.1, crest=17.0, height=H, x_end=24.0, t_end=1.0, velocity="mass_flux", gauges=(17.0, 15.0, 14.0)):
    return scene_from_dict({
        "name": "solitary_flat", "preset": "default",
        "valley": {"profile_m": [[0.0, 2.0], [0.0, 0.0], [x_end, 0.0], [x_end, 2.0]], "water_level_m": D,
                   "initial_wave": {"height_m": height, "crest_x_m": crest, "velocity": velocity}},
        "resolution": {"dx_m": dx},
        "time": {"t_end_s": t_end, "output_interval_s": 0.02},
        "gauges": [{"name": f"x{k}", "x_m": x} for k, x in enumerate(gauges)],
        "output": {"snapshot_times_s": [], "animation_frames": 0, "progress": False},
    }, "channel")


def reference_eta(x, height=H, crest=17.0):
    gamma = math.sqrt(3.0 * height / (4.0 * D))
    return height / np.cosh(gamma * (x - crest) / D) ** 2


@pytest.fixture(scope="module")
def model():
    return CoupledLandslide(channel())


def test_the_water_fills_the_lattice_up_to_the_wave_surface(model):
    f, kind = model.solver.fields, model.solver.kind
    fluid = kind == L.FLUID
    x, z = f[L.F_X, fluid], f[L.F_Y, fluid]
    dx = model.particles.spacing
    columns = np.round(x / dx).astype(int)
    for col in np.unique(columns)[5:-5]:
        sel = columns == col
        top = z[sel].max() + 0.5 * dx  # the water column's top
        assert abs(top - (D + reference_eta(x[sel][0]))) <= 0.5 * dx + 1e-9, x[sel][0]
    # the wave adds its volume: integral of H sech^2 = 2 H d / gamma (within a lattice row per column)
    gamma = math.sqrt(3.0 * H / (4.0 * D))
    extra = fluid.sum() * dx * dx - 24.0 * D
    assert extra == pytest.approx(2.0 * H * D / gamma, abs=0.5 * 24.0 * dx)


def test_velocity_carries_the_wave_mass_flux_and_is_divergence_free(model):
    f, kind = model.solver.fields, model.solver.kind
    fluid = kind == L.FLUID
    x, z, u, w = f[L.F_X, fluid], f[L.F_Y, fluid], f[L.F_VX, fluid], f[L.F_VY, fluid]
    c = math.sqrt(G * (D + H))
    eta = reference_eta(x)
    assert np.allclose(u, -c * eta / (D + eta), atol=1e-12)  # along -x, the default direction
    # w = -(z - z_b) du/dx: the depth-uniform u's continuity, checked with a finite difference of u(x)
    h = 1e-6
    du = -c * (reference_eta(x + h) / (D + reference_eta(x + h)) - reference_eta(x - h) / (D + reference_eta(x - h))) / (2 * h)
    assert np.allclose(w, -z * du, atol=1e-6)
    # the long-wave form is the benchmark's u = -eta sqrt(g / d)
    long = CoupledLandslide(channel(velocity="long_wave")).solver
    lf = long.kind == L.FLUID
    assert np.allclose(long.fields[L.F_VX, lf], -reference_eta(long.fields[L.F_X, lf]) * math.sqrt(G / D), atol=1e-12)


def test_pressure_is_hydrostatic_under_the_wave_surface(model):
    f, kind = model.solver.fields, model.solver.kind
    fluid = kind == L.FLUID
    x, z, rho = f[L.F_X, fluid], f[L.F_Y, fluid], f[L.F_RHO, fluid]
    rho0, c0, gamma = model.params[L.P_RHO0], model.c0, model.params[L.P_GAMMA]
    p = rho0 * c0 ** 2 / gamma * ((rho / rho0) ** gamma - 1.0)
    assert np.allclose(p, rho0 * G * (D + reference_eta(x) - z), rtol=1e-6, atol=1e-6 * rho0 * G * D)


@pytest.mark.parametrize("wave, message", [
    ({"height_m": 0.3, "crest_x_m": 3.0}, "where the bed is not flat"),
    ({"height_m": 0.9, "crest_x_m": 12.0}, "a solitary wave exists up to H/d = 0.78"),
    ({"height_m": 0.3, "crest_x_m": 30.0}, "outside the profile"),
])
def test_a_wave_that_cannot_stand_there_is_refused(wave, message):
    data = channel().model_dump(mode="json")
    data["valley"]["initial_wave"] = wave
    with pytest.raises(SceneError, match=message) as err:
        scene_from_dict(data, "channel.yaml")
    assert "field valley.initial_wave" in str(err.value)


def momentum_centre(solver):
    """(x of the horizontal momentum's centre, the total horizontal momentum) of the water: for a solitary wave
    the momentum is carried under the crest, so its centre moves with the wave (an integral, not a gauge's
    reading of the top particle, which a coarse lattice quantises)."""
    f = solver.fields
    fluid = solver.kind == L.FLUID
    p = f[L.F_MASS, fluid] * f[L.F_VX, fluid]
    return float(np.sum(p * f[L.F_X, fluid]) / np.sum(p)), float(np.sum(p))


def test_the_wave_travels_at_its_celerity():
    """A short run at dx = d/10 (the CI spacing; the validation spacing is finer): the centre of the water's
    momentum moves at the solitary wave's celerity c = sqrt(g (d + H)) = 3.57 m/s within 8 % between t = 0.3 s
    (after the sech^2 wave's first adjustment to the SPH water) and 1.1 s, towards -x, and the wave keeps at
    least 85 % of its initial momentum."""
    sv = CoupledLandslide(channel()).solver
    _, p_start = momentum_centre(sv)
    sv.advance(0.3)
    x1, _ = momentum_centre(sv)
    t1 = sv.time_s
    sv.advance(1.1)
    x2, p_end = momentum_centre(sv)
    assert sv.status_code == 0
    c = math.sqrt(G * (D + H))
    assert (x1 - x2) / (sv.time_s - t1) == pytest.approx(c, rel=0.08)
    assert p_start < 0.0 and 0.85 <= p_end / p_start <= 1.05
