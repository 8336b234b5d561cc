"""Each kernel's approximation error, verified rigorously by interval arithmetic (evidence.approx_check, mpmath.iv)
on the polynomial the IR holds, on the bundled robot and on the other robot files of tests/robot_variants.py.

Independent of approx.approximation_error (sampling plus the h^2/8 remainder). Each kernel's claimed error must
hold the rigorous sup (sound), must not exceed it by more than the sampling method's own slack (tight), and must
be carried into the error bound of the kernel's output op (so into PARR_ERROR_BOUND_*)."""

from __future__ import annotations

import mpmath
import pytest
from mpmath import iv
from robot_variants import ROBOTS, write_robot

from parr_codegen.codegen.generate import design
from parr_codegen.evidence import approx_check
from parr_codegen.evidence.approx_check import enclose_sup
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import DEFAULT_ROBOT, load_robot
from parr_codegen.kinematics.symbolic import derive


@pytest.fixture(scope="module", params=["bundled", *sorted(ROBOTS)])
def case(request, tmp_path_factory):
    """(robot, calibration, lowered design) for one robot file."""
    path = DEFAULT_ROBOT if request.param == "bundled" else write_robot(request.param, tmp_path_factory.mktemp("r"))
    robot, cal = load_robot(path), load_calibration()
    return robot, cal, design(robot, cal)


def assert_sound_and_tight(check: approx_check.Check, magnitude: float) -> None:
    """rigorous upper (within 1/256 of the true sup) <= claim, and the claim is not loose: the generator's bound
    is a grid's max plus an h^2/8 term its grid keeps within 1/64 of that max, plus a float64 allowance of 1e-13
    (|f| + 1); the only other slack is float64's rounding of the samples."""
    assert check.ok, f"{check.kernel}: rigorous {check.rigorous:.6g} > claimed {check.claimed:.6g}"
    slack = check.rigorous / 64 + 1e-13 * (magnitude + 1.0) + 8 * 2.0**-52 * (magnitude + 1.0)
    assert check.claimed <= check.rigorous + slack, f"{check.kernel}: claimed {check.claimed:.6g}: too loose"


def test_enclosure_is_sound_and_tight():
    """On cases with a known error: p = 0 approximating sin on [0, 1] (sup |e| = sin 1, at the end), and
    p = t approximating sin on [-1, 1] (sup |e| = 1 - sin 1, at both ends)."""
    fs = (iv.sin, iv.cos, lambda t: -iv.sin(t), lambda t: -iv.cos(t))
    zero = lambda t: [iv.mpf(0)] * 4   # noqa: E731
    ident = lambda t: t                # noqa: E731
    for p, lo, truth in ((zero, 0.0, mpmath.sin(1)), (ident, -1.0, 1 - mpmath.sin(1))):
        low, up = enclose_sup(fs, p, lo, 1.0)
        assert low <= float(truth) <= up <= float(truth) * (1 + 1 / 256)


def test_sin_cos_kernels(case):
    piece = case[2].function("parr_ik").pieces[0]
    checks = approx_check.sin_cos_checks("parr_ik", piece)
    assert len(checks) == 6
    for c in checks:
        assert_sound_and_tight(c, 1.0)


def test_sqrt_table_every_segment(case):
    """The square-root table: each segment against its own claimed bound, on its exact local-variable range; the
    two legs' kernels carry the largest."""
    piece = case[2].function("parr_ik").pieces[0]
    (table,) = piece.tables
    checks = approx_check.table_checks("parr_ik", piece, table)
    assert len(checks) == table.n_segments + 4   # every segment; per leg, the largest carried and the Lipschitz
    magnitude = max(abs(c) for row in table.rows for c in row) * 2.0**-table.out_frac
    for c in checks[:table.n_segments]:
        assert_sound_and_tight(c, magnitude)
    assert all(c.ok for c in checks[table.n_segments:])


def test_single_axis_piece_kernels(case):
    """Each piece of parr_ik_dopl/_inev: l_i(theta) = sqrt(l_i^2(theta)) + dl_i(theta, or held), from the robot
    and the calibration afresh (SymPy, differentiated three times, evaluated in interval arithmetic)."""
    robot, cal, lowered = case
    deriv = derive(robot)
    checked = 0
    for fn in ("parr_ik_dopl", "parr_ik_inev"):
        for piece in lowered.function(fn).pieces:
            checks = approx_check.single_axis_checks(fn, piece, deriv, cal)
            assert len(checks) == len(piece.kernels) >= 1
            for c, k in zip(checks, piece.kernels):
                assert c.covers == (k.output,)
                assert_sound_and_tight(c, max(abs(x) for x in k.poly) * len(k.poly))
                checked += 1
    assert checked >= 8


def test_l_squared_polynomial(case):
    """parr_ik's E +- O against the robot's exact l^2: the rounded constants and the fused phases' residuals are
    within what the bound carries for them, and not far below it (the residual bound is a sum of |terms|)."""
    robot, _, lowered = case
    piece = lowered.function("parr_ik").pieces[0]
    checks = approx_check.polynomial_checks("parr_ik", piece, derive(robot))
    assert [c.kernel.split(" ")[0] for c in checks] == ["t_l1", "t_l2"]
    for c in checks:
        assert c.ok, c
        assert c.rigorous > 0 and c.covers


def test_h_inverse_kernels(robot, bidirectional_calibration):
    """Sound, and tight within 1/32: the generator bounds the kernel on the true y's range (the clamped range
    widened by y's error), the check on the values the C gives it, so the claim may exceed the sampling slack."""
    cal = load_calibration(bidirectional_calibration[1], robot)
    checks = approx_check.h_inverse_checks(design(robot, cal), cal)
    assert cal.servo is not None   # the simulated run calibrates the servo too: its kernel is checked like a leg's
    assert len(checks) == 6   # per channel (l1, l2, servo): the approximation, the Lipschitz constant
    assert [c.piece for c in checks[0::2]] == ["l1 h^-1 kernel", "l2 h^-1 kernel", "servo h^-1 kernel"]
    for c in checks[0::2]:
        assert c.ok and c.claimed <= c.rigorous * (1 + 1 / 32), c
    assert all(c.ok for c in checks[1::2])
