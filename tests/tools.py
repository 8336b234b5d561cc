"""One rule for a missing tool or Python package, for every test that needs one.

On a user's machine the test skips and says what to install; in CI (the CI environment variable set, as .ci/run
sets it) it fails, so a broken set-up can never pass as green. Tests call require_tools() (or the `require`
fixture of tests/conftest.py) where they need the tool, never pytest.mark.skipif on shutil.which.
"""

from __future__ import annotations

import importlib
import os

import pytest

from parr_codegen.target.toolchain import find_tool, install_hint

PIP_HINT = "pip install -e '.[test]'"


def in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def missing(message: str) -> None:
    """Skip with the message on a user's machine; fail with it in CI."""
    if in_ci():
        pytest.fail(f"{message} (CI is set: a missing dependency fails instead of skipping)", pytrace=False)
    pytest.skip(message)


def require_tools(*tools: str) -> dict[str, str]:
    """The absolute path of each tool; a missing one skips the test, or fails it in CI."""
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
