"""`calibrate --model auto|paper|actuator`: which model, which rows each model is fitted on, and the calibration it writes.

Why a layer above calibrate.py: the paper model (calibrate.py, unchanged) knows only rows moving away from
neutral, as the paper measured them. On a bidirectional file the rows coming back and the MIX and ADAB rows are left
out of it, and counted, so that the paper model of an actuator calibration is the same fit `--model paper` gives.
The actuator model (actuator_fit.py) uses every row of every pass, and with it comes the servo's model, from every
row that gives servo_deg (none without such rows: the file then has no [servo] and the firmware commands gamma).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from parr_codegen.calibration.fitting.actuator_fit import LegFit, identify, identify_servo
from parr_codegen.calibration.fitting.calibrate import CalibrateOptions, CalibrationResult, calibrate
from parr_codegen.calibration.measurements import FREE_MOTIONS, MIX, Measurements
from parr_codegen.calibration.fitting.uncertainty import Progress, estimate
from parr_codegen.calibration.passes import check_passes
from parr_codegen.inputs.calibration import MODELS
from parr_codegen.inputs.robot import Robot

#: what `calibrate --model` accepts: a model, or `auto` (choose_model: the data say which)
MODEL_CHOICES = ("auto",) + MODELS


@dataclass(frozen=True)
class ModelResult:
    result: CalibrationResult          # the written calibration is result.calibration
    legs: tuple[LegFit, ...]           # empty for --model paper
    notes: tuple[str, ...]             # what the user should know (rows skipped), printed to stderr
    model: str = "paper"               # the model fitted (never "auto")
    reason: str = ""                   # why: "--model actuator", or what --model auto saw in the data
    servo: LegFit | None = None        # the servo's fit, when the actuator model ran on rows with servo_deg


def paper_rows(meas: Measurements) -> tuple[Measurements, str | None]:
    """The rows the paper model is fitted on (moving away from neutral, not MIX or ADAB) and a note of what was
    skipped."""
    free = meas.free_rows()
    away = meas.away_from_neutral() & ~free
    skipped = len(meas) - int(away.sum())
    if skipped == 0:
        return meas, None
    back = int((~away & ~free).sum())
    counts = ", ".join(f"{int(sum(m == f for m in meas.motion))} {f}" for f in FREE_MOTIONS
                       if f == MIX or f in meas.motion)
    note = (f"note: {meas.path}: the paper model uses the {int(away.sum())} rows moving away from neutral; it "
            f"skipped {skipped} rows ({back} coming back toward neutral, {counts})")
    return meas.subset(away), note


def choose_model(meas: Measurements) -> tuple[str, str]:
    """`--model auto`: actuator exactly when the file has rows only the actuator model uses (coming back toward
    neutral, or MIX or ADAB) in at least two passes, which it needs; paper otherwise. Returns the model and why."""
    extra = int((~meas.away_from_neutral() | meas.free_rows()).sum())
    if extra == 0:
        why = "a pass column" if meas.pass_column else "no pass column, so"
        return "paper", f"--model auto: {why} every row moves away from neutral, as the paper measured"
    passes = int(np.unique(meas.pass_ids()).size)
    if passes < 2:
        return "paper", (f"--model auto: {extra} rows come back toward neutral or are MIX or ADAB, but the actuator "
                         f"model needs at least 2 passes, found {passes}")
    return "actuator", (f"--model auto: {extra} of {len(meas)} rows come back toward neutral or are MIX or ADAB poses, "
                        "which only the actuator model uses")


def paper_model_warnings(result: CalibrationResult, meas: Measurements) -> tuple[str, ...]:
    """The paper fit's warnings, labelled as the paper model's: in an actuator calibration they are about the
    polynomials (gaps at neutral, off-axis rows, steps at zero), not the actuator model. The file's own warnings
    (rows given twice) concern both models and stay as they are."""
    return tuple(w if w in meas.warnings else w.replace("warning: ", "warning: paper model: ", 1)
                 for w in result.warnings)


def calibrate_model(meas: Measurements, robot: Robot, opts: CalibrateOptions, model: str,
                    uncertainty: bool = True, progress: Progress | None = None) -> ModelResult:
    """The calibration of one model (MODEL_CHOICES); raises InputError/SelectionError before anything is written.

    The pass structure is checked first (passes.py): both models read it, and a broken one only shows in the fits.
    With `uncertainty`, the calibration carries the bands of its corrections (fitting/uncertainty.py)."""
    if model not in MODEL_CHOICES:
        raise ValueError(model)
    check_passes(meas)
    model, reason = choose_model(meas) if model == "auto" else (model, f"--model {model}")
    rows, note = paper_rows(meas)
    result = calibrate(rows, robot, opts)
    notes = (note,) if note else ()
    if model == "paper":
        notes = tuple(n + "; --model actuator (or auto) uses them too" for n in notes)
        if uncertainty:
            bands = estimate(meas, rows, result.fits, (), robot, progress)
            result = replace(result, calibration=replace(result.calibration, uncertainty=bands))
        return ModelResult(result, (), notes, model, reason)
    result = replace(result, warnings=paper_model_warnings(result, meas))
    legs = identify(meas, robot)
    servo = identify_servo(meas)
    for leg in legs + ((servo,) if servo is not None else ()):
        if not leg.actuator.fit.get("home_identified", True):
            what = "the servo" if leg is servo else f"leg {leg.leg}"
            notes += (f"warning: {meas.path}: {what}: no move after homing is shorter than the slack, so the "
                      f"data cannot tell the home state; kept home_from = \"{leg.actuator.operator.home_from}\" "
                      f"(record a first step of a few tenths of a {leg.channel.unit} after homing to identify it)",)
    cal = replace(result.calibration, actuators=tuple(leg.actuator for leg in legs),
                  servo=servo.actuator if servo is not None else None,
                  description=f"Actuator calibration fitted by parr-codegen calibrate --model actuator from "
                              f"{meas.path.name} ({len(meas)} rows, {len(np.unique(meas.pass_ids()))} passes); the "
                              f"polynomials are the paper model on the {len(rows)} rows moving away from neutral",
                  source=result.calibration.source | {"model": "actuator", "paper_rows": len(rows),
                                                       "actuator_rows": len(meas)},
                  uncertainty=estimate(meas, rows, result.fits, legs, robot, progress) if uncertainty else None)
    return ModelResult(replace(result, calibration=cal), legs, notes, model, reason, servo)
