"""The evidence tools: a test that runs one asks for its fixture (skip on a user's machine, fail in CI: tools.py)."""

from __future__ import annotations

import pytest
from tools import require_tools


@pytest.fixture(scope="session")
def frama_c() -> str:
    return require_tools("frama-c")["frama-c"]


@pytest.fixture(scope="session")
def cppcheck() -> str:
    return require_tools("cppcheck")["cppcheck"]


@pytest.fixture(scope="session")
def gappa_tool() -> str:
    return require_tools("gappa")["gappa"]


@pytest.fixture(scope="session")
def coq_tool(gappa_tool) -> str:
    return require_tools("coqc")["coqc"]
