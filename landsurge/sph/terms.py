"""The pair terms of the SPH rate equations, one small inlined function each, called by both pair loops of
:func:`landsurge.sph.rates.compute_rates` (the branch-free SIMD loop of Wendland fluid pairs and the general
loop of other kernels, wall pairs and wall particles), so that each term is written once.

Notation (rates.py): r_ij = r_i - r_j, v_ij = v_i - v_j, grad_i W_ij = F_ij r_ij with ``grad`` = F_ij <= 0,
``inv_r2`` = 1 / (r^2 + eta^2), eta^2 = 0.01 h^2.  A function returns the pair's scalar factor; the caller
multiplies it by the components of r_ij or v_ij.  Each is compiled into its caller (``inline="always"``, in
numba's IR), so a loop that calls it compiles to the same code as the expression written in place, under the
caller's floating-point flags: the SIMD loop's fastmath, the general loop's strict IEEE arithmetic.
"""
from __future__ import annotations

from numba import njit


@njit(cache=True, inline="always")
def continuity(m_j, vdotr, grad):
    """d rho_i/dt += m_j v_ij . grad_i W_ij (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30, eq. 2.9)."""
    return m_j * vdotr * grad


@njit(cache=True, inline="always")
def viscous_mu(h, vdotr, inv_r2):
    """mu_ij = h v_ij . r_ij / (r^2 + eta^2) (Monaghan 1992, eq. 4.2; its magnitude is also the viscous
    time-step term of Monaghan & Kos 1999)."""
    return h * vdotr * inv_r2


@njit(cache=True, inline="always")
def artificial_viscosity(coef, mu, inv_rho_sum, vdotr):
    """Pi_ij = -alpha c0 mu_ij / rho_ij with rho_ij = (rho_i + rho_j) / 2, for approaching pairs only
    (Monaghan 1992, eq. 4.2): with ``coef`` = 2 alpha c0 (times the wall viscosity factor for a wall pair) and
    ``inv_rho_sum`` = 1 / (rho_i + rho_j) this returns -Pi_ij, to subtract from p_i/rho_i^2 + p_j/rho_j^2."""
    return coef * mu * inv_rho_sum if vdotr < 0.0 else 0.0


@njit(cache=True, inline="always")
def pressure_factor(m_j, pij, grad):
    """dv_i/dt -= m_j (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) grad_i W_ij (Monaghan 1992, eq. 2.9 with eq. 4.2):
    the factor of r_ij."""
    return m_j * pij * grad


@njit(cache=True, inline="always")
def laminar_viscosity(coef, m_j, grad, r2, inv_r2, inv_rho_sum):
    """dv_i/dt += m_j 4 nu r_ij . grad_i W_ij / ((rho_i + rho_j)(r^2 + eta^2)) v_ij (Lo & Shao 2002, Appl. Ocean
    Res. 24, eq. 9; Morris, Fox & Zhu 1997): with ``coef`` = 4 nu (times the wall factor), the factor of v_ij."""
    return coef * m_j * grad * r2 * inv_r2 * inv_rho_sum


@njit(cache=True, inline="always")
def diffusion_psi(rho_i, rho_j, half_gradients, gradients_dot_r, hydro_coeff, g_dot_r):
    """psi_ij = rho_i - rho_j - rho^H_ij, the density difference the delta-SPH diffusion smooths: rho^H_ij =
    (G_i + G_j)/2 . r_ij with the renormalised gradients G (Antuono et al. 2010, Comput. Phys. Commun. 181;
    ``half_gradients`` = 0.5, ``gradients_dot_r`` = (G_i + G_j) . r_ij), or rho0 g . r_ij / c0^2 (Fourtakas et al.
    2019, Comput. Fluids 190, eq. 13, first order; ``hydro_coeff`` = rho0 / c0^2); both coefficients 0: Molteni &
    Colagrossi (2009)."""
    return rho_i - rho_j - half_gradients * gradients_dot_r - hydro_coeff * g_dot_r


@njit(cache=True, inline="always")
def density_diffusion(coef, psi, grad, r2, inv_r2, vol_j):
    """d rho_i/dt += delta h c0 2 psi_ij r_ij . grad_i W_ij / (r^2 + eta^2) V_j (Molteni & Colagrossi 2009,
    Comput. Phys. Commun. 180, eq. 8), ``coef`` = 2 delta h c0."""
    return coef * psi * grad * r2 * inv_r2 * vol_j


@njit(cache=True, inline="always")
def xsph(coef, m_j, inv_rho_sum, w):
    """XSPH: v_i += eps sum_j m_j / rho_ij (v_j - v_i) W_ij (Monaghan 1989, J. Comput. Phys. 82, eq. 2.6), with
    rho_ij the mean density: ``coef`` = 2 alpha_D (the kernel's norm) and ``w`` the kernel's shape, the factor of
    -v_ij (eps applied by the integrator)."""
    return coef * m_j * inv_rho_sum * w


@njit(cache=True, inline="always")
def position_divergence(vol_j, grad, r2):
    """div r_i = -sum_j V_j r_ij . grad_i W_ij, about 2 inside the water and less at its surface (free-surface
    detection, Lee et al. 2008, J. Comput. Phys. 227): one pair's part."""
    return -vol_j * grad * r2


@njit(cache=True, inline="always")
def concentration_gradient(vol_j, grad):
    """grad C_i = sum_j V_j grad_i W_ij, the particle concentration's gradient that particle shifting moves
    particles down (Lind et al. 2012, J. Comput. Phys. 231; Skillen et al. 2013): the factor of r_ij."""
    return vol_j * grad


@njit(cache=True, inline="always")
def renormalisation_sums(fv, dx, dy, rho_diff):
    """One pair's parts of L_i^-1 = -sum_j V_j r_ij (x) grad_i W_ij and of sum_j (rho_j - rho_i) grad_i W_ij V_j,
    for the renormalised density gradient G_i (Randles & Libersky 1996; Antuono et al. 2010), ``fv`` = V_j F_ij,
    ``rho_diff`` = rho_i - rho_j: (dm00, dm01, dm11, dbx, dby) to subtract."""
    return fv * dx * dx, fv * dx * dy, fv * dy * dy, rho_diff * fv * dx, rho_diff * fv * dy


@njit(cache=True, inline="always")
def repulsion(r0, r, r2, strength, p1, p2, on_wall, m_other, m_self):
    """Lennard-Jones factor f of the pair acceleration f r_ij within r0 (Monaghan 1994, J. Comput. Phys. 110,
    eq. 4.6): D ((r0/r)^p1 - (r0/r)^p2) / r^2; a wall particle takes the reaction, scaled by m_fluid / m_wall."""
    s = r0 / r
    f = strength * (s ** p1 - s ** p2) / r2
    if on_wall:
        f *= m_other / m_self
    return f


@njit(cache=True, inline="always")
def extrapolated_wall_pressure(sum_p, sum_rx, sum_ry, sum_w, gx, gy):
    """Dummy-wall pressure p_w = [sum_f p_f W_wf + (g - a_w) . sum_f rho_f r_wf W_wf] / sum_f W_wf (Adami, Hu &
    Adams 2012, J. Comput. Phys. 231, eq. 27), from the sums over the wall particle's fluid neighbours; (gx, gy)
    = g - a_w, the gravity less the wall's acceleration."""
    return (sum_p + gx * sum_rx + gy * sum_ry) / sum_w
