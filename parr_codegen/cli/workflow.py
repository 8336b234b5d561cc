"""The recalibration workflow commands: `check` (is the committed firmware stale?) and `diff` (what changed?).

Both are read-only by design: CI runs `check` on every commit and gates on `diff`, so neither may write a file.
Exit codes (the same for both): 0 = nothing to report, 1 = stale / a significant change, 2 = bad input.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from parr_codegen.calibration.checking.diff import SERVO_TOLERANCE_MDEG, diff_calibrations, format_diff, servo_lines
from parr_codegen.calibration.checking.verdict import decide, no_verdict_text, verdict_text
from parr_codegen.cli.checkout import resolve_out
from parr_codegen.cli.errors import add_command, bad_option, one_of
from parr_codegen.cli.options import CalOpt, GeneratedOutOpt, NumericOpt, RobotOpt
from parr_codegen.codegen.check import check, format_report
from parr_codegen.codegen.generate import NUMERIC_BACKENDS, regenerate_command
from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, load_calibration
from parr_codegen.inputs.robot import DEFAULT_ROBOT, load_robot

EXIT_OK, EXIT_CHANGED = 0, 1



def check_command(
    robot: RobotOpt = DEFAULT_ROBOT,
    calibration: CalOpt = DEFAULT_CALIBRATION,
    out: GeneratedOutOpt = None,
    numeric: NumericOpt = "fixed",
) -> None:
    """Fail (exit 1, unified diff) when the generated files in --out are stale; writes nothing.

    Regenerates in memory from --robot and --calibration and compares byte for byte.
    Exit 0: identical; 1: stale, missing or extra generated files; 2: bad input.
    """
    one_of("--numeric", numeric, NUMERIC_BACKENDS)
    folder = resolve_out(out)
    rob = load_robot(robot)
    cal = load_calibration(calibration, rob)
    result = check(rob, cal, folder, numeric=numeric)
    sys.stdout.write(format_report(result))
    if not result.ok:
        typer.echo(f"regenerate with: {regenerate_command(robot, calibration, folder, numeric)}")
        raise typer.Exit(EXIT_CHANGED)


def _check_tolerance(value: float, option: str = "--tolerance-um") -> float:
    if not value >= 0.0:   # also rejects NaN
        raise bad_option(option, f"must be a number >= 0, got {value}")
    return value


def diff_command(
    old: Annotated[Path, typer.Argument(help="the calibration in use (TOML)", show_default=False)],
    new: Annotated[Path, typer.Argument(help="the new calibration (TOML)", show_default=False)],
    robot: RobotOpt = DEFAULT_ROBOT,
    tolerance_um: Annotated[float, typer.Option("--tolerance-um", help="largest acceptable change of a commanded "
                                                "length, micrometres: the gate without uncertainty data; with it, a "
                                                "significant change at most this large is accepted")] = 0.0,
    servo_tolerance_mdeg: Annotated[float, typer.Option(
        "--servo-tolerance-mdeg", help="largest acceptable RMS change of the AD/AB servo's command along the AD/AB "
                                       "cycle, millidegrees (servo models carry no uncertainty bands: this gate "
                                       "decides for the servo)")] = SERVO_TOLERANCE_MDEG,
) -> None:
    """Semantic diff of two calibrations: how far each commanded actuator length moves (um, pulses), and whether
    that exceeds the two calibrations' combined 95% uncertainty.

    Per motion and branch: the order, coefficient and domain changes, and the largest change of the commanded
    length over the common domain with its angle; per axis and branch the same over the whole MAW.

    When both files carry uncertainty bands (calibrate writes them), the verdict decides: per motion (or exercise
    path) and leg "significant" or "within repeatability", simultaneous over all of them at 5% false alarms.
    Without bands in either file (schema 1, the bundled paper file) the tolerance gate decides, and the output
    says so.

    With a servo model in either file, the servo's commands are compared along the AD/AB and the exercise cycles,
    and their RMS change along the AD/AB cycle is gated by --servo-tolerance-mdeg.

    Exit 0: no significant change (or none above --tolerance-um without bands) and the servo within its gate;
    1: significant, regenerate; 2: bad input.
    """
    tol = _check_tolerance(tolerance_um)
    _check_tolerance(servo_tolerance_mdeg, "--servo-tolerance-mdeg")
    rob = load_robot(robot)
    cal_old = load_calibration(old, rob)
    cal_new = load_calibration(new, rob)
    result = diff_calibrations(cal_old, cal_new, rob)
    verdict = decide(cal_old, cal_new, rob, result.cycle_deltas or None)
    sys.stdout.write(format_diff(result, old.as_posix(), new.as_posix(), tol, gate=verdict is None))
    servo = servo_lines(result, servo_tolerance_mdeg)
    if servo:
        sys.stdout.write("\n".join(servo) + "\n")
    servo_changed = result.servo_exceeds(servo_tolerance_mdeg)
    servo_says = ("the servo's command changed beyond --servo-tolerance-mdeg "
                  f"{servo_tolerance_mdeg:g}: regenerate (exit 1)\n")
    if verdict is None:
        sys.stdout.write(no_verdict_text(cal_old, cal_new, old.as_posix(), new.as_posix()) + "\n")
        if servo_changed:
            sys.stdout.write(servo_says)
        if result.exceeds(tol) or servo_changed:
            raise typer.Exit(EXIT_CHANGED)
        return
    sys.stdout.write(verdict_text(verdict, rob.actuator.pulses_per_mm))
    legs_changed = verdict.significant and result.exceeds(tol)
    if servo_changed:
        if not verdict.significant:
            sys.stdout.write("the legs are within repeatability, but " + servo_says)
        elif not legs_changed:
            sys.stdout.write(f"the legs' significant change is at most --tolerance-um {tol:g} um (waived), but "
                             + servo_says)
        else:
            sys.stdout.write(servo_says)
    if legs_changed or servo_changed:
        raise typer.Exit(EXIT_CHANGED)
    if verdict.significant:
        sys.stdout.write(f"the significant change is at most --tolerance-um {tol:g} um: waived, exit 0 (make "
                         "regenerate keeps the shipped calibration)\n")


def register(app: typer.Typer) -> None:
    """Add `check` and `diff` to the parr-codegen command line (called from cli.py)."""
    add_command(app, "check", check_command)
    add_command(app, "diff", diff_command)
