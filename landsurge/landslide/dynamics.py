"""One-degree-of-freedom landslide motion along a ground path (arc distance s, + downslope).

The slide is a rigid body sliding on the ground, so its state is (s, v) only; everything that
depends on the geometry (slope angles under each part, submerged volume, frontal height) comes in
through ``loads_at(s) -> SlideLoads``, so this module never sees particles or profiles.
All forces are per metre of width (N/m), masses kg/m, energies J/m.

Sources: Miao et al., "Interactive simulation of realistic fluid movement based on SPH", sec. 4
(soil motion equation); Watts (1998), J. Waterway Port Coastal Ocean Eng. 124(3), eqs. 1-5 (rigid
slide with added mass, drag and Coulomb friction); Grilli & Watts (2005), J. Waterway Port Coastal
Ocean Eng. 131(6), eqs. 2-4 (centre-of-mass equation of a submerged slide).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, NamedTuple

MODES = ("empirical", "coupled")
FORCE_KEYS = ("gravity_N", "buoyancy_N", "drag_N", "added_mass_N", "friction_N", "normal_N",
              "fluid_along_N", "fluid_normal_N", "net_N")
# Forces along the path whose work enters the energy budget, paired with their work keys.
WORK_FORCES = (("gravity_N", "work_gravity_J"), ("friction_N", "work_friction_J"),
               ("buoyancy_N", "work_buoyancy_J"), ("drag_N", "work_drag_J"),
               ("added_mass_N", "work_added_mass_J"), ("fluid_along_N", "work_fluid_J"))
WORK_KEYS = tuple(w for _, w in WORK_FORCES)
_TINY = 1e-300


@dataclass(frozen=True)
class SlideLoads:
    """Geometry-dependent quantities of the slide at path position s (per metre width).

    Sums run over the slide's parts k (mass m_k, submerged area V_k, local path angle theta_k,
    path curvature kappa_k), following Miao et al. sec. 4 and Grilli & Watts (2005) eq. 2.
    """
    mass_kg: float                 # M, slide mass
    gravity_along_N: float         # sum_k m_k g sin(theta_k) (+ = downslope)
    gravity_normal_N: float        # sum_k m_k g cos(theta_k), presses the slide onto the ground
    mass_curvature_kg_per_m: float  # sum_k m_k kappa_k (kappa > 0 concave up); v^2 * this adds to N
    submerged_area_m2: float       # V_sub, displaced water volume per metre width
    buoyancy_along_N: float        # sum_k rho_w g V_k sin(theta_k); opposes downslope motion
    buoyancy_normal_N: float       # sum_k rho_w g V_k cos(theta_k); reduces N
    frontal_height_m: float        # S, submerged frontal height (drag area per metre width)
    base_uplift_N: float = 0.0     # hydrostatic pore-pressure uplift on the wetted base (coupled only)
    area_m2: float = math.nan      # area of the polygons V_sub is a part of (so V_sub / area_m2 <= 1)


class _Eval(NamedTuple):
    """Forces at one state (signed along the path, + downslope) and the resulting acceleration."""
    gravity_N: float
    buoyancy_N: float
    drag_N: float
    added_mass_N: float
    friction_N: float
    normal_N: float
    fluid_along_N: float
    fluid_normal_N: float
    net_N: float
    acceleration_mps2: float
    mass_kg: float
    static: bool


def check_coefficient(name: str, value: float, *, positive: bool = False) -> float:
    """Return ``value`` as float, or raise ValueError naming the parameter and its allowed range."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(x) or (x <= 0.0 if positive else x < 0.0):
        allowed = "> 0" if positive else ">= 0"
        raise ValueError(f"{name} must be finite and {allowed}, got {value!r}")
    return x


def check_finite(name: str, value: float) -> float:
    """Return ``value`` as float, or raise ValueError if it is not a finite real number."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite real number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    return x


def check_step(dt_s: float) -> float:
    """Validate a time step (finite, > 0)."""
    return check_coefficient("dt_s", dt_s, positive=True)


def budget_error(work: dict[str, float], keys=WORK_KEYS) -> float:
    """|dKE - sum of works| / max(sum |work_k|, tiny) (work-energy theorem, Watts 1998 eq. 1 integrated)."""
    total = sum(work[k] for k in keys)
    scale = max(sum(abs(work[k]) for k in keys), _TINY)
    return abs(work["kinetic_energy_J"] - work["kinetic_energy_initial_J"] - total) / scale


def state_record(dynamics) -> dict[str, float]:
    """One time-series row of a slide's motion (SlideDynamics or PrescribedDynamics): t, s, v, a, forces."""
    row = {"time_s": dynamics.time_s, "s_m": dynamics.position_m, "v_mps": dynamics.speed_mps,
           "a_mps2": dynamics.acceleration_mps2}
    row.update(dynamics.forces())
    row["is_static"] = int(dynamics.is_static)
    return row


class SlideDynamics:
    """Rigid slide on a path: M_eff a = G - B - D - F (empirical) or M a = G + Q - F (coupled).

    Empirical mode (Watts 1998 eq. 1; Grilli & Watts 2005 eq. 2): added mass C_m rho_w V_sub,
    drag 0.5 C_d rho_w S v|v|, buoyancy from the submerged volume. Coupled mode (Miao et al.
    sec. 4): the water force (Q_along, Q_normal) comes from the SPH solver each step.
    Coulomb friction mu max(N, 0) opposes v; at rest it holds while |driving| <= mu N.
    Integrator: explicit midpoint (RK2), exact for constant acceleration.
    """

    def __init__(self, loads_at: Callable[[float], SlideLoads], *, mode: str, friction_coefficient: float,
                 drag_coefficient: float, added_mass_coefficient: float, water_density_kgm3: float,
                 s0_m: float = 0.0, v0_mps: float = 0.0, t0_s: float = 0.0):
        if not callable(loads_at):
            raise ValueError(f"loads_at must be callable (s_m -> SlideLoads), got {loads_at!r}")
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        self.loads_at = loads_at
        self.mode = mode
        self.friction_coefficient = check_coefficient("friction_coefficient", friction_coefficient)
        self.drag_coefficient = check_coefficient("drag_coefficient", drag_coefficient)
        self.added_mass_coefficient = check_coefficient("added_mass_coefficient", added_mass_coefficient)
        self.water_density_kgm3 = check_coefficient("water_density_kgm3", water_density_kgm3, positive=True)
        self.position_m = check_finite("s0_m", s0_m)
        self.speed_mps = check_finite("v0_mps", v0_mps)
        self.time_s = check_finite("t0_s", t0_s)
        self._work = dict.fromkeys(WORK_KEYS, 0.0)
        self._last = self._state_eval(self.position_m, self.speed_mps, 0.0, 0.0)
        self.acceleration_mps2 = self._last.acceleration_mps2
        self._ke_initial = 0.5 * self._last.mass_kg * self.speed_mps ** 2

    # ------------------------------------------------------------------ forces
    def _loads(self, s: float) -> SlideLoads:
        loads = self.loads_at(s)
        if not loads.mass_kg > 0.0:
            raise ValueError(f"loads_at({s!r}) returned mass_kg = {loads.mass_kg!r}; it must be > 0")
        return loads

    def _driving(self, loads: SlideLoads, v: float, fluid_along: float, fluid_normal: float):
        """Along-path forces except friction and added mass, the normal force, and the inertia."""
        if self.mode == "coupled":
            normal = loads.gravity_normal_N + v * v * loads.mass_curvature_kg_per_m - fluid_normal - loads.base_uplift_N
            return loads.gravity_along_N, 0.0, 0.0, fluid_along, normal, loads.mass_kg, 0.0
        rho = self.water_density_kgm3
        # Watts (1998) eq. 1: buoyancy acts on the submerged part only; drag on the frontal height.
        buoyancy = -loads.buoyancy_along_N
        drag = -0.5 * self.drag_coefficient * rho * loads.frontal_height_m * v * abs(v)
        normal = loads.gravity_normal_N - loads.buoyancy_normal_N + v * v * loads.mass_curvature_kg_per_m
        added = self.added_mass_coefficient * rho * loads.submerged_area_m2
        # In empirical mode the SPH force is only recorded (one-way coupling), never applied.
        return loads.gravity_along_N, buoyancy, drag, 0.0, normal, loads.mass_kg + added, added

    def _eval(self, s: float, v: float, direction: float, fluid_along: float, fluid_normal: float) -> _Eval:
        """Forces while sliding in ``direction`` (+1/-1); friction keeps that sign over the whole step
        so that a stop inside the step is found by the sign change of v (Coulomb law, Watts 1998 eq. 1)."""
        loads = self._loads(s)
        gravity, buoyancy, drag, fluid, normal, inertia, added = self._driving(loads, v, fluid_along, fluid_normal)
        friction = -direction * self.friction_coefficient * max(normal, 0.0)
        a = (gravity + buoyancy + drag + fluid + friction) / inertia
        added_mass = -added * a  # inertia of the entrained water moved to the right-hand side
        net = gravity + buoyancy + drag + fluid + friction + added_mass
        return _Eval(gravity, buoyancy, drag, added_mass, friction, normal, fluid_along, fluid_normal, net, a,
                     loads.mass_kg, False)

    def _rest_eval(self, s: float, fluid_along: float, fluid_normal: float) -> tuple[_Eval | None, float]:
        """At v = 0: static evaluation if |driving| <= mu N, else the direction it starts moving in."""
        loads = self._loads(s)
        gravity, buoyancy, drag, fluid, normal, _, _ = self._driving(loads, 0.0, fluid_along, fluid_normal)
        driving = gravity + buoyancy + drag + fluid
        if abs(driving) <= self.friction_coefficient * max(normal, 0.0):
            held = _Eval(gravity, buoyancy, drag, 0.0, -driving, normal, fluid_along, fluid_normal, 0.0, 0.0,
                         loads.mass_kg, True)
            return held, 0.0
        return None, math.copysign(1.0, driving)

    def _state_eval(self, s: float, v: float, fluid_along: float, fluid_normal: float) -> _Eval:
        if v == 0.0:
            held, direction = self._rest_eval(s, fluid_along, fluid_normal)
            if held is not None:
                return held
            return self._eval(s, 0.0, direction, fluid_along, fluid_normal)
        return self._eval(s, v, math.copysign(1.0, v), fluid_along, fluid_normal)

    # ------------------------------------------------------------------ stepping
    def step(self, dt_s: float, fluid_along_N: float = 0.0, fluid_normal_N: float = 0.0) -> None:
        """Advance by dt_s with the fluid force held constant over the step (SPH mid-step rates)."""
        dt = check_step(dt_s)
        qa, qn = float(fluid_along_N), float(fluid_normal_N)
        t_start = self.time_s
        self._advance(dt, qa, qn, restart=True, t_start=t_start)
        self.time_s = t_start + dt
        if not (math.isfinite(self.position_m) and math.isfinite(self.speed_mps)
                and math.isfinite(self.acceleration_mps2)):
            raise FloatingPointError(
                f"slide state became non-finite in the step from t = {t_start!r} s to t = {self.time_s!r} s "
                f"(s = {self.position_m!r} m, v = {self.speed_mps!r} m/s, a = {self.acceleration_mps2!r} m/s^2)")

    def _advance(self, dt: float, qa: float, qn: float, *, restart: bool, t_start: float) -> None:
        s, v = self.position_m, self.speed_mps
        if v == 0.0:
            held, direction = self._rest_eval(s, qa, qn)
            if held is not None:
                self._last, self.acceleration_mps2 = held, 0.0
                return
        else:
            direction = math.copysign(1.0, v)
        e1 = self._eval(s, v, direction, qa, qn)
        v_mid = v + 0.5 * dt * e1.acceleration_mps2
        s_mid = s + 0.5 * dt * v
        e2 = self._eval(s_mid, v_mid, direction, qa, qn)
        v_new = v + dt * e2.acceleration_mps2
        if not (math.isfinite(e1.acceleration_mps2) and math.isfinite(e2.acceleration_mps2)):
            raise FloatingPointError(
                f"non-finite slide acceleration in the step starting at t = {t_start!r} s "
                f"(a1 = {e1.acceleration_mps2!r}, a_mid = {e2.acceleration_mps2!r} m/s^2, s = {s!r} m)")
        if v_new * direction > 0.0:
            ds = dt * v_mid
            self._accumulate(e2, ds)
            self.position_m, self.speed_mps = s + ds, v_new
            self._last, self.acceleration_mps2 = e2, e2.acceleration_mps2
            return
        # v would change sign: only friction can do that, so the slide stops where the linear
        # v(t) of this step crosses zero; with constant a this is exact (distance v^2 / 2|a|).
        tau = v / (v - v_new) if v != 0.0 else 0.0
        ds = 0.5 * v * tau * dt
        self._accumulate(e2, ds)  # closes exactly: sum F = M a_mid and a_mid tau dt = -v
        self.position_m, self.speed_mps = s + ds, 0.0
        held, _ = self._rest_eval(self.position_m, qa, qn)
        if held is not None or not restart or tau <= 0.0 or tau >= 1.0:
            self._last = held if held is not None else e2
            self.acceleration_mps2 = 0.0
            return
        # Static friction cannot hold it (e.g. it was thrown upslope on a steep bed): slide back
        # for the rest of the step, once, so a step never loops.
        self._advance((1.0 - tau) * dt, qa, qn, restart=False, t_start=t_start + tau * dt)

    def _accumulate(self, e: _Eval, ds: float) -> None:
        for force_key, work_key in WORK_FORCES:
            if work_key == "work_fluid_J" and self.mode != "coupled":
                continue  # recorded-only fluid force does no work on the slide
            self._work[work_key] += getattr(e, force_key) * ds

    # ------------------------------------------------------------------ reporting
    def forces(self) -> dict[str, float]:
        """Forces of the last step's mid-state (or the rest state after a stop), signed along the path.

        net_N = M a; in empirical mode fluid_along_N/fluid_normal_N are the recorded SPH loads and are
        not part of net_N.
        """
        return {k: float(getattr(self._last, k)) for k in FORCE_KEYS}

    @property
    def is_static(self) -> bool:
        """True while the slide is held at rest by static friction."""
        return self.speed_mps == 0.0 and self._last.static

    def kinetic_energy_J(self) -> float:
        return 0.5 * self._loads(self.position_m).mass_kg * self.speed_mps ** 2

    def work(self) -> dict[str, float]:
        """Cumulative work of each along-path force (J/m) and the kinetic energies."""
        out = dict(self._work)
        out["kinetic_energy_J"] = self.kinetic_energy_J()
        out["kinetic_energy_initial_J"] = self._ke_initial
        return out

    def energy_budget_error(self) -> float:
        """|dKE - sum(work)| / max(sum |work_k|, tiny); O(dt^2) for the midpoint rule."""
        return budget_error(self.work())

    def record(self) -> dict[str, float]:
        """One time-series row."""
        return state_record(self)


def energy_line_speed(drop_m: float, run_m: float, mu: float, v0_mps: float = 0.0, g: float = 9.81) -> float:
    """Koerner's energy line over any profile (Heller et al. 2009, the landslide impulse-wave manual):
    Vs^2 = v0^2 + 2 g (dz - tan(delta) dx).  On each straight piece dz (1 - tan(delta) cot(alpha)) =
    dz - tan(delta) dx, so this is Eq. (3.5) chained as by Eq. (3.9) over the pieces the centroid crosses (dx its horizontal travel)."""
    return math.sqrt(max(v0_mps ** 2 + 2.0 * g * (drop_m - mu * run_m), 0.0))
