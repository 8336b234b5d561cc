"""The calibration and validation report: PNG plots (the paper's Figs. 4-18) and one index.html with the tables.

Every number in the HTML is taken from the Calibration as written to disk (reloaded from its text), not from the
in-memory fits, so the report cannot disagree with the file. Each numeric cell carries its exact value in a
`data-value` attribute (Python repr, round-trips to the same float) next to the rounded text a reader sees.
build_*() return {file name: content}; the CLI writes them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from parr_codegen import templating
from parr_codegen.calibration.checking.figures import Cell, cell, plt, png
from parr_codegen.calibration.fitting.calibrate import FIT_UNITS, STAT_ROWS, MotionFit
from parr_codegen.calibration.measurements import Measurements
from parr_codegen.calibration.checking.validate import BranchValidation, overall
from parr_codegen.inputs.calibration import BRANCHES, MOTION_AXIS, Calibration, ErrorPolynomial
from parr_codegen.inputs.robot import Robot

AXIS_LABEL = {"alpha": "alpha (deg): DO > 0, PL < 0", "beta": "beta (deg): IN > 0, EV < 0"}


def _fit_name(motion: str, branches: Sequence[str]) -> str:
    return f"fit_{motion}.png" if len(branches) == 2 else f"fit_{motion}_{branches[0]}.png"


def _fit_figure(fit: MotionFit, poly: ErrorPolynomial) -> bytes:
    """Figs. 5, 6, 8, 9, 11, 12: the errors and every candidate fit, the selected one drawn heavier."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(fit.theta, fit.error, "k.", ms=4, label="measured error")
    grid = np.linspace(*poly.domain_deg, 300)
    for c in poly.fit["candidates"]:
        chosen = c["order"] == poly.order
        ax.plot(grid, np.polyval(c["coefficients"], grid), lw=2.4 if chosen else 1.0,
                label=f"order {c['order']}" + (" (selected)" if chosen else ""))
    ax.set_xlabel(AXIS_LABEL[MOTION_AXIS[fit.motion]])
    ax.set_ylabel(f"length error of {' and '.join(fit.branches)}"
                  f"{' (pooled)' if len(fit.branches) > 1 else ''} (mm)")
    ax.set_title(f"Error fitting of {' and '.join(fit.branches)} during {fit.motion}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return png(fig)


def _overview_figure(fits: Sequence[MotionFit], axis: str, branches: Sequence[str]) -> bytes:
    """Figs. 4, 7, 10: the errors of both pieces of one axis, showing why they are calibrated apart."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for fit in fits:
        if MOTION_AXIS[fit.motion] == axis and tuple(fit.branches) == tuple(branches):
            ax.plot(fit.theta, fit.error, ".", ms=4, label=f"{fit.motion} ({' and '.join(fit.branches)})")
    ax.axvline(0, color="grey", lw=0.8)
    ax.set_xlabel(AXIS_LABEL[axis])
    ax.set_ylabel(f"length error of {' and '.join(branches)} (mm)")
    ax.set_title(f"Error of {' and '.join(branches)} during calibration")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return png(fig)


def _validation_figure(results: Sequence[BranchValidation], motion: str) -> bytes:
    """Figs. 14-17: error before and after calibration against the angle, both branches."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for r in results:
        if r.motion == motion:
            # markers only: several passes out and back would draw zig-zags between them
            ax.plot(r.theta_deg, r.err_no, "o", ms=3, label=f"{r.branch} without calibration")
            ax.plot(r.theta_deg, r.err_yes, "s", ms=3, label=f"{r.branch} with calibration")
    ax.axhline(0, color="grey", lw=0.8)
    ax.set_xlabel(AXIS_LABEL[MOTION_AXIS[motion]])
    ax.set_ylabel("commanded - deduced stroke (mm)")
    ax.set_title(f"Error comparison of l1 and l2 during {motion}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return png(fig)


def _mean_figure(results: Sequence[BranchValidation]) -> bytes:
    """Fig. 18: mean absolute error per motion and branch, before and after."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    labels = [f"{r.motion} {r.branch}" for r in results]
    x = np.arange(len(results))
    ax.bar(x - 0.2, [r.mean_abs_no for r in results], 0.4, label="without calibration")
    ax.bar(x + 0.2, [r.mean_abs_yes for r in results], 0.4, label="with calibration")
    ax.set_xticks(x, labels, rotation=30)
    ax.set_xlabel("motion and branch")
    ax.set_ylabel("mean |error| (mm)")
    ax.set_title("Average error before and after calibration")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return png(fig)


# ------------------------------------------------------------------------------------------------ tables

def _stats_table(poly: ErrorPolynomial, label: str) -> dict[str, Any]:
    """Tables 2-7 from the file's fit table: one row per statistic, one column per candidate order."""
    cands = poly.fit["candidates"]
    rows = [{"name": name, "unit": unit, "cells": [cell(c[key], digits) for c in cands]}
            for name, key, digits, unit in STAT_ROWS]
    return {"label": label, "orders": [c["order"] for c in cands], "selected": poly.order,
            "selection": poly.fit.get("selection", ""), "rows": rows}


def _poly_row(p: ErrorPolynomial) -> dict[str, Any]:
    return {"motion": p.motion, "branch": p.branch, "order": p.order, "coefficients": [cell(c) for c in p.coefficients],
            "domain": [cell(d) for d in p.domain_deg], "n_points": p.n_points, "selection": p.fit.get("selection", ""),
            "note": p.note}


def calibration_context(cal: Calibration) -> dict[str, Any]:
    has_stats = all("candidates" in p.fit for p in cal.polynomials)
    tables = [_stats_table(cal.get(m, bs[0]), f"{m} {'+'.join(bs)}") for m, bs in FIT_UNITS] if has_stats else []
    steps = cal.source.get("steps_at_zero_mm", {})
    return {"description": cal.description, "source": {k: v for k, v in cal.source.items() if isinstance(v, str)},
            "polynomials": [_poly_row(p) for p in cal.polynomials], "stats_tables": tables,
            "steps": [{"key": k, "cell": cell(v, 4)} for k, v in sorted(steps.items())],
            "statistics_doc": cal.source.get("statistics", ""), "actuators": [], "servo": None}


def validated_files(cal: Calibration, data: Measurements) -> list[dict[str, str]]:
    """What was validated against what: the validation CSV and the calibration file, each with its sha256."""
    fitted = cal.source.get("measurements")
    return [{"role": "validation data (the rows below)", "file": data.path.name, "sha256": data.sha256,
             "note": f"{len(data)} rows"},
            {"role": "calibration applied", "file": cal.source_name, "sha256": cal.sha256,
             "note": f"fitted from {fitted} (its [source] below)" if fitted else "bundled or hand-written"}]


def validation_context(results: Sequence[BranchValidation]) -> dict[str, Any]:
    tables = []
    for r in results:
        rows = [{"line": line, "cells": [cell(v, 4) for v in vals], "outside": bool(out)} for line, *vals, out in
                zip(r.lines, r.theta_deg, r.commanded, r.l_no, r.l_yes, r.err_no, r.err_yes, r.outside_domain)]
        tables.append({"label": f"{r.motion} {r.branch}", "rows": rows})
    summary = [{"label": f"{r.motion} {r.branch}", "cells": [cell(r.mean_abs_no, 4), cell(r.mean_abs_yes, 4),
                                                           cell(r.reduction_pct, 2)]} for r in results]
    for b in BRANCHES:
        if any(r.branch == b for r in results):
            before, after, red = overall(tuple(results), b)
            summary.append({"label": f"all {b}", "cells": [cell(before, 4), cell(after, 4), cell(red, 2)]})
    return {"tables": tables, "summary": summary}


def _directions(rows: Sequence[Any]) -> dict[str, Any]:
    """The per-direction table: one row per leg, direction and kind of pose, mean and max |err| per model."""
    models = list(rows[0].mean_abs_mm) if rows else []
    return {"models": models, "rows": [{"label": f"{r.leg} {r.direction} {r.poses}", "rows": r.rows,
                                        "cells": [c for m in models for c in (cell(r.mean_abs_mm[m], 4),
                                                                             cell(r.max_abs_mm[m], 4))]}
                                       for r in rows]}


def repeatability_context(rep: Any) -> dict[str, Any] | None:
    """The repeatability section (repeatability.Repeatability, or None for a file of one run: no section)."""
    if rep is None:
        return None
    rows = [{"motion": r.motion, "quantity": r.quantity, "unit": r.unit, "poses": r.poses,
             "ap": [cell(r.ap_mean, 4), cell(r.ap_max, 4)] if r.ap_mean is not None else None, "ap_line": r.ap_line,
             "rp": [cell(r.rp_mean, 4), cell(r.rp_max, 4)], "rp_line": r.rp_line} for r in rep.summary]
    return {"runs": len(rep.runs), "labels": ", ".join(rep.runs), "poses": len(rep.poses), "rows": rows}


def render_html(context: dict[str, Any]) -> str:
    return templating.environment(autoescape=True).get_template("report/index.html.j2").render(**context)


def build_calibration_report(cal: Calibration, fits: Sequence[MotionFit], legs: Sequence[Any] = (),
                             robot: Robot | None = None, repeatability: Any = None,
                             summary: dict[str, Any] | None = None, target_um: float | None = None,
                             servo: Any = None) -> dict[str, str | bytes]:
    """Figs. 4-12 and Tables 2-7 (plus the coefficients, domains and steps at zero) from the written calibration;
    with `legs` (actuator_fit.LegFit, for an actuator calibration) also the actuator figures and table, and with
    `servo` (its LegFit, when the calibration has a servo model) the servo's; with
    `robot` (the calibrate command's --robot) also its reachable workspace (report_workspace.py); with
    `repeatability` (repeatability.Repeatability, for measurements of several runs) its summary table."""
    files: dict[str, str | bytes] = {}
    figures = []
    for name, axis, branches in (("error_alpha.png", "alpha", BRANCHES), ("error_beta_l1.png", "beta", ("l1",)),
                                 ("error_beta_l2.png", "beta", ("l2",))):
        files[name] = _overview_figure(fits, axis, branches)
        figures.append({"file": name, "caption": f"error of {' and '.join(branches)} against {axis}"})
    for fit in fits:
        name = _fit_name(fit.motion, fit.branches)
        files[name] = _fit_figure(fit, cal.get(fit.motion, fit.branches[0]))
        figures.append({"file": name, "caption": f"candidate fits, {fit.label}"})
    context = calibration_context(cal)
    if legs:
        from parr_codegen.calibration.checking.report_actuator import actuator_figures, actuator_rows, servo_row
        extra, more = actuator_figures(cal, legs, servo)
        files |= extra
        figures += more
        context["actuators"] = actuator_rows(cal)
        context["servo"] = servo_row(cal)
    reach = None
    if robot is not None:
        from parr_codegen.calibration.checking.report_workspace import section
        pngs, reach = section(robot)
        files |= pngs
    from parr_codegen.calibration.checking.report_uncertainty import section as uncertainty_section
    pngs, bands = uncertainty_section(cal) if target_um is None else uncertainty_section(cal, target_um)
    files |= pngs
    ctx = {"title": "parr-codegen calibration report", "calibration": context, "calibration_figures": figures,
           "validation": None, "validation_figures": [], "workspace": reach, "uncertainty": bands,
           "repeatability": repeatability_context(repeatability), "summary": summary}
    files["index.html"] = render_html(ctx)
    return files


def build_validation_report(cal: Calibration, results: Sequence[BranchValidation], data: Measurements,
                            directions: Sequence[Any] = (), repeatability: Any = None) -> dict[str, str | bytes]:
    """Figs. 14-18 and the Table 8 of every motion and branch of `data`, with the calibration's own tables; with
    `directions` (validate_directions.DirectionSummary) also both models per leg and direction of travel; with
    `repeatability` (for validation data of several runs) its summary table."""
    files: dict[str, str | bytes] = {}
    figures = []
    for motion in dict.fromkeys(r.motion for r in results):
        name = f"validation_{motion}.png"
        files[name] = _validation_figure(results, motion)
        figures.append({"file": name, "caption": f"error before and after calibration, {motion}"})
    files["validation_mean.png"] = _mean_figure(results)
    figures.append({"file": "validation_mean.png", "caption": "mean |error| before and after calibration"})
    ctx = {"title": "parr-codegen validation report", "calibration": calibration_context(cal),
           "calibration_figures": [], "validation": validation_context(results) | {"files": validated_files(cal, data),
                                                                                  "directions": _directions(directions)},
           "validation_figures": figures, "workspace": None, "uncertainty": None,
           "repeatability": repeatability_context(repeatability), "summary": None}
    files["index.html"] = render_html(ctx)
    return files
