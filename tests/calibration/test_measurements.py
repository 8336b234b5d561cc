"""Reading measurement CSVs: the format of docs/calibration.md, and every bad input located by file, line and column."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from parr_codegen.calibration.measurements import read_measurements, require_fit_points
from parr_codegen.errors import InputError
from parr_codegen.inputs.robot import load_robot

ROBOT = load_robot()
HEADER = "motion,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm"


def write(tmp_path: Path, text: str, name: str = "m.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def full_text(rows_per_motion: int = 8) -> str:
    """A well-formed file with every motion (angles stepped 1 deg, strokes arbitrary but in range)."""
    lines = [HEADER]
    for motion, sign, axis in (("DO", 1, 0), ("PL", -1, 0), ("IN", 1, 1), ("EV", -1, 1)):
        for k in range(1, rows_per_motion + 1):
            angles = [0.0, 0.0]
            angles[axis] = sign * k
            lines.append(f"{motion},{angles[0]},{angles[1]},{1.875 * k},{1.875 * k}")
    return "\n".join(lines) + "\n"


def error_of(tmp_path: Path, text: str) -> InputError:
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        meas = read_measurements(path, ROBOT)
        require_fit_points(meas, 6)
    assert info.value.path == str(path)
    return info.value


def test_reads_rows_with_comments_blank_lines_and_optional_gamma(tmp_path: Path) -> None:
    text = "# a comment\n\nmotion,alpha_deg,beta_deg,gamma_deg,l1_stroke_mm,l2_stroke_mm\nDO,0.748,0,0.5,1.875,1.875\n" \
           "# between rows\nEV,0,-2.5,0,3.1,-2.9\n"
    meas = read_measurements(write(tmp_path, text), ROBOT)
    assert meas.motion == ("DO", "EV")
    assert meas.lines == (4, 6)
    assert meas.header_line == 3
    np.testing.assert_array_equal(meas.gamma_deg, [0.5, 0.0])
    np.testing.assert_array_equal(meas.stroke_mm, [[1.875, 1.875], [3.1, -2.9]])
    np.testing.assert_array_equal(meas.angle("EV"), [-2.5])


def test_gamma_defaults_to_zero_and_sha256_is_of_the_bytes(tmp_path: Path) -> None:
    import hashlib
    path = write(tmp_path, f"{HEADER}\nPL,-1,0,-1.9,-1.9\n")
    meas = read_measurements(path, ROBOT)
    assert meas.gamma_deg.tolist() == [0.0]
    assert meas.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()


def test_pulses_are_converted_with_the_robot_pulses_per_mm(tmp_path: Path) -> None:
    meas = read_measurements(write(tmp_path, "motion,alpha_deg,beta_deg,l1_pulses,l2_pulses\nDO,0.748,0,100,200\n"), ROBOT)
    assert ROBOT.actuator.pulses_per_mm == pytest.approx(100 / 1.875)
    np.testing.assert_allclose(meas.stroke_mm, [[1.875, 3.75]], rtol=0, atol=1e-12)
    assert meas.stroke_columns == ("l1_pulses", "l2_pulses")


def test_a_complete_file_has_enough_points(tmp_path: Path) -> None:
    meas = read_measurements(write(tmp_path, full_text()), ROBOT)
    require_fit_points(meas, 6)      # 8 distinct angles per motion = order 6 + 2
    assert meas.motions_present() == ("DO", "PL", "IN", "EV")


@pytest.mark.parametrize("text, line, field, words", [
    ("", 1, "motion", "empty file"),
    ("# only a comment\n", 1, "motion", "empty file"),
    (f"{HEADER}\n", 2, "motion", "no data rows"),
    ("motion,alpha_deg,l1_stroke_mm,l2_stroke_mm\nDO,1,1,1\n", 1, "beta_deg", "missing column"),
    ("motion,alpha_deg,beta_deg,l1_stroke_mm\nDO,1,0,1\n", 1, "l2_stroke_mm", "missing column"),
    (f"{HEADER},speed\nDO,1,0,1,1,3\n", 1, "speed", "unknown column"),
    (f"{HEADER},l1_pulses,l2_pulses\nDO,1,0,1,1,1,1\n", 1, "l1_pulses", "either in mm or in pulses"),
    (f"{HEADER}\nDO,1,0,1.875\n", 2, "l2_stroke_mm", "expected 5 cells"),
    (f"{HEADER}\nDO,1,0,1.875,x1\n", 2, "l2_stroke_mm", "expected a number"),
    (f"{HEADER}\nDO,1,0,1.875,1.875\nDO,nan,0,1,1\n", 3, "alpha_deg", "finite"),
    (f"{HEADER}\nDO,1,0,inf,1\n", 2, "l1_stroke_mm", "finite"),
    (f"{HEADER}\nDO,1,0,1,-Infinity\n", 2, "l2_stroke_mm", "finite"),
    (f"{HEADER}\nXX,1,0,1,1\n", 2, "motion", "unknown motion"),
    (f"{HEADER}\nDO,-1,0,1,1\n", 2, "alpha_deg", "DO needs alpha_deg >= 0"),
    (f"{HEADER}\nPL,0.5,0,1,1\n", 2, "alpha_deg", "PL needs alpha_deg <= 0"),
    (f"{HEADER}\nIN,0,-0.1,1,1\n", 2, "beta_deg", "IN needs beta_deg >= 0"),
    (f"{HEADER}\nEV,0,3,1,1\n", 2, "beta_deg", "EV needs beta_deg <= 0"),
    (f"{HEADER}\nDO,30.5,0,1,1\n", 2, "alpha_deg", "outside the MAW"),
    (f"{HEADER}\nEV,0,-22.01,1,1\n", 2, "beta_deg", "outside the MAW"),
    ("motion,alpha_deg,beta_deg,gamma_deg,l1_stroke_mm,l2_stroke_mm\nDO,1,0,40,1,1\n", 2, "gamma_deg", "outside the MAW"),
    (f"{HEADER}\nDO,1,0,151,1\n", 2, "l1_stroke_mm", "exceeds the actuator stroke"),
])
def test_bad_rows_name_file_line_and_column(tmp_path: Path, text: str, line: int, field: str, words: str) -> None:
    err = error_of(tmp_path, text)
    assert (err.line, err.field) == (line, field)
    assert words in str(err)
    assert str(err).startswith(f"{tmp_path / 'm.csv'}:{line}: field '{field}'")


def _without(motion: str) -> str:
    return "\n".join(l for l in full_text().splitlines() if not l.startswith(motion)) + "\n"


def test_a_motion_with_no_rows(tmp_path: Path) -> None:
    err = error_of(tmp_path, _without("IN"))
    assert "no rows for motion IN" in str(err)
    assert err.field == "motion" and err.line == len(_without("IN").splitlines())


def test_fewer_points_than_the_order_needs(tmp_path: Path) -> None:
    lines = full_text().splitlines()
    pl = [i for i, l in enumerate(lines) if l.startswith("PL")]
    text = "\n".join(l for i, l in enumerate(lines) if i not in pl[5:]) + "\n"   # PL keeps 5 rows, order 6 needs 8
    err = error_of(tmp_path, text)
    assert "motion PL has 5 distinct alpha_deg values" in str(err) and "order 6 needs at least 8" in str(err)
    assert (err.line, err.field) == (pl[4] + 1, "alpha_deg")


def test_repeated_angles_do_not_count_as_points(tmp_path: Path) -> None:
    """Eight rows at four angles cannot determine a sixth-order polynomial."""
    lines = []
    for line in full_text().splitlines():
        if line.startswith("EV"):
            motion, alpha, beta, l1, l2 = line.split(",")
            beta = str(-((int(-float(beta)) + 1) // 2))          # -1,-2,...,-8 -> -1,-1,-2,-2,...,-4,-4
            line = ",".join((motion, alpha, beta, l1, l2))
        lines.append(line)
    err = error_of(tmp_path, "\n".join(lines) + "\n")
    assert "motion EV has 4 distinct beta_deg values" in str(err)


def test_all_angles_identical(tmp_path: Path) -> None:
    lines = [l if not l.startswith("DO") else "DO,2.0,0.0,3.75,3.75" for l in full_text().splitlines()]
    err = error_of(tmp_path, "\n".join(lines) + "\n")
    assert "all 8 DO rows have the same alpha_deg" in str(err)
    assert (err.line, err.field) == (2, "alpha_deg")


def test_unreadable_and_non_utf8_files(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read"):
        read_measurements(tmp_path / "missing.csv", ROBOT)
    path = tmp_path / "latin1.csv"
    path.write_bytes(f"{HEADER}\nDO,1,0,1,1\n# caf\xe9\n".encode("latin-1"))
    with pytest.raises(InputError) as info:
        read_measurements(path, ROBOT)
    assert info.value.line == 3


def test_a_row_given_twice_is_warned_about_by_line(tmp_path: Path) -> None:
    lines = full_text().splitlines()
    clean = read_measurements(write(tmp_path, "\n".join(lines) + "\n"), ROBOT)
    assert clean.warnings == ()
    doubled = lines[:4] + [lines[2]] + lines[4:] + [lines[3], lines[2]]
    path = write(tmp_path, "\n".join(doubled) + "\n", "d.csv")
    meas = read_measurements(path, ROBOT)
    assert len(meas) == len(clean) + 3                       # still read: a warning, not an error
    assert meas.warnings == (f"warning: {path}:5: field 'motion': this row repeats line 3 in every column; "
                             f"2 more rows repeat earlier ones (lines {len(doubled) - 1}, "
                             f"{len(doubled)}): each copy counts as a measurement; remove rows entered twice",)
    # a value that differs, even in the last digit, is another measurement
    tweaked = lines[:4] + [lines[2] + "1"] + lines[4:]      # l2 stroke 3.75 -> 3.751
    assert read_measurements(write(tmp_path, "\n".join(tweaked) + "\n", "t.csv"), ROBOT).warnings == ()
    respelled = lines[:4] + [lines[2].replace(",0.0,", ",0.000,", 1)] + lines[4:]   # the same value, other digits
    assert ",0.000," in respelled[4]
    assert "repeats line 3" in read_measurements(write(tmp_path, "\n".join(respelled) + "\n", "r.csv"), ROBOT).warnings[0]


@pytest.mark.parametrize("sep, name", [(";", "';'"), ("\t", "a tab")])
def test_a_semicolon_or_tab_file_gets_a_separator_hint(tmp_path: Path, sep: str, name: str) -> None:
    text = full_text().replace(",", sep)
    err = error_of(tmp_path, text)
    assert (err.line, err.field) == (1, text.splitlines()[0].strip())
    assert f"seems to use {name} as the separator: the measurement file is comma-separated" in str(err)
    # a data row of another separator in a comma file (a row pasted from a spreadsheet)
    lines = full_text().splitlines()
    lines[3] = lines[3].replace(",", sep)
    err = error_of(tmp_path, "\n".join(lines) + "\n")
    assert err.line == 4 and f"expected 5 cells, got 1 (the line seems to use {name}" in str(err)


def test_a_comma_file_gets_no_separator_hint(tmp_path: Path) -> None:
    err = error_of(tmp_path, full_text().replace("l2_stroke_mm", "l2_strokes"))
    assert "unknown column" in str(err) and "separator" not in str(err)
