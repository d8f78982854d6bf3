"""Smoothing kernels for 2D SPH, all with compact support 2h.

Each kernel is written as W(r, h) = alpha_D(h) * f(q), q = r / h, so a compiled
loop needs only the dimensionless shape f(q), its derivative f'(q) and the
normalisation alpha_D = c / h**2.  Kernels are selected by a registered name;
the compiled code receives the kernel's integer id.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

SUPPORT_RADIUS_OVER_H = 2.0

KERNEL_QUADRATIC = 0
KERNEL_WENDLAND_C2 = 1
KERNEL_CUBIC_SPLINE = 2


@dataclass(frozen=True)
class KernelSpec:
    """A registered kernel: its id for compiled code, 2D normalisation c (alpha_D = c / h^2), source."""

    name: str
    kernel_id: int
    normalisation: float
    reference: str


KERNELS: dict[str, KernelSpec] = {
    "quadratic": KernelSpec(
        "quadratic", KERNEL_QUADRATIC, 2.0 / math.pi,
        "Johnson, Stryk & Beissel (1996) Comput. Methods Appl. Mech. Eng. 139; Miao et al. eq. for W",
    ),
    "wendland_c2": KernelSpec(
        "wendland_c2", KERNEL_WENDLAND_C2, 7.0 / (4.0 * math.pi),
        "Wendland (1995) Adv. Comput. Math. 4, C2 function; 2D form of Dehnen & Aly (2012) MNRAS 425, Table 1",
    ),
    "cubic_spline": KernelSpec(
        "cubic_spline", KERNEL_CUBIC_SPLINE, 10.0 / (7.0 * math.pi),
        "Monaghan & Lattanzio (1985) Astron. Astrophys. 149, eq. 21 (2D normalisation 10/(7 pi h^2))",
    ),
}


def kernel_spec(name: str) -> KernelSpec:
    """Look a kernel up by name, with the list of names in the error."""
    try:
        return KERNELS[name]
    except KeyError:
        raise ValueError(f"unknown kernel {name!r}; allowed: {', '.join(KERNELS)}") from None


@njit(cache=True, inline="always")
def kernel_shape(q, kernel_id):
    """Dimensionless kernel shape f(q) for 0 <= q; zero for q >= 2.

    quadratic: f = 3/16 q^2 - 3/4 q + 3/4 (Johnson et al. 1996, used by Miao et al.);
    wendland_c2: f = (1 - q/2)^4 (2q + 1) (Wendland 1995);
    cubic_spline: f = 1 - 3/2 q^2 + 3/4 q^3 (q < 1), 1/4 (2 - q)^3 (1 <= q < 2) (Monaghan & Lattanzio 1985, eq. 21).
    """
    if q >= 2.0:
        return 0.0
    if kernel_id == KERNEL_WENDLAND_C2:
        a = 1.0 - 0.5 * q
        a2 = a * a
        return a2 * a2 * (2.0 * q + 1.0)
    if kernel_id == KERNEL_QUADRATIC:
        return 0.1875 * q * q - 0.75 * q + 0.75
    if q < 1.0:
        return 1.0 - 1.5 * q * q + 0.75 * q * q * q
    b = 2.0 - q
    return 0.25 * b * b * b


@njit(cache=True, inline="always")
def kernel_shape_derivative(q, kernel_id):
    """d f / d q of :func:`kernel_shape` (same references); zero for q >= 2."""
    if q >= 2.0:
        return 0.0
    if kernel_id == KERNEL_WENDLAND_C2:
        a = 1.0 - 0.5 * q
        return -5.0 * q * a * a * a
    if kernel_id == KERNEL_QUADRATIC:
        return 0.375 * q - 0.75
    if q < 1.0:
        return -3.0 * q + 2.25 * q * q
    b = 2.0 - q
    return -0.75 * b * b


@njit(cache=True, inline="always")
def kernel_shape_derivative_over_q(q, kernel_id):
    """f'(q) / q for 0 < q < 2 (zero beyond), so that (1/r) dW/dr = alpha_D / h^2 * f'(q)/q without dividing by r
    where the kernel allows it (Wendland C2: -5 (1 - q/2)^3; cubic spline, q < 1: -3 + 9/4 q)."""
    if q >= 2.0:
        return 0.0
    if kernel_id == KERNEL_WENDLAND_C2:
        a = 1.0 - 0.5 * q
        return -5.0 * a * a * a
    if kernel_id == KERNEL_QUADRATIC:
        return 0.375 - 0.75 / q
    if q < 1.0:
        return -3.0 + 2.25 * q
    b = 2.0 - q
    return -0.75 * b * b / q


def kernel_value(r, h, name):
    """W(r, h) for a registered kernel (Python-level helper for tests and probes)."""
    spec = kernel_spec(name)
    return spec.normalisation / (h * h) * kernel_shape(r / h, spec.kernel_id)


def kernel_gradient_factor(r, h, name):
    """F(r, h) = (1/r) dW/dr, so that grad_i W_ij = F * (r_i - r_j)."""
    spec = kernel_spec(name)
    return spec.normalisation / (h * h * h) * kernel_shape_derivative(r / h, spec.kernel_id) / r
