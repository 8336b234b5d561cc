"""The workflow from the command line: generate -> check (clean, stale, regenerate, idempotent) and diff.

Exit codes are the contract CI relies on: 0 nothing to report, 1 stale or changed beyond tolerance, 2 bad input.
Bad input must leave every file as it was.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import snapshot
from typer.testing import CliRunner

from parr_codegen.cli import app
from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, load_calibration

REPO = Path(__file__).resolve().parents[2]
IN_L1 = "coefficients = [-0.0027, 0.0526, -0.4178, -0.4263]"     # the shipped IN l1 polynomial (eq. 15)
IN_L1_PLUS_10UM = "coefficients = [-0.0027, 0.0526, -0.4178, -0.4163]"


def run(*args: str | Path):
    return CliRunner().invoke(app, [str(a) for a in args])


def edited_calibration(folder: Path, old: str = IN_L1, new: str = IN_L1_PLUS_10UM) -> Path:
    """A copy of the shipped calibration with one line replaced (a hand recalibration)."""
    text = DEFAULT_CALIBRATION.read_text(encoding="utf-8")
    assert text.count(old) == 1
    path = folder / "calibration_new.toml"
    path.write_text(text.replace(old, new), encoding="utf-8")
    return path


def changed_constants(diff: str) -> set[str]:
    """Names of the C constants (`const int32_t NAME = ...`) whose definition a unified diff removes and re-adds."""
    decl = re.compile(r"^([-+])\s*const\s+int32_t\s+(\w+)\s*=")
    seen: dict[str, set[str]] = {"-": set(), "+": set()}
    for line in diff.splitlines():
        m = decl.match(line)
        if m:
            seen[m.group(1)].add(m.group(2))
    return seen["-"] & seen["+"]


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Generated files for the shipped inputs, written by the real `generate` command."""
    folder = tmp_path_factory.mktemp("generated")
    r = run("generate", "--out", folder)
    assert r.exit_code == 0, r.output
    return folder


# ---------------------------------------------------------------- check

def test_committed_firmware_is_up_to_date() -> None:
    """What `make check-generated` and CI run, from the repo root, through the installed entry module."""
    r = subprocess.run([sys.executable, "-m", "parr_codegen", "check"], cwd=REPO, check=False,
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(REPO)})
    assert r.returncode == 0, r.stdout + r.stderr
    assert "up to date" in r.stdout


def test_check_clean_then_stale_then_regenerated(tmp_path: Path, out: Path) -> None:
    folder = tmp_path / "gen"
    assert run("generate", "--out", folder).exit_code == 0
    assert run("check", "--out", folder).exit_code == 0
    new_cal = edited_calibration(tmp_path)
    before = snapshot(folder)
    stale = run("check", "--calibration", new_cal, "--out", folder)
    assert stale.exit_code == 1, stale.output
    new_id = f"{load_calibration(new_cal).content_id():08X}"
    assert any(ln.startswith("+") and "PARR_CALIBRATION_ID" in ln and new_id in ln.upper()
               for ln in stale.stdout.splitlines())
    assert f"stale:   {folder.as_posix()}/parr_kinematics.h" in stale.stdout
    changed = changed_constants(stale.stdout)
    assert changed and all(name.startswith("in") for name in changed), changed   # IN piece constants only
    assert any(name.startswith("in_l1") for name in changed), changed             # ... of branch l1
    assert f"regenerate with: parr-codegen generate --calibration {new_cal.as_posix()} --out {folder.as_posix()}" \
        in stale.stdout
    assert snapshot(folder) == before, "check must write nothing"
    assert run("generate", "--calibration", new_cal, "--out", folder).exit_code == 0
    assert run("check", "--calibration", new_cal, "--out", folder).exit_code == 0
    assert run("check", "--out", folder).exit_code == 1   # and now the shipped calibration is the stale one


def test_generate_is_idempotent(tmp_path: Path, out: Path) -> None:
    assert run("generate", "--out", tmp_path).exit_code == 0
    first = {n: b for n, (b, _) in snapshot(tmp_path).items()}
    assert run("generate", "--out", tmp_path).exit_code == 0
    assert {n: b for n, (b, _) in snapshot(tmp_path).items()} == first
    assert run("check", "--out", tmp_path).exit_code == 0


def test_check_lists_missing_and_extra_files(tmp_path: Path, out: Path) -> None:
    (tmp_path / "parr_kinematics.c").write_bytes((out / "parr_kinematics.c").read_bytes())
    (tmp_path / "parr_kinematics_v0.h").write_text("/* old */\n")
    r = run("check", "--out", tmp_path)
    assert r.exit_code == 1
    assert f"missing: {tmp_path.as_posix()}/parr_kinematics.h" in r.stdout
    assert f"extra:   {tmp_path.as_posix()}/parr_kinematics_v0.h" in r.stdout


@pytest.mark.parametrize("option", ["--calibration", "--robot"])
def test_check_bad_input_exits_2_naming_the_file(tmp_path: Path, out: Path, option: str) -> None:
    before = snapshot(out)
    missing = tmp_path / "absent.toml"
    r = run("check", option, missing, "--out", out)
    assert r.exit_code == 2 and str(missing) in r.stderr and "cannot read file" in r.stderr
    malformed = tmp_path / "broken.toml"
    malformed.write_text('schema = "parr-calibration/1"\npolynomial = [\n')
    r = run("check", option, malformed, "--out", out)
    assert r.exit_code == 2 and str(malformed) in r.stderr and "malformed TOML" in r.stderr
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken.toml"]


def test_check_out_that_is_a_file_exits_2(tmp_path: Path) -> None:
    f = tmp_path / "not_a_dir"
    f.write_text("x")
    r = run("check", "--out", f)
    assert r.exit_code == 2 and "must be a folder" in r.stderr


# ---------------------------------------------------------------- diff

def test_diff_of_a_calibration_with_itself_exits_0() -> None:
    r = run("diff", DEFAULT_CALIBRATION, DEFAULT_CALIBRATION)
    assert r.exit_code == 0, r.output
    assert "IN l1: unchanged" in r.stdout and "within the tolerance of 0 um" in r.stdout


def test_diff_of_a_hand_edit_gates_on_the_tolerance(tmp_path: Path) -> None:
    new = edited_calibration(tmp_path)
    r = run("diff", DEFAULT_CALIBRATION, new)
    assert r.exit_code == 1
    assert "IN l1: order 3 -> 3" in r.stdout and "theta^0: -0.4263 -> -0.4163 mm" in r.stdout
    assert "10.000 um = 0.5333 pulses" in r.stdout and "IN l2: unchanged" in r.stdout
    assert run("diff", DEFAULT_CALIBRATION, new, "--tolerance-um", "9.9").exit_code == 1
    assert run("diff", DEFAULT_CALIBRATION, new, "--tolerance-um", "10.1").exit_code == 0


@pytest.fixture(scope="module")
def simulated_calibrations(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """Two calibrations fitted by the calibration commands from two simulated measurement runs (seeds 1 and 2)."""
    folder = tmp_path_factory.mktemp("sim")
    cals = []
    for seed in (1, 2):
        meas, cal = folder / f"meas{seed}.csv", folder / f"cal{seed}.toml"
        r = run("simulate", "--seed", str(seed), "-o", meas)
        assert r.exit_code == 0, r.output
        r = run("calibrate", meas, "-o", cal)
        assert r.exit_code == 0, r.output
        cals.append(cal)
    return cals[0], cals[1]


def test_diff_of_two_simulated_calibrations(simulated_calibrations: tuple[Path, Path]) -> None:
    old, new = simulated_calibrations
    r = run("diff", old, new)
    assert r.exit_code == 1, r.output    # independent noise: the fits must differ
    for motion in ("DO", "PL", "IN", "EV"):
        for branch in ("l1", "l2"):
            assert f"\n{motion} {branch}: " in r.stdout
    assert "alpha l1, [-45, 30] deg: max |delta l| = " in r.stdout
    assert run("diff", old, old).exit_code == 0
    assert run("diff", old, new, "--tolerance-um", "1e9").exit_code == 0


def test_diff_bad_input_exits_2(tmp_path: Path) -> None:
    missing = tmp_path / "absent.toml"
    r = run("diff", DEFAULT_CALIBRATION, missing)
    assert r.exit_code == 2 and str(missing) in r.stderr
    malformed = tmp_path / "broken.toml"
    malformed.write_text("schema = \n")
    r = run("diff", malformed, DEFAULT_CALIBRATION)
    assert r.exit_code == 2 and str(malformed) in r.stderr and "malformed TOML" in r.stderr
    r = run("diff", DEFAULT_CALIBRATION, DEFAULT_CALIBRATION, "--tolerance-um", "-1")
    assert r.exit_code == 2 and "--tolerance-um" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken.toml"]
