"""Smoothing kernels: unit integral in 2D, gradient = dW/dr, compact support, positivity."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

import naive
from landsurge.sph.kernels import (KERNELS, SUPPORT_RADIUS_OVER_H, kernel_gradient_factor, kernel_shape,
                                   kernel_shape_derivative, kernel_value)

NAMES = sorted(KERNELS)
H_VALUES = (0.013, 1.7)


def test_registry_is_complete():
    assert set(NAMES) == {"quadratic", "wendland_c2", "cubic_spline"}
    ids = [spec.kernel_id for spec in KERNELS.values()]
    assert len(set(ids)) == len(ids)
    for name, spec in KERNELS.items():
        assert spec.name == name and spec.reference
    assert SUPPORT_RADIUS_OVER_H == 2.0


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("h", H_VALUES)
def test_kernel_integrates_to_one(name, h):
    # breakpoints at q = 1 (cubic spline pieces)
    total, err = quad(lambda r: 2.0 * math.pi * r * kernel_value(r, h, name), 0.0, 2.0 * h,
                      points=[h], epsabs=1e-13, epsrel=1e-12, limit=200)
    assert abs(total - 1.0) < 1e-6, (name, h, total)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("h", H_VALUES)
def test_gradient_factor_is_dwdr_over_r(name, h):
    qs = np.array([0.05, 0.2, 0.45, 0.8, 0.97, 1.03, 1.3, 1.6, 1.85, 1.97])
    scale = max(abs(kernel_gradient_factor(q * h, h, name) * q * h) for q in np.linspace(0.01, 1.99, 199))
    e = 1e-6 * h
    for q in qs:
        r = q * h
        fd = (kernel_value(r + e, h, name) - kernel_value(r - e, h, name)) / (2.0 * e)
        analytic = kernel_gradient_factor(r, h, name) * r
        assert analytic == pytest.approx(fd, rel=1e-5, abs=1e-7 * scale), (name, h, q)
        assert analytic <= 0.0  # F <= 0: the kernels decrease monotonically


@pytest.mark.parametrize("name", NAMES)
def test_compact_support_and_positivity(name):
    h = 0.02
    for q in (2.0, 2.0 + 1e-12, 2.01, 2.5, 3.0, 10.0):
        assert kernel_value(q * h, h, name) == 0.0
        assert kernel_gradient_factor(q * h, h, name) == 0.0
        assert kernel_shape(q, KERNELS[name].kernel_id) == 0.0
        assert kernel_shape_derivative(q, KERNELS[name].kernel_id) == 0.0
    inside = np.linspace(0.0, 2.0 * h, 401)[:-1]
    values = np.array([kernel_value(r, h, name) for r in inside])
    assert np.all(values >= 0.0)
    assert np.all(values[:-1] > 0.0)
    assert np.all(np.diff(values) <= 1e-12 * values[0])  # non-increasing
    # continuous at the edge of the support
    assert kernel_value(2.0 * h * (1 - 1e-9), h, name) < 1e-12 * kernel_value(0.0, h, name) + 1e-300


@pytest.mark.parametrize("name", NAMES)
def test_matches_literature_formulas(name):
    """The compiled kernels agree with the independently written formulas in tests/naive.py."""
    h = 0.37
    rs = np.linspace(1e-3 * h, 2.2 * h, 157)
    ours = np.array([kernel_value(r, h, name) for r in rs])
    grads = np.array([kernel_gradient_factor(r, h, name) for r in rs])
    np.testing.assert_allclose(ours, naive.kernel_w(rs, h, name), rtol=1e-13, atol=1e-15 / h**2)
    np.testing.assert_allclose(grads, naive.kernel_f(rs, h, name), rtol=1e-12, atol=1e-14 / h**4)
    # normalisation constant alpha_D = c / h^2 as registered
    assert KERNELS[name].normalisation * kernel_shape(0.0, KERNELS[name].kernel_id) / h**2 == pytest.approx(
        float(naive.kernel_w(0.0, h, name)), rel=1e-14)


@pytest.mark.parametrize("name", sorted(KERNELS))
def test_derivative_over_q_matches_derivative(name):
    """The division-free form used in the pair loop equals f'(q)/q."""
    from landsurge.sph.kernels import kernel_shape_derivative, kernel_shape_derivative_over_q

    kid = KERNELS[name].kernel_id
    for q in np.linspace(0.01, 2.2, 97):
        assert kernel_shape_derivative_over_q(q, kid) * q == pytest.approx(kernel_shape_derivative(q, kid), rel=1e-12,
                                                                            abs=1e-15)
