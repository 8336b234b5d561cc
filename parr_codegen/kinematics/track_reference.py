"""The reference of parr_ik_track: the exact actuator-model commands along a sequence of poses (float64, mpmath).

Why here: the tests, the bench and the end-to-end check compare the generated C with the same thing, namely
ActuatorHysteresis.commands applied to the stroke each pose needs, with the API's hold rule outside the
identified stroke range (the stroke-dependent part h^-1(y) - y held at the nearer edge).
"""

from __future__ import annotations

from typing import Any

import mpmath
import numpy as np

from parr_codegen.models.hysteresis import COMMAND_BRACKET_MM, ActuatorHysteresis
from parr_codegen.inputs.calibration import BRANCHES, Calibration
from parr_codegen.inputs.robot import Robot
from parr_codegen.kinematics.reference import REFERENCE_DIGITS, home_length, ik_lengths, mp_ik_lengths

#: bisection steps of the mpmath h^-1 (a bracket of ~100 mm halves to far below 1e-40 mm)
MP_BISECTIONS = 160


def _actuator(cal: Calibration, branch: str) -> ActuatorHysteresis:
    return next(a for a in cal.actuators if a.leg == branch)


def track_commands(robot: Robot, cal: Calibration, alpha: Any, beta: Any, gamma: Any) -> np.ndarray:
    """Whole leg lengths (mm, shape (n, 2)) that the exact model commands along one sequence from homing."""
    lengths = np.atleast_2d(ik_lengths(robot, np.asarray(alpha, float), np.asarray(beta, float),
                                       np.asarray(gamma, float)))
    l0 = float(home_length(robot)[0])
    out = np.empty((len(np.atleast_1d(alpha)), 2))
    for i, branch in enumerate(BRANCHES):
        out[:, i] = l0 + _actuator(cal, branch).commands(lengths[:, i] - l0)
    return out


def servo_commands(cal: Calibration, gamma: Any) -> np.ndarray:
    """The servo commands (deg, shape (n,)) the exact model gives along one gamma sequence from homing:
    P^-1[h^-1(gamma)] with the same hold rule as the legs; gamma itself without a servo model."""
    g = np.atleast_1d(np.asarray(gamma, dtype=float))
    if cal.servo is None:
        return g.copy()
    return cal.servo.commands(g)


def mp_servo_commands(cal: Calibration, gammas: list[Any]) -> list[mpmath.mpf]:
    """servo_commands at REFERENCE_DIGITS digits (the model's float64 parameters taken as exact)."""
    with mpmath.workdps(REFERENCE_DIGITS):
        if cal.servo is None:
            return [mpmath.mpf(g) for g in gammas]
        step = _mp_stepper(cal.servo)
        return [step(mpmath.mpf(g)) for g in gammas]


def _mp_stepper(act: ActuatorHysteresis) -> Any:
    """One call per sample: the exact command for output y, the plays' states kept between calls."""
    inv = act.operator.inverse()
    z = [mpmath.mpf(x) for x in inv.home_states()]
    lo, hi = (mpmath.mpf(x) for x in act.stroke_range_mm)

    def step(y: mpmath.mpf) -> mpmath.mpf:
        yc = min(max(y, lo), hi)
        v = _mp_h_inverse(act, yc) + (y - yc)
        u = mpmath.mpf(inv.gain) * v
        for j, (r, w) in enumerate(zip(inv.widths, inv.weights)):
            z[j] = max(v - mpmath.mpf(r), min(v + mpmath.mpf(r), z[j]))
            u += mpmath.mpf(w) * z[j]
        return u
    return step


def mp_track_commands(robot: Robot, cal: Calibration, poses: list[tuple[Any, Any, Any]]
                      ) -> list[tuple[mpmath.mpf, mpmath.mpf]]:
    """The same at REFERENCE_DIGITS digits (the model's float64 parameters taken as exact)."""
    with mpmath.workdps(REFERENCE_DIGITS):
        l0 = mp_ik_lengths(robot, 0, 0, 0)[0]
        legs = [_mp_stepper(_actuator(cal, branch)) for branch in BRANCHES]
        out = []
        for pose in poses:
            lengths = mp_ik_lengths(robot, *pose)
            out.append((l0 + legs[0](lengths[0] - l0), l0 + legs[1](lengths[1] - l0)))
        return out


def _mp_h_inverse(act: ActuatorHysteresis, y: mpmath.mpf) -> mpmath.mpf:
    cs = [mpmath.mpf(c) for c in act.output_poly]
    lo, hi = (mpmath.mpf(x) for x in act.stroke_range_mm)
    lo, hi = lo - COMMAND_BRACKET_MM, hi + COMMAND_BRACKET_MM
    for _ in range(MP_BISECTIONS):
        mid = (lo + hi) / 2
        if mpmath.polyval(cs, mid) < y:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2
