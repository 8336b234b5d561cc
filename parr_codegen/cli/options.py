"""Command-line options shared by several commands, declared once (typer's Annotated option types)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from parr_codegen.cli.checkout import CHECKOUT_OUT
from parr_codegen.codegen.generate import NUMERIC_BACKENDS
from parr_codegen.errors import InputError

RobotOpt = Annotated[Path, typer.Option("--robot", help="robot description (TOML)", show_default=False)]
CalOpt = Annotated[Path, typer.Option("--calibration", help="calibration file (TOML)", show_default=False)]
NumericOpt = Annotated[str, typer.Option("--numeric", help=f"numeric backend: {' | '.join(NUMERIC_BACKENDS)}")]
#: the folder of the generated C (generate writes it, check compares it), by the checkout rule of cli.checkout
GeneratedOutOpt = Annotated[Path | None, typer.Option("--out", show_default=False, help=(
    f"folder of the generated files (default: {CHECKOUT_OUT.as_posix()}/ of the parr-codegen checkout you are "
    "in; required anywhere else)"))]
ReportOpt = Annotated[Path | None, typer.Option("--report", help="write PNG plots and index.html to this folder")]


def bad_option(option: str, message: str) -> InputError:
    """The error of a bad option value, one format for every command: `<command line>: field '--x': message`
    (the message says what is wrong without repeating the option's name)."""
    return InputError("<command line>", message, field=option)


def one_of(option: str, value: str, choices: tuple[str, ...] | list[str]) -> str:
    """value when it is one of choices, else bad_option naming them."""
    if value not in choices:
        raise bad_option(option, f"must be one of {', '.join(choices)}, got {value!r}")
    return value
