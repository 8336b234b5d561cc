"""Bounds on the derivatives of a leg's length along any motion of the platform, from |B_i| alone.

The leg is l = |v| with v = r_M + R B - A, and only R moves. Along a path s -> angles(s) (radians, unit speed in
the Euclidean norm of the three angles, direction t(s)): dR/ds = sum_j t_j d_j R, and each d_j R (R = Rz Ry Rx with
one factor replaced by its generator, whose skew matrix has operator norm 1) moves B by at most |B|; likewise each
d_j d_k R. So, with n1 >= |t|_1 and k1 >= |dt/ds|_1,

    |v'| <= |B| n1,   |v''| <= |B| (n1^2 + k1),
    |l'| <= |v'|,     |l''| <= |v''| + |v'|^2 / l     (l'' = (v.v'' + |v'|^2 - (v.v'/l)^2) / l).

For one angle alone n1 = 1, k1 = 0; for the mixed second derivative d_j d_k l the same bound holds with n1 = 1.
Why these and not |D||B| / l (the lever of symbolic.Derivation): they are tighter (|D| > l on the PARR) and the
first one needs no lower bound of l. Used for the margins of isokinetic.py and conditioning.py.
"""

from __future__ import annotations

import numpy as np

from parr_codegen.inputs.robot import Robot


def b_norms(robot: Robot) -> np.ndarray:
    """|B_i| per leg, mm: how fast a unit angle rate moves the spherical joint (mm/rad)."""
    return np.array([float(np.linalg.norm(B)) for B in robot.B])


def slope_bound(b_norm: np.ndarray | float, n1: float = 1.0) -> np.ndarray | float:
    """|dl/ds| <= |B| n1, mm/rad."""
    return b_norm * n1


def curvature_bound(b_norm: np.ndarray | float, l_min: np.ndarray | float, n1: float = 1.0,
                    k1: float = 0.0) -> np.ndarray | float:
    """|d^2 l/ds^2| <= |B| (n1^2 + k1) + (|B| n1)^2 / l_min, mm/rad^2 (l_min > 0: a lower bound of l there)."""
    return b_norm * (n1 * n1 + k1) + (b_norm * n1) ** 2 / l_min


def length_floor(l: np.ndarray, b_norm: np.ndarray | float, reach_rad: np.ndarray | float) -> np.ndarray:
    """A lower bound of l within `reach_rad` (the 1-norm of the angle change, radians) of where it is l."""
    return l - b_norm * reach_rad
