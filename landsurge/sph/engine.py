"""The compiled time loop: sort and list, evaluate, integrate, filter, remove, check; many steps per call.

``run_steps`` advances until a target time or a step count, so Python runs only between output times.
The pair sums run over Verlet neighbour lists (every pair within 2h + skin), rebuilt with the cell sort
only when some particle has moved half the skin since the last build.  A moving wall is driven from
outside by setting its particles' positions and velocities between calls (``max_steps=1`` gives per-step
control); the fluid force on each wall body is read back from the rates of its particles
(:func:`body_forces`).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from landsurge.sph.cells import build_neighbour_list, permute_ints, permute_rows, sort_by_cell_into
from landsurge.sph.corrections import reinitialise_density
from landsurge.sph.integrators import corrector_stage, predictor_stage, restore_start_of_step, save_start_of_step
from landsurge.sph.layout import (DIFF_ANTUONO, F_DRY, F_MASS, F_RHO, F_VX, F_VY, F_X, F_XL, F_Y, F_YL, FLUID,
                                  N_SORTED_FIELDS, N_SORTED_FIELDS_GRADIENTS, N_STEP_FIELDS, O_CELL_REACH, O_DIFFUSION,
                                  O_NCX, O_NCY, O_REINIT, O_REINIT_EVERY, O_VISCOSITY, P_C0, P_CELL, P_CFL, P_DT_FIXED,
                                  P_DT_MAX, P_H, P_NU, P_RHO0, P_DAMP_RATE, P_DAMP_X0, P_DAMP_X1, P_PISTON_BAND,
                                  P_PISTON_EXTREMUM_BAND, P_PISTON_FACE_OFFSET, P_PISTON_GAIN, P_PISTON_NEAR_FIELD,
                                  P_PISTON_LEVEL, P_PISTON_TIME_SCALE, P_PISTON_XMAX, P_PISTON_XMIN, P_SKIN,
                                  PISTON_BODY, WALL, P_XMAX, P_XMIN, P_YMAX, P_YMIN, R_AX, R_AY, R_VISC_DT, REINIT_NONE,
                                  REMOVED, STATUS_DENSITY, STATUS_DT_COLLAPSE, STATUS_NONFINITE, VISC_LAMINAR,
                                  VISC_LAMINAR_ARTIFICIAL)
from landsurge.sph.rates import evaluate, mark_dry_walls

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
# the Verlet lists: 1 while valid (0 forces a sort and a build), the sorted particles in the grid, the builds so
# far, and (> the lists' width) the width a build needed: the loop stopped for the caller to widen the lists
S_LIST_VALID = 21
S_N_ACTIVE = 22
S_LIST_BUILDS = 23
S_LIST_NEEDED = 24
# the absorbing piston's wave period from the extrema of eta at its face: the direction eta is going (+1 up, -1
# down, 0 not yet known), its running extreme since the last turn and that extreme's time, the time of the last
# confirmed extremum (-1: none yet) and the last two intervals between extrema (half periods; 0: none yet)
S_PISTON_DIR = 25
S_PISTON_EXT_VALUE = 26
S_PISTON_EXT_T = 27
S_PISTON_LAST_EXT_T = 28
S_PISTON_HALF_PERIOD = 29
S_PISTON_PREVIOUS_HALF_PERIOD = 30
# the piston's face at eta's running extreme, at its last confirmed extremum and at the one before, and the number
# of extrema confirmed: the mean position about which the face oscillates (for its near field)
S_PISTON_EXT_FACE = 31
S_PISTON_LAST_EXT_FACE = 32
S_PISTON_PREVIOUS_EXT_FACE = 33
S_PISTON_THIRD_EXT_FACE = 34
S_PISTON_EXTREMA = 35
N_SCALARS = 36


@njit(cache=True)
def stable_time_step(fields, kind, rates, n_active, params, options):
    """Largest stable step: C_CFL min(dt_force, dt_cv), the viscous limit, and a displacement limit.

    dt_force = min_i sqrt(h/|a_i|), dt_cv = min_i h/(c0 + max_j |h v_ij.r_ij/(r^2+eta^2)|)
    (Monaghan & Kos 1999, J. Waterw. Port Coastal Ocean Eng. 125, eq. 13; Gomez-Gesteira et al. 2010, eqs. 24-26);
    dt_visc = 0.125 h^2/nu (Morris et al. 1997, eq. 19) for laminar viscosity; each particle moves at most
    0.1 h per step (the neighbour lists are checked before each evaluation, see :func:`run_steps`).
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
def end_of_step_checks(fields, kind, n_active, params, flags, errors, moved2):
    """One pass over the particles after a step: a fluid particle with a non-finite position, velocity or density
    is flagged (and not removed: a diverged particle is not fluid that left); one outside the domain is marked
    REMOVED (the open boundary); the others' |rho/rho0 - 1|; and every particle's squared distance from its
    position at the last neighbour-list build.  Returns (particles removed, max density error, first non-finite
    particle or -1, the particle with the max error or -1, the largest distance moved since the build)."""
    xmin = params[P_XMIN]
    xmax = params[P_XMAX]
    ymin = params[P_YMIN]
    ymax = params[P_YMAX]
    inv_rho0 = 1.0 / params[P_RHO0]
    for i in prange(n_active):
        flags[i] = 0
        errors[i] = 0.0
        x = fields[F_X, i]
        y = fields[F_Y, i]
        dx = x - fields[F_XL, i]
        dy = y - fields[F_YL, i]
        moved2[i] = dx * dx + dy * dy
        if kind[i] == FLUID:
            rho = fields[F_RHO, i]
            if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(fields[F_VX, i])
                    and np.isfinite(fields[F_VY, i]) and np.isfinite(rho)):
                flags[i] = 1
                moved2[i] = 0.0
            elif not (x > xmin and x < xmax and y > ymin and y < ymax):
                kind[i] = REMOVED
                flags[i] = 2
            else:
                errors[i] = abs(rho * inv_rho0 - 1.0)
    removed = 0
    worst = 0.0
    worst_i = -1
    bad = -1
    largest = 0.0
    for i in range(n_active):
        if flags[i] == 1 and bad < 0:
            bad = i
        elif flags[i] == 2:
            removed += 1
        if errors[i] > worst:
            worst = errors[i]
            worst_i = i
        if moved2[i] > largest:
            largest = moved2[i]
    return removed, worst, bad, worst_i, math.sqrt(largest)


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
def piston_transfer_factor(omega_nd):
    """Gain of a piston absorber for a linear wave of frequency omega, relative to the long-wave gain sqrt(g/d).

    A piston wall moving with velocity amplitude U makes a progressive wave of amplitude U F(kd) / omega, with
    F(kd) = H/S = 4 sinh^2 kd / (sinh 2kd + 2kd) the piston wavemaker's ratio of wave height to stroke (Biesel &
    Suquet 1951; Dean & Dalrymple 1991, Water Wave Mechanics, sec. 6.2).  To cancel the reflection of an incident
    wave eta it must make a wave of eta's amplitude, so u = omega eta / F(kd) (the frequency-domain absorption of
    Schaffer & Klopman 2000, J. Waterw. Port Coastal Ocean Eng. 126, in the far field); for long waves F -> kd
    and u -> eta sqrt(g/d).  ``omega_nd`` = omega sqrt(d/g) = sqrt(kd tanh kd) (the dispersion relation, solved
    for kd by Newton's method from Eckart's estimate); returns (omega / F) / sqrt(g/d) = omega_nd / F(kd), which
    falls from 1 (long waves) to 0.82 at kd = 1.8 and is capped at 1 for the shortest waves (kd above 4), where
    the piston's own near field, which the measured eta includes, dominates."""
    w2 = omega_nd * omega_nd
    if omega_nd <= 1e-6 or w2 >= 4.0:  # kd tanh kd = 4 at kd = 4.0: the cap (and no overflow of sinh)
        return 1.0
    kd = w2 / math.sqrt(math.tanh(w2))
    for _ in range(6):
        th = math.tanh(kd)
        kd -= (kd * th - w2) / (th + kd * (1.0 - th * th))
    if kd < 1e-6:
        return 1.0
    height_per_stroke = 4.0 * math.sinh(kd) ** 2 / (math.sinh(2.0 * kd) + 2.0 * kd)
    return min(omega_nd / height_per_stroke, 1.0)


@njit(cache=True)
def piston_near_field(omega_nd):
    """Elevation of a piston's near field at its face per unit displacement of the piston into the water, for a
    wave of frequency omega (``omega_nd`` = omega sqrt(d/g)).  A piston's uniform velocity over the depth makes,
    besides the progressive wave, the evanescent modes phi_n ~ cos(k_n (z + d)) exp(-k_n x), with k_n the real
    roots of omega^2 = -g k_n tan(k_n d) (n = 1, 2, ...; Dean & Dalrymple 1991, Water Wave Mechanics, sec. 6.2,
    the piston's coefficients C_n, from projecting the uniform paddle velocity on the modes cos(k_n (z + d)) with
    their norms (2 k_n d + sin 2 k_n d) / (4 k_n), and eta = -(1/g) d phi / dt).  At the face (x = 0) they raise
    the water by
    eta_ev = X sum_n 4 sin^2(k_n d) / (2 k_n d + sin 2 k_n d), X the displacement, in phase with it (a quarter
    period from the progressive wave it makes, which is in phase with its velocity); the sum is the evanescent
    counterpart of the progressive F(kd) = 4 sinh^2 kd / (sinh 2kd + 2kd), and an absorber that reads eta at its
    face must take it out (Schaffer & Klopman 2000, J. Waterw. Port Coastal Ocean Eng. 126, on the evanescent
    field that an absorber reading eta at the paddle sees).  Returns the sum: 0 for long waves (it grows as
    (kd)^4), 0.026 at kd = 0.8, 0.247 at kd = 1.6, held at its omega^2 d / g = 4 value, 1.176, for shorter waves
    (where :func:`piston_transfer_factor` is capped too).
    Forty modes, each root k_n d = n pi - delta by a bracketed Newton iteration on (n pi - delta) tan delta =
    omega_nd^2, and the tail beyond them, omega_nd^4 / (pi^3 (40.5)^2), from delta ~ omega_nd^2 / (n pi)."""
    w2 = min(omega_nd * omega_nd, 4.0)
    if omega_nd <= 1e-6:
        return 0.0
    modes = 40
    total = 0.0
    for n in range(1, modes + 1):
        npi = n * math.pi
        lo = 0.0
        hi = 0.5 * math.pi
        delta = math.atan(w2 / npi)
        for _ in range(60):
            tn = math.tan(delta)
            f = (npi - delta) * tn - w2  # increasing in delta on (0, pi/2)
            if f > 0.0:
                hi = delta
            else:
                lo = delta
            step = f / (-tn + (npi - delta) * (1.0 + tn * tn))
            new = delta - step
            if not (lo < new < hi):
                new = 0.5 * (lo + hi)
            if abs(new - delta) < 1e-14:
                delta = new
                break
            delta = new
        y = npi - delta
        total += 4.0 * math.sin(delta) ** 2 / (2.0 * y - math.sin(2.0 * delta))
    return total + w2 * w2 / (math.pi ** 3 * (modes + 0.5) ** 2)


def reset_piston_wave(scalars):
    """The start state of :func:`piston_wave_omega`: no direction, no reference value, no extremum, no period."""
    scalars[S_PISTON_DIR] = scalars[S_PISTON_HALF_PERIOD] = scalars[S_PISTON_PREVIOUS_HALF_PERIOD] = 0.0
    scalars[S_PISTON_EXT_T] = scalars[S_PISTON_LAST_EXT_T] = -1.0
    scalars[S_PISTON_EXTREMA] = 0.0
    scalars[S_PISTON_EXT_FACE] = scalars[S_PISTON_LAST_EXT_FACE] = scalars[S_PISTON_PREVIOUS_EXT_FACE] = 0.0
    scalars[S_PISTON_THIRD_EXT_FACE] = 0.0


@njit(cache=True)
def piston_wave_omega(eta, t, scalars, band, face):
    """The angular frequency of the wave at the piston from the extrema of eta.  eta departs from its first value
    by more than ``band`` as the first wave arrives; a crest (trough) is confirmed once eta has fallen (risen) by
    more than ``band`` from its running maximum (minimum), so that noise smaller than the band makes none.  The
    first extremum comes a quarter period after the departure, each later one half a period after the one before,
    and the period is the sum of the last two half periods (on a sloping long crest a short wave's rise and fall
    differ, their sum does not): omega = 2 pi / (H1 + max(H2, s)), with H1 the last half period, H2 the one
    before (both 2 x the first quarter after the first extremum) and s the time from the last extremum (or the
    departure) to the running extreme, and 2 pi / (4 s) before the first extremum: a wave is taken as long as it
    has lasted, when it lasts longer than the last, and the band's confirmation lag does not count.  Extrema, not
    zero crossings: the short waves behind a slide's wave ride on its long crest and cross no zero.  Returns 0
    (the long-wave gain) until eta departs.  State in scalars[S_PISTON_DIR .. S_PISTON_PREVIOUS_HALF_PERIOD],
    started by :func:`reset_piston_wave` (S_PISTON_LAST_EXT_T holds the departure's time until the first
    extremum)."""
    direction = scalars[S_PISTON_DIR]
    ext = scalars[S_PISTON_EXT_VALUE]
    if direction == 0.0:
        if scalars[S_PISTON_EXT_T] < 0.0:  # the first call: the reference value
            scalars[S_PISTON_EXT_VALUE] = eta
            scalars[S_PISTON_EXT_T] = t
        elif eta > ext + band or eta < ext - band:  # the departure: the first wave arrives
            scalars[S_PISTON_DIR] = 1.0 if eta > ext else -1.0
            scalars[S_PISTON_EXT_VALUE] = eta
            scalars[S_PISTON_EXT_T] = t
            scalars[S_PISTON_EXT_FACE] = face
            scalars[S_PISTON_LAST_EXT_T] = t
    elif (direction > 0.0 and eta > ext) or (direction < 0.0 and eta < ext):
        scalars[S_PISTON_EXT_VALUE] = eta  # a new running extreme
        scalars[S_PISTON_EXT_T] = t
        scalars[S_PISTON_EXT_FACE] = face
    elif (direction > 0.0 and eta < ext - band) or (direction < 0.0 and eta > ext + band):
        turn = scalars[S_PISTON_EXT_T]  # the extreme is confirmed: a crest or a trough at its time
        since = turn - scalars[S_PISTON_LAST_EXT_T]
        if scalars[S_PISTON_HALF_PERIOD] <= 0.0:  # the first extremum: a quarter period after the departure
            scalars[S_PISTON_HALF_PERIOD] = scalars[S_PISTON_PREVIOUS_HALF_PERIOD] = 2.0 * since
        else:
            scalars[S_PISTON_PREVIOUS_HALF_PERIOD] = scalars[S_PISTON_HALF_PERIOD]
            scalars[S_PISTON_HALF_PERIOD] = since
        scalars[S_PISTON_LAST_EXT_T] = turn
        scalars[S_PISTON_THIRD_EXT_FACE] = scalars[S_PISTON_PREVIOUS_EXT_FACE]
        scalars[S_PISTON_PREVIOUS_EXT_FACE] = scalars[S_PISTON_LAST_EXT_FACE]
        scalars[S_PISTON_LAST_EXT_FACE] = scalars[S_PISTON_EXT_FACE]
        scalars[S_PISTON_EXTREMA] += 1.0
        scalars[S_PISTON_DIR] = -direction
        scalars[S_PISTON_EXT_VALUE] = eta
        scalars[S_PISTON_EXT_T] = t
        scalars[S_PISTON_EXT_FACE] = face
    if scalars[S_PISTON_DIR] == 0.0:
        return 0.0
    since = scalars[S_PISTON_EXT_T] - scalars[S_PISTON_LAST_EXT_T]  # to the running extreme: no confirmation lag
    half = scalars[S_PISTON_HALF_PERIOD]
    if half <= 0.0:
        period = 4.0 * since
    else:
        period = half + max(scalars[S_PISTON_PREVIOUS_HALF_PERIOD], since)
    if period <= 0.0:
        return 0.0
    return 2.0 * math.pi / period


@njit(cache=True)
def piston_mean_face(scalars, t):
    """The position about which the piston's face oscillates, at time t, from its positions at the last three
    extrema of eta (f1 the last, at t1; f2 and f3 a half and a whole period earlier): (f1 + f2) / 2 at t1 - H1 / 2
    (a crest's and a trough's: the part of the oscillation still there at eta's extrema cancels), carried on to t
    at the drift from crest to crest, (f1 - f3) / (H1 + H2); f1 alone after the first extremum."""
    f1 = scalars[S_PISTON_LAST_EXT_FACE]
    n = scalars[S_PISTON_EXTREMA]
    if n < 2.0:
        return f1
    h1 = scalars[S_PISTON_HALF_PERIOD]
    mean = 0.5 * (f1 + scalars[S_PISTON_PREVIOUS_EXT_FACE])
    if n < 3.0:
        return mean
    h2 = scalars[S_PISTON_PREVIOUS_HALF_PERIOD]
    drift = (f1 - scalars[S_PISTON_THIRD_EXT_FACE]) / (h1 + h2)
    return mean + drift * min(t - (scalars[S_PISTON_LAST_EXT_T] - 0.5 * h1), 2.0 * h1)


@njit(cache=True)
def piston_velocity(fields, kind, body, n_active, params, scalars, t):
    """Active absorption by the valley's end wall (Schaffer & Klopman 2000, J. Waterw. Port Coastal Ocean Eng.
    126; the active wave absorption of DualSPHysics' piston, Altomare et al. 2017, Coast. Eng. 127): the wall
    moves with the velocity u = G eta that makes a wave cancelling the reflection of the wave eta that meets it,
    so the wave passes through the wall's face instead of reflecting.  G = sqrt(g / d) for long waves (the
    shallow-water form, eq. 7 of Schaffer & Klopman); with P_PISTON_TIME_SCALE > 0, G = omega / F(kd) for the
    frequency omega of the wave at the face from the extrema of eta (:func:`piston_wave_omega`,
    :func:`piston_transfer_factor`), lower for waves short for the depth; with P_PISTON_NEAR_FIELD > 0 as well, the
    piston's own near field, E(kd) (mean face - face) (:func:`piston_near_field`, :func:`piston_mean_face`), is
    taken out of eta first (Schaffer & Klopman 2000: an absorber reading eta at its face sees its own evanescent
    modes too), from eta's second extremum on.
    eta is the highest fluid particle within P_PISTON_BAND in front of the face (its centre plus half a spacing,
    less the still level); the face is the piston particles' smallest x less half a spacing.  Held at its
    travel limits (the flat bed it runs on), where it stops moving outwards.  Sets the piston particles'
    velocity for the next step (the integrator moves them with it); ``t`` is the time at the end of the step."""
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
        eta = top + params[P_PISTON_FACE_OFFSET] - params[P_PISTON_LEVEL]
        gain = params[P_PISTON_GAIN]
        if params[P_PISTON_TIME_SCALE] > 0.0:
            omega = piston_wave_omega(eta, t, scalars, params[P_PISTON_EXTREMUM_BAND], face)
            if omega > 0.0:
                omega_nd = omega * params[P_PISTON_TIME_SCALE]
                gain *= piston_transfer_factor(omega_nd)
                if params[P_PISTON_NEAR_FIELD] > 0.0 and scalars[S_PISTON_EXTREMA] >= 2.0:
                    # the piston's near field, E (mean - face) with mean - face its displacement into the water:
                    # eta less it is the incident wave the gain is for; from the second extremum on (the period
                    # from a quarter wave alone can be far too short, and E grows as (kd)^4)
                    eta -= piston_near_field(omega_nd) * (piston_mean_face(scalars, t) - face)
        u = gain * eta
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


@njit(cache=True, parallel=True)
def largest_displacement(fields, n_active, work):
    """Largest distance any particle moved since the neighbour lists were built (rows F_XL, F_YL)."""
    for i in prange(n_active):
        dx = fields[F_X, i] - fields[F_XL, i]
        dy = fields[F_Y, i] - fields[F_YL, i]
        work[i] = dx * dx + dy * dy
    largest = 0.0
    for i in range(n_active):
        if work[i] > largest:
            largest = work[i]
    return math.sqrt(largest)


@njit(cache=True, parallel=True)
def mark_list_positions(fields, n):
    """F_XL, F_YL <- the positions at this list build (from which the displacement checks measure)."""
    for i in prange(n):
        fields[F_XL, i] = fields[F_X, i]
        fields[F_YL, i] = fields[F_Y, i]


@njit(cache=True)
def rebuild_neighbours(fields, kind, body, pid, sort_scratch, int_scratch, cell_start, cell_end, cell_fluid, order,
                       nbr, nbr_fluid, nbr_wall, params, options, scalars, n_rows):
    """Counting-sort by cell (the first ``n_rows`` field rows travel with the particles), mark dry walls, remove
    (and count) fluid that left the cell grid, and build the Verlet lists of every pair within 2h + skin
    (cells 2.25h wide: the lists are complete for a skin up to 0.25h).  Returns the number of sorted particles in
    the grid, or -1 when a list needs more room than ``nbr`` has (scalars[S_LIST_NEEDED] says how much)."""
    n = fields.shape[1]
    cell = params[P_CELL]
    ncx = options[O_NCX]
    ncy = options[O_NCY]
    n_active = sort_by_cell_into(fields[F_X], fields[F_Y], kind, params[P_XMIN], params[P_YMIN], cell, ncx, ncy,
                                 order, cell_start, cell_end, int_scratch, cell_fluid)
    block = sort_scratch.shape[0]
    first = 0
    while first < n_rows:
        rows = min(block, n_rows - first)
        permute_rows(fields, order, rows, sort_scratch, first)
        first += rows
    permute_ints(kind, order, int_scratch)
    permute_ints(body, order, int_scratch)
    permute_ints(pid, order, int_scratch)
    scalars[S_DRY_WALLS] = mark_dry_walls(fields, kind, body, n_active, cell_fluid, params, options)
    # particles that left the cell grid are removed (counted) before they are integrated
    for i in range(n_active, n):
        if kind[i] == FLUID:
            kind[i] = REMOVED
            scalars[S_REMOVED] += 1.0
    radius = 2.0 * params[P_H] + params[P_SKIN]
    largest = build_neighbour_list(fields[F_X], fields[F_Y], kind, fields[F_DRY], n_active, radius, params[P_XMIN],
                                   params[P_YMIN], cell, ncx, ncy, options[O_CELL_REACH], cell_start, cell_end,
                                   nbr, nbr_fluid, nbr_wall)
    mark_list_positions(fields, n)
    scalars[S_N_ACTIVE] = n_active
    scalars[S_LIST_BUILDS] += 1.0
    if largest > nbr.shape[1]:
        scalars[S_LIST_NEEDED] = largest
        scalars[S_LIST_VALID] = 0.0
        return -1
    scalars[S_LIST_VALID] = 1.0
    return n_active


@njit(cache=True)
def run_steps(fields, kind, body, pid, rates, pack, sort_scratch, int_scratch, work, flags, cell_start, cell_end,
              cell_fluid, order, nbr, nbr_fluid, nbr_wall, params, options, scalars, t_stop, max_steps):
    """Advance until scalars[S_TIME] >= t_stop or ``max_steps`` steps; returns the number of steps taken.

    Each step: if some particle moved more than half the skin since the last build (or the lists are marked
    invalid), counting-sort by cell, mark dry walls (no fluid in their neighbour cells: their sums skipped) and
    rebuild the Verlet lists (no allocation); rates at t^n; time step; predictor; the same displacement check at
    t^(n+1/2) (a re-sort there carries the start-of-step rows too); rates at t^(n+1/2); corrector; density
    filter every N steps; open-boundary removal (which invalidates the lists); NaN/Inf and density checks.  A
    pair closer than 2h now was within 2h + 2 d_max at the build, so the lists hold every pair in the
    support while d_max <= skin / 2.  On failure scalars[S_STATUS] is set and the loop stops; when a list
    needs more room than ``nbr`` has, scalars[S_LIST_NEEDED] is set and the loop stops before the step (the
    caller widens the lists and calls again).
    """
    half_skin = 0.5 * params[P_SKIN]
    rho0 = params[P_RHO0]
    reinit_every = options[O_REINIT_EVERY]
    sorted_rows = N_SORTED_FIELDS_GRADIENTS if options[O_DIFFUSION] == DIFF_ANTUONO else N_SORTED_FIELDS
    n_active = int(scalars[S_N_ACTIVE])
    moved = -1.0  # the largest distance moved since the lists were built; unknown at a call's start
    taken = 0
    while taken < max_steps and scalars[S_TIME] < t_stop:
        if moved < 0.0 and scalars[S_LIST_VALID] != 0.0:
            moved = largest_displacement(fields, n_active, work)
        if scalars[S_LIST_VALID] == 0.0 or moved > half_skin:
            n_active = rebuild_neighbours(fields, kind, body, pid, sort_scratch, int_scratch, cell_start, cell_end,
                                          cell_fluid, order, nbr, nbr_fluid, nbr_wall, params, options, scalars,
                                          sorted_rows)
            if n_active < 0:
                break
        save_start_of_step(fields, n_active)
        capped_before = scalars[S_DT_CAPPED_STEPS]
        evaluate(fields, kind, n_active, nbr, nbr_fluid, nbr_wall, params, options, rates, pack)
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
        if largest_displacement(fields, n_active, work) > half_skin:
            n_active = rebuild_neighbours(fields, kind, body, pid, sort_scratch, int_scratch, cell_start, cell_end,
                                          cell_fluid, order, nbr, nbr_fluid, nbr_wall, params, options, scalars,
                                          N_STEP_FIELDS)
            if n_active < 0:  # undo the predictor: the caller widens the lists and the step is taken again
                n_active = int(scalars[S_N_ACTIVE])
                restore_start_of_step(fields, n_active)
                scalars[S_DT_CAPPED_STEPS] = capped_before
                break
        evaluate(fields, kind, n_active, nbr, nbr_fluid, nbr_wall, params, options, rates, pack)
        corrector_stage(fields, kind, body, rates, n_active, dt, params, options)
        if params[P_DAMP_RATE] > 0.0:
            damp_velocities(fields, kind, n_active, params, dt)
        if params[P_PISTON_GAIN] > 0.0:
            piston_velocity(fields, kind, body, n_active, params, scalars, scalars[S_TIME] + dt)
        step = int(scalars[S_STEP]) + 1
        if options[O_REINIT] != REINIT_NONE and reinit_every > 0 and step % reinit_every == 0:
            if largest_displacement(fields, n_active, work) > half_skin:
                n_active = rebuild_neighbours(fields, kind, body, pid, sort_scratch, int_scratch, cell_start,
                                              cell_end, cell_fluid, order, nbr, nbr_fluid, nbr_wall, params, options,
                                              scalars, sorted_rows)
            if n_active >= 0:
                reinitialise_density(fields, kind, n_active, nbr, nbr_fluid, params, options, rates, work)
            else:  # the filter waits for the next build; the step itself is complete
                n_active = int(scalars[S_N_ACTIVE])
        removed, worst, bad, worst_i, moved = end_of_step_checks(fields, kind, n_active, params, flags, work,
                                                                 sort_scratch[0])
        if removed > 0:
            scalars[S_REMOVED] += removed
            scalars[S_LIST_VALID] = 0.0
        scalars[S_TIME] += dt
        scalars[S_STEP] = step
        scalars[S_DT] = dt
        if dt < scalars[S_DT_MIN] or scalars[S_DT_MIN] <= 0.0:
            scalars[S_DT_MIN] = dt
        if dt > scalars[S_DT_MAX_SEEN]:
            scalars[S_DT_MAX_SEEN] = dt
        taken += 1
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
