"""How every command reports a user's error: the message on stderr, exit code 2, nothing written."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import typer

from parr_codegen.errors import ParrError
from parr_codegen.files import write_all_atomic

EXIT_BAD_INPUT = 2
T = TypeVar("T")


def or_exit_2(command: str, action: Callable[[], T]) -> T:
    """Run action; a ParrError (bad input, an impossible generation) becomes `parr-codegen CMD: error: ...`, exit 2."""
    try:
        return action()
    except ParrError as exc:
        typer.echo(f"parr-codegen {command}: error: {exc}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT) from exc


def write_or_exit_2(command: str, files: dict[Path, str | bytes]) -> None:
    """Write the files atomically, all or none; an OS error (no permission, a folder in the way) is exit 2."""
    try:
        write_all_atomic(files)
    except OSError as exc:
        where = exc.filename or ", ".join(str(p) for p in files)
        typer.echo(f"parr-codegen {command}: error: {where}: cannot write ({exc.strerror})", err=True)
        raise typer.Exit(EXIT_BAD_INPUT) from exc
