"""generate(): robot + calibration -> the generated C files as texts. Pure: it never touches the disk.

Pipeline, one way: robot/calibration (validated dataclasses) -> kinematics (SymPy) -> lowering (the design:
fixed-point IR with formats, ranges and error bounds, header constants, exact kinematics) -> render with a
numeric backend (jinja2) -> {file name: text}. The CLI writes the files.
"""

from __future__ import annotations

from pathlib import Path

from parr_codegen.codegen.backend import Backend
from parr_codegen.codegen.fixed_backend import FIXED
from parr_codegen.codegen.float_backend import FLOAT32, FLOAT64
from parr_codegen.codegen.jacobian import lower_rates
from parr_codegen.codegen.lowering import lower
from parr_codegen.codegen.render import render
from parr_codegen.errors import ParrError
from parr_codegen.fixedpoint.design import Inputs, Lowered
from parr_codegen.fixedpoint.passes import Passes
from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, Calibration
from parr_codegen.inputs.robot import DEFAULT_ROBOT, Robot
from parr_codegen.inputs.tomlio import sha256_hex
from parr_codegen.kinematics.conditioning import require_regular
from parr_codegen.kinematics.symbolic import derive

#: the numeric backends, by their --numeric name
BACKENDS: dict[str, Backend] = {b.name: b for b in (FIXED, FLOAT32, FLOAT64)}
NUMERIC_BACKENDS = tuple(BACKENDS)


#: the --out of the command in a banner: a banner never names the folder it was written to, so that the same
#: inputs give the same bytes whatever --out and the current folder are (inputs are named by file name only)
OUT_PLACEHOLDER = "<this folder>"


def banner_command(inputs: Inputs, numeric: str) -> str:
    """The command a banner shows: a function of the inputs and options only, never of the current folder or of
    --out. An input is named (by file name) unless it is the bundled file itself, by content and name."""
    parts = ["parr-codegen generate"]
    if not _is_bundled(inputs.robot_sha256, inputs.robot_name, DEFAULT_ROBOT):
        parts += ["--robot", inputs.robot_name]
    if not _is_bundled(inputs.calibration_sha256, inputs.calibration_name, DEFAULT_CALIBRATION):
        parts += ["--calibration", inputs.calibration_name]
    if numeric != "fixed":
        parts += ["--numeric", numeric]
    parts += ["--out", OUT_PLACEHOLDER]
    return " ".join(parts)


def regenerate_command(robot: Path, calibration: Path, out: Path, numeric: str = "fixed") -> str:
    """The command as the user would type it here (paths as given): the hint `check` prints on a terminal."""
    parts = ["parr-codegen generate"]
    if not _same(robot, DEFAULT_ROBOT):
        parts += ["--robot", Path(robot).as_posix()]
    if not _same(calibration, DEFAULT_CALIBRATION):
        parts += ["--calibration", Path(calibration).as_posix()]
    if numeric != "fixed":
        parts += ["--numeric", numeric]
    parts += ["--out", Path(out).as_posix()]
    return " ".join(parts)


def _same(a: Path, b: Path) -> bool:
    return Path(a).resolve() == Path(b).resolve()


def _is_bundled(sha256: str, name: str, bundled: Path) -> bool:
    return name == bundled.name and sha256 == sha256_hex(bundled.read_bytes())


def design(robot: Robot, cal: Calibration, passes: Passes = Passes()) -> Lowered:
    """The lowered fixed-point design (also what the bit-exact model and the summary use); a robot file with a
    singularity inside its reach is refused first (kinematics/conditioning.py; without a reach, lower() names the
    missing key in its place)."""
    if robot.actuator.leg_length_mm is not None:
        require_regular(robot)
    return lower(robot, cal, derive(robot), passes, rates=lower_rates)


def generate(robot: Robot, calibration: Calibration, numeric: str = "fixed",
             lowered: Lowered | None = None) -> dict[str, str]:
    """Return {"parr_kinematics.h": text, "parr_kinematics.c": text} for the chosen numeric backend.

    The texts depend on the inputs' contents (and file names) and numeric only: not on where they are read from,
    where they will be written, or the current folder."""
    backend = backend_named(numeric)
    low = lowered if lowered is not None else design(robot, calibration)
    return render(low, backend, banner_command(low.inputs, numeric))


def backend_named(numeric: str) -> Backend:
    """The backend of a --numeric name; an unknown name is an error listing the choices."""
    if numeric not in BACKENDS:
        raise ParrError(f"unknown numeric backend {numeric!r} (choose one of {', '.join(NUMERIC_BACKENDS)})")
    return BACKENDS[numeric]
