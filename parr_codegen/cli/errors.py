"""How every command reports a user's error: the message on stderr, exit code 2, nothing written.

One decorator, applied to every command when it is registered (`add_command`): a ParrError raised anywhere in
a command (bad input, an impossible generation, an unwritable output) becomes
`parr-codegen CMD: error: <message>` on stderr and exit code 2. Commands compute everything first and write
last, through `write_files` (all or none), so an error leaves nothing half-written.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import ParamSpec, TypeVar

import typer

from parr_codegen.errors import InputError, ParrError
from parr_codegen.files import write_all_atomic

EXIT_BAD_INPUT = 2
P = ParamSpec("P")
T = TypeVar("T")


class WriteError(ParrError):
    """An output could not be written (no permission, a folder in the way); nothing was written."""


def reports_errors(command: str) -> Callable[[Callable[P, T]], Callable[P, T]]:
    """Decorator: a ParrError escaping the command is reported as `parr-codegen COMMAND: error: ...`, exit 2."""
    def decorate(fn: Callable[P, T]) -> Callable[P, T]:
        @functools.wraps(fn)
        def run(*args: P.args, **kwargs: P.kwargs) -> T:
            try:
                return fn(*args, **kwargs)
            except ParrError as exc:
                typer.echo(f"parr-codegen {command}: error: {exc}", err=True)
                raise typer.Exit(EXIT_BAD_INPUT) from exc
        return run
    return decorate


def add_command(app: typer.Typer, name: str, fn: Callable[..., object]) -> None:
    """Register a command with the error mapping every command shares."""
    app.command(name)(reports_errors(name)(fn))


def write_files(files: dict[Path, str | bytes]) -> None:
    """Write the files atomically, all or none; an OS error is a WriteError naming the file (exit 2)."""
    try:
        write_all_atomic(files)
    except OSError as exc:
        where = exc.filename or ", ".join(str(p) for p in files)
        raise WriteError(f"{where}: cannot write ({exc.strerror})") from exc


def bad_option(option: str, message: str) -> InputError:
    """The error of a bad option value, one format for every command: `<command line>: field '--x': message`
    (the message says what is wrong without repeating the option's name)."""
    return InputError("<command line>", message, field=option)


def one_of(option: str, value: str, choices: tuple[str, ...] | list[str]) -> str:
    """value when it is one of choices, else bad_option naming them."""
    if value not in choices:
        raise bad_option(option, f"must be one of {', '.join(choices)}, got {value!r}")
    return value
