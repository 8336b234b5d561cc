"""A seeded synthetic PARR: realistic calibration measurements, since the paper's raw data are unpublished.

The simulated robot differs from the nominal one the way a real one does:
- machining/assembly errors: every coordinate of A_i and B_i off by up to a few tenths of a millimetre;
- actuators (two CAHB-10 of one batch, so alike but not equal): a homing offset, a gain error and a quadratic
  bow of the stroke, and a backlash that depends on the direction of motion (extending, the rod lags by half the
  dead band; retracting, by the other half) - which is why the DO and PL pieces disagree at neutral;
- Gaussian noise on each reached actuator length (repeatability), seen as noise of the measured angle.

The experiment follows the paper: from home, the leading actuator is commanded 1.875 mm (100 pulses) per step
through each motion; the other actuator is commanded, in whole pulses, to the nominal stroke of the same nominal
pose. The platform settles where the true geometry puts it for the reached lengths (a 2x2 Newton solve for
alpha and beta, gamma = 0), and the encoders report that pose to 0.001 deg.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, TypeVar

import numpy as np

from parr_codegen.errors import ParrError
from parr_codegen.inputs.calibration import MOTION_AXIS, MOTION_SIGN, MOTIONS, Calibration
from parr_codegen.inputs.robot import Robot
from parr_codegen.kinematics.reference import home_length, ik_lengths

T = TypeVar("T", float, np.ndarray)
R = TypeVar("R")

#: the farthest nominal angle a motion is stepped to (deg), like Table 8's 14.5 deg; see stop_deg()
STOP_DEG_MAX = 15.0
#: the share of the robot's MAW (on the motion's side) a motion may use: the true robot (machining errors, actuator
#: gain up to 5 %, backlash, noise) reaches further than the nominal angle, and its pose must stay inside the MAW
STOP_MAW_FRACTION = 0.8
#: the actuator stepped 1.875 mm at a time: the one that moves most in that motion (index into l1, l2)
LEADER = {"DO": 0, "PL": 0, "IN": 1, "EV": 0}
ANGLE_DECIMALS = 3
DEFAULT_NOISE_MM = 0.16
DEFAULT_PASSES = 3
#: the largest --noise-mm accepted: five times criterion (12)'s Std <= 0.2 mm, room to stress the selection; beyond
#: it a step of 1.875 mm drowns in the noise and the run is no calibration experiment any more
MAX_NOISE_MM = 1.0
#: the most --passes accepted: a run takes about 50 ms per pass (100 passes: 5 s); the paper recorded 3
MAX_PASSES = 100
#: the most --repeats accepted: each repetition is a whole run of the protocol (the paper protocol: about 0.2 s)
MAX_REPEATS = 20
#: Newton steps allowed to settle the platform, and the step size (deg) that counts as converged
SETTLE_ITERATIONS = 30
SETTLE_TOLERANCE_DEG = 1e-12
#: Newton steps allowed to find the nominal angle of a stroke (a smooth monotone map: 5-6 steps suffice)
NOMINAL_ITERATIONS = 50


class SimulationError(ParrError):
    """The simulated platform cannot settle inside the MAW (too much noise, or an unreachable command)."""


def stop_deg(robot: Robot, motion: str) -> float:
    """The nominal angle a motion is stepped towards: STOP_DEG_MAX, or less inside a smaller MAW (sign = motion's)."""
    lo, hi = robot.limit(MOTION_AXIS[motion])
    room = hi if MOTION_SIGN[motion] > 0 else -lo
    return MOTION_SIGN[motion] * min(STOP_DEG_MAX, STOP_MAW_FRACTION * room)


def single_axis_pose(motion: str, theta: T) -> tuple[T, T]:
    """(alpha, beta) of a pose of one motion: theta on its axis (alpha in DO/PL, beta in IN/EV), 0 on the other."""
    zero: Any = np.zeros_like(theta) if isinstance(theta, np.ndarray) else 0.0
    return (theta, zero) if MOTION_AXIS[motion] == "alpha" else (zero, theta)


@dataclass(frozen=True)
class ActuatorModel:
    """Reached length change for a commanded stroke c (mm) moving in direction d (+1 extend, -1 retract)."""

    homing_mm: float
    gain: float
    bow_mm: float          # extra length at |c| = 50 mm, growing with c^2
    backlash_mm: float     # total dead band

    def reached(self, c: np.ndarray | float, d: int) -> np.ndarray:
        c = np.asarray(c, float)
        return self.homing_mm + c * (1 + self.gain) + self.bow_mm * (c / 50.0) ** 2 - d * self.backlash_mm / 2

    def command_for(self, change: np.ndarray, d: int) -> np.ndarray:
        """The stroke to command for a wanted length change: the root of reached(c) = change near c = change."""
        a, b = self.bow_mm / 2500.0, 1 + self.gain
        y = np.asarray(change, float) - self.homing_mm + d * self.backlash_mm / 2
        return 2 * y / (b + np.sqrt(b * b + 4 * a * y))


@dataclass(frozen=True)
class SimulatedRobot:
    nominal: Robot
    true: Robot
    actuators: tuple[ActuatorModel, ActuatorModel]
    noise_mm: float
    seed: int
    #: how the bidirectional protocol's actuators home (truth.TakeUpActuator): "below" (extending) or "above"
    home_from: str = "below"

    def direction(self, motion: str, branch: int) -> int:
        """Whether a branch extends (+1) or retracts (-1) during a motion, from the nominal IK."""
        return 1 if _stroke(self.nominal, motion, stop_deg(self.nominal, motion))[branch] > 0 else -1

    def true_error(self, motion: str, branch: int, theta_deg: np.ndarray) -> np.ndarray:
        """The injected length error of a single-axis pose (what the firmware corrects): see true_error_at."""
        return self.true_error_at(motion, branch, *single_axis_pose(motion, np.asarray(theta_deg, float)))

    def true_error_at(self, motion: str, branch: int, alpha_deg: np.ndarray, beta_deg: np.ndarray) -> np.ndarray:
        """Stroke the true robot needs to reach the pose (moving in this motion's direction) minus the nominal one."""
        need = ik_lengths(self.true, alpha_deg, beta_deg)[..., branch] - home_length(self.true)[branch]
        nominal = ik_lengths(self.nominal, alpha_deg, beta_deg)[..., branch] - home_length(self.nominal)[branch]
        return self.actuators[branch].command_for(need, self.direction(motion, branch)) - nominal


def _perturb(robot: Robot, rng: np.random.Generator, mm: float) -> Robot:
    def jitter(v: tuple[float, float, float]) -> tuple[float, float, float]:
        d = rng.uniform(-mm, mm, 3)
        return (v[0] + float(d[0]), v[1] + float(d[1]), v[2] + float(d[2]))
    B = (jitter(robot.B[0]), jitter(robot.B[1]))
    A = (jitter(robot.A[0]), jitter(robot.A[1]))
    return replace(robot, B=B, A=A, name=robot.name + " (simulated true geometry)")


def _actuators(rng: np.random.Generator) -> tuple[ActuatorModel, ActuatorModel]:
    """One batch: shared gain/bow/backlash, each unit a little different."""
    gain = float(rng.choice([-1, 1]) * rng.uniform(0.035, 0.05))
    bow, backlash, homing = float(rng.uniform(-0.4, 0.4)), float(rng.uniform(0.6, 1.2)), float(rng.uniform(-0.3, 0.3))
    units = []
    for _ in range(2):
        units.append(ActuatorModel(homing + float(rng.uniform(-0.05, 0.05)), gain + float(rng.uniform(-0.002, 0.002)),
                                   bow + float(rng.uniform(-0.05, 0.05)), backlash + float(rng.uniform(-0.05, 0.05))))
    return units[0], units[1]


def make_robot(nominal: Robot, seed: int, noise_mm: float = DEFAULT_NOISE_MM, geometry_mm: float = 0.4,
               home_from: str = "below") -> SimulatedRobot:
    rng = np.random.default_rng(seed)
    true = _perturb(nominal, rng, geometry_mm)
    return SimulatedRobot(nominal, true, _actuators(rng), noise_mm, seed, home_from)


def _nominal_angle(robot: Robot, motion: str, branch: int, stroke: float) -> float:
    """The single-axis angle at which the nominal branch has this stroke (Newton: the map is smooth, monotone)."""
    theta = 0.0
    for _ in range(NOMINAL_ITERATIONS):
        f = float(_stroke(robot, motion, theta)[branch]) - stroke
        slope = float(_stroke(robot, motion, theta + 1e-6)[branch] - _stroke(robot, motion, theta - 1e-6)[branch]) / 2e-6
        step = f / slope if slope != 0 else float("nan")
        theta -= step
        if not np.isfinite(theta):
            raise SimulationError(f"{robot.source_name}: no nominal {motion} angle gives an l{branch + 1} stroke of "
                                  f"{stroke:g} mm (Newton reached a non-finite angle: the leg does not move with "
                                  "this motion)")
        if abs(step) < 1e-12:
            return theta
    raise SimulationError(f"{robot.source_name}: the nominal {motion} angle of an l{branch + 1} stroke of {stroke:g} mm "
                          f"did not converge in {NOMINAL_ITERATIONS} Newton steps")


def _stroke(robot: Robot, motion: str, theta: float) -> np.ndarray:
    """Nominal (l1, l2) strokes from home at the single-axis pose theta of a motion, mm."""
    return ik_lengths(robot, *single_axis_pose(motion, theta)) - home_length(robot)


def commands(sim: SimulatedRobot, motion: str) -> list[tuple[float, float]]:
    """The commanded (l1, l2) strokes of one pass, step by step, until the nominal pose passes stop_deg().

    At most stroke / step steps: the leading actuator cannot travel further, so the loop is bounded even for a
    robot whose nominal angle never reaches the stop; no step at all is an error naming the robot file's limits.
    """
    lead = LEADER[motion]
    robot = sim.nominal
    stop = stop_deg(robot, motion)
    d = sim.direction(motion, lead)
    step = robot.actuator.mm_per_step
    ppm = robot.actuator.pulses_per_mm
    out: list[tuple[float, float]] = []
    for k in range(1, int(robot.actuator.stroke_mm // step) + 1):
        c_lead = d * k * step
        theta = _nominal_angle(robot, motion, lead, c_lead)
        if abs(theta) > abs(stop):
            break
        c_other = round(float(_stroke(robot, motion, theta)[1 - lead]) * ppm) / ppm
        out.append((c_lead, c_other) if lead == 0 else (c_other, c_lead))
    if not out:
        axis = MOTION_AXIS[motion]
        raise robot.origin.error(f"limits_deg.{axis}", f"the MAW of {axis}, {list(robot.limit(axis))} deg, leaves "
                                 f"{motion} no room for one {step:g} mm actuator step within {stop:g} deg "
                                 f"({STOP_MAW_FRACTION:g} of the MAW on that side): nothing to simulate")
    return out


def settle(robot: Robot, lengths: np.ndarray, guess: tuple[float, float], gamma_deg: float = 0.0) -> tuple[float, float]:
    """(alpha, beta) in degrees at which the true branches have these lengths at this gamma (Newton, 2x2).

    Raises SimulationError when the solve does not converge or the pose it finds lies outside the robot's MAW:
    such lengths are not reachable, and a measurement file must not contain them.
    """
    x = np.array(guess, float)
    for _ in range(SETTLE_ITERATIONS):
        f = ik_lengths(robot, x[0], x[1], gamma_deg) - lengths
        J = np.empty((2, 2))
        for j in range(2):
            dx = np.zeros(2)
            dx[j] = 1e-6
            J[:, j] = (ik_lengths(robot, *(x + dx), gamma_deg) - ik_lengths(robot, *(x - dx), gamma_deg)) / 2e-6
        with np.errstate(all="ignore"):
            step = np.linalg.solve(J, f) if np.all(np.isfinite(J)) else np.full(2, np.nan)
        x = x - step
        if not np.all(np.isfinite(x)):
            raise SimulationError(f"the platform does not settle for leg lengths {_mm(lengths)} mm (Newton reached "
                                  "a non-finite pose: the lengths are not finite, or no pose has them)")
        if np.max(np.abs(step)) < SETTLE_TOLERANCE_DEG:
            return _inside_maw(robot, float(x[0]), float(x[1]), lengths)
    raise SimulationError(f"the platform does not settle for leg lengths {_mm(lengths)} mm (Newton did not converge "
                          f"in {SETTLE_ITERATIONS} steps)")


def _mm(lengths: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.4f}" for v in lengths) + ")"


def _inside_maw(robot: Robot, alpha: float, beta: float, lengths: np.ndarray) -> tuple[float, float]:
    for axis, value in (("alpha", alpha), ("beta", beta)):
        lo, hi = robot.limit(axis)
        if not lo <= value <= hi:
            raise SimulationError(f"leg lengths {_mm(lengths)} mm put the platform at {axis} = {value:.3f} deg, "
                                  f"outside the MAW [{lo:g}, {hi:g}] deg")
    return alpha, beta


def measure(sim: SimulatedRobot, passes: int = DEFAULT_PASSES, run: int = 0) -> list[tuple[str, float, float, float, float]]:
    """Rows (motion, alpha, beta, l1 stroke, l2 stroke) of the simulated experiment, in recording order.

    `run` numbers independent experiments on the same robot (fresh noise): run 0 to calibrate, run 1 to validate,
    as the paper validates (section 4) with measurements other than those it fitted.
    """
    rng = np.random.default_rng([sim.seed, 1, run])
    home = home_length(sim.true)
    rows = []
    for motion in MOTIONS:
        cmds = commands(sim, motion)
        dirs = (sim.direction(motion, 0), sim.direction(motion, 1))
        for p in range(passes):
            guess = (0.0, 0.0)
            for k, c in enumerate(cmds, 1):
                reached = np.array([home[i] + float(sim.actuators[i].reached(np.float64(c[i]), dirs[i])) for i in (0, 1)])
                reached += rng.normal(0.0, sim.noise_mm, 2)
                guess = _settle_step(sim, reached, guess, f"{motion} pass {p + 1}, step {k}")
                alpha, beta = (round(a, ANGLE_DECIMALS) + 0.0 for a in guess)
                # the encoder reads the pose; at a reading of exactly 0 the sign convention of the motion holds
                rows.append((motion, _signed(alpha, motion, "alpha"), _signed(beta, motion, "beta"), c[0], c[1]))
    return rows


def repeated(measure_one: Callable[[int], list[R]], run: int, repeats: int) -> tuple[list[R], list[int]]:
    """`repeats` independent runs run, run + 1, ... of one protocol (measure_one(run): the same commands, fresh
    noise each), one after the other, and the run number of each row."""
    rows: list[R] = []
    row_runs: list[int] = []
    for r in range(run, run + repeats):
        more = measure_one(r)
        rows += more
        row_runs += [r] * len(more)
    return rows, row_runs


def measure_runs(sim: SimulatedRobot, passes: int = DEFAULT_PASSES, run: int = 0,
                 repeats: int = 1) -> tuple[list[tuple[str, float, float, float, float]], list[int]]:
    """repeated() runs of measure()."""
    return repeated(lambda r: measure(sim, passes, r), run, repeats)


def _settle_step(sim: SimulatedRobot, reached: np.ndarray, guess: tuple[float, float], where: str) -> tuple[float, float]:
    """settle() for one recorded step; a failure names the step and the noise that caused it."""
    try:
        return settle(sim.true, reached, guess)
    except SimulationError as exc:
        hint = ("without noise: the injected machining and actuator errors alone carry the platform there"
                if sim.noise_mm == 0 else f"with --noise-mm {sim.noise_mm:g}: lower the noise")
        raise SimulationError(f"seed {sim.seed}, {where}: {exc} ({hint})") from exc


def _signed(value: float, motion: str, axis: str) -> float:
    """Clip a driving angle that noise pushed just across neutral back to 0 (a real encoder reads the sign)."""
    if MOTION_AXIS[motion] == axis and value * MOTION_SIGN[motion] < 0:
        return 0.0
    return value


def repeats_note(row_runs: list[int] | None) -> tuple[str, str]:
    """(' --repeats N', ', N runs') for the first comment line of a file of N > 1 runs, ('', '') otherwise."""
    n = len(dict.fromkeys(row_runs)) if row_runs is not None else 1
    return (f" --repeats {n}", f", {n} runs in a run column") if row_runs is not None else ("", "")


def to_csv(sim: SimulatedRobot, rows: list[tuple[str, float, float, float, float]], passes: int, run: int = 0,
           row_runs: list[int] | None = None) -> str:
    """The measurement-file text, with the injected parameters in comment lines (deterministic). With row_runs
    (the run number of each row: `simulate --repeats`), a `run` column after `motion`."""
    t, n = sim.true, sim.nominal
    repeats, count = repeats_note(row_runs)
    lines = [f"# simulated by parr-codegen simulate --seed {sim.seed} --run {run}{repeats} (noise {sim.noise_mm:g} mm, "
             f"{passes} passes per motion{count})",
             "# true geometry (mm): " + "; ".join(f"{k} = ({', '.join(f'{x:.4f}' for x in v)})" for k, v in
                                                    (("B1", t.B[0]), ("B2", t.B[1]), ("A1", t.A[0]), ("A2", t.A[1]))),
             f"# nominal geometry from {n.source_name}",
             "# actuators: " + "; ".join(f"l{i + 1}: homing {a.homing_mm:+.4f} mm, gain {a.gain:+.5f}, bow {a.bow_mm:+.4f} mm"
                                         f" at 50 mm, backlash {a.backlash_mm:.4f} mm" for i, a in enumerate(sim.actuators)),
             "motion,run,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm" if row_runs is not None else
             "motion,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm"]
    for k, (motion, alpha, beta, l1, l2) in enumerate(rows):
        label = f"{row_runs[k]}," if row_runs is not None else ""
        lines.append(f"{motion},{label}{alpha:.{ANGLE_DECIMALS}f},{beta:.{ANGLE_DECIMALS}f},{l1:.6f},{l2:.6f}")
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class Recovery:
    """How far a calibration's polynomial is from the injected error, over the polynomial's domain."""

    motion: str
    branch: str
    domain_deg: tuple[float, float]
    max_abs_mm: float
    rms_mm: float


def recovery(sim: SimulatedRobot, cal: Calibration, points: int = 401) -> tuple[Recovery, ...]:
    out = []
    for p in cal.polynomials:
        grid = np.linspace(*p.domain_deg, points)
        diff = p(grid) - sim.true_error(p.motion, int(p.branch[1]) - 1, grid)
        out.append(Recovery(p.motion, p.branch, p.domain_deg, float(np.abs(diff).max()), float(np.sqrt(np.mean(diff ** 2)))))
    return tuple(out)


def recovery_text(sim: SimulatedRobot, rows: tuple[Recovery, ...]) -> str:
    # no noise figure: the comparison is with the robot's truth, which the noise of a run does not change (and the
    # protocol's default noise printed here read as the noise of the run the calibration came from)
    lines = [f"recovery of the injected length error (seed {sim.seed}), over each domain:",
             "motion branch  domain (deg)          max |fit - injected| (mm)  rms (mm)"]
    for r in rows:
        dom = f"[{r.domain_deg[0]:.3f}, {r.domain_deg[1]:.3f}]"
        lines.append(f"{r.motion:<6} {r.branch:<6}  {dom:<20}  {r.max_abs_mm:>25.4f}  {r.rms_mm:>8.4f}")
    return "\n".join(lines) + "\n"
