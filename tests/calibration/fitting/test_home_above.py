"""Data homed from above through the whole pipeline: simulate --home above -> calibrate --model actuator -> the
commands along the exercise cycles. identify_leg must choose, and the track must use, the home state the data show:
with the other one, the first reversal after homing comes out a whole lost motion off."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from parr_codegen.calibration.virtual.compare import cycle_errors
from parr_codegen.calibration.virtual.simulate import make_robot
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import load_robot
from conftest import cli

ROBOT = load_robot()


@pytest.fixture(scope="module")
def above(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("above")
    csv_path, cal_path = d / "run.csv", d / "cal.toml"
    result = cli("simulate", "--protocol", "bidirectional", "--seed", "0", "--home", "above", "-o", csv_path)
    assert result.exit_code == 0, result.output
    assert "--home above" in csv_path.read_text().splitlines()[0]
    assert "(homed from above)" in csv_path.read_text()
    result = cli("calibrate", csv_path, "--model", "actuator", "-o", cal_path)
    assert result.exit_code == 0, result.output
    return csv_path, cal_path


def test_the_home_state_is_recovered(above) -> None:
    cal = load_calibration(above[1])
    for a in cal.actuators:
        assert a.operator.home_from == "above", a.leg
        assert a.fit["home_identified"] and a.fit["home_ssr_mm2"]["above"] < a.fit["home_ssr_mm2"]["below"]


def test_the_commands_track_every_cycle_and_need_the_right_home(above) -> None:
    cal = load_calibration(above[1])
    sim = make_robot(ROBOT, 0, 0.03, home_from="above")
    right = [e for e in cycle_errors(sim, cal) if e.model == "actuator"]
    assert right and all(e.max_abs_mm <= 0.25 and e.rms_mm <= 0.05 for e in right), right
    flipped = dataclasses.replace(cal, actuators=tuple(
        dataclasses.replace(a, operator=dataclasses.replace(a.operator, home_from="below")) for a in cal.actuators))
    wrong = {(e.path, e.leg): e for e in cycle_errors(sim, flipped) if e.model == "actuator"}
    for e in right:
        assert wrong[(e.path, e.leg)].max_abs_mm > 2 * e.max_abs_mm, (e, wrong[(e.path, e.leg)])


def test_homing_from_above_needs_the_bidirectional_protocol(tmp_path) -> None:
    result = cli("simulate", "--home", "above", "-o", tmp_path / "x.csv")
    assert result.exit_code == 2 and "--home" in result.output and not (tmp_path / "x.csv").exists()
