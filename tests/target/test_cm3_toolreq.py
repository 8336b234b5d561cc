"""The missing-tool rule of conftest.py: skip with an install hint on a user's machine, fail in CI."""

from __future__ import annotations

from collections.abc import Callable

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
