"""`validate` on the servo: how well each way of reading the servo command predicts the gamma measured.

Why: the legs' per-direction table (validate_directions.py) judges the actuator models on the validation rows; the
servo's model deserves the same, on the rows that give servo_deg. For each such row, with u the servo command and
gamma the measured angle, in degrees:
    uncalibrated  u                 (gamma taken to be the servo's rotation, as the paper does)
    servo model   h(P[u])           along the row's pass from its homing (calibration's [servo])
and err = prediction - gamma, summarised per direction of travel of the command (increasing, decreasing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parr_codegen.calibration.checking.validate_directions import reached_along_passes
from parr_codegen.calibration.measurements import Measurements, travel_direction
from parr_codegen.inputs.calibration import Calibration

DIRECTIONS = {1: "increasing", -1: "decreasing"}


@dataclass(frozen=True)
class ServoSummary:
    direction: str
    rows: int
    mean_abs_deg: dict[str, float]    # per model
    max_abs_deg: dict[str, float]


def servo_summary(meas: Measurements, cal: Calibration) -> tuple[ServoSummary, ...]:
    """Per direction of travel (module docstring); empty when no row gives servo_deg."""
    rows = meas.servo_rows()
    if not rows.any():
        return ()
    sub = meas.subset(rows)
    u, gamma, passes = sub.servo_commands(), sub.gamma_deg, sub.pass_ids()
    errors = {"uncalibrated": u - gamma}
    if cal.servo is not None:
        errors["servo model"] = reached_along_passes(cal.servo, u, passes) - gamma
    direction = travel_direction(passes, u[:, None])[:, 0]
    out = []
    for d, name in DIRECTIONS.items():
        m = direction == d
        if m.any():
            out.append(ServoSummary(name, int(m.sum()), {k: float(np.mean(np.abs(e[m]))) for k, e in errors.items()},
                                    {k: float(np.max(np.abs(e[m]))) for k, e in errors.items()}))
    return tuple(out)


def servo_text(rows: tuple[ServoSummary, ...]) -> str:
    models = list(rows[0].mean_abs_deg)
    lines = ["the servo, per direction of travel of its command (err = gamma the model predicts from servo_deg - "
             "gamma measured):",
             "direction    rows  " + "  ".join(f"{m + ' mean|err|':>24}  {'max':>7}" for m in models) + "   (deg)"]
    for r in rows:
        cells = "  ".join(f"{r.mean_abs_deg[m]:>24.4f}  {r.max_abs_deg[m]:>7.4f}" for m in models)
        lines.append(f"{r.direction:<11} {r.rows:>5}  {cells}")
    if len(models) == 1:
        lines.append("(the calibration has no servo model: the firmware commands gamma itself)")
    return "\n".join(lines)
