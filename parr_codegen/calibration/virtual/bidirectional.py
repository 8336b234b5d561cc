"""The bidirectional simulated experiment (`simulate --protocol bidirectional`): passes out and back, and MIX loops.

Why: the paper measures each motion only moving away from neutral, which cannot tell a direction-aware model
anything about the way back. Here each DO/PL/IN/EV pass steps out exactly as the paper protocol does (the leading
actuator 1.875 mm per step, the other to the nominal stroke of the same nominal pose, whole pulses) and then back
through the same commands to the first step; the move to home is not recorded, and the robot homes again before the
next pass. MIX passes follow a closed loop through alpha, beta and gamma (MIX_LOOP), once each way round,
starting with steps shorter than the lost motion (MIX_LEAD_IN) so that the home state shows in the data. Every pass
starts right after homing (from below), and the truth is the take-up actuator of truth.py, driven along the whole
pass's command sequence, so each row's rod stroke depends on where the motor came from.

The servo (servo_truth.py) commands gamma wherever gamma moves: in the MIX passes (commanded to the loop's gamma)
and in the ADAB passes, gamma alone out and back (adab_commands: 0 -> +ADAB_AMPLITUDE_DEG -> -ADAB_AMPLITUDE_DEG ->
0, or the other way round in every second pass, in ADAB_STEP_DEG steps after a lead-in of ADAB_LEAD_IN after homing
and after each reversal, so that the gear's take-up shows), the legs commanded, in whole pulses, to the nominal
strokes of the nominal pose (0, 0, gamma). The platform settles at the gamma the servo reaches; gamma is measured
with GAMMA_NOISE_DEG of noise (its own random stream) and recorded with the servo command (`servo_deg`). In the
single-axis passes the servo stays homed (gamma = 0 by definition: servo_truth.py) and `servo_deg` is left empty.
"""

from __future__ import annotations

import numpy as np

from parr_codegen.calibration.virtual.simulate import (
    ANGLE_DECIMALS,
    SimulatedRobot,
    SimulationError,
    _signed,
    commands,
    repeated,
    repeats_note,
    settle,
)
from parr_codegen.calibration.virtual.servo_truth import SERVO_STREAM, ServoGear, servo_gear
from parr_codegen.calibration.virtual.truth import TakeUpActuator, take_up_actuators
from parr_codegen.calibration.measurements import ADAB
from parr_codegen.inputs.calibration import MOTIONS
from parr_codegen.kinematics.reference import home_length, ik_lengths

DEFAULT_NOISE_MM = 0.03
DEFAULT_PASSES = 2
#: poses per MIX pass along the loop (home excluded at both ends)
MIX_POINTS = 36
#: fractions of the loop's first step recorded before it, right after homing: moves shorter than the lost motion,
#: which is what makes the home state identifiable (a first move across the whole slack erases it)
MIX_LEAD_IN = (0.03, 0.1, 0.3)
#: amplitudes (deg) of the calibration loop alpha = A sin(phi), beta = B sin(2 phi), gamma = C sin(phi); the
#: combined exercise path of cycles.py is a different loop, so the evaluation does not replay the training data
MIX_LOOP = (12.0, 10.0, 6.0)
#: the ADAB passes: gamma out to +-ADAB_AMPLITUDE_DEG and back (deg), covering the AD/AB exercise's +-20 deg
#: (cycles.py) with room for the gear's lost motion and gain error; ADAB_STEP_DEG apart, after ADAB_LEAD_IN (deg
#: from homing and from each reversal: shorter than the lost motion first, then across it, so that the home state
#: and the take-up's shape show in the data)
ADAB_AMPLITUDE_DEG = 24.0
ADAB_STEP_DEG = 2.0
ADAB_LEAD_IN = (0.05, 0.1, 0.2, 0.4, 0.8)
#: the std of the measured gamma (deg): the platform's repeatability about Z as its encoder (0.001 deg) reads it
GAMMA_NOISE_DEG = 0.005
CSV_HEADER = "motion,pass,alpha_deg,beta_deg,gamma_deg,servo_deg,l1_stroke_mm,l2_stroke_mm"
#: the header of a file of several runs (`simulate --repeats`): pass labels restart at 1 in each run
CSV_HEADER_RUNS = "motion,run,pass,alpha_deg,beta_deg,gamma_deg,servo_deg,l1_stroke_mm,l2_stroke_mm"

#: motion, pass label, alpha, beta, gamma (measured), l1, l2 strokes, servo command (None: the servo took no part)
Row = tuple[str, int, float, float, float, float, float, float | None]


def truth(sim: SimulatedRobot) -> tuple[TakeUpActuator, TakeUpActuator]:
    return take_up_actuators(sim.actuators, sim.seed, sim.home_from)


def servo_truth(sim: SimulatedRobot) -> ServoGear:
    """The simulated robot's servo, homed as its actuators are."""
    return servo_gear(sim.seed, sim.home_from)


def adab_commands(first_sign: int) -> np.ndarray:
    """The servo commands (deg) of one ADAB pass: out to first_sign * amplitude, over to the other side, back to 0
    (module docstring), rounded to the encoder's ANGLE_DECIMALS."""
    corners = (0.0, first_sign * ADAB_AMPLITUDE_DEG, -first_sign * ADAB_AMPLITUDE_DEG, 0.0)
    out: list[float] = []
    for a, b in zip(corners, corners[1:]):
        d = 1.0 if b > a else -1.0
        steps = np.arange(ADAB_STEP_DEG, abs(b - a) + 1e-9, ADAB_STEP_DEG)
        out += [a + d * x for x in np.r_[ADAB_LEAD_IN, steps]]
    return np.round(np.array(out), ANGLE_DECIMALS) + 0.0


def out_and_back(sim: SimulatedRobot, motion: str) -> list[tuple[float, float]]:
    """The paper protocol's steps out, then the same commands back to the first step."""
    out = commands(sim, motion)
    return out + out[-2::-1]


def mix_poses(reverse: bool) -> np.ndarray:
    """Nominal poses (deg, one row each) of one MIX pass along MIX_LOOP, lead-in steps first."""
    phi = 2 * np.pi * np.r_[MIX_LEAD_IN, np.arange(1, MIX_POINTS + 1)] / (MIX_POINTS + 1)
    if reverse:
        phi = -phi
    a, b, c = MIX_LOOP
    return np.stack([a * np.sin(phi), b * np.sin(2 * phi), c * np.sin(phi)], axis=1)


def mix_commands(sim: SimulatedRobot, poses: np.ndarray) -> list[tuple[float, float]]:
    """Nominal strokes of the nominal poses, in whole pulses."""
    ppm = sim.nominal.actuator.pulses_per_mm
    strokes = ik_lengths(sim.nominal, poses[:, 0], poses[:, 1], poses[:, 2]) - home_length(sim.nominal)
    return [(round(float(s[0]) * ppm) / ppm, round(float(s[1]) * ppm) / ppm) for s in strokes]


def _pass_rows(sim: SimulatedRobot, units: tuple[TakeUpActuator, TakeUpActuator], motion: str, label: int,
               cmds: list[tuple[float, float]], rng: np.random.Generator,
               servo: tuple[ServoGear, np.ndarray, np.random.Generator] | None = None) -> list[Row]:
    """The rows of one pass. `servo`: the servo, its commands along the pass and the gamma noise's stream, when it
    takes part (the platform settles at the gamma it reaches, measured with GAMMA_NOISE_DEG); otherwise gamma = 0."""
    u = np.array(cmds, dtype=float)
    home = home_length(sim.true)
    lengths = home + np.stack([units[i].reached(u[:, i]) for i in (0, 1)], axis=1)
    lengths += rng.normal(0.0, sim.noise_mm, lengths.shape)
    reached, measured = np.zeros(len(cmds)), np.zeros(len(cmds))
    if servo is not None:
        gear, servo_cmds, servo_rng = servo
        reached = gear.reached(servo_cmds)
        measured = reached + servo_rng.normal(0.0, GAMMA_NOISE_DEG, reached.shape)
    rows: list[Row] = []
    guess = (0.0, 0.0)
    for k in range(len(cmds)):
        gamma = round(float(measured[k]), ANGLE_DECIMALS) + 0.0
        guess = _settle_step(sim, lengths[k], guess, float(reached[k]), f"{motion} pass {label}, step {k + 1}")
        alpha, beta = (round(a, ANGLE_DECIMALS) + 0.0 for a in guess)
        if motion in MOTIONS:
            alpha, beta = _signed(alpha, motion, "alpha"), _signed(beta, motion, "beta")
        command = float(servo[1][k]) if servo is not None else None
        rows.append((motion, label, alpha, beta, gamma, float(u[k, 0]), float(u[k, 1]), command))
    return rows


def _settle_step(sim: SimulatedRobot, lengths: np.ndarray, guess: tuple[float, float], gamma: float,
                 where: str) -> tuple[float, float]:
    """settle() at the pass's gamma; a failure names the step and the noise."""
    try:
        return settle(sim.true, lengths, guess, gamma)
    except SimulationError as exc:
        raise SimulationError(f"seed {sim.seed}, {where}: {exc} (with --noise-mm {sim.noise_mm:g}: lower the "
                              "noise)") from exc


def measure_bidirectional(sim: SimulatedRobot, passes: int = DEFAULT_PASSES, run: int = 0,
                          units: tuple[TakeUpActuator, TakeUpActuator] | None = None) -> list[Row]:
    """Rows of the bidirectional experiment in recording order: each motion's passes, then the MIX passes, then
    the ADAB passes (module docstring). `units`: other actuators as the truth (tests), instead of the simulated
    robot's own (truth())."""
    rng = np.random.default_rng([sim.seed, 3, run])
    servo_rng = np.random.default_rng([sim.seed, SERVO_STREAM, run])
    units = truth(sim) if units is None else units
    gear = servo_truth(sim)
    rows: list[Row] = []
    label = 0
    for motion in MOTIONS:
        cmds = out_and_back(sim, motion)
        for _ in range(passes):
            label += 1
            rows += _pass_rows(sim, units, motion, label, cmds, rng)
    for p in range(passes):
        label += 1
        poses = mix_poses(reverse=p % 2 == 1)
        servo_cmds = np.round(poses[:, 2], ANGLE_DECIMALS) + 0.0
        rows += _pass_rows(sim, units, "MIX", label, mix_commands(sim, poses), rng, (gear, servo_cmds, servo_rng))
    for p in range(passes):
        label += 1
        servo_cmds = adab_commands(-1 if p % 2 else 1)
        poses = np.stack([np.zeros_like(servo_cmds), np.zeros_like(servo_cmds), servo_cmds], axis=1)
        rows += _pass_rows(sim, units, ADAB, label, mix_commands(sim, poses), rng, (gear, servo_cmds, servo_rng))
    return rows


def measure_bidirectional_runs(sim: SimulatedRobot, passes: int = DEFAULT_PASSES, run: int = 0,
                               repeats: int = 1) -> tuple[list[Row], list[int]]:
    """repeated() runs of measure_bidirectional() (pass labels from 1 in each run)."""
    return repeated(lambda r: measure_bidirectional(sim, passes, r), run, repeats)


def csv_row(row: Row, run_cell: str = "") -> str:
    """One row of the measurement file (CSV_HEADER's columns; run_cell "K," for CSV_HEADER_RUNS)."""
    motion, label, alpha, beta, gamma, l1, l2, servo = row
    servo_cell = "" if servo is None else f"{servo:.{ANGLE_DECIMALS}f}"
    return (f"{motion},{run_cell}{label},{alpha:.{ANGLE_DECIMALS}f},{beta:.{ANGLE_DECIMALS}f},"
            f"{gamma:.{ANGLE_DECIMALS}f},{servo_cell},{l1:.6f},{l2:.6f}")


def to_csv_bidirectional(sim: SimulatedRobot, rows: list[Row], passes: int, run: int = 0,
                         row_runs: list[int] | None = None) -> str:
    """The measurement-file text with a pass column and the injected truth in comment lines (deterministic);
    with row_runs (the run number of each row: `simulate --repeats`) also a `run` column after `motion`."""
    t, n = sim.true, sim.nominal
    units = truth(sim)
    gear = servo_truth(sim)
    home = "" if sim.home_from == "below" else f" --home {sim.home_from}"
    repeats, count = repeats_note(row_runs)
    lines = [f"# simulated by parr-codegen simulate --protocol bidirectional --seed {sim.seed} --run {run}{repeats}"
             f"{home} (noise {sim.noise_mm:g} mm, {passes} passes out and back per motion, {passes} MIX passes, "
             f"{passes} ADAB passes{count})",
             "# true geometry (mm): " + "; ".join(f"{k} = ({', '.join(f'{x:.4f}' for x in v)})" for k, v in
                                                    (("B1", t.B[0]), ("B2", t.B[1]), ("A1", t.A[0]), ("A2", t.A[1]))),
             f"# nominal geometry from {n.source_name}",
             f"# actuators (homed from {sim.home_from}): "
             + "; ".join(f"l{i + 1}: {a.describe()}" for i, a in enumerate(units)),
             f"# servo (homed from {sim.home_from}): {gear.describe()}; gamma measured with noise "
             f"{GAMMA_NOISE_DEG:g} deg; servo_deg empty where the servo stayed homed",
             CSV_HEADER_RUNS if row_runs is not None else CSV_HEADER]
    for k, row in enumerate(rows):
        lines.append(csv_row(row, f"{row_runs[k]}," if row_runs is not None else ""))
    return "\n".join(lines) + "\n"
