"""Fits, their statistics and the choice of order: criterion (12) on the paper's own Tables 2-7, and the definitions."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from conftest import paper_rows

from parr_codegen.calibration.fitting.fit import (
    SelectionError,
    Thresholds,
    fit_candidate,
    fit_candidates,
    select,
    select_by_criterion,
    standard_error,
)



@dataclass(frozen=True)
class PaperRow:
    order: int
    var: float
    std: float
    r2: float
    selected: bool


def paper_tables() -> dict[tuple[str, str], list[PaperRow]]:
    tables: dict[tuple[str, str], list[PaperRow]] = {}
    for r in paper_rows("fit_statistics.csv"):
        tables.setdefault((r["motion"], r["branch"]), []).append(
            PaperRow(int(r["order"]), float(r["var"]), float(r["std"]), float(r["r2"]), r["selected"] == "1"))
    return tables


def test_criterion_picks_the_papers_order_in_6_of_6_tables() -> None:
    tables = paper_tables()
    assert len(tables) == 6
    picked = {key: select_by_criterion(rows, Thresholds()).order for key, rows in tables.items()}  # type: ignore[union-attr]
    paper = {key: next(r.order for r in rows if r.selected) for key, rows in tables.items()}
    assert picked == paper
    assert paper == {("DO", "both"): 5, ("PL", "both"): 2, ("IN", "l1"): 3, ("EV", "l1"): 2, ("IN", "l2"): 3,
                     ("EV", "l2"): 2}


def test_the_papers_tables_support_one_order_independent_divisor() -> None:
    """Why Var divides by n - 1 (or n), not n - order - 1: Std = sqrt(Var) and Var / (1 - R^2) is the same for all orders.

    With an order-dependent divisor (n - k - 1) Var / (1 - R^2) would grow with the order by (n - 1) / (n - k - 1).
    """
    tables = paper_tables()
    agree = sum(abs(r.std - math.sqrt(r.var)) <= 0.0006 for rows in tables.values() for r in rows)
    assert agree == 28          # the two others are misprints (DO order 3: 0.0310 vs 0.1776; IN l2 order 4: 0.036 vs 0.1870)
    for rows in tables.values():
        sst_over_n = [r.var / (1 - r.r2) for r in rows]
        assert max(sst_over_n) / min(sst_over_n) < 1.035, rows   # rounding of Var to 3-4 digits; (n-1)/(n-7) >= 1.1 for n <= 60


def test_noise_free_polynomial_is_recovered_in_plain_coefficients() -> None:
    """The scaled basis keeps a 6th-order fit at angles far from 0 (here 0..14.5 deg) accurate."""
    truth = (1.4469e-4, -0.0056, 0.0781, -0.4739, 1.2322, -0.136)       # eq. 13, highest power first
    theta = np.linspace(0.748, 14.481, 15)
    err = np.polyval(truth, theta)
    fit = fit_candidate(theta, err, 5)
    np.testing.assert_allclose(fit.coefficients, truth, rtol=1e-9, atol=1e-12)
    assert fit.var < 1e-20 and fit.r2 == pytest.approx(1.0)
    six = fit_candidate(theta, err, 6)
    assert six.coefficients[0] == pytest.approx(0.0, abs=1e-10)
    np.testing.assert_allclose(six.coefficients[1:], truth, rtol=1e-7, atol=1e-10)


def test_statistics_follow_their_definitions() -> None:
    rng = np.random.default_rng(7)
    theta = np.linspace(-14, -0.5, 25)
    err = 0.01 * theta ** 2 - 0.2 * theta + rng.normal(0, 0.15, theta.size)
    fit = fit_candidate(theta, err, 3)
    resid = err - np.polyval(fit.coefficients, theta)
    n = theta.size
    assert fit.n == n
    assert fit.var == pytest.approx(np.sum(resid ** 2) / (n - 1), rel=1e-12)
    assert fit.var == pytest.approx(np.var(resid, ddof=1), rel=1e-9)
    assert fit.std == pytest.approx(math.sqrt(fit.var), rel=1e-15)
    assert fit.r2 == pytest.approx(1 - np.sum(resid ** 2) / np.sum((err - err.mean()) ** 2), rel=1e-12)
    assert fit.r2 == pytest.approx(1 - fit.var / np.var(err, ddof=1), rel=1e-12)
    assert fit.bic == pytest.approx(n * math.log(np.sum(resid ** 2) / n) + 4 * math.log(n), rel=1e-12)
    # least squares is least squares: numpy.polyfit on the raw powers agrees on this well-posed problem
    np.testing.assert_allclose(fit.coefficients, np.polyfit(theta, err, 3), rtol=1e-8)


def test_loocv_matches_the_hat_matrix_shortcut() -> None:
    """Leave-one-out by refitting equals r_i / (1 - h_ii), an independent closed form for linear least squares."""
    rng = np.random.default_rng(3)
    theta = np.sort(rng.uniform(0, 15, 20))
    err = 0.05 * theta + rng.normal(0, 0.2, theta.size)
    fit = fit_candidate(theta, err, 2)
    X = np.vander(theta, 3)
    H = X @ np.linalg.solve(X.T @ X, X.T)
    resid = err - H @ err
    assert fit.loocv_rmse == pytest.approx(math.sqrt(np.mean((resid / (1 - np.diag(H))) ** 2)), rel=1e-9)


def test_loocv_leaves_out_whole_rows_when_grouped() -> None:
    """DO/PL rows give two points at one angle, which share that row's angle reading (and its error): a row is
    one measurement, so cross-validation leaves out both of its points together."""
    rng = np.random.default_rng(5)
    theta1 = np.linspace(0.5, 14, 12)
    theta = np.concatenate([theta1, theta1])
    err = 0.08 * theta + rng.normal(0, 0.2, theta.size)
    groups = np.concatenate([np.arange(12)] * 2)
    grouped = fit_candidate(theta, err, 4, groups)
    expected = []
    for g in range(12):
        keep = groups != g
        coef = np.polyfit(theta[keep], err[keep], 4)
        expected.extend((err[~keep] - np.polyval(coef, theta[~keep])) ** 2)
    assert grouped.loocv_rmse == pytest.approx(math.sqrt(np.mean(expected)), rel=1e-8)


def _candidates(noise: float, seed: int = 11) -> tuple:
    rng = np.random.default_rng(seed)
    theta = np.linspace(0.5, 15, 40)
    err = 0.002 * theta ** 3 - 0.04 * theta ** 2 + 0.3 * theta + rng.normal(0, noise, theta.size)
    return fit_candidates(theta, err, range(2, 7))


def test_selection_rules() -> None:
    cands = _candidates(0.1)
    chosen, rule = select(cands, "criterion", Thresholds())
    assert rule == "criterion" and chosen is select_by_criterion(cands, Thresholds())
    assert all(not c.meets(Thresholds()) for c in cands if c.order < chosen.order) and chosen.meets(Thresholds())
    by_loocv, _ = select(cands, "loocv", Thresholds())
    assert by_loocv.loocv_rmse == min(c.loocv_rmse for c in cands)
    by_bic, _ = select(cands, "bic", Thresholds())
    assert by_bic.bic == min(c.bic for c in cands)


def test_no_order_meeting_the_criterion_fails_unless_a_fallback_is_chosen() -> None:
    cands = _candidates(0.1)
    strict = Thresholds(var_max=1e-6)
    with pytest.raises(SelectionError, match=r"no order meets criterion \(12\).*order 2: Var"):
        select(cands, "criterion", strict, what="m.csv: motion DO")
    chosen, rule = select(cands, "criterion", strict, fallback="bic")
    assert rule == "criterion, fallback bic" and chosen.bic == min(c.bic for c in cands)


def test_thresholds_are_inclusive() -> None:
    row = PaperRow(2, 0.04, 0.2, 0.6, True)
    assert select_by_criterion([row], Thresholds()) is row
    assert select_by_criterion([PaperRow(2, 0.0401, 0.2, 0.6, True)], Thresholds()) is None


def test_fits_refuse_too_few_distinct_angles() -> None:
    with pytest.raises(ValueError, match="order 3 needs at least 5 distinct angles"):
        fit_candidate(np.array([1.0, 1, 2, 2, 3, 4]), np.zeros(6), 3)


def test_standard_error_matches_the_textbook_formula() -> None:
    theta = np.linspace(0.7, 14.5, 15)
    at = np.array([0.0, 7.0, 14.5])
    X, x = np.vander(theta, 4), np.vander(at, 4)
    expected = 0.2 * np.sqrt(np.einsum("ij,jk,ik->i", x, np.linalg.inv(X.T @ X), x))
    np.testing.assert_allclose(standard_error(theta, 3, 0.2, at), expected, rtol=1e-7)
