"""`parr-codegen generate`: write the generated C for a robot and calibration, and print a short summary."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from parr_codegen import api

from parr_codegen.cli.checkout import resolve_out
from parr_codegen.cli.errors import add_command, one_of, write_files
from parr_codegen.cli.options import CalOpt, GeneratedOutOpt, NumericOpt, RobotOpt
from parr_codegen.codegen.fixed_backend import ops_summary
from parr_codegen.codegen.generate import NUMERIC_BACKENDS, design, generate
from parr_codegen.evidence.bounds import compose, compose_rates
from parr_codegen.fixedpoint.design import Lowered
from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, Calibration, load_calibration
from parr_codegen.inputs.robot import DEFAULT_ROBOT, Robot, load_robot
from parr_codegen.kinematics import conditioning, isokinetic
from parr_codegen.kinematics.workspace import analyse


def summary(low: Lowered, out: Path, files: list[str], numeric: str, robot: Robot | None = None) -> str:
    """What was written, the formats, the reachable workspace (with `robot`) and each function's proven bound, the
    calibrated entry point parr_ik_track first; the last line is PARR_ERROR_BOUND_NM, named for what it bounds."""
    lines = [f"wrote {', '.join(str(out / f) for f in files)} (numeric backend: {numeric})",
             f"formats: angle Q{31 - low.angle_frac}.{low.angle_frac} deg, length Q{31 - low.length_frac}."
             f"{low.length_frac} mm; l over the MAW in [{low.length_range[0]:.3f}, {low.length_range[1]:.3f}] mm"]
    if robot is not None:
        lines += workspace_lines(robot)
    if numeric != "fixed":
        lines.append(f"the {numeric} backend computes in floating point with <math.h>: no proven error bound")
        return "\n".join(lines)
    for rd, parts in zip(low.rates, compose_rates(low)):   # not lengths: their own lines, before the lengths'
        u = rd.bound_unit
        lines.append(f"rates: {rd.name} proven <= {rd.bound * 1e6:.2f} {u} ({rd.api.bound_macro} = {rd.bound_value}, "
                     f"{u}) = {parts.rounding * 1e6:.2f} rounding + {parts.approximation * 1e6:.2f} approximation, "
                     f"in Q{31 - rd.frac}.{rd.frac} {rd.unit} (the bound is {rd.bound / rd.full_scale:.1e} of its "
                     f"full-scale range), {ops_summary(rd.ops)}")
        if rd.limit is not None:
            lines.append(f"  {rd.name} returns {rd.limit.status.c_name} above {rd.limit.test_q * 2.0**-rd.frac:.6f} "
                         f"mm/s ({rd.limit.macro} = actuator.max_speed_mm_s less the proven bound); angle rates "
                         f"within {rd.args[0].limit_q * 2.0**-rd.args[0].frac:g} deg/s (max_rate_deg_s, "
                         f"Q{31 - rd.args[0].frac}.{rd.args[0].frac})")
    lines.append("proven error bounds, |len - exact model| (each function's own macro applies to it; the generator's "
                 "range analysis, which `generate --evidence` and `make prove` check: Gappa for each rounding part, "
                 "interval arithmetic for each approximation):")
    track = low.track
    if track is not None:
        what = (f"{track.model} model, {track.n_plays} plays, state {4 * track.state_words} B" if track.legs
                else "paper model: single-axis corrections, no state")
        entry = api.STATEFUL[0]
        lines.append(f"  {entry.name} (the calibrated entry point): <= {track.bound * 1e6:.1f} nm along any sequence "
                     f"({entry.bound_macro} = {track.bound_nm}), {what}")
        if track.servo is not None:
            lines.append(f"  {entry.name} *servo: <= {track.servo.bound * 1e6:.1f} udeg along any sequence "
                         f"(PARR_ERROR_BOUND_IK_TRACK_SERVO_UDEG = {track.servo_bound_udeg}), the servo model, "
                         f"{len(track.servo.plays)} plays")
        else:
            lines.append(f"  {entry.name} *servo: gamma itself (no servo model in the calibration)")
    for fn in low.functions:
        ops = ops_summary(tuple(op for p in fn.pieces for op in p.ops))
        parts = compose(fn)
        lines.append(f"  {fn.name}: <= {fn.bound * 1e6:.1f} nm ({api.function(fn.name).bound_macro} = "
                     f"{math.ceil(fn.bound * 1e6)}) = {parts.rounding * 1e6:.1f} nm rounding + "
                     f"{parts.approximation * 1e6:.1f} nm approximation, {len(fn.pieces)} piece(s), {ops}")
    names = ", ".join(fn.name for fn in low.functions)
    lines.append(f"{api.BOUND_MACRO} = {low.bound_nm}: the maximum over the stateless functions ({names})"
                 + (f", not {api.STATEFUL[0].name}'s bound" if track is not None else ""))
    return "\n".join(lines)


def workspace_lines(robot: Robot) -> list[str]:
    """The reachable workspace (kinematics/workspace.py), or why it is unknown."""
    if robot.actuator.leg_length_mm is None:
        return ["reachable workspace: unknown, the robot file has no actuator.leg_length_mm"]
    assumed = ["  the window is ASSUMED, not measured (robot file: leg_length_assumed = true): every reach guarantee "
               "rests on it"] if robot.actuator.leg_length_assumed else []
    lines = analyse(robot).lines()
    return [lines[0], *assumed, *lines[1:], *rates_lines(robot)]


def rates_lines(robot: Robot) -> list[str]:
    """The allowed isokinetic speeds (kinematics/isokinetic.py) and the conditioning margin (conditioning.py)."""
    return [*isokinetic.lines(robot), conditioning.cached(robot).text()]


def generate_command(
    robot: RobotOpt = DEFAULT_ROBOT,
    calibration: CalOpt = DEFAULT_CALIBRATION,
    out: GeneratedOutOpt = None,
    numeric: NumericOpt = "fixed",
    evidence: Path | None = typer.Option(None, "--evidence", help="then prove the C with Frama-C Eva, prove every "
                                         "error bound (Gappa, interval arithmetic; Coq checks Gappa's proofs where "
                                         "installed) and check MISRA C (cppcheck); write the drivers, scripts, logs "
                                         "and report.md here"),
    misra_extra: list[Path] = typer.Option([], "--misra-also", help="more C files for the MISRA check"),
    proof_cache: Path | None = typer.Option(None, "--proof-cache", help="with --evidence: a folder of proven Eva "
                                            "analyses and Gappa goals by content (the program Frama-C analyses, "
                                            "each script, the tools' versions): what was proven there before is not "
                                            "run again, and the report counts it"),
) -> None:
    """Derive the kinematics, lower it to fixed point and write parr_kinematics.h/.c."""
    one_of("--numeric", numeric, NUMERIC_BACKENDS)
    folder = resolve_out(out)
    rob = load_robot(robot)
    cal = load_calibration(calibration, rob)
    low = design(rob, cal)
    files = generate(rob, cal, numeric, lowered=low)
    write_files({folder / name: text for name, text in sorted(files.items())})
    print(summary(low, folder, sorted(files), numeric, rob))
    if evidence is not None:
        prove_or_exit_1(low, folder, evidence, list(misra_extra), numeric, rob, cal, proof_cache)


def prove_or_exit_1(low: Lowered, folder: Path, evidence: Path, misra_extra: list[Path], numeric: str,
                    robot: Robot, cal: Calibration, proof_cache: Path | None = None) -> None:
    """The evidence run (docs/evidence.md); anything not proven, or a MISRA finding without a record, is exit 1."""
    from parr_codegen.evidence.prove import prove  # only this option needs it

    if numeric != "fixed":
        typer.echo("parr-codegen generate: error: --evidence proves the fixed-point backend only", err=True)
        raise typer.Exit(2)
    try:
        ev = prove(low, folder, evidence, misra_extra, robot=robot, cal=cal, proof_cache=proof_cache)
    except OverflowError as exc:   # no box partition meets the claims: a claimed range is wrong
        typer.echo(f"parr-codegen generate: evidence: NOT PROVEN: {exc}", err=True)
        raise typer.Exit(1) from exc
    for p in ev.problems():
        typer.echo(p, err=True)
    boxes = sum(len(fb.boxes) for fb in ev.parts)
    reused = sum(r.cached for r in ev.eva_results)
    print(f"evidence: Eva {'proven' if ev.proven else 'NOT PROVEN'} on {boxes} boxes"
          f"{f' ({reused} of {len(ev.eva_results)} analyses from the proof cache)' if proof_cache else ''}, "
          f"{sum(len(r.alarms) for r in ev.eva_results)} alarms; MISRA {len(ev.misra_findings)} findings, "
          f"{len(ev.misra_failing)} without a deviation record; "
          + (f"error bounds {'proven' if ev.bounds.ok else 'NOT PROVEN'} ({len(ev.bounds.results)} Gappa goals"
             f"{', Coq-checked' if ev.bounds.certified else ''}"
             f"{f', {sum(r.cached for r in ev.bounds.results)} from the proof cache' if proof_cache else ''}, "
             f"{len(ev.bounds.checks)} interval checks); " if ev.bounds is not None else "")
          + f"{ev.seconds:.0f} s; report {ev.report}")
    if not ev.ok:
        raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    add_command(app, "generate", generate_command)
