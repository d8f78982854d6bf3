"""Density re-initialisation filters and free-surface density correction (compiled).

* Shepard filter: rho_i = sum_j m_j W_ij / sum_j (m_j/rho_j) W_ij (Panizzo 2004; Gomez-Gesteira et al. 2010, eq. 20).
* First-order MLS filter: rho_i = sum_j m_j W^MLS_ij with W^MLS_ij = (beta0 + beta1 x_ij + beta2 y_ij) W_ij,
  beta = A^-1 (1, 0, 0), A = sum_j W_ij [1 x y; x x^2 xy; y xy y^2]_ij m_j/rho_j
  (Colagrossi & Landrini 2003, J. Comput. Phys. 191, eqs. 18-20); falls back to Shepard where A is singular.
* Free-surface particles (divergence of position below a threshold, Lee et al. 2008) can have their
  density reset to rho0 (zero pressure) at each re-initialisation, as Miao et al. correct the
  kernel-truncated density of surface particles.

The sums run over fluid neighbours (and the particle itself), as in SPHysics: the front part of each
particle's neighbour list, which holds only fluid particles.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from landsurge.sph.kernels import kernel_shape
from landsurge.sph.layout import (F_MASS, F_RHO, F_X, F_Y, FLUID, O_FREE_SURFACE_RESET, O_KERNEL, O_REINIT,
                                  P_FREE_SURFACE_DIV, P_H, P_KERNEL_NORM, P_RHO0, R_DIV_R, REINIT_MLS, REINIT_NONE)


@njit(cache=True, inline="always")
def pair_weight(fields, xi, yi, j, support2, inv_h, w_norm, kernel_id):
    """r_ij and W_ij of particle j seen from (xi, yi); W = 0 beyond the support (the lists reach 2h + skin)."""
    dx = xi - fields[F_X, j]
    dy = yi - fields[F_Y, j]
    r2 = dx * dx + dy * dy
    if r2 >= support2:
        return dx, dy, 0.0
    return dx, dy, w_norm * kernel_shape(math.sqrt(r2) * inv_h, kernel_id)


@njit(cache=True, parallel=True)
def reinitialise_density(fields, kind, n_active, nbr, nbr_fluid, params, options, rates, new_rho):
    """Apply the Shepard or MLS filter to all fluid particles; returns nothing (writes fields[F_RHO])."""
    method = options[O_REINIT]
    if method == REINIT_NONE:
        return
    h = params[P_H]
    inv_h = 1.0 / h
    support2 = 4.0 * h * h
    w_norm = params[P_KERNEL_NORM]
    kernel_id = options[O_KERNEL]
    use_mls = method == REINIT_MLS
    for i in prange(n_active):
        new_rho[i] = fields[F_RHO, i]
        if kind[i] != FLUID:
            continue
        xi = fields[F_X, i]
        yi = fields[F_Y, i]
        sum_mw = 0.0
        sum_vw = 0.0
        a00 = a01 = a02 = a11 = a12 = a22 = 0.0
        # the particle itself (r = 0), then its fluid neighbours
        w_self = w_norm * kernel_shape(0.0, kernel_id)
        vol_self = fields[F_MASS, i] / fields[F_RHO, i]
        sum_mw += fields[F_MASS, i] * w_self
        sum_vw += vol_self * w_self
        if use_mls:
            a00 += vol_self * w_self
        for k in range(nbr_fluid[i]):
            j = nbr[i, k]
            dx, dy, w = pair_weight(fields, xi, yi, j, support2, inv_h, w_norm, kernel_id)
            vol = fields[F_MASS, j] / fields[F_RHO, j]
            sum_mw += fields[F_MASS, j] * w
            sum_vw += vol * w
            if use_mls:
                vw = vol * w
                a00 += vw
                a01 += vw * dx
                a02 += vw * dy
                a11 += vw * dx * dx
                a12 += vw * dx * dy
                a22 += vw * dy * dy
        rho_new = sum_mw / sum_vw if sum_vw > 0.0 else fields[F_RHO, i]
        if use_mls:
            # cofactors of the symmetric 3x3 matrix A: beta = first column of A^-1
            c00 = a11 * a22 - a12 * a12
            c01 = -(a01 * a22 - a12 * a02)
            c02 = a01 * a12 - a11 * a02
            det = a00 * c00 + a01 * c01 + a02 * c02
            if abs(det) > 1e-12 * (a00 * a11 * a22 + 1e-300):
                beta0 = c00 / det
                beta1 = c01 / det
                beta2 = c02 / det
                total = fields[F_MASS, i] * beta0 * w_self
                for k in range(nbr_fluid[i]):
                    j = nbr[i, k]
                    dx, dy, w = pair_weight(fields, xi, yi, j, support2, inv_h, w_norm, kernel_id)
                    total += fields[F_MASS, j] * (beta0 + beta1 * dx + beta2 * dy) * w
                if total > 0.0:
                    rho_new = total
        if options[O_FREE_SURFACE_RESET] != 0 and rates[R_DIV_R, i] < params[P_FREE_SURFACE_DIV]:
            rho_new = params[P_RHO0]
        new_rho[i] = rho_new
    for i in prange(n_active):
        if kind[i] == FLUID:
            fields[F_RHO, i] = new_rho[i]


def free_surface_mask(div_r: np.ndarray, threshold: float) -> np.ndarray:
    """Free-surface particles: divergence of position below ``threshold`` (Lee et al. 2008, about 1.5 in 2D)."""
    return div_r < threshold
