"""Byte-identical output across runs, hash seeds, folders and environments; a banner that proves provenance.

Committed generated firmware is only checkable in CI if regeneration is a pure function of the input files'
contents: no dict/set order left to PYTHONHASHSEED, no date, no absolute path, nothing from the environment.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from tools import require_tools

import parr_codegen
from parr_codegen.inputs.calibration import (
    DEFAULT_CALIBRATION,
    Calibration,
    calibration_to_toml,
    load_calibration,
)
from parr_codegen.inputs.robot import DEFAULT_ROBOT, Robot, load_robot

REPO = Path(__file__).resolve().parents[2]
HASH_SEEDS = ("0", "1", "987654321")

#: run in a fresh interpreter: generate from the given robot and calibration files, print {name: text} as JSON
GENERATE_SCRIPT = """
import json, sys
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.codegen.generate import generate
from parr_codegen.inputs.robot import load_robot
files = generate(load_robot(sys.argv[1]), load_calibration(sys.argv[2]), numeric="fixed")
sys.stdout.write(json.dumps(files, sort_keys=True))
"""


@pytest.fixture(scope="module")
def generated(robot: Robot, cal: Calibration) -> dict[str, str]:
    from parr_codegen.codegen.generate import generate

    return generate(robot, cal, numeric="fixed")


def _env(**overrides: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONHASHSEED"}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env.update(overrides)
    return env


def _start(robot_file: Path, cal_file: Path, cwd: Path, env: dict[str, str]) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-c", GENERATE_SCRIPT, str(robot_file), str(cal_file)], cwd=cwd,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, encoding="utf-8")


def _finish(proc: subprocess.Popen[str]) -> dict[str, str]:
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    return json.loads(out)


def test_two_runs_in_one_process_are_byte_identical(robot: Robot, cal: Calibration,
                                                    generated: dict[str, str]) -> None:
    from parr_codegen.codegen.generate import generate

    again = generate(load_robot(), load_calibration(), numeric="fixed")
    assert {k: v.encode() for k, v in again.items()} == {k: v.encode() for k, v in generated.items()}


def test_identical_across_hash_seeds_folders_and_environments(tmp_path: Path, generated: dict[str, str]) -> None:
    """Each run differs in PYTHONHASHSEED; one also in folder, cwd, time zone, locale and user name."""
    elsewhere = tmp_path / "some where" / "deeper"
    elsewhere.mkdir(parents=True)
    robot_copy = Path(shutil.copy(DEFAULT_ROBOT, elsewhere / DEFAULT_ROBOT.name))
    cal_copy = Path(shutil.copy(DEFAULT_CALIBRATION, elsewhere / DEFAULT_CALIBRATION.name))
    procs = [_start(DEFAULT_ROBOT, DEFAULT_CALIBRATION, REPO, _env(PYTHONHASHSEED=seed)) for seed in HASH_SEEDS]
    odd_env = _env(PYTHONHASHSEED="31337", TZ="Pacific/Kiritimati", LC_ALL="C.UTF-8", LANG="C.UTF-8",
                   USER="probe_user_x", LOGNAME="probe_user_x", HOME=str(tmp_path))
    procs.append(_start(robot_copy, cal_copy, tmp_path, odd_env))
    results = [_finish(p) for p in procs]
    expected = {k: v.encode() for k, v in generated.items()}
    for res in results:
        assert {k: v.encode() for k, v in res.items()} == expected
    for text in results[-1].values():
        assert str(tmp_path) not in text and "probe_user_x" not in text


# ---------------------------------------------------------------- the banner and identity constants

def banner(text: str) -> str:
    """The leading comment block of a generated file (up to the first line of code)."""
    m = re.match(r"\s*/\*.*?\*/", text, re.DOTALL)
    assert m, "a generated file must start with a /* ... */ banner"
    return m.group(0)


def test_banner_records_provenance(generated: dict[str, str], robot: Robot, cal: Calibration) -> None:
    for name, text in generated.items():
        b = banner(text)
        for needle in ("parr-codegen", parr_codegen.__version__, robot.source_name, robot.sha256,
                       cal.source_name, cal.sha256, "fixed", "DO NOT EDIT"):
            assert needle in b, f"{name}: banner lacks {needle!r}"
        assert re.search(r"regenerate with: parr-codegen generate\b", b, re.IGNORECASE), f"{name}: no regenerate command"


def test_no_timestamp_no_absolute_path_no_environment(generated: dict[str, str]) -> None:
    forbidden = [str(REPO), str(Path.home()), str(Path(parr_codegen.__file__).parent), os.environ.get("USER", "")]
    for name, text in generated.items():
        assert not re.search(r"\b(19|20)\d\d[-/.](0[1-9]|1[0-2])[-/.]\d\d\b", text), f"{name}: contains a date"
        assert not re.search(r"\b\d\d:\d\d:\d\d\b", text), f"{name}: contains a time of day"
        assert not re.search(r"(?<![\w.*])/(home|root|tmp|usr|work|var|opt|Users)/", text), f"{name}: absolute path"
        assert not re.search(r"\b[A-Za-z]:\\", text), f"{name}: Windows absolute path"
        for s in filter(None, forbidden):
            assert s not in text, f"{name}: contains {s!r}"


def calibration_id(header: str) -> int:
    m = re.search(r"#define\s+PARR_CALIBRATION_ID\s+\(?\s*(?:\(\s*uint32_t\s*\))?\s*(0[xX][0-9A-Fa-f]+|\d+)", header)
    assert m, "the header must #define PARR_CALIBRATION_ID"
    return int(m.group(1), 0)


def test_calibration_id_is_the_content_id(generated: dict[str, str], cal: Calibration) -> None:
    assert calibration_id(generated["parr_kinematics.h"]) == cal.content_id()
    assert re.search(r"#define\s+PARR_GENERATOR_VERSION\b", generated["parr_kinematics.h"])


def test_reformatted_calibration_changes_only_the_file_hash(tmp_path: Path, robot: Robot, cal: Calibration,
                                                            generated: dict[str, str]) -> None:
    """Same content, other formatting (no comments, other key and table order, other number spelling):
    PARR_CALIBRATION_ID and all code stay the same. What may change is provenance only: the banner (the file's
    sha256, and the regenerate command, which now names the non-default file) and PARR_GENERATION_ID."""
    from parr_codegen.codegen.generate import generate

    shuffled = dataclasses.replace(cal, polynomials=tuple(reversed(cal.polynomials)))
    path = tmp_path / DEFAULT_CALIBRATION.name
    path.write_text(calibration_to_toml(shuffled), encoding="utf-8")
    cal2 = load_calibration(path)
    assert cal2.sha256 != cal.sha256 and cal2.content_id() == cal.content_id()
    files = generate(robot, cal2, numeric="fixed")
    assert calibration_id(files["parr_kinematics.h"]) == cal.content_id()
    for name, text in files.items():
        assert cal.sha256 in banner(generated[name]) and cal2.sha256 in banner(text)
        n_banner = banner(text).count("\n") + 1
        old_lines, new_lines = generated[name].splitlines(), text.splitlines()
        assert len(old_lines) == len(new_lines)
        changed = [(i, b) for i, (a, b) in enumerate(zip(old_lines, new_lines)) if a != b]
        assert all(i < n_banner or "PARR_GENERATION_ID" in b for i, b in changed), changed


def _compiles(folder: Path, header: str, source: str) -> subprocess.CompletedProcess[str]:
    (folder / "parr_kinematics.h").write_text(header, encoding="utf-8")
    (folder / "parr_kinematics.c").write_text(source, encoding="utf-8")
    cmd = [require_tools("gcc")["gcc"], "-std=c99", "-fsyntax-only", "-I", str(folder), str(folder / "parr_kinematics.c")]
    return subprocess.run(cmd, check=False, capture_output=True, text=True)


def test_version_gate_rejects_a_header_of_another_generation(tmp_path: Path, robot: Robot, cal: Calibration,
                                                              generated: dict[str, str]) -> None:
    """The .c of one calibration against the .h of another must not compile (each pair alone must)."""
    from parr_codegen.codegen.generate import generate

    poly = cal.get("EV", "l2")
    moved = dataclasses.replace(poly, coefficients=(*poly.coefficients[:-1], poly.coefficients[-1] + 1e-3))
    other = generate(robot, dataclasses.replace(cal, polynomials=tuple(moved if p is poly else p
                                                                       for p in cal.polynomials)))
    h, c = "parr_kinematics.h", "parr_kinematics.c"
    assert _compiles(tmp_path, generated[h], generated[c]).returncode == 0
    assert _compiles(tmp_path, other[h], other[c]).returncode == 0
    for header, source in ((generated[h], other[c]), (other[h], generated[c])):
        mixed = _compiles(tmp_path, header, source)
        assert mixed.returncode != 0 and "#error" in mixed.stderr
