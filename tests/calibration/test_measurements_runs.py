"""The optional `run` column: runs numbered in file order, labels whole numbers or names, every bad cell located;
a new run starts a new pass, and pass labels name passes within their run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from parr_codegen.calibration.measurements import read_measurements
from parr_codegen.calibration.passes import check_passes
from parr_codegen.errors import InputError
from parr_codegen.inputs.robot import load_robot

ROBOT = load_robot()
HEADER = "motion,run,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm"


def read(tmp_path: Path, lines: list[str]):
    path = tmp_path / "m.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return read_measurements(path, ROBOT)


def test_whole_number_and_name_labels_are_runs_in_file_order(tmp_path: Path) -> None:
    meas = read(tmp_path, [HEADER, "DO,7,1,0,1.875,1.875", "DO,07,2,0,3.75,3.75", "DO,morning,1,0,1.875,1.875",
                           "DO,2,1.1,0,1.875,1.875"])
    assert meas.run_column and meas.run_count() == 3
    assert meas.runs.tolist() == [0, 0, 1, 2] and meas.run_ids().tolist() == [0, 0, 1, 2]
    assert meas.run_names == ("7", "morning", "2") and meas.run_name(1) == "morning"
    # "7" and "07" are one run, whose passes restart at the next run even though the reach grows
    assert meas.pass_ids().tolist() == [0, 0, 1, 2]


def test_without_a_run_column_everything_is_run_0(tmp_path: Path) -> None:
    meas = read(tmp_path, ["motion,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm", "DO,1,0,1.875,1.875",
                           "DO,2,0,3.75,3.75"])
    assert not meas.run_column and meas.run_names == ()
    assert meas.run_ids().tolist() == [0, 0] and meas.run_count() == 1 and meas.run_name(0) == "0"


def test_a_new_run_starts_a_new_pass_and_may_reuse_the_pass_labels(tmp_path: Path) -> None:
    meas = read(tmp_path, ["motion,run,pass,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm",
                           "DO,0,1,1,0,1.875,1.875", "DO,0,1,2,0,3.75,3.75", "PL,0,2,-1,0,-1.875,-1.875",
                           "PL,0,2,-2,0,-3.75,-3.75", "PL,1,2,-1,0,-1.875,-1.875", "PL,1,2,-2,0,-3.75,-3.75",
                           "DO,1,1,1,0,1.875,1.875", "DO,1,1,2,0,3.75,3.75"])
    # run 1's pass 2 follows run 0's pass 2 with the same label and motion, and still is another pass
    assert meas.pass_ids().tolist() == [0, 0, 1, 1, 2, 2, 3, 3]
    check_passes(meas)
    sub = meas.subset(np.array([False, True, False, True, True, False, True, True]))
    assert sub.run_ids().tolist() == [0, 0, 1, 1, 1] and sub.pass_ids().tolist() == [0, 1, 2, 3, 3]
    assert sub.run_count() == 2 and sub.run_names == ("0", "1")


def test_a_broken_pass_is_named_with_its_run(tmp_path: Path) -> None:
    meas = read(tmp_path, ["motion,run,pass,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm",
                           "DO,0,a,1,0,1.875,1.875", "DO,0,a,2,0,3.75,3.75", "DO,B,a,1,0,1.875,1.875"])
    with pytest.raises(InputError) as info:
        check_passes(meas)
    assert (info.value.line, info.value.field) == (4, "pass")
    assert info.value.message.startswith("pass 'a' of run 'B' has 1 row")


def test_a_pass_label_repeated_within_a_run_is_still_an_error(tmp_path: Path) -> None:
    with pytest.raises(InputError) as info:
        read(tmp_path, ["motion,run,pass,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm", "DO,0,a,1,0,1.875,1.875",
                        "DO,0,b,1,0,1.875,1.875", "DO,0,a,1,0,1.875,1.875"])
    assert (info.value.line, info.value.field) == (4, "pass")


BAD_RUNS = [("", "empty run label"), ("-1", "not a whole number >= 0"), ("1.5", "not a whole number >= 0"),
            ("nan", "not a whole number >= 0"), ("1e3", "not a whole number >= 0"), ("+2", "not a whole number")]


@pytest.mark.parametrize("cell, words", BAD_RUNS, ids=[c or "empty" for c, _ in BAD_RUNS])
def test_a_bad_run_label_is_located(tmp_path: Path, cell: str, words: str) -> None:
    with pytest.raises(InputError) as info:
        read(tmp_path, [HEADER, "DO,0,1,0,1.875,1.875", f"DO,{cell},2,0,3.75,3.75"])
    assert info.value.path == str(tmp_path / "m.csv")
    assert (info.value.line, info.value.field) == (3, "run")
    assert words in info.value.message


def test_a_run_that_comes_back_after_another_is_located(tmp_path: Path) -> None:
    with pytest.raises(InputError) as info:
        read(tmp_path, [HEADER, "# run 0", "DO,0,1,0,1.875,1.875", "DO,1,1,0,1.875,1.875", "DO,00,2,0,3.75,3.75"])
    assert (info.value.line, info.value.field) == (5, "run")
    assert "run '00' appears again after other rows (line 3 began it)" in info.value.message


def test_rows_of_different_runs_are_no_duplicates(tmp_path: Path) -> None:
    meas = read(tmp_path, [HEADER, "DO,0,1,0,1.875,1.875", "DO,1,1,0,1.875,1.875"])
    assert meas.warnings == ()
