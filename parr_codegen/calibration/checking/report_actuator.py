"""The actuator model's part of the calibration report: per leg, error against stroke in both directions, the
identified loop, and the residuals per pass (PNG), plus its parameters and statistics for index.html; the same
for the AD/AB servo's model (servo command against measured gamma, in degrees) when the calibration has one.

The parameters shown come from the Calibration as written (reloaded), the points from the fit's data.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from parr_codegen.calibration.fitting.actuator_fit import SERVO_CHANNEL, LegFit
from parr_codegen.inputs.servo import SERVO
from parr_codegen.models.hysteresis import ActuatorHysteresis
from parr_codegen.calibration.checking.figures import cell, png

DIRECTION_COLOURS = {1: "tab:blue", -1: "tab:red"}


def _styles(leg: LegFit) -> dict[int, tuple[str, str]]:
    """direction -> (its word in the channel's language, colour)."""
    up, down = leg.channel.directions
    return {1: (up, DIRECTION_COLOURS[1]), -1: (down, DIRECTION_COLOURS[-1])}


def _command_name(leg: LegFit) -> str:
    return "servo command" if leg.leg == SERVO else f"commanded stroke of {leg.leg}"


def _loop(act: ActuatorHysteresis, points: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """A command cycle from home over the extending/retracting range: out to the top, down to the bottom, home."""
    lo, hi = act.stroke_range_mm
    u = np.concatenate([np.linspace(0, hi, points), np.linspace(hi, lo, 2 * points), np.linspace(lo, 0, points)])
    return u, act.reached(u)


def error_figure(leg: LegFit, act: ActuatorHysteresis) -> bytes:
    """Commanded minus reached stroke (or gamma) against the command, per direction, with the model's loop."""
    unit = leg.channel.unit
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for d, (label, colour) in _styles(leg).items():
        m = leg.direction == d
        ax.plot(leg.u[m], leg.u[m] - leg.y[m], ".", ms=4, color=colour, label=f"measured, {label}")
    u, y = _loop(act)
    ax.plot(u, u - y, "k-", lw=1, label="model, one cycle from home")
    ax.set_xlabel(f"{_command_name(leg)} ({unit} from home)")
    ax.set_ylabel(f"commanded - reached {'gamma' if leg.leg == SERVO else 'stroke'} ({unit})")
    ax.set_title(f"{leg.leg}: error against {'command' if leg.leg == SERVO else 'stroke'} in both directions")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return png(fig)


def loop_figure(leg: LegFit, act: ActuatorHysteresis) -> bytes:
    """The identified hysteresis: the PI part's deviation from its gain line over a cycle, and h's deviation."""
    unit = leg.channel.unit
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2))
    u, _ = _loop(act)
    v = act.operator(u)
    a1.plot(u, v - u, "k-", lw=1)
    a1.set_xlabel(f"command u ({unit})")
    a1.set_ylabel(f"P[u] - u ({unit})")
    a1.set_title(f"{leg.leg}: identified play loop (gain {act.operator.gain:.3f})")
    a1.grid(True, alpha=0.3)
    grid = np.linspace(*act.stroke_range_mm, 200)
    a2.plot(grid, act.h(grid) - grid, "k-", lw=1)
    a2.set_xlabel(f"v ({unit})")
    a2.set_ylabel(f"h(v) - v ({unit})")
    a2.set_title(f"output polynomial h, order {len(act.output_poly) - 1}")
    a2.grid(True, alpha=0.3)
    fig.tight_layout()
    return png(fig)


def residual_figure(leg: LegFit) -> bytes:
    """Residual of every row, grouped by pass (as numbered in the file), per direction; the CV RMS per pass."""
    fig, ax = plt.subplots(figsize=(8, 4.2))
    ids = np.unique(leg.passes)
    pos = np.searchsorted(ids, leg.passes)
    for d, (label, colour) in _styles(leg).items():
        m = leg.direction == d
        jitter = (np.arange(m.sum()) % 7 - 3) * 0.04
        ax.plot(pos[m] + jitter, leg.residual[m], ".", ms=4, color=colour, label=f"fit residual, {label}")
    ax.plot(np.arange(ids.size), leg.cv_rms_mm, "ks", ms=5, label="leave-one-pass-out RMS")
    ax.set_xticks(np.arange(ids.size), [str(i + 1) for i in ids])
    ax.axhline(0, color="grey", lw=0.8)
    ax.set_xlabel("pass")
    ax.set_ylabel(f"reached - model ({leg.channel.unit})")
    ax.set_title(f"{leg.leg}: residuals per pass")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return png(fig)


def model_row(a: ActuatorHysteresis, unit: str = "mm", directions: tuple[str, str] = ("extending", "retracting")
              ) -> dict[str, Any]:
    """One table row from the written calibration: a leg's (or the servo's) parameters and fit statistics, the
    statistics' keys in its unit, and its cross-validated RMS per direction of travel."""
    f = a.fit
    keys = [f"residual_std_{unit}", f"residual_max_{unit}", f"cv_rms_pooled_{unit}"]
    keys += [f"cv_rms_{d}_{unit}" for d in directions] if unit != "mm" else []
    return {"leg": a.leg, "gain": cell(a.operator.gain), "widths": [cell(w) for w in a.operator.widths],
            "weights": [cell(w) for w in a.operator.weights], "home_from": a.operator.home_from,
            "output_poly": [cell(c) for c in a.output_poly],
            "extending": [cell(x, 3) for x in a.extending_range_mm],
            "retracting": [cell(x, 3) for x in a.retracting_range_mm],
            "stats": [(k, cell(f[k], 4)) for k in keys if k in f] + [("r2", cell(f.get("r2", float("nan")), 6))],
            "method": f.get("method", "")}


def actuator_rows(cal: Any) -> list[dict[str, Any]]:
    """One table row per leg from the written calibration: parameters and the fit's statistics."""
    return [model_row(a) for a in cal.actuators]


def servo_row(cal: Any) -> dict[str, Any] | None:
    """The servo's table row (degrees; ranges of gamma increasing / decreasing), None without a servo model."""
    return None if cal.servo is None else model_row(cal.servo, "deg", SERVO_CHANNEL.directions)


def actuator_figures(cal: Any, legs: Sequence[LegFit], servo: LegFit | None = None
                     ) -> tuple[dict[str, bytes], list[dict[str, str]]]:
    """Each leg's three figures, then the servo's (servo_error.png, servo_loop.png, servo_residuals.png)."""
    files: dict[str, bytes] = {}
    figures = []
    pairs = list(zip(legs, cal.actuators)) + ([(servo, cal.servo)] if servo is not None and cal.servo else [])
    for leg, act in pairs:
        prefix = SERVO if leg.leg == SERVO else f"actuator_{leg.leg}"
        what = "gamma against the command" if leg.leg == SERVO else "stroke against stroke"
        for name, data, caption in ((f"{prefix}_error.png", error_figure(leg, act),
                                     f"{leg.leg}: commanded - reached {what}, both directions"),
                                    (f"{prefix}_loop.png", loop_figure(leg, act),
                                     f"{leg.leg}: the identified loop"),
                                    (f"{prefix}_residuals.png", residual_figure(leg),
                                     f"{leg.leg}: residuals per pass")):
            files[name] = data
            figures.append({"file": name, "caption": caption})
    return files, figures
