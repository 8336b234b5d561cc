"""The generated C on the controller's instruction set: warning-free, integer-only, small, shallow stack."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from parr_codegen import api
from parr_codegen.target.build import API, ObjectReport, build_object

CODE_BUDGET = 2304   # .text + .rodata of all generated functions, bytes (the square-root table buys speed with flash)
STACK_BUDGET = 64    # worst -fstack-usage, bytes


@pytest.fixture(scope="module")
def committed_obj(arm_gcc: str, committed_gen: Path, tmp_path_factory: pytest.TempPathFactory) -> ObjectReport:
    return build_object(committed_gen, tmp_path_factory.mktemp("cm3_obj"))


def test_compiles_warning_free_with_full_warning_set(committed_obj: ObjectReport) -> None:
    # -Werror already fails the build on a warning; a note or non-fatal diagnostic must not appear either
    assert committed_obj.compiler_output == ""


def test_defines_the_api(committed_obj: ObjectReport) -> None:
    from parr_codegen.target.elfinfo import function_symbols

    assert set(API) <= set(function_symbols(committed_obj.obj))


def test_no_float_helper_64bit_division_or_libm_symbol(committed_obj: ObjectReport) -> None:
    assert committed_obj.forbidden == ()


def test_symbol_check_catches_the_float_build(arm_gcc: str, fresh_gen: Callable[[str], Path], tmp_path: Path) -> None:
    """The check above is only worth something if it sees floating point where there is some."""
    report = build_object(fresh_gen("float32"), tmp_path)
    assert any(s.startswith("__aeabi_f") for s in report.forbidden), report.forbidden
    assert {"sinf", "cosf", "sqrtf"} & set(report.forbidden), report.forbidden


def rates_bytes(obj: ObjectReport, low) -> int:
    """What the rates family adds to the object: its functions and the tables only they read."""
    from parr_codegen.target.elfinfo import function_symbols, object_symbols

    funcs, tables = function_symbols(obj.obj), object_symbols(obj.obj)
    shared = {t.name for f in low.functions for p in f.pieces for t in p.tables}
    own = {t.name for t in low.jacobian.piece.tables} - shared
    return sum(funcs[f.name][1] for f in api.RATES) + sum(tables[t][1] for t in own)


def test_code_size_within_budget(committed_obj: ObjectReport, lowered) -> None:
    """The length API's budget (parr_jacobian, which a firmware that does not call it never links, apart)."""
    s = committed_obj.sizes
    lengths = s.code - rates_bytes(committed_obj, lowered)
    print(f"generated code: .text {s.text} + .rodata {s.rodata} = {s.code} bytes, of which the length API "
          f"{lengths} (budget {CODE_BUDGET})")
    assert lengths <= CODE_BUDGET


def test_no_static_ram(committed_obj: ObjectReport) -> None:
    assert committed_obj.sizes.static_ram == 0, committed_obj.sizes


def test_stack_use_static_and_within_budget(committed_obj: ObjectReport) -> None:
    for use in committed_obj.stack:
        print(f"stack {use.function}: {use.bytes} bytes ({use.qualifier})")
        assert use.qualifier == "static", use  # no VLA or alloca: the figure is a bound
    rates = {f.name for f in api.RATES}
    assert max(u.bytes for u in committed_obj.stack if u.function not in rates) <= STACK_BUDGET


#: the whole generated file, the rates family included: 4 KiB of flash and 96 B of stack
FILE_CODE_BUDGET, FILE_STACK_BUDGET = 4096, 96


def test_the_whole_file_within_its_budget(committed_obj: ObjectReport) -> None:
    """Everything the generator emits, parr_jacobian included: within 4 KiB of flash and 96 B of stack (its own
    figures are over the length API's budgets above, which a firmware that never calls it keeps: --gc-sections)."""
    s = committed_obj.sizes
    print(f"whole file: {s.code} B of code and tables (budget {FILE_CODE_BUDGET}), stack at most "
          f"{committed_obj.worst_stack} B (budget {FILE_STACK_BUDGET})")
    assert s.code <= FILE_CODE_BUDGET and committed_obj.worst_stack <= FILE_STACK_BUDGET


@pytest.mark.parametrize("numeric", ["float32", "float64"])
def test_float_variants_cross_compile_warning_free(arm_gcc: str, fresh_gen: Callable[[str], Path], tmp_path: Path,
                                                   numeric: str) -> None:
    """The bench's baselines are held to the same warning set as the fixed-point code."""
    report = build_object(fresh_gen(numeric), tmp_path)
    assert report.compiler_output == ""
    assert set(API) <= {u.function for u in report.stack}


@pytest.mark.parametrize("name", ["__aeabi_fmul", "__aeabi_dadd", "__aeabi_d2iz", "__aeabi_ldivmod",
                                  "__aeabi_uldivmod", "__divdi3", "__udivdi3", "__addsf3", "__floatsidf",
                                  "sin", "cos", "sqrt", "sqrtf", "floor", "cosl"])
def test_forbidden_pattern_flags(name: str) -> None:
    from parr_codegen.target.elfinfo import FORBIDDEN_RE

    assert FORBIDDEN_RE.match(name)


@pytest.mark.parametrize("name", ["memcpy", "memset", "__aeabi_lmul", "parr_sin", "sinus",
                                  *(f.name for f in api.FUNCTIONS)])
def test_forbidden_pattern_spares(name: str) -> None:
    """32x32->64 multiplies and 64-bit shifts are inline on the M3 and allowed; so are the API's own names."""
    from parr_codegen.target.elfinfo import FORBIDDEN_RE

    assert not FORBIDDEN_RE.match(name)
