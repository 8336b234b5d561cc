"""Locating keys in TOML text: every key tomllib sees has the line a user would go to, with 1-based indices."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import pytest

from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, calibration_to_toml, load_calibration
from parr_codegen.inputs.robot import DEFAULT_ROBOT
from parr_codegen.inputs.tomlio import Origin, key_lines, user_key

#: a document that tries the locator: keys inside strings and comments, multi-line values, nested arrays of
#: tables, dotted, quoted and inline-table keys, CRLF-free but tab-indented
TRICKY = '''\
# [[polynomial]] in a comment is no header; neither is motion = "XX"
title = """
[[polynomial]]
motion = "in a multi-line string"
"""   # the string ends here
lit = \'\'\'x = 1 ''\'\'\'
esc = "a \\" b = 2 [c]"
a.b.c = 1
"quoted key" = 2
[[polynomial]]
motion = "DO"
coefficients = [
    1.0,   # first
    -2.5e-3,
    [3, 4],
]
inline = { k = 1, deep = { j = [1, {m = 2}] } }
[polynomial.fit]
rows = 4
[[polynomial.fit.candidates]]
order = 2
[[polynomial.fit.candidates]]
order = 3
[[polynomial]]
\tmotion = 'PL'
when = 1979-05-27 07:32:00Z
[other . table]
x = true
'''


def _paths(value: Any, prefix: str = "") -> list[str]:
    """Every key path and array element of a parsed document, in the form TableReader builds (0-based)."""
    out: list[str] = []
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for k, v in items:
        path = f"{prefix}[{k}]" if isinstance(value, list) else (f"{prefix}.{k}" if prefix else str(k))
        out.append(path)
        out += _paths(v, path)
    return out


def _documents() -> dict[str, str]:
    written = calibration_to_toml(load_calibration(), "a header\nof two lines")
    return {"robot": DEFAULT_ROBOT.read_text(), "calibration": DEFAULT_CALIBRATION.read_text(),
            "written by calibrate": written, "tricky": TRICKY}


def test_every_key_tomllib_sees_is_located_on_a_line_that_spells_it() -> None:
    for name, text in _documents().items():
        lines = key_lines(text)
        source = text.splitlines()
        for path in _paths(tomllib.loads(text)):
            assert path in lines, (name, path)
            last = path.rsplit(".", 1)[-1].split("[")[0].strip('"')
            if not path.endswith("]"):      # a key: its name is on its line (an element: somewhere in its array)
                assert last in source[lines[path] - 1], (name, path, lines[path])


def test_tricky_positions() -> None:
    lines = key_lines(TRICKY)
    assert lines["polynomial[0]"] == 10 and lines["polynomial[0].motion"] == 11     # not the string's line 4
    assert lines["polynomial[1]"] == 24 and lines["polynomial[1].motion"] == 25
    assert "polynomial[2]" not in lines
    assert lines["polynomial[0].coefficients[1]"] == 14 and lines["polynomial[0].coefficients[2][1]"] == 15
    assert lines["polynomial[0].inline.deep.j[1].m"] == 17
    assert lines["polynomial[0].fit.candidates[1].order"] == 23
    assert lines["a.b.c"] == 8 and lines["quoted key"] == 9 and lines["other.table.x"] == 28
    assert lines["esc"] == 7 and "b" not in lines and "c" not in lines


def test_user_key_counts_from_one() -> None:
    assert user_key("polynomial[0].domain_deg[1]") == "polynomial[1].domain_deg[2]"
    assert user_key("geometry.B1") == "geometry.B1"


def test_origin_falls_back_to_the_enclosing_table() -> None:
    origin = Origin(Path("c.toml"), key_lines(TRICKY))
    assert origin.line("polynomial[1].domain_deg") == 24          # missing key: the [[polynomial]] it belongs in
    assert origin.line("nothing.here") is None
    err = origin.error("polynomial[1].domain_deg", "missing key")
    assert str(err) == "c.toml:24: field 'polynomial[2].domain_deg': missing key"


@pytest.mark.parametrize("text", ['a = "unterminated', "a = [1, 2", 'a = """x'])
def test_invalid_text_gives_no_lines_and_never_hangs(text: str) -> None:
    assert key_lines(text) == {}
