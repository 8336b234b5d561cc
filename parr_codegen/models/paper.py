"""The paper's model of a length error: dl(theta), a polynomial in the single-axis angle, valid on a domain.

A layer below inputs/ (which reads it from the calibration file), calibration/ (which fits it) and codegen/
(which lowers it), so that none of them imports another to get it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class ErrorPolynomial:
    """dl(theta) in mm for theta in degrees, valid on domain_deg only."""

    motion: str
    branch: str
    coefficients: tuple[float, ...]          # highest power first, as in the paper
    domain_deg: tuple[float, float]
    domain_assumed: bool = False
    equation: str = ""
    note: str = ""
    n_points: int | None = None
    fit: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)

    @property
    def order(self) -> int:
        return len(self.coefficients) - 1

    def __call__(self, theta_deg: Any) -> Any:
        return np.polyval(np.asarray(self.coefficients, dtype=float), theta_deg)

    def clamp(self, theta_deg: Any) -> Any:
        """The angle at which the correction is evaluated: held at the nearer domain edge outside it."""
        lo, hi = self.domain_deg
        return np.clip(theta_deg, lo, hi)


def max_abs(p: ErrorPolynomial, lo: float, hi: float) -> tuple[float, float]:
    """max |p| on [lo, hi] and an angle where it is reached: from the ends and the real critical points (exact),
    plus a 257-point grid in case a double critical point comes out of np.roots with a tiny imaginary part."""
    c = np.asarray(p.coefficients, dtype=float)
    candidates = [lo, hi, *np.linspace(lo, hi, 257)[1:-1].tolist()]
    if c.size > 2:
        with np.errstate(all="ignore"):
            roots = np.roots(np.polyder(c))
        candidates += [float(r.real) for r in roots if abs(r.imag) <= 1e-9 * max(1.0, abs(r)) and lo < r.real < hi]
    with np.errstate(all="ignore"):
        values = np.abs(np.polyval(c, np.asarray(candidates)))
    if not np.all(np.isfinite(values)):
        k = int(np.argmin(np.isfinite(values)))
        return float("inf"), candidates[k]
    k = int(np.argmax(values))
    return float(values[k]), candidates[k]
