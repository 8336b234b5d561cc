"""Command-line options shared by several commands, declared once (typer's Annotated option types)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from parr_codegen.cli.checkout import CHECKOUT_OUT
from parr_codegen.codegen.generate import NUMERIC_BACKENDS

RobotOpt = Annotated[Path, typer.Option("--robot", help="robot description (TOML)", show_default=False)]
CalOpt = Annotated[Path, typer.Option("--calibration", help="calibration file (TOML)", show_default=False)]
NumericOpt = Annotated[str, typer.Option("--numeric", help=f"numeric backend: {' | '.join(NUMERIC_BACKENDS)}")]
#: the folder of the generated C (generate writes it, check compares it), by the checkout rule of cli.checkout
GeneratedOutOpt = Annotated[Path | None, typer.Option("--out", show_default=False, help=(
    f"folder of the generated files (default: {CHECKOUT_OUT.as_posix()}/ of the parr-codegen checkout you are "
    "in; required anywhere else)"))]
ReportOpt = Annotated[Path | None, typer.Option("--report", help="write PNG plots and index.html to this folder")]
