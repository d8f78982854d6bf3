"""The landslide-water coupling: the only module that imports both the SPH solver and the landslide model.

Each SPH step (the water solver picks dt from its stability limits):

1. the slide's boundary particles are placed at the body's position s^n, with the velocity (dX/ds) v^n and
   acceleration (dX/ds) a^n + (d2X/ds2) (v^n)^2 of each material point (Adami et al. 2012 eq. 27 needs the
   wall acceleration), and the solver advects them with that velocity through the step;
2. one compiled SPH step runs;
3. the fluid force on each slide particle, F_i = m_i a_i from the step's mid-point rates, is reduced to the
   generalised force along the path Q_along = sum_i F_i . dX_i/ds (its power is exactly sum_i F_i . v_i) and
   its component along the ground normal Q_normal = sum_i F_i . n_i;
4. the slide's equation of motion advances by the same dt (two-way in ``computed-coupled`` mode; the
   water force is only recorded in ``computed-empirical`` mode; ``prescribed`` follows its time series).
"""
from __future__ import annotations

import math
import time

import numpy as np

from landsurge.landslide.body import SlideBody
from landsurge.landslide.dynamics import SlideDynamics, SlideLoads
from landsurge.landslide.path import GroundPath
from landsurge.landslide.prescribed import PrescribedDynamics, PrescribedMotion
from landsurge.scenes.schema import Scene
from landsurge.scenes.slide import make_body, make_path
from landsurge.sph import layout as L
from landsurge.sph.layout import S_PISTON_HELD_STEPS, S_PISTON_X, S_PISTON_X_HIGH, S_PISTON_X_LOW
from landsurge.sph.scheme import DampingZone, PistonAbsorber, build_scheme
from landsurge.sph.engine import particle_forces, same_particles, set_path_motion
from landsurge.sph.solver import WaterSolver
from landsurge.scenes.valley import build_valley_particles
from landsurge.runs.timing import StageClock

# fluid closer than 0.85 spacings to a wall particle is pushed back (docs/landslides.md): without it a
# coupled wedge let water 0.65 dx into the ground and 0.9 dx into its own faces at dx = 0.05 m
VALLEY_CONTACT_DISTANCE_FACTOR = 0.85
MODE_NAMES = {"computed-empirical": "empirical", "computed-coupled": "coupled"}
# weakly-compressible SPH holds the density within about (v/c0)^2 of rho0 only while the flow is slower than
# about c0/10 (Monaghan 1994; Gomez-Gesteira et al. 2010).  A slide scene's sound speed is raised, where the
# scene's rule gives less, to 10 x the fastest flow expected: the slide's top speed, and twice its speed where it
# first touches the water, for the water thrown ahead of an entering slide (tests/test_extremes.py: 1.5 x the
# slide's speed in 0.2 m of water, where c0 = 10 x the slide's speed left a density error of 0.038 and 20 x
# 0.015; 0.9 x ahead of a tapered front at 110 m/s)
SLIDE_SPEED_MACH_FACTOR = 10.0
IMPACT_FLOW_SPEED_FACTOR = 2.0


class LoadsTable:
    """SlideLoads of a body tabulated on a fine grid of s and interpolated linearly (the loads depend on s
    only: geometry and still-water level), so the equation of motion costs no geometry per step.

    The grid is filled where the slide goes, in blocks of BLOCK points as it first reaches them: a slide that
    stops a third of the way down its profile costs a third of the table.  Interpolation is numpy.interp's
    arithmetic on all columns at once (bracketing pair, slope (f1 - f0) / (s1 - s0), f0 + slope (s - s0), the
    end values outside the grid), so the loads are those of the full table, to the last digit."""

    FIELDS = ("gravity_along_N", "gravity_normal_N", "mass_curvature_kg_per_m", "submerged_area_m2",
              "buoyancy_along_N", "buoyancy_normal_N", "frontal_height_m", "base_uplift_N", "area_m2")
    BLOCK = 32

    def __init__(self, body: SlideBody, s_min: float, s_max: float, ds: float):
        n = max(int(math.ceil((s_max - s_min) / ds)), 1) + 1
        self.s = np.linspace(s_min, s_max, n)
        self.body = body
        self.mass_kg = body.mass_kg
        self._values = np.zeros((n, len(self.FIELDS)))
        self._filled = np.zeros((n + self.BLOCK - 1) // self.BLOCK, dtype=bool)

    def _fill(self, j: int) -> None:
        """Evaluate the block of grid points holding point j, if not done yet."""
        b = j // self.BLOCK
        if self._filled[b]:
            return
        for k in range(b * self.BLOCK, min((b + 1) * self.BLOCK, self.s.size)):
            row = self.body.loads(float(self.s[k]))
            self._values[k] = [getattr(row, name) for name in self.FIELDS]
        self._filled[b] = True

    @property
    def table(self) -> dict:
        """Every column over the whole grid (fills what is not filled yet)."""
        for b in range(self._filled.size):
            self._fill(b * self.BLOCK)
        return {name: self._values[:, k].copy() for k, name in enumerate(self.FIELDS)}

    def values_at(self, s: float) -> np.ndarray:
        """The FIELDS columns interpolated at s, as numpy.interp computes each of them."""
        grid = self.s
        n = grid.size
        if math.isnan(s):
            return np.full(len(self.FIELDS), math.nan)
        j = int(np.searchsorted(grid, s, side="right")) - 1
        if j < 0:
            self._fill(0)
            return self._values[0].copy()
        if j >= n - 1:
            self._fill(n - 1)
            return self._values[n - 1].copy()
        self._fill(j)
        self._fill(j + 1)
        f0 = self._values[j]
        if grid[j] == s:
            return f0.copy()
        f1 = self._values[j + 1]
        slope = (f1 - f0) / (grid[j + 1] - grid[j])
        out = slope * (s - grid[j]) + f0
        bad = np.isnan(out)
        if bad.any():  # numpy.interp's fallbacks: from the other end, then the flat value
            other = slope * (s - grid[j + 1]) + f1
            out = np.where(bad, other, out)
            out = np.where(np.isnan(out) & (f0 == f1), f0, out)
        return out

    def __call__(self, s: float) -> SlideLoads:
        v = self.values_at(float(s)).tolist()
        return SlideLoads(mass_kg=self.mass_kg, **dict(zip(self.FIELDS, v)))


def make_dynamics(scene: Scene, body: SlideBody, path: GroundPath, loads_step_m: float):
    """The slide's equation of motion for the scene's mode and the loads the run records at each output: for
    a computed mode tabulated every ``loads_step_m`` (the equation of motion reads them every step); a prescribed
    motion reads only the slide's mass, so its loads are evaluated exactly, at the outputs alone, and its set-up
    does not grow with the resolution."""
    sl = scene.slide
    s_max = max(path.length_m - body.length_m, sl.start_s_m)
    if sl.mode == "prescribed":
        motion = PrescribedMotion.from_file(sl.prescribed.file, sl.prescribed.time_column,
                                            sl.prescribed.position_column, sl.prescribed.stop_duration_s)
        # the file gives the distance travelled; the body's s is measured from the profile's first point
        motion = motion.offset(sl.start_s_m)
        mass_only = SlideLoads(mass_kg=body.mass_kg, gravity_along_N=0.0, gravity_normal_N=0.0,
                               mass_curvature_kg_per_m=0.0, submerged_area_m2=0.0, buoyancy_along_N=0.0,
                               buoyancy_normal_N=0.0, frontal_height_m=0.0)
        return PrescribedDynamics(lambda _s: mass_only, motion), body.loads
    loads = LoadsTable(body, 0.0, s_max, loads_step_m)
    dyn = SlideDynamics(loads, mode=MODE_NAMES[sl.mode], friction_coefficient=sl.mu,
                        drag_coefficient=sl.drag_coefficient, added_mass_coefficient=sl.added_mass_coefficient,
                        water_density_kgm3=scene.water.density_kgm3, s0_m=sl.start_s_m, v0_mps=sl.initial_speed_mps)
    return dyn, loads


def expected_slide_speed(scene: Scene, body: SlideBody, path: GroundPath, samples: int = 400) -> dict:
    """Upper bounds of the slide's speed: ``top`` anywhere and ``impact`` where it first touches the still water,
    and how they were found.

    Computed modes: Koerner's energy line (landsurge.landslide.dynamics.energy_line_speed, v^2 = v0^2 + 2 g (dz - mu dx))
    of the slide's centroid from its start along the whole path until friction would stop it, without
    buoyancy, drag or the water's force (which only slow it), and at least its initial speed; a slide that
    starts in the water enters at its initial speed.  Prescribed motion: the largest
    speed between the file's samples, for both."""
    from landsurge.landslide.dynamics import energy_line_speed

    sl = scene.slide
    if sl.mode == "prescribed":
        motion = PrescribedMotion.from_file(sl.prescribed.file, sl.prescribed.time_column, sl.prescribed.position_column)
        t, s = np.asarray(motion.times_s), np.asarray(motion.positions_m)
        top = float(np.max(np.abs(np.diff(s) / np.diff(t))))
        return {"top": top, "impact": top, "basis": "the largest speed between the prescribed samples"}
    level = scene.valley.water_level_m
    v0 = float(sl.initial_speed_mps)
    s0 = float(sl.start_s_m)
    s_end = max(path.length_m - body.length_m, s0)
    x0, z0 = body.centroid(s0)
    wet = float(np.min(body.outline(s0, 8)[1])) <= level
    top, impact, run, x_prev = v0, (v0 if wet else None), 0.0, x0
    for s in np.linspace(s0, s_end, samples + 1)[1:]:
        x, z = body.centroid(float(s))
        run += abs(x - x_prev)
        x_prev = x
        v = energy_line_speed(z0 - z, run, sl.mu, v0, scene.gravity_mps2)
        if v <= 0.0:
            break
        top = max(top, v)
        if impact is None and float(np.min(body.outline(float(s), 8)[1])) <= level:
            impact = v
    return {"top": top, "impact": impact or 0.0,
            "basis": "the energy line of the slide's centroid along the profile (Koerner: v^2 = v0^2 + 2 g (dz - mu dx), "
                     "no water resistance)"}


def valley_sound_speed(scene: Scene, body: SlideBody | None, path: GroundPath) -> dict:
    """The sound speed of a valley scene: the scene's rule (solver.eos), raised where it gives less to
    SLIDE_SPEED_MACH_FACTOR x the fastest flow expected, max(top speed, IMPACT_FLOW_SPEED_FACTOR x impact speed)
    of the slide (:func:`expected_slide_speed`)."""
    rule = scene.sound_speed_mps()
    out = {"c0_mps": rule, "c0_rule_mps": rule, "c0_raised_for_slide_speed": False,
           "expected_max_slide_speed_mps": None, "expected_slide_impact_speed_mps": None,
           "expected_max_flow_speed_mps": None, "c0_basis": "the scene's sound-speed rule (solver.eos)"}
    if body is None:
        return out
    speed = expected_slide_speed(scene, body, path)
    flow = max(speed["top"], IMPACT_FLOW_SPEED_FACTOR * speed["impact"])
    out.update(expected_max_slide_speed_mps=speed["top"], expected_slide_impact_speed_mps=speed["impact"],
               expected_max_flow_speed_mps=flow)
    if SLIDE_SPEED_MACH_FACTOR * flow > rule:
        out.update(c0_mps=SLIDE_SPEED_MACH_FACTOR * flow, c0_raised_for_slide_speed=True,
                   c0_basis=f"raised from the rule's {rule:.4g} m/s to {SLIDE_SPEED_MACH_FACTOR:g} x the fastest flow "
                            f"expected, {flow:.4g} m/s = max(the slide's top speed {speed['top']:.4g} m/s, "
                            f"{IMPACT_FLOW_SPEED_FACTOR:g} x its speed entering the water {speed['impact']:.4g} m/s), from "
                            f"{speed['basis']}: weakly-compressible SPH needs c0 >= {SLIDE_SPEED_MACH_FACTOR:g} x the "
                            f"fastest flow")
    return out


def piston_absorber(scene: Scene, end, p) -> tuple[PistonAbsorber, float]:
    """The absorbing piston of a valley's far end (absorbers.piston_velocity) and its face's start x: the long-wave
    gain sqrt(g / d) and, for the linear-wave gain, the time scale sqrt(d / g) of its frequency, found from the
    extrema of eta confirmed beyond a tenth of a spacing, with its near field taken out of eta if asked; eta from
    the water within two spacings of the face, measured from the water's own top at the face at the start (the
    lattice's top row, half a spacing under the still level), so that water at rest gives eta = 0 and the piston
    stays put; its travel on the flat bed beyond x_m (half the damping zone inwards, damping_length_m less its own
    thickness outwards, before the bed's closing fillet)."""
    depth = scene.valley.water_level_m - scene.valley.end_bed_z_m
    xs = p.x[p.body == L.PISTON_BODY]
    face = float(xs.min()) - 0.5 * p.spacing
    thickness = float(xs.max() - xs.min()) + p.spacing
    linear = end.piston_gain == "linear_wave"
    fluid_at_face = (p.kind == L.FLUID) & (p.x <= face) & (p.x >= face - 2.0 * p.spacing)
    top = float(p.y[fluid_at_face].max()) if fluid_at_face.any() else scene.valley.water_level_m - 0.5 * p.spacing
    return PistonAbsorber(gain_per_s=math.sqrt(scene.gravity_mps2 / depth),
                          time_scale_s=math.sqrt(depth / scene.gravity_mps2) if linear else 0.0,
                          extremum_band_m=0.1 * p.spacing, near_field=bool(linear and end.piston_near_field),
                          level_m=top + 0.5 * p.spacing, band_m=2.0 * p.spacing, face_offset_m=0.5 * p.spacing,
                          x_min_m=face - 0.5 * end.damping_length_m,
                          x_max_m=end.x_m + end.damping_length_m - thickness - p.spacing), face


def damping_zone(scene: Scene, end) -> DampingZone:
    """The far end's sponge layer from the damping zone's start to x_m, at the scene's rate or 10 sqrt(g H) / L."""
    rate = end.damping_rate_per_s or 10.0 * math.sqrt(scene.gravity_mps2 * scene.water_depth_m) / end.damping_length_m
    return DampingZone(x0_m=end.damping_start_x_m, x1_m=end.x_m, rate_per_s=rate)


class CoupledLandslide:
    """Water solver + slide body + its dynamics for a valley scene, advanced together step by step."""

    def piston_state(self) -> dict:
        """Where the absorbing piston went: its face's travel from the start, inwards (negative) and outwards,
        and the steps it was held at a travel limit."""
        sc = self.solver.scalars
        return {"piston_travel_in_m": float(sc[S_PISTON_X_LOW] - self.piston_start_x_m),
                "piston_travel_out_m": float(sc[S_PISTON_X_HIGH] - self.piston_start_x_m),
                "piston_final_x_m": float(sc[S_PISTON_X]),
                "piston_held_steps": int(sc[S_PISTON_HELD_STEPS])}

    def __init__(self, scene: Scene):
        self.scene = scene
        self.clock = clock = StageClock()  # set-up stages here; the run adds its own (runs.timing)
        self.sph_time_s = 0.0  # time in the compiled SPH steps of step(), the rest of it is the slide's coupling
        self.dx = scene.resolution.dx_m
        with clock.stage("slide path and body"):
            self.path = make_path(scene)
            self.body = make_body(scene, self.path) if scene.slide is not None else None
        with clock.stage("sound speed"):
            self.sound_speed = valley_sound_speed(scene, self.body, self.path)
        self.c0 = self.sound_speed["c0_mps"]
        self.work_on_water_J = 0.0  # work of the slide on the water: sum over steps of -Q_along ds (J/m)
        with clock.stage("particle build"):
            self.particles, self.slide_xi, self.slide_eta = build_valley_particles(scene, self.dx, self.c0,
                                                                                   self.path, self.body)
        with clock.stage("solver set-up"):
            p = self.particles
            solver_config = scene.solver
            if solver_config.walls.contact_distance_factor is None:
                # a moving slide squeezes water against the ground and its own faces: contact repulsion on
                solver_config = solver_config.model_copy(update={"walls": solver_config.walls.model_copy(
                    update={"contact_distance_factor": VALLEY_CONTACT_DISTANCE_FACTOR})})
            self.solver_config = solver_config
            end = scene.valley.absorbing_end
            damping = damping_zone(scene, end) if end is not None and end.damped else None
            piston, face = piston_absorber(scene, end, p) if end is not None and end.active else (None, None)
            self.params, self.options, self.h = build_scheme(
                solver_config, dx=self.dx, spacing=p.spacing, rho0=scene.water.density_kgm3, c0=self.c0,
                gravity=scene.gravity_mps2, water_depth=scene.water_depth_m, domain=p.domain, damping=damping,
                piston=piston)
            self.solver = WaterSolver(p.x, p.y, p.kind, p.mass, p.rho, p.body, self.params, self.options, vx=p.vx,
                                      vy=p.vy)
            if piston is not None:
                self.solver.start_piston(face)
                self.piston_start_x_m = face
        self.dynamics = None
        self.loads = None
        self.last_fluid_force = (0.0, 0.0, 0.0, 0.0)  # (Q_along, Q_normal, Fx, Fz) of the last step
        self.max_path_s = self.path.length_m
        if self.body is not None:
            with clock.stage("slide load table"):
                self.dynamics, self.loads = make_dynamics(scene, self.body, self.path,
                                                          min(0.25 * p.spacing, self.body.length_m / 100.0))
            self.max_path_s = self.path.length_m - self.body.length_m
            self.n_slide = int(np.count_nonzero(p.body == L.SLIDE_BODY))
            self.stopped_at_profile_end = False
            self._slide_index = np.ascontiguousarray(self.solver.body_particles(L.SLIDE_BODY), dtype=np.int64)
            self._slide_pids = self.solver.pid[self._slide_index].copy()
            self.slide_xi = np.ascontiguousarray(self.slide_xi, dtype=np.float64)
            self.slide_eta = np.ascontiguousarray(self.slide_eta, dtype=np.float64)
            # per-step buffers: the placement's factors, the particles' forces, the ground normals
            self._factor_rows = np.zeros((6, self.n_slide))
            self._particle_force = (np.zeros(self.n_slide), np.zeros(self.n_slide))
            self._normals = (np.zeros(self.n_slide), np.zeros(self.n_slide))
            self.place_slide()

    # ------------------------------------------------------------------ one step
    def slide_index(self):
        """Array positions of the slide's particles (pid order): kept from the last step, and found again only
        when something re-sorted the arrays since (a step does, and so does ``refresh_pressure``)."""
        if not same_particles(self.solver.pid, self._slide_index, self._slide_pids):
            self._slide_index = np.ascontiguousarray(self.solver.body_particles(L.SLIDE_BODY), dtype=np.int64)
        return self._slide_index

    def place_slide(self) -> None:
        """The slide's particles at the body's position, with their velocities and accelerations (compiled:
        the factors X, dX/ds, d2X/ds2 of each particle into a buffer kept for the step's force, then the chain
        rule), before a step."""
        d = self.dynamics
        f = self._factor_rows
        self.body.velocity_factors_into(self.slide_xi, self.slide_eta, d.position_m, f)
        set_path_motion(self.solver.fields, self.slide_index(), f, float(d.speed_mps), float(d.acceleration_mps2))

    def slide_normals(self, s):
        """Unit ground normal under each slide particle (rigid: the body's base normal), in buffers reused every
        step."""
        nx, nz = self._normals
        self.body.base_normals_into(self.slide_xi, s, nx, nz)
        return nx, nz

    def fluid_force_on_slide(self, s):
        """(Q_along, Q_normal, Fx, Fz): generalised fluid force along the path and along the ground normal,
        and the resultant, from the last step's rates (N per metre width); dX/ds from the last placement."""
        fx_i, fz_i = self._particle_force
        particle_forces(self.solver.fields, self.solver.rates, self.slide_index(), fx_i, fz_i)
        dxs, dzs = self._factor_rows[2], self._factor_rows[3]
        nx, nz = self.slide_normals(s)
        return (float(np.dot(fx_i, dxs) + np.dot(fz_i, dzs)), float(np.dot(fx_i, nx) + np.dot(fz_i, nz)),
                float(fx_i.sum()), float(fz_i.sum()))

    def step(self) -> float:
        """One SPH step and the slide's step over the same dt; returns dt (0 if the solver stopped)."""
        sv = self.solver
        if self.body is None:
            sv.advance(math.inf, max_steps=1)
            return sv.dt_s
        d = self.dynamics
        s_start = d.position_m
        self.place_slide()
        start = time.perf_counter()
        taken = sv.advance(math.inf, max_steps=1)
        self.sph_time_s += time.perf_counter() - start
        if taken == 0:
            return 0.0
        dt = sv.dt_s
        q_along, q_normal, fx, fz = self.fluid_force_on_slide(s_start)
        self.last_fluid_force = (q_along, q_normal, fx, fz)
        if not self.stopped_at_profile_end:
            d.step(dt, q_along, q_normal)
            self.work_on_water_J -= q_along * (min(d.position_m, self.max_path_s) - s_start)
            if d.position_m >= self.max_path_s:
                # the profile ends: the slide is held at its end (reported in the summary)
                self.stopped_at_profile_end = True
                d.position_m = self.max_path_s
                d.speed_mps = 0.0
                d.acceleration_mps2 = 0.0
        else:
            d.time_s += dt
        return dt
