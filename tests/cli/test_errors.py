"""One error mapping for every command: registration applies it, a ParrError anywhere is exit 2 naming the
command, an unwritable output is a WriteError, nothing else is swallowed."""

from __future__ import annotations

from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from parr_codegen.cli import app
from parr_codegen.cli.errors import EXIT_BAD_INPUT, WriteError, add_command, write_files
from parr_codegen.errors import InputError


def test_every_command_is_registered_with_the_error_mapping():
    commands = typer.main.get_command(app).commands
    assert {"generate", "check", "diff", "calibrate", "validate", "simulate", "bench"} <= set(commands)
    for name, cmd in commands.items():
        assert hasattr(cmd.callback, "__wrapped__"), f"{name} was registered without add_command"


def test_help_lists_the_commands_in_pipeline_order():
    help_text = CliRunner().invoke(app, ["--help"]).stdout
    order = ["simulate", "calibrate", "validate", "generate", "check", "diff", "bench"]
    positions = [help_text.index(f" {name} ") for name in order]
    assert positions == sorted(positions), help_text


def test_help_is_plain_text_so_brackets_survive():
    """Rich markup would eat "[target]" as a style tag and print "pip install 'parr-codegen'"."""
    help_text = CliRunner().invoke(app, ["bench", "--help"]).stdout
    assert "'parr-codegen[target]'" in " ".join(help_text.split()), help_text


def test_bench_refuses_a_point_count_below_one_in_the_common_format(tmp_path):
    result = CliRunner().invoke(app, ["bench", "--points", "0", "--out", str(tmp_path / "b.md")])
    assert result.exit_code == 2 and "<command line>: field '--points': must be >= 1, got 0" in result.stderr
    assert list(tmp_path.iterdir()) == []


def _app_with(fn) -> typer.Typer:
    demo = typer.Typer()
    add_command(demo, "demo", fn)
    add_command(demo, "other", lambda: None)   # two commands: typer keeps the command name on the line
    return demo


def test_a_parr_error_is_exit_2_with_the_command_named():
    def demo() -> None:
        raise InputError("robot.toml", "bad key", line=3, field="geometry.r_M")
    result = CliRunner().invoke(_app_with(demo), ["demo"])
    assert result.exit_code == EXIT_BAD_INPUT
    assert result.stderr.strip() == "parr-codegen demo: error: robot.toml:3: field 'geometry.r_M': bad key"


def test_other_exceptions_are_not_mapped():
    def demo() -> None:
        raise RuntimeError("a bug")
    result = CliRunner().invoke(_app_with(demo), ["demo"])
    assert result.exit_code == 1 and isinstance(result.exception, RuntimeError)


def test_unwritable_output_is_a_write_error_and_writes_nothing(tmp_path: Path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    good = tmp_path / "good.txt"
    with pytest.raises(WriteError, match="cannot write"):
        write_files({good: "a", blocker / "inside.txt": "b"})
    assert not good.exists()
