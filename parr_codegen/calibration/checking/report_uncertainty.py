"""The uncertainty part of the calibration report: each correction with its 95 % band (PNG), and the table of
largest half-widths with the passes an experiment needs for the target half-width (confidence.py).

Drawn from the Calibration as written (reloaded), so the figures show the bands the file stores.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from parr_codegen.calibration.checking.confidence import DEFAULT_TARGET_UM, summarise
from parr_codegen.calibration.checking.figures import cell, png
from parr_codegen.calibration.virtual.cycles import PATHS
from parr_codegen.inputs.calibration import BRANCHES, MOTION_AXIS, MOTIONS, Calibration
from parr_codegen.models.uncertainty import BAND_UNITS, Uncertainty

LEG_COLOUR = {"l1": "tab:blue", "l2": "tab:orange"}


def _paper_figure(cal: Calibration, u: Uncertainty, motion: str) -> bytes:
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for leg in BRANCHES:
        band = u.band("paper", motion, leg)
        if band is None:
            continue
        x = np.asarray(band.grid)
        dl = cal.get(motion, leg)(x)
        hw = band.half_width_mm(u.confidence)
        ax.plot(x, dl, color=LEG_COLOUR[leg], lw=1.5, label=f"{leg}: dl(theta)")
        ax.fill_between(x, dl - hw, dl + hw, color=LEG_COLOUR[leg], alpha=0.25,
                        label=f"{leg}: {u.confidence:.0%} band")
    ax.set_xlabel(f"{MOTION_AXIS[motion]} (deg)")
    ax.set_ylabel("length correction (mm)")
    ax.set_title(f"{motion}: correction and its {u.confidence:.0%} band (paper model)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return png(fig)


def _cycle_figure(u: Uncertainty) -> bytes:
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for path, style in zip(PATHS, ("-", "--", ":")):
        for leg in BRANCHES:
            band = u.band("actuator", path, leg)
            if band is not None:
                ax.plot(band.grid, band.half_width_mm(u.confidence) * 1000.0, style, color=LEG_COLOUR[leg],
                        label=f"{path} {leg}")
    ax.set_xlabel("time along the exercise path from home (s)")
    ax.set_ylabel(f"{u.confidence:.0%} half-width of the command (um)")
    ax.set_yscale("log")
    ax.set_title("Actuator model: uncertainty of the commands along the exercise cycles")
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=3)
    return png(fig)


def section(cal: Calibration, target_um: float = DEFAULT_TARGET_UM) -> tuple[dict[str, bytes], dict[str, Any] | None]:
    """(PNG files, the template's context) of the bands; nothing for a calibration without them."""
    u = cal.uncertainty
    if u is None:
        return {}, None
    files: dict[str, bytes] = {}
    figures = []
    for motion in MOTIONS:
        if any(u.band("paper", motion, leg) for leg in BRANCHES):
            name = f"band_{motion}.png"
            files[name] = _paper_figure(cal, u, motion)
            figures.append({"file": name, "caption": f"{motion}: correction with its {u.confidence:.0%} band"})
    if any(b.model == "actuator" for b in u.bands):
        files["band_cycles.png"] = _cycle_figure(u)
        figures.append({"file": "band_cycles.png", "caption": "actuator model: half-width along the cycles"})
    rows = [{"model": s.band.model, "label": s.band.label, "half_width": cell(s.max_half_width_um, 1),
             "at": cell(s.at, 3), "unit": BAND_UNITS[s.band.model], "passes": s.passes_per_motion,
             "needed": s.passes_needed, "met": s.meets_target} for s in summarise(u, target_um)]
    return files, {"confidence": f"{u.confidence:.0%}", "method": u.method, "target_um": f"{target_um:g}",
                   "replicates": ", ".join(f"{m} {n}" for m, n in u.replicates.items()), "seed": u.seed,
                   "rows": rows, "figures": figures}
