"""Fixtures of the Cortex-M3 target tests: required tools, generated sources, shared builds.

One rule for missing tools: on a user's machine the test skips and says what to install; in CI
(the CI environment variable set, as .ci/run is run) it fails, so a broken set-up can never pass as green.
"""

from __future__ import annotations

import importlib
import os
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest

from parr_codegen.target.build import FIRMWARE_DIR, header_constants
from parr_codegen.target.toolchain import WARNINGS, find_tool, install_hint

from .exercise_host import HostExercise

REPO = Path(__file__).resolve().parents[2]
COMMITTED_GEN = REPO / "firmware_stub" / "generated"
PIP_HINT = "pip install -e '.[test]'"


def in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def missing(message: str) -> None:
    """Skip with the message on a user's machine; fail with it in CI."""
    if in_ci():
        pytest.fail(f"{message} (CI is set: a missing dependency fails instead of skipping)", pytrace=False)
    pytest.skip(message)


def require_tools(*tools: str) -> dict[str, str]:
    paths = {t: find_tool(t) for t in tools}
    absent = [t for t, p in paths.items() if p is None]
    if absent:
        missing("; ".join(install_hint(t) for t in absent))
    return {t: p for t, p in paths.items() if p is not None}


def require_modules(*names: str) -> None:
    for name in names:
        try:
            importlib.import_module(name)
        except ImportError:
            missing(f"Python package {name} not installed: {PIP_HINT}")


@pytest.fixture
def require() -> Callable[..., dict[str, str]]:
    """The helper itself, for tests that need a tool only in one branch (and for testing the rule)."""
    return require_tools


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
