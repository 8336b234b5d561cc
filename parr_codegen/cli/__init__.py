"""The typer command line: the only place that reads arguments and writes files."""

from __future__ import annotations

from typing import Annotated

import typer

from parr_codegen import __version__

# plain help text (rich_markup_mode=None): rich markup would swallow "[target]" in bench's help
app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  help="parr-codegen: kinematic calibration of the 2-UPS/RRR ankle robot -> verified fixed-point C.")


def _print_version(value: bool) -> None:
    """--version: the version a bug report or a generated file's banner names, then exit 0."""
    if value:
        typer.echo(f"parr-codegen {__version__}")
        raise typer.Exit(0)


@app.callback()
def _main(version: Annotated[bool, typer.Option("--version", callback=_print_version, is_eager=True,
                                                help="print the version and exit")] = False) -> None:
    """Keep typer in multi-command mode even while one command is registered."""


# --- command registration: each command module adds its commands here (one line each), in pipeline order, which
# is the order `--help` lists them: measure/fit/check the fit, then generate and check the C, then the bench ---
from parr_codegen.cli.calibration import register as _register_calibration  # noqa: E402  (simulate, calibrate, validate)

_register_calibration(app)
from parr_codegen.cli.generate import register as _register_generate  # noqa: E402  (generate)

_register_generate(app)
from parr_codegen.cli.workflow import register as _register_workflow  # noqa: E402  (check, diff)

_register_workflow(app)
from parr_codegen.cli.bench import register as _register_bench  # noqa: E402  (bench)

_register_bench(app)
