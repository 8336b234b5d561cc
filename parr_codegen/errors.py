"""Error types whose messages a user can act on: they name the file, the line or key, and the field."""

from __future__ import annotations

from pathlib import Path


class ParrError(Exception):
    """Base of every error parr-codegen reports to a user (the CLI turns it into exit code 2)."""


class InputError(ParrError):
    """Bad input: a message naming the file, and where known the line and the field or key."""

    def __init__(self, path: str | Path, message: str, *, line: int | None = None, field: str | None = None):
        self.path = str(path)
        self.line = line
        self.field = field
        self.message = message
        where = self.path
        if line is not None:
            where += f":{line}"
        if field is not None:
            where += f": field '{field}'"
        super().__init__(f"{where}: {message}")


class GenerationError(ParrError):
    """The generator cannot meet a requirement (e.g. an error bound) for the given inputs."""
