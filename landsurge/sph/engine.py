"""The compiled time loop: sort, evaluate, integrate, filter, remove, check; many steps per call.

``run_steps`` advances until a target time or a step count, so Python runs only
between output times.  A moving wall is driven from outside by setting its
particles' positions and velocities between calls (``max_steps=1`` gives
per-step control); the fluid force on each wall body is read back from the
rates of its particles (:func:`body_forces`).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .cells import permute_ints, permute_rows, sort_by_cell_into
from .corrections import reinitialise_density
from .integrators import corrector_stage, predictor_stage, save_start_of_step
from .layout import (
    DIFF_ANTUONO, F_MASS, F_RHO, F_VX, F_VY, F_X, F_Y, FLUID, N_SORTED_FIELDS, N_SORTED_FIELDS_GRADIENTS, O_DIFFUSION,
    O_NCX, O_NCY, O_REINIT,
    O_REINIT_EVERY, O_VISCOSITY, P_C0, P_CELL, P_CFL, P_DT_FIXED, P_DT_MAX, P_H, P_NU, P_RHO0,
    P_DAMP_RATE, P_DAMP_X0, P_DAMP_X1, P_PISTON_BAND, P_PISTON_FACE_OFFSET, P_PISTON_GAIN, P_PISTON_LEVEL,
    P_PISTON_XMAX, P_PISTON_XMIN, PISTON_BODY, WALL, P_XMAX, P_XMIN, P_YMAX, P_YMIN, R_AX, R_AY, R_VISC_DT, REINIT_NONE, REMOVED, STATUS_DENSITY,
    STATUS_DT_COLLAPSE, STATUS_NONFINITE, VISC_LAMINAR, VISC_LAMINAR_ARTIFICIAL,
)
from .rates import evaluate, mark_dry_walls

# slots of the loop's running scalars (float64 array carried between calls)
S_TIME = 0
S_STEP = 1
S_DT = 2
S_DT_FIRST = 3
S_REMOVED = 4
S_MAX_DENSITY_ERROR = 5
S_DT_CAPPED_STEPS = 6
S_STATUS = 7
S_STATUS_PARTICLE = 8
S_DT_MIN = 9
S_DT_MAX_SEEN = 10
S_DRY_WALLS = 11  # dry wall particles in the last step (their SPH sums skipped)
# where and when the largest density error of the run was reached: time, particle id, position, rho/rho0 - 1
S_MAX_DENSITY_ERROR_TIME = 12
S_MAX_DENSITY_ERROR_PARTICLE = 13
S_MAX_DENSITY_ERROR_X = 14
S_MAX_DENSITY_ERROR_Y = 15
S_MAX_DENSITY_DEVIATION = 16
# the absorbing piston: its face, the range its face travelled, steps it spent held at a travel limit
S_PISTON_X = 17
S_PISTON_X_LOW = 18
S_PISTON_X_HIGH = 19
S_PISTON_HELD_STEPS = 20
N_SCALARS = 21


@njit(cache=True)
def stable_time_step(fields, kind, rates, n_active, params, options):
    """Largest stable step: C_CFL min(dt_force, dt_cv), the viscous limit, and a displacement limit.

    dt_force = min_i sqrt(h/|a_i|), dt_cv = min_i h/(c0 + max_j |h v_ij.r_ij/(r^2+eta^2)|)
    (Monaghan & Kos 1999, J. Waterw. Port Coastal Ocean Eng. 125, eq. 13; Gomez-Gesteira et al. 2010, eqs. 24-26);
    dt_visc = 0.125 h^2/nu (Morris et al. 1997, eq. 19) for laminar viscosity; each particle moves at most
    0.1 h per step, which keeps the once-per-step cell lists valid (cells are 2h + 0.25h wide).
    """
    h = params[P_H]
    c0 = params[P_C0]
    max_acc2 = 0.0
    max_visc = 0.0
    max_speed2 = 0.0
    for i in range(n_active):
        if kind[i] != FLUID:
            continue
        a2 = rates[R_AX, i] ** 2 + rates[R_AY, i] ** 2
        if a2 > max_acc2:
            max_acc2 = a2
        if rates[R_VISC_DT, i] > max_visc:
            max_visc = rates[R_VISC_DT, i]
        v2 = fields[F_VX, i] ** 2 + fields[F_VY, i] ** 2
        if v2 > max_speed2:
            max_speed2 = v2
    dt_cv = h / (c0 + max_visc)
    dt = dt_cv
    if max_acc2 > 0.0:
        dt_force = math.sqrt(h / math.sqrt(max_acc2))
        if dt_force < dt:
            dt = dt_force
    dt *= params[P_CFL]
    visc = options[O_VISCOSITY]
    if (visc == VISC_LAMINAR or visc == VISC_LAMINAR_ARTIFICIAL) and params[P_NU] > 0.0:
        dt_visc = 0.125 * h * h / params[P_NU]
        if dt_visc < dt:
            dt = dt_visc
    if max_speed2 > 0.0:
        dt_move = 0.1 * h / math.sqrt(max_speed2)
        if dt_move < dt:
            dt = dt_move
    return dt


@njit(cache=True, parallel=True)
def remove_outside(fields, kind, n_active, params, flags):
    """Mark fluid particles outside the domain REMOVED (open boundary); returns how many."""
    xmin = params[P_XMIN]
    xmax = params[P_XMAX]
    ymin = params[P_YMIN]
    ymax = params[P_YMAX]
    for i in prange(n_active):
        flags[i] = 0
        if kind[i] == FLUID:
            x = fields[F_X, i]
            y = fields[F_Y, i]
            if not (x > xmin and x < xmax and y > ymin and y < ymax):
                kind[i] = REMOVED
                flags[i] = 1
    total = 0
    for i in range(n_active):
        total += flags[i]
    return total


@njit(cache=True, parallel=True)
def check_fluid(fields, kind, n_active, rho0, flags, errors):
    """Per-particle |rho/rho0 - 1| and a non-finite flag; returns (max density error, first bad particle or -1,
    the particle with the max error or -1)."""
    for i in prange(n_active):
        flags[i] = 0
        errors[i] = 0.0
        if kind[i] == FLUID:
            x = fields[F_X, i]
            y = fields[F_Y, i]
            vx = fields[F_VX, i]
            vy = fields[F_VY, i]
            rho = fields[F_RHO, i]
            if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(vx) and np.isfinite(vy) and np.isfinite(rho)):
                flags[i] = 1
            else:
                errors[i] = abs(rho / rho0 - 1.0)
    worst = 0.0
    worst_i = -1
    bad = -1
    for i in range(n_active):
        if flags[i] != 0 and bad < 0:
            bad = i
        if errors[i] > worst:
            worst = errors[i]
            worst_i = i
    return worst, bad, worst_i


@njit(cache=True, parallel=True)
def damp_velocities(fields, kind, n_active, params, dt):
    """Sponge layer of an absorbing end: in x0 <= x <= x1 each fluid velocity relaxes as dv/dt = -sigma(x) v,
    sigma = sigma_max ((x - x0)/(x1 - x0))^2, integrated exactly over the step, v <- v exp(-sigma dt)
    (a sponge layer, Israeli & Orszag 1981, J. Comput. Phys. 41; the passive absorption by a damping zone of
    DualSPHysics, Altomare et al. 2017, Coast. Eng. 127): the gradual ramp keeps the reflection from the zone's
    start small, its strength absorbs the wave before it meets the end wall."""
    x0 = params[P_DAMP_X0]
    x1 = params[P_DAMP_X1]
    rate = params[P_DAMP_RATE]
    inv = 1.0 / (x1 - x0)
    for i in prange(n_active):
        if kind[i] != FLUID:
            continue
        x = fields[F_X, i]
        if x <= x0:
            continue
        xi = (x - x0) * inv
        if xi > 1.0:
            xi = 1.0
        f = math.exp(-rate * xi * xi * dt)
        fields[F_VX, i] *= f
        fields[F_VY, i] *= f


@njit(cache=True)
def piston_velocity(fields, kind, body, n_active, params, scalars):
    """Active absorption by the valley's end wall (Schaffer & Klopman 2000, J. Waterw. Port Coastal Ocean Eng.
    126, eq. 7 in its shallow-water form; the active wave absorption of DualSPHysics' piston, Altomare et al.
    2017, Coast. Eng. 127): the wall moves with the velocity of a long progressive wave of the elevation eta
    that meets it, u = eta sqrt(g / d), so the wave passes through the wall's face instead of reflecting.
    eta is the highest fluid particle within P_PISTON_BAND in front of the face (its centre plus half a spacing,
    less the still level); the face is the piston particles' smallest x less half a spacing.  Held at its
    travel limits (the flat bed it runs on), where it stops moving outwards.  Sets the piston particles'
    velocity for the next step (the integrator moves them with it)."""
    face = 1e300
    for i in range(n_active):
        if kind[i] == WALL and body[i] == PISTON_BODY and fields[F_X, i] < face:
            face = fields[F_X, i]
    face -= params[P_PISTON_FACE_OFFSET]
    band = params[P_PISTON_BAND]
    top = -1e300
    for i in range(n_active):
        if kind[i] == FLUID:
            x = fields[F_X, i]
            if x <= face and x >= face - band and fields[F_Y, i] > top:
                top = fields[F_Y, i]
    u = 0.0
    if top > -1e300:
        u = params[P_PISTON_GAIN] * (top + params[P_PISTON_FACE_OFFSET] - params[P_PISTON_LEVEL])
    if (face >= params[P_PISTON_XMAX] and u > 0.0) or (face <= params[P_PISTON_XMIN] and u < 0.0):
        u = 0.0
        scalars[S_PISTON_HELD_STEPS] += 1.0
    for i in range(n_active):
        if kind[i] == WALL and body[i] == PISTON_BODY:
            fields[F_VX, i] = u
            fields[F_VY, i] = 0.0
    scalars[S_PISTON_X] = face
    if face < scalars[S_PISTON_X_LOW]:
        scalars[S_PISTON_X_LOW] = face
    if face > scalars[S_PISTON_X_HIGH]:
        scalars[S_PISTON_X_HIGH] = face


@njit(cache=True)
def run_steps(fields, kind, body, pid, rates, sort_scratch, int_scratch, work, flags,
              cell_start, cell_end, cell_fluid, order, params, options, scalars, t_stop, max_steps):
    """Advance until scalars[S_TIME] >= t_stop or ``max_steps`` steps; returns the number of steps taken.

    Each step: counting-sort by cell (cells 2.25h wide, valid for the whole step; no allocation); wall
    particles with no fluid in their neighbour cells marked dry (their sums skipped); rates at t^n;
    time step; predictor; rates at t^(n+1/2); corrector; density filter every N steps; open-boundary
    removal; NaN/Inf and density checks.  On failure scalars[S_STATUS] is set and the loop stops.
    """
    n = fields.shape[1]
    xmin = params[P_XMIN]
    ymin = params[P_YMIN]
    cell = params[P_CELL]
    ncx = options[O_NCX]
    ncy = options[O_NCY]
    rho0 = params[P_RHO0]
    reinit_every = options[O_REINIT_EVERY]
    sorted_rows = N_SORTED_FIELDS_GRADIENTS if options[O_DIFFUSION] == DIFF_ANTUONO else N_SORTED_FIELDS
    taken = 0
    while taken < max_steps and scalars[S_TIME] < t_stop:
        n_active = sort_by_cell_into(fields[F_X], fields[F_Y], kind, xmin, ymin, cell, ncx, ncy,
                                     order, cell_start, cell_end, int_scratch, cell_fluid)
        permute_rows(fields, order, sorted_rows, sort_scratch)
        permute_ints(kind, order, int_scratch)
        permute_ints(body, order, int_scratch)
        permute_ints(pid, order, int_scratch)
        scalars[S_DRY_WALLS] = mark_dry_walls(fields, kind, body, n_active, cell_fluid, params, options)
        # particles that left the cell grid are removed (counted) before they are integrated
        for i in range(n_active, n):
            if kind[i] == FLUID:
                kind[i] = REMOVED
                scalars[S_REMOVED] += 1.0
        save_start_of_step(fields, n_active)
        evaluate(fields, kind, n_active, cell_start, cell_end, params, options, rates)
        dt = stable_time_step(fields, kind, rates, n_active, params, options)
        if params[P_DT_FIXED] > 0.0:
            if params[P_DT_FIXED] > dt:
                scalars[S_DT_CAPPED_STEPS] += 1.0
            else:
                dt = params[P_DT_FIXED]
        if dt > params[P_DT_MAX]:
            dt = params[P_DT_MAX]
        if scalars[S_DT_FIRST] <= 0.0:
            scalars[S_DT_FIRST] = dt
        if dt < 1e-6 * scalars[S_DT_FIRST]:
            scalars[S_STATUS] = STATUS_DT_COLLAPSE
            break
        predictor_stage(fields, kind, body, rates, n_active, dt, params, options)
        evaluate(fields, kind, n_active, cell_start, cell_end, params, options, rates)
        corrector_stage(fields, kind, body, rates, n_active, dt, params, options)
        if params[P_DAMP_RATE] > 0.0:
            damp_velocities(fields, kind, n_active, params, dt)
        if params[P_PISTON_GAIN] > 0.0:
            piston_velocity(fields, kind, body, n_active, params, scalars)
        step = int(scalars[S_STEP]) + 1
        if options[O_REINIT] != REINIT_NONE and reinit_every > 0 and step % reinit_every == 0:
            reinitialise_density(fields, kind, n_active, cell_start, cell_end, params, options, rates, work)
        scalars[S_REMOVED] += remove_outside(fields, kind, n_active, params, flags)
        scalars[S_TIME] += dt
        scalars[S_STEP] = step
        scalars[S_DT] = dt
        if dt < scalars[S_DT_MIN] or scalars[S_DT_MIN] <= 0.0:
            scalars[S_DT_MIN] = dt
        if dt > scalars[S_DT_MAX_SEEN]:
            scalars[S_DT_MAX_SEEN] = dt
        taken += 1
        worst, bad, worst_i = check_fluid(fields, kind, n_active, rho0, flags, work)
        if worst > scalars[S_MAX_DENSITY_ERROR]:
            scalars[S_MAX_DENSITY_ERROR] = worst
            scalars[S_MAX_DENSITY_ERROR_TIME] = scalars[S_TIME]
            scalars[S_MAX_DENSITY_ERROR_PARTICLE] = pid[worst_i]
            scalars[S_MAX_DENSITY_ERROR_X] = fields[F_X, worst_i]
            scalars[S_MAX_DENSITY_ERROR_Y] = fields[F_Y, worst_i]
            scalars[S_MAX_DENSITY_DEVIATION] = fields[F_RHO, worst_i] / rho0 - 1.0
        if bad >= 0:
            scalars[S_STATUS] = STATUS_NONFINITE
            scalars[S_STATUS_PARTICLE] = pid[bad]
            break
        if worst > 0.5:
            scalars[S_STATUS] = STATUS_DENSITY
            break
    return taken


@njit(cache=True)
def body_forces(fields, kind, body, rates, n_bodies):
    """Fluid force on each wall body (N per metre of width): sum over its particles of m_i * a_i."""
    out = np.zeros((n_bodies + 1, 2))
    for i in range(fields.shape[1]):
        if kind[i] == 1:
            b = body[i]
            if b <= n_bodies:
                out[b, 0] += fields[F_MASS, i] * rates[R_AX, i]
                out[b, 1] += fields[F_MASS, i] * rates[R_AY, i]
    return out
