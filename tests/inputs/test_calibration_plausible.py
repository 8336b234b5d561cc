"""Plausible calibrations only: the loader refuses a unit slip in an actuator model or a polynomial,
naming the file, the line and the key, and accepts every calibration the tool itself produces."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from conftest import DAMAGES, edit_actuator_array

from parr_codegen.models.hysteresis import PIOperator
from parr_codegen.codegen.track import lower_track
from parr_codegen.errors import InputError
from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, Calibration, check_calibration, load_calibration
from parr_codegen.inputs.plausible import correction_bound


@pytest.mark.parametrize("damage", sorted(DAMAGES))
def test_each_damaged_calibration_is_refused_at_its_key(damage: str, bidirectional_calibration, tmp_path: Path
                                                        ) -> None:
    path, line, key = edit_actuator_array(bidirectional_calibration[1], tmp_path, *DAMAGES[damage])
    with pytest.raises(InputError) as exc:
        load_calibration(path)
    assert str(exc.value).startswith(f"{path}:{line}: field '{key}': "), str(exc.value)
    assert "max_correction_mm" in str(exc.value) or "operator_slope" in str(exc.value)


def test_what_the_tool_writes_and_ships_loads(bidirectional_calibration) -> None:
    assert load_calibration(DEFAULT_CALIBRATION).model == "paper"
    cal = load_calibration(bidirectional_calibration[1])
    assert cal.model == "actuator"
    for a in cal.actuators:
        b = correction_bound(a)
        assert 0.5 < b.total < 3.0 and b.total == b.stroke_part + b.plays_part


def test_the_correction_bound_holds_along_any_sequence_and_is_tight(bidirectional_calibration) -> None:
    """The proven bound against the exact inverse model along long random sequences with reversals (and the
    ends of the range): never exceeded, and reached within 1 %."""
    rng = np.random.default_rng(3)
    for a in load_calibration(bidirectional_calibration[1]).actuators:
        lo, hi = a.stroke_range_mm
        y = np.concatenate([np.linspace(0, hi, 300), np.linspace(hi, lo, 600), np.linspace(lo, hi, 600),
                            rng.uniform(lo, hi, 3000)])
        worst = float(np.abs(a.commands(y) - y).max())
        assert worst <= correction_bound(a).total <= worst * 1.01


def _with_actuator(cal: Calibration, index: int, **changes) -> Calibration:
    acts = list(cal.actuators)
    acts[index] = dataclasses.replace(acts[index], **changes)
    return dataclasses.replace(cal, actuators=tuple(acts))


def test_in_memory_models_get_the_same_rules(bidirectional_calibration, robot) -> None:
    cal = load_calibration(bidirectional_calibration[1])
    l1 = cal.actuators[0]
    op = l1.operator
    slow = _with_actuator(cal, 0, operator=PIOperator(op.gain, op.widths, tuple(w * 0.3 for w in op.weights)))
    slope = op.gain + 0.3 * sum(op.weights)
    assert 0.2 < slope < 0.5
    with pytest.raises(InputError, match=rf"overall slope, gain \+ sum of play_weights = {slope:g}, lies outside "
                                         r"actuator.operator_slope \[0.5, 2\]") as exc:
        check_calibration(slow, robot)
    assert exc.value.field == f"actuator[1].play_weights[{int(np.argmax(op.weights)) + 1}]"    # the largest term
    assert len(op.weights) >= 2
    negative = _with_actuator(cal, 0, operator=PIOperator(op.gain, op.widths,
                                                          op.weights[:1] + (-0.01,) + op.weights[2:]))
    with pytest.raises(InputError, match="play weights must be >= 0") as exc:
        check_calibration(negative, robot)
    assert exc.value.field == "actuator[1].play_weights[2]"
    bowed = _with_actuator(cal, 1, output_poly=(-1e-4, 0.0, 1.0, 0.18))   # h' = 1 - 3e-4 v^2: 0 at 57.7 mm
    with pytest.raises(InputError, match=r"l2: h must increase over \[-114.\d+, 116.\d+\] mm") as exc:
        check_calibration(bowed, robot)
    assert exc.value.field == "actuator[2].output_poly"
    short = _with_actuator(cal, 1, output_poly=(0.9, 0.0))      # the rod reaching 0.9 mm per mm: 5.99 mm at 36 mm
    # the figures of l2's model fitted to the bidirectional protocol's rows, its ADAB passes included
    with pytest.raises(InputError, match=r"l2: the command may differ from the stroke it serves by up to 5.902 mm "
                                         r"over the identified stroke range \[-34.05, 36.3375\] mm \(5.561 mm from h "
                                         r"and the overall slope, 0.3411 mm from the plays\)") as exc:
        check_calibration(short, robot)
    assert exc.value.field == "actuator[2].output_poly"


def test_the_limits_are_the_robots(bidirectional_calibration, robot) -> None:
    cal = load_calibration(bidirectional_calibration[1])
    tight = dataclasses.replace(robot, actuator=dataclasses.replace(robot.actuator, max_correction_mm=0.5))
    with pytest.raises(InputError, match=r"max_correction_mm = 0.5 mm"):
        check_calibration(cal, tight)
    narrow = dataclasses.replace(robot, actuator=dataclasses.replace(robot.actuator, operator_slope=(1.0, 2.0)))
    with pytest.raises(InputError, match=r"operator_slope \[1, 2\]"):
        check_calibration(cal, narrow)


def test_an_actuator_in_the_file_is_named_by_its_own_table(bidirectional_calibration, tmp_path: Path) -> None:
    """l2 written first: the loader keeps the legs in order, errors keep the file's numbering."""
    text = bidirectional_calibration[1].read_text(encoding="utf-8")
    first, second = text.index("[[actuator]]"), text.rindex("[[actuator]]")
    swapped = text[:first] + text[second:].rstrip("\n") + "\n\n" + text[first:second]
    path = tmp_path / "cal.toml"
    path.write_text(swapped, encoding="utf-8")
    cal = load_calibration(path)
    assert [a.leg for a in cal.actuators] == ["l1", "l2"]
    assert [cal.actuator_key(a) for a in cal.actuators] == ["actuator[1]", "actuator[0]"]
    edited = tmp_path / "edited"
    edited.mkdir()
    bad, line, key = edit_actuator_array(path, edited, 1, "play_widths_mm", lambda w: (w[:-1] + [500.0], len(w) - 1))
    with pytest.raises(InputError) as exc:
        load_calibration(bad)
    last = len(cal.actuators[1].operator.widths)             # l2's last width, in the file's first table
    assert exc.value.field == key == f"actuator[1].play_widths_mm[{last}]" and exc.value.line == line
    assert "l2: play width 500 mm" in str(exc.value)


def test_what_cannot_be_lowered_is_located_too(bidirectional_calibration, lowered) -> None:
    """A width of 1e9 mm that skips the loader (in memory): the lowering's overflow names the file and the
    table, never an unlocated 'does not fit Q20'."""
    cal = load_calibration(bidirectional_calibration[1])
    op = cal.actuators[1].operator
    huge = _with_actuator(cal, 1, operator=PIOperator(op.gain, op.widths[:-1] + (1e9,), op.weights, op.home_from))
    with pytest.raises(InputError) as exc:
        lower_track(huge, lowered)
    assert exc.value.field == "actuator[2]" and exc.value.path == str(bidirectional_calibration[1])
    assert exc.value.line == bidirectional_calibration[1].read_text().splitlines().index("[[actuator]]", 250) + 1
    assert "cannot lower the actuator model to fixed point" in str(exc.value)


def test_a_decimal_comma_in_an_array_gets_a_hint(tmp_path: Path) -> None:
    """'-0,4263' in a TOML array reads as the two numbers -0 and 4263: the implausible-correction error at that line
    says so; an error at a line without one carries no such hint."""
    text = DEFAULT_CALIBRATION.read_text(encoding="utf-8")
    bad = tmp_path / "comma.toml"
    bad.write_text(text.replace("-0.4178, -0.4263]", "-0.4178, -0,4263]"), encoding="utf-8")
    with pytest.raises(InputError) as exc:
        load_calibration(bad)
    line = bad.read_text(encoding="utf-8").splitlines()[exc.value.line - 1]
    assert "-0,4263" in line and "a decimal comma?" in str(exc.value), str(exc.value)
    other = tmp_path / "far.toml"
    other.write_text(text.replace("-0.4178, -0.4263]", "-0.4178, -42.63]"), encoding="utf-8")
    with pytest.raises(InputError) as far:
        load_calibration(other)
    assert "decimal comma" not in str(far.value), str(far.value)
