"""The [servo] table: read, written, located errors, plausibility in degrees, and the content identity."""

from __future__ import annotations

import dataclasses

import pytest

from parr_codegen.errors import InputError
from parr_codegen.inputs.calibration import calibration_to_toml, load_calibration
from tests.track_helpers import SERVO, actuator_calibration


@pytest.fixture()
def servo_file(tmp_path, cal):
    cal = dataclasses.replace(actuator_calibration(cal, "mild"), servo=SERVO)
    path = tmp_path / "servo.toml"
    path.write_text(calibration_to_toml(cal))
    return path, cal


def test_round_trip_keeps_the_servo(servo_file):
    path, cal = servo_file
    back = load_calibration(path)
    assert back.servo == SERVO
    assert back.content_id() == cal.content_id()
    assert dataclasses.replace(back, servo=None).content_id() != back.content_id()   # it changes commands


def _edit(path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


def test_a_width_in_arcminutes_is_refused_at_its_key(servo_file):
    path, _ = servo_file
    _edit(path, "play_widths_deg = [0.1, 0.2]", "play_widths_deg = [6.0, 12.0]")
    with pytest.raises(InputError, match=r"servo\.play_widths_deg\[1\].*arcminutes") as exc:
        load_calibration(path)
    assert exc.value.line is not None


def test_a_range_outside_the_maw_is_refused(servo_file):
    path, _ = servo_file
    _edit(path, "increasing_range_deg = [-20.0, 20.0]", "increasing_range_deg = [-20.0, 40.0]")
    with pytest.raises(InputError, match=r"servo\.increasing_range_deg.*MAW of gamma"):
        load_calibration(path)


def test_a_slope_from_a_unit_slip_is_refused(servo_file):
    path, _ = servo_file
    _edit(path, "gain = 0.35", "gain = 57.3")
    with pytest.raises(InputError, match=r"servo\.gain.*slope"):
        load_calibration(path)


def test_unknown_keys_and_a_paper_file_are_refused(servo_file, tmp_path, cal):
    path, _ = servo_file
    _edit(path, "home_from = \"below\"\noutput_poly", "home_from = \"below\"\nbacklash = 1.0\noutput_poly")
    with pytest.raises(InputError, match=r"backlash"):
        load_calibration(path)
    paper = tmp_path / "paper.toml"
    paper.write_text(calibration_to_toml(cal) + "\n[servo]\ngain = 1.0\n")
    with pytest.raises(InputError, match=r"servo"):
        load_calibration(paper)
