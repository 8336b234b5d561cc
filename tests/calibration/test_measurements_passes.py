"""Passes, MIX rows and directions of travel in measurement files (the bidirectional format)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from parr_codegen.calibration.measurements import infer_passes, moving_away, read_measurements, travel_direction
from parr_codegen.errors import InputError
from parr_codegen.inputs.robot import load_robot

ROBOT = load_robot()
HEADER = "motion,pass,alpha_deg,beta_deg,gamma_deg,l1_stroke_mm,l2_stroke_mm"


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "m.csv"
    path.write_text(text, encoding="utf-8")
    return path


OUT_AND_BACK = "\n".join([HEADER, "DO,a,1.0,0,0,1.875,1.875", "DO,a,2.0,0,0,3.75,3.75", "DO,a,1.2,0,0,1.875,1.875",
                          "PL,b,-1.0,0,0,-1.875,-1.875", "MIX,c,3.0,-4.0,2.5,1.0,-7.0", "MIX,c,-2.0,3.0,-1.0,-2.0,5.0"]) + "\n"


def test_pass_column_mix_rows_and_return_rows(tmp_path: Path) -> None:
    meas = read_measurements(write(tmp_path, OUT_AND_BACK), ROBOT)
    assert meas.pass_column and meas.pass_ids().tolist() == [0, 0, 0, 1, 2, 2]
    assert meas.motion[-1] == "MIX" and meas.gamma_deg[4] == 2.5
    assert meas.away_from_neutral().tolist()[:4] == [True, True, False, True]
    assert meas.leg_direction()[:, 0].tolist() == [1, 1, -1, -1, 1, -1]
    assert meas.leg_direction()[:, 1].tolist() == [1, 1, -1, -1, -1, 1]
    sub = meas.subset(meas.away_from_neutral())
    assert sub.lines == (2, 3, 5, 6) and sub.pass_ids().tolist() == [0, 0, 1, 2]


def test_a_returning_row_keeps_its_motions_sign_rule(tmp_path: Path) -> None:
    text = OUT_AND_BACK.replace("DO,a,1.2,0,0", "DO,a,-0.2,0,0")
    with pytest.raises(InputError) as exc:
        read_measurements(write(tmp_path, text), ROBOT)
    assert exc.value.line == 4 and exc.value.field == "alpha_deg"


@pytest.mark.parametrize("old, new, line, field, message", [
    ("PL,b,", "PL,a,", 5, "motion", "changes motion"),
    ("MIX,c,-2.0", "MIX,a,-2.0", 7, "pass", "must be consecutive"),
    ("MIX,c,3.0", "MIX,,3.0", 6, "pass", "empty pass label"),
])
def test_bad_passes_are_located(tmp_path: Path, old: str, new: str, line: int, field: str, message: str) -> None:
    with pytest.raises(InputError) as exc:
        read_measurements(write(tmp_path, OUT_AND_BACK.replace(old, new, 1)), ROBOT)
    assert (exc.value.line, exc.value.field) == (line, field) and message in str(exc.value)


def test_without_a_pass_column_passes_are_inferred_and_every_row_moves_away(tmp_path: Path) -> None:
    text = "\n".join(["motion,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm", "DO,1,0,1.875,1.875", "DO,2,0,3.75,3.75",
                      "DO,1,0,1.875,1.875", "DO,2,0,3.75,3.75", "PL,-1,0,-1.875,-1.875"]) + "\n"
    meas = read_measurements(write(tmp_path, text), ROBOT)
    assert not meas.pass_column and meas.pass_ids().tolist() == [0, 0, 1, 1, 2]
    assert meas.away_from_neutral().all()


def test_direction_helpers_hold_the_last_direction_when_a_leg_stands_still() -> None:
    passes = np.array([0, 0, 0, 1])
    u = np.array([[1.0, -1.0], [1.0, -2.0], [0.5, -2.0], [0.0, 0.0]])
    assert travel_direction(passes, u).tolist() == [[1, -1], [1, -1], [-1, -1], [1, 1]]
    assert moving_away(passes, u).tolist() == [True, True, False, True]
    assert infer_passes(("DO", "DO", "DO", "PL"), u).tolist() == [0, 0, 1, 2]
