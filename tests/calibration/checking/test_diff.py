"""The semantic calibration diff: every figure checked against an independently computed value.

The expected maxima come from closed forms (a constant offset, a monomial peaking at a domain edge, a parabola
peaking inside) or from a brute-force scan far denser than the module's grid, never from the module itself.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from parr_codegen.calibration.checking.diff import BELOW_ZERO, diff_calibrations, format_diff
from parr_codegen.inputs.calibration import Calibration, ErrorPolynomial
from parr_codegen.inputs.robot import Actuator, Robot, load_robot

DO_EDGE = 14.481   # the shipped DO domain's upper edge (Table 8), also the mirrored PL/IN/EV span


def with_poly(cal: Calibration, motion: str, branch: str, **changes: object) -> Calibration:
    """A copy of cal with one polynomial's fields replaced (coefficients, domain_deg)."""
    old = cal.get(motion, branch)
    new = dataclasses.replace(old, **changes)
    return dataclasses.replace(cal, polynomials=tuple(new if p is old else p for p in cal.polynomials))


def add_to_power(p: ErrorPolynomial, power: int, delta: float) -> tuple[float, ...]:
    """p's coefficients (highest first) with delta added to the coefficient of theta^power."""
    c = list(p.coefficients)
    c[p.order - power] += delta
    return tuple(c)


def piece(d, motion: str, branch: str):
    return next(p for p in d.pieces if p.motion == motion and p.branch == branch)


def axis(d, name: str, branch: str):
    return next(a for a in d.axes if a.axis == name and a.branch == branch)


def test_identical_calibrations_have_no_change(cal: Calibration, robot: Robot) -> None:
    d = diff_calibrations(cal, cal, robot)
    assert not any(p.changed for p in d.pieces)
    assert d.worst_um() == 0.0
    assert not d.exceeds(0.0)
    assert d.old_id == d.new_id == cal.content_id()


def test_constant_offset_in_um_and_pulses(cal: Calibration, robot: Robot) -> None:
    p = cal.get("IN", "l2")
    new = with_poly(cal, "IN", "l2", coefficients=add_to_power(p, 0, 0.010))
    d = diff_calibrations(cal, new, robot)
    pd = piece(d, "IN", "l2")
    assert [(c.power, c.old, c.new) for c in pd.coefficients] == [(0, p.coefficients[-1], p.coefficients[-1] + 0.010)]
    assert pd.max_change.um == pytest.approx(10.0, abs=1e-9)
    assert pd.max_change.angle_deg == 0.0                    # a constant offset: reported at the lowest angle
    assert pd.max_change.pulses == pytest.approx(0.010 * 100 / 1.875, abs=1e-9)
    assert axis(d, "beta", "l2").max_change.um == pytest.approx(10.0, abs=1e-9)
    for other in [("alpha", "l1"), ("alpha", "l2"), ("beta", "l1")]:
        assert axis(d, *other).max_change.mm == 0.0
    assert d.new_id != d.old_id
    assert d.exceeds(9.99) and not d.exceeds(10.01)


def test_leading_coefficient_change_peaks_at_domain_edge(cal: Calibration, robot: Robot) -> None:
    p = cal.get("DO", "l1")
    d = diff_calibrations(cal, with_poly(cal, "DO", "l1", coefficients=add_to_power(p, 5, 1e-6)), robot)
    mc = piece(d, "DO", "l1").max_change
    assert mc.mm == pytest.approx(1e-6 * DO_EDGE**5, rel=1e-12)
    assert mc.angle_deg == DO_EDGE


def test_interior_peak_is_found_exactly_not_on_the_grid(cal: Calibration, robot: Robot) -> None:
    """d(theta) = e * theta * (EDGE - theta) peaks at EDGE/2 = 7.2405 deg, which no 0.01-deg grid point hits."""
    e = 1e-3
    p = cal.get("DO", "l2")
    coeffs = add_to_power(dataclasses.replace(p, coefficients=add_to_power(p, 2, -e)), 1, e * DO_EDGE)
    d = diff_calibrations(cal, with_poly(cal, "DO", "l2", coefficients=coeffs), robot)
    mc = piece(d, "DO", "l2").max_change
    assert mc.angle_deg == pytest.approx(DO_EDGE / 2, abs=1e-9)
    assert mc.mm == pytest.approx(e * DO_EDGE**2 / 4, rel=1e-9)


def test_order_change_aligns_powers(cal: Calibration, robot: Robot) -> None:
    p = cal.get("PL", "l1")
    new = with_poly(cal, "PL", "l1", coefficients=(1e-5, *p.coefficients))
    pd = piece(diff_calibrations(cal, new, robot), "PL", "l1")
    assert (pd.old.order, pd.new.order) == (2, 3)
    assert [(c.power, c.old, c.new) for c in pd.coefficients] == [(3, 0.0, 1e-5)]
    assert pd.max_change.mm == pytest.approx(1e-5 * DO_EDGE**3, rel=1e-12)
    assert pd.max_change.angle_deg == -DO_EDGE


def test_domain_shrink_moves_the_held_region(cal: Calibration, robot: Robot) -> None:
    """Same polynomial, DO domain 0..10: no change on the common domain, but beyond 10 deg the new
    calibration holds dl(10) where the old one followed the polynomial up to 14.481 and held from there."""
    new = with_poly(with_poly(cal, "DO", "l1", domain_deg=(0.0, 10.0)), "DO", "l2", domain_deg=(0.0, 10.0))
    d = diff_calibrations(cal, new, robot)
    pd = piece(d, "DO", "l1")
    assert pd.changed and pd.coefficients == ()
    assert pd.common_domain == (0.0, 10.0) and pd.max_change.mm == 0.0
    coeffs = cal.get("DO", "l1").coefficients
    t = np.linspace(0.0, 30.0, 3_000_001)          # 1e-5 deg: a scan 1000x denser than the module's grid
    brute = np.max(np.abs(np.polyval(coeffs, np.clip(t, 0.0, DO_EDGE)) - np.polyval(coeffs, np.clip(t, 0.0, 10.0))))
    for branch in ("l1", "l2"):       # DO's two branches share one polynomial, so also one domain
        got = axis(d, "alpha", branch).max_change.mm
        assert brute - 1e-12 <= got <= brute + 1e-6


def test_pl_change_peaking_at_neutral_uses_the_limit_from_below(cal: Calibration, robot: Robot) -> None:
    """d = e (theta + EDGE) on the PL piece is largest as theta -> 0-; at theta = 0 itself DO is commanded."""
    e = 1e-4
    p = cal.get("PL", "l2")
    coeffs = add_to_power(dataclasses.replace(p, coefficients=add_to_power(p, 1, e)), 0, e * DO_EDGE)
    d = diff_calibrations(cal, with_poly(cal, "PL", "l2", coefficients=coeffs), robot)
    for mc in (axis(d, "alpha", "l2").max_change, piece(d, "PL", "l2").max_change):
        assert mc.mm == pytest.approx(e * DO_EDGE, rel=1e-12)
        assert mc.angle_deg == BELOW_ZERO
    assert "at alpha = -0.0000 deg" in format_diff(d, "old.toml", "new.toml", 0.0)
    old_step, new_step = axis(d, "alpha", "l2").step_mm
    assert old_step == pytest.approx(-0.136 - -1.1415, abs=1e-12)     # eq. 13 at 0 minus eq. 14 at 0 (docs/mathematics.md)
    assert new_step - old_step == pytest.approx(-e * DO_EDGE, rel=1e-9)
    assert axis(d, "alpha", "l1").step_mm[0] == axis(d, "alpha", "l1").step_mm[1] == old_step
    assert new_dl_at_zero_unchanged(cal, with_poly(cal, "PL", "l2", coefficients=coeffs))


def new_dl_at_zero_unchanged(old: Calibration, new: Calibration) -> bool:
    return bool(old.correction("alpha", "l2", 0.0) == new.correction("alpha", "l2", 0.0))


def test_disjoint_domains_have_no_common_domain_but_still_gate(cal: Calibration, robot: Robot) -> None:
    old = with_poly(with_poly(cal, "IN", "l1", domain_deg=(0.0, 5.0)), "IN", "l2", domain_deg=(0.0, 5.0))
    new = with_poly(with_poly(cal, "IN", "l1", domain_deg=(6.0, DO_EDGE)), "IN", "l2", domain_deg=(6.0, DO_EDGE))
    d = diff_calibrations(old, new, robot)
    pd = piece(d, "IN", "l1")
    assert pd.common_domain is None and pd.max_change is None
    assert "no common domain" in format_diff(d, "old.toml", "new.toml", 0.0)
    assert d.exceeds(0.0)


def test_pulses_follow_the_robot_file(cal: Calibration, robot: Robot) -> None:
    p = cal.get("EV", "l1")
    new = with_poly(cal, "EV", "l1", coefficients=add_to_power(p, 0, -0.003))
    fine = dataclasses.replace(robot, actuator=Actuator(robot.actuator.stroke_mm, 400, 1.875))
    mc_std = piece(diff_calibrations(cal, new, robot), "EV", "l1").max_change
    mc_fine = piece(diff_calibrations(cal, new, fine), "EV", "l1").max_change
    assert mc_std.pulses == pytest.approx(0.003 * 100 / 1.875, rel=1e-9)
    assert mc_fine.pulses == pytest.approx(4 * mc_std.pulses, rel=1e-12)


def test_report_names_the_piece_power_and_figures(cal: Calibration, robot: Robot) -> None:
    p = cal.get("IN", "l2")
    new = with_poly(cal, "IN", "l2", coefficients=add_to_power(p, 0, 0.010))
    text = format_diff(diff_calibrations(cal, new, robot), "old.toml", "new.toml", 0.0)
    assert "IN l2: order 3 -> 3" in text
    assert "theta^0: 0.4266 -> 0.4366 mm" in text
    assert "10.000 um = 0.5333 pulses" in text
    assert f"0x{cal.content_id():08X} -> 0x{new.content_id():08X}" in text
    assert "IN l1: unchanged" in text
    assert "exceeds the tolerance of 0 um" in text


def test_actuator_calibrations_are_compared_along_the_exercise_cycles() -> None:
    from parr_codegen.calibration.virtual.cycles import PATHS
    from parr_codegen.models.hysteresis import ActuatorHysteresis, PIOperator
    from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, Calibration, load_calibration

    paper = load_calibration(DEFAULT_CALIBRATION)

    def with_gain(gain: float) -> Calibration:
        acts = tuple(ActuatorHysteresis(leg, PIOperator(gain, (0.3,), (0.9,)), (1.0, 0.0), (-40.0, 40.0),
                                        (-40.0, 40.0)) for leg in ("l1", "l2"))
        return Calibration(paper.polynomials, actuators=acts)

    robot = load_robot()
    assert diff_calibrations(paper, paper, robot).cycles == ()          # two paper calibrations: as before
    d = diff_calibrations(with_gain(0.1), with_gain(0.2), robot)
    assert [c.path for c in d.cycles] == [p for p in PATHS for _ in range(2)]
    # a larger gain takes up the same slack with a smaller command step: the change is largest at a reversal
    assert all(c.max_change.mm > 0.1 for c in d.cycles) and d.worst_um() == max(c.max_change.um for c in d.cycles)
    assert diff_calibrations(with_gain(0.1), with_gain(0.1), robot).worst_um() == 0.0


def test_a_shrunk_identified_range_changes_the_commands_as_the_firmware_holds_them() -> None:
    """A range typed in cm instead of mm (4 instead of 40): parr_ik_track holds h^-1's stroke-dependent part at the
    range's edge beyond it, so the commands along the cycles change, and the diff must say so (it compares what
    each firmware commands, ActuatorHysteresis.commands with its hold)."""
    from parr_codegen.models.hysteresis import ActuatorHysteresis, PIOperator
    from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, Calibration, load_calibration

    paper = load_calibration(DEFAULT_CALIBRATION)

    def with_range(edge: float) -> Calibration:
        acts = tuple(ActuatorHysteresis(leg, PIOperator(0.1, (0.3,), (0.9,)), (0.002, 1.0, 0.0), (-edge, edge),
                                        (-edge, edge)) for leg in ("l1", "l2"))
        return Calibration(paper.polynomials, actuators=acts)

    robot = load_robot()
    d = diff_calibrations(with_range(40.0), with_range(4.0), robot)
    # h(v) = v + 0.002 v^2: held at 4 mm instead of followed to ~30 mm, c = h^-1 - id differs by ~1.7 mm there
    assert d.worst_um() > 500.0, d.worst_um()
    assert diff_calibrations(with_range(40.0), with_range(40.0), robot).worst_um() == 0.0
