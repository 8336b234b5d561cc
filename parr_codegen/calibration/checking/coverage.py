"""`validate`'s coverage: the share of held-out rows inside the calibration's 95 % prediction band.

Why: a band that is too narrow (or too wide) misleads every decision taken from it (diff's verdict, the passes an
experiment needs); held-out rows of an independent run are the check a user can make on real data. A row is a
new observation, with its own noise, so the band it should fall in is the prediction band
    |e| <= sqrt((t(1/2 + c/2, dof) se(x))^2 + (t(1/2 + c/2, n - p) sigma)^2)
with se the band's standard error of the correction (dof its degrees of freedom), sigma the fit's residual
standard deviation (n - p of them; both stored in the file), and e the row's error about the model:
- paper model: e = commanded - IK(measured pose) - dl(theta) (Table 8's err_yes) on the single-axis rows moving
  away from neutral, the rows the polynomials describe; se at the row's angle;
- actuator model: e = h(P[u]) - reached stroke along the row's pass (validate_directions' actuator error) on every
  row; se is the median of the leg's bands along the exercise cycles (the rows do not lie on those paths).
On simulated data the share should come out near the confidence, 95 %; a share outside what a correct band gives on
that many rows 99 % of the time (binomial) is flagged. The check is weak on se: with the paper protocol's noise the
prediction band is mostly sigma, so it tests the residual sigma and that the model holds on new data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from parr_codegen.calibration.checking.validate_directions import model_errors
from parr_codegen.calibration.fitting.models import paper_rows
from parr_codegen.calibration.measurements import Measurements
from parr_codegen.inputs.calibration import BRANCHES, MOTION_AXIS, Calibration
from parr_codegen.inputs.robot import Robot
from parr_codegen.models.uncertainty import Band, t_factor


#: the share of rows inside the band is flagged when a correct band would give it less often than 1 - this
PLAUSIBLE_LEVEL = 0.99


@dataclass(frozen=True)
class Coverage:
    model: str
    leg: str
    rows: int
    inside: int

    @property
    def share(self) -> float:
        return self.inside / self.rows if self.rows else float("nan")


def prediction_half_width(band: Band, se_mm: float, confidence: float) -> float:
    """The half-width a new row's error should fall within (module docstring)."""
    return float(np.hypot(t_factor(band.dof, confidence) * se_mm,
                          t_factor(band.points - band.parameters, confidence) * band.residual_std_mm))


def coverage(meas: Measurements, robot: Robot, cal: Calibration) -> tuple[Coverage, ...]:
    """Per model the calibration has bands for, and per leg (module docstring); empty without bands."""
    u = cal.uncertainty
    if u is None:
        return ()
    out = []
    away, _ = paper_rows(meas)
    errors = model_errors(away, robot, cal)["paper"]
    single = ~away.free_rows()
    for b, leg in enumerate(BRANCHES):
        inside = rows = 0
        for k in np.flatnonzero(single):
            band = u.band("paper", away.motion[k], leg)
            if band is None:
                continue
            theta = away.alpha_deg[k] if MOTION_AXIS[away.motion[k]] == "alpha" else away.beta_deg[k]
            width = prediction_half_width(band, float(band.se_at(np.array([theta]))[0]), u.confidence)
            rows += 1
            inside += int(abs(errors[k, b]) <= width)
        if rows:
            out.append(Coverage("paper", leg, rows, inside))
    if cal.actuators:
        errors = model_errors(meas, robot, cal)["actuator"]
        for b, leg in enumerate(BRANCHES):
            bands = [x for x in u.bands if x.model == "actuator" and x.leg == leg]
            if not bands:
                continue
            se = float(np.median(np.concatenate([x.se_mm for x in bands])))
            width = prediction_half_width(bands[0], se, u.confidence)
            out.append(Coverage("actuator", leg, len(meas), int(np.sum(np.abs(errors[:, b]) <= width))))
    return tuple(out)


def plausible_range(rows: int, confidence: float, level: float = PLAUSIBLE_LEVEL) -> tuple[float, float]:
    """The central `level` range of the share a correct band gives on `rows` independent rows (binomial)."""
    lo, hi = stats.binom.interval(level, rows, confidence)
    return float(lo) / rows, float(hi) / rows


def coverage_text(rows: tuple[Coverage, ...], confidence: float) -> str:
    lines = [f"coverage: held-out rows inside the calibration's {confidence:.0%} prediction band (should be near "
             f"{confidence:.0%}; the band is mostly the fit's residual sigma, se adds little):"]
    for r in rows:
        lo, hi = plausible_range(r.rows, confidence)
        flag = "" if lo <= r.share <= hi else (f"  OUTSIDE [{100 * lo:.1f}, {100 * hi:.1f}] %, what a correct band "
                                               f"gives on {r.rows} rows {PLAUSIBLE_LEVEL:.0%} of the time: the "
                                               "model or its sigma does not hold on these data")
        lines.append(f"  {r.model:<8} {r.leg}: {r.inside} of {r.rows} rows = {100 * r.share:.1f} %{flag}")
    return "\n".join(lines)
