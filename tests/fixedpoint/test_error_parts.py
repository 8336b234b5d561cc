"""The split of every op's error into rounding and approximation (fixedpoint.error_parts) adds no claim of its
own: the two parts sum to the IR's bound at every op, on the bundled design and on an actuator model; and the
stages end where a kernel reads its input's fixed value. The IR computes err by the same rules, so the signed rules
are also checked on their own: a floor's interval, a difference of floors, a negative constant, each against
exact rational arithmetic on the C's integers where it has a value; and every interval holds 0."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from parr_codegen.codegen.generate import design
from parr_codegen.fixedpoint.error_parts import goals, split, stage_ops
from parr_codegen.fixedpoint.ir import Builder
from parr_codegen.fixedpoint.ops import Kind
from parr_codegen.inputs.calibration import load_calibration


def _sequences(low):
    seqs = [(f"{f.name} {p.label}", list(p.ops), list(p.outputs)) for f in low.functions for p in f.pieces]
    if low.track is not None:
        seqs += [(f"track {leg.branch}", list(leg.kernel_ops), [leg.kernel_output])
                 for leg in low.track.legs if leg.kernel_ops]
    return seqs


@pytest.fixture(scope="module")
def actuator_design(robot, bidirectional_calibration):
    return design(robot, load_calibration(bidirectional_calibration[1], robot))


@pytest.mark.parametrize("which", ["bundled", "actuator"])
def test_parts_sum_to_the_bound(which, lowered, actuator_design):
    low = lowered if which == "bundled" else actuator_design
    checked = 0
    for where, ops, _ in _sequences(low):
        parts = split(ops)
        for op in ops:
            p = parts[op.name]
            assert p.rounding >= 0 and p.approximation >= 0
            assert math.isclose(p.total, op.err, rel_tol=1e-12, abs_tol=1e-300), (where, op.name, p, op.err)
            checked += 1
    assert checked > 100


def test_parr_ik_stages(lowered):
    """parr_ik: l^2 in one stage per leg (ending at t_l1, t_l2), then the table per leg from its local variable."""
    piece = lowered.function("parr_ik").pieces[0]
    ops = list(piece.ops)
    gs = goals(ops, list(piece.outputs))
    assert gs == ["t_l1", "t_l2", *piece.outputs]
    table_stage = stage_ops(ops, piece.outputs[0])
    assert {op.kind for op in table_stage} <= {Kind.SEG_INDEX, Kind.SEG_LOCAL, Kind.LOAD, Kind.MUL, Kind.ADD}
    assert "t_l1" not in {op.name for op in table_stage}   # the table reads t_l1's fixed value
    parts = split(ops)
    out = piece.outputs[0]
    # the rounding of l^2 enters the length through the square root's Lipschitz constant, as approximation
    assert parts[out].rounding < parts["t_l1"].rounding * next(op.lipschitz for op in ops if op.name == out)


def test_override_recomposes(lowered):
    """A proven rounding bound in place of a claim moves the composed total by that much through the kernel."""
    piece = lowered.function("parr_ik").pieces[0]
    ops = list(piece.ops)
    out = piece.outputs[0]
    base = split(ops)
    lip = next(op.lipschitz for op in ops if op.name == out)
    lower = split(ops, {"t_l1": base["t_l1"].rounding / 2})
    assert math.isclose(base[out].total - lower[out].total, lip * base["t_l1"].rounding / 2, rel_tol=1e-9)


# ---------------------------------------------------------------- the signed rules, on their own

def _two_products():
    """x*y and x*z of three exact Q30 arguments in [-1, 1], each one floor (SMULL's high word and a shift)."""
    b = Builder()
    x, y, z = (b.input(n, 30, -1.0, 1.0) for n in ("x", "y", "z"))
    return b, b.mul(x, y), b.mul(x, z)


def _floored(a_q: np.ndarray, b_q: np.ndarray, shift: int) -> np.ndarray:
    return (a_q * b_q) >> shift   # floor, as the C's product helpers


def test_a_floor_only_lowers_a_value():
    b, p, _ = _two_products()
    part, op = split(b.ops)[p], b[p]
    lsb = 2.0**-op.frac
    assert (part.rounding_lo, part.rounding_hi) == (-lsb, 0.0) and op.err == lsb
    rng = np.random.default_rng(1)
    x, y = (rng.integers(-(2**30), 2**30, 10_000, endpoint=True) for _ in range(2))
    fixed = _floored(x, y, op.shift).astype(object)
    diff = [Fraction(int(f)) / 2**op.frac - Fraction(int(a) * int(c)) / 2**60 for f, a, c in zip(fixed, x, y)]
    assert all(-Fraction(lsb) < d <= 0 for d in diff) and min(diff) < -Fraction(lsb) / 2


def test_a_difference_of_two_floors_is_one_lsb_either_way_not_two():
    """x y - x z: each side's floor lowers it by up to an LSB, so the difference is off by less than one LSB
    either way; a magnitude model would claim two."""
    b, p, q = _two_products()
    d = b.add(p, q, negate_b=True)
    lsb = 2.0**-b[p].frac
    part = split(b.ops)[d]
    assert (part.rounding_lo, part.rounding_hi) == (-lsb, lsb) and b[d].err == lsb
    rng = np.random.default_rng(2)
    x, y, z = (rng.integers(-(2**30), 2**30, 10_000, endpoint=True) for _ in range(3))
    fixed = _floored(x, y, b[p].shift) - _floored(x, z, b[q].shift)
    worst = max(abs(Fraction(int(f)) / 2**b[p].frac - Fraction(int(a) * (int(c) - int(e))) / 2**60)
                for f, a, c, e in zip(fixed, x, y, z))
    assert Fraction(lsb) / 2 < worst < Fraction(lsb)


def test_a_negative_constant_flips_the_interval():
    b, p, _ = _two_products()
    m = b.mulc(p, -0.75)
    part, op, lsb_p = split(b.ops)[m], b[m], 2.0**-b[p].frac
    c = op.const * 2.0 ** -(op.frac + op.shift - b[p].frac)
    assert c < 0
    # -0.75 x [-lsb_p, 0] = [0, 0.75 lsb_p], then its own floor [-lsb, 0]
    assert part.rounding_lo == -(2.0**-op.frac) and math.isclose(part.rounding_hi, -c * lsb_p, rel_tol=1e-12)


@pytest.mark.parametrize("which", ["bundled", "actuator"])
def test_every_rounding_interval_holds_zero(which, lowered, actuator_design):
    """What gappa.claimed relies on to widen each end outward: every op's interval holds 0, the rates family's too."""
    low = lowered if which == "bundled" else actuator_design
    seqs = _sequences(low) + [(rd.name, list(rd.piece.ops), list(rd.bounded)) for rd in low.rates]
    for where, ops, _ in seqs:
        for name, p in split(ops).items():
            assert p.rounding_lo <= 0.0 <= p.rounding_hi, (where, name, p)
