"""How far the reachable workspace stays from a singularity: a proven lower bound of |det J_ab| over it.

J_ab = d(l1, l2)/d(alpha, beta) (kinematics/jacobian.py). Where det J_ab = 0 the two legs cannot set alpha and beta
independently (the velocity map (l1', l2', gamma') = M omega and the force map of statics.py lose their inverse),
so a robot file with such a pose inside its reach is refused by `generate` (require_regular).

Method: branch and bound on cells of the MAW box. A cell with centre c and half-widths h (radians) has
|det(x)| >= |det(c)| - G sum_k h_k, where G bounds |d det / d theta_k| over the cell: with
|J_ij| <= |J_ij(c)| + K_i sum h and |d_k J_ij| <= K_i = |B_i| + |B_i|^2 / l_i,min (leg_bounds.py; l_i,min is l_i(c)
less |B_i| sum h), d_k det = d_k(J_1a J_2b - J_1b J_2a) is at most 2 (K_1 J2max + J1max K_2). Cells wholly out of
reach (a leg's centre margin beyond |B_i| sum h, as in workspace.py) are dropped; the others count whole, so the
bound covers every reachable pose. A cell whose bound is below REFINE_TO of the smallest |det| sampled at a
reachable centre is cut into 8, up to MAX_LEVELS times; the bound is the least over the cells left. Reported in
mm^2/deg^2 (J in mm/deg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from parr_codegen.errors import GenerationError
from parr_codegen.inputs.robot import AXES, Robot
from parr_codegen.kinematics import leg_bounds
from parr_codegen.kinematics.jacobian import det_ab, evaluator
from parr_codegen.kinematics.workspace import leg_margins

#: the first grid's cell size, deg
START_STEP_DEG = 1.0
#: stop refining a cell once its bound is this share of the smallest sampled |det|; at most this many halvings
REFINE_TO = 0.99
MAX_LEVELS = 8
#: refining stops (the bound stays as it is) when a level would have more cells than this
MAX_CELLS = 2_000_000
RAD = math.pi / 180


@dataclass(frozen=True)
class Conditioning:
    """The bound, where |det J_ab| is smallest, and its home value (mm^2/deg^2)."""

    bound: float                                  # proven: |det J_ab| >= bound on every reachable pose
    sampled_min: float                            # the smallest |det J_ab| at a reachable cell centre
    worst_pose: tuple[float, float, float]
    home: float
    cells: int                                    # cells evaluated, all levels
    sign_change: bool                             # det J_ab takes both signs at reachable centres

    @property
    def regular(self) -> bool:
        return self.bound > 0 and not self.sign_change

    def text(self) -> str:
        a, b, g = self.worst_pose
        share = f"{100 * self.bound / self.home:.1f}% of " if self.home > 0 else ""
        return (f"conditioning: |det d(l1, l2)/d(alpha, beta)| >= {self.bound:.4g} mm^2/deg^2 over the reachable "
                f"workspace ({share}its home value {self.home:.4g}); smallest sampled "
                f"{self.sampled_min:.4g} at alpha {a:.2f}, beta {b:.2f}, gamma {g:.2f} deg ({self.cells} cells, "
                "branch and bound with a gradient margin)")


def _start(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """The first level's cell centres (n, 3) and half-widths (3,), deg."""
    axes, half = [], []
    for axis in AXES:
        lo, hi = robot.limit(axis)
        n = max(1, math.ceil((hi - lo) / START_STEP_DEG - 1e-9))
        axes.append(lo + (np.arange(n) + 0.5) * ((hi - lo) / n))
        half.append((hi - lo) / n / 2)
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return grid, np.array(half)


def _split(centres: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Each cell into its 8 children (centres), whose half-widths are half / 2."""
    offsets = np.stack(np.meshgrid(*([(-0.5, 0.5)] * 3), indexing="ij"), axis=-1).reshape(-1, 3) * half
    return (centres[:, None, :] + offsets[None, :, :]).reshape(-1, 3)


def _level(robot: Robot, centres: np.ndarray, half: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(kept centres, their |det| lower bounds, det at them, reachable centre) for cells not wholly out of reach."""
    l, J = evaluator(robot).lengths_and_jacobian(*centres.T)
    b = leg_bounds.b_norms(robot)
    reach = float(half.sum()) * RAD                               # sum of half-widths, rad
    margins = leg_margins(robot, l)                               # (n, 2)
    keep = ~(margins < -b * reach).any(axis=-1)
    l, J, centres, margins = l[keep], J[keep], centres[keep], margins[keep]
    J_rad = J / RAD                                               # mm/rad
    l_min = leg_bounds.length_floor(l, b, reach)
    K = np.where(l_min > 0, leg_bounds.curvature_bound(b, np.maximum(l_min, 1e-300)), np.inf)   # (n, 2)
    J_max = np.abs(J_rad[..., :2]).max(axis=-1) + K * reach      # (n, 2): every |J_ij| over the cell
    G = 2 * (K[:, 0] * J_max[:, 1] + J_max[:, 0] * K[:, 1])     # mm^2/rad^3
    det = det_ab(J)                                              # mm^2/deg^2
    low = np.abs(det) - G * reach * RAD * RAD
    return centres, low, det, (margins >= 0).all(axis=-1)


def analyse(robot: Robot) -> Conditioning:
    """The bound of the module's doc for a robot with actuator.leg_length_mm."""
    robot.leg_window()
    centres, half = _start(robot)
    home = float(abs(det_ab(evaluator(robot).lengths_and_jacobian(0.0, 0.0, 0.0)[1])))
    done: list[float] = []
    best, worst, cells, signs = math.inf, (0.0, 0.0, 0.0), 0, set()
    for level in range(MAX_LEVELS + 1):
        centres, low, det, inside = _level(robot, centres, half)
        cells += len(centres)
        if inside.any():
            signs |= set(np.sign(det[inside]).astype(int).tolist())
            k = int(np.argmin(np.where(inside, np.abs(det), np.inf)))
            if abs(det[k]) < best:
                best, worst = float(abs(det[k])), tuple(float(x) for x in centres[k])
        refine = low < REFINE_TO * best
        if (0 in signs or len(signs) > 1) or level == MAX_LEVELS or 8 * int(refine.sum()) > MAX_CELLS:
            done.append(float(low.min()) if low.size else math.inf)
            break
        if (~refine).any():
            done.append(float(low[~refine].min()))
        if not refine.any():
            break
        centres, half = _split(centres[refine], half), half / 2
    return Conditioning(min(done), best, worst, home, cells, 0 in signs or len(signs) > 1)  # type: ignore[arg-type]


_CACHE: dict[tuple, Conditioning] = {}


def cached(robot: Robot) -> Conditioning:
    """analyse() once per geometry, MAW and window (generate, check and the summary all ask)."""
    key = (robot.r_M, robot.B, robot.A, tuple(robot.limit(a) for a in AXES), robot.actuator.leg_length_mm)
    if key not in _CACHE:
        _CACHE[key] = analyse(robot)
    return _CACHE[key]


def require_regular(robot: Robot) -> Conditioning:
    """The conditioning, or a GenerationError naming the robot file when a singularity lies inside its reach."""
    c = cached(robot)
    if not c.regular:
        a, b, g = c.worst_pose
        why = ("det J_ab changes sign between reachable poses" if c.sign_change
               else f"no positive lower bound of |det J_ab| could be proven (got {c.bound:.4g} mm^2/deg^2)")
        raise GenerationError(f"{robot.source_name}: the legs' Jacobian d(l1, l2)/d(alpha, beta) is singular inside the "
                              f"reach (actuator.leg_length_mm): {why}; smallest |det| {c.sampled_min:.4g} mm^2/deg^2 "
                              f"at alpha {a:.2f}, beta {b:.2f}, gamma {g:.2f} deg, where the two legs cannot set "
                              "alpha and beta independently")
    return c
