"""A valley scene run: the coupled landslide and water, step by step, with the slide's time series, wave
gauges, run-up on the far bank, the maximum-elevation envelope, particle snapshots and the summary.

Every step checks that no fluid particle is inside the slide or below the ground (the largest counts are
reported; both must be 0).  Results are written also when the run stops early.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from landsurge.runs.answer import AnswerWatch
from landsurge.runs.coupling import CoupledLandslide
from landsurge.output.files import atomic_path, atomic_write_text, write_timeseries
from landsurge.scenes.schema import Scene
from landsurge.runs.simulation import DIAGNOSTIC_COLUMNS, Simulation, SpecifiedTimes, TimeInterval
from landsurge.sph import layout as L
from landsurge.sph.checks import count_fluid_in_cells, count_fluid_in_cells_and_polygon, count_fluid_in_polygon
from landsurge.sph.diagnostics import neighbour_counts
from landsurge.runs.wave_records import DEFINITION as WAVE_HEIGHT_DEFINITION
from landsurge.runs.wave_records import PEAK_AT_END_FRACTION, RUNUP_STATUS, highest_wave

# a surface particle counts for the water surface when this many fluid particles lie within 2 spacings
# (isolated splash droplets do not make a wave crest)
SURFACE_MIN_NEIGHBOURS = 4
# the maximum wave amplitude is taken where the still water is at least this fraction of the largest depth deep
WAVE_MIN_DEPTH_FRACTION = 0.2
# run-up: a fluid particle of the water body touches the bank when its centre is within this many spacings of the
# ground line (the film-thickness threshold: one and a half particle layers)
RUNUP_FILM_SPACINGS = 1.5
# the run-up has reached the top of the modelled far bank when its contact line comes within this many spacings
# of the crest's height (or water lies beyond the profile's last point)
OVERTOP_SPACINGS = 1.0
# the water speed's bulk: this percentile of the water's speeds at the output of the fastest particle
SPEED_PERCENTILE = 99.0


def connected_mask(x, z, spacing):
    """Particles of the water body: at least SURFACE_MIN_NEIGHBOURS fluid particles within 2 spacings."""
    if x.size == 0:
        return np.zeros(0, dtype=bool)
    counts = np.empty(x.size, dtype=np.int64)
    neighbour_counts(np.ascontiguousarray(x, dtype=np.float64), np.ascontiguousarray(z, dtype=np.float64),
                     2.0 * spacing, counts)
    return counts >= SURFACE_MIN_NEIGHBOURS


# the water surface in a bin is the top of the water column that rises without a gap from the bin's lowest water
# particle: a gap of more than this many spacings (air under a plunging jet, a splash sheet above the wave) ends
# the column, so a jet passing over a gauge is not read as the wave's crest (DualSPHysics' surface gauge scans up
# from the bottom in the same way, to the first point where the water's kernel mass falls below its limit)
SURFACE_GAP_SPACINGS = 2.0


def _column_tops(b, z, nbins, gap):
    """For bin indices ``b`` and heights ``z``: the highest z of the run that rises from each bin's lowest point
    with no step above ``gap`` (-inf for an empty bin)."""
    order = np.lexsort((z, b))
    b, z = b[order], z[order]
    new_bin = np.empty(b.size, dtype=bool)
    new_bin[0] = True
    new_bin[1:] = b[1:] != b[:-1]
    breaks = np.zeros(b.size, dtype=np.int64)
    breaks[1:] = (~new_bin[1:]) & (np.diff(z) > gap)
    total = np.cumsum(breaks)
    start = np.flatnonzero(new_bin)
    from_bottom = total - np.repeat(total[start], np.diff(np.append(start, b.size)))
    column = from_bottom == 0
    tops = np.full(nbins, -np.inf)
    np.maximum.at(tops, b[column], z[column])
    return tops


def surface_profile(x, z, ok, x0, width, nbins, gap=None):
    """Top of the connected water (mask ``ok``) in each x bin (NaN if dry): the highest particle of the bin that
    lies in the water column rising from the bottom with no vertical gap wider than ``gap`` (default
    SURFACE_GAP_SPACINGS bin widths); water above such a gap (a jet or splash over air) is not the surface.  The
    column is traced through the bin and its two neighbours (particles of a disordered column wander across bins
    one spacing wide, which would open false gaps in a single bin)."""
    top = np.full(nbins, np.nan)
    if x.size == 0:
        return top
    gap = SURFACE_GAP_SPACINGS * width if gap is None else gap
    b = np.floor((x[ok] - x0) / width).astype(np.int64)
    zz = z[ok]
    inside = (b >= 0) & (b < nbins)
    b, zz = b[inside], zz[inside]
    if b.size == 0:
        return top
    # the column's top in each bin's three-bin window, then the bin's own highest particle at or below it
    wide_b = np.concatenate([b - 1, b, b + 1])
    wide_z = np.concatenate([zz, zz, zz])
    keep = (wide_b >= 0) & (wide_b < nbins)
    cut = _column_tops(wide_b[keep], wide_z[keep], nbins, gap)
    own = zz <= cut[b] + 1e-12
    vals = np.full(nbins, -np.inf)
    np.maximum.at(vals, b[own], zz[own])
    top[np.isfinite(vals)] = vals[np.isfinite(vals)]
    return top


class ValleySimulation(Simulation):
    """Builds the coupled model of a valley scene and runs it to the end time."""

    def __init__(self, scene: Scene):
        self.scene = scene
        self.model = CoupledLandslide(scene)
        m = self.model
        self.clock = m.clock
        self.dx, self.c0, self.h = m.dx, m.c0, m.h
        self.particles, self.params, self.options, self.solver = m.particles, m.params, m.options, m.solver
        self.n_fluid = self.particles.n_fluid
        self.n_wall = self.particles.n_wall
        self.level = scene.valley.water_level_m
        sp = self.particles.spacing
        profile = np.asarray(scene.valley.model_profile_m, dtype=float)
        xs, zs = profile[:, 0], profile[:, 1]
        self.x0 = float(xs.min())
        self.nbins = max(int(math.ceil((xs.max() - xs.min()) / sp)), 1)
        self.bin_x = self.x0 + (np.arange(self.nbins) + 0.5) * sp
        # the far bank: beyond the last lowest point of the profile, up to the profile's last point (its crest)
        self.far_bank_x = float(xs[np.flatnonzero(zs == zs.min())[-1]])
        self.far_crest = None if scene.valley.absorbing_end is not None else (float(xs[-1]), float(zs[-1]))
        self._overtopping = {"first_time_s": None, "max_particles_beyond": 0, "max_z_beyond_m": None}
        self._fastest = {"speed_mps": 0.0, "time_s": None, "x_m": None, "z_m": None, "bulk_mps": None}
        _, gx, gz, _, _ = m.path.sample(0.05 * sp)
        order = np.argsort(gx, kind="stable")
        self._ground_x, self._ground_z = gx[order], gz[order]
        self._build_ground_cells()

    # ------------------------------------------------------------------ measurements
    def ground_z(self, x):
        return np.interp(x, self._ground_x, self._ground_z)

    def fluid_xz(self):
        s = self.solver
        f = s.kind == L.FLUID
        return s.fields[L.F_X, f], s.fields[L.F_Y, f]

    def count_inside_slide(self) -> int:
        """Fluid particles whose centre lies inside the slide's outline (compiled, over the solver's arrays)."""
        if self.model.body is None:
            return 0
        # the soil outline is curved: 32 points per edge keep the polygon within 1e-3 dx of it
        ox, oz = self.model.body.outline(self.model.dynamics.position_m, 32)
        s = self.solver
        return int(count_fluid_in_polygon(s.fields, s.kind, np.ascontiguousarray(ox, dtype=np.float64),
                                          np.ascontiguousarray(oz, dtype=np.float64)))

    def _build_ground_cells(self):
        """The discretised ground: the square cell of side dx around each ground wall particle (on the water's
        lattice, so the cells tile the solid staircase exactly); a fluid centre inside one has entered the
        ground.  Other lattices: within half a spacing (max-norm) of a ground particle."""
        p = self.particles
        sp = p.spacing
        ground = (p.kind == L.WALL) & (p.body == 0)
        gx, gz = p.x[ground], p.y[ground]
        self._cell_origin = (gx.min() - 0.5 * sp, gz.min() - 0.5 * sp)
        ix = np.rint((gx - self._cell_origin[0]) / sp - 0.5).astype(np.int64)
        iz = np.rint((gz - self._cell_origin[1]) / sp - 0.5).astype(np.int64)
        on_lattice = np.allclose(self._cell_origin[0] + (ix + 0.5) * sp, gx, atol=1e-6 * sp) and \
            np.allclose(self._cell_origin[1] + (iz + 0.5) * sp, gz, atol=1e-6 * sp)
        if on_lattice and self.scene.solver.lattice == "square":
            grid = np.zeros((ix.max() + 1, iz.max() + 1), dtype=bool)
            grid[ix, iz] = True
            self._ground_cells = grid
            self._ground_tree = None
        else:
            self._ground_cells = None
            self._ground_tree = cKDTree(np.column_stack([gx, gz]))

    def count_below_ground(self) -> int:
        """Fluid particles whose centre lies inside the discretised ground (see _build_ground_cells)."""
        sp = self.particles.spacing
        if self._ground_cells is None:
            x, z = self.fluid_xz()
            d, _ = self._ground_tree.query(np.column_stack([x, z]), p=np.inf, distance_upper_bound=0.5 * sp)
            return int(np.count_nonzero(np.isfinite(d)))
        s = self.solver
        return int(count_fluid_in_cells(s.fields, s.kind, self._ground_cells, self._cell_origin[0],
                                        self._cell_origin[1], sp))

    def sample_gauges(self, top, x, z, connected):
        """Surface elevation above still water at each gauge (from the surface profile), and the run-up."""
        sp = self.particles.spacing
        values = {}
        for g in self.scene.gauges:
            k = int(np.clip((g.x_m - self.x0) / sp, 0, self.nbins - 1))
            lo, hi = max(k - 1, 0), min(k + 2, self.nbins)
            window = top[lo:hi]
            values[f"{g.name}_m"] = float(np.nanmax(window) + 0.5 * sp - self.level) if np.isfinite(window).any() \
                else math.nan
        values["runup_m"] = self.runup(x, z, connected)
        return values

    def runup(self, x, z, connected) -> float:
        """Height above still water of the water's contact line on the far bank: the top (centre + half a spacing)
        of the highest fluid particle of the water body (``connected``, no isolated droplets) within
        RUNUP_FILM_SPACINGS of the ground, between the bank's toe and the profile's last point (water beyond it
        has gone over the modelled bank: see track_overtopping)."""
        sp = self.particles.spacing
        near = connected & (x > self.far_bank_x) & (z - self.ground_z(x) < RUNUP_FILM_SPACINGS * sp)
        if self.far_crest is not None:
            near &= x <= self.far_crest[0]
        if not near.any():
            return math.nan
        return float(z[near].max() + 0.5 * sp - self.level)

    def track_overtopping(self, x, z, runup_m) -> None:
        """Whether the water has reached the top of the modelled far bank at this output: fluid beyond the
        profile's last point, or the contact line within OVERTOP_SPACINGS of the crest's height."""
        if self.far_crest is None:
            return
        x_end, z_end = self.far_crest
        beyond = x > x_end
        n = int(np.count_nonzero(beyond))
        top = math.isfinite(runup_m) and runup_m >= z_end - self.level - OVERTOP_SPACINGS * self.particles.spacing
        state = self._overtopping
        if (n or top) and state["first_time_s"] is None:
            state["first_time_s"] = self.solver.time_s
        if n:
            state["max_particles_beyond"] = max(state["max_particles_beyond"], n)
            z_max = float(z[beyond].max())
            state["max_z_beyond_m"] = z_max if state["max_z_beyond_m"] is None else max(state["max_z_beyond_m"], z_max)

    def track_fastest_water(self) -> None:
        """The fastest water particle of the run so far (speed, time, place) and the bulk speed beside it (the
        SPEED_PERCENTILE percentile of the water's speeds at that output), so that a report can say whether a
        speed far above the slide's is a thin jet or the wave itself."""
        s = self.solver
        f = s.kind == L.FLUID
        if not f.any():
            return
        speed = np.hypot(s.fields[L.F_VX, f], s.fields[L.F_VY, f])
        k = int(np.argmax(speed))
        if speed[k] > self._fastest["speed_mps"]:
            self._fastest.update(speed_mps=float(speed[k]), time_s=s.time_s, x_m=float(s.fields[L.F_X, f][k]),
                                 z_m=float(s.fields[L.F_Y, f][k]),
                                 bulk_mps=float(np.percentile(speed, SPEED_PERCENTILE)))

    def slide_row(self) -> dict:
        m = self.model
        d = m.dynamics
        s = d.position_m
        rec = d.record()
        fx, fz = m.body.front_point(s)
        cx, cz = m.body.centroid(s)
        loads = m.loads(s)
        q = m.last_fluid_force
        row = {"time_s": d.time_s, "s_m": s - self.scene.slide.start_s_m, "front_x_m": float(fx),
               "front_z_m": float(fz), "centre_x_m": cx, "centre_z_m": cz, "v_mps": d.speed_mps,
               "a_mps2": d.acceleration_mps2,
               "submerged_fraction": loads.submerged_area_m2 / max(loads.area_m2, 1e-300)}
        for key in ("gravity_N", "buoyancy_N", "drag_N", "added_mass_N", "friction_N", "normal_N",
                    "fluid_along_N", "fluid_normal_N", "net_N"):
            row[key.replace("_N", "_N_per_m")] = rec.get(key, 0.0)
        row["sph_force_x_N_per_m"], row["sph_force_z_N_per_m"] = q[2], q[3]
        row["sph_force_along_N_per_m"] = q[0]
        row["work_on_water_J_per_m"] = m.work_on_water_J
        return row

    # ------------------------------------------------------------------ what a valley run records
    # (the run loop is Simulation.run's; these are the callbacks, checks and writers it attaches)
    @property
    def steps_one_at_a_time(self) -> bool:
        """A slide moves with the water every step (its coupling is a Python call per step)."""
        return self.model.body is not None

    def _start_records(self) -> None:
        scene, m = self.scene, self.model
        self.columns = {"time_s": [], **{f"{g.name}_m": [] for g in scene.gauges}, "runup_m": []}
        self.energy_series = []
        self.diagnostics = {name: [] for name in DIAGNOSTIC_COLUMNS}
        self.slide_rows = [] if m.body is not None else None
        self.diagnostics["wave_energy_J_per_m"] = []
        self.surface_rows = []
        self._open_bins = self._open_water_bins()
        t = scene.time
        self.answer = AnswerWatch(energy_fraction=t.stop_energy_fraction, recede_fraction=t.stop_runup_recede_fraction,
                                  spacing_m=self.particles.spacing, has_slide=m.body is not None,
                                  far_bank=self.far_crest is not None) if t.stop == "answer_known" else None
        self.envelope = np.full(self.nbins, -np.inf)
        self.envelope_t = np.full(self.nbins, np.nan)
        self.frames = _FrameRecorder(self.solver, self.particles.spacing) if scene.output.animation_frames > 0 \
            else None
        self.track = {"max_speed": 0.0, "t_max_speed": 0.0, "max_acc": 0.0, "impact_speed": None,
                      "impact_time": None, "inside": 0, "below": 0, "max_distance": 0.0,
                      "first_inside": None, "first_below": None}
        if m.body is not None and self._slide_touches_water():
            self.track["impact_speed"], self.track["impact_time"] = m.dynamics.speed_mps, m.dynamics.time_s

    def _callbacks(self, out_dir, snapshots) -> list:
        """In this order whenever due: the outputs (gauges, run-up, surface, envelope, energy, diagnostics, the
        slide's row), the animation frames, the VTK snapshots, the snapshots at the scene's named times."""
        scene = self.scene
        t_end = scene.time.t_end_s
        out = [(TimeInterval(scene.time.output_interval_s), self._record_output, "outputs")]
        if self.frames is not None:
            out.append((TimeInterval(t_end / max(scene.output.animation_frames, 1)), lambda _t: self.frames.add(),
                        "animation frames"))
        vtk = self._vtk_writer(out_dir, snapshots)
        if vtk is not None:
            out.append((TimeInterval(scene.output.snapshot_interval_s), lambda _t: self._snapshot(vtk),
                        "VTK snapshots"))
        snap_times = [t for t in scene.output.snapshot_times_s if 0.0 <= t <= t_end]
        if snap_times:
            snap_dir = out_dir / "snapshots"
            snap_dir.mkdir(exist_ok=True)
            out.append((SpecifiedTimes(snap_times), lambda t: self._snapshot_npz(snap_dir, t), "npz snapshots"))
        return out

    def _advance(self, t_next: float) -> int:
        """With a slide: one coupled step (the slide moves with the water's force on it).  Without: no slide, no
        slide work: the compiled loop runs to the next due time in one call (the same steps as one at a time)."""
        if self.model.body is None:
            return super()._advance(t_next)
        return 1 if self.model.step() > 0.0 else 0

    def _account_advances(self, run_time: float) -> None:
        """The advances' time in the clock: with a slide, the compiled SPH steps and the rest of each coupled step
        (placing the slide, the water's force on it, its equation of motion)."""
        n = self.solver.n_steps
        if self.model.body is None:
            self.clock.add("SPH steps", run_time, n)
            return
        self.clock.add("SPH steps", self.model.sph_time_s, n)
        self.clock.add("slide coupling", run_time - self.model.sph_time_s, n)

    def _after_advance(self) -> None:
        """The leak checks after each advance (each step with a slide, each output without): water below the
        ground, and with a slide water inside it, and the slide's extremes."""
        track = self.track
        if self.model.body is not None and self._ground_cells is not None:
            below, inside = self._count_leaks()
        else:
            below, inside = self.count_below_ground(), None
        if below and track["first_below"] is None:
            track["first_below"] = self.solver.time_s
        track["below"] = max(track["below"], below)
        if self.model.body is not None:
            self._track_slide(track, inside)

    def _count_leaks(self) -> tuple[int, int]:
        """(fluid below the ground, fluid inside the slide) in one compiled pass: the counts of
        :meth:`count_below_ground` and :meth:`count_inside_slide`."""
        ox, oz = self.model.body.outline(self.model.dynamics.position_m, 32)
        s = self.solver
        below, inside = count_fluid_in_cells_and_polygon(
            s.fields, s.kind, self._ground_cells, self._cell_origin[0], self._cell_origin[1], self.particles.spacing,
            np.ascontiguousarray(ox, dtype=np.float64), np.ascontiguousarray(oz, dtype=np.float64))
        return int(below), int(inside)

    def _run_summary(self) -> dict:
        m, track = self.model, self.track
        out = {"solver": m.solver_config.model_dump(mode="json")}
        if self.answer is not None:
            out.update(self.answer.summary(self.scene.time.t_end_s, self.solver.time_s))
        out.update(self._wave_summary(self.columns, self.envelope, self.envelope_t))
        out["fluid_particles_below_ground"] = track["below"]
        out["first_time_fluid_below_ground_s"] = track["first_below"]
        out["n_slide_particles"] = int(getattr(m, "n_slide", 0))
        out.update(m.sound_speed)  # c0 and why (raised for a fast slide: coupling.valley_sound_speed)
        if m.body is not None:
            out.update(self._slide_summary(track))
        return out

    def _write_results(self, out_dir) -> None:
        """slide.csv/.xlsx, envelope.csv, surface.npz/.csv and frames.npz."""
        rows = self.slide_rows
        if rows:
            write_timeseries(out_dir, {k: np.array([r[k] for r in rows], dtype=float) for k in rows[0]}, stem="slide")
        valid = np.isfinite(self.envelope)
        frame = pd.DataFrame({"x_m": self.bin_x[valid], "max_elevation_m": self.envelope[valid],
                              "time_of_max_s": self.envelope_t[valid]})
        atomic_write_text(out_dir / "envelope.csv", frame.to_csv(index=False, lineterminator="\n"))
        self._write_surface(out_dir, np.asarray(self.columns["time_s"], dtype=float), self.surface_rows)
        if self.frames is not None:
            self.frames.write(out_dir / "frames.npz")

    def _record_output(self, _t_nominal=None) -> None:
        top = self._record_valley(self.columns, self.diagnostics, self.energy_series, self.slide_rows)
        valid = np.isfinite(top)
        elev = top + 0.5 * self.particles.spacing - self.level
        better = valid & (elev > self.envelope)
        self.envelope[better] = elev[better]
        self.envelope_t[better] = self.solver.time_s
        self.surface_rows.append(np.where(valid, top + 0.5 * self.particles.spacing, np.nan))
        if self.live is not None:
            self.live.update(self, self.columns)

    def _slide_touches_water(self) -> bool:
        _, oz = self.model.body.outline(self.model.dynamics.position_m, 8)
        return float(np.min(oz)) <= self.level

    def _track_slide(self, track, inside=None):
        d = self.model.dynamics
        speed = abs(d.speed_mps)
        if speed > track["max_speed"]:
            track["max_speed"], track["t_max_speed"] = speed, d.time_s
        track["max_acc"] = max(track["max_acc"], abs(d.acceleration_mps2))
        track["max_distance"] = max(track["max_distance"], d.position_m - self.scene.slide.start_s_m)
        if track["impact_speed"] is None and self._slide_touches_water():
            track["impact_speed"], track["impact_time"] = speed, d.time_s
        if inside is None:
            inside = self.count_inside_slide()
        if inside and track["first_inside"] is None:
            track["first_inside"] = d.time_s
        track["inside"] = max(track["inside"], inside)

    def _record_valley(self, columns, diagnostics, energy_series, slide_rows):
        s = self.solver
        x, z = self.fluid_xz()
        connected = connected_mask(x, z, self.particles.spacing)
        top = surface_profile(x, z, connected, self.x0, self.particles.spacing, self.nbins)
        columns["time_s"].append(s.time_s)
        values = self.sample_gauges(top, x, z, connected)
        for name, value in values.items():
            columns[name].append(value)
        self.track_overtopping(x, z, values["runup_m"])
        self.track_fastest_water()
        energy = self.energy()
        energy_series.append(energy)
        self._append_diagnostics(diagnostics, energy)
        wave_energy = self.wave_energy(x, top)
        diagnostics["wave_energy_J_per_m"].append(wave_energy)
        if slide_rows is not None:
            slide_rows.append(self.slide_row())
        if self.answer is not None:
            self._watch_answer(wave_energy, values["runup_m"])
        return top

    def _open_water_bins(self):
        """The x bins of the open water, where the wave amplitude is measured (see _wave_summary)."""
        ok = self.level - self.ground_z(self.bin_x) >= WAVE_MIN_DEPTH_FRACTION * self.scene.water_depth_m
        end = self.scene.valley.absorbing_end
        if end is not None:
            ok &= self.bin_x < end.damping_start_x_m
        return ok

    def wave_energy(self, x, top) -> float:
        """The waves' energy in the open water (J per metre width): the kinetic energy of the water particles
        over its bins and the surface's potential energy 1/2 rho g sum eta^2 dx over them (eta from the surface
        profile ``top``; water at rest has neither)."""
        s = self.solver
        sp = self.particles.spacing
        f = s.kind == L.FLUID
        b = np.floor((x - self.x0) / sp).astype(np.int64)
        inside = (b >= 0) & (b < self.nbins)
        mine = np.zeros(x.size, dtype=bool)
        mine[inside] = self._open_bins[b[inside]]
        vx, vy, mass = s.fields[L.F_VX, f], s.fields[L.F_VY, f], s.fields[L.F_MASS, f]
        kinetic = 0.5 * float(np.sum(mass[mine] * (vx[mine] ** 2 + vy[mine] ** 2)))
        eta = top[self._open_bins] + 0.5 * sp - self.level
        eta = eta[np.isfinite(eta)]
        potential = 0.5 * self.scene.water.density_kgm3 * self.scene.gravity_mps2 * float(np.sum(eta * eta)) * sp
        return kinetic + potential

    def _watch_answer(self, wave_energy, runup_m) -> None:
        """time.stop: answer_known: ask the loop to stop at the first output where the answer is known."""
        m, track = self.model, self.track
        slide = {}
        if m.body is not None:
            slide = dict(slide_speed=abs(m.dynamics.speed_mps), slide_max_speed=track["max_speed"],
                         slide_at_end=m.stopped_at_profile_end, slide_in_water=self._slide_touches_water(),
                         slide_has_entered=track["impact_time"] is not None)
        if self.answer.update(self.solver.time_s, wave_energy=wave_energy, runup_m=runup_m, **slide):
            self.stop_requested = True

    def _write_surface(self, out_dir, times, rows):
        """surface.npz (time_s, x_m, z_m[t, x], level_m) and surface.csv (time_s, then one column per x bin):
        the top of the connected water body in each bin of one spacing at every output time (NaN: dry)."""
        z = np.vstack(rows) if rows else np.zeros((0, self.nbins))
        with atomic_path(out_dir / "surface.npz") as tmp:
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, time_s=times[:len(z)], x_m=self.bin_x, z_m=z, level_m=self.level)
        frame = pd.DataFrame(z, columns=[f"z_at_x_{x:.6g}_m" for x in self.bin_x])
        frame.insert(0, "time_s", times[:len(z)])
        atomic_write_text(out_dir / "surface.csv", frame.to_csv(index=False, lineterminator="\n",
                                                                float_format="%.6g"))

    def _snapshot_npz(self, snap_dir, t_nominal):
        s = self.solver
        keep = s.kind != L.REMOVED
        f = s.fields
        with atomic_path(snap_dir / f"t_{t_nominal:08.3f}s.npz") as tmp:
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, time_s=s.time_s, x=f[L.F_X, keep], z=f[L.F_Y, keep],
                                    speed=np.hypot(f[L.F_VX, keep], f[L.F_VY, keep]), kind=s.kind[keep],
                                    body=s.body[keep], pressure=f[L.F_P, keep])

    def _wave_summary(self, columns, envelope, envelope_t) -> dict:
        # the wave amplitude is measured over open water: where the still-water depth is at least
        # WAVE_MIN_DEPTH_FRACTION of the largest depth H.  Nearer the shores the water's height above the level
        # is the swash of a breaking or running-up wave (run-up, reported separately), not its amplitude.
        min_depth = WAVE_MIN_DEPTH_FRACTION * self.scene.water_depth_m
        valid = np.isfinite(envelope) & (self.level - self.ground_z(self.bin_x) >= min_depth)
        end = self.scene.valley.absorbing_end
        if end is not None:  # the damping zone is not open water
            valid &= self.bin_x < end.damping_start_x_m
        out = {"max_wave_amplitude_m": None, "time_of_max_wave_amplitude_s": None, "x_of_max_wave_amplitude_m": None,
               "wave_amplitude_min_depth_m": min_depth}
        if valid.any():
            k = int(np.argmax(np.where(valid, envelope, -np.inf)))
            out.update(max_wave_amplitude_m=float(envelope[k]), time_of_max_wave_amplitude_s=float(envelope_t[k]),
                       x_of_max_wave_amplitude_m=float(self.bin_x[k]))
        times = np.asarray(columns["time_s"], dtype=float)
        out.update(self._wave_heights(times, columns))
        runup = np.asarray(columns["runup_m"], dtype=float)
        # beyond an absorbing end the far bank is not modelled, so there is no run-up to report
        ok = np.isfinite(runup) & (end is None)
        out["max_runup_m"] = float(runup[ok].max()) if ok.any() else None
        if end is not None:
            out.update(far_bank_modelled=False, absorbing_end_x_m=end.x_m,
                       damping_zone_start_x_m=end.damping_start_x_m, absorbing_end_active=end.active)
            if end.active:
                out.update(self.model.piston_state())
        out["time_of_max_runup_s"] = float(times[ok][np.argmax(runup[ok])]) if ok.any() else None
        out.update(self._runup_status(times[ok], runup[ok]))
        fast = self._fastest
        out.update(max_water_speed_mps=fast["speed_mps"] if fast["time_s"] is not None else None,
                   time_of_max_water_speed_s=fast["time_s"], x_of_max_water_speed_m=fast["x_m"],
                   z_of_max_water_speed_m=fast["z_m"], water_speed_p99_at_max_mps=fast["bulk_mps"])
        return out

    def _wave_heights(self, times, columns) -> dict:
        """One-wave heights at each gauge (landsurge.runs.wave_records: a crest and the trough after it), the highest
        of them, and each record's elevation range (maximum minus minimum, which may take two waves' extremes)."""
        detail = {g.name: highest_wave(times, columns[f"{g.name}_m"], self.particles.spacing)
                  for g in self.scene.gauges}
        heights = {name: d["height_m"] for name, d in detail.items()}
        found = {name: h for name, h in heights.items() if h is not None}
        best = max(found, key=found.get) if found else None
        # a gauge the slide's body passes under records the water it pushes ahead and draws down as it passes,
        # not a wave that travels: the highest wave of the other gauges is reported beside the headline
        swept = self._slide_swept_x()
        over = [g.name for g in self.scene.gauges if swept is not None and swept[0] <= g.x_m <= swept[1]]
        beyond = {name: h for name, h in found.items() if name not in over}
        far = max(beyond, key=beyond.get) if beyond else None
        return {"max_wave_height_m": found[best] if best else None, "max_wave_height_gauge": best,
                "time_of_max_wave_height_crest_s": detail[best]["crest_time_s"] if best else None,
                "wave_height_definition": WAVE_HEIGHT_DEFINITION, "wave_height_by_gauge_m": heights,
                "highest_wave_by_gauge": detail,
                "elevation_range_by_gauge_m": {name: d["elevation_range_m"] for name, d in detail.items()},
                "slide_swept_x_m": list(swept) if swept is not None else None, "wave_gauges_over_slide": over,
                "max_wave_height_beyond_slide_m": beyond[far] if far else None,
                "max_wave_height_beyond_slide_gauge": far}

    def _slide_swept_x(self):
        """[x_min, x_max] that the slide's body covered during the run: its outline at the start and at the
        farthest position it reached (the path runs one way in x, so the positions between lie inside); None
        without a slide."""
        rows = self.slide_rows
        if not rows or self.model.body is None:
            return None
        start = self.scene.slide.start_s_m
        farthest = start + max(row["s_m"] for row in rows)
        xs = np.concatenate([np.asarray(self.model.body.outline(q)[0], dtype=float) for q in (start, farthest)])
        return float(xs.min()), float(xs.max())

    def _runup_status(self, times, runup) -> dict:
        """What max_runup_m is (RUNUP_STATUS): a peak, a lower bound cut off by the end of the modelled bank, a
        value still rising at the end of the run (its largest value in the last PEAK_AT_END_FRACTION of the run,
        above the largest before by more than half a particle spacing, the record's resolution), or none; with
        the crest and the overtopping record."""
        state = self._overtopping
        out = {"far_bank_crest_x_m": None, "far_bank_crest_above_level_m": None,
               "overtopping_first_time_s": state["first_time_s"],
               "fluid_particles_beyond_far_bank_max": state["max_particles_beyond"],
               "max_z_beyond_far_bank_m": state["max_z_beyond_m"]}
        if self.far_crest is None:
            status = "not_modelled"
        else:
            out.update(far_bank_crest_x_m=self.far_crest[0], far_bank_crest_above_level_m=self.far_crest[1] - self.level)
            late = times >= (1.0 - PEAK_AT_END_FRACTION) * self.solver.time_s
            if state["first_time_s"] is not None:
                status = "overtopped"
            elif runup.size == 0:
                status = "no_water"
            elif late.any() and (not (~late).any() or
                                 runup[late].max() > runup[~late].max() + 0.5 * self.particles.spacing):
                status = "not_peaked"
            else:
                status = "ok"
        out["runup_status"] = status
        out["runup_status_meaning"] = RUNUP_STATUS[status]
        return out

    def _slide_summary(self, track) -> dict:
        m = self.model
        d = m.dynamics
        return {
            "slide_mode": self.scene.slide.mode,
            "slide_kind": self.scene.slide.kind,
            "max_slide_speed_mps": track["max_speed"],
            "time_of_max_slide_speed_s": track["t_max_speed"],
            "max_slide_acceleration_mps2": track["max_acc"],
            "slide_distance_m": track["max_distance"],
            "impact_speed_mps": track["impact_speed"],
            "impact_time_s": track["impact_time"],
            "fluid_particles_inside_slide": track["inside"],
            "first_time_fluid_inside_slide_s": track["first_inside"],
            "slide_mass_kg_per_m": m.body.mass_kg,
            "slide_area_initial_m2": m.body.area_at(self.scene.slide.start_s_m),
            "slide_area_final_m2": m.body.area_at(d.position_m),
            "slide_energy_budget_error": d.energy_budget_error(),
            "slide_stopped_at_profile_end": m.stopped_at_profile_end,
            "slide_work_on_water_J_per_m": m.work_on_water_J,
        }


class _FrameRecorder:
    """Animation frames of the moving particles (fluid and slide; removed ones left out), concatenated with
    offsets, positions as float32 and speeds as float16; the static ground particles are stored once."""

    def __init__(self, solver, spacing):
        self.solver, self.spacing = solver, float(spacing)
        ground = (solver.kind == L.WALL) & (solver.body == 0)
        self.ground_x = solver.fields[L.F_X, ground].astype(np.float32)
        self.ground_z = solver.fields[L.F_Y, ground].astype(np.float32)
        self.times, self.parts = [], []

    def add(self):
        s = self.solver
        f = s.fields
        moving = (s.kind == L.FLUID) | ((s.kind == L.WALL) & (s.body > 0))
        self.times.append(s.time_s)
        self.parts.append((f[L.F_X, moving].astype(np.float32), f[L.F_Y, moving].astype(np.float32),
                           np.hypot(f[L.F_VX, moving], f[L.F_VY, moving]).astype(np.float16),
                           s.kind[moving].astype(np.int8), s.body[moving].astype(np.int16)))

    def write(self, path):
        sizes = [len(p[0]) for p in self.parts]
        offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        cat = [np.concatenate([p[k] for p in self.parts]) if self.parts else np.zeros(0) for k in range(5)]
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, time_s=np.asarray(self.times), offsets=offsets, x=cat[0], z=cat[1],
                                    speed=cat[2], kind=cat[3], body=cat[4], ground_x=self.ground_x,
                                    ground_z=self.ground_z, spacing_m=self.spacing)
