"""Polynomial kernels built at generation time, with sound bounds on their approximation error.

A kernel approximates a smooth f on a proven interval by a polynomial (Chebyshev interpolation, which is within a
small factor of minimax). Its error e = f - p is bounded soundly by sampling e on a uniform grid of spacing h and
adding the linear-interpolation remainder h^2/8 * sup|e''|, where sup|e''| <= sup|f''| + sup|p''| is taken from
an analytic bound on f'' and a coefficient bound on p''.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mpmath
import numpy as np

#: allowance for float64 evaluation of f and p on the grid, relative to max|f| (each ~1e-16; generous)
FLOAT64_ALLOWANCE = 1e-13
#: approximation_error's grid keeps its h^2/8 term within this fraction of the sampled error (the bound's slack)
REMAINDER_FRACTION = 1 / 64
FIT_DIGITS = 40


def fit_monomial(f_mp: Callable[[mpmath.mpf], mpmath.mpf], lo: float, hi: float, degree: int,
                 center: float = 0.0) -> list[float]:
    """Coefficients a_j (low to high) of p(x) = sum a_j (x - center)^j interpolating f at Chebyshev points.

    Computed in mpmath (f_mp takes and returns mpf), not numpy: numpy's dot products go through a BLAS whose
    kernel depends on the CPU, and a last-bit difference in a coefficient would change the generated C.
    """
    with mpmath.workdps(FIT_DIGITS):
        n = degree + 1
        a, b = mpmath.mpf(lo), mpmath.mpf(hi)
        mid, half = (a + b) / 2, (b - a) / 2
        nodes = [mpmath.cos(mpmath.pi * (k + mpmath.mpf(1) / 2) / n) for k in range(n)]
        values = [f_mp(mid + half * t) for t in nodes]
        cheb = []
        for j in range(n):
            c = 2 * mpmath.fsum(v * mpmath.cos(j * mpmath.pi * (k + mpmath.mpf(1) / 2) / n)
                                for k, v in enumerate(values)) / n
            cheb.append(c / 2 if j == 0 else c)
        mono_t = [mpmath.mpf(0)] * n                   # p in t = (x - mid) / half
        for j, c in enumerate(cheb):
            for i, t_coeff in enumerate(_chebyshev_t(j)):
                mono_t[i] += c * t_coeff
        # t = alpha y + beta with y = x - center
        alpha, beta = 1 / half, (mpmath.mpf(center) - mid) / half
        out = [mpmath.mpf(0)] * n
        for i, m in enumerate(mono_t):
            for k in range(i + 1):
                out[k] += m * mpmath.binomial(i, k) * alpha**k * beta ** (i - k)
        return [float(c) for c in out]


def _chebyshev_t(j: int) -> list[int]:
    """Integer monomial coefficients (low to high) of the Chebyshev polynomial T_j."""
    prev, cur = [1], [0, 1]
    if j == 0:
        return prev
    for _ in range(j - 1):
        nxt = [0] + [2 * c for c in cur]
        for i, c in enumerate(prev):
            nxt[i] -= c
        prev, cur = cur, nxt
    return cur


def poly_value(coeffs: list[float], x: np.ndarray) -> np.ndarray:
    """p(x) = sum coeffs[j] x^j by Horner in float64."""
    acc = np.zeros_like(x) + coeffs[-1]
    for c in reversed(coeffs[:-1]):
        acc = acc * x + c
    return acc


def second_derivative_bound(coeffs: list[float], max_abs_x: float) -> float:
    """sup |p''| on |x| <= max_abs_x from the coefficients (triangle inequality)."""
    return sum(abs(c) * j * (j - 1) * max_abs_x ** (j - 2) for j, c in enumerate(coeffs) if j >= 2)


@dataclass(frozen=True)
class ErrorBound:
    sampled: float      # max |f - p| on the grid
    remainder: float    # h^2/8 sup|e''| + float64 allowance
    points: int

    @property
    def total(self) -> float:
        return self.sampled + self.remainder


def approximation_error(f: Callable[[np.ndarray], np.ndarray], p: Callable[[np.ndarray], np.ndarray],
                        lo: float, hi: float, f2_bound: float, p2_bound: float, resolution: float,
                        max_points: int = 4_000_000) -> ErrorBound:
    """Sound bound on sup |f - p| over [lo, hi]: the max on a grid plus h^2/8 sup |f'' - p''| (and FLOAT64_ALLOWANCE).

    The grid is made fine enough that the h^2/8 term is at most `resolution` and at most REMAINDER_FRACTION of the
    max a first 1025-point sampling finds (unless max_points caps it): the bound then exceeds the true sup by at
    most that fraction, however far below its target a fit lands.
    """
    m2 = f2_bound + p2_bound
    width = hi - lo
    if m2 > 0:
        x0 = np.linspace(lo, hi, 1025)
        first = float(np.max(np.abs(f(x0) - p(x0))))
        if first > 0:
            resolution = min(resolution, REMAINDER_FRACTION * first)
    n = 2 if m2 == 0 else math.ceil(width / math.sqrt(8 * resolution / m2)) + 1
    n = min(max(n, 1025), max_points)
    x = np.linspace(lo, hi, n)
    h = width / (n - 1)
    fx = f(x)
    sampled = float(np.max(np.abs(fx - p(x))))
    remainder = h * h / 8 * m2 + FLOAT64_ALLOWANCE * float(np.max(np.abs(fx)) + 1.0)
    return ErrorBound(sampled, remainder, n)
