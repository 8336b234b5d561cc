"""The reference of parr_ik_track: the exact actuator-model commands along a sequence of poses (float64, mpmath).

Why here: the tests, the bench and the end-to-end check compare the generated C with the same thing, namely
ActuatorHysteresis.commands applied to the stroke each pose needs, with the API's hold rule outside the
identified stroke range (the stroke-dependent part h^-1(y) - y held at the nearer edge).
"""

from __future__ import annotations

from typing import Any

import mpmath
import numpy as np

from parr_codegen.models.hysteresis import ActuatorHysteresis
from parr_codegen.inputs.calibration import BRANCHES, Calibration
from parr_codegen.inputs.robot import Robot
from parr_codegen.kinematics.reference import REFERENCE_DIGITS, home_length, ik_lengths, mp_ik_lengths

#: bisection steps of the mpmath h^-1 (a bracket of ~100 mm halves to far below 1e-40 mm)
MP_BISECTIONS = 160
BRACKET_MM = 50.0


def _actuator(cal: Calibration, branch: str) -> ActuatorHysteresis:
    return next(a for a in cal.actuators if a.leg == branch)


def held_h_inverse(act: ActuatorHysteresis, y: np.ndarray) -> np.ndarray:
    """v = h^-1(y) inside the identified range; outside it h^-1(edge) + (y - edge)."""
    lo, hi = act.stroke_range_mm
    yc = np.clip(y, lo, hi)
    return act.h_inverse(yc, (lo - BRACKET_MM, hi + BRACKET_MM)) + (y - yc)


def track_commands(robot: Robot, cal: Calibration, alpha: Any, beta: Any, gamma: Any) -> np.ndarray:
    """Whole leg lengths (mm, shape (n, 2)) that the exact model commands along one sequence from homing."""
    lengths = np.atleast_2d(ik_lengths(robot, np.asarray(alpha, float), np.asarray(beta, float),
                                       np.asarray(gamma, float)))
    l0 = float(home_length(robot)[0])
    out = np.empty((len(np.atleast_1d(alpha)), 2))
    for i, branch in enumerate(BRANCHES):
        act = _actuator(cal, branch)
        v = held_h_inverse(act, lengths[:, i] - l0)
        out[:, i] = l0 + act.operator.inverse()(v)
    return out


def mp_track_commands(robot: Robot, cal: Calibration, poses: list[tuple[Any, Any, Any]]
                      ) -> list[tuple[mpmath.mpf, mpmath.mpf]]:
    """The same at REFERENCE_DIGITS digits (the model's float64 parameters taken as exact)."""
    with mpmath.workdps(REFERENCE_DIGITS):
        l0 = mp_ik_lengths(robot, 0, 0, 0)[0]
        legs = []
        for branch in BRANCHES:
            act = _actuator(cal, branch)
            inv = act.operator.inverse()
            legs.append((act, inv, [mpmath.mpf(z) for z in inv.home_states()]))
        out = []
        for pose in poses:
            lengths = mp_ik_lengths(robot, *pose)
            row = []
            for (act, inv, z), length in zip(legs, lengths):
                y = length - l0
                lo, hi = (mpmath.mpf(x) for x in act.stroke_range_mm)
                yc = min(max(y, lo), hi)
                v = _mp_h_inverse(act, yc) + (y - yc)
                u = mpmath.mpf(inv.gain) * v
                for j, (r, w) in enumerate(zip(inv.widths, inv.weights)):
                    z[j] = max(v - mpmath.mpf(r), min(v + mpmath.mpf(r), z[j]))
                    u += mpmath.mpf(w) * z[j]
                row.append(l0 + u)
            out.append((row[0], row[1]))
        return out


def _mp_h_inverse(act: ActuatorHysteresis, y: mpmath.mpf) -> mpmath.mpf:
    cs = [mpmath.mpf(c) for c in act.output_poly]
    lo, hi = (mpmath.mpf(x) for x in act.stroke_range_mm)
    lo, hi = lo - BRACKET_MM, hi + BRACKET_MM
    for _ in range(MP_BISECTIONS):
        mid = (lo + hi) / 2
        if mpmath.polyval(cs, mid) < y:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2
