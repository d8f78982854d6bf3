"""The water model: particle arrays + scheme + compiled time loop.  Knows nothing of files.

A landslide (or any moving wall) plugs in through :meth:`WaterSolver.set_wall_motion` (positions,
velocities and accelerations of a body's wall particles, set before a step) and
:meth:`WaterSolver.body_forces` (the fluid force on each body after the step); a run's slide sets its
particles' motion and reads their forces through the compiled :func:`landsurge.sph.engine.set_path_motion` and
:func:`landsurge.sph.engine.particle_forces` instead, one call each per step.
"""
from __future__ import annotations

import time

import numpy as np

from landsurge.sph import layout as L
from landsurge.sph.cells import build_neighbour_list, sort_by_cell
from landsurge.sph.layout import (N_SCALARS, S_DT, S_LIST_BUILDS, S_LIST_NEEDED, S_LIST_VALID, S_MAX_DENSITY_DEVIATION,
                                  S_MAX_DENSITY_ERROR, S_MAX_DENSITY_ERROR_PARTICLE, S_MAX_DENSITY_ERROR_TIME,
                                  S_MAX_DENSITY_ERROR_X, S_MAX_DENSITY_ERROR_Y, S_REMOVED, S_STATUS, S_STATUS_PARTICLE,
                                  S_STEP, S_TIME)
from landsurge.sph.absorbers import reset_piston_wave
from landsurge.sph.engine import body_forces, run_steps
from landsurge.sph.rates import evaluate


class WaterSolver:
    """2D WCSPH water with walls; ``advance`` runs compiled steps, Python only between calls."""

    def __init__(self, x, y, kind, mass, rho, body, params, options, vx=None, vy=None):
        n = x.size
        self.params = np.ascontiguousarray(params, dtype=np.float64)
        self.options = np.ascontiguousarray(options, dtype=np.int64)
        self.fields = np.zeros((L.N_FIELDS, n))
        self.fields[L.F_X] = x
        self.fields[L.F_Y] = y
        self.fields[L.F_MASS] = mass
        self.fields[L.F_RHO] = rho
        if vx is not None:
            self.fields[L.F_VX] = vx
        if vy is not None:
            self.fields[L.F_VY] = vy
        self.kind = np.ascontiguousarray(kind, dtype=np.int64).copy()
        self.body = np.ascontiguousarray(body, dtype=np.int64).copy()
        self.pid = np.arange(n, dtype=np.int64)
        self.rates = np.zeros((L.N_RATES, n))
        self.pack = np.zeros((n, L.N_PACK))  # the pair loop's packed copy (rates.wendland_fluid_pairs)
        self.sort_scratch = np.zeros((L.N_SORTED_FIELDS_GRADIENTS, n))
        self.int_scratch = np.zeros(n, dtype=np.int64)
        self.work = np.zeros(n)
        self.flags = np.zeros(n, dtype=np.int64)
        ncell = int(self.options[L.O_NCX] * self.options[L.O_NCY])
        self.cell_start = np.zeros(ncell, dtype=np.int64)
        self.cell_end = np.zeros(ncell, dtype=np.int64)
        self.cell_fluid = np.zeros(ncell, dtype=np.int64)
        self.order = np.arange(n, dtype=np.int64)
        self.nbr = np.zeros((n, self.initial_list_width()), dtype=np.int32)
        self.nbr_fluid = np.zeros(n, dtype=np.int32)
        self.nbr_wall = np.zeros(n, dtype=np.int32)
        self.scalars = np.zeros(N_SCALARS)
        self.n_bodies = int(self.body.max()) if n else 0
        self.compile_time_s = 0.0
        self.n_fluid_initial = int(np.count_nonzero(self.kind == L.FLUID))

    # ------------------------------------------------------------------ running
    def initial_list_width(self) -> int:
        """Room per neighbour list: 1.3 times the particles in the lists' disc of radius 2h + skin at the fluid's
        area per particle (m / rho0: dx^2 on a square lattice, dx^2 / 2 on the staggered one), + 16 (widened
        during the run if some particle ever has more neighbours; limits.list_bytes_per_particle prices the
        same width)."""
        fluid = self.kind == L.FLUID
        area = float(np.median(self.fields[L.F_MASS, fluid])) / self.params[L.P_RHO0] if fluid.any() else 0.0
        if not area > 0.0:
            return 64
        radius = 2.0 * self.params[L.P_H] + self.params[L.P_SKIN]
        return int(1.3 * np.pi * radius * radius / area) + 16

    def _run(self, t_stop: float, max_steps: int) -> int:
        """One call of the compiled loop (it may stop early for wider lists: see :meth:`advance`)."""
        return int(run_steps(self.fields, self.kind, self.body, self.pid, self.rates, self.pack, self.sort_scratch,
                             self.int_scratch, self.work, self.flags, self.cell_start, self.cell_end,
                             self.cell_fluid, self.order, self.nbr, self.nbr_fluid, self.nbr_wall, self.params,
                             self.options, self.scalars, float(t_stop), int(max_steps)))

    def compile(self) -> float:
        """Compile (or load from cache) the time loop on a copy of the state; returns seconds taken."""
        start = time.perf_counter()
        saved = self.fields.copy(), self.kind.copy(), self.body.copy(), self.pid.copy(), self.scalars.copy()
        self._run(0.0, 1)
        self.fields[...], self.kind[...], self.body[...], self.pid[...], self.scalars[...] = saved
        self.refresh_pressure()
        self.compile_time_s = time.perf_counter() - start
        return self.compile_time_s

    def advance(self, t_stop: float, max_steps: int = 2**62) -> int:
        """Run compiled steps until time t_stop or max_steps; returns steps taken.  Where a neighbour list
        needs more room than it has, the loop stops before that step; the lists are widened and it goes on."""
        taken = 0
        while True:
            taken += self._run(t_stop, max_steps - taken)
            needed = int(self.scalars[S_LIST_NEEDED])
            if needed <= self.nbr.shape[1]:
                return taken
            self._widen_lists(needed)
            self.scalars[S_LIST_NEEDED] = 0.0
            self.scalars[S_LIST_VALID] = 0.0

    def _widen_lists(self, needed: int) -> None:
        """Room for ``needed`` neighbours per particle, and a quarter more."""
        self.nbr = np.zeros((self.fields.shape[1], int(1.25 * needed) + 8), dtype=np.int32)

    @property
    def list_builds(self) -> int:
        """Neighbour-list builds (each with a cell sort) so far."""
        return int(self.scalars[S_LIST_BUILDS])

    def refresh_pressure(self) -> None:
        """Sort, then evaluate pressures and rates at the current state (for probes and snapshots)."""
        p = self.params
        o = self.options
        n_active = sort_by_cell(self.fields[L.F_X], self.fields[L.F_Y], self.kind, p[L.P_XMIN], p[L.P_YMIN],
                                p[L.P_CELL], o[L.O_NCX], o[L.O_NCY], self.order, self.cell_start, self.cell_end)
        self.fields[:, :] = self.fields[:, self.order]
        self.kind[:] = self.kind[self.order]
        self.body[:] = self.body[self.order]
        self.pid[:] = self.pid[self.order]
        self.fields[L.F_DRY] = 0.0  # every wall particle's sums are evaluated here
        while True:
            largest = build_neighbour_list(self.fields[L.F_X], self.fields[L.F_Y], self.kind, self.fields[L.F_DRY],
                                           n_active, 2.0 * p[L.P_H] + p[L.P_SKIN], p[L.P_XMIN], p[L.P_YMIN],
                                           p[L.P_CELL], o[L.O_NCX], o[L.O_NCY], o[L.O_CELL_REACH], self.cell_start,
                                           self.cell_end, self.nbr, self.nbr_fluid, self.nbr_wall)
            if largest <= self.nbr.shape[1]:
                break
            self._widen_lists(largest)
        evaluate(self.fields, self.kind, n_active, self.nbr, self.nbr_fluid, self.nbr_wall, p, o, self.rates,
                 self.pack)
        self.scalars[S_LIST_VALID] = 0.0  # the arrays were re-sorted: the next step builds its lists again

    # ------------------------------------------------------------------ coupling
    def body_particles(self, body_id) -> np.ndarray:
        """Current array positions of a body's wall particles, in increasing particle-id order (valid until the
        next step re-sorts the arrays)."""
        idx = np.flatnonzero((self.body == body_id) & (self.kind == L.WALL))
        return idx[np.argsort(self.pid[idx])]

    def start_piston(self, face_x: float) -> None:
        """The absorbing piston's start state in the loop's scalars: its face at ``face_x`` (and the range it has
        travelled), its wave's period not yet known (absorbers.reset_piston_wave)."""
        sc = self.scalars
        sc[L.S_PISTON_X] = sc[L.S_PISTON_X_LOW] = sc[L.S_PISTON_X_HIGH] = face_x
        reset_piston_wave(sc)

    def set_wall_motion(self, body_id, x, y, vx, vy, ax=0.0, ay=0.0, index=None):
        """Set a moving body's wall particles before the next step; values in increasing particle-id order.
        ``index``: :meth:`body_particles` of this body, if already known since the last step."""
        idx = self.body_particles(body_id) if index is None else index
        for row, values in ((L.F_X, x), (L.F_Y, y), (L.F_VX, vx), (L.F_VY, vy), (L.F_AXW, ax), (L.F_AYW, ay)):
            self.fields[row, idx] = np.broadcast_to(np.asarray(values, dtype=np.float64), (idx.size,))

    def body_forces(self) -> np.ndarray:
        """Fluid force (N/m) on each moving body 1..n_bodies from the last step's rates (row 0, the fixed walls, is
        zero after a time step: nobody reads it, so their force sums are skipped; after
        :meth:`refresh_pressure` it holds their force)."""
        return body_forces(self.fields, self.kind, self.body, self.rates, self.n_bodies)

    # ------------------------------------------------------------------ state
    @property
    def time_s(self) -> float:
        return float(self.scalars[S_TIME])

    @property
    def n_steps(self) -> int:
        return int(self.scalars[S_STEP])

    @property
    def dt_s(self) -> float:
        return float(self.scalars[S_DT])

    @property
    def n_removed(self) -> int:
        return int(self.scalars[S_REMOVED])

    @property
    def max_density_error(self) -> float:
        return float(self.scalars[S_MAX_DENSITY_ERROR])

    def max_density_error_where(self) -> dict:
        """Where and when the run's largest density error was reached (after the step that reached it): time,
        particle id, position and rho/rho0 - 1 (> 0 compression, < 0 tension); empty before any step."""
        if self.scalars[S_MAX_DENSITY_ERROR] <= 0.0:
            return {}
        sc = self.scalars
        return {"time_s": float(sc[S_MAX_DENSITY_ERROR_TIME]), "particle": int(sc[S_MAX_DENSITY_ERROR_PARTICLE]),
                "x_m": float(sc[S_MAX_DENSITY_ERROR_X]), "y_m": float(sc[S_MAX_DENSITY_ERROR_Y]),
                "deviation": float(sc[S_MAX_DENSITY_DEVIATION])}

    @property
    def status_code(self) -> int:
        return int(self.scalars[S_STATUS])

    @property
    def status_particle(self) -> int:
        return int(self.scalars[S_STATUS_PARTICLE])

    def fluid_mask(self) -> np.ndarray:
        return self.kind == L.FLUID

    def count(self, kind_value) -> int:
        return int(np.count_nonzero(self.kind == kind_value))
