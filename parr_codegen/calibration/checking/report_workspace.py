"""The calibration report's reachable-workspace section: the figures of kinematics/workspace.py for the robot the
calibration was made with, a picture of the reachable (alpha, beta) region at three gamma slices (PNG), the allowed
isokinetic speeds and the conditioning bound (kinematics/isokinetic.py, conditioning.py).

A robot file without actuator.leg_length_mm gets a sentence saying so instead of the figures.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
from matplotlib.colors import ListedColormap
from matplotlib.lines import Line2D

from parr_codegen.calibration.checking.figures import Cell, cell, png
from parr_codegen.inputs.robot import Robot
from parr_codegen.calibration.virtual.cycles import SPEED_DEG_S
from parr_codegen.kinematics import conditioning, isokinetic, workspace

FIGURE = "workspace_alpha_beta.png"
LEG_STYLE = {0: "tab:blue", 1: "tab:red"}
BOUND_STYLE = {0: "--", 1: "-"}     # the window's min, max


def figure(robot: Robot) -> tuple[bytes, list[tuple[float, float]]]:
    """The picture and, per slice, (gamma, share of the picture's grid points that are reachable)."""
    lo, hi = robot.leg_window()
    gammas = workspace.slices(robot)
    fig, axes = plt.subplots(1, len(gammas), figsize=(5 * len(gammas), 4.2), sharey=True, squeeze=False)
    shares = []
    for ax, gamma in zip(axes[0], gammas):
        alpha, beta, l, ok = workspace.slice_grid(robot, gamma)
        shares.append((gamma, float(ok.mean())))
        ax.pcolormesh(alpha, beta, ok.astype(float), cmap=ListedColormap(["#f4c7c3", "#cfe8cf"]), vmin=0, vmax=1,
                      shading="nearest", rasterized=True)
        for leg in range(l.shape[-1]):
            for k, bound in enumerate((lo, hi)):
                if l[..., leg].min() < bound < l[..., leg].max():
                    ax.contour(alpha, beta, l[..., leg], levels=[bound], colors=LEG_STYLE[leg],
                               linestyles=BOUND_STYLE[k], linewidths=1.2)
        ax.plot([0], [0], "k+", ms=10)
        ax.axhline(0, color="grey", lw=0.5)
        ax.axvline(0, color="grey", lw=0.5)
        ax.set_title(f"gamma = {gamma:g} deg: {100 * shares[-1][1]:.1f}% reachable")
        ax.set_xlabel("alpha (deg): DO > 0, PL < 0")
    axes[0][0].set_ylabel("beta (deg): IN > 0, EV < 0")
    handles = [Line2D([], [], color=LEG_STYLE[leg], ls=BOUND_STYLE[k], label=f"l{leg + 1} = {bound:g} mm")
               for leg in LEG_STYLE for k, bound in enumerate((lo, hi))]
    handles += [plt.Rectangle((0, 0), 1, 1, color="#cfe8cf", label="reachable"),
                plt.Rectangle((0, 0), 1, 1, color="#f4c7c3", label="a leg out of reach")]
    fig.legend(handles=handles, loc="lower center", ncol=6, fontsize=8)
    fig.suptitle(f"Reachable poses of the MAW: both legs in [{lo:g}, {hi:g}] mm (uncalibrated lengths)")
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    return png(fig), shares


def _end(reach: workspace.AxisReach, i: int) -> Cell:
    """An interval end as shown (rounded toward home) with its exact bisected value."""
    return Cell(f"{reach.shown[i]:.2f}", repr(float(reach.ends[i])))


def section(robot: Robot) -> tuple[dict[str, bytes], dict[str, Any]]:
    """({file: PNG}, the template's `workspace` context)."""
    window = robot.actuator.leg_length_mm
    if window is None:
        return {}, {"robot": robot.source_name, "missing": f"The robot file {robot.source_name} has no actuator.leg_length_mm (the whole leg "
                               "length at full retraction and full extension): the reachable workspace is unknown, "
                               "and generate refuses such a file."}
    ws = workspace.analyse(robot)
    png, shares = figure(robot)
    f = ws.fraction
    axes = [{"axis": a.axis, "motion": a.motion, "maw": [cell(x, 2) for x in a.maw], "ends": [_end(a, 0), _end(a, 1)],
             "whole": a.whole, "stops": "; ".join(f"{side} end: {why}" for side, why in zip(("min", "max"), a.limited)
                                                  if why),
             "legs": [cell(x, 3) for x in a.legs_mm], "stroke": [cell(x, 3) for x in a.stroke_mm]} for a in ws.axes]
    return {FIGURE: png}, {
        "missing": None, "robot": robot.source_name, "window": [cell(x, 1) for x in window],
        "l0": [cell(x, 3) for x in ws.l0], "fraction": cell(100 * f.fraction, 2),
        "unreachable": cell(100 * (1 - f.fraction), 2), "coarse": cell(100 * f.coarse, 2),
        "bracket": [cell(100 * f.lower, 2), cell(100 * f.upper, 2)], "method": f.method(), "axes": axes,
        "slices": [{"gamma": cell(g, 1), "share": cell(100 * s, 1)} for g, s in shares],
        "figure": {"file": FIGURE, "caption": "reachable (alpha, beta) region at gamma = "
                   + ", ".join(f"{g:g}" for g in workspace.slices(robot)) + " deg; lines: where a leg meets "
                   "the window; +: home"},
        "points": " x ".join(str(n) for n in workspace.SLICE_POINTS), **rates(robot)}


def rates(robot: Robot) -> dict[str, Any]:
    """The allowed isokinetic speeds and the conditioning bound (the same figures as generate's summary)."""
    speeds = [{"motion": s.motion, "where": s.where, "at_reference": cell(s.at_reference_mm_s, 2),
               "allowed": cell(s.allowed_deg_s, 2), "leg": s.worst_leg, "pose": [cell(x, 2) for x in s.worst_pose]}
              for s in isokinetic.speeds(robot)]
    c = conditioning.cached(robot)
    return {"speeds": speeds, "max_speed": cell(robot.actuator.max_speed_mm_s, 1), "reference_speed": SPEED_DEG_S,
            "conditioning": {"bound": cell(c.bound, 4), "sampled": cell(c.sampled_min, 4), "home": cell(c.home, 4),
                             "pose": [cell(x, 2) for x in c.worst_pose]}}
