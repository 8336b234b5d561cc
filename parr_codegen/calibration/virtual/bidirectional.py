"""The bidirectional simulated experiment (`simulate --protocol bidirectional`): passes out and back, and MIX loops.

Why: the paper measures each motion only moving away from neutral, which cannot tell a direction-aware model
anything about the way back. Here each DO/PL/IN/EV pass steps out exactly as the paper protocol does (the leading
actuator 1.875 mm per step, the other to the nominal stroke of the same nominal pose, whole pulses) and then back
through the same commands to the first step; the move to home is not recorded, and the robot homes again before the
next pass. MIX passes follow a closed loop through alpha, beta and gamma (MIX_LOOP), once each way round,
starting with steps shorter than the lost motion (MIX_LEAD_IN) so that the home state shows in the data. Every pass
starts right after homing (from below), and the truth is the take-up actuator of truth.py, driven along the whole
pass's command sequence, so each row's rod stroke depends on where the motor came from.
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
from parr_codegen.calibration.virtual.truth import TakeUpActuator, take_up_actuators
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
CSV_HEADER = "motion,pass,alpha_deg,beta_deg,gamma_deg,l1_stroke_mm,l2_stroke_mm"
#: the header of a file of several runs (`simulate --repeats`): pass labels restart at 1 in each run
CSV_HEADER_RUNS = "motion,run,pass,alpha_deg,beta_deg,gamma_deg,l1_stroke_mm,l2_stroke_mm"

Row = tuple[str, int, float, float, float, float, float]


def truth(sim: SimulatedRobot) -> tuple[TakeUpActuator, TakeUpActuator]:
    return take_up_actuators(sim.actuators, sim.seed, sim.home_from)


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
               cmds: list[tuple[float, float]], gammas: np.ndarray, rng: np.random.Generator) -> list[Row]:
    u = np.array(cmds, dtype=float)
    home = home_length(sim.true)
    lengths = home + np.stack([units[i].reached(u[:, i]) for i in (0, 1)], axis=1)
    lengths += rng.normal(0.0, sim.noise_mm, lengths.shape)
    rows: list[Row] = []
    guess = (0.0, 0.0)
    for k in range(len(cmds)):
        gamma = round(float(gammas[k]), ANGLE_DECIMALS) + 0.0
        guess = _settle_step(sim, lengths[k], guess, gamma, f"{motion} pass {label}, step {k + 1}")
        alpha, beta = (round(a, ANGLE_DECIMALS) + 0.0 for a in guess)
        if motion != "MIX":
            alpha, beta = _signed(alpha, motion, "alpha"), _signed(beta, motion, "beta")
        rows.append((motion, label, alpha, beta, gamma, float(u[k, 0]), float(u[k, 1])))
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
    """Rows of the bidirectional experiment in recording order: each motion's passes, then the MIX passes. `units`:
    other actuators as the truth (tests), instead of the simulated robot's own (truth())."""
    rng = np.random.default_rng([sim.seed, 3, run])
    units = truth(sim) if units is None else units
    rows: list[Row] = []
    label = 0
    for motion in MOTIONS:
        cmds = out_and_back(sim, motion)
        for _ in range(passes):
            label += 1
            rows += _pass_rows(sim, units, motion, label, cmds, np.zeros(len(cmds)), rng)
    for p in range(passes):
        label += 1
        poses = mix_poses(reverse=p % 2 == 1)
        rows += _pass_rows(sim, units, "MIX", label, mix_commands(sim, poses), poses[:, 2], rng)
    return rows


def measure_bidirectional_runs(sim: SimulatedRobot, passes: int = DEFAULT_PASSES, run: int = 0,
                               repeats: int = 1) -> tuple[list[Row], list[int]]:
    """repeated() runs of measure_bidirectional() (pass labels from 1 in each run)."""
    return repeated(lambda r: measure_bidirectional(sim, passes, r), run, repeats)


def to_csv_bidirectional(sim: SimulatedRobot, rows: list[Row], passes: int, run: int = 0,
                         row_runs: list[int] | None = None) -> str:
    """The measurement-file text with a pass column and the injected truth in comment lines (deterministic);
    with row_runs (the run number of each row: `simulate --repeats`) also a `run` column after `motion`."""
    t, n = sim.true, sim.nominal
    units = truth(sim)
    home = "" if sim.home_from == "below" else f" --home {sim.home_from}"
    repeats, count = repeats_note(row_runs)
    lines = [f"# simulated by parr-codegen simulate --protocol bidirectional --seed {sim.seed} --run {run}{repeats}"
             f"{home} (noise {sim.noise_mm:g} mm, {passes} passes out and back per motion, {passes} MIX passes"
             f"{count})",
             "# true geometry (mm): " + "; ".join(f"{k} = ({', '.join(f'{x:.4f}' for x in v)})" for k, v in
                                                    (("B1", t.B[0]), ("B2", t.B[1]), ("A1", t.A[0]), ("A2", t.A[1]))),
             f"# nominal geometry from {n.source_name}",
             f"# actuators (homed from {sim.home_from}): "
             + "; ".join(f"l{i + 1}: {a.describe()}" for i, a in enumerate(units)),
             CSV_HEADER_RUNS if row_runs is not None else CSV_HEADER]
    for k, (motion, label, alpha, beta, gamma, l1, l2) in enumerate(rows):
        run_cell = f"{row_runs[k]}," if row_runs is not None else ""
        lines.append(f"{motion},{run_cell}{label},{alpha:.{ANGLE_DECIMALS}f},{beta:.{ANGLE_DECIMALS}f},"
                     f"{gamma:.{ANGLE_DECIMALS}f},{l1:.6f},{l2:.6f}")
    return "\n".join(lines) + "\n"
