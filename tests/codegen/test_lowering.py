"""The lowering's own refusals: what it cannot represent is an input error that names the robot file."""

from __future__ import annotations

import pytest

from parr_codegen.codegen.generate import design
from parr_codegen.errors import InputError
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import DEFAULT_ROBOT, load_robot


def test_a_leg_longer_than_the_length_format_is_refused(tmp_path):
    """Lengths are Q11.20: a robot whose legs may reach 2048 mm inside the MAW is refused before any C exists."""
    text = DEFAULT_ROBOT.read_text()
    for leg in ("A1 = [175.0, 80.0, -406.0]", "A2 = [-175.0, 80.0, -406.0]"):
        assert leg in text
        text = text.replace(leg, leg.replace("-406.0", "-2406.0"))
    text = text.replace("leg_length_mm = [320.2, 470.2]", "leg_length_mm = [2350.0, 2500.0]")   # holds l0 there
    path = tmp_path / "robot.toml"
    path.write_text(text)
    with pytest.raises(InputError, match=r"leg length may reach 250\d\.\d mm .* below 2048 mm") as err:
        design(load_robot(path), load_calibration())
    assert err.value.path == str(path) and err.value.field == "geometry" and err.value.line is not None
