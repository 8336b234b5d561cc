"""What a calibration's bands tell a team: the largest 95 % half-width of each correction, and the passes an
experiment needs for a target half-width.

Planning rule: a band's standard error falls as 1 / sqrt(G) with the number G of passes per motion (of the same
protocol, noise and steps: more passes average more noise, and the bootstrap's spread shrinks alike), so the
passes needed for a target half-width w are ceil(G_h (h / w)^2), h the band's largest half-width and G_h the passes
per motion the band was estimated from. Repeated runs of the whole protocol count as passes of every motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from parr_codegen.models.uncertainty import BAND_UNITS, Band, Uncertainty

#: the half-width `calibrate --report` plans for by default, micrometres, and what --target-um accepts: from a tenth
#: of a micrometre (below any actuator's resolution) to a millimetre (above any correction)
DEFAULT_TARGET_UM = 10.0
MIN_TARGET_UM, MAX_TARGET_UM = 0.1, 1000.0


@dataclass(frozen=True)
class BandSummary:
    band: Band
    max_half_width_um: float
    at: float                 # grid point of the largest half-width (deg or s)
    passes_per_motion: int    # G_h of the band's data
    passes_needed: int        # for the target half-width

    @property
    def meets_target(self) -> bool:
        return self.passes_needed <= self.passes_per_motion


def passes_per_motion(band: Band) -> int:
    """G_h: the paper bands come from one motion's passes; the actuator bands from every motion's (dof = sum G_h-1
    over the motions, with equal G_h in a protocol's file)."""
    if band.model == "paper":
        return band.passes
    motions = max(band.passes - band.dof, 1)
    return max(band.passes // motions, 1)


def summarise(u: Uncertainty, target_um: float = DEFAULT_TARGET_UM) -> tuple[BandSummary, ...]:
    out = []
    for b in u.bands:
        hw = b.half_width_mm(u.confidence) * 1000.0
        k = int(np.argmax(hw))
        g = passes_per_motion(b)
        need = max(1, math.ceil(g * (float(hw[k]) / target_um) ** 2)) if target_um > 0 else 0
        out.append(BandSummary(b, float(hw[k]), b.grid[k], g, need))
    return tuple(out)


def summary_text(u: Uncertainty, target_um: float = DEFAULT_TARGET_UM) -> str:
    lines = [f"uncertainty of the commanded corrections ({u.confidence:.0%} pointwise bands; "
             + ", ".join(f"{m} {n} pass resamples" for m, n in u.replicates.items()) + f", seed {u.seed}):",
             f"model     band          largest half-width     passes/motion  for {target_um:g} um"]
    for s in summarise(u, target_um):
        b = s.band
        where = f"at {s.at:g} {BAND_UNITS[b.model]}"
        need = f"{s.passes_needed} passes" + (" (met)" if s.meets_target else "")
        lines.append(f"{b.model:<9} {b.label:<13} {s.max_half_width_um:>8.1f} um {where:<13} {s.passes_per_motion:>6}"
                     f"         {need}")
    return "\n".join(lines) + "\n"
