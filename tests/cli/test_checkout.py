"""The default --out (the checkout rule) and a Windows-style checkout: output that depends on the inputs only."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from parr_codegen.cli.checkout import CHECKOUT_OUT, find_checkout, is_checkout

REPO = Path(__file__).resolve().parents[2]
GENERATED = REPO / "firmware_stub" / "generated"


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "parr_codegen", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def fake_checkout(root: Path, name: str = "parr-codegen") -> Path:
    (root / "firmware_stub").mkdir(parents=True)
    (root / "pyproject.toml").write_text(f'[project]\nname = "{name}"\n')
    return root


def test_this_repository_is_a_checkout_from_any_folder_in_it() -> None:
    assert is_checkout(REPO)
    assert find_checkout(REPO) == REPO
    assert find_checkout(REPO / "firmware_stub" / "generated") == REPO


def test_another_project_or_a_bare_folder_is_not(tmp_path: Path) -> None:
    assert find_checkout(tmp_path) is None
    other = fake_checkout(tmp_path / "other", name="not-parr")
    assert not is_checkout(other) and find_checkout(other / "firmware_stub") is None
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "firmware_stub").mkdir()
    (broken / "pyproject.toml").write_text("[project\n")
    assert not is_checkout(broken)


def test_generate_without_out_inside_a_checkout_writes_its_firmware_folder(tmp_path: Path) -> None:
    """From a sub-folder of a checkout (here firmware_stub/), the default is the checkout's own folder, not
    firmware_stub/firmware_stub/generated/; the bytes are the committed ones."""
    root = fake_checkout(tmp_path / "clone")
    r = cli("generate", cwd=root / "firmware_stub")
    assert r.returncode == 0, r.stderr
    assert "wrote generated/parr_kinematics.c" in r.stdout
    assert sorted(p.name for p in (root / "firmware_stub").iterdir()) == ["generated"]
    for p in GENERATED.iterdir():
        assert (root / CHECKOUT_OUT / p.name).read_bytes() == p.read_bytes(), p.name
    assert cli("check", cwd=root).returncode == 0


@pytest.fixture(scope="module")
def crlf_clone(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A clone of this repository's committed HEAD as Windows makes it: core.autocrlf=true."""
    git = shutil.which("git")
    if git is None or not (REPO / ".git").exists():
        pytest.fail("git and a git checkout are needed to test a core.autocrlf=true clone")
    clone = tmp_path_factory.mktemp("crlf") / "clone"
    subprocess.run([git, "clone", "-q", "-c", "core.autocrlf=true", str(REPO), str(clone)], check=True,
                   capture_output=True, timeout=120)
    return clone


def test_autocrlf_clone_keeps_inputs_and_generated_files_lf(crlf_clone: Path) -> None:
    assert b"\r\n" in (crlf_clone / "README.md").read_bytes()    # autocrlf is in effect for ordinary text
    for rel in ("parr_codegen/data/robot.toml", "parr_codegen/data/calibration.toml",
                "firmware_stub/generated/parr_kinematics.c", "firmware_stub/generated/parr_kinematics.h"):
        assert b"\r" not in (crlf_clone / rel).read_bytes(), f"{rel}: CRLF in a core.autocrlf=true clone"


def _check_clone(clone: Path) -> subprocess.CompletedProcess:
    data = clone / "parr_codegen" / "data"
    return cli("check", "--robot", str(data / "robot.toml"), "--calibration", str(data / "calibration.toml"),
               cwd=clone)


def test_check_in_an_autocrlf_clone_is_up_to_date(crlf_clone: Path) -> None:
    r = _check_clone(crlf_clone)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "firmware_stub/generated: 2 generated file(s) up to date" in r.stdout


def test_check_is_up_to_date_even_with_crlf_inputs(crlf_clone: Path, tmp_path: Path) -> None:
    """A copy that bypassed .gitattributes (a zip download, an editor): CRLF inputs hash like LF ones."""
    clone = tmp_path / "copy"
    shutil.copytree(crlf_clone, clone, ignore=shutil.ignore_patterns(".git"))
    for name in ("robot.toml", "calibration.toml"):
        path = clone / "parr_codegen" / "data" / name
        path.write_bytes(path.read_bytes().replace(b"\r\n", b"\n").replace(b"\n", b"\r\n"))
        assert path.read_bytes().count(b"\r\n") > 10
    r = _check_clone(clone)
    assert r.returncode == 0, r.stdout + r.stderr
