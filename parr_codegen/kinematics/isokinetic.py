"""The fastest isokinetic exercise each motion allows: the largest constant angular speed (deg/s) at which no leg
moves faster than actuator.max_speed_mm_s anywhere on the motion's path.

A path is a curve in (alpha, beta, gamma), run at a constant speed v (deg/s) in the Euclidean norm of the three
angle rates; leg i then moves at |dl_i/ds| v, with dl_i/ds = J_i . t (t the unit tangent, kinematics/jacobian.py).
So the allowed speed is max_speed_mm_s / max over the path and the legs of |dl_i/ds|. The paths:

- DO/PL, IN/EV, AD/AB: alpha, beta or gamma alone (the others 0) over its whole MAW interval within reach
  (workspace.axis_reach);
- combined: the loop of the exercise cycles (calibration/virtual/cycles.py: alpha = 10 sin phi, beta = 5 (1 - cos
  phi), gamma = 5 sin 2 phi), one lap (the second repeats it).

The maximum is safe, not sampled: the largest |dl_i/ds| on a grid of arc step h plus (h / 2) sup |d^2 l_i/ds^2|
(leg_bounds.py; the path's curvature enters through |dt/ds|), plus a relative FLOAT_SLACK for the float64
evaluation. The allowed speed shown is max_speed_mm_s divided by that bound: never faster than the truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from parr_codegen.calibration.virtual.cycles import COMBINED_LOOP, SPEED_DEG_S
from parr_codegen.inputs.robot import AXES, Robot
from parr_codegen.kinematics import leg_bounds
from parr_codegen.kinematics.jacobian import evaluator
from parr_codegen.kinematics.workspace import MOTIONS, axis_reach

#: the single-axis grids' step, deg; the combined loop's points per lap
STEP_DEG = 0.01
LOOP_POINTS = 100_001
#: relative allowance for float64 rounding in J and l (their relative error is below 1e-13)
FLOAT_SLACK = 1e-9
RAD = math.pi / 180


@dataclass(frozen=True)
class Path:
    """A path sampled densely, with what the margin needs to know about it."""

    motion: str
    where: str               # the path in words
    poses: np.ndarray        # (n, 3) alpha, beta, gamma, deg
    tangents: np.ndarray     # (n, 3) unit tangent
    arc_step_deg: float      # the longest arc between neighbouring points
    n1: float                # >= |t|_1 everywhere on the path
    k1_per_rad: float        # >= |dt/ds|_1, s the arc in radians


@dataclass(frozen=True)
class MotionSpeed:
    """One motion's fastest isokinetic speed and where the legs limit it."""

    motion: str
    where: str
    sampled_mm_per_deg: float     # the largest |dl_i/ds| on the grid
    bound_mm_per_deg: float       # a proven upper bound of it on the whole path
    worst_pose: tuple[float, float, float]
    worst_leg: int                # 1 or 2
    max_speed_mm_s: float

    @property
    def allowed_deg_s(self) -> float:
        """The largest constant speed at which every leg stays within max_speed_mm_s (safe: from the bound)."""
        return self.max_speed_mm_s / self.bound_mm_per_deg

    @property
    def at_reference_mm_s(self) -> float:
        """The fastest leg at the paper's SPEED_DEG_S (from the bound)."""
        return SPEED_DEG_S * self.bound_mm_per_deg

    def text(self) -> str:
        a, b, g = self.worst_pose
        return (f"{self.motion} ({self.where}): up to {self.at_reference_mm_s:.2f} mm/s of leg speed at "
                f"{SPEED_DEG_S:g} deg/s; allowed up to {self.allowed_deg_s:.2f} deg/s (the fastest leg, l"
                f"{self.worst_leg}, at alpha {a:.2f}, beta {b:.2f}, gamma {g:.2f} deg, moves "
                f"{self.bound_mm_per_deg:.4f} mm/deg)")


def axis_path(robot: Robot, axis: str) -> Path:
    """One angle alone over its reachable MAW interval, the others 0."""
    lo, hi = axis_reach(robot, axis).ends
    n = max(2, math.ceil((hi - lo) / STEP_DEG) + 1)
    theta = np.linspace(lo, hi, n)
    j = AXES.index(axis)
    poses = np.zeros((n, 3))
    poses[:, j] = theta
    tangents = np.zeros((n, 3))
    tangents[:, j] = 1.0
    others = " = ".join(x for x in AXES if x != axis)
    return Path(MOTIONS[axis], f"{axis} over [{lo:g}, {hi:g}] deg, {others} = 0", poses, tangents,
                (hi - lo) / (n - 1), 1.0, 0.0)


def combined_path(points: int = LOOP_POINTS) -> Path:
    """One lap of the exercise cycles' combined loop, with bounds on its tangent's 1-norm and turning rate."""
    a, b, c = COMBINED_LOOP
    phi = np.linspace(0.0, 2 * np.pi, points)
    poses = np.stack([a * np.sin(phi), b * (1 - np.cos(phi)), c * np.sin(2 * phi)], axis=1)
    d1 = np.stack([a * np.cos(phi), b * np.sin(phi), 2 * c * np.cos(2 * phi)], axis=1)     # dp/dphi
    speed = np.linalg.norm(d1, axis=1)
    d1_max = math.sqrt(a * a + b * b + 4 * c * c)
    d2_max = math.sqrt(a * a + b * b + 16 * c * c)                                          # >= |d2p/dphi2|
    step = 2 * np.pi / (points - 1)
    # |dp/dphi|^2 changes by at most 2 d1_max d2_max per radian of phi: its floor between the grid points
    speed_sq_floor = float((speed ** 2).min()) - d1_max * d2_max * step
    if speed_sq_floor <= 0:
        raise ValueError("the combined loop's grid is too coarse to bound its curvature")
    kappa_deg = d2_max / speed_sq_floor        # curvature |p' x p''| / |p'|^3 <= |p''| / |p'|^2, per deg of arc
    where = f"alpha = {a:g} sin phi, beta = {b:g} (1 - cos phi), gamma = {c:g} sin 2 phi"
    return Path("combined", where, poses, d1 / speed[:, None], d1_max * step, math.sqrt(3),
                math.sqrt(3) * kappa_deg / RAD)


def motion_speed(robot: Robot, path: Path) -> MotionSpeed:
    """The largest |dl_i/ds| on the path (sampled, and bounded with the margin) and where it is."""
    l, J = evaluator(robot).lengths_and_jacobian(*path.poses.T)
    rate = np.abs(np.einsum("nij,nj->ni", J, path.tangents))                  # mm/deg, (n, 2)
    b = leg_bounds.b_norms(robot)
    half = path.arc_step_deg / 2 * RAD
    l_min = leg_bounds.length_floor(l.min(axis=0), b, path.n1 * half)
    second = leg_bounds.curvature_bound(b, l_min, path.n1, path.k1_per_rad) * RAD * RAD   # mm/deg^2
    bound = (rate.max(axis=0) + second * path.arc_step_deg / 2) * (1 + FLOAT_SLACK)
    k, leg = np.unravel_index(int(np.argmax(rate)), rate.shape)
    return MotionSpeed(path.motion, path.where, float(rate.max()), float(bound.max()),
                       tuple(float(x) for x in path.poses[k]), int(leg) + 1,  # type: ignore[arg-type]
                       robot.actuator.max_speed_mm_s)


def speeds(robot: Robot) -> tuple[MotionSpeed, ...]:
    """DO/PL, IN/EV, AD/AB and combined, in that order."""
    return tuple(motion_speed(robot, p) for p in (*(axis_path(robot, a) for a in AXES), combined_path()))


def lines(robot: Robot) -> list[str]:
    """The speeds as text, one per line (generate's summary); a motion slower than the paper's exercises says so."""
    out = [f"isokinetic speeds: the fastest constant speed of each motion at which no leg exceeds "
           f"actuator.max_speed_mm_s = {robot.actuator.max_speed_mm_s:g} mm/s (a proven bound, not a sample)"]
    for s in speeds(robot):
        slow = (f"; SLOWER than the paper's {SPEED_DEG_S:g} deg/s exercises" if s.allowed_deg_s < SPEED_DEG_S
                else "")
        out.append(f"  {s.text()}{slow}")
    return out
