"""The pass structure check (calibration/passes.py): broken passes are refused at their first bad line, and every
file the simulator writes passes."""

from __future__ import annotations

from pathlib import Path

import pytest

from parr_codegen.calibration.virtual.bidirectional import measure_bidirectional, to_csv_bidirectional
from parr_codegen.calibration.measurements import read_measurements
from parr_codegen.calibration.passes import check_passes, first_bad_row
from parr_codegen.calibration.virtual.simulate import make_robot, measure, to_csv
from parr_codegen.errors import InputError
from parr_codegen.inputs.robot import load_robot

ROBOT = load_robot()
HEADER = "motion,pass,alpha_deg,beta_deg,gamma_deg,l1_stroke_mm,l2_stroke_mm"
OUT_AND_BACK = ["DO,a,1.0,0,0,1.875,1.875", "DO,a,2.0,0,0,3.75,3.75", "DO,a,3.0,0,0,5.625,5.625",
                "DO,a,2.2,0,0,3.75,3.75", "DO,a,1.2,0,0,1.875,1.875", "MIX,m,3.0,-4.0,2.5,1.0,-7.0",
                "MIX,m,-2.0,3.0,-1.0,-2.0,5.0", "MIX,m,3.0,-4.0,2.5,1.0,-7.0"]


def write(tmp_path: Path, rows: list[str]) -> Path:
    path = tmp_path / "m.csv"
    path.write_text("\n".join([HEADER] + rows) + "\n", encoding="utf-8")
    return path


def check(tmp_path: Path, rows: list[str]) -> None:
    check_passes(read_measurements(write(tmp_path, rows), ROBOT))


def test_out_and_back_passes_and_mix_loops_are_accepted(tmp_path: Path) -> None:
    check(tmp_path, OUT_AND_BACK)
    assert first_bad_row([1.0, 2.0, 2.0, 1.0]) is None and first_bad_row([1.0, 2.0]) is None


@pytest.mark.parametrize("rows, line, message", [
    ([f"DO,{k},{k + 1}.0,0,0,{1.875 * (k + 1)},{1.875 * (k + 1)}" for k in range(4)], 2, "row counter"),
    ([OUT_AND_BACK[k] for k in (0, 2, 4, 1)], 5, "shuffled"),
    (OUT_AND_BACK[2::-1], 3, "reversed"),
])
def test_broken_passes_name_the_file_the_pass_and_the_first_bad_line(tmp_path: Path, rows: list[str], line: int,
                                                                     message: str) -> None:
    with pytest.raises(InputError) as exc:
        check(tmp_path, rows)
    assert (exc.value.path, exc.value.line, exc.value.field) == (str(tmp_path / "m.csv"), line, "pass")
    assert "pass '" in exc.value.message and message in exc.value.message


def test_without_a_pass_column_nothing_is_checked(tmp_path: Path) -> None:
    path = tmp_path / "m.csv"
    path.write_text("motion,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm\nDO,2,0,3.75,3.75\nDO,1,0,1.875,1.875\n")
    check_passes(read_measurements(path, ROBOT))


@pytest.mark.parametrize("seed", [0, 1])
def test_every_simulated_protocol_passes(tmp_path: Path, seed: int) -> None:
    sim = make_robot(ROBOT, seed, 0.03)
    for run in (0, 1):
        for passes in (1, 2):
            bidir = to_csv_bidirectional(sim, measure_bidirectional(sim, passes, run), passes, run)
            (tmp_path / "b.csv").write_text(bidir)
            check_passes(read_measurements(tmp_path / "b.csv", ROBOT))
        (tmp_path / "p.csv").write_text(to_csv(sim, measure(sim, 3, run), 3, run))
        check_passes(read_measurements(tmp_path / "p.csv", ROBOT))
