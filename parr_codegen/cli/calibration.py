"""The calibration commands: `calibrate`, `validate` (the paper's sections 3 and 4) and `simulate`.

Each command validates everything and computes every output in memory first, then writes the files (atomically),
so a bad input leaves no output behind and an existing calibration file byte-identical.
Exit codes: 0 = done, 2 = bad input or no order meets the criterion (ParrError).
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from parr_codegen.calibration.checking.confidence import DEFAULT_TARGET_UM, MAX_TARGET_UM, MIN_TARGET_UM, summary_text
from parr_codegen.calibration.checking.verdict import Verdict, decide, no_verdict_text, verdict_text
from parr_codegen.calibration.virtual import bidirectional
from parr_codegen.calibration.fitting.calibrate import (
    FIT_UNITS,
    STAT_ROWS,
    CalibrateOptions,
    header_comment,
    measurement_warnings,
)
from parr_codegen.calibration.fitting.fit import FALLBACKS, SELECTIONS, Thresholds
from parr_codegen.calibration.measurements import Measurements, read_measurements
from parr_codegen.calibration.fitting.models import MODEL_CHOICES, ModelResult, calibrate_model
from parr_codegen.calibration.virtual.simulate import (
    DEFAULT_NOISE_MM,
    DEFAULT_PASSES,
    MAX_NOISE_MM,
    MAX_PASSES,
    MAX_REPEATS,
    make_robot,
    measure,
    measure_runs,
    recovery,
    recovery_text,
    to_csv,
)
from parr_codegen.cli.errors import add_command, bad_option, one_of, write_files
from parr_codegen.cli.options import CalOpt, ReportOpt, RobotOpt
from parr_codegen.errors import InputError, ParrError
from parr_codegen.inputs.calibration import (
    DEFAULT_CALIBRATION,
    Calibration,
    calibration_to_toml,
    load_calibration,
)
from parr_codegen.inputs.robot import DEFAULT_ROBOT, Robot, load_robot
from parr_codegen.models.hysteresis import ActuatorHysteresis

if TYPE_CHECKING:
    from parr_codegen.calibration.checking.repeatability import Repeatability

MAX_ORDER_LIMIT = 10     # beyond this a power-basis polynomial in degrees is numerically meaningless in the firmware
PROTOCOLS = ("paper", "bidirectional")
HOMES = ("below", "above")



def _reload(text: str, output: Path, robot: Robot) -> Calibration:
    """Parse the text about to be written with the reader every command uses: what the report shows is what
    `generate` reads, and a calibration it would refuse is never written (the error names --output's path)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / output.name
        path.write_text(text, encoding="utf-8")
        try:
            return load_calibration(path, robot)
        except InputError as exc:
            raise InputError(output, f"{exc.message} (in the calibration computed for this file; nothing written)",
                             line=exc.line, field=exc.field) from exc


def _progress(message: str) -> None:
    """The bootstrap's progress, on stderr (stdout carries the tables)."""
    typer.echo(f"  {message}", err=True)


def _calibrate(meas: Measurements, robot: Robot, opts: CalibrateOptions, model: str,
               uncertainty: bool = True) -> ModelResult:
    """calibrate_model(); when it fails, the measurements' warnings are printed first, since they often explain why."""
    try:
        return calibrate_model(meas, robot, opts, model, uncertainty, _progress)
    except ParrError:
        for warning in measurement_warnings(meas):
            typer.echo(warning, err=True)
        raise


def _repeatability(meas: Measurements, robot: Robot) -> Repeatability | None:
    """The ISO 9283 repeatability of measurements of several runs (None for one run); raises InputError when the
    runs do not repeat the same commands."""
    if meas.run_count() < 2:
        return None
    from parr_codegen.calibration.checking.repeatability import repeatability
    return repeatability(meas, robot)


def _options(min_order: int, max_order: int, select: str, fallback: str, var_max: float, std_max: float,
             r2_min: float) -> CalibrateOptions:
    if not 1 <= min_order <= max_order <= MAX_ORDER_LIMIT:
        raise bad_option("--min-order" if min_order < 1 else "--max-order",
                         f"need 1 <= --min-order <= --max-order <= {MAX_ORDER_LIMIT}, got {min_order} and {max_order}")
    one_of("--select", select, SELECTIONS)
    one_of("--fallback", fallback, FALLBACKS)
    if fallback != "none" and select != "criterion":
        raise bad_option("--fallback", f"{fallback} applies only to --select criterion (it chooses when no order "
                                       f"meets criterion (12)); --select {select} always chooses an order: drop "
                                       "--fallback or use --select criterion")
    return CalibrateOptions(tuple(range(min_order, max_order + 1)), select, fallback,
                            _thresholds(var_max, std_max, r2_min))


def _thresholds(var_max: float, std_max: float, r2_min: float) -> Thresholds:
    """Criterion (12)'s thresholds: finite, Var and Std bounds positive, R^2 bound a fraction in [0, 1]."""
    for option, value in (("--var-max", var_max), ("--std-max", std_max), ("--r2-min", r2_min)):
        if not math.isfinite(value):
            raise bad_option(option, f"must be a finite number, got {value:g}")
    for option, value, unit in (("--var-max", var_max, "mm^2"), ("--std-max", std_max, "mm")):
        if value <= 0:
            raise bad_option(option, f"must be > 0 {unit}, got {value:g}")
    if not 0 <= r2_min <= 1:
        raise bad_option("--r2-min", f"must lie in [0, 1] (R^2 <= 1 always), got {r2_min:g}")
    return Thresholds(var_max, std_max, r2_min)


def _verdict(shipped: Calibration | None, cal: Calibration, robot: Robot) -> tuple[Verdict | None, str]:
    """diff's verdict of the new calibration against the shipped one, or why there is none."""
    if shipped is None:
        return None, ""
    verdict = decide(shipped, cal, robot)
    if verdict is not None:
        return verdict, ""
    return None, no_verdict_text(shipped, cal, "the shipped calibration", "the new calibration")


def _stats_text(cal: Calibration) -> str:
    """Tables 2-7 in plain text, from the calibration as it will be written."""
    out = []
    for motion, branches in FIT_UNITS:
        p = cal.get(motion, branches[0])
        cands = p.fit["candidates"]
        out.append(f"{motion} {'+'.join(branches)}: order {p.order} selected by {p.fit['selection']}, "
                   f"{p.n_points} points, domain [{p.domain_deg[0]:g}, {p.domain_deg[1]:g}] deg")
        out.append("  " + " " * 16 + "".join(f"{'order ' + str(c['order']):>11}" for c in cands))
        for name, key, digits, unit in STAT_ROWS:
            label = f"{name} ({unit})" if unit else name
            out.append(f"  {label:<16}" + "".join(f"{c[key]:>11.{digits}f}" for c in cands))
    for a in cal.actuators:
        out += _pi_lines(f"actuator {a.leg}", a, "mm", ("commanded strokes", "extending", "retracting"))
    if cal.servo is not None:
        out += _pi_lines("servo", cal.servo, "deg", ("gamma", "increasing", "decreasing"))
    return "\n".join(out) + "\n"


def _pi_lines(what: str, a: ActuatorHysteresis, unit: str, ranges: tuple[str, str, str]) -> list[str]:
    """A leg's or the servo's PI model and its fit statistics (keys in the model's unit), three lines."""
    f, op = a.fit, a.operator
    widths = f"{len(op.widths)} plays up to {op.widths[-1]:g} {unit}" if op.widths else "no plays"
    lo, hi = a.extending_range_mm, a.retracting_range_mm
    return [f"{what}: gain {op.gain:.4f}, {widths} (weights {', '.join(f'{w:.3f}' for w in op.weights)}), h of order "
            f"{len(a.output_poly) - 1}, home from {op.home_from}"
            + ("" if f.get("home_identified", True) else " (not identified)"),
            f"  residual Std {f[f'residual_std_{unit}']:.4f} {unit}, max {f[f'residual_max_{unit}']:.4f} {unit}, R^2 "
            f"{f['r2']:.6f}, {f['n_points']} rows; leave-one-pass-out RMS {f[f'cv_rms_pooled_{unit}']:.4f} {unit} "
            f"(per pass {', '.join(f'{x:.3f}' for x in f[f'cv_rms_{unit}'])})",
            f"  {ranges[0]} {ranges[1]} [{lo[0]:g}, {lo[1]:g}] {unit}, {ranges[2]} [{hi[0]:g}, {hi[1]:g}] {unit}"]


def calibrate_command(
    measurements: Annotated[Path, typer.Argument(help="measurement CSV (motion,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm); - reads standard input")],
    robot: RobotOpt = DEFAULT_ROBOT,
    output: Annotated[Path, typer.Option("-o", "--output", help="calibration file to write (TOML)")] = Path("calibration.toml"),
    report: ReportOpt = None,
    select: Annotated[str, typer.Option("--select", help="criterion | loocv | bic")] = "criterion",
    fallback: Annotated[str, typer.Option("--fallback", help="when no order meets the criterion: none (fail) | loocv | bic")] = "none",
    min_order: Annotated[int, typer.Option("--min-order", help="lowest candidate order")] = 2,
    max_order: Annotated[int, typer.Option("--max-order", help="highest candidate order (needs order + 2 angles)")] = 6,
    var_max: Annotated[float, typer.Option("--var-max", help="criterion (12): Var <= this (mm^2)")] = 0.04,
    std_max: Annotated[float, typer.Option("--std-max", help="criterion (12): Std <= this (mm)")] = 0.2,
    r2_min: Annotated[float, typer.Option("--r2-min", help="criterion (12): R^2 >= this")] = 0.6,
    model: Annotated[str, typer.Option("--model", help="paper (per-motion polynomials, as the paper) | actuator "
                                       "(plus a direction-aware hysteresis model per leg) | auto (actuator when "
                                       "rows come back toward neutral or are MIX, else paper)")] = "paper",
    uncertainty: Annotated[bool, typer.Option("--uncertainty/--no-uncertainty", help="estimate the 95% bands of "
                                              "the corrections (pass bootstrap, a few seconds) and store them in "
                                              "the file, for diff's verdict")] = True,
    target_um: Annotated[float | None, typer.Option("--target-um", help="half-width the experiment planning aims "
                                                    f"at (micrometres, default {DEFAULT_TARGET_UM:g})")] = None,
    against: Annotated[Path | None, typer.Option("--against", help="the shipped calibration: print (and open the "
                                                 "report with) diff's verdict of the new one against it")] = None,
) -> None:
    """Fit and select the length-error polynomials (section 3) and write the calibration file `generate` reads."""
    one_of("--model", model, MODEL_CHOICES)
    if target_um is not None and not uncertainty:
        raise bad_option("--target-um", "plans from the uncertainty bands, which --no-uncertainty skips: drop one")
    target_um = DEFAULT_TARGET_UM if target_um is None else target_um
    if not (math.isfinite(target_um) and MIN_TARGET_UM <= target_um <= MAX_TARGET_UM):
        raise bad_option("--target-um", f"must be a number in [{MIN_TARGET_UM:g}, {MAX_TARGET_UM:g}] um, got "
                                        f"{target_um:g}")
    opts = _options(min_order, max_order, select, fallback, var_max, std_max, r2_min)
    rob = load_robot(robot)
    shipped = load_calibration(against, rob) if against is not None else None   # bad input fails before the fit
    meas = read_measurements(measurements, rob)
    if uncertainty:
        typer.echo("estimating the uncertainty of the corrections (pass bootstrap):", err=True)
    fitted = _calibrate(meas, rob, opts, model, uncertainty)
    result = fitted.result
    for message in fitted.notes + result.warnings:   # before anything else can fail: they may explain the failure
        typer.echo(message, err=True)
    text = calibration_to_toml(result.calibration, header_comment(meas))
    cal = _reload(text, output, rob)
    verdict, no_verdict = _verdict(shipped, cal, rob)
    files: dict[str, str | bytes] = {}
    if report is not None:
        from parr_codegen.calibration.checking.report import build_calibration_report
        from parr_codegen.calibration.checking.report_summary import summary_context
        repeat = _repeatability(meas, rob)
        summary = summary_context(cal, fitted.reason, repeat, verdict, against.name if against else None,
                                  no_verdict)   # the file's name: no machine's absolute path in a report
        files = build_calibration_report(cal, result.fits, fitted.legs, rob, repeat, summary, target_um,
                                         fitted.servo)
    sys.stdout.write(f"model: {fitted.model} ({fitted.reason})\n" + _stats_text(cal))
    if cal.uncertainty is not None:
        sys.stdout.write(summary_text(cal.uncertainty, target_um))
    if against is not None:
        sys.stdout.write(f"against {against.as_posix()}: " + (verdict_text(verdict, rob.actuator.pulses_per_mm)
                                                             if verdict is not None else no_verdict + "\n"))
    outputs: dict[Path, str | bytes] = {output: text}
    if report is not None:
        outputs |= {report / name: content for name, content in sorted(files.items())}
    write_files(outputs)
    typer.echo(f"wrote {output}" + (f" and the report in {report}/" if report is not None else ""))


def validate_command(
    validation: Annotated[Path, typer.Argument(help="validation CSV (same columns as the measurements); - reads standard input")],
    calibration: CalOpt = DEFAULT_CALIBRATION,
    robot: RobotOpt = DEFAULT_ROBOT,
    report: ReportOpt = None,
    rows: Annotated[bool, typer.Option("--rows", help="also print every row and branch as in Table 8")] = False,
) -> None:
    """The paper's section 4: l_no, l_yes, err_no, err_yes per motion and branch, and the mean errors (Table 8).

    Prints the summaries (per motion and branch; per leg, direction and model); the per-row table with --rows."""
    from parr_codegen.calibration.passes import check_passes
    from parr_codegen.calibration.checking.validate import rows_text, summary_text, validate
    from parr_codegen.calibration.checking.validate_directions import by_direction, direction_text
    from parr_codegen.calibration.checking.validate_servo import servo_summary, servo_text
    rob = load_robot(robot)
    cal = load_calibration(calibration, rob)
    meas = read_measurements(validation, rob)
    for warning in meas.warnings:
        typer.echo(warning, err=True)
    check_passes(meas)     # the actuator model's predictions run along the passes
    results = validate(meas, rob, cal)
    directions = by_direction(meas, rob, cal)
    repeat = _repeatability(meas, rob)
    files: dict[str, str | bytes] = {}
    if report is not None:
        from parr_codegen.calibration.checking.report import build_validation_report
        files = build_validation_report(cal, results, meas, directions, repeat)
    sys.stdout.write(f"{meas.path} (sha256 {meas.sha256}) against {calibration} (sha256 {cal.sha256})\n\n")
    servo_rows = servo_summary(meas, cal)
    if cal.actuators:   # the tables below are the polynomials': say so, the actuator model's figures follow them
        sys.stdout.write("the paper model (this calibration's polynomials) on the single-axis rows; both models "
                         "per direction of travel after it\n")
    table = rows_text(results) + "\n\n" if rows else ""
    sys.stdout.write(table + summary_text(results) + "\n\n" + direction_text(directions) + "\n")
    if not rows:
        sys.stdout.write(f"({sum(len(r.lines) for r in results)} row-branch values; --rows prints each)\n")
    if servo_rows:
        sys.stdout.write("\n" + servo_text(servo_rows) + "\n")
    if repeat is not None:
        from parr_codegen.calibration.checking.repeatability import repeatability_text
        sys.stdout.write("\n" + repeatability_text(repeat) + "\n")
    if cal.uncertainty is not None:
        from parr_codegen.calibration.checking.coverage import coverage, coverage_text
        sys.stdout.write("\n" + coverage_text(coverage(meas, rob, cal), cal.uncertainty.confidence) + "\n")
    outside = sum(int(r.outside_domain.sum()) for r in results)
    if outside:
        typer.echo(f"warning: {outside} row-branch values lie outside their polynomial's domain; the correction "
                   "was held at the domain edge there", err=True)
    if report is not None:
        write_files({report / name: content for name, content in sorted(files.items())})
        typer.echo(f"wrote the report in {report}/")


def _check_simulate_options(seed: int, noise_mm: float, passes: int, run: int, protocol: str,
                            home: str = "below", repeats: int = 1) -> None:
    """Seeds and run numbers index numpy's seed sequence (>= 0); the noise is a finite std within MAX_NOISE_MM;
    the homing direction matters only to the bidirectional protocol's actuators (the paper's have no memory)."""
    one_of("--protocol", protocol, PROTOCOLS)
    one_of("--home", home, HOMES)
    if home != "below" and protocol != "bidirectional":
        raise bad_option("--home", "homing from above needs --protocol bidirectional (the paper protocol's actuator "
                                   "takes up its whole lost motion at every start, whatever its homing)")
    if seed < 0:
        raise bad_option("--seed", f"must be >= 0, got {seed}")
    if not (math.isfinite(noise_mm) and 0 <= noise_mm <= MAX_NOISE_MM):
        raise bad_option("--noise-mm", f"must be a number in [0, {MAX_NOISE_MM:g}] mm, got {noise_mm:g}")
    if not 1 <= passes <= MAX_PASSES:
        raise bad_option("--passes", f"must lie in [1, {MAX_PASSES}], got {passes}")
    if run < 0:
        raise bad_option("--run", f"must be >= 0, got {run}")
    if not 1 <= repeats <= MAX_REPEATS:
        raise bad_option("--repeats", f"must lie in [1, {MAX_REPEATS}], got {repeats}")


def simulate_command(
    seed: Annotated[int, typer.Option("--seed", help="random seed: same seed, same file")] = 0,
    output: Annotated[Path | None, typer.Option("-o", "--output", help="measurement CSV to write (default: stdout)")] = None,
    robot: RobotOpt = DEFAULT_ROBOT,
    noise_mm: Annotated[float | None, typer.Option("--noise-mm", help=f"std of the actuator-length noise (mm; default "
                                                   f"{DEFAULT_NOISE_MM:g} paper, {bidirectional.DEFAULT_NOISE_MM:g} "
                                                   "bidirectional)")] = None,
    passes: Annotated[int | None, typer.Option("--passes", help=f"recorded passes per motion (default {DEFAULT_PASSES}"
                                               f" paper, {bidirectional.DEFAULT_PASSES} bidirectional)")] = None,
    run: Annotated[int, typer.Option("--run", help="independent experiment on the same robot: 0 calibrate, 1 validate")] = 0,
    protocol: Annotated[str, typer.Option("--protocol", help="paper (out from home only, as the paper) | "
                                          "bidirectional (out and back, plus MIX loops, with a pass column)")] = "paper",
    compare: Annotated[Path | None, typer.Option("--compare", help="print how far this calibration is from the "
                                                 "injected error, and the rod error of its commands along the "
                                                 "exercise cycles")] = None,
    home: Annotated[str, typer.Option("--home", help="how the actuators home (bidirectional protocol): below "
                                      "(the last homing move extends) | above (it retracts)")] = "below",
    repeats: Annotated[int, typer.Option("--repeats", help="independent runs of the whole protocol on the same "
                                         "robot (--run, --run + 1, ...), in a run column when > 1: what validate's "
                                         "repeatability needs")] = 1,
) -> None:
    """Synthetic calibration measurements from a seeded robot with machining errors, backlash and noise."""
    bidir = protocol == "bidirectional"
    noise = noise_mm if noise_mm is not None else (bidirectional.DEFAULT_NOISE_MM if bidir else DEFAULT_NOISE_MM)
    npass = passes if passes is not None else (bidirectional.DEFAULT_PASSES if bidir else DEFAULT_PASSES)
    _check_simulate_options(seed, noise, npass, run, protocol, home, repeats)
    rob = load_robot(robot)
    sim = make_robot(rob, seed, noise, home_from=home)
    if compare is not None:
        from parr_codegen.calibration.virtual.compare import cycle_errors, cycle_text, servo_errors, servo_text
        cal = load_calibration(compare, rob)
        sys.stdout.write(recovery_text(sim, recovery(sim, cal)) + "\n")
        sys.stdout.write(cycle_text(sim, cycle_errors(sim, cal)))
        sys.stdout.write("\n" + servo_text(sim, servo_errors(sim, cal)))
        if output is None:
            return
    if repeats > 1 and bidir:
        rows, row_runs = bidirectional.measure_bidirectional_runs(sim, npass, run, repeats)
        text = bidirectional.to_csv_bidirectional(sim, rows, npass, run, row_runs)
    elif repeats > 1:
        rows, row_runs = measure_runs(sim, npass, run, repeats)
        text = to_csv(sim, rows, npass, run, row_runs)
    elif bidir:
        text = bidirectional.to_csv_bidirectional(sim, bidirectional.measure_bidirectional(sim, npass, run), npass,
                                                  run)
    else:
        text = to_csv(sim, measure(sim, npass, run), npass, run)
    if output is None:
        sys.stdout.write(text)
    else:
        write_files({output: text})
        typer.echo(f"wrote {output}", err=True)


def register(app: typer.Typer) -> None:
    """Add `simulate`, `calibrate` and `validate` to the command line (called from cli/__init__.py), in the order
    a recalibration runs them."""
    add_command(app, "simulate", simulate_command)
    add_command(app, "calibrate", calibrate_command)
    add_command(app, "validate", validate_command)
