"""A simulated robot whose actuators have a narrow, sharp take-up, and the rod error right after homing and reversals.

Why a helper and not a simulator option: `simulate`'s truth (truth.take_up_actuators) stays as it is, byte for byte;
the tests replace only the lost motion and the take-up shape of its two units (dataclasses.replace) and run the
same bidirectional experiment (bidirectional.measure_bidirectional, the same passes and commands) and the same exercise
cycles (cycles.py) on them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from parr_codegen.calibration.fitting.actuator_fit import LegFit, identify
from parr_codegen.calibration.measurements import read_measurements
from parr_codegen.calibration.virtual.bidirectional import (
    CSV_HEADER,
    DEFAULT_NOISE_MM,
    DEFAULT_PASSES,
    Row,
    csv_row,
    measure_bidirectional,
    truth,
)
from parr_codegen.calibration.virtual.cycles import exercise_paths, needed_strokes
from parr_codegen.calibration.virtual.simulate import SimulatedRobot, make_robot
from parr_codegen.calibration.virtual.truth import TakeUpActuator
from parr_codegen.inputs.calibration import BRANCHES
from parr_codegen.inputs.robot import Robot

#: ticks counted as "right after" homing or a reversal of a leg's needed stroke (1 ms each)
AFTER_TICKS = 10


def narrow_units(sim: SimulatedRobot, backlash_mm: float, kappa: float) -> tuple[TakeUpActuator, TakeUpActuator]:
    """The simulation's two units with this lost motion and take-up shape (the rest of each unit as simulated)."""
    a, b = truth(sim)
    return (dataclasses.replace(a, backlash_mm=backlash_mm, kappa=kappa),
            dataclasses.replace(b, backlash_mm=backlash_mm, kappa=kappa))


def measure_with(sim: SimulatedRobot, units: tuple[TakeUpActuator, TakeUpActuator], passes: int = DEFAULT_PASSES,
                 run: int = 0) -> list[Row]:
    """bidirectional.measure_bidirectional with these units as the truth."""
    return measure_bidirectional(sim, passes, run, units)


def write_run(path: Path, rows: list[Row]) -> Path:
    lines = ["# narrow take-up test run (tests/narrow_helpers.py)", CSV_HEADER] + [csv_row(row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def narrow_fit(folder: Path, robot: Robot, seed: int = 0, backlash_mm: float = 0.2, kappa: float = 0.05
               ) -> tuple[SimulatedRobot, tuple[TakeUpActuator, TakeUpActuator], tuple[LegFit, LegFit]]:
    """Simulate the bidirectional experiment on the narrow units and identify both legs from it."""
    sim = make_robot(robot, seed, DEFAULT_NOISE_MM)
    units = narrow_units(sim, backlash_mm, kappa)
    path = write_run(folder / f"narrow{seed}.csv", measure_with(sim, units))
    return sim, units, identify(read_measurements(path, robot), robot)


@dataclass(frozen=True)
class TickErrors:
    path: str
    leg: str
    max_abs_mm: float
    rms_mm: float
    after_homing_mm: float       # max |err| over the first AFTER_TICKS ticks
    after_reversal_mm: float     # max |err| over the AFTER_TICKS ticks from each reversal of the needed stroke
    first_ticks_mm: tuple[float, ...]   # |err| at the first AFTER_TICKS ticks


def tick_errors(sim: SimulatedRobot, units: tuple[TakeUpActuator, TakeUpActuator], actuators) -> tuple[TickErrors, ...]:
    """Rod error (reached - needed, mm) of the actuator model's commands along each exercise cycle, per leg."""
    out = []
    for path in exercise_paths():
        need = needed_strokes(sim.true, path)
        y = needed_strokes(sim.nominal, path)
        for i, leg in enumerate(BRANCHES):
            err = np.abs(units[i].reached(actuators[i].commands(y[:, i])) - need[:, i])
            step = np.sign(np.diff(y[:, i]))
            step = step[step != 0]
            moving = np.flatnonzero(np.diff(y[:, i]) != 0) + 1
            turns = moving[1:][step[1:] != step[:-1]] - 1
            after = max((float(err[t:t + AFTER_TICKS].max()) for t in turns), default=0.0)
            out.append(TickErrors(path.name, leg, float(err.max()), float(np.sqrt(np.mean(err ** 2))),
                                  float(err[:AFTER_TICKS].max()), after, tuple(float(e) for e in err[:AFTER_TICKS])))
    return tuple(out)
