"""From validated measurements to a Calibration: errors (section 3), fits per motion/branch, selection, domains.

Data flow: Measurements -> length errors -> candidate fits (fitting.py) -> chosen polynomials with their domains
and statistics -> Calibration (calibration.py). Nothing here reads arguments or writes files.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from parr_codegen import __version__
from parr_codegen.calibration.fitting.fit import CandidateFit, SelectionError, Thresholds, fit_candidates, select
from parr_codegen.calibration.measurements import Measurements, require_fit_points
from parr_codegen.inputs.calibration import (
    AXIS_MOTIONS,
    BRANCHES,
    MOTION_AXIS,
    MOTION_SIGN,
    MOTIONS,
    Calibration,
    ErrorPolynomial,
)
from parr_codegen.inputs.robot import Robot
from parr_codegen.kinematics.reference import home_length, ik_lengths

#: the paper's equation for each motion/branch (eqs. 13-18): the equation a new calibration replaces
PAPER_EQUATION = {("DO", "l1"): "13", ("DO", "l2"): "13", ("PL", "l1"): "14", ("PL", "l2"): "14",
                  ("IN", "l1"): "15", ("EV", "l1"): "16", ("IN", "l2"): "17", ("EV", "l2"): "18"}
#: motions whose two branches share one polynomial (dl1 = dl2 there, eq. 8); IN/EV fit each branch alone (eq. 10)
SHARED_MOTIONS = ("DO", "PL")

#: (motion, branches) of each fitted data set, in the order of the paper's Tables 2-7
FIT_UNITS = (("DO", BRANCHES), ("PL", BRANCHES), ("IN", ("l1",)), ("EV", ("l1",)), ("IN", ("l2",)), ("EV", ("l2",)))
#: the statistics of a candidate as tabulated: (heading, key in the fit table, decimals shown)
#: the statistics of each candidate fit as shown: (name, key in the fit table, decimals, unit)
STAT_ROWS = (("Var", "var", 4, "mm^2"), ("Std", "std", 4, "mm"), ("R^2", "r2", 4, ""),
             ("LOOCV RMSE", "loocv_rmse", 4, "mm"), ("BIC", "bic", 2, ""))
STATISTICS_DOC = ("Var = SSR/(n-1) (sample variance of the residuals), Std = sqrt(Var), R2 = 1 - SSR/SST, "
                  "loocv_rmse = leave-one-row-out prediction RMSE, bic = n ln(SSR/n) + (order+1) ln(n); "
                  "n = fitted points (DO/PL: two per row, l1 and l2)")
#: how far from neutral the measured angle nearest it may lie for the domain to be extended to 0 (deg). One
#: 1.875 mm step of the leading actuator turns the nominal platform by 0.91 deg (IN/EV) to 0.99 deg (DO/PL); the
#: first reading of Table 8 is 0.748 deg, and homing offset, backlash and noise put the simulated first readings at
#: 0.47-0.95 deg. 1.5 deg admits every experiment that recorded its first step, with half a step of margin, while
#: the extension (an extrapolation) stays shorter than two steps; a wider gap means the steps near neutral were not
#: measured, and nothing may be extrapolated across them silently (docs/mathematics.md, hazard 1).
EXTEND_TO_NEUTRAL_DEG = 1.5
DOMAIN_DOC = ("[min, max] measured angle of the motion; the edge on the neutral side is moved to 0 when the measured "
              f"angle nearest neutral lies within {EXTEND_TO_NEUTRAL_DEG:g} deg of it (every exercise starts at the home "
              "pose, whose stroke 0 is the reference of the measurements, and the piece rule (theta >= 0 -> DO/IN) "
              "evaluates this polynomial there). Otherwise the measured range is kept and calibrate warns: between "
              "neutral and the first measured angle the correction is held at that edge and the firmware reports "
              "PARR_OUTSIDE_CALIBRATION")


#: an off-axis angle (beta in DO/PL, alpha in IN/EV, gamma) above this is worth a warning: the polynomial of the
#: driving angle is applied to single-axis poses, and such a row was not recorded at one
OFF_AXIS_WARN_DEG = 1.0


@dataclass(frozen=True)
class CalibrateOptions:
    orders: tuple[int, ...] = (2, 3, 4, 5, 6)
    selection: str = "criterion"
    fallback: str = "none"
    thresholds: Thresholds = Thresholds()


@dataclass(frozen=True)
class MotionFit:
    """One fitted data set: a motion and the branches it serves (DO/PL: both; IN/EV: one)."""

    motion: str
    branches: tuple[str, ...]
    theta: np.ndarray          # deg, one entry per fitted point
    error: np.ndarray          # mm, commanded - theoretical stroke
    rows: int
    candidates: tuple[CandidateFit, ...]
    chosen: CandidateFit
    rule: str
    domain_deg: tuple[float, float]

    @property
    def label(self) -> str:
        return f"{self.motion} {'+'.join(self.branches)}"


@dataclass(frozen=True)
class CalibrationResult:
    calibration: Calibration
    fits: tuple[MotionFit, ...]
    steps_at_zero_mm: dict[str, float]
    warnings: tuple[str, ...] = field(default=())


def length_errors(meas: Measurements, robot: Robot) -> np.ndarray:
    """Commanded minus theoretical stroke at the measured angles, shape (n, 2), mm (section 3)."""
    theoretical = ik_lengths(robot, meas.alpha_deg, meas.beta_deg, meas.gamma_deg) - home_length(robot)
    return meas.stroke_mm - theoretical


def neutral_side(motion: str, theta: np.ndarray) -> float:
    """The measured angle nearest neutral (the lowest in DO/IN, the highest in PL/EV), deg."""
    return float(theta.min()) if MOTION_SIGN[motion] > 0 else float(theta.max())


def fit_domain(motion: str, theta: np.ndarray) -> tuple[float, float]:
    """DOMAIN_DOC: the measured range, extended to neutral only across a gap of at most EXTEND_TO_NEUTRAL_DEG."""
    lo, hi = float(theta.min()), float(theta.max())
    if abs(neutral_side(motion, theta)) > EXTEND_TO_NEUTRAL_DEG:
        return lo, hi
    return (0.0, hi) if MOTION_SIGN[motion] > 0 else (lo, 0.0)


def neutral_gap_warnings(meas: Measurements) -> tuple[str, ...]:
    """One warning per motion whose domain stops short of neutral: there the firmware holds the correction."""
    out = []
    for motion in meas.motions_present():
        theta = meas.angle(motion)
        near = neutral_side(motion, theta)
        if abs(near) <= EXTEND_TO_NEUTRAL_DEG:
            continue
        lo, hi = fit_domain(motion, theta)
        line = meas.lines[meas.indices(motion)[int(np.argmin(np.abs(theta)))]]
        out.append(f"warning: {meas.path}:{line}: field '{MOTION_AXIS[motion]}_deg': the {motion} measurement nearest "
                   f"neutral is at {near:g} deg, {abs(near):g} deg from 0 (more than {EXTEND_TO_NEUTRAL_DEG:g} deg): "
                   f"the {motion} domain is kept at the measured [{lo:g}, {hi:g}] deg, not extended to 0; between 0 "
                   f"and {near:g} deg the correction is held at its value at {near:g} deg and the firmware reports "
                   "PARR_OUTSIDE_CALIBRATION. Measure the steps nearer neutral to calibrate them")
    return tuple(out)


#: a residual this many times the median |residual| of the highest-order fit is named as a likely typo
OUTLIER_RATIO = 10.0


def outlier_hint(meas: Measurements, idx: np.ndarray, cols: list[int], cands: tuple[CandidateFit, ...],
                 theta: np.ndarray, error: np.ndarray) -> str:
    """Where a failed selection most likely comes from: the row whose error stands out of the highest-order fit
    by OUTLIER_RATIO (a mistyped stroke or angle makes every order fail criterion (12)); "" when none does."""
    best = max(cands, key=lambda c: c.order)
    resid = error - best(theta)
    k = int(np.argmax(np.abs(resid)))
    scale = float(np.median(np.abs(resid)))
    if not abs(resid[k]) > OUTLIER_RATIO * max(scale, 1e-12):
        return ""
    row, col = int(idx[k % idx.size]), cols[k // idx.size]
    ratio = f"{abs(resid[k]) / scale:.0f} times" if scale > 0 else "far above"
    return (f"The order-{best.order} fit's largest residual, {resid[k]:+.4f} mm, {ratio} the median, is at "
            f"{meas.path}:{meas.lines[row]}: field '{meas.stroke_columns[col]}' (or that row's angles): a mistyped "
            "value?")


def fit_motion(meas: Measurements, errors: np.ndarray, motion: str, branch: str, opts: CalibrateOptions) -> MotionFit:
    """Fit the candidates for one motion/branch set and pick one order."""
    idx = meas.indices(motion)
    branches = BRANCHES if motion in SHARED_MOTIONS else (branch,)
    theta_rows = meas.angle(motion)
    cols = [BRANCHES.index(b) for b in branches]
    theta = np.concatenate([theta_rows] * len(cols))
    error = np.concatenate([errors[idx, c] for c in cols])
    groups = np.concatenate([np.arange(idx.size)] * len(cols))
    cands = fit_candidates(theta, error, opts.orders, groups)
    what = f"{meas.path}: motion {motion}, branch {'+'.join(branches)}"
    try:
        chosen, rule = select(cands, opts.selection, opts.thresholds, opts.fallback, what)
    except SelectionError as exc:
        hint = outlier_hint(meas, idx, cols, cands, theta, error)
        raise (SelectionError(f"{exc}. {hint}") if hint else exc) from None
    return MotionFit(motion, branches, theta, error, int(idx.size), cands, chosen, rule, fit_domain(motion, theta_rows))


def all_fits(meas: Measurements, robot: Robot, opts: CalibrateOptions) -> tuple[MotionFit, ...]:
    require_fit_points(meas, max(opts.orders))
    errors = length_errors(meas, robot)
    fits = []
    for motion in MOTIONS:
        for branch in (("l1",) if motion in SHARED_MOTIONS else BRANCHES):
            fits.append(fit_motion(meas, errors, motion, branch, opts))
    return tuple(fits)


def _candidate_table(c: CandidateFit) -> dict[str, Any]:
    return {"order": c.order, "n": c.n, "var": c.var, "std": c.std, "r2": c.r2, "loocv_rmse": c.loocv_rmse,
            "bic": c.bic, "coefficients": list(c.coefficients)}


def _domain_note(fit: MotionFit) -> str:
    """How the domain relates to the measured range (DOMAIN_DOC), for the polynomial's note."""
    near = neutral_side(fit.motion, fit.theta)
    if near == 0:
        return "domain = the measured range, which reaches neutral"
    if abs(near) <= EXTEND_TO_NEUTRAL_DEG:
        return f"domain extended to neutral (0 deg) across {abs(near):g} deg"
    return (f"domain NOT extended to neutral: the first angle is {abs(near):g} deg from 0 (more than "
            f"{EXTEND_TO_NEUTRAL_DEG:g} deg); between 0 and {near:g} deg the correction is held at the edge")


def _polynomial(fit: MotionFit, branch: str) -> ErrorPolynomial:
    axis = MOTION_AXIS[fit.motion]
    measured = (float(fit.theta.min()), float(fit.theta.max()))
    note = f"fitted to {fit.rows} rows, {axis} measured {measured[0]:g} .. {measured[1]:g} deg, " + _domain_note(fit)
    if len(fit.branches) == 2:
        note += "; in DO/PL dl1 = dl2, fitted to both branches together"
    table = {"selection": fit.rule, "selected_order": fit.chosen.order, "rows": fit.rows,
             "candidates": [_candidate_table(c) for c in fit.candidates]}
    return ErrorPolynomial(fit.motion, branch, fit.chosen.coefficients, fit.domain_deg, False,
                           PAPER_EQUATION[(fit.motion, branch)], note, fit.chosen.n, table)


def steps_at_zero(cal: Calibration) -> dict[str, float]:
    """dl(0+) - dl(0-) of each axis and branch: the set-point step when an exercise crosses neutral (docs/mathematics.md, hazard 2)."""
    out: dict[str, float] = {}
    for axis, (pos, neg) in AXIS_MOTIONS.items():
        for b in BRANCHES:
            p, q = cal.get(pos, b), cal.get(neg, b)
            out[f"{axis}_{b}"] = float(p(p.clamp(0.0)) - q(q.clamp(0.0)))
    return out


def step_warnings(steps: dict[str, float], robot: Robot) -> tuple[str, ...]:
    pulse = 1.0 / robot.actuator.pulses_per_mm
    out = []
    for key, step in steps.items():
        axis, branch = key.split("_")
        pos, neg = AXIS_MOTIONS[axis]
        if abs(step) > pulse:
            out.append(f"warning: {pos} and {neg} pieces of {branch} differ by {step:+.4f} mm at {axis} = 0, more "
                       f"than one actuator pulse ({pulse:.5f} mm): crossing neutral steps the set-point")
    return tuple(out)


def off_axis_warnings(meas: Measurements) -> tuple[str, ...]:
    """One warning per motion whose rows stray from their axis by more than OFF_AXIS_WARN_DEG."""
    out = []
    for motion in meas.motions_present():
        idx = meas.indices(motion)
        other = meas.beta_deg if MOTION_AXIS[motion] == "alpha" else meas.alpha_deg
        worst = np.maximum(np.abs(other[idx]), np.abs(meas.gamma_deg[idx]))
        if worst.max() > OFF_AXIS_WARN_DEG:
            line = meas.lines[idx[int(worst.argmax())]]
            out.append(f"warning: {meas.path}:{line}: {motion} row {worst.max():g} deg off its axis (more than "
                       f"{OFF_AXIS_WARN_DEG:g} deg): the fitted polynomial is applied to single-axis poses")
    return tuple(out)


def _source(meas: Measurements, robot: Robot, opts: CalibrateOptions, steps: dict[str, float]) -> dict[str, Any]:
    t = opts.thresholds
    return {"tool": f"parr-codegen {__version__} calibrate", "measurements": meas.path.name,
            "measurements_sha256": meas.sha256, "stroke_columns": list(meas.stroke_columns),
            "robot": robot.source_name, "robot_sha256": robot.sha256, "orders": list(opts.orders),
            "selection": opts.selection, "fallback": opts.fallback,
            "thresholds": {"var_max": t.var_max, "std_max": t.std_max, "r2_min": t.r2_min},
            "statistics": STATISTICS_DOC, "domain_rule": DOMAIN_DOC, "steps_at_zero_mm": steps}


def calibrate(meas: Measurements, robot: Robot, opts: CalibrateOptions = CalibrateOptions()) -> CalibrationResult:
    """The whole of section 3 for one measurement file; raises InputError/SelectionError before anything is written."""
    fits = all_fits(meas, robot, opts)
    polys = []
    for motion in MOTIONS:
        for branch in BRANCHES:
            fit = next(f for f in fits if f.motion == motion and (branch in f.branches))
            polys.append(_polynomial(fit, branch))
    draft = Calibration(tuple(polys))
    steps = steps_at_zero(draft)
    description = f"Calibration fitted by parr-codegen calibrate from {meas.path.name} ({len(meas)} rows)"
    cal = Calibration(tuple(polys), description, _source(meas, robot, opts, steps))
    warnings = measurement_warnings(meas) + step_warnings(steps, robot)
    return CalibrationResult(cal, fits, steps, warnings)


def measurement_warnings(meas: Measurements) -> tuple[str, ...]:
    """The warnings about the measurements themselves, known before any fit: the CLI prints them also when the
    fit then fails, since they often explain why (off-axis rows, a gap at neutral, rows given twice)."""
    return meas.warnings + off_axis_warnings(meas) + neutral_gap_warnings(meas)


def header_comment(meas: Measurements) -> str:
    return ("Written by parr-codegen calibrate: DO NOT EDIT, recalibrate instead.\n"
            f"Measurements: {meas.path.name} (sha256 {meas.sha256}).\n"
            "dl(theta) in mm for theta in degrees; coefficients from the highest power down to the constant.\n"
            "Each [[polynomial]] holds its domain, its fitted points and every candidate order's statistics.")
