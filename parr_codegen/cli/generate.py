"""`parr-codegen generate`: write the generated C for a robot and calibration, and print a short summary."""

from __future__ import annotations

from pathlib import Path

import typer

from parr_codegen.cli.checkout import CHECKOUT_OUT, resolve_out
from parr_codegen.cli.errors import or_exit_2, write_or_exit_2
from parr_codegen.codegen.generate import NUMERIC_BACKENDS, design, generate
from parr_codegen.fixedpoint.design import Lowered
from parr_codegen.codegen.render import ops_summary
from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, load_calibration
from parr_codegen.inputs.robot import DEFAULT_ROBOT, load_robot


def summary(low: Lowered, out: Path, files: list[str], numeric: str) -> str:
    lines = [f"wrote {', '.join(str(out / f) for f in files)} (numeric backend: {numeric})",
             f"formats: angle Q{31 - low.angle_frac}.{low.angle_frac} deg, length Q{31 - low.length_frac}."
             f"{low.length_frac} mm; l over the MAW in [{low.length_range[0]:.3f}, {low.length_range[1]:.3f}] mm"]
    if numeric != "fixed":
        lines.append(f"the {numeric} backend computes in floating point with <math.h>: no proven error bound")
        return "\n".join(lines)
    for fn in low.functions:
        ops = ops_summary(tuple(op for p in fn.pieces for op in p.ops))
        lines.append(f"  {fn.name:<13} proven error <= {fn.bound * 1e6:6.1f} nm, {len(fn.pieces)} piece(s), {ops}")
    lines.append(f"PARR_ERROR_BOUND_NM = {low.bound_nm}")
    return "\n".join(lines)


def generate_command(
    robot: Path = typer.Option(DEFAULT_ROBOT, "--robot", help="robot description (TOML)"),
    calibration: Path = typer.Option(DEFAULT_CALIBRATION, "--calibration", help="calibration file (TOML)"),
    out: Path | None = typer.Option(None, "--out", show_default=False,
                                    help=f"output folder (default: {CHECKOUT_OUT.as_posix()}/ of the parr-codegen "
                                         "checkout you are in; required anywhere else)"),
    numeric: str = typer.Option("fixed", "--numeric", help=f"numeric backend: {' | '.join(NUMERIC_BACKENDS)}"),
) -> None:
    """Derive the kinematics, lower it to fixed point and write parr_kinematics.h/.c."""
    folder = or_exit_2("generate", lambda: resolve_out(out))
    rob = or_exit_2("generate", lambda: load_robot(robot))
    cal = or_exit_2("generate", lambda: load_calibration(calibration, rob))
    low = or_exit_2("generate", lambda: design(rob, cal))
    files = or_exit_2("generate", lambda: generate(rob, cal, numeric, lowered=low))
    write_or_exit_2("generate", {folder / name: text for name, text in sorted(files.items())})
    print(summary(low, folder, sorted(files), numeric))


def register(app: typer.Typer) -> None:
    app.command("generate")(generate_command)
