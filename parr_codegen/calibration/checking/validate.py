"""The paper's section 4: how well a calibration explains commanded strokes from measured angles (Table 8).

For each row and branch, with l0 the nominal home length (eq. 6):
    l_no  = |R_OM B_i - A_i| - l0                  stroke deduced from the angles without calibration (eq. 8)
    l_yes = l_no + dl_i(theta)                     with calibration (eqs. 19-22), dl of the row's own motion
    err_no = commanded - l_no,  err_yes = commanded - l_yes
Per motion and branch: the mean of |err| before and after, and the reduction 100 (1 - after / before) %.
dl is held at the nearer edge of its domain outside it (as the firmware does); such rows are flagged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parr_codegen.calibration.measurements import Measurements
from parr_codegen.inputs.calibration import BRANCHES, Calibration, check_calibration
from parr_codegen.inputs.robot import Robot
from parr_codegen.kinematics.reference import home_length, ik_lengths


@dataclass(frozen=True)
class BranchValidation:
    """Table 8 for one motion and branch, plus its summary (Fig. 18)."""

    motion: str
    branch: str
    lines: tuple[int, ...]
    theta_deg: np.ndarray
    commanded: np.ndarray
    l_no: np.ndarray
    l_yes: np.ndarray
    outside_domain: np.ndarray      # bool: the correction was held at a domain edge

    @property
    def err_no(self) -> np.ndarray:
        return self.commanded - self.l_no

    @property
    def err_yes(self) -> np.ndarray:
        return self.commanded - self.l_yes

    @property
    def mean_abs_no(self) -> float:
        return float(np.mean(np.abs(self.err_no)))

    @property
    def mean_abs_yes(self) -> float:
        return float(np.mean(np.abs(self.err_yes)))

    @property
    def reduction_pct(self) -> float:
        return reduction_pct(self.mean_abs_no, self.mean_abs_yes)


def reduction_pct(before: float, after: float) -> float:
    """How much calibration reduced the mean |err|: 100 (1 - after / before) %; NaN when there was none to reduce."""
    return float("nan") if before == 0 else 100.0 * (1.0 - after / before)


def validate(meas: Measurements, robot: Robot, cal: Calibration) -> tuple[BranchValidation, ...]:
    """One BranchValidation per motion present and branch, in the order DO, PL, IN, EV and l1, l2.

    The calibration must pass the loader's rules for this robot (check_calibration), as for any other command."""
    check_calibration(cal, robot)
    l_no_all = ik_lengths(robot, meas.alpha_deg, meas.beta_deg, meas.gamma_deg) - home_length(robot)
    out = []
    for motion in meas.motions_present():
        idx = meas.indices(motion)
        theta = meas.angle(motion)
        for b, branch in enumerate(BRANCHES):
            poly = cal.get(motion, branch)
            lo, hi = poly.domain_deg
            l_no = l_no_all[idx, b]
            out.append(BranchValidation(motion, branch, tuple(meas.lines[i] for i in idx), theta,
                                        meas.stroke_mm[idx, b], l_no, l_no + poly(poly.clamp(theta)),
                                        (theta < lo) | (theta > hi)))
    return tuple(out)


def overall(results: tuple[BranchValidation, ...], branch: str) -> tuple[float, float, float]:
    """Mean |err| of one branch over every validated row of every motion, before and after, and the reduction."""
    rows = [r for r in results if r.branch == branch]
    before = float(np.mean(np.concatenate([np.abs(r.err_no) for r in rows])))
    after = float(np.mean(np.concatenate([np.abs(r.err_yes) for r in rows])))
    return before, after, reduction_pct(before, after)


#: the per-row table as the paper's Table 8 lays it out, for every motion and branch: (heading, width, decimals)
ROW_COLUMNS = (("commanded (mm)", 14, 4), ("angle (deg)", 11, 3), ("l_no (mm)", 10, 4), ("l_yes (mm)", 10, 4),
               ("err_no (mm)", 11, 4), ("err_yes (mm)", 12, 4))


def rows_text(results: tuple[BranchValidation, ...]) -> str:
    """Table 8 row by row: commanded stroke, measured angle, l_no, l_yes, err_no, err_yes, and the file's line.

    A `*` marks a row outside its polynomial's domain (the correction was held at the edge).
    """
    head = "motion branch  " + "  ".join(f"{h:>{w}}" for h, w, _ in ROW_COLUMNS) + "   line"
    lines = [head]
    for r in results:
        for k, line in enumerate(r.lines):
            values = (r.commanded[k], r.theta_deg[k], r.l_no[k], r.l_yes[k], r.err_no[k], r.err_yes[k])
            cells = "  ".join(f"{v:>{w}.{d}f}" for v, (_, w, d) in zip(values, ROW_COLUMNS))
            flag = " *" if r.outside_domain[k] else ""
            lines.append(f"{r.motion:<6} {r.branch:<6}  {cells}  {line:>5}{flag}")
    if any(r.outside_domain.any() for r in results):
        lines.append("* outside the polynomial's domain: the correction was held at the domain edge")
    return "\n".join(lines)


def summary_text(results: tuple[BranchValidation, ...]) -> str:
    """The plain-text table the `validate` command prints."""
    lines = ["motion branch  rows  mean|err| before  after (mm)  reduction  outside domain"]
    for r in results:
        lines.append(f"{r.motion:<6} {r.branch:<6} {len(r.lines):>5}  {r.mean_abs_no:>16.4f}  {r.mean_abs_yes:>10.4f}"
                     f"  {r.reduction_pct:>8.2f} %  {int(r.outside_domain.sum()):>14d}")
    for branch in BRANCHES:
        if any(r.branch == branch for r in results):
            before, after, red = overall(results, branch)
            lines.append(f"{'all':<6} {branch:<6} {'':>5}  {before:>16.4f}  {after:>10.4f}  {red:>8.2f} %")
    return "\n".join(lines)

