"""The missing-tool rule of tools.py: skip with an install hint on a user's machine, fail in CI."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import pytest

ABSENT = "parr-no-such-tool-xyz"


def test_missing_tool_skips_with_install_hint(require: Callable[..., dict[str, str]],
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="install-deps.sh"):
        require(ABSENT)


@pytest.mark.parametrize("value", ["true", "1", "yes"])
def test_missing_tool_fails_in_ci(require: Callable[..., dict[str, str]], monkeypatch: pytest.MonkeyPatch,
                                  value: str) -> None:
    monkeypatch.setenv("CI", value)
    with pytest.raises(pytest.fail.Exception, match=ABSENT):
        require(ABSENT)


def test_present_tool_is_returned(require: Callable[..., dict[str, str]]) -> None:
    assert require("sh")["sh"].endswith("/sh")


def test_no_test_writes_the_rule_a_second_time() -> None:
    """A test that skips when shutil.which finds nothing, or reads CI itself, would skip where tools.py fails it."""
    tests = Path(__file__).resolve().parent
    own = re.compile(r"shutil\.which\([^)]*\)\s+is\s+None|environ\.get\(\s*[\"']CI[\"']")
    bad = [f"{p.relative_to(tests)}:{i}: {line.strip()}" for p in sorted(tests.rglob("*.py")) if p.name != "tools.py"
           for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1) if own.search(line)]
    assert not bad, "use tools.require_tools:\n" + "\n".join(bad)
