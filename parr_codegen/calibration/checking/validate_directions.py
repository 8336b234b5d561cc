"""`validate` per direction of travel: both models on the same held-out rows, split by where each leg came from.

Why: a one-way model looks fine on rows that move like its calibration and fails on the way back; the paper's
Table 8 mixes both. For every row and leg, with y = IK(measured pose) - l0 the stroke the leg reached and u the
commanded stroke, each model predicts the reached stroke from the commands:
    uncalibrated  u                 (err = u - y = Table 8's err_no)
    paper         u - dl(theta)     with the row's own motion's polynomial (err = err_yes); MIX, ADAB rows: u (none)
    actuator      h(P[u])           along the row's pass from its homing
and err = prediction - y. Rows are grouped by leg, direction of travel into the row (measurements.py) and kind of
pose (single-axis rows, where the paper model applies, apart from MIX and ADAB rows, where it has nothing to apply).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parr_codegen.calibration.fitting.actuator_fit import reached_strokes
from parr_codegen.calibration.measurements import FREE_MOTIONS, Measurements, pass_segments
from parr_codegen.inputs.calibration import BRANCHES, MOTION_AXIS, Calibration
from parr_codegen.inputs.robot import Robot
from parr_codegen.models.hysteresis import ActuatorHysteresis

DIRECTIONS = {1: "extending", -1: "retracting"}


@dataclass(frozen=True)
class DirectionSummary:
    leg: str
    direction: str
    poses: str                        # "single-axis" (DO/PL/IN/EV rows), "MIX" or "ADAB"
    rows: int
    mean_abs_mm: dict[str, float]     # per model
    max_abs_mm: dict[str, float]



def reached_along_passes(act: ActuatorHysteresis, u: np.ndarray, passes: np.ndarray) -> np.ndarray:
    """What a model with memory predicts from the commands u: run along each pass from its homing."""
    out = np.empty_like(u)
    for s, e in pass_segments(passes):
        out[s:e] = act.reached(u[s:e])
    return out

def model_errors(meas: Measurements, robot: Robot, cal: Calibration) -> dict[str, np.ndarray]:
    """(n, 2) prediction - reached stroke per model (module docstring); 'actuator' only when cal has one."""
    y = reached_strokes(meas, robot)
    u = meas.stroke_mm
    dl = np.zeros_like(u)
    for k, motion in enumerate(meas.motion):
        if motion in FREE_MOTIONS:
            continue
        theta = meas.alpha_deg[k] if MOTION_AXIS[motion] == "alpha" else meas.beta_deg[k]
        for b, branch in enumerate(BRANCHES):
            p = cal.get(motion, branch)
            dl[k, b] = float(p(p.clamp(theta)))
    out = {"uncalibrated": u - y, "paper": u - dl - y}
    if cal.actuators:
        passes = meas.pass_ids()
        pred = np.stack([reached_along_passes(act, u[:, b], passes) for b, act in enumerate(cal.actuators)], axis=1)
        out["actuator"] = pred - y
    return out


def by_direction(meas: Measurements, robot: Robot, cal: Calibration) -> tuple[DirectionSummary, ...]:
    errors = model_errors(meas, robot, cal)
    direction = meas.leg_direction()
    kinds = {"single-axis": ~meas.free_rows()} | {m: np.array([x == m for x in meas.motion]) for m in FREE_MOTIONS}
    out = []
    for b, leg in enumerate(BRANCHES):
        for d, name in DIRECTIONS.items():
            for poses, kind in kinds.items():
                m = (direction[:, b] == d) & kind
                if not m.any():
                    continue
                out.append(DirectionSummary(leg, name, poses, int(m.sum()),
                                            {k: float(np.mean(np.abs(e[m, b]))) for k, e in errors.items()},
                                            {k: float(np.max(np.abs(e[m, b]))) for k, e in errors.items()}))
    return tuple(out)


def direction_text(rows: tuple[DirectionSummary, ...]) -> str:
    models = list(rows[0].mean_abs_mm) if rows else []
    lines = ["per leg and direction of travel, the same rows for every model (err = reached stroke the model "
             "predicts from the commands - stroke of the measured pose):",
             "leg  direction   poses         rows  "
             + "  ".join(f"{m + ' mean|err|':>22}  {'max':>7}" for m in models) + "   (mm)"]
    for r in rows:
        cells = "  ".join(f"{r.mean_abs_mm[m]:>22.4f}  {r.max_abs_mm[m]:>7.4f}" for m in models)
        lines.append(f"{r.leg:<4} {r.direction:<11} {r.poses:<11} {r.rows:>5}  {cells}")
    return "\n".join(lines)
