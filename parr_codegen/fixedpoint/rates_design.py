"""The rates family's lowered designs (parr_jacobian, parr_ik_rates): the ops of one piece over the MAW, which of
them the C writes where, the arguments it tests besides the angles, and the limit an output is tested against.

A leaf like track_design: the design (fixedpoint.design), the templates' view and the bit-exact model read it,
and it imports no lowering.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from parr_codegen.api import Function, Status
from parr_codegen.fixedpoint.ops import Op
from parr_codegen.fixedpoint.piece import Piece

#: the segment-table parameter that marks f = k / sqrt(s_c + s_h t) with k = value * pi/180, pi exact (the
#: (pi/180)/l table; evidence.approx_check checks it against that f)
RSQRT_PARAM = "k_pi_180"


#: parr_joint_torques' g_i = force_i 180/(1000 pi): the ops whose rounded constant the evidence checks
FORCE_GAIN_PREFIX = "g_l"

#: the unit of a bound macro: millionths of its outputs' unit (the macro is ceil(bound * 1e6))
MILLIONTHS = {"mm/deg": "nm/deg", "mm/s": "nm/s", "N m": "uN m"}


@dataclass(frozen=True)
class Written:
    """One int32 the C writes when the pose is accepted: `lvalue` = the op `op`."""

    lvalue: str                     # "jac[0][1]", "len[0]", "rate[1]"
    op: str
    what: str                       # "d l1/d beta", "l1", "d l1/dt"
    unit: str                       # of the value it stands for: "mm/deg", "mm", "mm/s"
    frac: int                       # its format


@dataclass(frozen=True)
class RangedArg:
    """An int32 argument besides the angles, tested first like them: outside [-limit_q, limit_q] the function
    returns PARR_OUT_OF_RANGE and writes nothing."""

    name: str                       # "dalpha", "force_l1": its input op
    limit_q: int
    macro: str                      # the limit's header macro, "PARR_MAX_RATE"
    frac: int
    unit: str = "deg/s"
    c_expr: str = ""                # how the C reads it when it is not a parameter of its own: "force[0]"

    @property
    def reads(self) -> str:
        """The C expression of the argument."""
        return self.c_expr or self.name


@dataclass(frozen=True)
class OutputLimit:
    """Outputs tested after they are written: |value| > test_q returns `status` (the outputs stay written).

    test_q is the limit less the outputs' proven error, so PARR_OK proves |true value| <= the limit."""

    ops: tuple[str, ...]
    limit_q: int                    # the limit in the outputs' format (the header macro's value)
    test_q: int
    macro: str
    status: Status


@dataclass(frozen=True)
class RatesDesign:
    """A rates-family function from one piece over the whole MAW.

    `piece` holds every op (parr_ik's up to its lengths, then H and (pi/180)/l and what follows) with parr_ik's
    lengths as its outputs, so its reach tests are parr_ik's; `written` says what the C writes, in order;
    `bounded` names the ops the function's bound macro bounds (its `unit`, in the format `frac`), computed from
    `factors` by products and sums.
    """

    api: Function
    piece: Piece
    written: tuple[Written, ...]
    bounded: tuple[str, ...]
    frac: int                                       # the bounded outputs' format
    bound: float                                    # in `unit`: max over the bounded ops of |fixed - exact|
    unit: str                                       # "mm/deg" (parr_jacobian), "mm/s", "N m" (parr_joint_torques)
    dropped: float = 0.0                            # mm^2/rad: the fused phases' residuals in H (in `bound`)
    args: tuple[RangedArg, ...] = ()
    limit: OutputLimit | None = None
    #: the ops the bounded outputs are computed from (H_ik renormalised, (pi/180)/l_i): where the evidence cuts
    #: the proof of rounding, between the polynomial and table stages and the products that follow them
    factors: tuple[str, ...] = ()
    #: ops between the factors and the bounded outputs that are proven as outputs of their own (parr_ik_rates:
    #: parr_jacobian's elements, from the factors; the speeds then from them), so each script stays small
    inner: tuple[str, ...] = ()
    #: the function whose C computes `core_ops` for this one (parr_ik_rates calls parr_jacobian for J, and parr_ik
    #: for the lengths: one copy of that code in flash); "" when the function computes every op itself
    core: str = ""
    core_ops: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        return self.api.name

    @property
    def ops(self) -> tuple[Op, ...]:
        return self.piece.ops

    @property
    def bound_value(self) -> int:
        """The bound macro's value: millionths of the unit's mm (nm/deg, nm/s), rounded up."""
        return math.ceil(self.bound * 1e6)

    @property
    def bound_unit(self) -> str:
        """The bound macro's unit: nm/deg, nm/s, uN m."""
        return MILLIONTHS[self.unit]

    @property
    def full_scale(self) -> float:
        """The bounded outputs' format's full-scale range: 2^32 LSBs."""
        return 2.0 ** (32 - self.frac)

    @property
    def jac(self) -> tuple[tuple[str, ...], ...]:
        """parr_jacobian's elements by row (l1, l2) and column (alpha, beta, gamma)."""
        ops = [w.op for w in self.written]
        cols = len(self.api.angles)
        return tuple(tuple(ops[i * cols:(i + 1) * cols]) for i in range(len(ops) // cols))

    def op(self, name: str) -> Op:
        return next(o for o in self.piece.ops if o.name == name)

    def range_q(self, i: int, k: int) -> tuple[int, int]:
        """The int32 range jac[i][k] is proven to lie in."""
        return self.op(self.jac[i][k]).range_q
