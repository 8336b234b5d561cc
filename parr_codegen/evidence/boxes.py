"""The partition of every int32 input of a function into boxes that Frama-C Eva analyses one by one.

Driven by the lowered design, not by today's output: the boxes outside the MAW follow the range checks the C
makes (in argument order), and each piece's part of the MAW is bisected until the interval evaluation of its
ops (evidence.intervals, what Eva computes) lies inside every range the generator claims. Where the claims are
plain interval arithmetic one box suffices; where the generator proved a tighter range by other means (the l^2
range of parr_ik from a grid and a Lipschitz margin) the boxes shrink until interval arithmetic sees it too.
The partition is complete by construction and checked (`check_partition`), so a proof over the boxes is a proof
over all of int32^n.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parr_codegen.evidence.intervals import evaluate, excess
from parr_codegen.fixedpoint.design import FunctionIR, Lowered, Piece, rates_function
from parr_codegen.fixedpoint.rates_design import RatesDesign
from parr_codegen.fixedpoint.ops import Kind
from parr_codegen.fixedpoint.rules import INT32_MAX, INT32_MIN

#: a function whose MAW needs more boxes than this is refused (Eva would not finish in CI's budget)
MAX_BOXES = 20_000


@dataclass(frozen=True)
class Box:
    """lo[i] <= arg i <= hi[i] (raw int32); `region` says which path of the C it takes."""

    lo: tuple[int, ...]
    hi: tuple[int, ...]
    region: str


@dataclass(frozen=True)
class FunctionBoxes:
    function: str
    args: tuple[str, ...]
    boxes: tuple[Box, ...]
    unresolved: int          # MAW boxes still over a claim at the size limit (Eva will report them)

    def count(self, region_prefix: str = "") -> int:
        return sum(1 for b in self.boxes if b.region.startswith(region_prefix))


def out_of_range_boxes(fn: FunctionIR, low: Lowered) -> list[Box]:
    """The inputs the range checks reject, as the C tests them: arg i out of range, args before it inside."""
    boxes = []
    n = len(fn.args)
    for i, ax in enumerate(fn.args):
        lo_q, hi_q = low.limits_q[ax]
        inside = [low.limits_q[a] for a in fn.args[:i]]
        rest = [(INT32_MIN, INT32_MAX)] * (n - i - 1)
        for side, (a, b) in (("below", (INT32_MIN, lo_q - 1)), ("above", (hi_q + 1, INT32_MAX))):
            if a <= b:
                ranges = inside + [(a, b)] + rest
                boxes.append(Box(tuple(r[0] for r in ranges), tuple(r[1] for r in ranges), f"out of range: {ax} {side}"))
    return boxes


def piece_boxes(fn: FunctionIR, low: Lowered, piece: Piece) -> tuple[list[Box], int]:
    """Bisect the piece's part of the MAW until every op's interval lies inside its claimed range."""
    ranges = [(piece.lo_q, piece.hi_q) if k == 0 else low.limits_q[ax] for k, ax in enumerate(fn.args)]
    lo = np.array([[r[0] for r in ranges]], dtype=np.int64)
    hi = np.array([[r[1] for r in ranges]], dtype=np.int64)
    extent = (hi - lo + 1)[0].astype(float)
    done_lo, done_hi = [], []
    unresolved = 0
    while len(lo):
        bad = _excess(fn, piece, lo, hi) > 0
        done_lo.append(lo[~bad])
        done_hi.append(hi[~bad])
        lo, hi = lo[bad], hi[bad]
        atomic = (hi - lo).max(axis=1) == 0
        if atomic.any():   # single points still over a claim: a wrong claim, left for Eva to report
            unresolved += int(atomic.sum())
            done_lo.append(lo[atomic])
            done_hi.append(hi[atomic])
            lo, hi = lo[~atomic], hi[~atomic]
        if sum(len(x) for x in done_lo) + 2 * len(lo) > MAX_BOXES:
            env = evaluate(piece.ops, _inputs(fn, piece, lo, hi))
            worst = max(piece.ops, key=lambda op: excess([op], env).max())
            raise OverflowError(f"{fn.name}: more than {MAX_BOXES} boxes needed for {piece.label}: interval "
                                f"arithmetic keeps {worst.name} outside its claimed range {worst.range_q}")
        if len(lo):
            lo, hi = _split_best(fn, piece, lo, hi, extent)
    lo_all, hi_all = np.concatenate(done_lo), np.concatenate(done_hi)
    order = np.lexsort(lo_all.T[::-1])
    region = f"{piece.label} ({piece.status.c_name})"
    return [Box(tuple(int(v) for v in lo_all[i]), tuple(int(v) for v in hi_all[i]), region) for i in order], unresolved


def _inputs(fn: FunctionIR, piece: Piece, lo: np.ndarray, hi: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each input's interval per box: an angle's is the box's; any other argument (parr_ik_rates' angle rates) is
    not split, and holds its whole range past the C's test of it (the range its input op states)."""
    out = {ax: (lo[:, k], hi[:, k]) for k, ax in enumerate(fn.args)}
    for op in piece.ops:
        if op.kind is Kind.INPUT and op.a not in out:
            a, b = op.range_q
            out[op.a] = (np.full(len(lo), a, dtype=np.int64), np.full(len(lo), b, dtype=np.int64))
    return out


def _excess(fn: FunctionIR, piece: Piece, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    env = evaluate(piece.ops, _inputs(fn, piece, lo, hi))
    return excess([op for op in piece.ops], env)


def _split_best(fn: FunctionIR, piece: Piece, lo: np.ndarray, hi: np.ndarray, extent: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Halve each box along the axis whose halves cut its overshoot most, wide axes preferred.

    The width bonus matters: an even function (cos) is the same on both halves of a symmetric box, so the
    overshoot alone would never choose its axis.
    """
    current = _excess(fn, piece, lo, hi)
    scores, halves = [], []
    for k in range(lo.shape[1]):
        mid = (lo[:, k] + hi[:, k]) // 2
        lo2, hi2 = lo.copy(), hi.copy()
        hi2[:, k] = mid
        lo2[:, k] = mid + 1
        mean_child = (_excess(fn, piece, lo, hi2) + _excess(fn, piece, lo2, hi)) / 2
        score = mean_child / current - 0.1 * (hi[:, k] - lo[:, k] + 1) / extent[k]
        scores.append(np.where(hi[:, k] > lo[:, k], score, np.inf))   # an axis of width 1 cannot be split
        halves.append((hi2, lo2))
    best = np.argmin(np.stack(scores), axis=0)
    new_lo, new_hi = [], []
    for k in range(lo.shape[1]):
        m = best == k
        hi2, lo2 = halves[k]
        new_lo += [lo[m], lo2[m]]
        new_hi += [hi2[m], hi[m]]
    return np.concatenate(new_lo), np.concatenate(new_hi)


class StateNotCovered(OverflowError):
    """A stateful function: the proof needs every reachable state, which one initial state does not give."""


def function_boxes(fn: FunctionIR, low: Lowered) -> FunctionBoxes:
    if fn.api.state is not None:
        raise StateNotCovered(f"{fn.name} keeps a {fn.api.state.c_type}: the proof must cover every reachable "
                              "state; only parr_ik_track's invariant box is known (evidence/track.py), not this one's")
    boxes = out_of_range_boxes(fn, low)
    unresolved = 0
    for piece in fn.pieces:
        pb, u = piece_boxes(fn, low, piece)
        boxes += pb
        unresolved += u
    result = FunctionBoxes(fn.name, fn.args, tuple(boxes), unresolved)
    check_partition(result)
    return result


def rates_function_boxes(rd: RatesDesign, low: Lowered) -> FunctionBoxes:
    """A rates-family function's partition of int32^n over its angles and its further arguments (parr_ik_rates'
    angle rates), which the C tests after the angles, each against its limit.

    The angles' boxes are the function's piece boxes (function_boxes); a box the angle tests reject takes every
    int32 of the further arguments, and a box of the MAW takes them within their limits (what the function then
    computes with). The rest are the further arguments' rejections, as the C tests them: angles anywhere in the
    MAW, the arguments before one inside their limits, that one beyond a limit, those after it anything. So Eva
    sees each behaviour of the contract (out of range, in range) active or inactive in every box."""
    fb = function_boxes(rates_function(rd), low)
    limits = [(-a.limit_q, a.limit_q) for a in rd.args]
    full = [(INT32_MIN, INT32_MAX)] * len(limits)
    boxes = []
    for b in fb.boxes:
        extra = full if b.region.startswith("out of range") else limits
        boxes.append(Box(b.lo + tuple(r[0] for r in extra), b.hi + tuple(r[1] for r in extra), b.region))
    maw = [low.limits_q[ax] for ax in fb.args]
    for i, a in enumerate(rd.args):
        lo_q, hi_q = limits[i]
        for side, (x, y) in (("below", (INT32_MIN, lo_q - 1)), ("above", (hi_q + 1, INT32_MAX))):
            ranges = maw + limits[:i] + [(x, y)] + full[i + 1:]
            boxes.append(Box(tuple(r[0] for r in ranges), tuple(r[1] for r in ranges), f"out of range: {a.name} {side}"))
    result = FunctionBoxes(fb.function, fb.args + tuple(a.name for a in rd.args), tuple(boxes), fb.unresolved)
    check_partition(result)
    return result


def check_partition(fb: FunctionBoxes) -> None:
    """The boxes are disjoint and cover int32^n exactly (volumes add up and no two boxes overlap)."""
    total = sum(np.prod([h - l + 1 for l, h in zip(b.lo, b.hi)], dtype=object) for b in fb.boxes)
    if total != (2**32) ** len(fb.args):
        raise AssertionError(f"{fb.function}: the boxes cover {total} inputs, not all of int32^{len(fb.args)}")
    lo = np.array([b.lo for b in fb.boxes], dtype=np.int64)
    hi = np.array([b.hi for b in fb.boxes], dtype=np.int64)
    order = np.argsort(lo[:, 0], kind="stable")
    lo, hi = lo[order], hi[order]
    for i in range(len(lo)):   # sweep: only boxes starting before box i ends on axis 0 can overlap it
        j = i + 1
        while j < len(lo) and lo[j, 0] <= hi[i, 0]:
            if np.all((lo[j] <= hi[i]) & (lo[i] <= hi[j])):
                raise AssertionError(f"{fb.function}: boxes {fb.boxes[order[i]]} and {fb.boxes[order[j]]} overlap")
            j += 1
