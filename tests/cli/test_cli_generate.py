"""`parr-codegen generate` from the command line: defaults, summary, exit codes, nothing half-written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from parr_codegen.codegen.generate import generate, regenerate_command
from parr_codegen.inputs.robot import DEFAULT_ROBOT

REPO = Path(__file__).resolve().parents[2]


def cli(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "parr_codegen", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def test_generate_writes_files_and_summary(tmp_path):
    r = cli("generate", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["parr_kinematics.c", "parr_kinematics.h"]
    assert "PARR_ERROR_BOUND_NM" in r.stdout and "Q11.20" in r.stdout and "mul" in r.stdout


def test_generate_matches_committed_default_output(robot, cal, lowered):
    """firmware_stub/generated/ is what `parr-codegen generate` (no options) writes for the bundled inputs."""
    files = generate(robot, cal, command=regenerate_command(), lowered=lowered)
    for name, text in files.items():
        assert text == (REPO / "firmware_stub" / "generated" / name).read_text()


def test_bad_robot_exits_2_and_writes_nothing(tmp_path):
    bad = tmp_path / "robot.toml"
    bad.write_text(DEFAULT_ROBOT.read_text().replace("B1 = [120.0, 110.0, -4.5]", 'B1 = [120.0, "x", -4.5]'))
    out = tmp_path / "out"
    out.mkdir()
    (out / "parr_kinematics.h").write_text("previous\n")
    r = cli("generate", "--robot", str(bad), "--out", str(out))
    assert r.returncode == 2
    assert "robot.toml" in r.stderr and "robot.toml:11: field 'geometry.B1[2]'" in r.stderr
    assert sorted(p.name for p in out.iterdir()) == ["parr_kinematics.h"]
    assert (out / "parr_kinematics.h").read_text() == "previous\n"


def test_missing_calibration_exits_2(tmp_path):
    r = cli("generate", "--calibration", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "none.toml" in r.stderr and not (tmp_path / "o").exists()


def test_unknown_backend_exits_2(tmp_path):
    r = cli("generate", "--numeric", "float16", "--out", str(tmp_path))
    assert r.returncode == 2 and "float16" in r.stderr


def test_unwritable_output_exits_2_and_leaves_old_files(tmp_path):
    """All or nothing: when one file cannot be written, neither generated file is replaced."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "parr_kinematics.h").write_text("old header\n")
    (out / "parr_kinematics.c").mkdir()          # a folder where a file should go: the rename fails
    r = cli("generate", "--out", str(out))
    assert r.returncode == 2 and "cannot write" in r.stderr
    assert (out / "parr_kinematics.h").read_text() == "old header\n"
    assert sorted(p.name for p in out.iterdir()) == ["parr_kinematics.c", "parr_kinematics.h"]   # no temp left


def test_banner_command_reproduces_the_files(tmp_path):
    """The banner's 'regenerate with:' is exact: run as written, from the same folder, it rewrites the same bytes."""
    work = tmp_path / "work"
    (work / "in").mkdir(parents=True)
    cal = (REPO / "parr_codegen" / "data" / "calibration.toml").read_text().replace("-0.136]", "-0.140]")
    (work / "in" / "mine.toml").write_text(cal)
    assert cli("generate", "--calibration", "in/mine.toml", "--out", "gen", cwd=work).returncode == 0
    first = {p.name: p.read_bytes() for p in (work / "gen").iterdir()}
    command = first["parr_kinematics.c"].decode().splitlines()[2].split("regenerate with: ", 1)[1]
    assert command == "parr-codegen generate --calibration in/mine.toml --out gen"
    for p in (work / "gen").iterdir():
        p.unlink()
    assert cli(*command.split()[1:], cwd=work).returncode == 0
    assert {p.name: p.read_bytes() for p in (work / "gen").iterdir()} == first


def test_banner_has_no_absolute_path(tmp_path):
    """Inputs and outputs outside the current folder are named, never given as absolute paths."""
    cal = tmp_path / "cal.toml"
    cal.write_text((REPO / "parr_codegen" / "data" / "calibration.toml").read_text())
    assert cli("generate", "--calibration", str(cal), "--out", str(tmp_path / "g")).returncode == 0
    text = (tmp_path / "g" / "parr_kinematics.h").read_text()
    assert str(tmp_path) not in text and "--calibration cal.toml --out g" in text
