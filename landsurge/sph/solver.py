"""The water model: particle arrays + scheme + compiled time loop.  Knows nothing of files.

A landslide (or any moving wall) plugs in through :meth:`WaterSolver.set_wall_motion` (positions,
velocities and accelerations of a body's wall particles, set before a step) and
:meth:`WaterSolver.body_forces` (the fluid force on each body after the step).
"""
from __future__ import annotations

import time

import numpy as np

from . import layout as L
from .cells import sort_by_cell
from .engine import (
    N_SCALARS, S_DT, S_MAX_DENSITY_DEVIATION, S_MAX_DENSITY_ERROR, S_MAX_DENSITY_ERROR_PARTICLE,
    S_MAX_DENSITY_ERROR_TIME, S_MAX_DENSITY_ERROR_X, S_MAX_DENSITY_ERROR_Y, S_REMOVED, S_STATUS, S_STATUS_PARTICLE,
    S_STEP, S_TIME,
)
from .engine import body_forces, run_steps
from .rates import evaluate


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
        self.sort_scratch = np.zeros((L.N_SORTED_FIELDS_GRADIENTS, n))
        self.int_scratch = np.zeros(n, dtype=np.int64)
        self.work = np.zeros(n)
        self.flags = np.zeros(n, dtype=np.int64)
        ncell = int(self.options[L.O_NCX] * self.options[L.O_NCY])
        self.cell_start = np.zeros(ncell, dtype=np.int64)
        self.cell_end = np.zeros(ncell, dtype=np.int64)
        self.cell_fluid = np.zeros(ncell, dtype=np.int64)
        self.order = np.arange(n, dtype=np.int64)
        self.scalars = np.zeros(N_SCALARS)
        self.n_bodies = int(self.body.max()) if n else 0
        self.compile_time_s = 0.0
        self.n_fluid_initial = int(np.count_nonzero(self.kind == L.FLUID))

    # ------------------------------------------------------------------ running
    def compile(self) -> float:
        """Compile (or load from cache) the time loop on a copy of the state; returns seconds taken."""
        start = time.perf_counter()
        saved = self.fields.copy(), self.kind.copy(), self.body.copy(), self.pid.copy(), self.scalars.copy()
        run_steps(self.fields, self.kind, self.body, self.pid, self.rates, self.sort_scratch, self.int_scratch,
                  self.work, self.flags, self.cell_start, self.cell_end, self.cell_fluid, self.order, self.params,
                  self.options, self.scalars, 0.0, 1)
        self.fields[...], self.kind[...], self.body[...], self.pid[...], self.scalars[...] = saved
        self.refresh_pressure()
        self.compile_time_s = time.perf_counter() - start
        return self.compile_time_s

    def advance(self, t_stop: float, max_steps: int = 2**62) -> int:
        """Run compiled steps until time t_stop or max_steps; returns steps taken."""
        return int(run_steps(self.fields, self.kind, self.body, self.pid, self.rates, self.sort_scratch,
                             self.int_scratch, self.work, self.flags, self.cell_start, self.cell_end,
                             self.cell_fluid, self.order, self.params, self.options, self.scalars, float(t_stop),
                             int(max_steps)))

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
        evaluate(self.fields, self.kind, n_active, self.cell_start, self.cell_end, p, o, self.rates)

    # ------------------------------------------------------------------ coupling
    def body_particles(self, body_id) -> np.ndarray:
        """Current array positions of a body's wall particles, in increasing particle-id order (valid until the
        next step re-sorts the arrays)."""
        idx = np.flatnonzero((self.body == body_id) & (self.kind == L.WALL))
        return idx[np.argsort(self.pid[idx])]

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
