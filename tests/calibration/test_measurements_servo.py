"""The optional servo_deg column and the ADAB motion of measurement files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from parr_codegen.calibration.measurements import read_measurements
from parr_codegen.errors import InputError
from parr_codegen.inputs.robot import load_robot

ROBOT = load_robot()
HEADER = "motion,pass,alpha_deg,beta_deg,gamma_deg,servo_deg,l1_stroke_mm,l2_stroke_mm"
ROWS = ["DO,1,1.0,0,0,,1.875,1.875", "DO,1,2.0,0,0,,3.75,3.75",
        "ADAB,2,0.01,0.02,1.96,2.0,0.88,-0.79", "ADAB,2,-0.01,0.0,-1.9,-2.0,-0.8,0.9",
        "MIX,3,3.0,-4.0,2.4,2.5,1.0,-7.0", "MIX,3,-2.0,3.0,-1.1,-1.0,-2.0,5.0"]


def write(tmp_path: Path, rows: list[str], header: str = HEADER) -> Path:
    path = tmp_path / "m.csv"
    path.write_text("\n".join([header] + rows) + "\n", encoding="utf-8")
    return path


def test_servo_column_empty_cells_and_adab_rows(tmp_path: Path) -> None:
    meas = read_measurements(write(tmp_path, ROWS), ROBOT)
    assert np.isnan(meas.servo_commands()[:2]).all() and meas.servo_commands()[2:].tolist() == [2.0, -2.0, 2.5, -1.0]
    assert meas.servo_rows().tolist() == [False, False, True, True, True, True]
    assert meas.free_rows().tolist() == [False, False, True, True, True, True]
    assert meas.motions_present() == ("DO",)            # the paper model sees no ADAB (nor MIX) rows
    sub = meas.subset(meas.servo_rows())
    assert sub.servo_commands().tolist() == [2.0, -2.0, 2.5, -1.0] and sub.lines == (4, 5, 6, 7)


def test_without_the_column_no_row_has_a_servo_command(tmp_path: Path) -> None:
    header = HEADER.replace("servo_deg,", "")
    rows = [",".join(c for i, c in enumerate(r.split(",")) if i != 5) for r in ROWS if not r.startswith("ADAB")]
    meas = read_measurements(write(tmp_path, rows, header), ROBOT)
    assert not meas.servo_rows().any() and meas.servo_commands().size == len(meas)


@pytest.mark.parametrize("row, message", [
    ("MIX,3,3.0,-4.0,2.4,abc,1.0,-7.0", "expected a number, got 'abc'"),
    ("MIX,3,3.0,-4.0,2.4,nan,1.0,-7.0", "expected a finite number"),
    ("MIX,3,3.0,-4.0,2.4,40,1.0,-7.0", "servo command 40 deg is outside the MAW of gamma"),
    ("ADAB,3,0.0,0.0,2.4,,1.0,-7.0", "an ADAB row needs the commanded servo angle"),
    ("MIX,3,3.0,-4.0,2.4,,1.0,-7.0", "servo_deg is empty here but given on the row before it in its pass (line 6)"),
])
def test_bad_servo_cells_name_file_line_and_column(tmp_path: Path, row: str, message: str) -> None:
    with pytest.raises(InputError) as err:
        read_measurements(write(tmp_path, ROWS[:5] + [row]), ROBOT)
    assert message in err.value.message, err.value.message
    assert err.value.line == 7 and err.value.field == "servo_deg" and str(err.value.path).endswith("m.csv")


def test_an_adab_row_needs_the_column(tmp_path: Path) -> None:
    header = HEADER.replace("servo_deg,", "")
    with pytest.raises(InputError) as err:
        read_measurements(write(tmp_path, ["ADAB,2,0.01,0.02,1.96,0.88,-0.79"], header), ROBOT)
    assert err.value.line == 2 and err.value.field == "servo_deg" and "add a servo_deg column" in err.value.message
