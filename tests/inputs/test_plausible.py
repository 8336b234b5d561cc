"""The proven enclosures the plausibility rules rest on: they contain every value, and they are not loose."""

from __future__ import annotations

import numpy as np
import pytest

from parr_codegen.inputs.plausible import abs_bound, enclose, first_not_positive, interval_coefficients


def test_the_enclosure_holds_every_value_of_random_polynomials() -> None:
    rng = np.random.default_rng(11)
    for _ in range(200):
        coeffs = rng.normal(0, 1, rng.integers(1, 7)) * 10.0 ** rng.uniform(-6, 3)
        lo = rng.uniform(-100, 100)
        hi = lo + rng.uniform(0, 50)
        v = np.linspace(lo, hi, 2001)
        p_lo, p_hi = enclose(interval_coefficients(coeffs), np.full(v.shape, lo), np.full(v.shape, hi))
        values = np.polyval(coeffs, v)
        assert np.all(p_lo <= values) and np.all(values <= p_hi)
        bound = abs_bound(interval_coefficients(coeffs), lo, hi)
        assert np.abs(values).max() <= bound <= np.abs(values).max() * 1.05 + 1e-9


def test_an_overflow_is_an_infinite_bound_never_nan() -> None:
    assert abs_bound(interval_coefficients([1e300, 0.0, 0.0]), -1e10, 1e10) == np.inf


@pytest.mark.parametrize("coeffs, lo, hi, expected", [
    ([1.0, 0.0, 1.0], -5.0, 5.0, None),          # v^2 + 1 > 0
    ([1.0, 0.0, -1.0], -5.0, 5.0, (-1.0, 1.0)),   # v^2 - 1 <= 0 on [-1, 1]
    ([1.0, -2.0, 1.0], -5.0, 5.0, (0.99, 1.01)),  # (v - 1)^2 touches 0 at 1: not strictly positive, not provable
    ([0.5], 0.0, 1.0, None),
    ([0.0], 0.0, 1.0, (0.0, 1.0)),
])
def test_positivity_is_proven_or_a_witness_is_given(coeffs, lo, hi, expected) -> None:
    witness = first_not_positive(interval_coefficients(coeffs), lo, hi)
    if expected is None:
        assert witness is None
    else:
        assert witness is not None and expected[0] <= witness <= expected[1]
