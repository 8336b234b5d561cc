"""What an IR op is and what it means: the op kinds, and ONE table giving per kind its C and its evaluation.

The renderer (codegen.render) spells an op with `c_expression`, the bit-exact model (fixedpoint.model) runs it
with `evaluate`: both read the same row of `RULES`, so the C and the model cannot drift apart, and a new kind
is one enum member plus one row. The products follow the rule of fixedpoint.rules (floor(a*b / 2**s)); the C
helpers they name live in templates/_runtime.c.j2.

The hash-consing key of an op (`Op.key`) is the op itself minus its presentation (name, comment): two ops that
differ in any field that changes their value or their proof are never shared, whatever a builder method forgets.
"""

from __future__ import annotations

import math

from collections.abc import Callable
from dataclasses import dataclass, replace
from enum import Enum

import numpy as np

from parr_codegen.errors import GenerationError
from parr_codegen.fixedpoint.rules import INT32_MAX, INT32_MIN, mul_floor


class Kind(Enum):
    """The op kinds of the IR: every op is one int32 operation (or a function argument)."""

    INPUT = "input"     # the function argument named `a` (already range-checked)
    SCALE = "scale"     # a * const with const = 2**k, exact
    OFFSET = "offset"   # a - const (same format), exact
    MUL = "mul"         # floor(a * b / 2**shift)
    MULC = "mulc"       # floor(a * const / 2**shift)
    ADD = "add"         # a + b (same format)
    SUB = "sub"         # a - b (same format)
    ADDC = "addc"       # a + const (same format)
    SEG_INDEX = "seg_index"   # a table's segment: (uint32)(a - const) >> shift, an integer in [0, n)
    SEG_LOCAL = "seg_local"   # the local variable in its segment, Q31: (int32)((uint32)a << (32 - shift))
    LOAD = "load"             # table[a][const]: a coefficient of the row a selects (flash)


@dataclass(frozen=True)
class Op:
    """One int32 value: how it is computed (kind, operands, const, shift) and what is proven about it."""

    name: str
    kind: Kind
    frac: int           # Q-format: fraction bits of the int32
    lo: float           # proven interval of the fixed-point value, real units
    hi: float
    err: float          # proven bound on |fixed value - true value|, real units
    a: str = ""
    b: str = ""
    const: int = 0
    shift: int = 0
    comment: str = ""
    table: str = ""                          # LOAD: the name of the table read ...
    rows: tuple[tuple[int, ...], ...] = ()   # ... and its integers (the model reads them; part of the key)
    #: where err comes from beyond the op's own arithmetic (set by Builder.widen_error; evidence.error_parts
    #: splits err into the rounding Gappa proves and the approximation checked by interval arithmetic):
    approx: float = 0.0                      # approximation added here (a kernel's bound, a constant's residual)
    carry: str = ""                          # a kernel's input whose WHOLE error enters here ...
    lipschitz: float = 0.0                   # ... times this bound on |f'| (err(carry) * lipschitz)

    @property
    def max_abs(self) -> float:
        return max(abs(self.lo), abs(self.hi))

    @property
    def range_q(self) -> tuple[int, int]:
        """The claimed range as the int32 values it allows (exact: scaling by 2**frac is exact in floats)."""
        return math.ceil(self.lo * 2.0**self.frac), math.floor(self.hi * 2.0**self.frac)

    @property
    def operands(self) -> tuple[str, ...]:
        """The ops this one reads (an input reads a function argument, not an op)."""
        return () if self.kind is Kind.INPUT else tuple(x for x in (self.a, self.b) if x)

    def key(self) -> Op:
        """The hash-consing key: every field but the presentation (name, comment); the operands of a
        commutative kind in a canonical order."""
        a, b = (min(self.a, self.b), max(self.a, self.b)) if RULES[self.kind].commutative else (self.a, self.b)
        return replace(self, name="", comment="", a=a, b=b)


def fits_int32(v: int, what: str = "an integer constant") -> int:
    """Every integer constant of the generated C passes here: it fits int32_t, or generation fails (never a
    truncated or silently retyped literal). Callers that know the input key re-raise naming it."""
    if not INT32_MIN <= v <= INT32_MAX:
        raise GenerationError(f"{what} = {v} does not fit int32_t [{INT32_MIN}, {INT32_MAX}]")
    return v


def c_int(v: int, what: str = "an integer constant") -> str:
    """An int32 literal in C: INT32_C(v), or INT32_MIN, whose negation would overflow as a literal."""
    v = fits_int32(v, what)
    return f"INT32_C({v})" if v > INT32_MIN else "INT32_MIN"


def _c_product(a: str, b: str, shift: int) -> str:
    """floor(a*b / 2**shift) by the runtime helper for the shift: SMULL's high word, and a shift of it or below it."""
    if shift < 32:
        return f"parr_mullo({a}, {b}, {shift}u)"
    high = f"parr_sqhi({a})" if a == b else f"parr_mulhi({a}, {b})"   # a square: Eva sees it is >= 0
    return high if shift == 32 else f"parr_asr({high}, {shift - 32}u)"


Value = np.ndarray
_U32 = np.int64(0xFFFFFFFF)


def _seg_local(op: Op, a: Value) -> Value:
    u = ((a & _U32) << np.int64(32 - op.shift)) & _U32
    return u - np.int64(2**32) * (u >= 2**31)


@dataclass(frozen=True)
class KindRule:
    """Everything that depends on an op's kind."""

    c_expression: Callable[[Op], str] | None          # the C right-hand side; None: not a statement (an argument)
    evaluate: Callable[[Op, Value, Value | None], Value]   # (op, value of a, value of b) -> int64 values
    family: str                                       # what the op counts as: "input" | "mul" | "add" | "scale"
    commutative: bool = False
    #: the Q-format of the op's constant, given its operand's format (for the C comment); None: not shown
    const_frac: Callable[[Op, int], int] | None = None


RULES: dict[Kind, KindRule] = {
    Kind.INPUT: KindRule(None, lambda op, a, b: np.asarray(a, dtype=np.int64), "input"),
    Kind.SCALE: KindRule(lambda op: f"{op.a} * {c_int(op.const)}",
                         lambda op, a, b: a * np.int64(op.const), "scale"),
    Kind.OFFSET: KindRule(lambda op: f"{op.a} - {c_int(op.const)}",
                          lambda op, a, b: a - np.int64(op.const), "add"),
    Kind.MUL: KindRule(lambda op: _c_product(op.a, op.b, op.shift),
                       lambda op, a, b: mul_floor(a, b, op.shift), "mul", commutative=True),
    Kind.MULC: KindRule(lambda op: _c_product(op.a, c_int(op.const), op.shift),
                        lambda op, a, b: mul_floor(a, op.const, op.shift), "mul",
                        const_frac=lambda op, a_frac: op.frac + op.shift - a_frac),
    Kind.ADD: KindRule(lambda op: f"{op.a} + {op.b}", lambda op, a, b: a + b, "add", commutative=True),
    Kind.SUB: KindRule(lambda op: f"{op.a} - {op.b}", lambda op, a, b: a - b, "add"),
    Kind.ADDC: KindRule(lambda op: f"{op.a} + {c_int(op.const)}", lambda op, a, b: a + np.int64(op.const), "add",
                        const_frac=lambda op, a_frac: op.frac),
    Kind.SEG_INDEX: KindRule(lambda op: f"parr_seg_index({op.a}, UINT32_C({op.const & 0xFFFFFFFF}), {op.shift}u)",
                             lambda op, a, b: ((a - np.int64(op.const)) & _U32) >> np.int64(op.shift), "table"),
    Kind.SEG_LOCAL: KindRule(lambda op: f"parr_seg_local({op.a}, {op.shift}u)",
                             lambda op, a, b: _seg_local(op, a), "table"),
    Kind.LOAD: KindRule(lambda op: f"{op.table}[{op.a}][{op.const}]",
                        lambda op, a, b: np.asarray(op.rows, dtype=np.int64)[a, op.const], "table"),
}

assert set(RULES) == set(Kind), "every op kind needs its row"


#: the kinds whose value is arithmetic on their operands (`ideal`); the others are arguments and table reads
ARITHMETIC = frozenset({Kind.SCALE, Kind.OFFSET, Kind.ADDC, Kind.ADD, Kind.SUB, Kind.MUL, Kind.MULC})


def ideal(op: Op, a_frac: int, x, y, const):
    """What an arithmetic op means in exact arithmetic (its *ideal* value), in any number type with + - *.

    x, y: its operands' ideal values; a_frac: the format of its first operand; const(k, e): the number k 2^e in
    that type. A constant's value is the one its op's formats imply (RULES' const_frac), as in the C. The
    evidence evaluates the IR by this one meaning, in interval Taylor arithmetic and in SymPy alike."""
    k = op.kind
    if k is Kind.SCALE:
        return x * const(1, -op.shift)
    if k is Kind.OFFSET:
        return x - const(op.const, -a_frac)
    if k is Kind.ADDC:
        return x + const(op.const, -op.frac)
    if k is Kind.ADD:
        return x + y
    if k is Kind.SUB:
        return x - y
    if k is Kind.MUL:
        return x * y
    if k is Kind.MULC:
        return x * const(op.const, -(op.frac + op.shift - a_frac))
    raise ValueError(f"{op.name}: a {k.value} op has no arithmetic meaning (its value is its fixed value)")
