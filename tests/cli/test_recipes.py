"""The documented recalibration recipes, run as written: they never write into firmware_stub/generated/ (nor any
other committed file) until `validate` and `check` have passed in a scratch folder.

The commands come from the documents' code blocks, so a change to a recipe is a change to this test. Each test
runs its recipe once (about a minute in all): the CLI in subprocesses, as a user types it.
"""

from __future__ import annotations

import os
import re
import shutil
import stat
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from tests.conftest import cli

REPO = Path(__file__).resolve().parents[2]
#: (document, the heading whose first ```sh block is the recipe)
RECIPES = [("README.md", "## Recalibration"), ("docs/calibration.md", "### The recalibration recipe")]


def recipe(document: str, heading: str) -> list[str]:
    """The commands of the first ```sh block after the heading: comments dropped, one command per line."""
    text = (REPO / document).read_text(encoding="utf-8")
    after = text[text.index(heading + "\n"):]
    block = re.search(r"```sh\n(.*?)```", after, re.S)
    assert block, f"{document}: no ```sh block after {heading!r}"
    commands = [re.sub(r"\s+#\s.*$", "", line).strip() for line in block.group(1).splitlines()]
    return [c for c in commands if c and not c.startswith("#")]


def committed_state() -> tuple[str, dict[str, tuple[bytes, int]]]:
    """`git status --porcelain` and the bytes and mtime of every file in the folders a recipe might write."""
    status = subprocess.run(["git", "status", "--porcelain"], cwd=REPO, check=True, capture_output=True,
                            text=True).stdout
    files = {str(p): (p.read_bytes(), p.stat().st_mtime_ns)
             for folder in ("firmware_stub/generated", "parr_codegen/data") for p in sorted((REPO / folder).rglob("*"))
             if p.is_file()}
    return status, files


def cli_on_path(tmp_path: Path) -> dict[str, str]:
    """An environment whose `parr-codegen` is this checkout's package under the running interpreter."""
    bindir = tmp_path / "bin"
    bindir.mkdir()
    shim = bindir / "parr-codegen"
    shim.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m parr_codegen "$@"\n')
    shim.chmod(shim.stat().st_mode | stat.S_IXUSR)
    return {**os.environ, "PATH": f"{bindir}{os.pathsep}{os.environ['PATH']}", "PYTHONPATH": str(REPO)}


def run_recipe(commands: list[str], cwd: Path, env: dict[str, str]) -> None:
    """Each command in one shell, in order, as typed; `mkdir -p X && cd X` moves on; `diff` may exit 1 (changed)."""
    for command in commands:
        cd = re.fullmatch(r"mkdir -p (\S+) && cd (\S+)", command)
        if cd:
            cwd = cwd / cd.group(2)
            cwd.mkdir(parents=True, exist_ok=True)
            continue
        r = subprocess.run(command, shell=True, cwd=cwd, env=env, capture_output=True, text=True, check=False)
        allowed = (0, 1) if command.startswith("parr-codegen diff") else (0,)
        assert r.returncode in allowed, f"{command}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"


@pytest.mark.parametrize("document, heading", RECIPES)
def test_the_documented_recipe_runs_from_a_scratch_folder_and_touches_nothing_committed(
        document: str, heading: str, tmp_path: Path) -> None:
    commands = recipe(document, heading)
    assert any(c.startswith("parr-codegen validate") for c in commands)
    assert all("--out" in c for c in commands if c.startswith(("parr-codegen generate", "parr-codegen check")))
    scratch = REPO / "build" / f"test-recipe-{tmp_path.name}"   # inside the checkout: a missing --out would hit it
    before = committed_state()
    try:
        run_recipe(commands, scratch, cli_on_path(tmp_path))
        assert sorted((next(scratch.rglob("generated"))).iterdir())
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    assert committed_state() == before


def test_make_regenerate_writes_out_only_after_validate_and_check_in_the_scratch_folder() -> None:
    """The order of a real recalibration (make -n prints the commands without running them)."""
    r = subprocess.run(["make", "-n", "regenerate", "MEAS=lab/run.csv", "VALID=lab/check.csv",
                        "CAL=parr_codegen/data/calibration.toml", "OUT=firmware_stub/generated"],
                       cwd=REPO, check=True, capture_output=True, text=True)
    lines = r.stdout.splitlines()
    first_write = min(k for k, line in enumerate(lines) if "firmware_stub/generated" in line
                      or line.startswith("cp "))
    done = [k for k, line in enumerate(lines) if re.search(r"parr_codegen (validate|check) .*candidate", line)]
    assert len(done) == 2 and max(done) < first_write
    assert "--model auto" in r.stdout


def test_make_regenerate_model_actuator_uses_bidirectional_data_and_touches_nothing_committed(tmp_path: Path,
                                                                                          require) -> None:
    require("make")
    regen = tmp_path / "regenerate"
    before = committed_state()
    r = subprocess.run(["make", "regenerate", "MODEL=actuator", f"PYTHON={sys.executable}", f"REGEN={regen}"],
                       cwd=REPO, check=False, capture_output=True, text=True, env={**os.environ,
                                                                                    "PYTHONPATH": str(REPO)})
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert committed_state() == before
    assert "--protocol bidirectional" in r.stdout and "model: actuator (--model actuator)" in r.stdout
    assert "motion,pass," in (regen / "measurements.csv").read_text()      # the bidirectional protocol's header
    assert tomllib.loads((regen / "calibration.toml").read_text())["model"] == "actuator"
    assert "2 generated file(s) up to date" in r.stdout


def test_make_regenerate_installs_only_a_significant_change(tmp_path: Path, require) -> None:
    """The recipe's gate is diff's verdict: a shipped calibration of another robot (seed 1) is replaced, being a
    significant change; the same experiment again then keeps CAL and OUT as they are."""
    require("make")
    regen = tmp_path / "regenerate"
    cal = regen / "calibration.toml"
    regen.mkdir()
    assert cli("simulate", "--seed", "1", "-o", tmp_path / "other.csv").exit_code == 0
    assert cli("calibrate", tmp_path / "other.csv", "-o", cal).exit_code == 0
    shipped = cal.read_bytes()

    def regenerate() -> subprocess.CompletedProcess[str]:
        r = subprocess.run(["make", "regenerate", "MODEL=paper", f"PYTHON={sys.executable}", f"REGEN={regen}"],
                           cwd=REPO, check=False, capture_output=True, text=True,
                           env={**os.environ, "PYTHONPATH": str(REPO)})
        assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
        return r

    other = regenerate()
    assert "verdict: SIGNIFICANT change" in other.stdout and "up to date" in other.stdout
    installed = cal.read_bytes()
    assert installed != shipped
    again = regenerate()
    assert "verdict: no significant change" in again.stdout and "stay as they are" in again.stdout
    assert cal.read_bytes() == installed
