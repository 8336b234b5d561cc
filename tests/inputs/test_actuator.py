"""The [[actuator]] tables of a schema-2 calibration: round trip, and every defect named by file, key and line."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from parr_codegen.models.hysteresis import ActuatorHysteresis, PIOperator
from parr_codegen.errors import InputError
from parr_codegen.inputs.calibration import (
    ACTUATOR_SCHEMA,
    DEFAULT_CALIBRATION,
    Calibration,
    calibration_to_toml,
    load_calibration,
)


def actuator_cal() -> Calibration:
    paper = load_calibration(DEFAULT_CALIBRATION)
    acts = (ActuatorHysteresis("l1", PIOperator(0.08, (0.2, 0.4), (0.5, 0.4), "below"), (1e-6, 6e-5, 1.0, 0.2),
                               (-30.0, 31.0), (-29.0, 30.0), 0.0, {"r2": 0.99, "cv_rms_mm": [0.03, 0.04]}),
            ActuatorHysteresis("l2", PIOperator(0.1, (0.3,), (0.9,), "above"), (1.0, -0.1), (-20.0, 20.0),
                               (-21.0, 19.0), 0.05))
    return Calibration(paper.polynomials, "test", {}, actuators=acts)


def written(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "cal.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_round_trip_keeps_every_field(tmp_path: Path) -> None:
    cal = actuator_cal()
    text = calibration_to_toml(cal)
    assert text.startswith(f'schema = "{ACTUATOR_SCHEMA}"\nmodel = "actuator"\n')
    back = load_calibration(written(tmp_path, text))
    assert back.model == "actuator" and back.actuators == cal.actuators
    assert back.actuators[0].fit == {"r2": 0.99, "cv_rms_mm": [0.03, 0.04]}
    assert back.polynomials == cal.polynomials
    assert calibration_to_toml(back) == text


def test_paper_files_load_unchanged_and_keep_their_id() -> None:
    cal = load_calibration(DEFAULT_CALIBRATION)
    assert cal.model == "paper" and cal.actuators == ()
    with_acts = actuator_cal()
    assert with_acts.content_id() != Calibration(with_acts.polynomials).content_id()
    assert Calibration(with_acts.polynomials).content_id() == cal.content_id()


def line_of(text: str, pattern: str, after: int = 0) -> int:
    lines = text.splitlines()
    return next(i + 1 for i in range(after, len(lines)) if re.match(pattern, lines[i]))


@pytest.mark.parametrize("key, old, new, message", [
    ("play_weights", "play_weights = [0.5, 0.4]", "play_weights = [0.5]", "1 weights for 2 play widths"),
    ("play_widths_mm", "play_widths_mm = [0.2, 0.4]", "play_widths_mm = [0.4, 0.2]", "strictly increasing"),
    ("play_weights[2]", "play_weights = [0.5, 0.4]", "play_weights = [0.5, -0.4]", "must be >= 0"),
    ("gain", "gain = 0.08", "gain = 0.0", "must be > 0"),
    ("home_from", 'home_from = "below"', 'home_from = "left"', "expected 'below' or 'above'"),
    ("output_poly", "output_poly = [1e-06, 6e-05, 1.0, 0.2]", "output_poly = [-0.01, 0.0, 1.0, 0.2]",
     "h must increase"),
    ("extending_range_mm", "extending_range_mm = [-30.0, 31.0]", "extending_range_mm = [31.0, -30.0]",
     "min <= max"),
    ("leg", 'leg = "l1"', 'leg = "l3"', "unknown leg"),
    ("bogus", 'leg = "l1"', 'leg = "l1"\nbogus = 1', "unknown key"),
])
def test_defects_name_file_key_and_line(tmp_path: Path, key: str, old: str, new: str, message: str) -> None:
    text = calibration_to_toml(actuator_cal())
    assert old in text
    bad = text.replace(old, new, 1)
    path = written(tmp_path, bad)
    with pytest.raises(InputError) as exc:
        load_calibration(path)
    head = line_of(bad, r"\[\[actuator\]\]")
    assert exc.value.field == f"actuator[1].{key}"      # 1-based, as a TOML user counts
    assert exc.value.line == line_of(bad, rf"{key.split('[')[0]}\s*=", head)
    assert message in str(exc.value) and str(path) in str(exc.value)


def test_each_leg_exactly_once(tmp_path: Path) -> None:
    text = calibration_to_toml(actuator_cal()).replace('leg = "l2"', 'leg = "l1"')
    with pytest.raises(InputError, match="leg l1 is given more than once"):
        load_calibration(written(tmp_path, text))
    cut = calibration_to_toml(actuator_cal())
    cut = cut[: cut.rindex("[[actuator]]")]
    with pytest.raises(InputError, match="leg l2 is missing"):
        load_calibration(written(tmp_path, cut))


def test_schema_2_needs_its_model_and_schema_1_refuses_actuators(tmp_path: Path) -> None:
    text = calibration_to_toml(actuator_cal())
    with pytest.raises(InputError, match="needs model"):
        load_calibration(written(tmp_path, text.replace('model = "actuator"', 'model = "paper"')))
    with pytest.raises(InputError) as exc:
        load_calibration(written(tmp_path, text.replace(ACTUATOR_SCHEMA, "parr-calibration/1")))
    assert exc.value.field == "actuator" or exc.value.field == "model"
