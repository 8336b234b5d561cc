"""Symbolic inverse kinematics (SymPy): eqs. 1-5 derived from the robot file, expanded and specialised.

l_i^2 = |B_i|^2 + |D_i|^2 - 2 D_i^T R_OM B_i, with D_i = A_i - r_M (eq. 4 squared). The two legs are split into an
even part E = (l1^2 + l2^2)/2 and an odd part O = (l1^2 - l2^2)/2, so l1^2 = E + O and l2^2 = E - O: for the
mirror-symmetric PARR each part has about half the terms, and the generated code computes them once for both legs.
Nothing of the geometry is hard-coded: every number comes from the Robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.polys.polyfuncs import horner

from parr_codegen.inputs.robot import Robot

# sin/cos of the three platform angles, as independent symbols: the expansion is polynomial in them
s_a, c_a, s_b, c_b, s_g, c_g = sp.symbols("s_alpha c_alpha s_beta c_beta s_gamma c_gamma", real=True)
TRIG = {"alpha": (s_a, c_a), "beta": (s_b, c_b), "gamma": (s_g, c_g)}
#: Horner nesting order: gamma outermost, alpha innermost (alpha's sin/cos appear in the most terms)
HORNER_ORDER = (s_g, c_g, s_b, c_b, s_a, c_a)
theta = sp.Symbol("theta", real=True)  # the single-axis angle, degrees


def at_zero(*axes: str) -> dict[sp.Symbol, int]:
    """sin = 0, cos = 1 for these angles: the substitution that puts them at the home pose."""
    return {sym: (0 if sym is TRIG[ax][0] else 1) for ax in axes for sym in TRIG[ax]}


def _vec(v: tuple[float, float, float]) -> sp.Matrix:
    """Exact rationals from the decimal text of the robot file (4.5 -> 9/2), so the algebra is exact."""
    return sp.Matrix([sp.Rational(repr(float(x))) for x in v])


def rotation_matrix() -> sp.Matrix:
    """R_OM = Rz(gamma) Ry(beta) Rx(alpha) (eq. 1, with the erratum -s_g c_a, c_g c_a)."""
    Rx = sp.Matrix([[1, 0, 0], [0, c_a, -s_a], [0, s_a, c_a]])
    Ry = sp.Matrix([[c_b, 0, s_b], [0, 1, 0], [-s_b, 0, c_b]])
    Rz = sp.Matrix([[c_g, -s_g, 0], [s_g, c_g, 0], [0, 0, 1]])
    return Rz * Ry * Rx


@dataclass(frozen=True)
class Derivation:
    l_sq: tuple[sp.Expr, sp.Expr]       # l_i^2, expanded polynomial in the trig symbols (mm^2)
    even: sp.Expr                        # E = (l1^2 + l2^2) / 2
    odd: sp.Expr                         # O = (l1^2 - l2^2) / 2
    lever: tuple[float, float]           # |D_i| |B_i|: bounds |d(l_i^2)/d angle| / 2 per radian

    def single_axis_l_sq(self, axis: str) -> tuple[sp.Expr, sp.Expr]:
        """l_i^2 with the other two angles at zero (eqs. 7 and 9), in the trig symbols of `axis`."""
        zero = at_zero(*(name for name in TRIG if name != axis))
        return tuple(sp.expand(e.subs(zero)) for e in self.l_sq)  # type: ignore[return-value]

    def home_length(self) -> float:
        """l1 at the home pose (eq. 6), mm."""
        return float(sp.sqrt(self.l_sq[0].subs(at_zero(*TRIG))))

    def single_axis_lengths(self, axis: str) -> tuple[sp.Expr, sp.Expr]:
        """l_i(theta) with theta in degrees: sqrt of l_i^2 with s, c = sin, cos(pi theta / 180)."""
        s, c = TRIG[axis]
        rad = sp.pi * theta / 180
        return tuple(sp.sqrt(e.subs({s: sp.sin(rad), c: sp.cos(rad)})) for e in self.single_axis_l_sq(axis))  # type: ignore[return-value]


def derive(robot: Robot) -> Derivation:
    R = rotation_matrix()
    r_M = _vec(robot.r_M)
    l_sq = []
    lever = []
    for B_v, A_v in zip(robot.B, robot.A):
        B, D = _vec(B_v), _vec(A_v) - r_M
        l_sq.append(sp.expand((B.T * B)[0] + (D.T * D)[0] - 2 * (D.T * R * B)[0]))
        lever.append(float(sp.sqrt((B.T * B)[0] * (D.T * D)[0])))
    even = sp.expand((l_sq[0] + l_sq[1]) / 2)
    odd = sp.expand((l_sq[0] - l_sq[1]) / 2)
    return Derivation((l_sq[0], l_sq[1]), even, odd, (lever[0], lever[1]))


def nested(expr: sp.Expr) -> sp.Expr:
    """Multivariate Horner form in HORNER_ORDER: fewer multiplications, deterministic structure."""
    return horner(sp.expand(expr), *HORNER_ORDER)
