"""Remez: equi-oscillation, better than Chebyshev interpolation where it should be, and deterministic."""

from __future__ import annotations

import math

import mpmath
import numpy as np

from parr_codegen.fixedpoint.approx import fit_monomial, poly_value
from parr_codegen.fixedpoint.minimax import remez


def test_minimax_never_worse_than_chebyshev_and_equioscillates():
    x = np.linspace(-0.8, 0.8, 200_001)
    for deg in (3, 5):
        r, c = remez(mpmath.sin, -0.8, 0.8, deg), fit_monomial(mpmath.sin, -0.8, 0.8, deg)
        e_r, e_c = np.sin(x) - poly_value(r, x), np.sin(x) - poly_value(c, x)
        assert np.abs(e_r).max() <= np.abs(e_c).max() * (1 + 1e-6)
        # the best polynomial's error reaches its maximum with alternating signs at degree + 2 points
        peaks = [i for i in range(1, len(x) - 1) if abs(e_r[i]) >= abs(e_r[i - 1]) and abs(e_r[i]) >= abs(e_r[i + 1])]
        peaks = [0, *peaks, len(x) - 1]
        big = [i for i in peaks if abs(e_r[i]) > 0.99 * np.abs(e_r).max()]
        assert len(big) >= deg + 2


def test_weighted_fit_halves_the_sine_kernels_error():
    """sin(k x) = x P(x^2): the error of sin is |x| times P's, so P is fitted with weight sqrt(u)."""
    k, U = math.pi / 180 * 64, 0.5625**2
    km = mpmath.pi / 180 * 64
    g_mp = lambda u: mpmath.sin(km * mpmath.sqrt(u)) / mpmath.sqrt(u) if u > 0 else km  # noqa: E731
    u = np.linspace(1e-12, U, 100_001)
    g = np.sin(k * np.sqrt(u)) / np.sqrt(u)
    w = np.sqrt(u)
    r = remez(g_mp, 0.0, U, 2, lambda uu: np.sqrt(np.abs(uu)) + 1e-3 * 0.5625)
    c = fit_monomial(g_mp, 0.0, U, 2)
    assert np.max(w * np.abs(g - poly_value(r, u))) < 0.6 * np.max(w * np.abs(g - poly_value(c, u)))


def test_deterministic():
    assert remez(mpmath.cos, 0.0, 1.0, 4) == remez(mpmath.cos, 0.0, 1.0, 4)
