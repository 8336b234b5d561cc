"""The split of every op's error into rounding and approximation (fixedpoint.error_parts) adds no claim of its
own: the two parts sum to the IR's bound at every op, on the bundled design and on an actuator model; and the
stages end where a kernel reads its input's fixed value."""

from __future__ import annotations

import math

import pytest

from parr_codegen.codegen.generate import design
from parr_codegen.fixedpoint.error_parts import goals, split, stage_ops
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
