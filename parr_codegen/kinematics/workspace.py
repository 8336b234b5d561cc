"""The reachable workspace: which poses of the MAW box the legs can reach inside actuator.leg_length_mm.

A pose is reachable when both legs' uncalibrated lengths l_i(alpha, beta, gamma) (eq. 4) lie inside the robot
file's leg-length window (inclusive). Pure functions of the Robot, deterministic (no random numbers): the same robot
file gives the same figures, to the last bit, on every run. Used by `generate`'s summary and the calibration report.

- fraction(): the share of the MAW box (by volume in degrees^3) that is reachable, by the midpoint rule on a regular
  grid of cells, with the same estimate on the grid of twice the step (the discretisation's size) and a guaranteed
  bracket: the platform rotation moves B_i by at most |B_i| |d angle| (radians, summed over the three angles), so
  a cell whose centre clears the window by more than |B_i| times its half-widths' sum is wholly in (or out).
- axis_reach(): per axis, the others at 0, the interval around home the legs reach, its ends found by bisection
  on the 1-D margin to the window (after a scan at SCAN_STEP_DEG that finds the first pose leaving it).
- slice_grid(): reachability on an (alpha, beta) grid at one gamma, for the report's picture.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from parr_codegen.inputs.robot import AXES, Robot
from parr_codegen.kinematics.reference import home_length, ik_lengths, rotation

#: the cell size of fraction()'s grid, degrees (the bundled MAW: 300 x 176 x 288 cells)
GRID_STEP_DEG = 0.25
#: axis_reach()'s scan step before the bisection, degrees; the bisection stops at BISECT_TOL_DEG
SCAN_STEP_DEG = 0.01
BISECT_TOL_DEG = 1e-9
#: the displayed resolution of an interval end, degrees (ends are rounded toward home: what is shown is reachable)
SHOW_STEP_DEG = 0.01
#: slice_grid()'s points in alpha and beta (the MAW's edges included)
SLICE_POINTS = (301, 177)
MOTIONS = {"alpha": "DO/PL", "beta": "IN/EV", "gamma": "AD/AB"}
#: gamma planes per block of fraction()'s evaluation (bounds the memory: 300 x 176 x 32 doubles)
_GAMMA_BLOCK = 32


@dataclass(frozen=True)
class Fraction:
    """The reachable share of the MAW box."""

    fraction: float                  # midpoint rule on the grid of `cells`
    coarse: float                    # the same on the grid of twice the step (the estimate's discretisation)
    lower: float                     # guaranteed: cells wholly reachable / all cells
    upper: float                     # guaranteed: 1 - cells wholly unreachable / all cells
    cells: tuple[int, int, int]      # alpha, beta, gamma
    step_deg: tuple[float, float, float]

    @property
    def n_cells(self) -> int:
        return math.prod(self.cells)

    def method(self) -> str:
        """How fraction was found and how far it can be off, in one sentence."""
        grid = " x ".join(str(n) for n in self.cells)
        steps = ", ".join(f"{s:g}" for s in self.step_deg)
        return (f"midpoint rule on {grid} cells (alpha, beta, gamma; steps {steps} deg); the grid of twice the step "
                f"gives {100 * self.coarse:.2f}%; guaranteed between {100 * self.lower:.2f}% and "
                f"{100 * self.upper:.2f}% (a cell is wholly in or out when its centre clears the window by more than "
                f"|B_i| times the sum of its half-widths in radians)")


@dataclass(frozen=True)
class AxisReach:
    """One axis moved alone from home (the other angles 0): the interval around home the legs reach."""

    axis: str
    maw: tuple[float, float]         # the MAW interval, deg
    ends: tuple[float, float]        # the reachable interval's ends, deg (a MAW limit, or a bisected boundary)
    limited: tuple[str, str]         # what stops each end: "" (the MAW limit) or e.g. "l1 at the window's max"
    legs_mm: tuple[float, float]     # min and max over both legs of l on the reachable interval, mm
    stroke_mm: tuple[float, float]   # min and max over both legs of l_i - l_i(home) there, mm

    @property
    def motion(self) -> str:
        return MOTIONS[self.axis]

    @property
    def whole(self) -> bool:
        """The whole MAW interval is reachable."""
        return self.limited == ("", "")

    @property
    def shown(self) -> tuple[float, float]:
        """The ends to SHOW_STEP_DEG, rounded toward home (so the interval shown is reachable); MAW limits exact."""
        lo, hi = self.ends
        q = 1 / SHOW_STEP_DEG
        return (lo if not self.limited[0] else math.ceil(lo * q - 1e-9) / q,
                hi if not self.limited[1] else math.floor(hi * q + 1e-9) / q)

    def text(self) -> str:
        lo, hi = self.shown
        what = ("the whole MAW" if self.whole else "reachable") + f" [{lo:.2f}, {hi:.2f}] deg"
        if not self.whole:
            stops = [f"{side} end: {why}" for side, why in zip(("min", "max"), self.limited) if why]
            what += f" of the MAW [{self.maw[0]:g}, {self.maw[1]:g}] ({'; '.join(stops)})"
        return (f"{self.axis} ({self.motion}), the others 0: {what}; legs {self.legs_mm[0]:.3f}..{self.legs_mm[1]:.3f}"
                f" mm, stroke {self.stroke_mm[0]:+.3f}..{self.stroke_mm[1]:+.3f} mm from home")


@dataclass(frozen=True)
class Workspace:
    window: tuple[float, float]      # actuator.leg_length_mm
    l0: tuple[float, float]          # home lengths, mm
    fraction: Fraction
    axes: tuple[AxisReach, ...]      # in AXES order

    def lines(self) -> list[str]:
        """The figures as text, one per line (generate's summary)."""
        f = self.fraction
        return [f"reachable workspace: both legs' uncalibrated lengths inside actuator.leg_length_mm "
                f"[{self.window[0]:g}, {self.window[1]:g}] mm",
                f"  {100 * f.fraction:.2f}% of the MAW box is reachable, {100 * (1 - f.fraction):.2f}% needs a leg "
                f"length outside it",
                f"  method: {f.method()}",
                *(f"  {a.text()}" for a in self.axes)]


def leg_margins(robot: Robot, l: np.ndarray) -> np.ndarray:
    """How far each length is inside the window, mm: min(l - min, max - l); < 0 is out of reach."""
    lo, hi = robot.leg_window()
    return np.minimum(l - lo, hi - l)


def margin(robot: Robot, alpha_deg, beta_deg=0.0, gamma_deg=0.0) -> np.ndarray:
    """How far both legs are inside the window at a pose, mm: the smaller leg margin."""
    return leg_margins(robot, ik_lengths(robot, alpha_deg, beta_deg, gamma_deg)).min(axis=-1)


def reachable(robot: Robot, alpha_deg, beta_deg=0.0, gamma_deg=0.0) -> np.ndarray:
    """Both legs inside the window (inclusive), elementwise."""
    return margin(robot, alpha_deg, beta_deg, gamma_deg) >= 0


def _cells(robot: Robot, step: float) -> list[np.ndarray]:
    """Cell centres per axis: each MAW interval cut into ceil(width / step) equal cells."""
    out = []
    for axis in AXES:
        lo, hi = robot.limit(axis)
        n = max(1, math.ceil((hi - lo) / step - 1e-9))
        out.append(lo + (np.arange(n) + 0.5) * ((hi - lo) / n))
    return out


def _counts(robot: Robot, step: float) -> tuple[int, int, int, tuple[int, int, int], tuple[float, float, float]]:
    """(centres reachable, cells wholly in, cells wholly out, cells per axis, step per axis) on the grid of step.

    Eq. 4 separated over the grid: R B = Rz(gamma) (Ry(beta) Rx(alpha) B), so with d = r_M - A,
    l^2 = |d|^2 + |B|^2 + 2 (Rz(gamma)^T d) . (Ry(beta) Rx(alpha) B): one product of an (alpha, beta) table and
    a gamma table per leg (tests/kinematics/test_workspace.py checks it against ik_lengths)."""
    a, b, g = _cells(robot, step)
    steps = tuple(float((robot.limit(x)[1] - robot.limit(x)[0]) / n.size) for x, n in zip(AXES, (a, b, g)))
    half_sum = math.radians(sum(steps) / 2)
    R_ab = rotation(*np.meshgrid(a, b, indexing="ij"), 0.0)           # Ry(beta) Rx(alpha): (na, nb, 3, 3)
    Rz = rotation(0.0, 0.0, g)                                       # (ng, 3, 3)
    n_in = n_sure_in = n_sure_out = 0
    for g0 in range(0, g.size, _GAMMA_BLOCK):
        ok = sure_in = sure_out = None
        for B, A in zip(robot.B, robot.A):
            B, d = np.asarray(B, float), np.asarray(robot.r_M, float) - np.asarray(A, float)
            w = R_ab @ B                                             # (na, nb, 3)
            e = Rz[g0:g0 + _GAMMA_BLOCK].transpose(0, 2, 1) @ d      # (block, 3)
            l = np.sqrt(d @ d + B @ B + 2 * (w @ e.T))               # (na, nb, block)
            m = leg_margins(robot, l)
            slack = float(np.linalg.norm(B)) * half_sum
            leg_ok, leg_in, leg_out = m >= 0, m > slack, m < -slack
            ok = leg_ok if ok is None else ok & leg_ok
            sure_in = leg_in if sure_in is None else sure_in & leg_in
            sure_out = leg_out if sure_out is None else sure_out | leg_out
        n_in += int(ok.sum())
        n_sure_in += int(sure_in.sum())
        n_sure_out += int(sure_out.sum())
    return n_in, n_sure_in, n_sure_out, (a.size, b.size, g.size), steps   # type: ignore[return-value]


def fraction(robot: Robot, step_deg: float = GRID_STEP_DEG) -> Fraction:
    """The reachable share of the MAW box (see the module's doc)."""
    n_in, sure_in, sure_out, cells, steps = _counts(robot, step_deg)
    coarse_in, _, _, coarse_cells, _ = _counts(robot, 2 * step_deg)
    n = math.prod(cells)
    return Fraction(n_in / n, coarse_in / math.prod(coarse_cells), sure_in / n, 1 - sure_out / n, cells, steps)


def _axis_lengths(robot: Robot, axis: str, theta) -> np.ndarray:
    """ik_lengths with `axis` at theta and the other angles 0."""
    theta = np.asarray(theta, float)
    angles = [np.zeros_like(theta)] * 3
    angles[AXES.index(axis)] = theta
    return ik_lengths(robot, *angles)


def _axis_margin(robot: Robot, axis: str, theta) -> np.ndarray:
    return leg_margins(robot, _axis_lengths(robot, axis, theta)).min(axis=-1)


def _why(robot: Robot, axis: str, theta: float) -> str:
    """Which leg leaves the window just past theta, and through which end."""
    lo, hi = robot.leg_window()
    l = _axis_lengths(robot, axis, theta)
    leg = int(np.argmin(leg_margins(robot, l)))
    return f"l{leg + 1} at the window's {'min' if l[leg] - lo < hi - l[leg] else 'max'}"


def _end(robot: Robot, axis: str, limit: float) -> tuple[float, str]:
    """From home toward one MAW limit: (the last reachable angle, what stops it or "" at the limit)."""
    n = max(1, math.ceil(abs(limit) / SCAN_STEP_DEG - 1e-9))
    theta = np.linspace(0.0, limit, n + 1)
    out = np.flatnonzero(_axis_margin(robot, axis, theta) < 0)
    if out.size == 0:
        return limit, ""
    inside, outside = float(theta[out[0] - 1]), float(theta[out[0]])   # theta[0] = home is inside (robot.py)
    while abs(outside - inside) > BISECT_TOL_DEG:
        mid = (inside + outside) / 2
        if _axis_margin(robot, axis, mid) >= 0:
            inside = mid
        else:
            outside = mid
    return inside, _why(robot, axis, outside)


def axis_reach(robot: Robot, axis: str) -> AxisReach:
    lo, hi = robot.limit(axis)
    (a, why_a), (b, why_b) = _end(robot, axis, lo), _end(robot, axis, hi)
    n = max(2, math.ceil((b - a) / SCAN_STEP_DEG) + 1)
    l = _axis_lengths(robot, axis, np.linspace(a, b, n))
    stroke = l - home_length(robot)
    return AxisReach(axis, (lo, hi), (a, b), (why_a, why_b), (float(l.min()), float(l.max())),
                     (float(stroke.min()), float(stroke.max())))


def slice_grid(robot: Robot, gamma_deg: float, points: tuple[int, int] = SLICE_POINTS
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(alpha, beta, l, reachable) on a points[0] x points[1] grid of the MAW's (alpha, beta) box at gamma_deg:
    l (mm) has shape (beta, alpha, leg), reachable (beta, alpha) (image order)."""
    alpha = np.linspace(*robot.limit("alpha"), points[0])
    beta = np.linspace(*robot.limit("beta"), points[1])
    A, B = np.meshgrid(alpha, beta)
    l = ik_lengths(robot, A, B, gamma_deg)
    return alpha, beta, l, leg_margins(robot, l).min(axis=-1) >= 0


def slices(robot: Robot) -> tuple[float, ...]:
    """The gamma slices the report pictures: the MAW's gamma min, 0 and max."""
    lo, hi = robot.limit("gamma")
    return tuple(dict.fromkeys((lo, 0.0, hi)))


def analyse(robot: Robot) -> Workspace:
    """The whole analysis of a robot with actuator.leg_length_mm (robot.leg_window() raises without it)."""
    window = robot.leg_window()
    l0 = home_length(robot)
    return Workspace(window, (float(l0[0]), float(l0[1])), fraction(robot),
                     tuple(axis_reach(robot, axis) for axis in AXES))
