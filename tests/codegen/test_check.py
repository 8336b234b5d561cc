"""`check`: regenerate in memory, compare with the files on disk byte for byte, write nothing.

The first half drives the comparison (check.compare_files) with hand-written texts, so each rule (stale, missing,
extra, hidden, line endings) is tested on its own; the second half runs the real generator.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from conftest import snapshot

from parr_codegen.codegen.check import check, compare_files, format_report
from parr_codegen.errors import InputError
from parr_codegen.files import write_atomic
from parr_codegen.inputs.calibration import Calibration
from parr_codegen.inputs.robot import Robot

TEXTS = {"parr_kinematics.h": "#define A 1\n#define B 2\n", "parr_kinematics.c": "int x = 3;\n"}


def write_files(folder: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        write_atomic(folder / name, text)


# ---------------------------------------------------------------- the comparison rules

def test_identical_files_are_ok(tmp_path: Path) -> None:
    write_files(tmp_path, TEXTS)
    r = compare_files(TEXTS, tmp_path)
    assert r.ok and r.identical == ("parr_kinematics.c", "parr_kinematics.h")
    assert "2 generated file(s) up to date" in format_report(r)


def test_changed_line_gives_a_unified_diff(tmp_path: Path) -> None:
    write_files(tmp_path, {**TEXTS, "parr_kinematics.h": "#define A 1\n#define B 7\n"})
    r = compare_files(TEXTS, tmp_path)
    assert not r.ok and set(r.stale) == {"parr_kinematics.h"} and r.identical == ("parr_kinematics.c",)
    diff = r.stale["parr_kinematics.h"]
    rel = (tmp_path / "parr_kinematics.h").as_posix()
    assert diff.startswith(f"--- a/{rel}\n+++ b/{rel}\n@@")
    assert "\n-#define B 7\n" in diff and "\n+#define B 2\n" in diff and "\n #define A 1\n" in diff
    assert f"stale:   {tmp_path.as_posix()}/parr_kinematics.h" in format_report(r)


def test_line_endings_and_final_newline_count(tmp_path: Path) -> None:
    write_files(tmp_path, {"parr_kinematics.h": TEXTS["parr_kinematics.h"].replace("\n", "\r\n"),
                           "parr_kinematics.c": "int x = 3;"})
    r = compare_files(TEXTS, tmp_path)
    assert set(r.stale) == set(TEXTS)
    assert "\\ No newline at end of file" in r.stale["parr_kinematics.c"]


def test_missing_file_and_missing_folder(tmp_path: Path) -> None:
    write_files(tmp_path, {"parr_kinematics.c": TEXTS["parr_kinematics.c"]})
    r = compare_files(TEXTS, tmp_path)
    assert r.missing == ("parr_kinematics.h",) and not r.ok
    absent = tmp_path / "no" / "such"
    r2 = compare_files(TEXTS, absent)
    assert r2.missing == ("parr_kinematics.c", "parr_kinematics.h") and r2.extra == ()
    assert not absent.exists() and not (tmp_path / "no").exists()


def test_extra_files_are_the_generated_looking_ones_only(tmp_path: Path) -> None:
    write_files(tmp_path, TEXTS)
    write_atomic(tmp_path / "parr_kinematics_q15.h", "/* from an older generator */\n")
    write_atomic(tmp_path / "legacy.h", "/* parr-codegen 0.0.1\n * DO NOT EDIT - regenerate with: ... */\n")
    write_atomic(tmp_path / "board.h", "/* hand-written */\n")
    write_atomic(tmp_path / "README.txt", "notes\n")
    write_atomic(tmp_path / "parr_kinematics.o", b"\x7fELF\x01\x01\x01\x00 object code")
    write_atomic(tmp_path / ".parr_kinematics.h.x1y2.tmp", "half-written\n")
    (tmp_path / "parr_kinematics_old").mkdir()
    r = compare_files(TEXTS, tmp_path)
    assert r.extra == ("legacy.h", "parr_kinematics_q15.h")
    assert r.identical == ("parr_kinematics.c", "parr_kinematics.h") and not r.stale and not r.ok
    assert "extra:   " in format_report(r)


def test_out_must_be_a_folder(tmp_path: Path) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(InputError, match="must be a folder"):
        compare_files(TEXTS, f)


def test_compare_writes_nothing(tmp_path: Path) -> None:
    write_files(tmp_path, {**TEXTS, "parr_kinematics.h": "stale\n"})
    write_atomic(tmp_path / "parr_kinematics_extra.c", "x\n")
    before = snapshot(tmp_path)
    compare_files(TEXTS, tmp_path)
    assert snapshot(tmp_path) == before


# ---------------------------------------------------------------- with the real generator

@pytest.fixture(scope="module")
def generated(robot: Robot, cal: Calibration) -> dict[str, str]:
    from parr_codegen.codegen.generate import generate

    return generate(robot, cal)


@pytest.fixture()
def out(tmp_path: Path, generated: dict[str, str]) -> Path:
    """A folder holding exactly what the generator writes for the shipped inputs."""
    write_files(tmp_path, generated)
    return tmp_path


def test_generator_names_the_two_files(generated: dict[str, str]) -> None:
    assert set(generated) == {"parr_kinematics.h", "parr_kinematics.c"}


def test_fresh_output_checks_clean_and_check_is_idempotent(out: Path, robot: Robot, cal: Calibration) -> None:
    before = snapshot(out)
    first, second = check(robot, cal, out), check(robot, cal, out)
    assert first.ok and second == first
    assert snapshot(out) == before


def test_changed_coefficient_is_stale_and_the_diff_names_the_id(out: Path, robot: Robot, cal: Calibration) -> None:
    old = cal.get("IN", "l2")
    c = list(old.coefficients)
    c[-1] += 0.010                                   # +10 um on the IN constant term of branch l2
    new_poly = dataclasses.replace(old, coefficients=tuple(c))
    new = dataclasses.replace(cal, polynomials=tuple(new_poly if p is old else p for p in cal.polynomials))
    before = snapshot(out)
    r = check(robot, new, out)
    assert not r.ok and "parr_kinematics.h" in r.stale and not r.missing and not r.extra
    diff = "".join(r.stale.values())
    removed = [ln for ln in diff.splitlines() if ln.startswith("-") and "PARR_CALIBRATION_ID" in ln]
    added = [ln for ln in diff.splitlines() if ln.startswith("+") and "PARR_CALIBRATION_ID" in ln]
    assert removed and added
    assert any(f"{new.content_id():08X}" in ln.upper() for ln in added)
    assert any(f"{cal.content_id():08X}" in ln.upper() for ln in removed)
    assert snapshot(out) == before


def test_hand_edit_of_the_source_is_caught(out: Path, robot: Robot, cal: Calibration, generated: dict[str, str]) -> None:
    lines = generated["parr_kinematics.c"].splitlines(keepends=True)
    i = len(lines) // 2
    lines[i] = "/* hand edit */ " + lines[i]
    write_atomic(out / "parr_kinematics.c", "".join(lines))
    r = check(robot, cal, out)
    assert set(r.stale) == {"parr_kinematics.c"}
    assert "\n-/* hand edit */ " in r.stale["parr_kinematics.c"]
