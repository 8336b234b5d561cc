"""The Python reference of the kinematics, kept apart from the fixed-point path.

Two evaluations of eqs. 4-5 and 19-22: float64 numpy (fast, vectorised; for calibration and plots) and mpmath
at REFERENCE_DIGITS significant digits (the high-precision reference the generated C is measured against), and at
those digits the Jacobian d(l1, l2)/d(alpha, beta, gamma) by differentiating the mpmath lengths themselves.
"""

from __future__ import annotations

from typing import Any

import mpmath
import numpy as np

from parr_codegen.api import Family, Function
from parr_codegen.inputs.calibration import AXIS_MOTIONS, Calibration
from parr_codegen.inputs.robot import Robot

REFERENCE_DIGITS = 40


def rotation(alpha_deg: Any, beta_deg: Any, gamma_deg: Any) -> np.ndarray:
    """R_OM = Rz(gamma) Ry(beta) Rx(alpha) (eq. 1, erratum applied); shape (..., 3, 3)."""
    a, b, g = (np.radians(np.asarray(x, dtype=float)) for x in (alpha_deg, beta_deg, gamma_deg))
    a, b, g = np.broadcast_arrays(a, b, g)
    ca, sa, cb, sb, cg, sg = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    R = np.empty(a.shape + (3, 3))
    R[..., 0, 0] = cg * cb
    R[..., 0, 1] = cg * sb * sa - sg * ca
    R[..., 0, 2] = cg * sb * ca + sg * sa
    R[..., 1, 0] = sg * cb
    R[..., 1, 1] = sg * sb * sa + cg * ca
    R[..., 1, 2] = sg * sb * ca - cg * sa
    R[..., 2, 0] = -sb
    R[..., 2, 1] = cb * sa
    R[..., 2, 2] = cb * ca
    return R


def ik_lengths(robot: Robot, alpha_deg: Any, beta_deg: Any = 0.0, gamma_deg: Any = 0.0) -> np.ndarray:
    """Uncalibrated l_i = |r_M + R_OM B_i - A_i| (eq. 4), float64; shape (..., 2), mm."""
    R = rotation(alpha_deg, beta_deg, gamma_deg)
    out = []
    for B, A in zip(robot.B, robot.A):
        v = np.asarray(robot.r_M) + R @ np.asarray(B) - np.asarray(A)
        out.append(np.linalg.norm(v, axis=-1))
    return np.stack(out, axis=-1)


def home_length(robot: Robot) -> np.ndarray:
    """l_i at the home pose (eq. 6), mm."""
    return ik_lengths(robot, 0.0, 0.0, 0.0)


def calibrated_lengths(robot: Robot, cal: Calibration, axis: str, theta_deg: Any) -> np.ndarray:
    """Calibrated l_i for a single-axis motion (eqs. 19-22), float64, correction held outside its domain."""
    theta = np.asarray(theta_deg, dtype=float)
    zero = np.zeros_like(theta)
    geo = ik_lengths(robot, theta, zero, zero) if axis == "alpha" else ik_lengths(robot, zero, theta, zero)
    dl = np.stack([cal.correction(axis, b, theta) for b in ("l1", "l2")], axis=-1)
    return geo + dl


# ---------------------------------------------------------------- high precision (mpmath)

def _mp_rotation(a: mpmath.mpf, b: mpmath.mpf, g: mpmath.mpf) -> list[list[mpmath.mpf]]:
    ca, sa, cb, sb, cg, sg = mpmath.cos(a), mpmath.sin(a), mpmath.cos(b), mpmath.sin(b), mpmath.cos(g), mpmath.sin(g)
    return [[cg * cb, cg * sb * sa - sg * ca, cg * sb * ca + sg * sa],
            [sg * cb, sg * sb * sa + cg * ca, sg * sb * ca - cg * sa],
            [-sb, cb * sa, cb * ca]]


def mp_ik_lengths(robot: Robot, alpha_deg: Any, beta_deg: Any = 0, gamma_deg: Any = 0) -> tuple[mpmath.mpf, mpmath.mpf]:
    """Eq. 4 at REFERENCE_DIGITS digits for one pose; angles may be exact rationals (e.g. mpmath.mpf(k) / 2**16)."""
    with mpmath.workdps(REFERENCE_DIGITS):
        return _mp_legs(robot, alpha_deg, beta_deg, gamma_deg)


def _mp_legs(robot: Robot, alpha_deg: Any, beta_deg: Any, gamma_deg: Any) -> tuple[mpmath.mpf, mpmath.mpf]:
    """Eq. 4 at the caller's precision (mpmath.diff raises it while it differentiates)."""
    deg = mpmath.pi / 180
    R = _mp_rotation(mpmath.mpf(alpha_deg) * deg, mpmath.mpf(beta_deg) * deg, mpmath.mpf(gamma_deg) * deg)
    out = []
    for B, A in zip(robot.B, robot.A):
        v = [mpmath.mpf(robot.r_M[r]) + sum(R[r][c] * mpmath.mpf(B[c]) for c in range(3)) - mpmath.mpf(A[r])
             for r in range(3)]
        out.append(mpmath.sqrt(sum(x * x for x in v)))
    return out[0], out[1]


def mp_jacobian(robot: Robot, alpha_deg: Any, beta_deg: Any = 0, gamma_deg: Any = 0) -> list[list[mpmath.mpf]]:
    """J = d(l1, l2)/d(alpha, beta, gamma) in mm/deg at REFERENCE_DIGITS digits, 2 x 3 (rows: legs).

    Independent of the SymPy Jacobian (kinematics/jacobian.py): mpmath.diff differentiates eq. 4 itself, the
    norm of the rotated vector, numerically at raised precision; no expansion of l^2 and no chain rule is shared."""
    with mpmath.workdps(REFERENCE_DIGITS):
        pose = [mpmath.mpf(x) for x in (alpha_deg, beta_deg, gamma_deg)]

        def leg(i: int, j: int):
            def f(t: mpmath.mpf) -> mpmath.mpf:
                p = list(pose)
                p[j] = t
                return _mp_legs(robot, *p)[i]
            return f

        return [[mpmath.diff(leg(i, j), pose[j]) for j in range(3)] for i in range(2)]


def mp_leg_speeds(robot: Robot, pose_deg: Any, rate_deg_s: Any) -> tuple[mpmath.mpf, mpmath.mpf]:
    """l' = J omega, mm/s, at REFERENCE_DIGITS digits, for one pose (deg) and angle rates (deg/s)."""
    with mpmath.workdps(REFERENCE_DIGITS):
        J = mp_jacobian(robot, *pose_deg)
        w = [mpmath.mpf(x) for x in rate_deg_s]
        return tuple(sum(J[i][j] * w[j] for j in range(3)) for i in range(2))  # type: ignore[return-value]


def mp_correction(cal: Calibration, axis: str, branch: str, theta_deg: Any) -> mpmath.mpf:
    """dl of eqs. 13-18 at REFERENCE_DIGITS digits, with the piece and hold rules of Calibration.correction."""
    with mpmath.workdps(REFERENCE_DIGITS):
        theta = mpmath.mpf(theta_deg)
        pos, neg = (cal.get(m, branch) for m in AXIS_MOTIONS[axis])
        poly = pos if theta >= 0 else neg
        lo, hi = (mpmath.mpf(x) for x in poly.domain_deg)
        t = min(max(theta, lo), hi)
        return mpmath.polyval([mpmath.mpf(c) for c in poly.coefficients], t)


def mp_calibrated_lengths(robot: Robot, cal: Calibration, axis: str, theta_deg: Any) -> tuple[mpmath.mpf, mpmath.mpf]:
    with mpmath.workdps(REFERENCE_DIGITS):
        angles = (theta_deg, 0, 0) if axis == "alpha" else (0, theta_deg, 0)
        geo = mp_ik_lengths(robot, *angles)
        return tuple(geo[i] + mp_correction(cal, axis, b, theta_deg) for i, b in enumerate(("l1", "l2")))  # type: ignore[return-value]


# ---------------------------------------------------------------- per API function (parr_codegen.api)

def function_lengths(fn: Function, robot: Robot, cal: Calibration, *angles_deg: Any) -> np.ndarray:
    """What API function fn computes, float64, at its angle arguments (degrees); shape (..., 2), mm."""
    if fn.family is Family.IK:
        return ik_lengths(robot, *angles_deg)
    if fn.family is Family.SINGLE_AXIS:
        return calibrated_lengths(robot, cal, fn.axis, angles_deg[0])
    raise ValueError(f"{fn.name}: no float64 reference for the {fn.family.value} family")


def mp_function_lengths(fn: Function, robot: Robot, cal: Calibration,
                        *angles_deg: Any) -> tuple[mpmath.mpf, mpmath.mpf]:
    """What API function fn computes, at REFERENCE_DIGITS digits, for one call."""
    if fn.family is Family.IK:
        return mp_ik_lengths(robot, *angles_deg)
    if fn.family is Family.SINGLE_AXIS:
        return mp_calibrated_lengths(robot, cal, fn.axis, angles_deg[0])
    raise ValueError(f"{fn.name}: no mpmath reference for the {fn.family.value} family")
