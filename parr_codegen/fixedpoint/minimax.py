"""Minimax polynomials by the Remez exchange: the smallest weighted maximum error of a given degree.

Chebyshev interpolation is within a small factor of the best polynomial; Remez finds the best one, which equi-
oscillates at degree + 2 points. Kept deterministic (the coefficients become C constants): f is sampled once in
mpmath, the linear systems are solved in mpmath, and the extrema are located on that fixed grid with plain
float64 additions and multiplications (IEEE, the same on every machine).

The coefficients are then rounded by the kernel that uses them (each to its Horner step's format) and the
approximation error is bounded again on the rounded polynomial (approx.approximation_error): the fit keeps
half of the target for that rounding, so the rounded polynomial is what is proven, never the real one.
"""

from __future__ import annotations

from collections.abc import Callable

import mpmath
import numpy as np

GRID = 2049
ITERATIONS = 12
DIGITS = 30


def remez(f_mp: Callable[[mpmath.mpf], mpmath.mpf], lo: float, hi: float, degree: int,
          weight: Callable[[np.ndarray], np.ndarray] | None = None) -> list[float]:
    """Coefficients (low to high, in x) of the polynomial minimising max |w (f - p)| on [lo, hi]."""
    with mpmath.workdps(DIGITS):
        xs_mp = [mpmath.mpf(lo) + (mpmath.mpf(hi) - lo) * (1 - mpmath.cos(mpmath.pi * i / (GRID - 1))) / 2
                 for i in range(GRID)]
        fx = np.array([float(f_mp(x)) for x in xs_mp])
    xs = np.array([float(x) for x in xs_mp])
    w = np.ones_like(xs) if weight is None else weight(xs)
    n = degree + 2
    # start at the Chebyshev extrema
    ref = [int(round((GRID - 1) * i / (n - 1))) for i in range(n)]
    coeffs = [0.0] * (degree + 1)
    for _ in range(ITERATIONS):
        coeffs = _solve(xs_mp, fx, w, ref, degree)
        err = w * (fx - _horner(coeffs, xs))
        new = _alternating_extrema(err, n)
        if new is None or new == ref:
            break
        ref = new
    return coeffs


def _solve(xs_mp, fx, w, ref, degree):
    """p(x_i) + (-1)^i E / w_i = f(x_i) at the reference points, in mpmath."""
    with mpmath.workdps(DIGITS):
        rows, rhs = [], []
        for k, i in enumerate(ref):
            x = xs_mp[i]
            rows.append([x**j for j in range(degree + 1)] + [mpmath.mpf((-1) ** k) / mpmath.mpf(float(w[i]))])
            rhs.append(mpmath.mpf(float(fx[i])))
        sol = mpmath.lu_solve(mpmath.matrix(rows), mpmath.matrix(rhs))
        return [float(sol[j]) for j in range(degree + 1)]


def _horner(coeffs: list[float], x: np.ndarray) -> np.ndarray:
    acc = np.zeros_like(x) + coeffs[-1]
    for c in reversed(coeffs[:-1]):
        acc = acc * x + c
    return acc


def _alternating_extrema(err: np.ndarray, n: int) -> list[int] | None:
    """n grid indices where err alternates in sign with the largest magnitudes (one per run of equal sign)."""
    sign = np.sign(err)
    runs: list[int] = []
    start = 0
    for i in range(1, len(err) + 1):
        if i == len(err) or sign[i] != sign[start]:
            seg = np.abs(err[start:i])
            runs.append(start + int(np.argmax(seg)))
            start = i
    if len(runs) < n:
        return None
    while len(runs) > n:   # drop the smaller end, keeping the alternation
        runs = runs[1:] if abs(err[runs[0]]) < abs(err[runs[-1]]) else runs[:-1]
    return runs


__all__ = ["remez"]
