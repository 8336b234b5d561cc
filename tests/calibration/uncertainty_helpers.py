"""Simulated calibrations with their truth, shared by the uncertainty, verdict and coverage tests."""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache
from pathlib import Path
import tempfile

from parr_codegen.calibration.fitting.calibrate import CalibrateOptions
from parr_codegen.calibration.fitting.models import ModelResult, calibrate_model
from parr_codegen.calibration.measurements import Measurements, read_measurements
from parr_codegen.calibration.virtual import bidirectional as bd
from parr_codegen.calibration.virtual.simulate import SimulatedRobot, make_robot, measure, to_csv
from parr_codegen.inputs.robot import load_robot

ROBOT = load_robot()
_TMP = Path(tempfile.mkdtemp(prefix="parr-uncertainty-"))


def simulated(seed: int, protocol: str, noise_mm: float | None = None) -> SimulatedRobot:
    noise = noise_mm if noise_mm is not None else (bd.DEFAULT_NOISE_MM if protocol == "bidirectional" else 0.16)
    return make_robot(ROBOT, seed, noise)


def measurements(sim: SimulatedRobot, protocol: str, run: int = 0, passes: int | None = None) -> Measurements:
    if protocol == "bidirectional":
        n = passes or bd.DEFAULT_PASSES
        text = bd.to_csv_bidirectional(sim, bd.measure_bidirectional(sim, n, run), n, run)
    else:
        n = passes or 3
        text = to_csv(sim, measure(sim, n, run), n, run)
    path = _TMP / f"{protocol}-{sim.seed}-{run}-{n}-{sim.noise_mm:g}-{abs(hash(sim.actuators))}.csv"
    path.write_text(text)
    return read_measurements(path, ROBOT)


@lru_cache(maxsize=None)
def calibrated(seed: int, protocol: str, run: int = 0, noise_mm: float | None = None,
               gain_shift: float = 0.0, passes: int | None = None) -> tuple[SimulatedRobot, Measurements, ModelResult]:
    sim = simulated(seed, protocol, noise_mm)
    if gain_shift:
        sim = replace(sim, actuators=tuple(replace(a, gain=a.gain + gain_shift) for a in sim.actuators))
    meas = measurements(sim, protocol, run, passes)
    model = "actuator" if protocol == "bidirectional" else "paper"
    return sim, meas, calibrate_model(meas, ROBOT, CalibrateOptions(), model)
