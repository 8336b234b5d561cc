"""Each op's error bound split into the part an external prover checks and the part interval arithmetic checks.

The IR's `err` of an op bounds |fixed value - true value|. Between the two sits the *ideal* value: the same
ops evaluated in exact real arithmetic, with the same (rounded) constants and the same polynomials. So

    err = rounding + approximation,   rounding >= |fixed - ideal|,   approximation >= |ideal - true|,

* rounding: what the C's floors add, propagated through the ops; Gappa proves it from the exact sequence of
  fixed-point operations (evidence.gappa), so it is the goal of a generated Gappa script;
* approximation: every kernel's approximation error (checked by interval arithmetic, evidence.approx_check),
  the residuals of rounded constants, and, at a kernel's output, lipschitz * err(input).

A kernel evaluates its polynomial at the *fixed* value of its input (Builder.scale's exact_view, a segment
table's local variable): there the ideal starts afresh, so the rounding part of the stage before the kernel
enters the kernel's output through its Lipschitz constant, as the rest of that input's error does. The ops
where a stage ends are the `goals`: every kernel input carried that way, and every output of a piece.

The rounding part is kept as an interval, not a magnitude: a floor only ever lowers a value (fixed - exact is
in (-lsb, 0]), so in a difference of two floored sums, such as l^2 = E - O, most of the two sides' rounding
cancels. A magnitude would add them. The approximation part stays a magnitude (a kernel's bound has no sign).

The IR computes every op's err with these same rules (`op_parts`, called by fixedpoint.ir's Builder), so the
split reproduces err exactly (the test checks it for every op) and adds no claim of its own: it tells which
part of the bound each tool must prove. `split` with proven rounding bounds recomputes the bound from them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from parr_codegen.fixedpoint.ops import Kind, Op

#: the ops at which a new stage starts: their ideal value is their fixed value (no rounding carried in)
CUT_KINDS = (Kind.SEG_INDEX, Kind.SEG_LOCAL, Kind.LOAD, Kind.INPUT)


@dataclass(frozen=True)
class Parts:
    """One op's error: fixed - ideal lies in [rounding_lo, rounding_hi], |ideal - true| <= approximation."""

    rounding_lo: float
    rounding_hi: float
    approximation: float

    @property
    def rounding(self) -> float:
        """The bound on |fixed - ideal| (what Gappa is asked to prove at a goal)."""
        return max(-self.rounding_lo, self.rounding_hi)

    @property
    def total(self) -> float:
        return self.rounding + self.approximation


ZERO = Parts(0.0, 0.0, 0.0)


def starts_stage(op: Op, by_name: Mapping[str, Op]) -> bool:
    """The op's ideal value is its own fixed value: an argument, a table's index, local variable or
    coefficient, or a kernel's exact view of its input (a SCALE with error 0 of an input that has one)."""
    if op.kind in CUT_KINDS:
        return True
    return op.kind is Kind.SCALE and op.err == 0.0 and by_name[op.a].err > 0.0


def op_parts(op: Op, by_name: Mapping[str, Op], parts: Mapping[str, Parts], start: bool | None = None) -> Parts:
    """The op's Parts from its operands' (in `parts`): its own arithmetic, its approximation and what it carries.

    start: whether the op starts a stage (default: starts_stage; the IR tells it before the op's err is known)."""
    if starts_stage(op, by_name) if start is None else start:
        r = (0.0, 0.0), 0.0
    else:
        r = _propagate(op, by_name, parts)
    (lo, hi), a = r
    a += op.approx
    if op.carry:
        a += op.lipschitz * parts[op.carry].total
    return Parts(lo, hi, a)


def split(ops: Sequence[Op], rounding_override: Mapping[str, float] | None = None) -> dict[str, Parts]:
    """{op name: Parts}, following the IR's rules (fixedpoint.ir) term by term.

    rounding_override: a proven bound on |fixed - ideal| to use for an op instead of the IR's (Gappa's, at a
    goal); what follows from it is recomputed, so the result is the bound composed from the proven parts.
    """
    by_name = {op.name: op for op in ops}
    out: dict[str, Parts] = {}
    override = rounding_override or {}
    for op in ops:
        p = op_parts(op, by_name, out)
        if op.name in override:
            g = override[op.name]
            p = Parts(-g, g, p.approximation)
        out[op.name] = p
    return out


Interval = tuple[float, float]


def _times(a: Interval, b: Interval) -> Interval:
    p = (a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1])
    return min(p), max(p)


def _plus(a: Interval, b: Interval) -> Interval:
    return a[0] + b[0], a[1] + b[1]


def _propagate(op: Op, by_name: Mapping[str, Op], parts: Mapping[str, Parts]) -> tuple[Interval, float]:
    """(rounding interval, approximation) of the op's own arithmetic on its operands' errors.

    A floor adds [-lsb, 0] to the rounding; exact ops carry their operands' intervals (negated by a SUB, scaled by
    a constant with its sign)."""
    x = parts[op.a]
    rx = (x.rounding_lo, x.rounding_hi)
    if op.kind is Kind.SCALE:
        u = 2.0**-op.shift
        return (rx[0] * u, rx[1] * u), x.approximation * u
    if op.kind in (Kind.OFFSET, Kind.ADDC):
        return rx, x.approximation
    if op.kind in (Kind.ADD, Kind.SUB):
        y = parts[op.b]
        ry = (-y.rounding_hi, -y.rounding_lo) if op.kind is Kind.SUB else (y.rounding_lo, y.rounding_hi)
        return _plus(rx, ry), x.approximation + y.approximation
    floor = (-(2.0**-op.frac), 0.0)
    xa = by_name[op.a]
    if op.kind is Kind.MULC:   # c^ err(x) + the floor; the constant's residual is op.approx
        c = op.const * 2.0 ** -(op.frac + op.shift - xa.frac)
        return _plus(_times((c, c), rx), floor), abs(c) * x.approximation
    if op.kind is Kind.MUL:
        # x^y^ - x~y~ = x^ (y^ - y~) + y~ (x^ - x~), with y~ = y^ - (y^ - y~) (the split Gappa's product rule makes);
        # x~y~ - xy = x (y~ - y) + y~ (x~ - x)
        y, ya = parts[op.b], by_name[op.b]
        ry = (y.rounding_lo, y.rounding_hi)
        y_ideal = (ya.lo - ry[1], ya.hi - ry[0])
        r = _plus(_plus(_times((xa.lo, xa.hi), ry), _times(y_ideal, rx)), floor)
        a = (xa.max_abs + x.total) * y.approximation + (ya.max_abs + y.rounding) * x.approximation
        return r, a
    raise ValueError(f"{op.name}: no error rule for {op.kind}")


def goals(ops: Sequence[Op], outputs: Sequence[str]) -> list[str]:
    """The ops at which a stage ends (in evaluation order): every carried kernel input and every output, where
    the stage has rounding to prove."""
    by_name = {op.name: op for op in ops}
    ends = {op.carry for op in ops if op.carry} | set(outputs)
    return [op.name for op in ops if op.name in ends and op.kind is not Kind.INPUT
            and not starts_stage(op, by_name)]


def stage_ops(ops: Sequence[Op], goal: str) -> list[Op]:
    """The ops of the stage that ends at goal, in evaluation order: back from it to the ops that start a stage
    (included: their operands belong to earlier stages)."""
    by_name = {op.name: op for op in ops}
    keep: set[str] = set()
    todo = [goal]
    while todo:
        n = todo.pop()
        if n in keep:
            continue
        keep.add(n)
        if not starts_stage(by_name[n], by_name) or by_name[n].kind is Kind.LOAD:   # a row needs its index
            todo.extend(by_name[n].operands)
    return [op for op in ops if op.name in keep]


__all__ = ["Parts", "ZERO", "op_parts", "split", "goals", "stage_ops", "starts_stage"]
