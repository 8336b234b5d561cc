"""Command-line options shared by several commands, declared once."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

RobotOpt = Annotated[Path, typer.Option("--robot", help="robot description (TOML)", show_default=False)]
CalOpt = Annotated[Path, typer.Option("--calibration", help="calibration file (TOML)", show_default=False)]
