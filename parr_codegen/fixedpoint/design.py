"""The lowered design: plain, frozen dataclasses that the lowering produces and everything after it reads.

The C templates (through codegen.render) and the bit-exact Python model (fixedpoint.model) consume the same
design, so they cannot disagree; neither imports the lowering that builds it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from parr_codegen.fixedpoint.ops import Op
from parr_codegen.fixedpoint.segments import SegmentTable

STATUS_OK = "PARR_OK"
STATUS_OUTSIDE = "PARR_OUTSIDE_CALIBRATION"


@dataclass(frozen=True)
class KernelInfo:
    """What the summary and the C comments say about one kernel."""

    output: str                      # the op holding the result
    function: str
    degree: int
    approx_error: float
    unit: str                        # of approx_error: "mm", or "" for a dimensionless sin/cos
    poly: tuple[float, ...] = ()     # sin/cos: the rounded polynomial in t (monomial, low to high) ...
    domain: tuple[float, float] = (0.0, 0.0)   # ... on |t| <= X ...
    scale: float = 0.0               # ... approximating sin(scale t) or cos(scale t) (for independent checks)
    phase: float = 0.0               # sin/cos: of (angle - phase), degrees, exactly (amplitude-phase fusion)
    theta: tuple[float, float] = (0.0, 0.0)   # single-axis piece: its angle theta = theta[0] + theta[1] t (deg)
    source: tuple = ()   # ... (axis, motion, branch, held angle or None)


@dataclass(frozen=True)
class Piece:
    """One branch of a function: inputs lo_q <= x <= hi_q (raw int32) evaluate `ops` into `outputs`."""

    lo_q: int
    hi_q: int
    status: str
    ops: tuple[Op, ...]
    outputs: tuple[str, str]
    label: str
    bound: float                      # mm, max over both outputs
    kernels: tuple[KernelInfo, ...]
    tables: tuple[SegmentTable, ...] = ()   # the flash tables its LOAD ops read


@dataclass(frozen=True)
class FunctionIR:
    name: str
    args: tuple[str, ...]             # axis names, in argument order
    pieces: tuple[Piece, ...]         # ordered by lo_q; cover the MAW of the (single) selector argument
    bound: float                      # mm

    @property
    def selector(self) -> str:
        return self.args[0]


@dataclass(frozen=True)
class Lowered:
    angle_frac: int
    length_frac: int
    limits_q: dict[str, tuple[int, int]]   # MAW in the angle format (inclusive)
    l0: float                              # home length, mm (exact reference)
    l0_q: int
    functions: tuple[FunctionIR, ...]
    length_range: tuple[float, float]      # proven range of l over the MAW, mm

    @property
    def bound_mm(self) -> float:
        return max(f.bound for f in self.functions)

    @property
    def bound_nm(self) -> int:
        return math.ceil(self.bound_mm * 1e6)

    def function(self, name: str) -> FunctionIR:
        return next(f for f in self.functions if f.name == name)
