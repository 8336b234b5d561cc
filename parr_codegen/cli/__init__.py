"""The typer command line: the only place that reads arguments and writes files."""

from __future__ import annotations

import typer

# plain help text (rich_markup_mode=None): rich markup would swallow "[target]" in bench's help
app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  help="parr-codegen: kinematic calibration of the 2-UPS/RRR ankle robot -> verified fixed-point C.")


@app.callback()
def _main() -> None:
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
