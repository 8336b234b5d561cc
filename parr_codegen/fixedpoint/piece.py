"""One branch of a lowered function, and its reach tests: a leaf of the design, so that the design (fixedpoint.design)
and parr_jacobian's own design (fixedpoint.rates_design) can both hold pieces without importing each other."""

from __future__ import annotations

from dataclasses import dataclass

from parr_codegen.api import Status
from parr_codegen.fixedpoint.kernel_info import KernelInfo
from parr_codegen.fixedpoint.ops import Op
from parr_codegen.fixedpoint.segments import SegmentTable


@dataclass(frozen=True)
class ReachCheck:
    """The test of one output against the actuators' reach: only the sides its proven range can cross."""

    output: str                      # the op holding the length the piece would write
    below: bool                      # its proven range reaches below the window: tested
    above: bool                      # ... above it: tested


@dataclass(frozen=True)
class Piece:
    """One branch of a function: inputs lo_q <= x <= hi_q (raw int32) evaluate `ops` into `outputs`."""

    lo_q: int
    hi_q: int
    status: Status
    ops: tuple[Op, ...]
    outputs: tuple[str, str]
    label: str
    bound: float                      # mm, max over both outputs
    kernels: tuple[KernelInfo, ...]
    tables: tuple[SegmentTable, ...] = ()   # the flash tables its LOAD ops read
    #: the reach tests before len is written (empty: both outputs proven inside the window, nothing to test)
    reach: tuple[ReachCheck, ...] = ()
