"""Reading TOML input files with errors that name the file and the key (shared by robot and calibration)."""

from __future__ import annotations

import hashlib
import math
import re
import tomllib
from pathlib import Path
from typing import Any

from parr_codegen.errors import InputError


def read_toml(path: str | Path) -> tuple[dict[str, Any], bytes]:
    """Parse a TOML file; return (document, raw bytes). Raw bytes feed the provenance hash."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise InputError(p, f"cannot read file ({exc.strerror})") from exc
    try:
        doc = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise InputError(p, "not UTF-8 text") from exc
    except tomllib.TOMLDecodeError as exc:
        line = getattr(exc, "lineno", None)
        if line is None:   # Python 3.11's tomllib puts the position only in the message
            m = re.search(r"at line (\d+)", str(exc))
            line = int(m.group(1)) if m else None
        raise InputError(p, f"malformed TOML: {exc}", line=line) from exc
    return doc, raw


def sha256_hex(raw: bytes) -> str:
    return hashlib.sha256(raw).hexdigest()


class TableReader:
    """Typed access to one TOML table; every failure names the file and the dotted key."""

    def __init__(self, path: str | Path, table: Any, where: str = ""):
        self.path = Path(path)
        self.where = where
        if not isinstance(table, dict):
            raise InputError(self.path, "expected a table", field=where or "<root>")
        self.table = table

    def key(self, name: str) -> str:
        return f"{self.where}.{name}" if self.where else name

    def has(self, name: str) -> bool:
        return name in self.table

    def raw(self, name: str) -> Any:
        if name not in self.table:
            raise InputError(self.path, "missing key", field=self.key(name))
        return self.table[name]

    def sub(self, name: str) -> "TableReader":
        return TableReader(self.path, self.raw(name), self.key(name))

    def string(self, name: str, default: str | None = None) -> str:
        if default is not None and name not in self.table:
            return default
        value = self.raw(name)
        if not isinstance(value, str):
            raise InputError(self.path, f"expected a string, got {type(value).__name__}", field=self.key(name))
        return value

    def boolean(self, name: str, default: bool | None = None) -> bool:
        if default is not None and name not in self.table:
            return default
        value = self.raw(name)
        if not isinstance(value, bool):
            raise InputError(self.path, f"expected true or false, got {value!r}", field=self.key(name))
        return value

    def integer(self, name: str, minimum: int | None = None) -> int:
        value = self.raw(name)
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(self.path, f"expected an integer, got {value!r}", field=self.key(name))
        if minimum is not None and value < minimum:
            raise InputError(self.path, f"must be >= {minimum}, got {value}", field=self.key(name))
        return value

    def number(self, name: str, positive: bool = False) -> float:
        return self._finite(self.raw(name), self.key(name), positive)

    def numbers(self, name: str, length: int | None = None, min_length: int = 1) -> tuple[float, ...]:
        value = self.raw(name)
        if not isinstance(value, list):
            raise InputError(self.path, f"expected an array of numbers, got {type(value).__name__}", field=self.key(name))
        if length is not None and len(value) != length:
            raise InputError(self.path, f"expected {length} numbers, got {len(value)}", field=self.key(name))
        if len(value) < min_length:
            raise InputError(self.path, f"expected at least {min_length} numbers, got {len(value)}", field=self.key(name))
        return tuple(self._finite(v, f"{self.key(name)}[{i}]", False) for i, v in enumerate(value))

    def _finite(self, value: Any, key: str, positive: bool) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(self.path, f"expected a number, got {value!r}", field=key)
        x = float(value)
        if not math.isfinite(x):
            raise InputError(self.path, f"expected a finite number, got {value!r}", field=key)
        if positive and x <= 0:
            raise InputError(self.path, f"must be > 0, got {value!r}", field=key)
        return x

    def reject_unknown(self, allowed: set[str]) -> None:
        for name in sorted(set(self.table) - allowed):
            raise InputError(self.path, f"unknown key (allowed: {', '.join(sorted(allowed))})", field=self.key(name))
