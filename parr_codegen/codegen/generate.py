"""generate(): robot + calibration -> the generated C files as texts. Pure: it never touches the disk.

Pipeline, one way: robot/calibration (validated dataclasses) -> kinematics (SymPy) -> lowering (fixed-point IR
with formats, ranges and error bounds) -> render (jinja2) -> {file name: text}. The CLI writes the files.
"""

from __future__ import annotations

from pathlib import Path

from parr_codegen.codegen import float_backend
from parr_codegen.codegen.lowering import Lowered, lower
from parr_codegen.codegen.render import Provenance, context, render
from parr_codegen.errors import ParrError
from parr_codegen.fixedpoint.passes import Passes
from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, Calibration
from parr_codegen.inputs.robot import DEFAULT_ROBOT, Robot
from parr_codegen.inputs.tomlio import sha256_hex
from parr_codegen.kinematics.symbolic import derive

NUMERIC_BACKENDS = ("fixed", "float32", "float64")


#: where `generate` writes by default, relative to the folder it runs in (the repository root)
DEFAULT_OUT = Path("firmware_stub/generated")


def regenerate_command(robot: Path = DEFAULT_ROBOT, calibration: Path = DEFAULT_CALIBRATION,
                       out: Path = DEFAULT_OUT, numeric: str = "fixed", as_typed: bool = False) -> str:
    """The exact command that reproduces the files: the options that differ from the defaults, with paths
    relative to the current folder. In a banner a path outside it is shown by its name only, so no absolute
    path, and nothing else of the machine, ever reaches a generated file; as_typed: the paths as given (for a
    hint printed to a terminal)."""
    shown = (lambda p: Path(p).as_posix()) if as_typed else _shown
    parts = ["parr-codegen generate"]
    if not _same(robot, DEFAULT_ROBOT):
        parts += ["--robot", shown(robot)]
    if not _same(calibration, DEFAULT_CALIBRATION):
        parts += ["--calibration", shown(calibration)]
    if numeric != "fixed":
        parts += ["--numeric", numeric]
    if not _same(out, DEFAULT_OUT):
        parts += ["--out", shown(out)]
    return " ".join(parts)


def _same(a: Path, b: Path) -> bool:
    return Path(a).resolve() == Path(b).resolve()


def _shown(path: Path) -> str:
    p = Path(path)
    try:
        return p.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return p.name


def default_command(robot: Robot, cal: Calibration, numeric: str) -> str:
    """For callers of generate() that give no command (the bench, tests): the inputs by file name, and for a
    float baseline an explicit --out placeholder, so that the command never overwrites the fixed-point files."""
    parts = ["parr-codegen generate"]
    if robot.sha256 != _default_sha(DEFAULT_ROBOT):
        parts += ["--robot", robot.source_name]
    if cal.sha256 != _default_sha(DEFAULT_CALIBRATION):
        parts += ["--calibration", cal.source_name]
    if numeric != "fixed":
        parts += ["--numeric", numeric, "--out", "DIR"]
    return " ".join(parts)


def _default_sha(path: Path) -> str:
    return sha256_hex(path.read_bytes())


def design(robot: Robot, cal: Calibration, passes: Passes = Passes()) -> Lowered:
    """The lowered fixed-point design (also what the bit-exact model and the summary use)."""
    return lower(robot, cal, derive(robot), passes)


def generate(robot: Robot, calibration: Calibration, numeric: str = "fixed", command: str | None = None,
             lowered: Lowered | None = None) -> dict[str, str]:
    """Return {"parr_kinematics.h": text, "parr_kinematics.c": text} for the chosen numeric backend."""
    if numeric not in NUMERIC_BACKENDS:
        raise ParrError(f"unknown numeric backend {numeric!r} (choose one of {', '.join(NUMERIC_BACKENDS)})")
    low = lowered if lowered is not None else design(robot, calibration)
    prov = Provenance(robot.source_name, robot.sha256, calibration.source_name, calibration.sha256,
                      command or default_command(robot, calibration, numeric))
    ctx = context(robot, calibration, low, numeric)
    if numeric == "fixed":
        return render(ctx, prov, "parr_kinematics.c.j2")
    ctx.update(float_backend.view(calibration, derive(robot), low, numeric))
    return render(ctx, prov, "float_kinematics.c.j2")
