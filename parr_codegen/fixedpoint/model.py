"""Bit-exact Python model of the generated C: it runs the same lowered ops with the same rule (fixedpoint.rules),
each by the evaluation of its kind's row in fixedpoint.ops, the table the C renderer also reads.

Vectorised over numpy int64 arrays. It also checks, on every value it computes, the proofs the generator relies
on: each op's value stays inside its proven range, hence inside int32 (a failed check is a generator bug).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from parr_codegen.api import Status
from parr_codegen.fixedpoint.design import FunctionIR, Lowered
from parr_codegen.fixedpoint.ops import RULES, Kind, Op
from parr_codegen.fixedpoint.rules import INT32_MAX, INT32_MIN


class RangeProofViolation(AssertionError):
    """A computed value left its proven range: the lowering's analysis is wrong."""


def eval_ops(ops: Sequence[Op], inputs: dict[str, np.ndarray], check: bool = True) -> dict[str, np.ndarray]:
    """Run ops in order on int64 arrays; inputs maps each argument name to its raw values."""
    env: dict[str, np.ndarray] = {}
    for op in ops:
        a = inputs[op.a] if op.kind is Kind.INPUT else env[op.a] if op.a else None
        v = RULES[op.kind].evaluate(op, a, env[op.b] if op.b else None)
        if check and v.size:
            _check(op, v)
        env[op.name] = v
    return env


def _check(op: Op, v: np.ndarray) -> None:
    lo, hi = int(v.min()), int(v.max())
    if lo < INT32_MIN or hi > INT32_MAX:
        raise RangeProofViolation(f"{op.name}: int32 overflow ({lo}, {hi})")
    # exact: scaling by a power of two is exact in floats, and Python compares int with float exactly
    lo_bound, hi_bound = op.lo * 2.0**op.frac, op.hi * 2.0**op.frac
    if lo < lo_bound or hi > hi_bound:
        raise RangeProofViolation(f"{op.name}: integer range [{lo}, {hi}] outside proven [{lo_bound}, {hi_bound}]")


def run(fn: FunctionIR, low: Lowered, args: Sequence[np.ndarray], prior: np.ndarray | None = None,
        check: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Evaluate one API function on arrays of raw int32 arguments.

    Returns (status, len) with len of shape (n, 2); where the status is Status.OUT_OF_RANGE, len keeps `prior`
    (the C leaves the caller's array untouched).
    """
    arrs = [np.atleast_1d(np.asarray(a, dtype=np.int64)) for a in args]
    n = arrs[0].shape[0]
    status = np.full(n, Status.OUT_OF_RANGE, dtype=np.int64)
    out = np.zeros((n, 2), dtype=np.int64) if prior is None else np.array(prior, dtype=np.int64).reshape(n, 2)
    ok = np.ones(n, dtype=bool)
    for axis, a in zip(fn.args, arrs):
        lo_q, hi_q = low.limits_q[axis]
        ok &= (a >= lo_q) & (a <= hi_q)
    sel = arrs[0]
    for piece in fn.pieces:
        mask = ok & (sel >= piece.lo_q) & (sel <= piece.hi_q)
        if not mask.any():
            continue
        env = eval_ops(piece.ops, {ax: a[mask] for ax, a in zip(fn.args, arrs)}, check)
        out[mask, 0] = env[piece.outputs[0]]
        out[mask, 1] = env[piece.outputs[1]]
        status[mask] = piece.status
    return status, out
