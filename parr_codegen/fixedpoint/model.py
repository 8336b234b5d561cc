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
from parr_codegen.fixedpoint.rates_design import RatesDesign
from parr_codegen.fixedpoint.ops import RULES, Kind, Op
from parr_codegen.fixedpoint.rules import INT32_MAX, INT32_MIN
from parr_codegen.fixedpoint.track_design import TrackDesign, TrackLeg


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
        refused = np.zeros(int(mask.sum()), dtype=bool)
        for c in piece.reach:   # the C's reach tests, on the sides it makes them
            x = env[c.output]
            refused |= (c.below & (x < low.reach_q[0])) | (c.above & (x > low.reach_q[1]))
        written = np.flatnonzero(mask)[~refused]
        out[written, 0] = env[piece.outputs[0]][~refused]
        out[written, 1] = env[piece.outputs[1]][~refused]
        status[written] = piece.status
        status[np.flatnonzero(mask)[refused]] = Status.OUT_OF_REACH
        if check and written.size and fn is not low.geometry:   # the API functions write inside the reach only
            check_reach(fn.name, out[written], low)
    return status, out


def check_reach(name: str, written: np.ndarray, low: Lowered) -> None:
    """Every length written lies in the actuators' reach (tested by the C, or proven where it does not test)."""
    if int(written.min()) < low.reach_q[0] or int(written.max()) > low.reach_q[1]:
        raise RangeProofViolation(f"{name}: a written length leaves the reach {low.reach_q}")


# ---------------------------------------------------------------- the rates family

def run_rates(design: RatesDesign, low: Lowered, args: Sequence[np.ndarray], prior: np.ndarray | None = None,
              check: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """A rates-family function on arrays of raw int32 arguments (the angles, then its rate arguments): (status,
    outputs of shape (n, len(design.written)), in the order design.written lists them).

    Where the status is Status.OUT_OF_RANGE (an argument outside its limit) or Status.OUT_OF_REACH (parr_ik's
    lengths, tested as parr_ik tests them), the outputs keep `prior` (the C leaves them untouched); with an output
    limit, a written output beyond it gives its status (the outputs written all the same).
    """
    arrs = [np.atleast_1d(np.asarray(a, dtype=np.int64)) for a in args]
    n = arrs[0].shape[0]
    width = len(design.written)
    status = np.full(n, Status.OUT_OF_RANGE, dtype=np.int64)
    out = np.zeros((n, width), dtype=np.int64) if prior is None else \
        np.array(prior, dtype=np.int64).reshape(n, width).copy()
    ok = np.ones(n, dtype=bool)
    for axis, a in zip(design.api.angles, arrs):
        lo_q, hi_q = low.limits_q[axis]
        ok &= (a >= lo_q) & (a <= hi_q)
    names = design.api.angles + tuple(r.name for r in design.args)
    for r, a in zip(design.args, arrs[len(design.api.angles):]):
        ok &= (a >= -r.limit_q) & (a <= r.limit_q)
    if not ok.any():
        return status, out
    piece = design.piece
    env = eval_ops(piece.ops, {name: a[ok] for name, a in zip(names, arrs)}, check)
    refused = np.zeros(int(ok.sum()), dtype=bool)
    for c in piece.reach:
        x = env[c.output]
        refused |= (c.below & (x < low.reach_q[0])) | (c.above & (x > low.reach_q[1]))
    written = np.flatnonzero(ok)[~refused]
    for j, w in enumerate(design.written):
        out[written, j] = env[w.op][~refused]
    status[written] = piece.status
    if design.limit is not None:
        over = np.zeros(int(ok.sum()), dtype=bool)
        for name in design.limit.ops:
            over |= np.abs(env[name]) > design.limit.test_q
        status[np.flatnonzero(ok)[~refused & over]] = design.limit.status
    status[np.flatnonzero(ok)[refused]] = Status.OUT_OF_REACH
    return status, out


def run_jacobian(design: RatesDesign, low: Lowered, args: Sequence[np.ndarray], prior: np.ndarray | None = None,
                 check: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """parr_jacobian on arrays of raw int32 angles: (status, jac of shape (n, 2, 3))."""
    rows, cols = len(design.jac), len(design.jac[0])
    flat = None if prior is None else np.asarray(prior).reshape(-1, rows * cols)
    status, out = run_rates(design, low, args, flat, check)
    return status, out.reshape(-1, rows, cols)


# ---------------------------------------------------------------- parr_ik_track (stateful)

#: parr_ik_track's outputs per call, as run_track returns them: len[0], len[1], *servo
TRACK_OUTPUTS = 3


def track_init(track: TrackDesign) -> list[int]:
    """parr_track_init: the state right after homing, in parr_track_t's order: each channel's previous v (l1, l2,
    then the servo's), then every play as d = z - v_prev (one unused word for the paper model)."""
    if not track.legs:
        return [0]
    return [ch.v_home_q for ch in track.channels] + [p.home_q for ch in track.channels for p in ch.plays]


def run_track(track: TrackDesign, low: Lowered, args: Sequence[np.ndarray], state: Sequence[int] | None = None,
              prior: np.ndarray | None = None, check: bool = True) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """parr_ik_track over one sequence of calls on one state (from parr_track_init unless given).

    Returns (status, out (n, 3): len[0], len[1] and *servo, final state); where the status is Status.OUT_OF_RANGE
    or Status.OUT_OF_REACH, out keeps `prior` and the state is not touched, as in the C. The stateless parts
    (parr_ik's lengths, the h^-1 kernels) run vectorised; the plays in order, with Python integers (>> is a floor,
    as the C's helper).
    """
    alpha, beta, gamma = (np.atleast_1d(np.asarray(a, dtype=np.int64)) for a in args)
    z = list(track_init(track) if state is None else state)
    out = np.zeros((alpha.shape[0], TRACK_OUTPUTS), dtype=np.int64) if prior is None else \
        np.array(prior, dtype=np.int64).reshape(-1, TRACK_OUTPUTS).copy()
    if track.model == "paper":
        status, lens = _track_paper(low, alpha, beta, gamma, out[:, :2], check)
        written = (status == Status.OK) | (status == Status.OUTSIDE_CALIBRATION)
        out[:, :2] = lens
        out[written, 2] = gamma[written]
        return status, out, z
    if low.geometry is None:
        raise ValueError("the actuator model's parr_ik_track needs the design's parr_ik lengths without the reach test")
    status, lengths = run(low.geometry, low, [alpha, beta, gamma], None, check)
    ok = status == Status.OK
    status = status.copy()
    vs = []
    inputs = [lengths[ok, i] - np.int64(low.l0_q) for i in range(len(track.legs))] + \
        ([gamma[ok]] if track.servo is not None else [])
    for ch, y in zip(track.channels, inputs):
        yc = np.clip(y, ch.y_lo_q, ch.y_hi_q)
        outside = yc != y
        status[np.flatnonzero(ok)[outside]] = Status.OUTSIDE_CALIBRATION
        if ch.kernel_output:
            env = eval_ops(ch.kernel_ops, {ch.kernel_input: yc}, check)
            vs.append((y + env[ch.kernel_output]).tolist())
        else:
            vs.append((y + np.int64(ch.c_const_q)).tolist())
        if check and vs[-1] and not (ch.v_range[0] * 2.0**ch.frac <= min(vs[-1])
                                     and max(vs[-1]) <= ch.v_range[1] * 2.0**ch.frac):
            raise RangeProofViolation(f"parr_ik_track {ch.branch}: v outside its proven range")
    slots = [len(track.channels) + track.first_slot(i) for i in range(len(track.channels))]
    for k, row in enumerate(np.flatnonzero(ok)):
        n = list(z)                      # the state after this call: kept only with a command within reach
        cmd = [_track_channel(ch, i, vs[i][k], n, slots[i], check) for i, ch in enumerate(track.channels)]
        if any(not low.reach_q[0] <= c <= low.reach_q[1] for c in cmd[:len(track.legs)]):
            status[row] = Status.OUT_OF_REACH
            continue
        z = n
        out[row] = cmd if track.servo is not None else cmd + [int(gamma[row])]
    return status, out, z


def _track_channel(ch: TrackLeg, i: int, v: int, z: list[int], slot0: int, check: bool) -> int:
    """One channel of one call: its plays updated in z (the C's one-sided updates), the command it would write
    (offset + u: PARR_L0 + u for a leg, u for the servo)."""
    dv = v - z[i]                         # the C keeps each play as d = z - v_prev
    acc = v * ch.slope_q
    for s, p in zip(range(slot0, slot0 + len(ch.plays)), ch.plays):
        # the C's one-sided update, and the clamp it stands for (equal for every state reached from init)
        e = z[s] - dv
        new = max(e, -p.width_q) if dv >= 0 else min(e, p.width_q)
        if check and new != max(-p.width_q, min(p.width_q, e)):
            raise RangeProofViolation(f"parr_ik_track {ch.branch}: a one-sided play update is not the clamp")
        z[s] = new
        acc += z[s] * p.weight_q
        lo_q, hi_q = (x * 2.0**ch.frac for x in p.d_range)
        if check and not lo_q <= z[s] <= hi_q:
            raise RangeProofViolation(f"parr_ik_track {ch.branch}: play state outside its proven range")
    if check and abs(acc) >= 2**62:
        raise RangeProofViolation(f"parr_ik_track {ch.branch}: the dot product left its proven range")
    z[i] = v
    cmd = ch.offset_q + v + (acc >> ch.shift)
    if check and not INT32_MIN <= cmd <= INT32_MAX:
        raise RangeProofViolation("parr_ik_track: a command overflows int32")
    return cmd


def _track_paper(low: Lowered, alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray, prior: np.ndarray | None,
                 check: bool) -> tuple[np.ndarray, np.ndarray]:
    """Paper model: parr_ik_dopl if beta = gamma = 0, else parr_ik_inev if alpha = gamma = 0, else parr_ik."""
    status, out = run(low.function("parr_ik"), low, [alpha, beta, gamma], prior, check)
    status = np.where(status == Status.OK, Status.OUTSIDE_CALIBRATION, status)
    dopl = (beta == 0) & (gamma == 0)
    inev = ~dopl & (alpha == 0) & (gamma == 0)
    for mask, name, x in ((dopl, "parr_ik_dopl", alpha), (inev, "parr_ik_inev", beta)):
        if mask.any():
            s, o = run(low.function(name), low, [x[mask]], None if prior is None else
                       np.array(prior, dtype=np.int64).reshape(-1, 2)[mask], check)
            status[mask], out[mask] = s, o
    return status, out
