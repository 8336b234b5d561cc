"""What the summary, the C comments and the evidence say about one kernel (a leaf: the designs of every function
and of parr_ik_track import it, and not each other)."""

from __future__ import annotations

from dataclasses import dataclass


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
    variable: str = ""   # the op whose value is the polynomial's variable t (evidence.approx_check reads the IR from it)
