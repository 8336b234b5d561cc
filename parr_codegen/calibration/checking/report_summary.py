"""The summary a calibration report opens with: what a team decides from, before the paper model's tables.

- the model the firmware commands with, and why calibrate chose it;
- its cross-validated error per leg and direction (actuator model: leave-one-pass-out, split by the direction
  each leg travelled into the row; paper model: leave-one-row-out of each motion's selected polynomial), and the
  servo model's per direction of its command, in millidegrees (no bands for the servo: confidence.py has none);
- the largest 95 % half-width of each correction (confidence.py);
- the repeatability per leg (ISO 9283 RP, from measurements of several runs);
- the verdict against the shipped calibration given with `calibrate --against FILE` (verdict.py).
Every number comes from the calibration as written (reloaded), the verdict from verdict.decide.
"""

from __future__ import annotations

from typing import Any

from parr_codegen.calibration.checking.confidence import summarise
from parr_codegen.calibration.checking.figures import cell
from parr_codegen.calibration.checking.verdict import Verdict
from parr_codegen.calibration.fitting.actuator_fit import SERVO_CHANNEL
from parr_codegen.calibration.fitting.calibrate import FIT_UNITS
from parr_codegen.inputs.calibration import Calibration

MODEL_NAME = {"paper": "paper model (per-motion polynomials, eqs. 13-18)",
              "actuator": "actuator model (Prandtl-Ishlinskii per leg, direction-aware)"}


def _cross_validation(cal: Calibration) -> list[dict[str, Any]]:
    rows = []
    for a in cal.actuators:
        f = a.fit
        for direction in ("extending", "retracting"):
            key = f"cv_rms_{direction}_mm"
            if key in f:
                rows.append({"what": f"actuator {a.leg}, {direction}", "rms": cell(f[key] * 1000.0, 1),
                             "how": "leave one pass out"})
        if "cv_rms_pooled_mm" in f:
            rows.append({"what": f"actuator {a.leg}, all rows", "rms": cell(f["cv_rms_pooled_mm"] * 1000.0, 1),
                         "how": "leave one pass out"})
    for motion, branches in FIT_UNITS:
        p = cal.get(motion, branches[0])
        chosen = next((c for c in p.fit.get("candidates", []) if c["order"] == p.order), None)
        if chosen is not None:
            rows.append({"what": f"paper {motion} {'+'.join(branches)} (away from neutral)",
                         "rms": cell(chosen["loocv_rmse"] * 1000.0, 1), "how": "leave one row out"})
    return rows


def _servo_cross_validation(cal: Calibration) -> list[dict[str, Any]]:
    """The servo model's leave-one-pass-out RMS per direction of its command and over all rows (mdeg)."""
    if cal.servo is None:
        return []
    f = cal.servo.fit
    keys = [(f"servo, {d}", f"cv_rms_{d}_deg") for d in SERVO_CHANNEL.directions] + [("servo, all rows",
                                                                                     "cv_rms_pooled_deg")]
    return [{"what": what, "rms": cell(f[key] * 1000.0, 1), "how": "leave one pass out"}
            for what, key in keys if key in f]


def _verdict(verdict: Verdict | None, against: str | None, reason: str) -> dict[str, Any] | None:
    if against is None:
        return None
    if verdict is None:
        return {"against": against, "text": reason, "significant": None, "bands": []}
    bands = [{"label": f"{b.model} {b.label}", "word": "significant" if b.significant else "within repeatability",
              "change": cell(b.change_mm * 1000.0, 1), "limit": cell(b.limit_mm * 1000.0, 1)} for b in verdict.bands]
    text = ("significant change: regenerate the firmware" if verdict.significant else
            "no significant change: within repeatability") + (f" ({verdict.reason})" if verdict.reason else "")
    return {"against": against, "text": text, "significant": verdict.significant, "bands": bands}


def summary_context(cal: Calibration, model_reason: str = "", repeatability: Any = None,
                    verdict: Verdict | None = None, against: str | None = None,
                    no_verdict_reason: str = "") -> dict[str, Any]:
    half = []
    if cal.uncertainty is not None:
        half = [{"label": f"{s.band.model} {s.band.label}", "hw": cell(s.max_half_width_um, 1)}
                for s in summarise(cal.uncertainty)]
    rp = []
    if repeatability is not None:
        rp = [{"leg": r.quantity, "mean": cell(r.rp_mean * 1000.0, 1), "max": cell(r.rp_max * 1000.0, 1),
               "line": r.rp_line} for r in repeatability.summary if r.motion == "all"]
    return {"model": MODEL_NAME[cal.model], "reason": model_reason, "cross_validation": _cross_validation(cal),
            "servo_cross_validation": _servo_cross_validation(cal),
            "half_widths": half, "confidence": f"{cal.uncertainty.confidence:.0%}" if cal.uncertainty else "",
            "repeatability": rp, "runs": len(repeatability.runs) if repeatability is not None else 1,
            "verdict": _verdict(verdict, against, no_verdict_reason)}
