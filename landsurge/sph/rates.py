"""Compiled SPH rate equations: equation of state, wall pressure, continuity and momentum.

Every function takes arrays and floats only.  The pair loops run over each
particle's Verlet list (``nbr[i]``: every particle within 2h + skin, fluid ones first,
built from the cells by :func:`landsurge.sph.cells.build_neighbour_list`) and skip
the pairs beyond the kernel's support 2h.  All loops are parallel over particles
(gather form: each particle sums over its neighbours, no write conflicts).

Sign conventions: r_ij = r_i - r_j, v_ij = v_i - v_j, grad_i W_ij = F_ij r_ij with
F_ij = (1/r) dW/dr <= 0.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from landsurge.sph.kernels import KERNEL_WENDLAND_C2, kernel_shape, kernel_shape_derivative_over_q
from landsurge.sph.layout import (DIFF_ANTUONO, DIFF_FOURTAKAS, DIFF_NONE, F_AXW, F_AYW, F_DRY, F_GRAD_RHO_X,
                                  F_GRAD_RHO_Y, F_MASS, F_P, F_P_OVER_RHO2, F_RHO, F_VOLUME, F_VX, F_VY, F_X, F_Y,
                                  FLUID, O_CELL_REACH, O_DIFFUSION, O_DIFFUSION_WALLS, O_KERNEL, O_NCX, O_NCY,
                                  O_VISCOSITY, O_WALL, O_WALL_CONTACT, O_WALL_NO_SLIP, O_WALL_PRESSURE_CLAMP, O_XSPH,
                                  P_ALPHA, P_B, P_C0, P_CELL, P_DELTA, P_ETA2, P_GAMMA, P_GX, P_GY, P_H, P_KERNEL_NORM,
                                  P_CONTACT_R0, P_LJ_D, P_LJ_P1, P_LJ_P2, P_LJ_R0, P_NU, P_FREE_SURFACE_DIV, P_RHO0,
                                  P_SHIFT_A, P_SHIFT_DIV, P_WALL_VISC_FACTOR, P_XMIN, P_YMIN, R_AX, R_AY, R_DIV_R,
                                  R_DRHO, R_GRAD_C_X, R_GRAD_C_Y, R_GRAD_RHO_X, R_GRAD_RHO_Y, R_NEIGHBOURS, R_VISC_DT,
                                  R_XSPH_X, R_XSPH_Y, VISC_ARTIFICIAL, VISC_LAMINAR, VISC_LAMINAR_ARTIFICIAL, WALL,
                                  WALL_ADAMI, WALL_DYNAMIC, WALL_LENNARD_JONES)


@njit(cache=True, inline="always")
def tait_pressure(rho, rho0, b_coeff, gamma):
    """Tait equation of state p = B((rho/rho0)^gamma - 1) (Batchelor 1967; Monaghan 1994 J. Comput. Phys. 110, eq. 3.3)."""
    ratio = rho / rho0
    if gamma == 7.0:
        r2 = ratio * ratio
        r4 = r2 * r2
        return b_coeff * (r4 * r2 * ratio - 1.0)
    return b_coeff * (ratio ** gamma - 1.0)


@njit(cache=True, inline="always")
def tait_density(p, rho0, b_coeff, gamma):
    """Inverse of the Tait equation: rho = rho0 (p/B + 1)^(1/gamma), for p > -B."""
    base = p / b_coeff + 1.0
    if base < 1e-6:
        base = 1e-6
    return rho0 * base ** (1.0 / gamma)


@njit(cache=True, inline="always")
def cell_rows(x, y, params, options):
    """Cell coordinates (cx, cy) of a point on the solver's grid; -1 outside."""
    cell = params[P_CELL]
    cx = int(math.floor((x - params[P_XMIN]) / cell))
    cy = int(math.floor((y - params[P_YMIN]) / cell))
    if cx < 0 or cy < 0 or cx >= options[O_NCX] or cy >= options[O_NCY]:
        return -1, -1
    return cx, cy


@njit(cache=True, parallel=True)
def compute_pressure(fields, kind, n_active, params):
    """Pressure of every fluid and wall particle from its density (Tait)."""
    rho0 = params[P_RHO0]
    b_coeff = params[P_B]
    gamma = params[P_GAMMA]
    for i in prange(n_active):
        fields[F_P, i] = tait_pressure(fields[F_RHO, i], rho0, b_coeff, gamma)


@njit(cache=True, parallel=True, fastmath=True)
def adami_wall_pressure(fields, kind, n_active, nbr, nbr_fluid, params, options):
    """Dummy-wall pressure extrapolated from the fluid (Adami, Hu & Adams 2012, J. Comput. Phys. 231, eq. 27).

    p_w = [sum_f p_f W_wf + (g - a_w) . sum_f rho_f r_wf W_wf] / sum_f W_wf, and rho_w from the
    inverse equation of state.  Wall particles without fluid neighbours get p = 0.  With the
    clamp option p_w >= 0, which keeps the free surface from sticking to walls.  The sums run over
    each wall particle's neighbour list (fluid particles only, see ``cells.build_neighbour_list``).
    """
    h = params[P_H]
    inv_h = 1.0 / h
    support2 = 4.0 * h * h
    kernel_id = options[O_KERNEL]
    clamp = options[O_WALL_PRESSURE_CLAMP] != 0
    for i in prange(n_active):
        if kind[i] != WALL:
            continue
        if fields[F_DRY, i] == 1.0:  # no fluid in the neighbour cells: the sums below would be empty
            fields[F_P, i] = 0.0
            fields[F_RHO, i] = tait_density(0.0, params[P_RHO0], params[P_B], params[P_GAMMA])
            continue
        xi = fields[F_X, i]
        yi = fields[F_Y, i]
        sum_w = 0.0
        sum_p = 0.0
        sum_rx = 0.0
        sum_ry = 0.0
        for k in range(nbr_fluid[i]):
            j = nbr[i, k]
            dx = xi - fields[F_X, j]
            dy = yi - fields[F_Y, j]
            r2 = dx * dx + dy * dy
            if r2 >= support2:
                continue
            w = kernel_shape(math.sqrt(r2) * inv_h, kernel_id)
            sum_w += w
            sum_p += fields[F_P, j] * w
            rho_w = fields[F_RHO, j] * w
            sum_rx += rho_w * dx
            sum_ry += rho_w * dy
        p_wall = 0.0
        if sum_w > 1e-12:
            gx = params[P_GX] - fields[F_AXW, i]
            gy = params[P_GY] - fields[F_AYW, i]
            p_wall = (sum_p + gx * sum_rx + gy * sum_ry) / sum_w
        if clamp and p_wall < 0.0:
            p_wall = 0.0
        fields[F_P, i] = p_wall
        fields[F_RHO, i] = tait_density(p_wall, params[P_RHO0], params[P_B], params[P_GAMMA])


@njit(cache=True, inline="always", fastmath=True)
def repulsion(r0, r, r2, strength, p1, p2, on_wall, m_other, m_self):
    """Lennard-Jones factor f of the pair acceleration f r_ij within r0 (Monaghan 1994, eq. 4.6):
    D ((r0/r)^p1 - (r0/r)^p2) / r^2; a wall particle takes the reaction, scaled by m_fluid / m_wall."""
    s = r0 / r
    f = strength * (s ** p1 - s ** p2) / r2
    if on_wall:
        f *= m_other / m_self
    return f


@njit(cache=True, inline="always", fastmath=True, error_model="numpy")
def wendland_fluid_pairs(i, n_pairs, nbr, pk, xi, yi, vxi, vyi, rhoi, pri, gxi, gyi, h, inv_h, support2, grad_norm,
                         eta2, art_coef, lam_coef, diff_coef, hydro_coeff, gx, gy, anto_flag, xsph_coef, shift_flag,
                         mu_scale, mu_cap, full, shifting):
    """The fluid-fluid sums of fluid particle i over nbr[i, :n_pairs] with the Wendland C2 kernel (Wendland 1995;
    W = alpha_D (1 - q/2)^4 (2q + 1)), for :func:`compute_rates`, whose docstring gives each term: continuity and
    momentum (Monaghan 1992, eq. 2.9; Gomez-Gesteira et al. 2010, eqs. 1-2), artificial viscosity (Monaghan
    1992, eq. 4.2), laminar viscosity (Lo & Shao 2002, eq. 9), delta-SPH (Molteni & Colagrossi 2009, eq. 8, with
    the Fourtakas et al. 2019 eq. 13 or the Antuono et al. 2010 correction), XSPH (Monaghan 1989, eq. 2.6) and
    the free-surface divergence (Lee et al. 2008); in one loop without branches that LLVM compiles to SIMD
    gathers.  pk[j] holds particle j's x, y, vx, vy, rho, m, p/rho^2, m/rho and density gradient, side by
    side (one cache line or two per neighbour instead of ten).  ``full`` and ``shifting`` are constants at each
    call: full = False compiles the loop without the laminar viscosity, XSPH and Fourtakas terms (zero
    coefficients then), which are a fifth of its arithmetic; the concentration gradient of particle shifting
    is summed when either is True (with a zero coefficient when shifting is off)."""
    anto_half = 0.5 * anto_flag
    drho = ax = ay = xsph_x = xsph_y = div_r = m00 = m01 = m11 = bx = by = cx = cy = 0.0
    vdt_q = n_neigh = 0
    for k in range(n_pairs):
        j = nbr[i, k]
        dx = xi - pk[j, 0]
        dy = yi - pk[j, 1]
        r2 = dx * dx + dy * dy
        inside = (r2 < support2) & (r2 > 1e-24)
        q = math.sqrt(r2) * inv_h
        a_w = 1.0 - 0.5 * q
        a_w3 = a_w * a_w * a_w
        grad = grad_norm * -5.0 * a_w3 if inside else 0.0
        mj = pk[j, 5]
        rhoj = pk[j, 4]
        dvx = vxi - pk[j, 2]
        dvy = vyi - pk[j, 3]
        vdotr = dvx * dx + dvy * dy
        drho += mj * vdotr * grad
        inv_r2 = 1.0 / (r2 + eta2)
        mu_term = h * vdotr * inv_r2
        inv_rho_sum = 1.0 / (rhoi + rhoj)
        pij = pri + pk[j, 6]
        pij -= art_coef * mu_term * inv_rho_sum if vdotr < 0.0 else 0.0
        ax -= mj * pij * grad * dx
        ay -= mj * pij * grad * dy
        abs_mu = min(abs(mu_term), mu_cap) if inside else 0.0
        vdt_q = max(vdt_q, np.int64(abs_mu * mu_scale))
        vol_j = pk[j, 7]
        div_r -= vol_j * grad * r2
        n_neigh += 1 if inside else 0
        drho_ij = rhoi - rhoj
        psi = drho_ij - anto_half * ((gxi + pk[j, 8]) * dx + (gyi + pk[j, 9]) * dy)
        fv = grad * vol_j * anto_flag
        m00 -= fv * dx * dx
        m01 -= fv * dx * dy
        m11 -= fv * dy * dy
        bx -= drho_ij * fv * dx
        by -= drho_ij * fv * dy
        if full:
            psi -= hydro_coeff * (gx * dx + gy * dy)
            lam = lam_coef * mj * grad * r2 * inv_r2 * inv_rho_sum
            ax += lam * dvx
            ay += lam * dvy
            w_xsph = a_w3 * a_w * (2.0 * q + 1.0) if inside else 0.0
            coef = xsph_coef * mj * inv_rho_sum * w_xsph
            xsph_x -= coef * dvx
            xsph_y -= coef * dvy
        if full or shifting:
            fc = shift_flag * vol_j * grad
            cx += fc * dx
            cy += fc * dy
        drho += diff_coef * psi * grad * r2 * inv_r2 * vol_j
    return drho, ax, ay, xsph_x, xsph_y, div_r, vdt_q, n_neigh, m00, m01, m11, bx, by, cx, cy


@njit(cache=True, parallel=True, fastmath=True, error_model="numpy")
def compute_rates(fields, kind, n_active, nbr, nbr_fluid, nbr_wall, params, options, rates, pk):
    """Density and velocity rates of all particles (Gomez-Gesteira et al. 2010, J. Hydraul. Res. 48 sup1, eqs. 1-2).

    Fluid particle i:
      continuity       d rho_i/dt = sum_j m_j v_ij . grad_i W_ij                 (Monaghan 1992, eq. 2.9)
      momentum         d v_i/dt = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) grad_i W_ij + g
      artificial visc. Pi_ij = -alpha c0 mu_ij / rho_ij, mu_ij = h v_ij.r_ij/(r^2 + eta^2), v_ij.r_ij < 0
                                                                                   (Monaghan 1992, eq. 4.2)
      laminar visc.    + sum_j m_j 4 nu r_ij.grad_i W_ij / ((rho_i + rho_j)(r^2 + eta^2)) v_ij
                                                                                   (Lo & Shao 2002, eq. 9; Morris et al. 1997)
      delta-SPH        + delta h c0 sum_j 2 (rho_i - rho_j - rho^H_ij) r_ij.grad_i W_ij/(r^2+eta^2) m_j/rho_j
                       (Molteni & Colagrossi 2009, eq. 8; rho^H_ij = rho0 g.r_ij / c0^2, the first-order form of
                       Fourtakas et al. 2019, Comput. Fluids 190, eq. 13; fluid pairs only); or, "antuono",
                       rho^H_ij = (G_i + G_j)/2 . r_ij with G the renormalized density gradients (the delta-SPH
                       of Antuono, Colagrossi, Marrone & Molteni 2010, Comput. Phys. Commun. 181, 532):
                       G_i = L_i sum_j (rho_j - rho_i) grad_i W_ij V_j, L_i = [-sum_j V_j r_ij (x) grad_i W_ij]^-1
                       over fluid neighbours (the kernel-gradient correction of Randles & Libersky 1996, Comput.
                       Methods Appl. Mech. Eng. 139), exact for a linear density wherever L_i is invertible, also
                       at a free surface, so a resting surface keeps its density.  G is summed in this same pair
                       loop and used by the next evaluation (half a time step later; the first one of a run
                       uses G = 0): one neighbour pass instead of two.  Where the neighbours do not span the
                       plane (det L_i^-1 <= 1e-3, a particle alone or in a line) G_i = 0 (Molteni's term).
                       Option (density_diffusion.walls, Adami walls only): the same sum also over the dummy
                       wall particles w, psi = rho_i - rho_w - rho0 g.r_iw / c0^2, with the density of the
                       wall's extrapolated (and clamped) pressure, which carries the hydrostatic difference
                       (Adami's eq. 27), as DualSPHysics' density diffusion also sums over its boundary
                       particles when their densities are extrapolated from the fluid (mDBC: English et al.
                       2022, Comp. Part. Mech. 9) and not over dynamic ones: the diffusion then has its full
                       support at a wall instead of a half-kernel; G_i is not used with wall pairs (it reaches
                       2h into the wall, where the fluid's gradient is not defined)
      Lennard-Jones    + D ((r0/r)^p1 - (r0/r)^p2) r_ij / r^2 for wall j within r0 (Monaghan 1994, eq. 4.6)
      contact          the same repulsion added to dummy or dynamic walls within r_c = 0.75 dx (option): zero
                       while a fluid particle keeps its lattice distance dx from the wall, it stops a fluid
                       centre from crossing the wall face (0.5 dx beyond the first wall row) in impacts and
                       squeezed gaps, where the extrapolated wall pressure alone lets it through
      XSPH             eps sum_j m_j/rho_ij (v_j - v_i) W_ij                     (Monaghan 1989, eq. 2.6)
    Viscous terms act between fluid and walls only with the no-slip option (free slip otherwise), scaled by
    the wall viscosity factor (DualSPHysics' ViscoBoundFactor).
    Wall particle i: the same momentum sum over fluid neighbours only (the fluid force on the wall per
    unit wall mass, for read-back) and, for dynamic walls, continuity (Crespo et al. 2007, CMC 5).
    Also the divergence of position (free-surface detection, Lee et al. 2008 J. Comput. Phys. 227) and the
    viscous time-step term (Monaghan & Kos 1999).

    The fluid-fluid pairs of a fluid particle (the bulk of the work) run, with the Wendland kernel, in a loop
    without branches over the contiguous first part of its neighbour list, which LLVM compiles to SIMD
    gathers: the terms a scene leaves off enter with zero coefficients, the pairs beyond 2h with zero kernel
    gradient, and the time-step term max |mu_ij| is taken over integers (|mu| in units of c0 / 2^40, rounded
    up: a maximum over floats keeps LLVM from vectorizing); its neighbours' values come from a packed copy ``pk``
    (one row per particle, filled here).  Without laminar viscosity, XSPH and the Fourtakas term (the default)
    the loop is compiled without them.  The same pairs with other kernels, the fluid-wall pairs (Lennard-Jones,
    contact, wall viscosity) and the sums of wall particles run in the general loop (a loop like this one for
    the fluid-wall pairs was measured no faster: they are 1-2 % of a fluid particle's list entries).
    """
    h = params[P_H]
    inv_h = 1.0 / h
    support2 = 4.0 * h * h
    w_norm = params[P_KERNEL_NORM]
    grad_norm = w_norm * inv_h * inv_h  # (1/r) dW/dr = alpha_D/h^2 f'(q)/q
    c0 = params[P_C0]
    alpha = params[P_ALPHA]
    nu = params[P_NU]
    eta2 = params[P_ETA2]
    delta_hc0 = params[P_DELTA] * h * c0
    rho_h_coeff = params[P_RHO0] / (c0 * c0)
    gx = params[P_GX]
    gy = params[P_GY]
    lj_d = params[P_LJ_D]
    lj_r0 = params[P_LJ_R0]
    lj_p1 = params[P_LJ_P1]
    lj_p2 = params[P_LJ_P2]
    kernel_id = options[O_KERNEL]
    visc = options[O_VISCOSITY]
    use_artificial = visc == VISC_ARTIFICIAL or visc == VISC_LAMINAR_ARTIFICIAL
    use_laminar = visc == VISC_LAMINAR or visc == VISC_LAMINAR_ARTIFICIAL
    wall_model = options[O_WALL]
    lennard_jones = wall_model == WALL_LENNARD_JONES
    contact = options[O_WALL_CONTACT] != 0 and not lennard_jones
    contact_r0 = params[P_CONTACT_R0]
    diffusion = options[O_DIFFUSION]
    hydrostatic_diffusion = diffusion == DIFF_FOURTAKAS
    renormalised_diffusion = diffusion == DIFF_ANTUONO
    wall_diffusion = diffusion != DIFF_NONE and options[O_DIFFUSION_WALLS] != 0
    pgx = fields[F_GRAD_RHO_X]
    pgy = fields[F_GRAD_RHO_Y]
    use_xsph = options[O_XSPH] != 0
    wall_visc = params[P_WALL_VISC_FACTOR] if options[O_WALL_NO_SLIP] != 0 else 0.0
    width = nbr.shape[1]
    # the SIMD loop's coefficients: a term a scene leaves off enters with a zero coefficient
    fast_kernel = kernel_id == KERNEL_WENDLAND_C2
    art_coef = 2.0 * alpha * c0 if use_artificial else 0.0
    lam_coef = 4.0 * nu if use_laminar else 0.0
    diff_coef = 2.0 * delta_hc0 if diffusion != DIFF_NONE else 0.0
    hydro_coeff = rho_h_coeff if hydrostatic_diffusion else 0.0
    anto_flag = 1.0 if renormalised_diffusion else 0.0
    xsph_coef = 2.0 * w_norm if use_xsph else 0.0
    use_shifting = params[P_SHIFT_A] > 0.0
    shift_full = params[P_SHIFT_DIV]
    shift_surface = params[P_FREE_SURFACE_DIV]
    shift_flag = 1.0 if use_shifting else 0.0
    mu_scale = 1099511627776.0 / c0  # 2^40 / c0
    mu_cap = 1.0e6 * c0
    # no laminar viscosity, XSPH or Fourtakas term: the SIMD loop is compiled without them
    lean = lam_coef == 0.0 and xsph_coef == 0.0 and hydro_coeff == 0.0
    px = fields[F_X]
    py = fields[F_Y]
    pvx = fields[F_VX]
    pvy = fields[F_VY]
    prho = fields[F_RHO]
    pmass = fields[F_MASS]
    p_rho2 = fields[F_P_OVER_RHO2]
    pvol = fields[F_VOLUME]
    for i in prange(n_active):
        p_rho2[i] = fields[F_P, i] / (prho[i] * prho[i])
        pvol[i] = pmass[i] / prho[i]
        if fast_kernel:
            pk[i, 0] = px[i]
            pk[i, 1] = py[i]
            pk[i, 2] = pvx[i]
            pk[i, 3] = pvy[i]
            pk[i, 4] = prho[i]
            pk[i, 5] = pmass[i]
            pk[i, 6] = p_rho2[i]
            pk[i, 7] = pvol[i]
            pk[i, 8] = pgx[i]
            pk[i, 9] = pgy[i]
    for i in prange(n_active):
        ki = kind[i]
        xi = px[i]
        yi = py[i]
        vxi = pvx[i]
        vyi = pvy[i]
        rhoi = prho[i]
        mi = pmass[i]
        pri = p_rho2[i]
        gxi = pgx[i]
        gyi = pgy[i]
        m00 = 0.0
        m01 = 0.0
        m11 = 0.0
        bx = 0.0
        by = 0.0
        drho = 0.0
        ax = 0.0
        ay = 0.0
        xsph_x = 0.0
        xsph_y = 0.0
        cx = 0.0
        cy = 0.0
        div_r = 0.0
        visc_dt = 0.0
        n_neigh = 0
        vdt_q = 0
        n_f = nbr_fluid[i]
        fast_hi = 0  # fluid neighbours [0, fast_hi) in the SIMD loop, the rest in the general loop
        g_hi = 0
        g2 = width - nbr_wall[i]
        if ki == WALL:
            g2 = width
            if fields[F_DRY, i] != 0.0:  # dry (no fluid near: every sum is zero) or fixed (nobody reads its force)
                n_f = 0
            g_hi = n_f
        elif fast_kernel:
            fast_hi = n_f
        else:
            g_hi = n_f
        if fast_hi > 0:  # three calls, so that ``full`` and ``shifting`` are constants in each inlined copy
            if lean and use_shifting:
                (drho, ax, ay, xsph_x, xsph_y, div_r, vdt_q, n_neigh, m00, m01, m11, bx, by, cx,
                 cy) = wendland_fluid_pairs(
                    i, fast_hi, nbr, pk, xi, yi, vxi, vyi, rhoi, pri, gxi, gyi, h, inv_h, support2, grad_norm,
                    eta2, art_coef, lam_coef, diff_coef, hydro_coeff, gx, gy, anto_flag, xsph_coef, shift_flag,
                    mu_scale, mu_cap, False, True)
            elif lean:
                (drho, ax, ay, xsph_x, xsph_y, div_r, vdt_q, n_neigh, m00, m01, m11, bx, by, cx,
                 cy) = wendland_fluid_pairs(
                    i, fast_hi, nbr, pk, xi, yi, vxi, vyi, rhoi, pri, gxi, gyi, h, inv_h, support2, grad_norm,
                    eta2, art_coef, lam_coef, diff_coef, hydro_coeff, gx, gy, anto_flag, xsph_coef, shift_flag,
                    mu_scale, mu_cap, False, False)
            else:
                (drho, ax, ay, xsph_x, xsph_y, div_r, vdt_q, n_neigh, m00, m01, m11, bx, by, cx,
                 cy) = wendland_fluid_pairs(
                    i, fast_hi, nbr, pk, xi, yi, vxi, vyi, rhoi, pri, gxi, gyi, h, inv_h, support2, grad_norm,
                    eta2, art_coef, lam_coef, diff_coef, hydro_coeff, gx, gy, anto_flag, xsph_coef, shift_flag,
                    mu_scale, mu_cap, True, False)
        if vdt_q > 0:
            visc_dt = (vdt_q + 1) / mu_scale
        for part in range(2):
            k_lo = 0 if part == 0 else g2
            k_hi = g_hi if part == 0 else width
            for k in range(k_lo, k_hi):
                j = nbr[i, k]
                dx = xi - px[j]
                dy = yi - py[j]
                r2 = dx * dx + dy * dy
                if r2 >= support2 or r2 < 1e-24:
                    continue
                kj = kind[j]
                r = math.sqrt(r2)
                if lennard_jones and (ki == WALL or kj == WALL):
                    if r < lj_r0:
                        f = repulsion(lj_r0, r, r2, lj_d, lj_p1, lj_p2, ki == WALL, pmass[j], mi)
                        ax += f * dx
                        ay += f * dy
                    continue
                if contact and (ki == WALL or kj == WALL) and r < contact_r0:
                    f = repulsion(contact_r0, r, r2, lj_d, lj_p1, lj_p2, ki == WALL, pmass[j], mi)
                    ax += f * dx
                    ay += f * dy
                q = r * inv_h
                grad = grad_norm * kernel_shape_derivative_over_q(q, kernel_id)
                mj = pmass[j]
                rhoj = prho[j]
                dvx = vxi - pvx[j]
                dvy = vyi - pvy[j]
                vdotr = dvx * dx + dvy * dy
                drho += mj * vdotr * grad
                pij = pri + p_rho2[j]
                inv_r2 = 1.0 / (r2 + eta2)
                mu_term = h * vdotr * inv_r2
                visc_scale = 1.0 if kj == FLUID and ki == FLUID else wall_visc
                if use_artificial and vdotr < 0.0:
                    pij -= visc_scale * alpha * c0 * mu_term * 2.0 / (rhoi + rhoj)
                ax -= mj * pij * grad * dx
                ay -= mj * pij * grad * dy
                if use_laminar:
                    lam = visc_scale * mj * 4.0 * nu * grad * r2 * inv_r2 / (rhoi + rhoj)
                    ax += lam * dvx
                    ay += lam * dvy
                if ki == FLUID:
                    abs_mu = abs(mu_term)
                    if abs_mu > visc_dt:
                        visc_dt = abs_mu
                    vol_j = pvol[j]
                    div_r -= vol_j * grad * r2
                    n_neigh += 1
                    if use_shifting:
                        cx += vol_j * grad * dx
                        cy += vol_j * grad * dy
                    if kj == FLUID:
                        if diffusion != DIFF_NONE:
                            psi = rhoi - rhoj
                            if hydrostatic_diffusion:
                                psi -= rho_h_coeff * (gx * dx + gy * dy)
                            elif renormalised_diffusion:
                                psi -= 0.5 * ((gxi + pgx[j]) * dx + (gyi + pgy[j]) * dy)
                                fv = grad * vol_j
                                m00 -= fv * dx * dx
                                m01 -= fv * dx * dy
                                m11 -= fv * dy * dy
                                bx -= (rhoi - rhoj) * fv * dx
                                by -= (rhoi - rhoj) * fv * dy
                            drho += delta_hc0 * 2.0 * psi * grad * r2 * inv_r2 * vol_j
                        if use_xsph:
                            w = w_norm * kernel_shape(q, kernel_id)
                            coef = mj * 2.0 / (rhoi + rhoj) * w
                            xsph_x -= coef * dvx
                            xsph_y -= coef * dvy
                    elif wall_diffusion:
                        psi = rhoi - rhoj - rho_h_coeff * (gx * dx + gy * dy)
                        drho += delta_hc0 * 2.0 * psi * grad * r2 * inv_r2 * vol_j
        if ki == FLUID:
            ax += gx
            ay += gy
        elif wall_model != WALL_DYNAMIC:
            drho = 0.0
        rates[R_DRHO, i] = drho
        rates[R_AX, i] = ax
        rates[R_AY, i] = ay
        rates[R_XSPH_X, i] = xsph_x
        rates[R_XSPH_Y, i] = xsph_y
        rates[R_DIV_R, i] = div_r
        rates[R_VISC_DT, i] = visc_dt
        rates[R_NEIGHBOURS, i] = n_neigh
        det = m00 * m11 - m01 * m01
        if use_shifting and ki == FLUID and div_r < shift_full:
            # the free surface cuts the kernel: grad C has a part normal to the surface, which would push the
            # water out through it; near the surface only its tangential part is kept, the normal from the
            # renormalized gradient L_i grad C (Marrone et al. 2010, J. Comput. Phys. 229, eq. 9); at it none
            nx = 0.0
            ny = 0.0
            if div_r >= shift_surface and det > 1e-3:
                nx = (m11 * cx - m01 * cy) / det
                ny = (m00 * cy - m01 * cx) / det
            nn = math.sqrt(nx * nx + ny * ny)
            if nn > 0.0:
                nx /= nn
                ny /= nn
                dot = cx * nx + cy * ny
                cx -= dot * nx
                cy -= dot * ny
            else:
                cx = 0.0
                cy = 0.0
        rates[R_GRAD_C_X, i] = cx
        rates[R_GRAD_C_Y, i] = cy
        if det > 1e-3:
            rates[R_GRAD_RHO_X, i] = (m11 * bx - m01 * by) / det
            rates[R_GRAD_RHO_Y, i] = (m00 * by - m01 * bx) / det
        else:
            rates[R_GRAD_RHO_X, i] = 0.0
            rates[R_GRAD_RHO_Y, i] = 0.0


@njit(cache=True)
def evaluate(fields, kind, n_active, nbr, nbr_fluid, nbr_wall, params, options, rates, pack):
    """One full rate evaluation: pressures, wall pressures (Adami), rates; with Antuono's diffusion the
    density gradients the rates found are kept (F_GRAD_RHO_*) for the next evaluation."""
    compute_pressure(fields, kind, n_active, params)
    if options[O_WALL] == WALL_ADAMI:
        adami_wall_pressure(fields, kind, n_active, nbr, nbr_fluid, params, options)
    compute_rates(fields, kind, n_active, nbr, nbr_fluid, nbr_wall, params, options, rates, pack)
    if options[O_DIFFUSION] == DIFF_ANTUONO:
        keep_gradients(fields, n_active, rates)


@njit(cache=True, parallel=True)
def keep_gradients(fields, n_active, rates):
    """F_GRAD_RHO_* <- this evaluation's renormalized density gradients, read by the next one (a separate row:
    no particle's gradient changes while the others read it)."""
    for i in prange(n_active):
        fields[F_GRAD_RHO_X, i] = rates[R_GRAD_RHO_X, i]
        fields[F_GRAD_RHO_Y, i] = rates[R_GRAD_RHO_Y, i]


@njit(cache=True, parallel=True)
def mark_dry_walls(fields, kind, body, n_active, cell_fluid, params, options):
    """F_DRY = 1 for each wall particle with no fluid particle in the (2 reach + 1)^2 cells around it (from the
    per-cell fluid counts of the sort); its wall pressure and rates are then skipped.  The neighbour loops scan
    exactly these cells, so the result is identical: a dry region costs a few cell lookups per wall particle
    instead of its neighbour sums.  F_DRY = 2 for a wet wall particle of the fixed walls (body 0) that is not a
    dynamic boundary particle: its pressure is extrapolated as usual, but its rate sums (the fluid's force on
    it, read back only for moving bodies) are skipped; dynamic walls keep them (their continuity equation).
    Returns the number of dry wall particles."""
    ncx = options[O_NCX]
    ncy = options[O_NCY]
    reach = options[O_CELL_REACH]
    for i in prange(n_active):
        fields[F_DRY, i] = 0.0
        if kind[i] != WALL:
            continue
        cx, cy = cell_rows(fields[F_X, i], fields[F_Y, i], params, options)
        if cx < 0:
            continue
        wet = 0
        for row in range(max(cy - reach, 0), min(cy + reach, ncy - 1) + 1):
            for col in range(max(cx - reach, 0), min(cx + reach, ncx - 1) + 1):
                wet += cell_fluid[row * ncx + col]
        if wet == 0:
            fields[F_DRY, i] = 1.0
        elif body[i] == 0 and options[O_WALL] != WALL_DYNAMIC:
            fields[F_DRY, i] = 2.0
    dry = 0
    for i in range(n_active):
        if fields[F_DRY, i] == 1.0:
            dry += 1
    return dry
