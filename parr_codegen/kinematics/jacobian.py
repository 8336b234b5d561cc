"""The velocity Jacobian J = d(l1, l2)/d(alpha, beta, gamma), 2 x 3, in mm/deg, derived by SymPy.

From the same expanded l_i^2 as the length kernels (symbolic.Derivation): l_i l_i' = (1/2) (l_i^2)', so

    J_ij = (pi / 180) H_ij / l_i,    H_ij = (1/2) d(l_i^2)/d theta_j  (mm^2 per radian),

and H_ij is a polynomial in the same sin/cos symbols as l_i^2 (d s/d theta = c, d c/d theta = -s). Why this form:
the future C evaluates H from the trigonometry the length kernels already compute and divides by the l_i they
already have, one division per leg, with no new transcendental function.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from parr_codegen.inputs.robot import AXES, Robot
from parr_codegen.kinematics.symbolic import TRIG, Derivation, derive

#: the leg lengths as symbols in J's expression (the C has them from the length kernels)
L_SYMBOLS = (sp.Symbol("l_1", positive=True), sp.Symbol("l_2", positive=True))
DEG = sp.pi / 180
_TRIG_ORDER = tuple(sym for axis in AXES for sym in TRIG[axis])


def d_dtheta(expr: sp.Expr, axis: str) -> sp.Expr:
    """d/d theta (per radian) of a polynomial in the sin/cos symbols: the chain rule on s = sin, c = cos."""
    s, c = TRIG[axis]
    return sp.expand(sp.diff(expr, s) * c - sp.diff(expr, c) * s)


@functools.lru_cache(maxsize=None)
def half_d_dtheta(expr: sp.Expr, axis: str) -> sp.Expr:
    """(1/2) d/d theta of E or O (l_i^2 = E +- O), expanded: parr_jacobian's H = dE +- dO. One derivation for the
    lowering (codegen/jacobian.py) and the float baselines' exact kinematics (codegen/lowering._exact)."""
    return sp.expand(d_dtheta(expr, axis) / 2)


@dataclass(frozen=True)
class JacobianDerivation:
    """H (2 x 3) in the trig symbols, and the l_i^2 it shares them with."""

    half_dl_sq: sp.Matrix                # H_ij = (1/2) d(l_i^2)/d theta_j, mm^2/rad
    l_sq: tuple[sp.Expr, sp.Expr]

    def expression(self) -> sp.Matrix:
        """J in mm/deg, in the trig symbols and L_SYMBOLS."""
        return sp.Matrix(2, 3, lambda i, j: DEG * self.half_dl_sq[i, j] / L_SYMBOLS[i])


def derive_jacobian(deriv: Derivation) -> JacobianDerivation:
    H = sp.Matrix(2, 3, lambda i, j: d_dtheta(deriv.l_sq[i], AXES[j]) / 2)
    return JacobianDerivation(H, deriv.l_sq)


class Evaluator:
    """float64 numpy evaluation of l and J from the derivation (vectorised over any broadcastable angle arrays)."""

    def __init__(self, jd: JacobianDerivation):
        self._h = [[sp.lambdify(_TRIG_ORDER, jd.half_dl_sq[i, j], "numpy") for j in range(3)] for i in range(2)]
        self._l_sq = [sp.lambdify(_TRIG_ORDER, e, "numpy") for e in jd.l_sq]

    def _trig(self, alpha_deg: Any, beta_deg: Any, gamma_deg: Any) -> tuple[tuple[np.ndarray, ...], tuple[int, ...]]:
        a, b, g = np.broadcast_arrays(*(np.radians(np.asarray(x, dtype=float)) for x in (alpha_deg, beta_deg,
                                                                                        gamma_deg)))
        return (np.sin(a), np.cos(a), np.sin(b), np.cos(b), np.sin(g), np.cos(g)), a.shape

    def lengths_and_jacobian(self, alpha_deg: Any, beta_deg: Any, gamma_deg: Any) -> tuple[np.ndarray, np.ndarray]:
        """(l shape (..., 2) in mm, J shape (..., 2, 3) in mm/deg)."""
        trig, shape = self._trig(alpha_deg, beta_deg, gamma_deg)
        l = np.stack([np.sqrt(_full(f(*trig), shape)) for f in self._l_sq], axis=-1)
        H = np.stack([np.stack([_full(f(*trig), shape) for f in row], axis=-1) for row in self._h], axis=-2)
        return l, (np.pi / 180) * H / l[..., :, None]


def _full(value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """A lambdified constant comes back as a scalar: give it the poses' shape."""
    return np.broadcast_to(np.asarray(value, dtype=float), shape)


_EVALUATORS: dict[tuple, Evaluator] = {}


def evaluator(robot: Robot) -> Evaluator:
    """The robot's evaluator, derived once per geometry (the derivation and lambdify take about a second)."""
    key = (robot.r_M, robot.B, robot.A)
    if key not in _EVALUATORS:
        _EVALUATORS[key] = Evaluator(derive_jacobian(derive(robot)))
    return _EVALUATORS[key]


def jacobian(robot: Robot, alpha_deg: Any, beta_deg: Any = 0.0, gamma_deg: Any = 0.0) -> np.ndarray:
    """J = d(l1, l2)/d(alpha, beta, gamma), float64, shape (..., 2, 3), mm/deg."""
    return evaluator(robot).lengths_and_jacobian(alpha_deg, beta_deg, gamma_deg)[1]


def leg_speeds(robot: Robot, pose_deg: Any, rate_deg_s: Any) -> np.ndarray:
    """l' = J omega, mm/s, for poses (..., 3) in deg and angle rates (..., 3) in deg/s; shape (..., 2)."""
    p = np.asarray(pose_deg, dtype=float)
    J = jacobian(robot, p[..., 0], p[..., 1], p[..., 2])
    return np.einsum("...ij,...j->...i", J, np.asarray(rate_deg_s, dtype=float))


def det_ab(J: np.ndarray) -> np.ndarray:
    """det of J's 2 x 2 (alpha, beta) block: zero where the legs cannot move alpha and beta independently."""
    return J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]

