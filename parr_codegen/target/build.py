"""Cross-builds of one folder of generated sources: the checked object, its constants, linked images."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from parr_codegen import api
from parr_codegen.target.elfinfo import (
    SectionSizes,
    StackUse,
    forbidden_symbols,
    read_int32_symbols,
    section_sizes,
    stack_usage,
)
from parr_codegen.target.toolchain import ToolchainError, cross_compile, cross_link

_PACKAGE = Path(__file__).resolve().parents[1]
#: the firmware stub's start-up code and linker scripts, which every Cortex-M3 image here shares: the copy an
#: installed wheel carries (pyproject.toml maps firmware_stub/ to parr_codegen/firmware_stub), else the checkout's
FIRMWARE_DIR = next((d for d in (_PACKAGE / "firmware_stub", _PACKAGE.parent / "firmware_stub")
                     if (d / "sections.ld").is_file()), _PACKAGE.parent / "firmware_stub")
C_DIR = Path(__file__).parent / "c"
SOURCE = "parr_kinematics.c"
#: the functions of the generated API, in API order
API = tuple(f.name for f in api.FUNCTIONS)
TRACK_API = ("parr_ik_track", "parr_track_init")   # stateful: the bench calls them along a path
RATES_API = tuple(f.name for f in api.RATES)          # their own output shape and image (target/jacobian_bench.py)

#: integer macros of the generated header that the harness reads (PARR_ prefix dropped); a float baseline
#: defines no proven bound, so the bounds are optional (read as -1)
_BOUNDS = tuple(m.removeprefix("PARR_") for m in (api.BOUND_MACRO, *(f.bound_macro for f in api.FUNCTIONS)))
OPTIONAL_CONSTANTS = (*_BOUNDS, "ERROR_BOUND_IK_TRACK_SERVO_UDEG", "JACOBIAN_FRAC_BITS", "ERROR_BOUND_JACOBIAN",
                      "RATE_FRAC_BITS", "SPEED_FRAC_BITS", "MAX_RATE", "ERROR_BOUND_IK_RATES_NM_S",
                      "FORCE_FRAC_BITS", "TORQUE_FRAC_BITS", "MAX_FORCE", "MAX_SERVO_TORQUE",
                      "ERROR_BOUND_JOINT_TORQUES_UNM")
HEADER_CONSTANTS = ("ANGLE_FRAC_BITS", "LENGTH_FRAC_BITS", "L0", *OPTIONAL_CONSTANTS, "PULSES_PER_STEP",
                    "STEP_LENGTH", "STROKE_LENGTH", "LEG_LENGTH_MIN", "LEG_LENGTH_MAX", "ALPHA_MIN", "ALPHA_MAX", "BETA_MIN", "BETA_MAX",
                    "GAMMA_MIN", "GAMMA_MAX", "TRACK_STATE_BYTES", "TRACK_PLAYS", "TRACK_MODEL_ACTUATOR",
                    "TRACK_SERVO_MODEL")
_CONST_PREFIX = "parr_const_"


@dataclass(frozen=True)
class ObjectReport:
    obj: Path
    sizes: SectionSizes
    stack: tuple[StackUse, ...]
    forbidden: tuple[str, ...]
    compiler_output: str

    @property
    def worst_stack(self) -> int:
        return max(s.bytes for s in self.stack)


def build_object(gen_dir: Path, work: Path, debug: bool = False) -> ObjectReport:
    """Compile the generated C for the Cortex-M3 (full warning set, -fstack-usage) and inspect the object.

    debug: also emit DWARF (-g does not change the code; the bench's per-part profile reads the line table).
    """
    obj = work / "parr_kinematics.o"
    output = cross_compile(gen_dir / SOURCE, obj, [gen_dir], ["-fstack-usage", *(["-g", "-gdwarf-4"] if debug else [])])
    return ObjectReport(obj, section_sizes(obj), tuple(stack_usage(obj.with_suffix(".su"))),
                        tuple(forbidden_symbols(obj)), output)


def header_constants(gen_dir: Path, work: Path) -> dict[str, int]:
    """The header's integer macros as the target compiler sees them (no parsing of C expressions in Python)."""
    src = work / "parr_constants.c"
    lines = ["#include <stdint.h>", '#include "parr_kinematics.h"']
    for name in HEADER_CONSTANTS:
        lines.append(f"extern const int32_t {_CONST_PREFIX}{name};")
        if name in OPTIONAL_CONSTANTS:   # a float baseline defines no proven bound: read -1
            lines += [f"#ifndef PARR_{name}", f"#define PARR_{name} (-1)", "#endif"]
        lines.append(f"const int32_t {_CONST_PREFIX}{name} = (int32_t)(PARR_{name});")
    src.write_text("\n".join(lines) + "\n")
    obj = work / "parr_constants.o"
    cross_compile(src, obj, [gen_dir])
    values = read_int32_symbols(obj, _CONST_PREFIX)
    missing = [n for n in HEADER_CONSTANTS if n not in values]
    if missing:
        raise RuntimeError(f"constants not read from {obj}: {missing}")
    return values


def require_firmware_dir() -> Path:
    """FIRMWARE_DIR, or a clear error when neither a wheel nor a checkout provides it (a broken install)."""
    if not (FIRMWARE_DIR / "sections.ld").is_file():
        raise ToolchainError(f"{FIRMWARE_DIR / 'sections.ld'} not found: the installation lacks the firmware stub's "
                             "linker sections; reinstall parr-codegen or run from a checkout")
    return FIRMWARE_DIR


def link_call_image(objects: list[Path], elf: Path, extra: tuple[str, ...] = ()) -> Path:
    """An image with the API functions and whatever they pull in (libgcc, newlib's libm), for unicorn.

    -lm is harmless for the fixed-point code: an archive only contributes the members that are referenced.
    extra: further functions to keep (RATES_API: the bench's flash figure is the length API's, which a firmware
    that never calls parr_jacobian pays alone; --gc-sections drops what is not called).
    """
    require_firmware_dir()
    ldflags = ["--specs=nano.specs", "-nostartfiles", "-Wl,--gc-sections", f"-L{FIRMWARE_DIR}",
               "-T", str(C_DIR / "lm3s6965evb.ld"), f"-Wl,--entry={API[0]}",
               *(f"-Wl,--undefined={f}" for f in API + TRACK_API + extra)]
    cross_link(objects, elf, ldflags, ["-lm"])
    return elf
