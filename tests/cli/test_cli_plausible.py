"""Plausible calibrations only, from the command line: every command that reads a calibration refuses
the four hand-damaged ones alike (exit 2, file:line and key, nothing written), and `calibrate` refuses to write
an implausible one."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import DAMAGES, cli, edit_actuator_array, snapshot, variant_file

from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION
from parr_codegen.inputs.robot import DEFAULT_ROBOT

COMMANDS = ("generate", "check", "validate", "diff", "simulate --compare")


def command_line(command: str, bad: Path, measurements: Path, folder: Path) -> list[str | Path]:
    """The command with the damaged calibration and an output of its own (which must not appear)."""
    return {
        "generate": ["generate", "--calibration", bad, "--out", folder / "generated"],
        "check": ["check", "--calibration", bad, "--out", folder / "stale"],
        "validate": ["validate", measurements, "--calibration", bad, "--report", folder / "report"],
        "diff": ["diff", DEFAULT_CALIBRATION, bad],
        "simulate --compare": ["simulate", "--seed", "0", "--compare", bad, "-o", folder / "sim.csv"],
    }[command]


@pytest.mark.parametrize("damage", sorted(DAMAGES))
def test_every_command_refuses_a_damaged_calibration_alike(damage: str, bidirectional_calibration,
                                                           tmp_path: Path) -> None:
    measurements, good = bidirectional_calibration
    path, line, key = edit_actuator_array(good, tmp_path, *DAMAGES[damage])
    (tmp_path / "stale").mkdir()
    (tmp_path / "stale" / "parr_kinematics.h").write_text("/* an older generation */\n")
    before = snapshot(tmp_path)
    messages = set()
    for command in COMMANDS:
        result = cli(*command_line(command, path, measurements, tmp_path))
        assert result.exit_code == 2, (command, result.output)
        where = f"{path}:{line}: field '{key}': "
        assert where in result.stderr, (command, result.stderr)
        messages.add(result.stderr[result.stderr.index(where):])
        assert snapshot(tmp_path) == before, command                 # nothing written, nothing touched
    assert len(messages) == 1                                        # the same error from every command


def test_calibrate_refuses_to_write_an_implausible_paper_calibration(tmp_path: Path) -> None:
    """A robot that allows 0.1 mm: the paper polynomials fitted to simulated data correct more than that."""
    strict = tmp_path / "strict"
    strict.mkdir()
    robot = variant_file(strict, DEFAULT_ROBOT, "max_correction_mm = 5.0", "max_correction_mm = 0.1")
    csv, out = tmp_path / "run.csv", tmp_path / "cal.toml"
    assert cli("simulate", "--seed", "0", "-o", csv).exit_code == 0
    result = cli("calibrate", csv, "--robot", robot, "-o", out)
    assert result.exit_code == 2, result.output
    assert f"{out}:" in result.stderr and "field 'polynomial[" in result.stderr
    assert "more than actuator.max_correction_mm = 0.1 mm" in result.stderr and "nothing written" in result.stderr
    assert not out.exists()


def test_calibrate_refuses_to_write_an_implausible_actuator_model(bidirectional_calibration, tmp_path: Path) -> None:
    """A robot whose actuators must move at least 1 mm per mm: the simulated ones (0.96) are refused, and the
    calibration already there stays byte for byte."""
    measurements, good = bidirectional_calibration
    robot = variant_file(tmp_path, DEFAULT_ROBOT, "operator_slope = [0.5, 2.0]", "operator_slope = [1.0, 2.0]")
    out = tmp_path / "cal.toml"
    out.write_bytes(good.read_bytes())
    before = snapshot(tmp_path)
    result = cli("calibrate", measurements, "--model", "actuator", "--robot", robot, "-o", out, "--report",
                 tmp_path / "report")
    assert result.exit_code == 2, result.output
    assert f"{out}:" in result.stderr and "field 'actuator[1].play_weights[1]'" in result.stderr
    assert "lies outside actuator.operator_slope [1, 2]" in result.stderr and "nothing written" in result.stderr
    assert snapshot(tmp_path) == before
