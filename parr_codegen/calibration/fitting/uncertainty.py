"""How well each commanded correction is known: a standard error on a grid, from the fit and a pass bootstrap.

Why: a recalibration changes every number in the file; whether the robot moves differently by more than noise
and fitting allow is what decides whether new firmware ships (checking/diff.py), and how many passes an
experiment needs (planning). Both need the sampling uncertainty of the correction the firmware commands.

What a band is: for one leg, the standard error se(x) of the commanded correction at grid points x, and what a
confidence statement needs besides (parameters p, points n, passes G). It is the uncertainty of the fitted model
(noise, pass-to-pass spread), not a bound on the model's own error against the physics: that error is the same in
two calibrations of one robot by one model and cancels in a diff; `simulate --compare` measures it.

- **Paper polynomials** (one band per motion and leg, x = the driving angle on the polynomial's domain): the
  least-squares standard error sigma sqrt(x^T (X^T X)^-1 x) with sigma^2 = SSR / (n - p), dof n - p, and a
  bootstrap that resamples whole passes with replacement and refits the selected order (rows of one pass share a
  homing and its drift, so rows are never resampled one by one). The bootstrap's spread is scaled by
  sqrt(G / (G - 1)) (a bootstrap of G clusters underestimates the variance of their mean by (G - 1) / G). With
  at least MIN_BOOTSTRAP_PASSES passes, where it exceeds the least-squares figure se(x) is the larger of the two
  and dof drops to G - 1 (correlated rows within a pass: what the bootstrap sees and least squares does not);
  with fewer passes the bootstrap is reported but not used.
- **Actuator model** (one band per exercise path and leg, x = time along the path from home, every CYCLE_GRID_S):
  the same pass bootstrap over the identification, with the structure the cross-validation selected (widths,
  home state, order of h) held fixed: re-running the selection in every replicate would cost seconds each.
  Each replicate's commands along the exercise cycles (cycles.py) give the spread of the commanded stroke. The
  band covers the settled branches only: right after each reversal, until every play of the inverse is saturated
  (settled), the command crosses the slack, and when it does depends on the play structure the bootstrap holds
  fixed, so its spread there says nothing (two runs may well choose other structures); those ticks have no band.

Pointwise 95 % half-width: t(0.975, d) se(x), d = n - p for the paper model (G - 1 where its bootstrap decides)
and the bootstrap's cluster degrees of freedom sum_h (G_h - 1) for the actuator model; the passes are resampled
within each motion (a stratum: the experiment fixes how many passes each motion gets, and a replicate without any
IN pass would be an experiment nobody ran). Simultaneous bands (the diff's verdict, over every band and grid point
together): the Working-Hotelling factor sqrt(p F(1 - a; p, d)) with a Bonferroni share a = 0.05 / K of the K
bands (models/uncertainty.py). Deterministic: a fixed seed, and every se kept to SE_DIGITS digits.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial

from parr_codegen.calibration.fitting.actuator_fit import LegFit, features, fit, output_poly, reversal_distances
from parr_codegen.calibration.fitting.calibrate import MotionFit
from parr_codegen.calibration.fitting.fit import standard_error
from parr_codegen.calibration.measurements import Measurements, pass_segments
from parr_codegen.calibration.virtual.cycles import TICK_HZ, exercise_paths, needed_strokes
from parr_codegen.inputs.robot import Robot
from parr_codegen.models.hysteresis import ActuatorHysteresis, PIOperator
from parr_codegen.models.uncertainty import Band, Uncertainty

CONFIDENCE = 0.95
BOOTSTRAP_SEED = 0
PAPER_REPLICATES = 400
ACTUATOR_REPLICATES = 200
#: the fewest passes of a motion whose pass bootstrap may widen a polynomial's band: fewer clusters allow at most
#: 35 distinct resamples, and a spread from them is noise (it is still reported, as se_bootstrap_max_mm)
MIN_BOOTSTRAP_PASSES = 5
#: grid points of a polynomial's band over its domain
GRID_POINTS = 25
#: spacing of an actuator band along an exercise path, seconds (the paths run at 10 deg/s: 2.5 deg)
CYCLE_GRID_S = 0.25
#: an actuator band leaves out the take-up after each reversal: until the inverse model's input has moved this many
#: times twice its widest play since the reversal (settled)
SETTLE_MARGIN = 1.25
#: significant digits of every stored figure: the least squares run on a CPU-dependent BLAS
SE_DIGITS = 4

Progress = Callable[[str], None]


def _kept(values: np.ndarray) -> tuple[float, ...]:
    return tuple(float(f"{v:.{SE_DIGITS}g}") for v in np.asarray(values, float))


def _one(value: float) -> float:
    return float(f"{float(value):.{SE_DIGITS}g}")


def cluster_spread(curves: np.ndarray, inflation: float) -> np.ndarray:
    """Standard deviation over bootstrap replicates (rows), times sqrt(inflation) (strata_inflation)."""
    if curves.shape[0] < 2:
        return np.zeros(curves.shape[1])
    return np.std(curves, axis=0, ddof=1) * math.sqrt(inflation)


def strata_of(passes: np.ndarray, motions: Sequence[str]) -> dict[str, np.ndarray]:
    """The passes of each motion: the experiment fixes how many passes each motion gets, so a replicate does too."""
    out: dict[str, list[int]] = {}
    for s, _ in pass_segments(passes):
        out.setdefault(motions[s], []).append(int(passes[s]))
    return {m: np.unique(np.asarray(ids)) for m, ids in out.items()}


def strata_inflation(strata: dict[str, np.ndarray]) -> float:
    """G_h / (G_h - 1) for the smallest stratum of G_h >= 2 passes: resampling G_h clusters with replacement
    underestimates the variance of their mean by (G_h - 1) / G_h; the smallest stratum's factor is the largest."""
    sizes = [ids.size for ids in strata.values() if ids.size >= 2]
    return max((g / (g - 1) for g in sizes), default=1.0)


def resample_passes(rng: np.random.Generator, passes: np.ndarray, strata: dict[str, np.ndarray]) -> np.ndarray:
    """Row indices of one bootstrap replicate: in each stratum, its G_h passes drawn with replacement, each with all
    its rows (never rows one by one: rows of one pass share a homing and its drift)."""
    drawn = np.concatenate([rng.choice(ids, size=ids.size, replace=True) for ids in strata.values()])
    return np.concatenate([np.flatnonzero(passes == p) for p in drawn])


# ---------------------------------------------------------------- paper polynomials

def _paper_band(fit_unit: MotionFit, passes: np.ndarray, rng: np.random.Generator, replicates: int) -> list[Band]:
    """One band per branch the unit serves (DO/PL: both legs share one polynomial, so one band each, alike)."""
    chosen = fit_unit.chosen
    theta, err = fit_unit.theta, fit_unit.error
    grid = np.linspace(*fit_unit.domain_deg, GRID_POINTS)
    n, p = theta.size, chosen.order + 1
    resid = err - chosen(theta)
    sigma = math.sqrt(float(np.sum(resid ** 2)) / max(n - p, 1))
    analytic = standard_error(theta, chosen.order, sigma, grid)
    g = int(np.unique(passes).size)
    strata = {fit_unit.motion: np.unique(passes)}
    curves = []
    for _ in range(replicates if g >= 2 else 0):
        rows = resample_passes(rng, passes, strata)
        if np.unique(theta[rows]).size < p + 1:      # a replicate too thin to fit this order: skipped
            continue
        curves.append(Polynomial.fit(theta[rows], err[rows], chosen.order)(grid))
    boot = cluster_spread(np.asarray(curves).reshape(-1, grid.size), strata_inflation(strata))
    se, dof = analytic, max(n - p, 1)
    if g >= MIN_BOOTSTRAP_PASSES and np.any(boot > analytic):
        se, dof = np.maximum(analytic, boot), min(n - p, g - 1)
    return [Band("paper", fit_unit.motion, leg, tuple(float(x) for x in grid), _kept(se), p, n, g, dof, _one(sigma),
                 _one(analytic.max()), _one(boot.max())) for leg in fit_unit.branches]


def paper_bands(rows: Measurements, fits: Sequence[MotionFit], rng: np.random.Generator,
                replicates: int = PAPER_REPLICATES, progress: Progress | None = None) -> tuple[Band, ...]:
    """The bands of every fitted polynomial; `rows` are the measurements the paper model was fitted on."""
    out: list[Band] = []
    for fit_unit in fits:
        idx = rows.indices(fit_unit.motion)
        passes = np.tile(rows.pass_ids()[idx], len(fit_unit.branches))
        out += _paper_band(fit_unit, passes, rng, replicates)
        if progress:
            progress(f"paper model {fit_unit.label}: {replicates} pass resamples")
    return tuple(out)


# ---------------------------------------------------------------- actuator model

@dataclass(frozen=True)
class CyclePoints:
    """The ticks a path's band is given at, and the ticks its commands are computed on: the grid plus every turning
    point of either leg, so that between two computed ticks each leg moves monotonically (the plays stay exact)."""

    name: str
    grid_ticks: np.ndarray
    ticks: np.ndarray
    needed: np.ndarray      # (len(ticks), 2) strokes the nominal robot needs at those ticks

    @property
    def grid_s(self) -> np.ndarray:
        return self.grid_ticks / TICK_HZ

    def at_grid(self, values: np.ndarray) -> np.ndarray:
        return values[np.searchsorted(self.ticks, self.grid_ticks)]


def cycle_points(robot: Robot) -> tuple[CyclePoints, ...]:
    out = []
    step = int(round(CYCLE_GRID_S * TICK_HZ))
    for path in exercise_paths():
        need = needed_strokes(robot, path)
        grid = np.arange(0, len(need), step)
        turns = [np.flatnonzero(np.diff(np.sign(np.diff(need[:, i]))) != 0) + 1 for i in (0, 1)]
        ticks = np.unique(np.concatenate([grid, *turns, [len(need) - 1]]))
        out.append(CyclePoints(path.name, grid, ticks, need[ticks]))
    return tuple(out)


def settled(act: ActuatorHysteresis, needed: np.ndarray, margin: float = SETTLE_MARGIN) -> np.ndarray:
    """Whether each point lies on a settled branch of the model's inverse: every play of P^-1 saturated, i.e. its
    input has moved at least twice the widest inverse play (times a margin) since the last reversal. Inside the
    take-up after a reversal the command's timing depends on the play structure, which the bootstrap holds
    fixed, so no honest band exists there (module docstring)."""
    widths = act.operator.inverse().widths
    reach = 2.0 * margin * (max(widths) if widths else 0.0)
    return reversal_distances(needed, np.zeros(needed.size, dtype=int), from_home=True) >= reach


def _refit(leg: LegFit, phi: np.ndarray, rows: np.ndarray) -> ActuatorHysteresis:
    act = leg.actuator
    theta, a = fit(phi[rows], leg.y[rows], len(act.output_poly) - 1)
    op = PIOperator(float(theta[0]), act.operator.widths, tuple(float(w) for w in theta[1:]), act.operator.home_from)
    return ActuatorHysteresis(act.leg, op, output_poly(a), act.extending_range_mm, act.retracting_range_mm)


def actuator_bands(meas: Measurements, legs: Sequence[LegFit], robot: Robot, rng: np.random.Generator,
                   replicates: int = ACTUATOR_REPLICATES, progress: Progress | None = None) -> tuple[Band, ...]:
    """The bands of each leg's commands along each exercise path (module docstring)."""
    points = cycle_points(robot)
    strata = strata_of(meas.pass_ids(), meas.motion)
    dof = max(sum(ids.size - 1 for ids in strata.values()), 1)
    out: list[Band] = []
    for b, leg in enumerate(legs):
        act = leg.actuator
        phi = features(leg.u, leg.passes, act.operator.widths, act.operator.home_from)
        g = int(np.unique(leg.passes).size)
        curves: list[list[np.ndarray]] = [[] for _ in points]
        for k in range(replicates):
            model = _refit(leg, phi, resample_passes(rng, leg.passes, strata))
            for j, pts in enumerate(points):
                curves[j].append(pts.at_grid(model.commands(pts.needed[:, b])))
            if progress and (k + 1) % 50 == 0:
                progress(f"actuator model {leg.leg}: {k + 1}/{replicates} pass resamples")
        n, p = leg.u.size, len(act.operator.widths) + len(act.output_poly)   # gain, weights, h but its slope
        sigma = float(np.sqrt(np.sum(leg.residual ** 2) / max(n - p, 1)))
        for j, pts in enumerate(points):
            keep = pts.at_grid(settled(act, pts.needed[:, b]))
            if np.count_nonzero(keep) < 2:
                continue
            se = cluster_spread(np.asarray(curves[j]), strata_inflation(strata))[keep]
            out.append(Band("actuator", pts.name, leg.leg, tuple(float(t) for t in pts.grid_s[keep]), _kept(se), p, n,
                            g, dof, _one(sigma), 0.0, _one(se.max())))
    return tuple(out)


# ---------------------------------------------------------------- the whole calibration

METHOD_DOC = ("se(x) of the commanded correction. Paper polynomials: the least-squares se over each domain, dof n-p; "
              "with at least 5 passes of a motion, the larger of it and the pass-bootstrap spread x sqrt(G/(G-1)), "
              "dof G-1, where the bootstrap is larger. Actuator model: spread x sqrt(G_h/(G_h-1)) of the commands "
              "along each exercise path over a pass bootstrap stratified by motion, the selected structure (widths, "
              "home state, order of h) held fixed, dof sum of G_h-1, on the settled branches only (the take-up "
              "after each reversal has no band). 95 % pointwise half-width t(0.975, dof) se; simultaneous over K "
              "bands: sqrt(p F(1-0.05/K; p, dof)) se")


def estimate(actuator_rows: Measurements, paper_rows: Measurements, fits: Sequence[MotionFit],
             legs: Sequence[LegFit], robot: Robot, progress: Progress | None = None, paper_replicates: int = PAPER_REPLICATES,
             actuator_replicates: int = ACTUATOR_REPLICATES) -> Uncertainty:
    """Every band of one calibration, from a seeded generator (same data, same bands)."""
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    bands = paper_bands(paper_rows, fits, rng, paper_replicates, progress)
    replicates = {"paper": paper_replicates}
    if legs:
        bands += actuator_bands(actuator_rows, legs, robot, rng, actuator_replicates, progress)
        replicates["actuator"] = actuator_replicates
    return Uncertainty(CONFIDENCE, BOOTSTRAP_SEED, replicates, METHOD_DOC, bands)
