"""Finding and driving the ARM bare-metal toolchain, with messages that say what to install."""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

from parr_codegen.errors import ParrError

#: the controller (docs/mathematics.md): Cortex-M3, Thumb-2, no FPU (soft-float ABI)
CM3_ARCH = ("-mcpu=cortex-m3", "-mthumb", "-mfloat-abi=soft")
#: the warning set every generated file must pass, for the host and for the Cortex-M3
WARNINGS = ("-Wall", "-Wextra", "-Wconversion", "-Wsign-conversion", "-pedantic", "-Werror")
CM3_CFLAGS = (*CM3_ARCH, "-O2", "-std=c99", *WARNINGS, "-ffunction-sections", "-fdata-sections")

#: Debian package that provides each tool; the hint a user gets when it is missing
INSTALL_HINT = {
    "arm-none-eabi-gcc": "gcc-arm-none-eabi libnewlib-arm-none-eabi",
    "arm-none-eabi-objcopy": "binutils-arm-none-eabi",
    "arm-none-eabi-size": "binutils-arm-none-eabi",
    "qemu-system-arm": "qemu-system-arm",
    "gcc": "gcc",
    "clang": "clang",
    "make": "make",
    "nm": "binutils",
    "frama-c": "frama-c-base",
    "cppcheck": "cppcheck",
    "gappa": "gappa",
    "coqc": "coq libcoq-gappa",
    "chromium": "chromium",
}


class ToolchainError(ParrError):
    """A tool is missing or a build step failed; the message says which and what to do."""


def install_hint(tool: str) -> str:
    pkg = INSTALL_HINT.get(tool, tool)
    return f"{tool} not found: install it with `bash scripts/install-deps.sh` (Debian packages: {pkg})"


def find_tool(tool: str) -> str | None:
    """Absolute path of the tool on PATH, or None."""
    return shutil.which(tool)


def require_tool(tool: str) -> str:
    path = find_tool(tool)
    if path is None:
        raise ToolchainError(install_hint(tool))
    return path


def run_checked(cmd: Sequence[str | Path], what: str, cwd: Path | None = None) -> str:
    """Run a build step; on failure raise with the command and its full output (compiler diagnostics)."""
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise ToolchainError(f"{what} failed (exit {proc.returncode}):\n$ {' '.join(map(str, cmd))}\n"
                             f"{proc.stdout}{proc.stderr}")
    return proc.stdout + proc.stderr


def cross_compile(source: Path, obj: Path, include_dirs: Sequence[Path] = (), extra: Sequence[str] = ()) -> str:
    """Compile one C file for the Cortex-M3 with the full warning set; returns the compiler's output (warnings)."""
    gcc = require_tool("arm-none-eabi-gcc")
    obj.parent.mkdir(parents=True, exist_ok=True)
    cmd = [gcc, *CM3_CFLAGS, *extra, *(f"-I{d}" for d in include_dirs), "-c", str(source), "-o", str(obj)]
    return run_checked(cmd, f"cross-compiling {source.name}")


def cross_link(objects: Sequence[Path], elf: Path, ldflags: Sequence[str], libs: Sequence[str] = ()) -> str:
    """Link objects into an ELF with gcc as the driver (so libgcc and newlib's multilib match CM3_ARCH)."""
    gcc = require_tool("arm-none-eabi-gcc")
    cmd = [gcc, *CM3_ARCH, *ldflags, *map(str, objects), *libs, "-o", str(elf)]
    return run_checked(cmd, f"linking {elf.name}")
