"""`parr-codegen bench`: the command-line face of bench.py (arguments, progress, writing BENCHMARKS.md).

Importing this module (every `parr-codegen` run does, to register the command) must not need the optional
[target] extra: bench.py and report.py, which import unicorn, capstone and pyelftools, load inside the command,
after require_target_extra() has said what is missing.
"""

from __future__ import annotations

import re
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from parr_codegen.cli.errors import add_command, bad_option, write_files
from parr_codegen.cli.options import CalOpt, RobotOpt
from parr_codegen.files import write_all_atomic
from parr_codegen.inputs.calibration import (
    DEFAULT_CALIBRATION,
    Calibration,
    load_calibration,
)
from parr_codegen.inputs.robot import DEFAULT_ROBOT, Robot, load_robot
from parr_codegen.target.extra import require_target_extra
from parr_codegen.target.toolchain import CM3_CFLAGS, require_tool
from parr_codegen.target.vectors import N_POINTS, SEED

if TYPE_CHECKING:
    from parr_codegen.target.report import BenchMeta


def _generate_into(robot: Robot, cal: Calibration) -> Callable[[str, Path], None]:
    from parr_codegen.codegen.generate import (
        generate,  # imported late: `bench --help` never needs it
    )

    def write(numeric: str, folder: Path) -> None:
        files = generate(robot, cal, numeric=numeric)
        write_all_atomic({folder / name: text for name, text in files.items()})

    return write


def _generate_without(robot: Robot, cal: Calibration) -> Callable[[tuple[str, ...], Path], int]:
    """Writes parr_ik's sources with some lowering passes switched off; returns PARR_ERROR_BOUND_IK_NM."""
    import math

    from parr_codegen.codegen.generate import design, generate
    from parr_codegen.fixedpoint.passes import Passes

    def write(off: tuple[str, ...], folder: Path) -> int:
        low = design(robot, cal, Passes.without(*off))
        files = generate(robot, cal, lowered=low)
        write_all_atomic({folder / name: text for name, text in files.items()})
        return math.ceil(low.function("parr_ik").bound * 1e6)

    return write


def _ik_points(work: Path) -> list[tuple[int, ...]]:
    from parr_codegen.target.build import header_constants
    from parr_codegen.target.vectors import Limits, random_points

    consts = header_constants(work / "fixed" / "src", work)
    return random_points(Limits.from_constants(consts), 100)["parr_ik"]


def _meta(n_points: int, header: Path) -> BenchMeta:
    import unicorn

    from parr_codegen.target.report import BenchMeta

    gcc = require_tool("arm-none-eabi-gcc")
    version = subprocess.run([gcc, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    m = re.search(r'#define\s+PARR_GENERATOR_VERSION\s+"([^"]*)"', header.read_text())
    return BenchMeta(n_points, SEED, version, f"unicorn {unicorn.__version__}", m.group(1) if m else "?",
                     " ".join(CM3_CFLAGS))


def bench(robot: RobotOpt = DEFAULT_ROBOT,
          calibration: CalOpt = DEFAULT_CALIBRATION,
          points: Annotated[int, typer.Option(help="random MAW points per function (fixed seed), >= 1")] = N_POINTS,
          out: Annotated[Path, typer.Option(help="where the Markdown table goes")] = Path("BENCHMARKS.md"),
          passes: Annotated[bool, typer.Option(help="also regenerate parr_ik with each lowering pass switched off "
                                                    "and count it (the pass table; about a minute)")] = True,
          ) -> None:
    """Count executed Cortex-M3 instructions of the fixed, float32 and float64 builds (unicorn); write OUT.

    Needs the optional extra [target] (pip install 'parr-codegen[target]') and arm-none-eabi-gcc.
    """
    if points < 1:
        raise bad_option("--points", f"must be >= 1, got {points}")
    require_target_extra("bench")
    from parr_codegen.fixedpoint.passes import DESCRIPTIONS
    from parr_codegen.target.bench import run_bench, run_passes
    from parr_codegen.target.report import render

    rob = load_robot(robot)
    cal = load_calibration(calibration, rob)
    with tempfile.TemporaryDirectory(prefix="parr-bench-") as tmp:
        work = Path(tmp)
        reports = run_bench(_generate_into(rob, cal), rob, cal, work, points,
                            progress=lambda msg: typer.echo(f"bench: {msg}", err=True))
        table = None
        if passes:
            typer.echo("bench: parr_ik with each lowering pass switched off", err=True)
            table = run_passes(_generate_without(rob, cal), tuple(DESCRIPTIONS), work / "passes", _ik_points(work))
        text = render(reports, _meta(points, work / "fixed" / "src" / "parr_kinematics.h"), table)
    write_files({out: text})
    typer.echo(text)
    typer.echo(f"wrote {out}", err=True)


def register(app: typer.Typer) -> None:
    add_command(app, "bench", bench)
