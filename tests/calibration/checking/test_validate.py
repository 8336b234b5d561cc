"""Section 4 of the paper: the Table 8 computation, checked against Table 8 itself."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import paper_rows

from parr_codegen.calibration.measurements import read_measurements
from parr_codegen.calibration.checking.validate import overall, reduction_pct, rows_text, summary_text, validate
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import load_robot
from parr_codegen.kinematics.reference import home_length, ik_lengths

ROBOT = load_robot()
CAL = load_calibration()
TOLERANCE_MM = 0.0015          # the table prints 3 decimals (docs/mathematics.md)


def table8_rows() -> list[dict[str, str]]:
    return paper_rows("table8_do_validation.csv")


def table8_as_measurements(tmp_path: Path) -> Path:
    """Table 8 in the measurement format: motion DO, alpha as measured, beta 0, l1 = l2 = dl_ref."""
    text = "motion,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm\n"
    text += "".join(f"DO,{r['alpha_deg']},0,{r['dl_ref_mm']},{r['dl_ref_mm']}\n" for r in table8_rows())
    path = tmp_path / "table8.csv"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("column", ["l_no", "l_yes", "err_no", "err_yes"])
def test_reproduces_table8(tmp_path: Path, column: str) -> None:
    results = validate(read_measurements(table8_as_measurements(tmp_path), ROBOT), ROBOT, CAL)
    assert [(r.motion, r.branch) for r in results] == [("DO", "l1"), ("DO", "l2")]
    expected = np.array([float(r[f"{column}_mm"]) for r in table8_rows()])
    for r in results:                       # l1 == l2 in DO: both branches reproduce the one printed column
        assert np.max(np.abs(getattr(r, column) - expected)) <= TOLERANCE_MM
    assert not results[0].outside_domain.any()


def test_summary_is_the_mean_absolute_error_and_its_reduction(tmp_path: Path) -> None:
    results = validate(read_measurements(table8_as_measurements(tmp_path), ROBOT), ROBOT, CAL)
    r = results[0]
    rows = table8_rows()
    before = np.mean([abs(float(x["err_no_mm"])) for x in rows])
    after = np.mean([abs(float(x["err_yes_mm"])) for x in rows])
    assert r.mean_abs_no == pytest.approx(before, abs=TOLERANCE_MM)
    assert r.mean_abs_yes == pytest.approx(after, abs=TOLERANCE_MM)
    assert r.reduction_pct == pytest.approx(100 * (1 - r.mean_abs_yes / r.mean_abs_no), rel=1e-12)
    assert overall(results, "l1") == pytest.approx((r.mean_abs_no, r.mean_abs_yes, r.reduction_pct))
    text = summary_text(results)
    assert f"{r.mean_abs_no:.4f}" in text and f"{r.reduction_pct:.2f} %" in text


def test_every_motion_and_branch_uses_its_own_polynomial_and_flags_the_domain(tmp_path: Path) -> None:
    path = tmp_path / "v.csv"
    path.write_text("motion,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm\n"
                    "PL,-5,0,-9.6,-9.6\nIN,0,4,-8,8.5\nEV,0,-20,25,-22\n", encoding="utf-8")
    results = validate(read_measurements(path, ROBOT), ROBOT, CAL)
    assert [(r.motion, r.branch) for r in results] == [("PL", "l1"), ("PL", "l2"), ("IN", "l1"), ("IN", "l2"),
                                                       ("EV", "l1"), ("EV", "l2")]
    for r in results:
        poly = CAL.get(r.motion, r.branch)
        angles = {"PL": (-5.0, 0.0), "IN": (0.0, 4.0), "EV": (0.0, -20.0)}[r.motion]
        l_no = (ik_lengths(ROBOT, *angles) - home_length(ROBOT))[int(r.branch[1]) - 1]
        assert r.l_no[0] == pytest.approx(l_no, abs=1e-12)
        held = float(np.clip(r.theta_deg[0], *poly.domain_deg))
        assert r.l_yes[0] - r.l_no[0] == pytest.approx(poly(held), abs=1e-12)
        assert bool(r.outside_domain[0]) == (r.motion == "EV")       # -20 deg is beyond the EV domain's -14.481


def test_rows_text_is_table8_row_by_row(tmp_path: Path) -> None:
    """Every motion, branch and row: commanded stroke, angle, l_no, l_yes, err_no, err_yes, as the paper lays it out."""
    path = table8_as_measurements(tmp_path)
    results = validate(read_measurements(path, ROBOT), ROBOT, CAL)
    lines = rows_text(results).splitlines()
    assert lines[0].split() == ["motion", "branch", "commanded", "(mm)", "angle", "(deg)", "l_no", "(mm)", "l_yes",
                                "(mm)", "err_no", "(mm)", "err_yes", "(mm)", "line"]
    rows = table8_rows()
    assert len(lines) == 1 + 2 * len(rows)                      # l1 and l2, nothing outside the domain: no legend
    for k, (printed, line) in enumerate(zip(rows, lines[1:])):
        cells = line.split()
        assert cells[:2] == ["DO", "l1"] and int(cells[-1]) == k + 2          # line 1 is the header
        got = [float(x) for x in cells[2:8]]
        want = [float(printed[c]) for c in ("dl_ref_mm", "alpha_deg", "l_no_mm", "l_yes_mm", "err_no_mm", "err_yes_mm")]
        assert got == pytest.approx(want, abs=TOLERANCE_MM)


def test_rows_outside_the_domain_are_marked(tmp_path: Path) -> None:
    path = tmp_path / "v.csv"
    path.write_text("motion,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm\nEV,0,-20,25,-22\nEV,0,-5,6,-5\n",
                    encoding="utf-8")
    lines = rows_text(validate(read_measurements(path, ROBOT), ROBOT, CAL)).splitlines()
    assert [l.endswith(" *") for l in lines[1:5]] == [True, False, True, False]      # -20 deg lies beyond -14.481
    assert lines[5].startswith("* outside the polynomial's domain")


def test_reduction_is_one_formula() -> None:
    assert reduction_pct(1.0024, 0.1545) == pytest.approx(84.587, abs=1e-3)
    assert reduction_pct(0.5, 0.75) == pytest.approx(-50.0)                     # calibration made it worse
    assert np.isnan(reduction_pct(0.0, 0.0))
