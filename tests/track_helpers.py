"""Shared by the parr_ik_track tests: actuator calibrations built in Python, pose sequences, a host driver."""

from __future__ import annotations

import dataclasses
import shutil
import subprocess
from pathlib import Path

import numpy as np

from parr_codegen.api import Status
from parr_codegen.models.hysteresis import ActuatorHysteresis, PIOperator
from parr_codegen.fixedpoint.design import Lowered
from parr_codegen.inputs.calibration import BRANCHES, Calibration
from parr_codegen.inputs.robot import Robot
from parr_codegen.kinematics.reference import home_length, ik_lengths

REPO = Path(__file__).resolve().parent.parent
HOST_CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wconversion", "-Wsign-conversion", "-Werror", "-pedantic", "-O2"]
WIDTHS = (0.05, 0.1, 0.2, 0.4, 0.7, 1.0)

#: two realistic actuator models: a mild one (gain 0.97, little slack, bowed h, homing from below) and one with
#: a strong, gradual take-up (gain 0.4 after a reversal, ~0.5 mm loop, homing from above); the legs differ
VARIANTS = {
    "mild": (
        ("l1", 0.97, (0.01, 0.0, 0.02, 0.01, 0.0, 0.015), "below", (-2e-6, 4e-4, 0.985, 0.01)),
        ("l2", 0.965, (0.0, 0.012, 0.01, 0.0, 0.02, 0.01), "below", (1e-6, -3e-4, 0.99, -0.02)),
    ),
    "backlash": (
        ("l1", 0.4, (0.1, 0.1, 0.15, 0.0, 0.13, 0.05), "above", (-1e-6, 2e-4, 0.97, 0.0)),
        ("l2", 0.35, (0.05, 0.15, 0.0, 0.2, 0.1, 0.15), "below", (2e-6, -1e-4, 1.02, 0.05)),
    ),
}
#: what `calibrate --model actuator` identifies on the simulated take-up actuators (seed 0): a rod that barely moves
#: right after a reversal (gain 0.064; the inverse's gain' is 15.5 and its weights near -14.5), per leg its own grid
TAKE_UP = (
    ("l1", 0.0643, (1 / 3, 2 / 3, 1.0), (0.873, 0.0, 0.0262), "below", (8.3e-07, 6.0e-05, 1.0, 0.218)),
    ("l2", 0.0706, (0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0),
     (0.0, 0.042, 0.822, 0.0, 0.0, 0.0, 0.0089, 0.0186), "below", (-4.8e-07, 1.06e-04, 1.0, 0.1825)),
)
STROKE_RANGE = ((-20.0, 25.0), (-22.0, 24.0))   # extending, retracting (mm): narrower than the MAW's strokes
#: what the host driver puts in len[0], len[1] and *servo before each call: a refused call must leave them so
PRIOR = (0x5A5A5A5A, -0x5A5A5A5A, 0x3C3C3C3C)
#: a servo model for the tests (gear lost motion of about 0.2 deg, gain 1.02 once taken up, a 0.01 deg offset),
#: identified over +-20 deg of gamma
SERVO = ActuatorHysteresis("servo", PIOperator(0.35, (0.1, 0.2), (0.4, 0.27), "below"), (1.0, 0.01),
                           (-20.0, 20.0), (-19.5, 20.0))


def actuator_calibration(cal: Calibration, variant: str) -> Calibration:
    """variant: "mild", "backlash" (VARIANTS) or "take-up" (TAKE_UP); with "+servo" (e.g. "mild+servo") the
    calibration carries SERVO as its servo model too."""
    if variant.endswith("+servo"):
        base = actuator_calibration(cal, variant.removesuffix("+servo"))
        return dataclasses.replace(base, servo=SERVO, source_name=f"calibration-{variant}.toml",
                                   sha256=f"{variant:0>64}"[-64:])
    if variant == "take-up":
        acts = tuple(ActuatorHysteresis(leg, PIOperator(gain, widths, weights, home), poly, *STROKE_RANGE)
                     for leg, gain, widths, weights, home, poly in TAKE_UP)
    else:
        acts = tuple(ActuatorHysteresis(leg, PIOperator(gain, WIDTHS, weights, home), poly, *STROKE_RANGE)
                     for leg, gain, weights, home, poly in VARIANTS[variant])
    return dataclasses.replace(cal, actuators=acts, source_name=f"calibration-{variant}.toml",
                               sha256=f"{variant:0>64}"[-64:])


def pose_sequence(limits_q: dict[str, tuple[int, int]], n: int, seed: int, span: float = 0.6,
                  max_step_deg: float = 0.4) -> list[np.ndarray]:
    """A random walk of (alpha, beta, gamma) in the angle format with frequent reversals on each axis.

    span: the fraction of each axis' MAW the walk roams (so most strokes stay inside the identified range)."""
    rng = np.random.default_rng(seed)
    out = []
    for k, ax in enumerate(("alpha", "beta", "gamma")):
        lo, hi = limits_q[ax]
        lo, hi = int(lo * span), int(hi * span)
        step_q = max_step_deg * 2**16
        x, d, path = 0, 1, []
        for _ in range(n):
            if rng.random() < 0.04:
                d = -d                                           # a reversal
            x = int(np.clip(x + d * rng.uniform(0, step_q) * (rng.random() < 0.9), lo, hi))
            path.append(x)
        out.append(np.array(path, dtype=np.int64))
    return out


class TrackHost:
    """The generated C with tests/c/track_runner.c: calls in order on one state, the state after each call."""

    def __init__(self, exe: Path, state_words: int):
        self.exe, self.words = exe, state_words

    def run(self, args: list[np.ndarray], init: np.ndarray | None = None,
            prior: tuple[int, int, int] = PRIOR) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(status, out (n, 3): len[0], len[1], *servo, state after each call (n, words)); init[k]: call
        parr_track_init at k instead."""
        n = len(args[0])
        rec = np.zeros((n, 7), dtype="<i4")
        rec[:, 0] = 1 if init is None else np.where(init, 0, 1)
        for i, a in enumerate(args):
            rec[:, 1 + i] = a
        rec[:, 4], rec[:, 5], rec[:, 6] = prior
        proc = subprocess.run([str(self.exe)], input=rec.tobytes(), capture_output=True, check=True, timeout=300)
        out = np.frombuffer(proc.stdout, dtype="<i4").reshape(n, 4 + self.words).astype(np.int64)
        return out[:, 0], out[:, 1:4], out[:, 4:]


def build_track_host(src_dir: Path, out_dir: Path, state_words: int, extra_flags: list[str] | None = None,
                     libs: list[str] | None = None) -> TrackHost:
    cc = shutil.which("gcc") or shutil.which("cc")
    assert cc, "a host C compiler (gcc) is needed"
    exe = out_dir / "track_runner"
    subprocess.run([cc, *HOST_CFLAGS, *(extra_flags or []), f"-I{src_dir}", str(src_dir / "parr_kinematics.c"),
                    str(REPO / "tests" / "c" / "track_runner.c"), "-o", str(exe), *(libs or [])],
                   check=True, capture_output=True, text=True)
    return TrackHost(exe, state_words)


def reach_reference(robot: Robot, cal: Calibration, low: Lowered, args_q: list[np.ndarray], c_status: np.ndarray,
                    bound_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """The exact actuator model's commands (float64, mm, (n, 2)) along a sequence of calls, with the reach rule:
    a call whose command leaves actuator.leg_length_mm is refused and leaves the state as it was.

    Where the exact command lies within the bound of the window's edge either status is right, and the reference
    follows the C's (c_status), so that both go on from the same state; anywhere else it decides alone. Calls
    the C refused as PARR_OUT_OF_RANGE change nothing. Returns (commands, refused)."""
    n = len(args_q[0])
    lengths = np.atleast_2d(ik_lengths(robot, *[a * 2.0**-16 for a in args_q]))
    l0 = float(home_length(robot)[0])
    legs = []
    for i, branch in enumerate(BRANCHES):
        act = next(a for a in cal.actuators if a.leg == branch)
        inv = act.operator.inverse()
        legs.append((np.asarray(inv.widths), np.asarray(inv.weights), inv.gain,
                     act.held_h_inverse(lengths[:, i] - l0)))
    z = [np.asarray(next(a for a in cal.actuators if a.leg == b).operator.inverse().home_states(), dtype=float)
         for b in BRANCHES]
    lsb = 2.0**-low.length_frac
    lo, hi, margin = low.reach_q[0] * lsb, low.reach_q[1] * lsb, bound_mm + lsb
    cmd, refused = np.full((n, 2), np.nan), np.zeros(n, dtype=bool)
    for k in range(n):
        if c_status[k] == Status.OUT_OF_RANGE:
            continue
        new = [np.clip(z[i], v[k] - r, v[k] + r) for i, (r, _, _, v) in enumerate(legs)]
        cmd[k] = [l0 + g * v[k] + float(w @ zn) for (_, w, g, v), zn in zip(legs, new)]
        surely_in = bool(np.all((cmd[k] >= lo + margin) & (cmd[k] <= hi - margin)))
        surely_out = bool(np.any((cmd[k] < lo - margin) | (cmd[k] > hi + margin)))
        refused[k] = surely_out or (not surely_in and c_status[k] == Status.OUT_OF_REACH)
        if not refused[k]:
            z = new
    return cmd, refused
