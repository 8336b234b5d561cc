"""generate(): robot + calibration -> the generated C files as texts. Pure: it never touches the disk.

Pipeline, one way: robot/calibration (validated dataclasses) -> kinematics (SymPy) -> lowering (fixed-point IR
with formats, ranges and error bounds) -> render (jinja2) -> {file name: text}. The CLI writes the files.
"""

from __future__ import annotations

from . import float_backend
from .calibration import DEFAULT_CALIBRATION, Calibration
from .errors import ParrError
from .kinematics import derive
from .lowering import Lowered, lower
from .render import Provenance, context, render
from .robot import DEFAULT_ROBOT, Robot

NUMERIC_BACKENDS = ("fixed", "float32", "float64")


def default_command(robot: Robot, cal: Calibration, numeric: str) -> str:
    """The command that regenerates the files, written with file names only (nothing machine-specific)."""
    parts = ["parr-codegen generate"]
    if robot.sha256 != _default_sha("robot"):
        parts.append(f"--robot {robot.source_name}")
    if cal.sha256 != _default_sha("calibration"):
        parts.append(f"--calibration {cal.source_name}")
    if numeric != "fixed":
        parts.append(f"--numeric {numeric}")
    return " ".join(parts)


def _default_sha(kind: str) -> str:
    from .tomlio import sha256_hex
    path = DEFAULT_ROBOT if kind == "robot" else DEFAULT_CALIBRATION
    return sha256_hex(path.read_bytes())


def design(robot: Robot, cal: Calibration) -> Lowered:
    """The lowered fixed-point design (also what the bit-exact model and the summary use)."""
    return lower(robot, cal, derive(robot))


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
