"""The bench harness: deterministic, accurate where it must be, and its CLI writes the table."""

from __future__ import annotations

from pathlib import Path

import pytest

from parr_codegen import api
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import load_robot
from parr_codegen.target.bench import VariantReport

N = 30  # points per function: enough to exercise every path of the harness, quick


@pytest.fixture(scope="module")
def reports(emulator: None, tmp_path_factory: pytest.TempPathFactory) -> list[list[VariantReport]]:
    from parr_codegen.target.bench import run_bench
    from parr_codegen.target.command import _generate_into

    robot, cal = load_robot(), load_calibration()
    runs = [run_bench(_generate_into(robot, cal), robot, cal, tmp_path_factory.mktemp(f"bench{i}"), N)
            for i in range(2)]
    return runs


def test_bench_is_deterministic(reports: list[list[VariantReport]]) -> None:
    first, second = reports
    assert first == second


def test_fixed_point_errors_within_its_bound(reports: list[list[VariantReport]]) -> None:
    fixed = next(r for r in reports[0] if r.numeric == "fixed")
    for f in fixed.functions:
        assert 0 <= f.max_error_nm <= fixed.error_bound_nm, f


def test_integer_code_is_cheaper_than_soft_float(reports: list[list[VariantReport]]) -> None:
    by = {r.numeric: {f.function: f for f in r.functions} for r in reports[0]}
    for fn in by["fixed"]:
        fixed, f32, f64 = (by[v][fn].mean_all for v in ("fixed", "float32", "float64"))
        assert 0 < fixed < f32 < f64, (fn, fixed, f32, f64)
        assert by["fixed"][fn].calls == N


def test_bench_cli_writes_the_table(emulator: None, tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from parr_codegen.cli import app

    out = tmp_path / "BENCHMARKS.md"
    result = CliRunner().invoke(app, ["bench", "--points", "5", "--out", str(out)])
    assert result.exit_code == 0, result.output
    text = out.read_text()
    assert "make bench" in text
    for variant in ("fixed", "float32", "float64"):
        for fn in api.FUNCTIONS:
            assert f"| {variant} | `{fn.name}` |" in text


def test_fixed_point_meets_instruction_targets(reports: list[list[VariantReport]]) -> None:
    """Counts are deterministic for a given compiler: a generator change that costs speed fails here."""
    fixed = next(r for r in reports[0] if r.numeric == "fixed")
    for f in fixed.functions:
        if f.in_domain:
            assert f.mean_in_domain <= api.function(f.function).instructions_max, f
        assert f.mean_all <= api.function(f.function).instructions_max, f
    assert [f.function for f in fixed.functions] == [f.name for f in api.FUNCTIONS]
