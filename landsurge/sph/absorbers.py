"""The absorbing far end of a valley (``valley.absorbing_end``): a damping zone (sponge layer) and an active
piston wall whose face moves with the wave it meets, so that the wave leaves the model instead of reflecting.

Compiled kernels called from the time loop (:func:`landsurge.sph.engine.run_steps`) each step; the piston's
parameters are set where the solver is built (:func:`landsurge.sph.scheme.piston_params`) and its running state
is in the loop's scalars (``S_PISTON_*``, :mod:`landsurge.sph.layout`).
"""
from __future__ import annotations

import math

from numba import njit, prange

from landsurge.sph.layout import (FLUID, F_VX, F_VY, F_X, F_Y, PISTON_BODY, P_DAMP_RATE, P_DAMP_X0, P_DAMP_X1,
                                  P_PISTON_BAND, P_PISTON_EXTREMUM_BAND, P_PISTON_FACE_OFFSET, P_PISTON_GAIN,
                                  P_PISTON_LEVEL, P_PISTON_NEAR_FIELD, P_PISTON_TIME_SCALE, P_PISTON_XMAX,
                                  P_PISTON_XMIN, S_PISTON_DIR, S_PISTON_EXTREMA, S_PISTON_EXT_FACE, S_PISTON_EXT_T,
                                  S_PISTON_EXT_VALUE, S_PISTON_HALF_PERIOD, S_PISTON_HELD_STEPS, S_PISTON_LAST_EXT_FACE,
                                  S_PISTON_LAST_EXT_T, S_PISTON_PREVIOUS_EXT_FACE, S_PISTON_PREVIOUS_HALF_PERIOD,
                                  S_PISTON_THIRD_EXT_FACE, S_PISTON_X, S_PISTON_X_HIGH, S_PISTON_X_LOW, WALL)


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
