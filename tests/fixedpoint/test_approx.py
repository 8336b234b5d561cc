"""The approximation-error bound is sound (never below the true sup) and not wildly loose."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

from parr_codegen.fixedpoint.approx import approximation_error, fit_monomial, poly_value, second_derivative_bound


@pytest.mark.parametrize("f, f_mp, f2, lo, hi, deg", [
    (np.sin, mpmath.sin, 1.0, -0.8, 0.8, 5),
    (np.cos, mpmath.cos, 1.0, -0.8, 0.5, 4),
    (lambda x: np.sqrt(2 + x), lambda x: mpmath.sqrt(2 + x), 0.25 / 1.0**1.5, -1.0, 1.0, 4),
])
def test_bound_is_sound_and_tight(f, f_mp, f2, lo, hi, deg):
    c = fit_monomial(f_mp, lo, hi, deg)
    bound = approximation_error(f, lambda x: poly_value(c, x), lo, hi, f2, second_derivative_bound(c, max(-lo, hi)),
                                resolution=1e-12)
    dense = np.linspace(lo, hi, 2_000_001)
    true_sup = float(np.max(np.abs(f(dense) - poly_value(c, dense))))
    assert bound.total >= true_sup
    assert bound.total <= 1.5 * true_sup + 1e-11


def test_fit_around_a_centre():
    c = fit_monomial(mpmath.exp, 1.0, 3.0, 9, center=2.0)
    x = np.linspace(1.0, 3.0, 101)
    assert np.max(np.abs(poly_value(c, x - 2.0) - np.exp(x))) < 1e-7


def test_second_derivative_bound():
    c = [1.0, -2.0, 3.0, -4.0]        # p'' = 6 - 24 x
    assert second_derivative_bound(c, 0.5) == pytest.approx(6 + 24 * 0.5)
    assert math.isclose(second_derivative_bound([1.0, 2.0], 3.0), 0.0)


def test_fit_is_the_chebyshev_interpolant():
    """Against numpy's own Chebyshev interpolation (same nodes), on a function with no rounding subtleties."""
    from numpy.polynomial import Chebyshev, Polynomial
    ref = Chebyshev.interpolate(np.exp, 6, domain=[-1, 1]).convert(kind=Polynomial, domain=[-1, 1], window=[-1, 1])
    # numpy's float64 Chebyshev-to-monomial conversion is itself off by ~1e-14 here (T_6 has coefficients up to 32)
    assert np.allclose(fit_monomial(mpmath.exp, -1.0, 1.0, 6), ref.coef, rtol=0, atol=1e-13)
