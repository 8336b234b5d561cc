"""Reading TOML input files with errors that name the file and the key (shared by robot and calibration)."""

from __future__ import annotations

import bisect
import hashlib
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from parr_codegen.errors import InputError


def read_toml(path: str | Path) -> tuple[dict[str, Any], bytes]:
    """Parse a TOML file; return (document, raw bytes). Raw bytes feed the provenance hash."""
    doc, raw, _ = read_toml_located(path)
    return doc, raw


def read_toml_located(path: str | Path) -> tuple[dict[str, Any], bytes, "Origin"]:
    """Parse a TOML file; return (document, raw bytes, Origin with the line of every key)."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise InputError(p, f"cannot read file ({exc.strerror})") from exc
    try:
        text = raw.decode("utf-8")
        doc = tomllib.loads(text)
    except UnicodeDecodeError as exc:
        raise InputError(p, "not UTF-8 text", line=raw[: exc.start].count(b"\n") + 1) from exc
    except tomllib.TOMLDecodeError as exc:
        line = getattr(exc, "lineno", None)
        if line is None:   # Python 3.11's tomllib puts the position only in the message
            m = re.search(r"at line (\d+)", str(exc))
            line = int(m.group(1)) if m else None
        raise InputError(p, f"malformed TOML: {exc}", line=line) from exc
    return doc, raw, Origin(p, key_lines(text))


def sha256_hex(raw: bytes) -> str:
    return hashlib.sha256(raw).hexdigest()


class TableReader:
    """Typed access to one TOML table; every failure names the file, the line and the key (1-based indices).

    `where` and key() are the 0-based internal path (what Origin looks up); messages show user_key() of it.
    """

    def __init__(self, path: str | Path, table: Any, where: str = "", origin: "Origin | None" = None):
        self.path = Path(path)
        self.where = where
        self.origin = origin if origin is not None else Origin(self.path)
        if not isinstance(table, dict):
            raise self.origin.error(where, "expected a table") if where else InputError(self.path, "expected a table")
        self.table = table

    def key(self, name: str) -> str:
        return f"{self.where}.{name}" if self.where else name

    def error(self, name: str, message: str) -> InputError:
        """An InputError at this table's key `name` (or at a path below it, e.g. `domain_deg[0]`)."""
        return self.origin.error(self.key(name), message)

    def has(self, name: str) -> bool:
        return name in self.table

    def raw(self, name: str) -> Any:
        if name not in self.table:
            raise self.error(name, "missing key")
        return self.table[name]

    def sub(self, name: str) -> "TableReader":
        return TableReader(self.path, self.raw(name), self.key(name), self.origin)

    def string(self, name: str, default: str | None = None) -> str:
        if default is not None and name not in self.table:
            return default
        value = self.raw(name)
        if not isinstance(value, str):
            raise self.error(name, f"expected a string, got {type(value).__name__}")
        return value

    def boolean(self, name: str, default: bool | None = None) -> bool:
        if default is not None and name not in self.table:
            return default
        value = self.raw(name)
        if not isinstance(value, bool):
            raise self.error(name, f"expected true or false, got {value!r}")
        return value

    def integer(self, name: str, minimum: int | None = None) -> int:
        value = self.raw(name)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"expected an integer, got {value!r}")
        if minimum is not None and value < minimum:
            raise self.error(name, f"must be >= {minimum}, got {value}")
        return value

    def number(self, name: str, positive: bool = False) -> float:
        return self._finite(self.raw(name), name, positive)

    def numbers(self, name: str, length: int | None = None, min_length: int = 1) -> tuple[float, ...]:
        value = self.raw(name)
        if not isinstance(value, list):
            raise self.error(name, f"expected an array of numbers, got {type(value).__name__}")
        if length is not None and len(value) != length:
            raise self.error(name, f"expected {length} numbers, got {len(value)}")
        if len(value) < min_length:
            raise self.error(name, f"expected at least {min_length} numbers, got {len(value)}")
        return tuple(self._finite(v, f"{name}[{i}]", False) for i, v in enumerate(value))

    def _finite(self, value: Any, name: str, positive: bool) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(name, f"expected a number, got {value!r}")
        x = float(value)
        if not math.isfinite(x):
            raise self.error(name, f"expected a finite number, got {value!r}")
        if positive and x <= 0:
            raise self.error(name, f"must be > 0, got {value!r}")
        return x

    def reject_unknown(self, allowed: set[str]) -> None:
        for name in sorted(set(self.table) - allowed):
            raise self.error(name, f"unknown key (allowed: {', '.join(sorted(allowed))})")


# ---------------------------------------------------------------- where a key sits in the source text

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_INDEX = re.compile(r"\[(\d+)\]")


def user_key(path: str) -> str:
    """A key path as a TOML user counts it: array indices 1-based (`polynomial[0].x` -> `polynomial[1].x`)."""
    return _INDEX.sub(lambda m: f"[{int(m.group(1)) + 1}]", path)


class _Locator:
    """Line of every key, table header and array element of a TOML text that tomllib has already accepted.

    tomllib reports no positions, so this walks the text once with the grammar's structure (headers, dotted and
    quoted keys, basic/literal/multi-line strings, nested arrays and inline tables, comments) and records, for
    each key path in the form TableReader builds (`polynomial[2].domain_deg`, 0-based), the 1-based line where
    it starts. It converts no value: only positions. Being run on valid TOML only, it need not report errors.
    """

    def __init__(self, text: str):
        self.s = text
        self.i = 0
        self.lines: dict[str, int] = {}
        self._newlines = [m.start() for m in re.finditer("\n", text)]
        self._aot: dict[str, int] = {}       # array-of-tables path -> index of its latest [[...]]

    def line(self) -> int:
        return bisect.bisect_right(self._newlines, self.i - 1) + 1

    def record(self, path: str, line: int) -> None:
        self.lines.setdefault(path, line)

    def more(self) -> None:
        """Every loop of the walk advances or ends here: text that ends inside a value is not TOML."""
        if self.i >= len(self.s):
            raise ValueError("unexpected end of the text")

    def peek(self, n: int = 1) -> str:
        return self.s[self.i:self.i + n]

    def skip(self, newlines: bool) -> None:
        """Whitespace and comments (and newlines, where the grammar allows them)."""
        while self.i < len(self.s):
            c = self.s[self.i]
            if c in " \t\r" or (newlines and c == "\n"):
                self.i += 1
            elif c == "#":
                while self.i < len(self.s) and self.s[self.i] != "\n":
                    self.i += 1
            else:
                return

    def key(self) -> list[str]:
        parts = []
        while True:
            self.skip(False)
            c = self.peek()
            if c in ("'", '"'):
                start = self.i
                self.string()
                parts.append(self.s[start + 1:self.i - 1])
            else:
                m = _BARE_KEY.match(self.s, self.i)
                if m is None:
                    raise ValueError(f"no key at offset {self.i}")
                parts.append(m.group(0))
                self.i = m.end()
            self.skip(False)
            if self.peek() != ".":
                return parts
            self.i += 1

    def string(self) -> None:
        quote = self.peek()
        if self.peek(3) == quote * 3:
            self.i += 3
            while self.peek(3) != quote * 3:
                self.more()
                self.i += 2 if quote == '"' and self.peek() == "\\" else 1
            self.i += 3
            while self.peek() == quote:   # up to two quotes may close the content
                self.i += 1
            return
        self.i += 1
        while self.peek() != quote:
            self.more()
            self.i += 2 if quote == '"' and self.peek() == "\\" else 1
        self.i += 1

    def value(self, path: str) -> None:
        self.skip(False)
        c = self.peek()
        if c in ("'", '"'):
            self.string()
        elif c == "[":
            self.i += 1
            n = 0
            while True:
                self.skip(True)
                self.more()
                if self.peek() == "]":
                    self.i += 1
                    return
                self.record(f"{path}[{n}]", self.line())
                self.value(f"{path}[{n}]")
                self.skip(True)
                if self.peek() == ",":
                    self.i += 1
                n += 1
        elif c == "{":
            self.i += 1
            while True:
                self.skip(False)
                self.more()
                if self.peek() == "}":
                    self.i += 1
                    return
                self.pair(path)
                self.skip(False)
                if self.peek() == ",":
                    self.i += 1
        else:   # number, boolean, date-time (which may hold a space): up to the next delimiter
            while self.i < len(self.s) and self.s[self.i] not in ",]}\n#":
                self.i += 1

    def pair(self, prefix: str) -> None:
        line = self.line()
        path = prefix
        for part in self.key():
            path = f"{path}.{part}" if path else part
            self.record(path, line)
        self.skip(False)
        self.i += 1   # '='
        self.value(path)

    def header(self) -> str:
        line = self.line()
        array = self.peek(2) == "[["
        self.i += 2 if array else 1
        parts = self.key()
        path = ""
        for k, part in enumerate(parts):
            path = f"{path}.{part}" if path else part
            self.record(path, line)        # the array itself: at its first [[...]]
            if k == len(parts) - 1 and array:
                self._aot[path] = self._aot.get(path, -1) + 1
            if path in self._aot:
                path = f"{path}[{self._aot[path]}]"
            self.record(path, line)
        self.skip(False)
        self.i += 2 if array else 1
        return path

    def run(self) -> dict[str, int]:
        table = ""
        while True:
            self.skip(True)
            if self.i >= len(self.s):
                return self.lines
            if self.peek() == "[":
                table = self.header()
            else:
                self.pair(table)


def key_lines(text: str) -> dict[str, int]:
    """{key path: 1-based line} of a valid TOML text (see _Locator); empty if the walk fails (never an error)."""
    try:
        return _Locator(text).run()
    except (ValueError, IndexError):
        return {}


@dataclass(frozen=True)
class Origin:
    """Where an input came from: its path and the line of each key, so a later check can still point at it."""

    path: Path
    lines: dict[str, int] = field(default_factory=dict, compare=False, hash=False)

    def line(self, key: str) -> int | None:
        """The line of a key, or of its nearest enclosing table or array that the file spells out."""
        while key:
            if key in self.lines:
                return self.lines[key]
            cut = max(key.rfind("."), key.rfind("["))
            key = key[:cut] if cut > 0 else ""
        return None

    def error(self, key: str, message: str) -> InputError:
        return InputError(self.path, message, line=self.line(key), field=user_key(key))
