"""Calibration file: the paper's polynomials with domains, validation, deterministic writing, content id."""

from __future__ import annotations

import dataclasses

import pytest
from conftest import variant_file

from parr_codegen.codegen.lowering import ANGLE_FRAC_BITS
from parr_codegen.errors import InputError
from parr_codegen.inputs.calibration import (
    DEFAULT_CALIBRATION,
    MIN_DOMAIN_DEG,
    calibration_to_toml,
    check_calibration,
    load_calibration,
)


def test_default_has_every_motion_and_branch(cal):
    assert {(p.motion, p.branch) for p in cal.polynomials} == {(m, b) for m in ("DO", "PL", "IN", "EV")
                                                             for b in ("l1", "l2")}
    # eq. 13 at alpha = 0.748 deg is 0.5515 mm (Table 8, first row, l_yes - l_no)
    assert cal.get("DO", "l1")(0.748) == pytest.approx(0.5515, abs=5e-5)
    assert cal.get("DO", "l1").domain_deg == (0.0, 14.481) and not cal.get("DO", "l1").domain_assumed
    assert all(cal.get(m, b).domain_assumed for m in ("PL", "IN", "EV") for b in ("l1", "l2"))


def test_orders_match_the_paper(cal):
    orders = {(p.motion, p.branch): p.order for p in cal.polynomials}
    assert orders == {("DO", "l1"): 5, ("DO", "l2"): 5, ("PL", "l1"): 2, ("PL", "l2"): 2,
                      ("IN", "l1"): 3, ("EV", "l1"): 2, ("IN", "l2"): 3, ("EV", "l2"): 2}


def test_correction_is_held_outside_the_domain(cal):
    do = cal.get("DO", "l1")
    assert cal.correction("alpha", "l1", 30.0) == pytest.approx(do(14.481))
    assert cal.correction("alpha", "l1", -45.0) == pytest.approx(cal.get("PL", "l1")(-14.481))
    assert cal.correction("alpha", "l1", 0.0) == pytest.approx(do(0.0))   # theta = 0 belongs to DO


def _variant(tmp_path, old: str, new: str):
    return variant_file(tmp_path, DEFAULT_CALIBRATION, old, new)


@pytest.mark.parametrize("old, new, words", [
    ('motion = "EV"\nbranch = "l2"', 'motion = "EV"\nbranch = "l3"', "unknown branch"),
    ('motion = "EV"\nbranch = "l2"', 'motion = "XX"\nbranch = "l2"', "unknown motion"),
    ('motion = "EV"\nbranch = "l2"', 'motion = "EV"\nbranch = "l1"', "given more than once"),
    ("domain_deg = [0.0, 14.481]", "domain_deg = [-1.0, 14.481]", "crosses neutral"),
    ("coefficients = [-0.0035, 0.0106, -1.1415]", "coefficients = [-0.0035, nan, -1.1415]", "finite"),
    ('equation = "13"', 'equation = "13"\ncolour = 1', "unknown key"),
])
def test_bad_calibration_is_rejected(tmp_path, old, new, words):
    with pytest.raises(InputError) as exc:
        load_calibration(_variant(tmp_path, old, new))
    assert "calibration.toml" in str(exc.value) and words in str(exc.value), str(exc.value)


DO_L1_COEFFS = "coefficients = [1.4469e-4, -0.0056, 0.0781, -0.4739, 1.2322, -0.136]"
DOMAIN = "domain_deg = [0.0, 14.481]"      # first occurrence: DO l1 (polynomial[1] as a user counts)


def _line_of(path, text: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if text in line)


@pytest.mark.parametrize("old, new, at, field, words", [
    # a DO domain beyond the MAW's 30 deg
    (DOMAIN, "domain_deg = [0.0, 40.0]", "[0.0, 40.0]", "polynomial[1].domain_deg",
     "DO l1: domain [0, 40] deg leaves the MAW of alpha, [-45, 30] deg (robot.toml)"),
    ("domain_deg = [-14.481, 0.0]", "domain_deg = [-45.5, 0.0]", "[-45.5, 0.0]", "polynomial[3].domain_deg",
     "PL l1: domain [-45.5, 0] deg leaves the MAW of alpha"),
    ("domain_deg = [-14.481, 0.0]", "domain_deg = [-14.481, 0.5]", "[-14.481, 0.5]", "polynomial[3].domain_deg",
     "PL angles are <= 0 (alpha); domain [-14.481, 0.5] deg crosses neutral"),
    (DOMAIN, "domain_deg = [0.0, 0.0005]", "[0.0, 0.0005]", "polynomial[1].domain_deg", "narrower than 0.001 deg"),
    (DOMAIN, "domain_deg = [3.0, 3.0]", "[3.0, 3.0]", "polynomial[1].domain_deg", "min < max"),
    # a 1e30 coefficient, which diff used to accept
    (DO_L1_COEFFS, "coefficients = [1e30, -0.0056, 0.0781, -0.4739, 1.2322, -0.136]", "[1e30,",
     "polynomial[1].coefficients", "DO l1: |dl| reaches 6.3"),
    # l1 and l2 domains differ: reported at the later of the two, naming the other with its line
    (DOMAIN, "domain_deg = [0.0, 10.0]", DOMAIN, "polynomial[2].domain_deg",
     "DO l2: domain [0, 14.481] deg differs from DO l1's [0, 10] deg (polynomial[1].domain_deg, line 19)"),
    ('motion = "EV"\nbranch = "l2"', 'motion = "EV"\nbranch = "l1"', 'motion = "EV"', "polynomial[8].branch",
     "EV l1: given more than once (first as polynomial[6])"),
    ("coefficients = [-0.0035, 0.0106, -1.1415]", 'coefficients = "x"', 'coefficients = "x"',
     "polynomial[3].coefficients", "expected an array of numbers"),
    ("coefficients = [-0.0035, 0.0106, -1.1415]", 'coefficients = [-0.0035, true, -1.1415]', "true",
     "polynomial[3].coefficients[2]", "expected a number, got True"),
    ("coefficients = [-0.0035, 0.0106, -1.1415]", 'coefficients = [-0.0035, "0.0106", -1.1415]', '"0.0106"',
     "polynomial[3].coefficients[2]", "expected a number, got the string '0.0106' (drop the quotes)"),
])
def test_semantic_errors_name_file_line_and_user_key(tmp_path, old, new, at, field, words):
    path = _variant(tmp_path, old, new)
    if "EV" in at:      # the duplicate: the second of the two EV tables
        expected_line = [i for i, ln in enumerate(path.read_text().splitlines(), 1) if 'branch = "l1"' in ln][-1]
    else:
        expected_line = _line_of(path, at)
    with pytest.raises(InputError) as exc:
        load_calibration(path)
    assert str(exc.value).startswith(f"{path}:{expected_line}: field '{field}': "), str(exc.value)
    assert words in str(exc.value), str(exc.value)


def test_domains_may_touch_neutral_and_the_maw_edges(robot):
    """Inclusive rules: every bundled domain touches 0, and a MAW of exactly +-14.481 deg still holds them."""
    tight = dataclasses.replace(robot, limits_deg={"alpha": (-14.481, 14.481), "beta": (-14.481, 14.481),
                                                   "gamma": (-1.0, 1.0)})
    cal = load_calibration(DEFAULT_CALIBRATION, tight)
    assert {p.domain_deg for p in cal.polynomials} == {(0.0, 14.481), (-14.481, 0.0)}
    nudged = dataclasses.replace(tight, limits_deg={**tight.limits_deg, "beta": (-14.481, 14.48)})
    with pytest.raises(InputError, match=r"IN l1: domain \[0, 14.481\] deg leaves the MAW of beta"):
        load_calibration(DEFAULT_CALIBRATION, nudged)


def test_a_correction_beyond_the_stroke_is_refused(tmp_path):
    """Eq. 13 on [0, 30] deg (the MAW's whole DO side) reaches +699 mm: the extrapolation hazard, refused."""
    path = _variant(tmp_path, DOMAIN, "domain_deg = [0.0, 30.0]")
    with pytest.raises(InputError, match=r"DO l1: \|dl\| reaches 698.98\d* mm at 30 deg .* actuator.max_correction_mm = 5 mm"):
        load_calibration(path)


def test_the_correction_limit_is_the_robots_max_correction(tmp_path, robot):
    """Eq. 13 on [0, 18] deg reaches 9.5 mm: far inside the 150 mm stroke (accepted before), beyond the robot's
    5 mm; a robot that allows 10 mm accepts it."""
    path = _variant(tmp_path, DOMAIN, "domain_deg = [0.0, 18.0]")
    with pytest.raises(InputError, match=r"DO l1: \|dl\| reaches 9.515\d* mm at 18 deg inside the domain, more "
                                         r"than actuator.max_correction_mm = 5 mm \(robot.toml\)"):
        load_calibration(path, robot)
    loose = dataclasses.replace(robot, actuator=dataclasses.replace(robot.actuator, max_correction_mm=10.0))
    with pytest.raises(InputError, match="DO l2"):       # l1 passes; l2 keeps the shipped domain, now different
        load_calibration(path, loose)


def test_the_maw_is_the_given_robots(tmp_path, robot):
    """The same file passes with the bundled robot and fails with one whose MAW ends before the DO domain."""
    small = dataclasses.replace(robot, limits_deg={**robot.limits_deg, "alpha": (-45.0, 12.0)})
    with pytest.raises(InputError, match=r"DO l1: domain \[0, 14.481\] deg leaves the MAW of alpha, \[-45, 12\]"):
        load_calibration(DEFAULT_CALIBRATION, small)
    cal = load_calibration(DEFAULT_CALIBRATION, robot)
    with pytest.raises(InputError, match="leaves the MAW"):     # the same rule in memory, e.g. from lowering
        check_calibration(cal, small)


def test_min_domain_holds_an_angle_of_the_firmware():
    assert MIN_DOMAIN_DEG >= 2.0 ** -ANGLE_FRAC_BITS


def test_round_trip_and_content_id(tmp_path, cal):
    text = calibration_to_toml(cal, "written by a test")
    assert calibration_to_toml(cal, "written by a test") == text          # deterministic
    path = tmp_path / "again.toml"
    path.write_text(text)
    again = load_calibration(path)
    assert again.polynomials == cal.polynomials
    assert again.content_id() == cal.content_id()                          # formatting does not count
    p0 = dataclasses.replace(cal.polynomials[0], coefficients=(1.0,) + cal.polynomials[0].coefficients[1:])
    changed = dataclasses.replace(cal, polynomials=(p0,) + cal.polynomials[1:])
    assert changed.content_id() != cal.content_id()


def test_a_table_pasted_twice_is_named_by_its_own_index(tmp_path):
    text = DEFAULT_CALIBRATION.read_text()
    last = text[text.rindex("[[polynomial]]"):]
    path = tmp_path / "calibration.toml"
    path.write_text(text + "\n" + last)
    with pytest.raises(InputError) as exc:
        load_calibration(path)
    line = [i for i, ln in enumerate(path.read_text().splitlines(), 1) if ln.startswith("branch")][-1]
    assert str(exc.value).startswith(f"{path}:{line}: field 'polynomial[9].branch': EV l2: given more than once "
                                     "(first as polynomial[8])"), str(exc.value)


def test_max_abs_is_the_true_maximum(cal):
    """max |dl| over a domain (the stroke rule's figure) against a scan 1000x denser than its grid."""
    import numpy as np

    from parr_codegen.inputs.calibration import ErrorPolynomial, max_abs
    rng = np.random.default_rng(5)
    polys = list(cal.polynomials) + [ErrorPolynomial("DO", "l1", tuple(rng.normal(0, 1, 6) * 10.0 ** -np.arange(6)[::-1]),
                                                     (0.0, 14.0)) for _ in range(20)]
    for p in polys:
        lo, hi = p.domain_deg
        t = np.linspace(lo, hi, 257_001)
        brute = float(np.max(np.abs(p(t))))
        worst, at = max_abs(p, lo, hi)
        assert brute <= worst <= brute * (1 + 1e-9) + 1e-12 and abs(p(at)) == pytest.approx(worst)


@pytest.mark.parametrize("cell, hint", [('"0.0106"', True), ('"abc"', False)])
def test_a_string_for_a_number_gets_the_quotes_hint_only_when_it_is_a_number(tmp_path, cell, hint):
    path = _variant(tmp_path, "coefficients = [-0.0035, 0.0106, -1.1415]", f"coefficients = [-0.0035, {cell}, -1.1415]")
    with pytest.raises(InputError, match=f"expected a number, got the string '{cell[1:-1]}'") as exc:
        load_calibration(path)
    assert ("drop the quotes" in str(exc.value)) == hint
