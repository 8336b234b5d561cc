"""The bundled calibration (parr_codegen/data/calibration.toml) is the paper's, coefficient for coefficient.

The other tests measure the generated C against references that load the same calibration file as the generator,
so a transcription error there (a digit swap in IN l1, 0.0526 -> 0.0562) would pass all of them. Here the file is
held against the paper's own equations (13)-(18) and Table 8, bundled in parr_codegen/data/paper/.
"""

from __future__ import annotations

import pytest
from conftest import paper_array, paper_rows

from parr_codegen.inputs.calibration import BRANCHES, MOTION_SIGN, MOTIONS, load_calibration

CAL = load_calibration()
EQUATIONS = {(r["motion"], r["branch"]): r for r in paper_rows("error_polynomials.csv")}
#: the one domain the paper gives: DO, from neutral to the largest angle of Table 8 (section 4.1)
TABLE8_MAX_ALPHA = float(paper_array("table8_do_validation.csv")[:, 1].max())


def test_the_paper_has_one_equation_per_motion_and_branch_and_so_has_the_file() -> None:
    pairs = {(m, b) for m in MOTIONS for b in BRANCHES}
    assert set(EQUATIONS) == pairs
    assert {(p.motion, p.branch) for p in CAL.polynomials} == pairs
    assert len(CAL.polynomials) == len(pairs)


@pytest.mark.parametrize("motion,branch", sorted(EQUATIONS))
def test_every_coefficient_is_the_papers(motion: str, branch: str) -> None:
    row = EQUATIONS[(motion, branch)]
    poly = CAL.get(motion, branch)
    paper = tuple(float(c) for c in row["coefficients_high_to_low"].split())
    assert len(paper) == int(row["order"]) + 1
    assert poly.coefficients == paper, f"{motion} {branch}: file {poly.coefficients} != eq. {row['equation']} {paper}"
    assert poly.order == int(row["order"])
    assert poly.equation == row["equation"]


@pytest.mark.parametrize("motion,branch", sorted(EQUATIONS))
def test_every_domain_is_table8s_or_its_declared_mirror(motion: str, branch: str) -> None:
    """DO: 0 .. the largest alpha of Table 8, from the paper. PL, IN, EV: the paper gives none; the file assumes
    the same span on the motion's side of neutral and must say that it assumes it."""
    poly = CAL.get(motion, branch)
    span = (0.0, TABLE8_MAX_ALPHA) if MOTION_SIGN[motion] > 0 else (-TABLE8_MAX_ALPHA, 0.0)
    assert poly.domain_deg == span
    assert poly.domain_assumed is (motion != "DO")


def test_table8_starts_where_eq13_says() -> None:
    """The data files agree with each other: eq. 13 at Table 8's first angle is that row's l_yes - l_no."""
    alpha, l_no, l_yes = paper_array("table8_do_validation.csv")[0, 1:4]
    assert CAL.get("DO", "l1")(alpha) == pytest.approx(l_yes - l_no, abs=0.0015)
