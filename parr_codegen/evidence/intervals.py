"""Integer interval evaluation of a piece's ops over many input boxes at once, as Frama-C Eva evaluates the C.

It mirrors what Eva computes for each statement of the generated C (non-relational integer intervals; the
helpers' split annotations give exact bounds of each product), so the box partition chosen with it is one on
which Eva can prove every claimed range. It proves nothing itself: Eva does, on the C.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from parr_codegen.fixedpoint.ops import Kind, Op

ADD, ADDC, INPUT, MUL, MULC, OFFSET, SCALE, SUB = (Kind.ADD, Kind.ADDC, Kind.INPUT, Kind.MUL, Kind.MULC, Kind.OFFSET,
                                                  Kind.SCALE, Kind.SUB)


def _mul(alo: np.ndarray, ahi: np.ndarray, blo, bhi) -> tuple[np.ndarray, np.ndarray]:
    p = np.stack(np.broadcast_arrays(alo * blo, alo * bhi, ahi * blo, ahi * bhi))
    return p.min(axis=0), p.max(axis=0)


def evaluate(ops: Sequence[Op], boxes: dict[str, tuple[np.ndarray, np.ndarray]]
             ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{op name: (lo, hi)} over each box; boxes maps each input to (lo, hi) arrays of raw int32 values.

    Products are exact in int64 (|a|, |b| < 2^31), floors are arithmetic shifts, as in the C.
    """
    env: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for op in ops:
        if op.kind == INPUT:
            lo, hi = (np.asarray(v, dtype=np.int64) for v in boxes[op.a or op.name])
        elif op.kind == SCALE:
            lo, hi = env[op.a][0] * op.const, env[op.a][1] * op.const
        elif op.kind == OFFSET:
            lo, hi = env[op.a][0] - op.const, env[op.a][1] - op.const
        elif op.kind == ADDC:
            lo, hi = env[op.a][0] + op.const, env[op.a][1] + op.const
        elif op.kind == ADD:
            lo, hi = env[op.a][0] + env[op.b][0], env[op.a][1] + env[op.b][1]
        elif op.kind == SUB:
            lo, hi = env[op.a][0] - env[op.b][1], env[op.a][1] - env[op.b][0]
        elif op.kind in (MUL, MULC):
            alo, ahi = env[op.a]
            if op.kind == MULC:
                plo, phi = _mul(alo, ahi, op.const, op.const)
            elif op.a == op.b:     # parr_sqhi: Eva splits on the sign of the factor
                plo = np.where(alo > 0, alo * alo, np.where(ahi < 0, ahi * ahi, 0))
                phi = np.maximum(alo * alo, ahi * ahi)
            else:
                plo, phi = _mul(alo, ahi, *env[op.b])
            lo, hi = plo >> op.shift, phi >> op.shift
        elif op.kind == Kind.SEG_INDEX:   # monotone: the generator proves a >= base (a non-negative offset)
            lo, hi = (env[op.a][0] - op.const) >> op.shift, (env[op.a][1] - op.const) >> op.shift
        elif op.kind == Kind.SEG_LOCAL:   # the low bits of a, at the top: any value of the Q31 segment range
            n = env[op.a][0].shape
            lo = np.full(n, -(2**31), dtype=np.int64)
            hi = np.full(n, 2**31 - 2 ** (32 - op.shift), dtype=np.int64)
        elif op.kind == Kind.LOAD:        # the column's extremes over the rows the index may select
            col = np.asarray(op.rows, dtype=np.int64)[:, op.const]
            ilo, ihi = (np.clip(x, 0, len(col) - 1) for x in env[op.a])
            lo = np.array([col[a:b + 1].min() if a <= b else col.min() for a, b in zip(ilo, ihi)], dtype=np.int64)
            hi = np.array([col[a:b + 1].max() if a <= b else col.max() for a, b in zip(ilo, ihi)], dtype=np.int64)
        else:
            raise ValueError(f"unknown op kind {op.kind}")
        env[op.name] = (lo, hi)
    return env


def excess(ops: Sequence[Op], env: dict[str, tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """Per box: the largest relative overshoot of an op's interval beyond its claimed range (0: all inside)."""
    worst = np.zeros_like(next(iter(env.values()))[0], dtype=float)
    for op in ops:
        c_lo, c_hi = op.range_q
        lo, hi = env[op.name]
        width = max(c_hi - c_lo, 1)
        over = np.maximum(c_lo - lo, 0) + np.maximum(hi - c_hi, 0)
        worst = np.maximum(worst, over / width)
    return worst
