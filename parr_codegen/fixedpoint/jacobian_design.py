"""parr_jacobian's lowered design: the ops of one piece over the MAW and which of them the C writes to jac[2][3].

A leaf like track_design: the design (fixedpoint.design), the templates' view and the bit-exact model read it,
and it imports no lowering.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from parr_codegen.api import Function
from parr_codegen.fixedpoint.ops import Op
from parr_codegen.fixedpoint.piece import Piece

#: the segment-table parameter that marks f = k / sqrt(s_c + s_h t) with k = value * pi/180, pi exact (the
#: (pi/180)/l table; evidence.approx_check checks it against that f)
RSQRT_PARAM = "k_pi_180"

@dataclass(frozen=True)
class JacobianDesign:
    """jac[i][k] = d l_i / d angle_k in Q`frac` mm/deg, from one piece over the whole MAW.

    `piece` holds every op (parr_ik's up to its lengths, then H and (pi/180)/l) with parr_ik's lengths as its
    outputs, so its reach tests are parr_ik's; `jac` names the ops the C writes, row by row.
    """

    api: Function
    piece: Piece
    jac: tuple[tuple[str, ...], ...]                # 2 x 3 op names
    frac: int                                       # the Jacobian format's fraction bits
    bound: float                                    # mm/deg: max over the six |jac - exact|
    dropped: float = 0.0                            # mm^2/rad: the fused phases' residuals in H (in `bound`)

    @property
    def name(self) -> str:
        return self.api.name

    @property
    def ops(self) -> tuple[Op, ...]:
        return self.piece.ops

    @property
    def bound_nm_per_deg(self) -> int:
        """The bound macro's value: nm/deg, rounded up."""
        return math.ceil(self.bound * 1e6)

    @property
    def full_scale(self) -> float:
        """The output format's full-scale range, mm/deg: 2^32 LSBs."""
        return 2.0 ** (32 - self.frac)

    def op(self, name: str) -> Op:
        return next(o for o in self.piece.ops if o.name == name)

    def range_q(self, i: int, k: int) -> tuple[int, int]:
        """The int32 range jac[i][k] is proven to lie in."""
        return self.op(self.jac[i][k]).range_q
