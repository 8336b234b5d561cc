"""The acceptance figure on the GENERATED C: simulate a bidirectional experiment, calibrate the actuator model,
generate the firmware, run parr_ik_track on the host along the exercise cycles, and drive the SIMULATED rods (the
simulator's take-up truth, not the fitted model) with its commands.

Done when, at every 1 ms tick of the isokinetic DO/PL cycle (+-14 deg at 10 deg/s), the IN/EV cycle and a combined
alpha/beta/gamma path: |rod - needed| <= 0.25 mm, RMS <= 0.05 mm, and at least 4x better than the paper model's
firmware (parr_ik_track of the paper-model calibration of the same file). And the servo: its commands (*servo)
drive the SIMULATED gear along an AD/AB cycle (+-20 deg at 10 deg/s) to within 0.02 deg of gamma at every tick.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from track_helpers import build_track_host

from typer.testing import CliRunner

from parr_codegen.calibration.virtual.bidirectional import servo_truth, truth
from parr_codegen.calibration.virtual.cycles import (
    PATHS,
    commanded_strokes,
    exercise_paths,
    needed_strokes,
    servo_path,
)
from parr_codegen.calibration.virtual.simulate import make_robot
from parr_codegen.cli import app
from parr_codegen.codegen.generate import design, generate
from parr_codegen.codegen.track import lower_track
from parr_codegen.api import Status
from parr_codegen.fixedpoint.model import run_track
from parr_codegen.inputs.calibration import BRANCHES, load_calibration
from parr_codegen.inputs.robot import load_robot

SEED, NOISE_MM = 0, 0.03
MAX_MM, RMS_MM, BETTER = 0.25, 0.05, 4.0
SERVO_MAX_DEG = 0.02


def _cli(*args: str | Path) -> None:
    result = CliRunner().invoke(app, [str(a) for a in args])
    assert result.exit_code == 0, result.output


@pytest.fixture(scope="module")
def experiment(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with run.csv (the simulated bidirectional experiment) and its actuator.toml and paper.toml."""
    d = tmp_path_factory.mktemp("e2e")
    _cli("simulate", "--protocol", "bidirectional", "--seed", SEED, "--noise-mm", NOISE_MM, "-o", d / "run.csv")
    for model in ("actuator", "paper"):
        _cli("calibrate", d / "run.csv", "--model", model, "-o", d / f"{model}.toml")
    return d


@pytest.fixture(scope="module")
def firmware(experiment: Path) -> dict[str, tuple]:
    """model -> (calibration, track design, host build) for the actuator and the paper fit of one experiment."""
    d = experiment
    robot = load_robot()
    out = {}
    for model in ("actuator", "paper"):
        cal = load_calibration(d / f"{model}.toml")
        assert cal.model == model
        gen = d / f"gen_{model}"
        gen.mkdir()
        low = design(robot, cal)
        for name, text in generate(robot, cal, lowered=low).items():
            (gen / name).write_text(text)
        track = lower_track(cal, low)
        out[model] = (cal, track, low, build_track_host(gen, gen, track.state_words))
    return out


def _rod_errors(firmware: dict[str, tuple], model: str) -> dict[tuple[str, str], np.ndarray]:
    """(path, leg) -> reached - needed (mm) at every tick, the C's commands driving the simulated actuators."""
    sim = make_robot(load_robot(), SEED, NOISE_MM)
    units = truth(sim)
    cal, track, low, host = firmware[model]
    out = {}
    for path in exercise_paths():
        q = np.round(path.poses * 2**low.angle_frac).astype(np.int64)
        args = [q[:, 0], q[:, 1], q[:, 2]]
        status, lens, _ = host.run(args)          # one sequence from parr_track_init, as the firmware runs it
        assert not np.any(status == Status.OUT_OF_RANGE)
        m_status, m_lens, _ = run_track(track, low, args)
        assert np.array_equal(status, m_status) and np.array_equal(lens, m_lens), "C and model differ"
        stroke = (lens[:, :2] - low.l0_q) * 2.0**-low.length_frac
        need = needed_strokes(sim.true, path)
        for i, leg in enumerate(BRANCHES):
            out[(path.name, leg)] = units[i].reached(stroke[:, i]) - need[:, i]
    return out


@pytest.fixture(scope="module")
def errors(firmware: dict[str, tuple]) -> dict[str, dict[tuple[str, str], np.ndarray]]:
    return {model: _rod_errors(firmware, model) for model in ("actuator", "paper")}


def test_the_generated_actuator_firmware_brings_the_rods_within_025_mm_every_tick(errors) -> None:
    lines = []
    for path in PATHS:
        for leg in BRANCHES:
            act, paper = errors["actuator"][(path, leg)], errors["paper"][(path, leg)]
            rms, rms_p = float(np.sqrt(np.mean(act**2))), float(np.sqrt(np.mean(paper**2)))
            lines.append(f"{path:<9} {leg}: actuator max {np.abs(act).max():.4f} rms {rms:.4f} mm | paper max "
                         f"{np.abs(paper).max():.4f} rms {rms_p:.4f} mm | {rms_p / rms:.1f}x, {act.size} ticks")
            assert np.abs(act).max() <= MAX_MM and rms <= RMS_MM, lines[-1]
    print("\n".join(lines))


def test_the_actuator_firmware_is_at_least_4x_better_than_the_paper_firmware(errors) -> None:
    for path in PATHS:
        for leg in BRANCHES:
            act, paper = errors["actuator"][(path, leg)], errors["paper"][(path, leg)]
            assert np.sqrt(np.mean(paper**2)) >= BETTER * np.sqrt(np.mean(act**2)), (path, leg)
            assert np.abs(paper).max() >= BETTER * np.abs(act).max(), (path, leg)


def test_the_c_commands_equal_the_float_model_within_the_bound(firmware) -> None:
    """The firmware commands what ActuatorHysteresis.commands does (the calibration's float reference)."""
    cal, track, low, host = firmware["actuator"]
    robot = load_robot()
    for path in exercise_paths():
        q = np.round(path.poses * 2**low.angle_frac).astype(np.int64)
        _, lens, _ = host.run([q[:, 0], q[:, 1], q[:, 2]])
        stroke = (lens[:, :2] - low.l0_q) * 2.0**-low.length_frac
        quantised = type(path)(path.name, q * 2.0**-low.angle_frac, path.single_axis)
        ref = commanded_strokes(cal, robot, quantised, "actuator")
        # l0 is rounded in the C's stroke: one LSB more than the bound of whole lengths
        assert np.abs(stroke - ref).max() * 1e6 <= track.bound_nm + 1, path.name


def test_generate_refuses_take_up_smoothing_naming_file_line_and_field(experiment: Path, tmp_path: Path) -> None:
    text = (experiment / "actuator.toml").read_text()
    lines = text.splitlines()
    k = [i for i, line in enumerate(lines) if line.startswith("take_up_smoothing_mm =")][1]   # l2's
    lines[k] = "take_up_smoothing_mm = 0.2"
    bad = tmp_path / "smooth.toml"
    bad.write_text("\n".join(lines) + "\n")
    out = tmp_path / "gen"
    result = CliRunner().invoke(app, ["generate", "--calibration", str(bad), "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert f"smooth.toml:{k + 1}: field 'actuator[2].take_up_smoothing_mm'" in result.output, result.output
    assert "not supported by parr_ik_track" in result.output
    assert not out.exists()


def test_the_generated_servo_commands_bring_gamma_within_002_deg_every_tick(firmware) -> None:
    """*servo of the generated C along the AD/AB cycle (one sequence from parr_track_init), bit-exact with the
    model, drives the simulator's gear (not the fitted model) to within SERVO_MAX_DEG of the set-point; the
    uncalibrated servo (commanded gamma itself, as the paper-model firmware does) is far off."""
    cal, track, low, host = firmware["actuator"]
    assert cal.servo is not None and track.servo is not None
    gear = servo_truth(make_robot(load_robot(), SEED, NOISE_MM))
    path = servo_path()
    q = np.round(path.poses * 2**low.angle_frac).astype(np.int64)
    args = [q[:, 0], q[:, 1], q[:, 2]]
    status, out, _ = host.run(args)
    assert np.all((status == Status.OK) | (status == Status.OUTSIDE_CALIBRATION))
    m_status, m_out, _ = run_track(track, low, args)
    assert np.array_equal(status, m_status) and np.array_equal(out, m_out), "C and model differ"
    wanted = q[:, 2] * 2.0**-low.angle_frac
    err = gear.reached(out[:, 2] * 2.0**-low.angle_frac) - wanted
    plain = gear.reached(wanted) - wanted
    print(f"servo along the AD/AB cycle: max |gamma - set-point| {np.abs(err).max():.4f} deg with the generated "
          f"C's commands, {np.abs(plain).max():.4f} deg uncalibrated, {err.size} ticks")
    assert np.abs(err).max() <= SERVO_MAX_DEG
    assert np.abs(plain).max() > 10 * SERVO_MAX_DEG
    _, _, _, paper_host = firmware["paper"]
    _, paper_out, _ = paper_host.run(args)
    assert np.array_equal(paper_out[:, 2], q[:, 2])      # no servo model: *servo = gamma
