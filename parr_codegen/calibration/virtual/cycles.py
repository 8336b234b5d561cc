"""The exercise cycles a calibration is judged on, and the strokes each model commands along them.

Why here and not in the simulator: `simulate --compare` (how close do the rods get on the simulated robot), `diff`
(how much do two calibrations' commands differ) and the tests all need the same three paths and the same rule for
what a calibration commands, tick by tick, the way the firmware's control loop (1 ms tick) calls it:

- "DO/PL": alpha from 0 to +14, -14, +14, -14 and back to 0 deg at 10 deg/s (two isokinetic cycles), beta = gamma = 0;
- "IN/EV": the same in beta;
- "combined": two laps of the loop alpha = 10 sin(phi), beta = 5 (1 - cos(phi)), gamma = 5 sin(2 phi), from home,
  at 10 deg/s along the path (a different loop from the MIX passes calibrate is fitted on);
- "AD/AB" (servo_path, the servo's alone, not in PATHS: the legs' consumers keep their three): gamma from 0 to
  +20, -20, +20, -20 and back to 0 deg at 10 deg/s, alpha = beta = 0, judged by the gamma the servo reaches.

What a calibration commands (the float reference of parr_ik_track):
- actuator model: stroke = P^-1[h^-1(y)] with y = IK(pose) - l0 per leg, from the state right after homing;
- paper model: IK(pose) - l0 + dl(theta) on single-axis poses (piece rule, held outside the domains), and the
  uncalibrated IK on combined poses (parr_ik_track returns PARR_OUTSIDE_CALIBRATION there);
- the servo: gamma itself uncalibrated, track_reference.servo_commands (P^-1[h^-1(gamma)]) calibrated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parr_codegen.inputs.calibration import Calibration
from parr_codegen.inputs.robot import Robot
from parr_codegen.kinematics.reference import home_length, ik_lengths
from parr_codegen.kinematics.track_reference import servo_commands

TICK_HZ = 1000
SPEED_DEG_S = 10.0
AMPLITUDE_DEG = 14.0
CYCLES = 2
COMBINED_LOOP = (10.0, 5.0, 5.0)
PATHS = ("DO/PL", "IN/EV", "combined")
SERVO_PATH = "AD/AB"
SERVO_AMPLITUDE_DEG = 20.0
#: what a servo comparison reports, in order: command = gamma, and the calibration's servo_commands
SERVO_MODELS = ("uncalibrated", "calibrated")
#: the models a --compare reports, in order
MODELS = ("uncalibrated", "paper", "actuator")


@dataclass(frozen=True)
class ExercisePath:
    name: str
    poses: np.ndarray        # (n, 3) alpha, beta, gamma in degrees, one row per tick
    single_axis: str | None  # "alpha" / "beta" / "gamma" for the isokinetic paths, None for the combined one


def _triangle(amplitude: float, cycles: int) -> np.ndarray:
    """0 -> +A -> -A -> ... -> 0 at SPEED_DEG_S, one sample per tick."""
    step = SPEED_DEG_S / TICK_HZ
    corners = [0.0] + [c for _ in range(cycles) for c in (amplitude, -amplitude)] + [0.0]
    out = [np.array([0.0])]
    for a, b in zip(corners, corners[1:]):
        n = int(round(abs(b - a) / step))
        out.append(np.linspace(a, b, n + 1)[1:])
    return np.concatenate(out)


def _combined(laps: int) -> np.ndarray:
    a, b, c = COMBINED_LOOP
    fine = np.linspace(0.0, 2 * np.pi * laps, 200001)
    pose = np.stack([a * np.sin(fine), b * (1 - np.cos(fine)), c * np.sin(2 * fine)], axis=1)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pose, axis=0), axis=1))])
    ticks = int(round(arc[-1] / (SPEED_DEG_S / TICK_HZ)))
    phi = np.interp(np.linspace(0.0, arc[-1], ticks + 1), arc, fine)
    return np.stack([a * np.sin(phi), b * (1 - np.cos(phi)), c * np.sin(2 * phi)], axis=1)


def exercise_paths() -> tuple[ExercisePath, ...]:
    tri = _triangle(AMPLITUDE_DEG, CYCLES)
    zero = np.zeros_like(tri)
    return (ExercisePath("DO/PL", np.stack([tri, zero, zero], axis=1), "alpha"),
            ExercisePath("IN/EV", np.stack([zero, tri, zero], axis=1), "beta"),
            ExercisePath("combined", _combined(CYCLES), None))


def servo_path() -> ExercisePath:
    """The AD/AB cycle (module docstring)."""
    tri = _triangle(SERVO_AMPLITUDE_DEG, CYCLES)
    zero = np.zeros_like(tri)
    return ExercisePath(SERVO_PATH, np.stack([zero, zero, tri], axis=1), "gamma")


def servo_commanded(cal: Calibration, path: ExercisePath, model: str) -> np.ndarray:
    """(n,) servo commands (deg) along a path with one of SERVO_MODELS (module docstring)."""
    gamma = path.poses[:, 2]
    if model == "uncalibrated":
        return gamma.copy()
    if model == "calibrated":
        if cal.servo is None:
            raise ValueError("this calibration has no servo model")
        return servo_commands(cal, gamma)
    raise ValueError(f"unknown servo model {model!r}")


def needed_strokes(robot: Robot, path: ExercisePath) -> np.ndarray:
    """(n, 2) IK(pose) - l0 of a robot (nominal: what the firmware computes; true: what the robot needs)."""
    p = path.poses
    return ik_lengths(robot, p[:, 0], p[:, 1], p[:, 2]) - home_length(robot)


def commanded_strokes(cal: Calibration, robot: Robot, path: ExercisePath, model: str) -> np.ndarray:
    """(n, 2) strokes a calibration commands along a path with one of MODELS (module docstring)."""
    y = needed_strokes(robot, path)
    if model == "uncalibrated":
        return y
    if model == "paper":
        if path.single_axis is None:
            return y
        theta = path.poses[:, 0 if path.single_axis == "alpha" else 1]
        return y + np.stack([cal.correction(path.single_axis, b, theta) for b in ("l1", "l2")], axis=1)
    if model == "actuator":
        if not cal.actuators:
            raise ValueError("this calibration has no actuator model")
        return np.stack([a.commands(y[:, i]) for i, a in enumerate(cal.actuators)], axis=1)
    raise ValueError(f"unknown model {model!r}")


def firmware_model(cal: Calibration) -> str:
    """The model parr_ik_track commands with for this calibration: the actuator model when it has one."""
    return "actuator" if cal.actuators else "paper"


def models_of(cal: Calibration) -> tuple[str, ...]:
    """The models a calibration can command with: always uncalibrated and paper, actuator when it has one."""
    return MODELS if cal.actuators else MODELS[:2]
