"""Error budgets: how much approximation error each term of l_i may carry, from its sensitivity.

A sin/cos kernel whose term barely moves l_i can be much coarser than one that dominates it. The sensitivity of
term s is S_s = max over the MAW and both legs of |dl_i/ds| = |d(l_i^2)/ds| / (2 l_i); giving each of n terms
the share e_s = budget / (n S_s) makes every term contribute the same to the output error.

The allocation only *chooses* targets: the proven bound is still what the IR's error propagation derives from
the kernels as built, so a coarse grid here can cost accuracy headroom, never soundness.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import sympy as sp

#: grid of the sensitivity scan (degrees); a choice of targets, not part of any proof
SCAN_STEP_DEG = 2.0


def sensitivities(l_sq: Sequence[sp.Expr], terms: Sequence[sp.Symbol], angles: Mapping[str, tuple[sp.Symbol, sp.Symbol]],
                  limits_deg: Mapping[str, tuple[float, float]], step_deg: float = SCAN_STEP_DEG) -> dict[sp.Symbol, float]:
    """max |dl_i/d term| over a grid of the MAW and over the legs, for each term (mm per unit of the term).

    l_sq: l_i^2 as polynomials in the sin/cos symbols; angles: axis -> (sin symbol, cos symbol).
    """
    syms = [s for ax in angles for s in angles[ax]]
    grids = []
    for ax in angles:
        lo, hi = limits_deg[ax]
        grids.append(np.radians(np.linspace(lo, hi, max(2, int(math.ceil((hi - lo) / step_deg)) + 1))))
    mesh = np.meshgrid(*grids, indexing="ij", sparse=True)
    values: list[np.ndarray] = []
    for g in mesh:
        values += [np.sin(g), np.cos(g)]
    shape = np.broadcast_shapes(*(g.shape for g in mesh))
    out = {t: 0.0 for t in terms}
    for e in l_sq:
        length = np.sqrt(np.broadcast_to(sp.lambdify(syms, e, "numpy")(*values), shape))
        for t in terms:
            d = np.broadcast_to(sp.lambdify(syms, sp.diff(e, t), "numpy")(*values), shape)
            out[t] = max(out[t], float(np.max(np.abs(d) / (2 * length))))
    return out


def allocate(sens: Mapping[sp.Symbol, float], budget: float, floor: float = 1e-12,
             ceiling: float = 1e-2) -> dict[sp.Symbol, float]:
    """Equal contributions: e_s = budget / (n S_s), clamped to [floor, ceiling] (a term with no effect gets ceiling)."""
    n = max(1, sum(1 for s in sens.values() if s > 0))
    return {t: min(ceiling, max(floor, budget / (n * s))) if s > 0 else ceiling for t, s in sens.items()}


__all__ = ["sensitivities", "allocate", "SCAN_STEP_DEG"]
