"""Calibration file: the paper's polynomials with domains, validation, deterministic writing, content id."""

from __future__ import annotations

import dataclasses

import pytest
from conftest import variant_file

from parr_codegen.errors import InputError
from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, calibration_to_toml, load_calibration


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
