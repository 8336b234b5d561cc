"""Robot file: the bundled default, and bad files rejected with the file and key named."""

from __future__ import annotations

import pytest
from conftest import variant_file

from parr_codegen.errors import InputError
from parr_codegen.inputs.robot import (DEFAULT_MAX_FORCE_N, DEFAULT_MAX_RATE_DEG_S, DEFAULT_MAX_SPEED_MM_S,
                                       DEFAULT_MAX_TORQUE_NM, DEFAULT_ROBOT, load_robot)


def test_default_robot_is_the_papers(robot):
    assert robot.B == ((120.0, 110.0, -4.5), (-120.0, 110.0, -4.5))
    assert robot.A == ((175.0, 80.0, -406.0), (-175.0, 80.0, -406.0))
    assert robot.limits_deg == {"alpha": (-45.0, 30.0), "beta": (-22.0, 22.0), "gamma": (-36.0, 36.0)}
    assert robot.actuator.pulses_per_mm == pytest.approx(100 / 1.875)
    assert len(robot.sha256) == 64


def _variant(tmp_path, old: str, new: str):
    return variant_file(tmp_path, DEFAULT_ROBOT, old, new)


@pytest.mark.parametrize("old, new, field, words", [
    ("B1 = [120.0, 110.0, -4.5]\n", "", "geometry.B1", "missing key"),
    ("A2 = [-175.0, 80.0, -406.0]", 'A2 = [-175.0, "80", -406.0]', "geometry.A2[2]", "expected a number"),
    ("A1 = [175.0, 80.0, -406.0]", "A1 = [175.0, nan, -406.0]", "geometry.A1[2]", "finite"),
    ("r_M = [0.0, 0.0, 0.0]", "r_M = [0.0, 0.0]", "geometry.r_M", "expected 3 numbers"),
    ("stroke_mm = 150.0", "stroke_mm = inf", "actuator.stroke_mm", "finite"),
    ("pulses_per_step = 100", "pulses_per_step = 1.5", "actuator.pulses_per_step", "integer"),
    ("alpha = [-45.0, 30.0]", "alpha = [30.0, -45.0]", "limits_deg.alpha", "min <= 0 <= max"),
    ("beta = [-22.0, 22.0]", "beta = [5.0, 22.0]", "limits_deg.beta", "home pose"),
    ('schema = "parr-robot/1"', 'schema = "parr-robot/9"', "schema", "unsupported schema"),
    ("[actuator]", "colour = 3\n[actuator]", "limits_deg.colour", "unknown key"),
    ("leg_length_mm = [320.2, 470.2]", "leg_length_mm = [320.2, 480.2]", "actuator.leg_length_mm", "150 mm stroke"),
    ("leg_length_mm = [320.2, 470.2]", "leg_length_mm = [420.2, 470.2]", "actuator.leg_length_mm", "home pose"),
    ("leg_length_mm = [320.2, 470.2]", "leg_length_mm = [470.2, 320.2]", "actuator.leg_length_mm", "min < max"),
    ("leg_length_mm = [320.2, 470.2]", "leg_length_mm = [320.2]", "actuator.leg_length_mm", "expected 2 numbers"),
    ("max_correction_mm = 5.0", "max_correction_mm = 0", "actuator.max_correction_mm", "must be > 0"),
    ("operator_slope = [0.5, 2.0]", "operator_slope = [1.5, 2.0]", "actuator.operator_slope", "min <= 1 <= max"),
    ("leg_length_assumed = true", 'leg_length_assumed = "yes"', "actuator.leg_length_assumed", "true or false"),
    ("leg_length_mm = [320.2, 470.2]\n", "", "actuator.leg_length_assumed", "no leg_length_mm"),
    ("max_speed_mm_s = 30.0", "max_speed_mm_s = -3.0", "actuator.max_speed_mm_s", "must be > 0"),
    ("max_speed_mm_s = 30.0", "max_speed_mm_s = 0.03", "actuator.max_speed_mm_s", "plausible range"),
    ("max_force_n = 1000.0", "max_force_n = nan", "actuator.max_force_n", "finite"),
    ("max_force_n = 1000.0", "max_force_n = 1e6", "actuator.max_force_n", "plausible range"),
    ("max_torque_nm = 10.0", 'max_torque_nm = "10"', "servo.max_torque_nm", "drop the quotes"),
    ("max_torque_nm = 10.0", "max_torque_nm = 1e4", "servo.max_torque_nm", "plausible range"),
    ("max_torque_nm = 10.0", "max_torque_nm = 10.0\ntorque = 3", "servo.torque", "unknown key"),
    ("max_correction_deg = 3.0", "max_correction_deg = 180.0", "servo.max_correction_deg", "arcminutes"),
    ("max_correction_deg = 3.0", "max_correction_deg = 0", "servo.max_correction_deg", "must be > 0"),
    ("max_correction_deg = 3.0\noperator_slope = [0.5, 2.0]", "max_correction_deg = 3.0\noperator_slope = [0, 2.0]",
     "servo.operator_slope", "min <= 1 <= max"),
    ("max_rate_deg_s = 30.0", "max_rate_deg_s = 0", "rates.max_rate_deg_s", "must be > 0"),
    ("max_rate_deg_s = 30.0", "max_rate_deg_s = 1000.0", "rates.max_rate_deg_s", "plausible range"),
    ("max_rate_deg_s = 30.0", "max_rate_deg_s = inf", "rates.max_rate_deg_s", "finite"),
    ("mm_per_step = 1.875", "mm_per_step = 1875", "actuator.mm_per_step", "18.75 mm per pulse"),   # um as mm
    ("mm_per_step = 1.875", "mm_per_step = 0.001875", "actuator.mm_per_step", "um or m"),          # m as mm
])
def test_bad_robot_names_file_and_key(tmp_path, old, new, field, words):
    path = _variant(tmp_path, old, new)
    with pytest.raises(InputError) as exc:
        load_robot(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}:{exc.value.line}: field '{field}': ") and words in msg, msg
    # the line a user goes to spells the key (a missing key: the table it belongs in)
    line = path.read_text().splitlines()[exc.value.line - 1]
    last = field.rsplit(".", 1)[-1].split("[")[0]
    assert (f"[{field.rsplit('.', 1)[0]}]" if words == "missing key" else last) in line, (field, line)


def test_malformed_toml_names_the_line(tmp_path):
    path = _variant(tmp_path, "[actuator]", "[actuator")
    with pytest.raises(InputError) as exc:
        load_robot(path)
    assert exc.value.line is not None and f"robot.toml:{exc.value.line}" in str(exc.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        load_robot(tmp_path / "nope.toml")


def test_the_reach_and_plausibility_limits_are_read(robot):
    act = robot.actuator
    assert act.leg_length_mm == (320.2, 470.2) and act.leg_length_mm[1] - act.leg_length_mm[0] == pytest.approx(150)
    assert act.max_correction_mm == 5.0 and act.operator_slope == (0.5, 2.0)


def test_without_leg_length_the_robot_loads_but_has_no_window(tmp_path):
    """Only generate and check need the reach: robot.leg_window() names the missing key for them."""
    path = _variant(tmp_path, "leg_length_mm = [320.2, 470.2]\n", "")
    path.write_text("\n".join(line for line in path.read_text().splitlines() if not line.startswith("leg_length_assumed")))
    robot = load_robot(path)
    assert robot.actuator.leg_length_mm is None
    with pytest.raises(InputError, match=r"robot\.toml.*actuator.*leg_length_mm"):
        robot.leg_window()


def test_the_rate_and_force_limits_are_read(robot):
    assert (robot.actuator.max_speed_mm_s, robot.actuator.max_force_n) == (30.0, 1000.0)
    assert robot.servo.max_torque_nm == 10.0 and robot.max_rate_deg_s == 30.0


def test_a_robot_file_without_the_rate_and_force_limits_gets_the_defaults(tmp_path):
    """Robot files written before the limits existed still load, with the bundled values."""
    text = DEFAULT_ROBOT.read_text()
    text = text[:text.index("max_speed_mm_s")] + text[text.index("max_force_n = 1000.0\n") + len("max_force_n = 1000.0\n"):]
    text = text[:text.index("[servo]")]
    path = tmp_path / "robot.toml"
    path.write_text(text)
    robot = load_robot(path)
    assert (robot.actuator.max_speed_mm_s, robot.actuator.max_force_n) == (DEFAULT_MAX_SPEED_MM_S, DEFAULT_MAX_FORCE_N)
    assert robot.servo.max_torque_nm == DEFAULT_MAX_TORQUE_NM and robot.max_rate_deg_s == DEFAULT_MAX_RATE_DEG_S


def test_other_limits_are_read_and_an_empty_table_means_the_default(tmp_path):
    path = _variant(tmp_path, "max_rate_deg_s = 30.0", "")
    path.write_text(path.read_text().replace("max_speed_mm_s = 30.0", "max_speed_mm_s = 42.5")
                    .replace("max_torque_nm = 10.0", "max_torque_nm = 2.5"))
    robot = load_robot(path)
    assert robot.actuator.max_speed_mm_s == 42.5 and robot.servo.max_torque_nm == 2.5
    assert robot.max_rate_deg_s == DEFAULT_MAX_RATE_DEG_S
