"""The approximation-error bound is sound (never below the true sup) and not wildly loose."""

from __future__ import annotations

import math

import numpy as np
import pytest

from parr_codegen.approx import approximation_error, fit_monomial, poly_value, second_derivative_bound


@pytest.mark.parametrize("f, f2, lo, hi, deg", [
    (np.sin, 1.0, -0.8, 0.8, 5),
    (np.cos, 1.0, -0.8, 0.5, 4),
    (lambda x: np.sqrt(2 + x), 0.25 / 1.0**1.5, -1.0, 1.0, 4),
])
def test_bound_is_sound_and_tight(f, f2, lo, hi, deg):
    c = fit_monomial(f, lo, hi, deg)
    bound = approximation_error(f, lambda x: poly_value(c, x), lo, hi, f2, second_derivative_bound(c, max(-lo, hi)),
                                resolution=1e-12)
    dense = np.linspace(lo, hi, 2_000_001)
    true_sup = float(np.max(np.abs(f(dense) - poly_value(c, dense))))
    assert bound.total >= true_sup
    assert bound.total <= 1.5 * true_sup + 1e-11


def test_fit_around_a_centre():
    c = fit_monomial(np.exp, 1.0, 3.0, 9, center=2.0)
    x = np.linspace(1.0, 3.0, 101)
    assert np.max(np.abs(poly_value(c, x - 2.0) - np.exp(x))) < 1e-7


def test_second_derivative_bound():
    c = [1.0, -2.0, 3.0, -4.0]        # p'' = 6 - 24 x
    assert second_derivative_bound(c, 0.5) == pytest.approx(6 + 24 * 0.5)
    assert math.isclose(second_derivative_bound([1.0, 2.0], 3.0), 0.0)
