"""Fixtures of the Cortex-M3 target tests: required tools, generated sources, shared builds.

A missing tool follows the one rule of tests/tools.py: skip on a user's machine, fail in CI.
"""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest
from tools import require_modules, require_tools

from parr_codegen.target.build import FIRMWARE_DIR, header_constants
from parr_codegen.target.toolchain import WARNINGS

from .exercise_host import HostExercise

REPO = Path(__file__).resolve().parents[2]
COMMITTED_GEN = REPO / "firmware_stub" / "generated"


@pytest.fixture(scope="session")
def arm_gcc() -> str:
    return require_tools("arm-none-eabi-gcc")["arm-none-eabi-gcc"]


@pytest.fixture(scope="session")
def qemu(arm_gcc: str) -> str:
    return require_tools("qemu-system-arm")["qemu-system-arm"]


@pytest.fixture(scope="session")
def host_gcc() -> str:
    return require_tools("gcc")["gcc"]


@pytest.fixture(scope="session")
def emulator(arm_gcc: str) -> None:
    """unicorn + capstone + pyelftools (the bench's emulator and disassembler)."""
    require_modules("unicorn", "capstone", "elftools")


@pytest.fixture(scope="session")
def committed_gen() -> Path:
    """The committed firmware_stub/generated/: what a firmware engineer builds (style rule 6)."""
    if not (COMMITTED_GEN / "parr_kinematics.c").is_file():
        pytest.fail(f"{COMMITTED_GEN} holds no generated files: run `make generate` and commit them", pytrace=False)
    return COMMITTED_GEN


@pytest.fixture(scope="session")
def fresh_gen(tmp_path_factory: pytest.TempPathFactory) -> Callable[[str], Path]:
    """Generate a variant (fixed, float32, float64) from the bundled inputs into a tmp dir, once per session."""
    from parr_codegen.codegen.generate import generate
    from parr_codegen.inputs.calibration import load_calibration
    from parr_codegen.inputs.robot import load_robot

    robot, cal = load_robot(), load_calibration()
    cache: dict[str, Path] = {}

    def get(numeric: str) -> Path:
        if numeric not in cache:
            folder = tmp_path_factory.mktemp(f"gen_{numeric}")
            for name, text in generate(robot, cal, numeric=numeric).items():
                (folder / name).write_text(text)
            cache[numeric] = folder
        return cache[numeric]

    return get


@pytest.fixture(scope="session")
def exercise_lib(host_gcc: str, arm_gcc: str, committed_gen: Path,
                 tmp_path_factory: pytest.TempPathFactory) -> HostExercise:
    return HostExercise.build(tmp_path_factory.mktemp("exercise"), committed_gen, cc=host_gcc)
