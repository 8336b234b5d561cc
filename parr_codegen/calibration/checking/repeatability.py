"""Pose repeatability and accuracy of each leg as ISO 9283 defines them, from a file of several runs.

Data: a measurement file with a `run` column and at least two runs, each run a whole repetition of the same
protocol (measurements.py). A *pose* is one commanded step repeated once per run: the rows of equal motion, equal
position of their pass among that motion's passes in its run, and equal position within the pass. Every run must
have the same passes, of the same lengths, with the same commands (to COMMAND_TOLERANCE_MM); otherwise the runs
are not repetitions, and the first row that differs is an InputError naming its line and column.

Per pose, ISO 9283's pose repeatability and accuracy reduced to one dimension for a leg: the n attained
strokes y_j = IK(measured pose) - l0 of that leg (actuator_fit.reached_strokes), their barycentre y_bar, the
distances l_j = |y_j - y_bar|, their mean l_bar and standard deviation S_l = sqrt(sum (l_j - l_bar)^2 / (n - 1));

    RP = l_bar + 3 S_l        the radius about y_bar that holds the attained strokes of that command
    AP = |y_bar - u|          how far, on average, the leg lands from its command u

The same for the platform's driving angle of the motion (alpha for DO/PL, beta for IN/EV, gamma for ADAB), and for
MIX rows for (alpha, beta, gamma) as a point in 3D, l_j its Euclidean distance to the barycentre, as ISO 9283 does for a
position: RP in degrees (no AP: a command is a pair of strokes, not an angle). For Gaussian noise of std sigma on
a leg and many runs, l_bar -> sigma sqrt(2 / pi) = 0.80 sigma, S_l -> sigma sqrt(1 - 2 / pi) = 0.60 sigma and RP ->
2.6 sigma. Pure functions: the CLI prints repeatability_text(), the report shows the summary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from parr_codegen.calibration.fitting.actuator_fit import reached_strokes
from parr_codegen.calibration.measurements import ADAB, MIX, ROW_MOTIONS, Measurements
from parr_codegen.calibration.passes import pass_spans
from parr_codegen.errors import InputError
from parr_codegen.inputs.calibration import BRANCHES, MOTION_AXIS
from parr_codegen.inputs.robot import Robot

#: commands that differ by less than this (mm) are the same command (the simulator writes 6 decimals)
COMMAND_TOLERANCE_MM = 1e-6
#: the angles that describe a MIX pose, taken together as one point
MIX_ANGLES = ("alpha", "beta", "gamma")


@dataclass(frozen=True)
class Spread:
    """ISO 9283's statistics of n attained points (one per run) about their barycentre."""

    barycentre: np.ndarray    # (d,)
    l_bar: float              # mean distance to the barycentre
    s_l: float                # standard deviation of those distances (n - 1 in the denominator)

    @property
    def rp(self) -> float:
        """Pose repeatability RP = l_bar + 3 S_l."""
        return self.l_bar + 3.0 * self.s_l


def iso9283(points: np.ndarray) -> Spread:
    """The barycentre, l_bar and S_l of n >= 2 points, shape (n,) for one dimension or (n, d)."""
    pts = np.asarray(points, dtype=float)
    pts = pts.reshape(pts.shape[0], -1)
    n = pts.shape[0]
    if n < 2:
        raise ValueError(f"repeatability needs at least 2 attained points, got {n}")
    barycentre = pts.mean(axis=0)
    dist = np.sqrt(np.sum((pts - barycentre) ** 2, axis=1))
    l_bar = float(dist.mean())
    return Spread(barycentre, l_bar, math.sqrt(float(np.sum((dist - l_bar) ** 2)) / (n - 1)))


@dataclass(frozen=True)
class PoseRepeatability:
    """One commanded step, attained once per run."""

    motion: str
    pass_number: int              # 1-based: which of this motion's passes in each run
    step: int                     # 1-based row within that pass
    lines: tuple[int, ...]        # the file line of the pose's row in each run, in run order
    commanded_mm: np.ndarray      # (2,) the command of l1, l2 (the same in every run)
    attained_mm: np.ndarray       # (n, 2) the attained stroke of l1, l2 in each run
    legs: tuple[Spread, Spread]   # l1, l2 (mm)
    angle_name: str               # "alpha", "beta", or "alpha,beta,gamma" (MIX)
    angle: Spread                 # of the driving angle, or of (alpha, beta, gamma) for MIX (deg)

    @property
    def rp_mm(self) -> np.ndarray:
        return np.array([leg.rp for leg in self.legs])

    @property
    def ap_mm(self) -> np.ndarray:
        """Positioning accuracy of each leg: |barycentre - command|."""
        return np.array([abs(float(leg.barycentre[0]) - float(u)) for leg, u in zip(self.legs, self.commanded_mm)])


@dataclass(frozen=True)
class SummaryRow:
    """Mean and largest RP (and AP, for a leg) over the poses of one motion ("all": every motion), with the
    file line of the first row of the worst pose."""

    motion: str
    quantity: str                 # l1, l2, or the angle's name
    unit: str                     # mm or deg
    poses: int
    rp_mean: float
    rp_max: float
    rp_line: int
    ap_mean: float | None = None  # legs only
    ap_max: float | None = None
    ap_line: int | None = None


@dataclass(frozen=True)
class Repeatability:
    runs: tuple[str, ...]         # the run labels, in file order
    poses: tuple[PoseRepeatability, ...]
    summary: tuple[SummaryRow, ...]


def _layout(meas: Measurements) -> list[dict[tuple[str, int], tuple[int, int]]]:
    """Per run: (motion, 0-based position among that motion's passes in the run) -> [start, end) rows."""
    runs = meas.run_ids()
    out: list[dict[tuple[str, int], tuple[int, int]]] = [{} for _ in range(meas.run_count())]
    for s, e in pass_spans(meas):          # a pass never spans two runs (a new run starts a new pass)
        passes = out[int(runs[s])]
        motion = meas.motion[s]
        passes[(motion, sum(1 for m, _ in passes if m == motion))] = (s, e)
    return out


def _ordinal(k: int) -> str:
    return f"{k}{'th' if 10 <= k % 100 <= 20 else {1: 'st', 2: 'nd', 3: 'rd'}.get(k % 10, 'th')}"


def pose_groups(meas: Measurements) -> list[tuple[str, int, int, list[int]]]:
    """(motion, 1-based pass, 1-based step, row index in each run) of every pose, in run 0's file order.

    Raises InputError at the first row, in file order, where a run is no repetition of run 0: a pass run 0 does
    not have, a pass of another length, a command that differs, or (at the run's first row) a pass it lacks."""
    layout = _layout(meas)
    ref = layout[0]
    name = meas.run_name
    for r in range(1, len(layout)):
        for (motion, k), (s, e) in layout[r].items():
            where = f"the {_ordinal(k + 1)} {motion} pass of run {name(r)!r}"
            if (motion, k) not in ref:
                raise InputError(meas.path, f"{where} has no counterpart in run {name(0)!r}, which has "
                                 f"{sum(1 for m, _ in ref if m == motion)} {motion} passes: repeatability needs "
                                 "every run to repeat the same protocol", line=meas.lines[s], field="run")
            s0, e0 = ref[(motion, k)]
            if e - s != e0 - s0:
                raise InputError(meas.path, f"{where} has {e - s} rows, the same pass of run {name(0)!r} (line "
                                 f"{meas.lines[s0]}) has {e0 - s0}: repeatability needs every run to repeat the "
                                 "same protocol", line=meas.lines[s], field="run")
            for j in range(e - s):
                for leg in (0, 1):
                    u, u0 = meas.stroke_mm[s + j, leg], meas.stroke_mm[s0 + j, leg]
                    if abs(u - u0) > COMMAND_TOLERANCE_MM:
                        raise InputError(meas.path, f"step {j + 1} of {where} commands {u:g} mm, the same step of "
                                         f"run {name(0)!r} (line {meas.lines[s0 + j]}) {u0:g} mm: repeatability "
                                         "compares repetitions of the same command", line=meas.lines[s + j],
                                         field=meas.stroke_columns[leg])
        first = int(np.flatnonzero(meas.run_ids() == r)[0])
        for (motion, k), (s0, _) in ref.items():
            if (motion, k) not in layout[r]:
                raise InputError(meas.path, f"run {name(r)!r} (from this line) lacks the {_ordinal(k + 1)} {motion} "
                                 f"pass that run {name(0)!r} has at line {meas.lines[s0]}: repeatability needs "
                                 "every run to repeat the same protocol", line=meas.lines[first], field="run")
    out = []
    for (motion, k), (s0, e0) in sorted(ref.items(), key=lambda item: item[1][0]):
        for j in range(e0 - s0):
            out.append((motion, k + 1, j + 1, [layout[r][(motion, k)][0] + j for r in range(len(layout))]))
    return out


def _angles(meas: Measurements, motion: str) -> tuple[str, np.ndarray]:
    """The name and (n, d) columns of the angle(s) that describe a pose of this motion."""
    if motion == MIX:
        return ",".join(MIX_ANGLES), np.stack([meas.alpha_deg, meas.beta_deg, meas.gamma_deg], axis=1)
    if motion == ADAB:              # the servo's passes: gamma drives them
        return "gamma", meas.gamma_deg[:, None]
    axis = MOTION_AXIS[motion]
    return axis, (meas.alpha_deg if axis == "alpha" else meas.beta_deg)[:, None]


def repeatability(meas: Measurements, robot: Robot) -> Repeatability:
    """Every pose's ISO 9283 figures and their summary; needs at least two runs (raises InputError)."""
    if meas.run_count() < 2:
        line = meas.lines[0] if meas.lines else meas.header_line
        raise InputError(meas.path, f"repeatability needs a run column with at least 2 runs, found "
                         f"{meas.run_count()}", line=line, field="run")
    y = reached_strokes(meas, robot)
    poses = []
    for motion, k, j, rows in pose_groups(meas):
        name, angles = _angles(meas, motion)
        poses.append(PoseRepeatability(motion, k, j, tuple(meas.lines[i] for i in rows), meas.stroke_mm[rows[0]].copy(),
                                       y[rows], (iso9283(y[rows, 0]), iso9283(y[rows, 1])), name,
                                       iso9283(angles[rows])))
    return Repeatability(meas.run_names or tuple(str(r) for r in range(meas.run_count())), tuple(poses),
                         summarise(tuple(poses)))


def _row(motion: str, quantity: str, unit: str, poses: list[PoseRepeatability], rp: np.ndarray,
         ap: np.ndarray | None) -> SummaryRow:
    worst = int(np.argmax(rp))          # the first pose in file order on a tie
    row = SummaryRow(motion, quantity, unit, len(poses), float(rp.mean()), float(rp[worst]), poses[worst].lines[0])
    if ap is None:
        return row
    w = int(np.argmax(ap))
    return replace(row, ap_mean=float(ap.mean()), ap_max=float(ap[w]), ap_line=poses[w].lines[0])


def summarise(poses: tuple[PoseRepeatability, ...]) -> tuple[SummaryRow, ...]:
    """Per motion (DO, PL, IN, EV, MIX, ADAB order): l1, l2 (RP and AP) and the angle (RP); then each leg over all."""
    out = []
    for motion in ROW_MOTIONS:
        mine = [p for p in poses if p.motion == motion]
        if not mine:
            continue
        for b, leg in enumerate(BRANCHES):
            out.append(_row(motion, leg, "mm", mine, np.array([p.rp_mm[b] for p in mine]),
                            np.array([p.ap_mm[b] for p in mine])))
        out.append(_row(motion, mine[0].angle_name, "deg", mine, np.array([p.angle.rp for p in mine]), None))
    for b, leg in enumerate(BRANCHES):
        every = list(poses)
        out.append(_row("all", leg, "mm", every, np.array([p.rp_mm[b] for p in every]),
                        np.array([p.ap_mm[b] for p in every])))
    return tuple(out)


def repeatability_text(rep: Repeatability) -> str:
    """The table `validate` prints for a file of several runs."""
    lines = [f"repeatability (ISO 9283) over {len(rep.runs)} runs, {len(rep.poses)} poses (a pose: one commanded "
             "step, attained once per run):",
             "y = stroke of the measured pose (IK - l0) per run; RP = l_bar + 3 S_l of the distances to the "
             "barycentre of the y; AP = |barycentre - command|; line = first row of the worst pose",
             f"{'motion':<6} {'quantity':<22} {'poses':>5}  {'AP mean':>8}  {'AP max':>8}  {'line':>5}  "
             f"{'RP mean':>8}  {'RP max':>8}  {'line':>5}"]
    for r in rep.summary:
        ap = (f"{r.ap_mean:>8.4f}  {r.ap_max:>8.4f}  {r.ap_line:>5}" if r.ap_mean is not None
              else f"{'-':>8}  {'-':>8}  {'-':>5}")
        lines.append(f"{r.motion:<6} {r.quantity + ' (' + r.unit + ')':<22} {r.poses:>5}  {ap}  {r.rp_mean:>8.4f}  "
                     f"{r.rp_max:>8.4f}  {r.rp_line:>5}")
    return "\n".join(lines)
