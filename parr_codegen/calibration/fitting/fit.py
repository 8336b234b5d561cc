"""Polynomial fits of the length error against the angle, their statistics, and the choice of order.

Definitions (n = number of fitted points, r_k = e_k - p(theta_k) the residuals, e-bar the mean error):

    Var  = sum_k (r_k - r-bar)^2 / (n - 1)        sample variance of the residuals (r-bar = 0 for least squares
                                                    with a constant term, so this is SSR / (n - 1))
    Std  = sqrt(Var)
    R^2  = 1 - SSR / SST,   SST = sum_k (e_k - e-bar)^2
    LOOCV RMSE = sqrt(mean over rows of the squared prediction error of each row's points by a fit without that row)
    BIC  = n ln(SSR / n) + (order + 1) ln(n)       Gaussian likelihood, unknown variance, constants dropped

Why n - 1: in the paper's Tables 2-7 Std equals sqrt(Var) to the printed digits in 28 of 30 cells (the two
others are misprints), so Var and Std share one divisor; and Var / (1 - R^2) is the same for every order of a
table, so that divisor does not depend on the order (which rules out the n - order - 1 of an unbiased residual
variance). Between n and n - 1 the tables cannot tell; n - 1 is the default of MATLAB's var/std, the likely
source, and with it R^2 = 1 - Var / var(e) holds exactly with both variances taken the same way.

The fits are computed in numpy.polynomial's scaled basis (the angle mapped onto [-1, 1]), which keeps the
least-squares problem well conditioned up to order 6, and reported as plain coefficients of theta in degrees,
highest power first, as in the paper's eqs. 13-18.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.polynomial import Polynomial

from parr_codegen.errors import ParrError

SELECTIONS = ("criterion", "loocv", "bic")
FALLBACKS = ("none", "loocv", "bic")


class SelectionError(ParrError):
    """No candidate order meets criterion (12) and no fallback was chosen."""


@dataclass(frozen=True)
class Thresholds:
    """Criterion (12) of the paper: Var <= var_max, Std <= std_max, R^2 >= r2_min (all inclusive)."""

    var_max: float = 0.04
    std_max: float = 0.2
    r2_min: float = 0.6


class HasStats(Protocol):
    """What criterion (12) looks at: a fit of ours, or a row of the paper's Tables 2-7."""

    @property
    def order(self) -> int: ...
    @property
    def var(self) -> float: ...
    @property
    def std(self) -> float: ...
    @property
    def r2(self) -> float: ...


@dataclass(frozen=True)
class CandidateFit:
    """One fitted order with its statistics."""

    order: int
    coefficients: tuple[float, ...]   # plain powers of theta (deg), highest first; mm
    n: int
    var: float
    std: float
    r2: float
    loocv_rmse: float
    bic: float

    def __call__(self, theta_deg: np.ndarray) -> np.ndarray:
        return np.polyval(np.asarray(self.coefficients), theta_deg)

    def meets(self, t: Thresholds) -> bool:
        return meets(self, t)


def meets(stats: HasStats, t: Thresholds) -> bool:
    """Criterion (12) for one candidate."""
    return stats.var <= t.var_max and stats.std <= t.std_max and stats.r2 >= t.r2_min


def _polyfit(theta: np.ndarray, err: np.ndarray, order: int) -> Polynomial:
    """Least squares in the scaled basis; returned in that basis (call .convert() for plain powers)."""
    return Polynomial.fit(theta, err, order)


#: significant digits kept of fitted numbers: the least-squares solver runs on a BLAS/LAPACK whose kernel depends
#: on the CPU, and its last-bit noise should not reach the calibration file (same measurements, same file anywhere).
#: Rounding makes a CPU-dependent digit vanishingly unlikely, not impossible: two results a few ulps apart still
#: round differently when a 12-digit rounding boundary happens to fall between them (the odds: the solver's
#: relative noise over the 12th digit's relative spacing, about 1e-12)
KEPT_DIGITS = 12


def machine_independent(x: float) -> float:
    """x rounded to KEPT_DIGITS significant digits."""
    return float(f"{x:.{KEPT_DIGITS}g}")


def plain_coefficients(poly: Polynomial) -> tuple[float, ...]:
    """Coefficients of theta itself (not of the scaled variable), highest power first, KEPT_DIGITS digits."""
    low_to_high = poly.convert().coef
    return tuple(machine_independent(float(c)) for c in low_to_high[::-1])


def loocv_rmse(theta: np.ndarray, err: np.ndarray, order: int, groups: np.ndarray) -> float:
    """Leave-one-group-out prediction RMSE; a group is one measured row (DO/PL rows give two points)."""
    sq = np.empty_like(err)
    for g in np.unique(groups):
        out = groups == g
        poly = _polyfit(theta[~out], err[~out], order)
        sq[out] = (err[out] - poly(theta[out])) ** 2
    return float(math.sqrt(sq.mean()))


def fit_candidate(theta: np.ndarray, err: np.ndarray, order: int, groups: np.ndarray | None = None) -> CandidateFit:
    """Fit one order; statistics from the plain coefficients, since those are what the firmware evaluates."""
    theta, err = np.asarray(theta, float), np.asarray(err, float)
    n = theta.size
    if np.unique(theta).size < order + 2:
        raise ValueError(f"order {order} needs at least {order + 2} distinct angles, got {np.unique(theta).size}")
    coeffs = plain_coefficients(_polyfit(theta, err, order))
    resid = err - np.polyval(np.asarray(coeffs), theta)
    ssr = float(np.sum((resid - resid.mean()) ** 2))
    sst = float(np.sum((err - err.mean()) ** 2))
    var = ssr / (n - 1)
    r2 = 1.0 - ssr / sst if sst > 0 else (1.0 if ssr == 0 else 0.0)
    bic = n * math.log(max(float(np.sum(resid ** 2)), 1e-300) / n) + (order + 1) * math.log(n)
    g = np.arange(n) if groups is None else np.asarray(groups)
    stats = (var, math.sqrt(var), r2, loocv_rmse(theta, err, order, g), bic)
    return CandidateFit(order, coeffs, n, *(machine_independent(x) for x in stats))


def standard_error(theta: np.ndarray, order: int, std: float, at: np.ndarray) -> np.ndarray:
    """Standard error of the fitted curve at the angles `at`, for points of this std: how well noise lets it be known.

    sigma * sqrt(x(at)^T (X^T X)^-1 x(at)) in the scaled basis (the same mapping numpy.polynomial uses), so the
    computation stays well conditioned; it grows outside the measured range, where the curve is extrapolated.
    """
    theta = np.asarray(theta, float)
    domain = Polynomial.fit(theta, np.zeros_like(theta), order).domain
    scale = lambda t: (2 * np.asarray(t, float) - domain[0] - domain[1]) / (domain[1] - domain[0])
    X = np.polynomial.polynomial.polyvander(scale(theta), order)
    x = np.polynomial.polynomial.polyvander(scale(at), order)
    _, r = np.linalg.qr(X)
    z = np.linalg.solve(r.T, x.T)
    return std * np.sqrt(np.sum(z * z, axis=0))


def fit_candidates(theta: np.ndarray, err: np.ndarray, orders: Iterable[int],
                   groups: np.ndarray | None = None) -> tuple[CandidateFit, ...]:
    return tuple(fit_candidate(theta, err, k, groups) for k in orders)


def select_by_criterion(cands: Sequence[HasStats], t: Thresholds) -> HasStats | None:
    """The lowest order that meets all three conditions of criterion (12), or None."""
    for c in sorted(cands, key=lambda c: c.order):
        if meets(c, t):
            return c
    return None


def _argmin(cands: Sequence[CandidateFit], key: str) -> CandidateFit:
    """Smallest value of a statistic; ties go to the lower order (the cheaper polynomial)."""
    return min(cands, key=lambda c: (getattr(c, key), c.order))


def select(cands: Sequence[CandidateFit], rule: str, t: Thresholds, fallback: str = "none",
           what: str = "") -> tuple[CandidateFit, str]:
    """Apply a selection rule; return the chosen fit and the rule that actually chose it."""
    if rule == "loocv":
        return _argmin(cands, "loocv_rmse"), "loocv"
    if rule == "bic":
        return _argmin(cands, "bic"), "bic"
    if rule != "criterion":
        raise ValueError(f"unknown selection rule {rule!r}")
    chosen = select_by_criterion(cands, t)
    if chosen is not None:
        return chosen, "criterion"  # type: ignore[return-value]
    if fallback == "none":
        table = "; ".join(f"order {c.order}: Var {c.var:.4f}, Std {c.std:.4f}, R^2 {c.r2:.4f}" for c in cands)
        raise SelectionError(f"{what}: no order meets criterion (12) (Var <= {t.var_max:g}, Std <= {t.std_max:g}, "
                             f"R^2 >= {t.r2_min:g}): {table}. Choose --fallback loocv|bic, another --select, "
                             "or other thresholds")
    chosen_fb, _ = select(cands, fallback, t)
    return chosen_fb, f"criterion, fallback {fallback}"
