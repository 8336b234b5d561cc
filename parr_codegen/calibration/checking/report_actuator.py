"""The actuator model's part of the calibration report: per leg, error against stroke in both directions, the
identified loop, and the residuals per pass (PNG), plus its parameters and statistics for index.html.

The parameters shown come from the Calibration as written (reloaded), the points from the fit's data.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from parr_codegen.calibration.fitting.actuator_fit import LegFit
from parr_codegen.models.hysteresis import ActuatorHysteresis
from parr_codegen.calibration.checking.figures import cell, png

DIRECTION_STYLE = {1: ("extending", "tab:blue"), -1: ("retracting", "tab:red")}


def _loop(act: ActuatorHysteresis, points: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """A command cycle from home over the extending/retracting range: out to the top, down to the bottom, home."""
    lo, hi = act.stroke_range_mm
    u = np.concatenate([np.linspace(0, hi, points), np.linspace(hi, lo, 2 * points), np.linspace(lo, 0, points)])
    return u, act.reached(u)


def error_figure(leg: LegFit, act: ActuatorHysteresis) -> bytes:
    """Commanded minus reached stroke against the commanded stroke, per direction, with the model's loop."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for d, (label, colour) in DIRECTION_STYLE.items():
        m = leg.direction == d
        ax.plot(leg.u[m], leg.u[m] - leg.y[m], ".", ms=4, color=colour, label=f"measured, {label}")
    u, y = _loop(act)
    ax.plot(u, u - y, "k-", lw=1, label="model, one cycle from home")
    ax.set_xlabel(f"commanded stroke of {leg.leg} (mm from home)")
    ax.set_ylabel("commanded - reached stroke (mm)")
    ax.set_title(f"{leg.leg}: error against stroke in both directions")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return png(fig)


def loop_figure(leg: LegFit, act: ActuatorHysteresis) -> bytes:
    """The identified hysteresis: the PI part's deviation from its gain line over a cycle, and h's deviation."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2))
    u, _ = _loop(act)
    v = act.operator(u)
    a1.plot(u, v - u, "k-", lw=1)
    a1.set_xlabel("command u (mm)")
    a1.set_ylabel("P[u] - u (mm)")
    a1.set_title(f"{leg.leg}: identified play loop (gain {act.operator.gain:.3f})")
    a1.grid(True, alpha=0.3)
    grid = np.linspace(*act.stroke_range_mm, 200)
    a2.plot(grid, act.h(grid) - grid, "k-", lw=1)
    a2.set_xlabel("v (mm)")
    a2.set_ylabel("h(v) - v (mm)")
    a2.set_title(f"output polynomial h, order {len(act.output_poly) - 1}")
    a2.grid(True, alpha=0.3)
    fig.tight_layout()
    return png(fig)


def residual_figure(leg: LegFit) -> bytes:
    """Residual of every row, grouped by pass (as numbered in the file), per direction; the CV RMS per pass."""
    fig, ax = plt.subplots(figsize=(8, 4.2))
    ids = np.unique(leg.passes)
    pos = np.searchsorted(ids, leg.passes)
    for d, (label, colour) in DIRECTION_STYLE.items():
        m = leg.direction == d
        jitter = (np.arange(m.sum()) % 7 - 3) * 0.04
        ax.plot(pos[m] + jitter, leg.residual[m], ".", ms=4, color=colour, label=f"fit residual, {label}")
    ax.plot(np.arange(ids.size), leg.cv_rms_mm, "ks", ms=5, label="leave-one-pass-out RMS")
    ax.set_xticks(np.arange(ids.size), [str(i + 1) for i in ids])
    ax.axhline(0, color="grey", lw=0.8)
    ax.set_xlabel("pass")
    ax.set_ylabel("reached - model (mm)")
    ax.set_title(f"{leg.leg}: residuals per pass")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return png(fig)


def actuator_rows(cal: Any) -> list[dict[str, Any]]:
    """One table row per leg from the written calibration: parameters and the fit's statistics."""
    rows = []
    for a in cal.actuators:
        f = a.fit
        rows.append({"leg": a.leg, "gain": cell(a.operator.gain), "widths": [cell(w) for w in a.operator.widths],
                     "weights": [cell(w) for w in a.operator.weights], "home_from": a.operator.home_from,
                     "output_poly": [cell(c) for c in a.output_poly],
                     "extending": [cell(x, 3) for x in a.extending_range_mm],
                     "retracting": [cell(x, 3) for x in a.retracting_range_mm],
                     "stats": [(k, cell(f[k], 4)) for k in ("residual_std_mm", "residual_max_mm", "cv_rms_pooled_mm")
                               if k in f] + [("r2", cell(f.get("r2", float("nan")), 6))],
                     "method": f.get("method", "")})
    return rows


def actuator_figures(cal: Any, legs: Sequence[LegFit]) -> tuple[dict[str, bytes], list[dict[str, str]]]:
    files: dict[str, bytes] = {}
    figures = []
    for leg, act in zip(legs, cal.actuators):
        for name, data, caption in ((f"actuator_{leg.leg}_error.png", error_figure(leg, act),
                                     f"{leg.leg}: commanded - reached stroke against stroke, both directions"),
                                    (f"actuator_{leg.leg}_loop.png", loop_figure(leg, act),
                                     f"{leg.leg}: the identified loop"),
                                    (f"actuator_{leg.leg}_residuals.png", residual_figure(leg),
                                     f"{leg.leg}: residuals per pass")):
            files[name] = data
            figures.append({"file": name, "caption": caption})
    return files, figures
