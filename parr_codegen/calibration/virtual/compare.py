"""`simulate --compare`: how close each model's commands bring the simulated rods along the exercise cycles.

The truth is the bidirectional simulation's take-up actuator (truth.py) on the simulated robot's true geometry:
the error at a tick is the rod stroke reached with the commanded sequence minus the stroke the true robot needs for
the set-point pose (IK of the true geometry minus its home length), in mm. Every path starts right after homing.

The servo is judged alone on its AD/AB cycle (cycles.servo_path): the error at a tick is the gamma the simulated
servo (servo_truth.py) reaches with the commands minus the set-point gamma, in degrees, for the command gamma
itself (uncalibrated) and, when the calibration has a servo model, its servo_commands (calibrated).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parr_codegen.calibration.virtual.bidirectional import servo_truth, truth
from parr_codegen.calibration.virtual.cycles import (
    PATHS,
    SERVO_MODELS,
    commanded_strokes,
    exercise_paths,
    models_of,
    needed_strokes,
    servo_commanded,
    servo_path,
)
from parr_codegen.calibration.virtual.simulate import SimulatedRobot
from parr_codegen.inputs.calibration import BRANCHES, Calibration


@dataclass(frozen=True)
class CycleError:
    path: str
    model: str
    leg: str
    max_abs_mm: float
    rms_mm: float
    ticks: int


def cycle_errors(sim: SimulatedRobot, cal: Calibration) -> tuple[CycleError, ...]:
    """One CycleError per path, model the calibration has (cycles.models_of) and leg."""
    units = truth(sim)
    out = []
    for path in exercise_paths():
        need = needed_strokes(sim.true, path)
        for model in models_of(cal):
            cmd = commanded_strokes(cal, sim.nominal, path, model)
            for i, leg in enumerate(BRANCHES):
                err = units[i].reached(cmd[:, i]) - need[:, i]
                out.append(CycleError(path.name, model, leg, float(np.max(np.abs(err))),
                                      float(np.sqrt(np.mean(err ** 2))), len(err)))
    return tuple(out)


def improvement(errors: tuple[CycleError, ...], path: str, leg: str, stat: str = "rms_mm") -> float:
    """How many times smaller the actuator model's error is than the paper model's on one path and leg."""
    get = {(e.model): getattr(e, stat) for e in errors if e.path == path and e.leg == leg}
    return get["paper"] / get["actuator"]


def cycle_text(sim: SimulatedRobot, errors: tuple[CycleError, ...]) -> str:
    lines = [f"rod error along the exercise cycles (seed {sim.seed}; reached - needed, mm; 1 ms ticks, 10 deg/s):",
             "path      model         leg   ticks   max |err| (mm)  rms (mm)"]
    for e in errors:
        lines.append(f"{e.path:<9} {e.model:<13} {e.leg:<4} {e.ticks:>6}  {e.max_abs_mm:>15.4f}  {e.rms_mm:>8.4f}")
    models = {e.model for e in errors}
    if {"paper", "actuator"} <= models:
        lines.append("actuator model vs paper model (rms ratio): " + ", ".join(
            f"{p} {leg} {improvement(errors, p, leg):.1f}x" for p in PATHS for leg in BRANCHES))
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class ServoError:
    """The reached-gamma error of one way of commanding the servo along the AD/AB cycle, deg."""

    model: str
    max_abs_deg: float
    rms_deg: float
    ticks: int


def servo_errors(sim: SimulatedRobot, cal: Calibration) -> tuple[ServoError, ...]:
    """Uncalibrated always, calibrated when the calibration has a servo model (module docstring)."""
    gear, path = servo_truth(sim), servo_path()
    out = []
    for model in SERVO_MODELS if cal.servo is not None else SERVO_MODELS[:1]:
        err = gear.reached(servo_commanded(cal, path, model)) - path.poses[:, 2]
        out.append(ServoError(model, float(np.max(np.abs(err))), float(np.sqrt(np.mean(err ** 2))), len(err)))
    return tuple(out)


def servo_text(sim: SimulatedRobot, errors: tuple[ServoError, ...]) -> str:
    path = servo_path()
    amplitude = float(np.max(np.abs(path.poses[:, 2])))
    lines = [f"servo gamma error along the AD/AB cycle (seed {sim.seed}; reached - set-point, deg; +-{amplitude:g} "
             "deg, 1 ms ticks, 10 deg/s):",
             "model         ticks   max |err| (deg)  rms (deg)"]
    for e in errors:
        lines.append(f"{e.model:<13} {e.ticks:>5}  {e.max_abs_deg:>16.4f}  {e.rms_deg:>9.4f}")
    if len(errors) == 1:
        lines.append("(this calibration has no servo model: the firmware commands gamma itself)")
    return "\n".join(lines) + "\n"
