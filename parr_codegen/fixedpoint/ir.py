"""The fixed-point IR builder: straight-line int32 operations, each with its proven range, format and error bound.

What an op is and means (its kinds, C and evaluation) lives in fixedpoint.ops. Every op stands for a real quantity (its "true" value). Each carries
* `frac`: its Q-format (fraction bits of the int32),
* `lo, hi`: a proven interval holding the *fixed-point* value (true range widened by the error), so the
  generator can prove that no int32 overflows,
* `err`: a proven bound on |fixed value - true value|, in real units.
The builder derives all three when it adds an op, so formats and bounds are never chosen by hand. err follows
the rules of fixedpoint.error_parts (`op_parts`): the rounding is tracked as a signed interval, since a floor
only lowers a value, and the approximation as a magnitude; err is their sum's bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from parr_codegen.fixedpoint.error_parts import CUT_KINDS, Parts, op_parts
from parr_codegen.fixedpoint.ops import Kind, Op
from parr_codegen.fixedpoint.rules import INT32_MAX, INT32_MIN, SAFE_MAX, frac_for_range, quantize


@dataclass
class Builder:
    """Appends ops in evaluation order; identical ops are shared (hash-consing gives deterministic CSE).

    An op is identical to an earlier one when its key (Op.key: every field but name and comment) is, so the
    sharing can never merge two ops that compute or prove different things.
    """

    prefix: str = "t"
    ops: list[Op] = field(default_factory=list)
    _by_name: dict[str, Op] = field(default_factory=dict)
    _memo: dict[Op, str] = field(default_factory=dict)
    _parts: dict[str, Parts] = field(default_factory=dict)
    _count: int = 0

    def __getitem__(self, name: str) -> Op:
        return self._by_name[name]

    def _fresh(self, hint: str | None) -> str:
        if hint and hint not in self._by_name:
            return hint
        self._count += 1
        while f"{self.prefix}{self._count}" in self._by_name:
            self._count += 1
        return f"{self.prefix}{self._count}"

    def _error(self, op: Op, exact: bool = False) -> Parts:
        """The op's error parts from its operands' (exact: a kernel's exact view of its input, a new stage)."""
        return op_parts(op, self._by_name, self._parts, start=exact or op.kind in CUT_KINDS)

    def _emit(self, op: Op, name: str | None, exact: bool = False) -> str:
        """Add op (built without a name or err) under a fresh name, with its err, or return the name of the
        identical op built before.

        The key is taken as built: a later widen_error does not change which requests share the op.
        """
        parts = self._error(op, exact)
        op = replace(op, err=parts.total)
        key = op.key()
        if key in self._memo:
            return self._memo[key]
        op = replace(op, name=self._fresh(name))
        if op.hi * 2.0**op.frac > INT32_MAX or op.lo * 2.0**op.frac < INT32_MIN:
            raise OverflowError(f"{op.name}: range [{op.lo}, {op.hi}] overflows Q{op.frac}")
        self.ops.append(op)
        self._by_name[op.name] = op
        self._parts[op.name] = parts
        self._memo[key] = op.name
        return op.name

    def widen_error(self, name: str, approx: float, carry: str = "", lipschitz: float = 0.0) -> None:
        """Add an approximation error to an op's bound (a kernel's output stands for the function it approximates).

        approx: the approximation's own bound; carry, lipschitz: the kernel's input `carry`, whose whole error
        (rounding and approximation) enters as lipschitz * err(carry), lipschitz >= sup |f'|. Both are recorded
        in the op, so the bound can be split into its proven parts (evidence.error_parts).
        """
        op = self[name]
        extra = approx + (lipschitz * self[carry].err if carry else 0.0)
        if carry and op.carry:
            raise ValueError(f"{name}: carries the error of {op.carry} already")
        p = self._parts[name]
        p = Parts(p.rounding_lo, p.rounding_hi, p.approximation + extra)
        op = replace(op, err=p.total, approx=op.approx + approx, carry=carry or op.carry,
                     lipschitz=lipschitz if carry else op.lipschitz)
        self.ops[self.ops.index(self[name])] = op
        self._by_name[name] = op
        self._parts[name] = p

    # ---------------------------------------------------------------- leaves
    def input(self, name: str, frac: int, lo: float, hi: float, comment: str = "") -> str:
        """The function argument `name`; the C reads it by that name, so no other op may hold the name."""
        op = Op("", Kind.INPUT, frac, lo, hi, 0.0, a=name, comment=comment)
        if name in self._by_name and op.key() not in self._memo:
            raise ValueError(f"argument {name!r}: the name is taken by another op")
        return self._emit(op, name)

    # ---------------------------------------------------------------- exact ops
    def scale(self, a: str, k: int, unit_exp: int = 0, name: str | None = None, comment: str = "",
              exact_view: bool = False) -> str:
        """The integer a * 2**k (exact), read in units of 2**unit_exp: value a / 2**unit_exp in Q(frac+k+unit_exp).

        Changing units by a power of two costs nothing and lets kernels run on a variable of magnitude <= 1,
        where every Horner product keeps its precision. exact_view: the op stands for the fixed value itself
        (error 0); a kernel uses it to bound its own rounding, and accounts for its input's error separately.
        """
        x = self[a]
        u = 2.0**-unit_exp
        return self._emit(Op("", Kind.SCALE, x.frac + k + unit_exp, x.lo * u, x.hi * u, 0.0, a=a, const=2**k,
                             shift=unit_exp, comment=comment), name, exact=exact_view)

    def offset(self, a: str, value: float, name: str | None = None, comment: str = "") -> tuple[str, float]:
        """a - c with c rounded to a's format; returns (name, the exact c subtracted)."""
        x = self[a]
        q = quantize(value, x.frac)
        c = q * 2.0**-x.frac
        n = self._emit(Op("", Kind.OFFSET, x.frac, x.lo - c, x.hi - c, 0.0, a=a, const=q, comment=comment), name)
        return n, c

    # ---------------------------------------------------------------- segment tables
    def segment(self, a: str, base_q: int, shift: int, n: int, prefix: str) -> tuple[str, str]:
        """(index, v) of a's value in a table of n segments of 2^shift raw values from base_q.

        v is exact: (a - its segment's centre) / 2^(shift-1) = a << (32 - shift) as an int32 (Q31, [-1, 1)),
        because base_q + 2^(shift-1) is a multiple of 2^shift. The caller's range proves
        base_q <= a <= base_q + n 2^shift - 1 (the index stays inside the table); checked here.
        """
        x = self[a]
        if not 1 <= shift <= 31 or (base_q + (1 << (shift - 1))) % (1 << shift):
            raise ValueError(f"segment centres from {base_q} are not multiples of 2^{shift}")
        # the integers a may hold: ceil(lo 2^f) .. floor(hi 2^f)
        if not (math.ceil(x.lo * 2.0**x.frac) >= base_q and math.floor(x.hi * 2.0**x.frac) <= base_q + (n << shift) - 1):
            raise ValueError(f"{a}: range [{x.lo}, {x.hi}] is not inside the table's segments")
        idx = self._emit(Op("", Kind.SEG_INDEX, 0, 0.0, float(n - 1), 0.0, a=a, const=base_q, shift=shift,
                            comment=f"segment of {a}: ({a} - {base_q}) >> {shift}"), f"{prefix}_i")
        v = self._emit(Op("", Kind.SEG_LOCAL, 31, -1.0, 1.0 - 2.0 ** (1 - shift), 0.0, a=a, shift=shift,
                          comment=f"({a} - centre of its segment) / 2^{shift - 1}, [-1, 1) (exact)"), f"{prefix}_v")
        return idx, v

    def load(self, table: str, rows: tuple[tuple[int, ...], ...], idx: str, k: int, frac: int, lo: float, hi: float,
             name: str | None = None, comment: str = "") -> str:
        """Column k of the row idx selects: a value in [lo, hi] (the column's extremes), exact by definition."""
        return self._emit(Op("", Kind.LOAD, frac, lo, hi, 0.0, a=idx, const=k, table=table, rows=rows,
                             comment=comment), name)

    # ---------------------------------------------------------------- products
    def mul(self, a: str, b: str, frac: int | None = None, name: str | None = None, comment: str = "",
            reserve: float = 0.0) -> str:
        """a*b in Q(frac) (default: the finest that fits with a shift of 32 or more, the SMULL high word).

        reserve: extra magnitude the format must leave room for (a constant the next op adds).
        """
        x, y = self[a], self[b]
        # interval of the exact product of the fixed values; the floor then lowers it by < 1 LSB
        lo, hi = _mul_interval(x.lo, x.hi, y.lo, y.hi) if a != b else _square_interval(x.lo, x.hi)
        f = self._product_frac(x.frac + y.frac, lo, hi, frac, reserve)
        shift = x.frac + y.frac - f
        lsb = 2.0**-f
        # the error: x^y^ - xy = x (y^ - y) + y^ (x^ - x), and the floor's [-lsb, 0] (error_parts)
        return self._emit(Op("", Kind.MUL, f, lo - lsb, hi, 0.0, a=a, b=b, shift=shift, comment=comment), name)

    def mulc(self, a: str, value: float, frac: int | None = None, exact_const: bool = False,
             name: str | None = None, comment: str = "", reserve: float = 0.0) -> str:
        """a*c with c a real constant; c gets the most bits that keep the shift at 32 (the SMULL high word).

        exact_const: the rounded constant is the true one (kernel coefficients, whose approximation error is
        measured after rounding); otherwise its rounding error enters the bound.
        """
        x = self[a]
        lo, hi = _mul_interval(x.lo, x.hi, value, value)
        if value == 0:
            raise ValueError("multiplication by zero should be folded away")
        f_range = frac_for_range(max(abs(lo), abs(hi)) + reserve + 1e-300) if frac is None else frac
        # constant format for shift 32: fc = f + 32 - x.frac, limited by the int32 range of the constant
        fc_max = frac_for_range(abs(value))
        if frac is None:
            f = min(f_range, fc_max - 32 + x.frac)
        else:
            f = frac   # a forced format the constant cannot reach with shift 32 takes a shift below 32
        fc = min(f + 32 - x.frac, fc_max)
        shift = x.frac + fc - f
        if not 1 <= shift <= 62:
            raise OverflowError(f"{a} * {value}: cannot reach Q{f}")
        q = quantize(value, fc)
        cq = q * 2.0**-fc
        c_err = 0.0 if exact_const else abs(cq - value) + abs(value) * 2.0**-52   # + float64's own rounding
        # |x^c^ - xc| <= |c^||x^ - x| + |x||c^ - c| with |x| <= |x^| + err: the first term is the C's arithmetic
        # on the error it is given, the second the constant's own residual (recorded as approximation)
        residual = (x.max_abs + x.err) * c_err
        lo, hi = _mul_interval(x.lo, x.hi, cq, cq)
        lsb = 2.0**-f
        return self._emit(Op("", Kind.MULC, f, lo - lsb, hi, 0.0, a=a, const=q, shift=shift,
                             comment=comment, approx=residual), name)

    def _product_frac(self, raw_frac: int, lo: float, hi: float, frac: int | None, reserve: float) -> int:
        f_fit = min(frac_for_range(max(abs(lo), abs(hi)) + reserve + 2.0**-30), raw_frac - 1)
        if frac is not None:
            if frac > f_fit:
                raise OverflowError(f"product cannot be held in Q{frac}")
            f_fit = frac
        f = f_fit if frac is not None else min(raw_frac - 32, f_fit)
        if raw_frac - f > 62 or raw_frac - f < 1:
            raise OverflowError(f"product shift {raw_frac - f} out of range")
        return f

    # ---------------------------------------------------------------- sums
    def add(self, a: str, b: str, name: str | None = None, comment: str = "", negate_b: bool = False,
            true_range: tuple[float, float] | None = None) -> str:
        """a + b (or a - b); true_range: a tighter proven range of the true sum, if known."""
        x, y = self[a], self[b]
        if x.frac != y.frac:
            raise ValueError(f"add of {a} (Q{x.frac}) and {b} (Q{y.frac}): formats differ")
        ylo, yhi = (-y.hi, -y.lo) if negate_b else (y.lo, y.hi)
        kind = Kind.SUB if negate_b else Kind.ADD
        op = Op("", kind, x.frac, x.lo + ylo, x.hi + yhi, 0.0, a=a, b=b, comment=comment)
        if true_range is not None:
            err = self._error(op).total
            op = replace(op, lo=max(op.lo, true_range[0] - err), hi=min(op.hi, true_range[1] + err))
        return self._emit(op, name)

    def rename(self, name: str, new: str) -> str:
        """Give an op a readable name (references follow); returns the new name."""
        if new in self._by_name:
            return name if self._by_name[new] is not self[name] else new
        ops = [_renamed_operands(replace(op, name=new if op.name == name else op.name), name, new)
               for op in self.ops]
        self.ops = ops
        self._by_name = {op.name: op for op in ops}
        self._parts = {new if n == name else n: p for n, p in self._parts.items()}
        self._memo = {_renamed_operands(k, name, new).key(): (new if v == name else v) for k, v in self._memo.items()}
        return new

    def live_ops(self, outputs: list[str]) -> list[Op]:
        """The ops the outputs depend on, in evaluation order (drops ops left over from format retries)."""
        live: set[str] = set()
        stack = list(outputs)
        while stack:
            n = stack.pop()
            if n in live or not n:
                continue
            live.add(n)
            stack.extend(self[n].operands)
        return [op for op in self.ops if op.name in live]

    def addc(self, a: str, value: float, exact_const: bool = False, name: str | None = None,
             comment: str = "") -> str:
        x = self[a]
        q = quantize(value, x.frac)
        cq = q * 2.0**-x.frac
        c_err = 0.0 if exact_const else abs(cq - value) + abs(value) * 2.0**-52
        return self._emit(Op("", Kind.ADDC, x.frac, x.lo + cq, x.hi + cq, 0.0, a=a, const=q,
                             comment=comment, approx=c_err), name)


def _renamed_operands(op: Op, name: str, new: str) -> Op:
    if op.kind is Kind.INPUT:
        return op
    return replace(op, a=new if op.a == name else op.a, b=new if op.b == name else op.b,
                   carry=new if op.carry == name else op.carry)


def _mul_interval(alo: float, ahi: float, blo: float, bhi: float) -> tuple[float, float]:
    p = (alo * blo, alo * bhi, ahi * blo, ahi * bhi)
    return min(p), max(p)


def _square_interval(lo: float, hi: float) -> tuple[float, float]:
    if lo <= 0 <= hi:
        return 0.0, max(lo * lo, hi * hi)
    return min(lo * lo, hi * hi), max(lo * lo, hi * hi)


assert INT32_MAX > SAFE_MAX
