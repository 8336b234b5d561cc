"""`calibrate --model paper|actuator`: which rows each model is fitted on, and the calibration it writes.

Why a layer above calibrate.py: the paper model (calibrate.py, unchanged) knows only rows moving away from
neutral, as the paper measured them. On a bidirectional file the rows coming back and the MIX rows are left out of
it, and counted, so that the paper model of an actuator calibration is the same fit `--model paper` gives. The
actuator model (actuator_fit.py) uses every row of every pass.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from parr_codegen.calibration.actuator_fit import LegFit, identify
from parr_codegen.calibration.calibrate import CalibrateOptions, CalibrationResult, calibrate
from parr_codegen.calibration.measurements import MIX, Measurements
from parr_codegen.inputs.calibration import MODELS
from parr_codegen.inputs.robot import Robot


@dataclass(frozen=True)
class ModelResult:
    result: CalibrationResult          # the written calibration is result.calibration
    legs: tuple[LegFit, ...]           # empty for --model paper
    notes: tuple[str, ...]             # what the user should know (rows skipped), printed to stderr


def paper_rows(meas: Measurements) -> tuple[Measurements, str | None]:
    """The rows the paper model is fitted on (moving away from neutral, not MIX) and a note of what was skipped."""
    mix = np.array([m == MIX for m in meas.motion], dtype=bool)
    away = meas.away_from_neutral() & ~mix
    skipped = len(meas) - int(away.sum())
    if skipped == 0:
        return meas, None
    back = int((~away & ~mix).sum())
    note = (f"note: {meas.path}: the paper model uses the {int(away.sum())} rows moving away from neutral; it "
            f"skipped {skipped} rows ({back} coming back toward neutral, {int(mix.sum())} MIX)")
    return meas.subset(away), note


def calibrate_model(meas: Measurements, robot: Robot, opts: CalibrateOptions, model: str) -> ModelResult:
    """The calibration of one model (MODELS); raises InputError/SelectionError before anything is written."""
    if model not in MODELS:
        raise ValueError(model)
    rows, note = paper_rows(meas)
    result = calibrate(rows, robot, opts)
    notes = (note,) if note else ()
    if model == "paper":
        return ModelResult(result, (), notes)
    legs = identify(meas, robot)
    for leg in legs:
        if not leg.actuator.fit.get("home_identified", True):
            notes += (f"warning: {meas.path}: leg {leg.leg}: no move after homing is shorter than the slack, so the "
                      f"data cannot tell the home state; kept home_from = \"{leg.actuator.operator.home_from}\" "
                      "(record a first step of a few tenths of a mm after homing to identify it)",)
    cal = replace(result.calibration, actuators=tuple(leg.actuator for leg in legs),
                  description=f"Actuator calibration fitted by parr-codegen calibrate --model actuator from "
                              f"{meas.path.name} ({len(meas)} rows, {len(np.unique(meas.pass_ids()))} passes); the "
                              f"polynomials are the paper model on the {len(rows)} rows moving away from neutral",
                  source=result.calibration.source | {"model": "actuator", "paper_rows": len(rows),
                                                       "actuator_rows": len(meas)})
    return ModelResult(replace(result, calibration=cal), legs, notes)
