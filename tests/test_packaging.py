"""The package as a stranger gets it: a wheel built from the source, installed (not editable) into a fresh venv,
run from a folder that has nothing to do with the repository.

The venv gets the wheel and nothing else (pip --no-deps --no-index); its runtime dependencies come from the
environment running the tests, through a .pth file, so the test downloads nothing. That environment has the
[target] extra installed (the tests need it), so to see `bench` without it, a switch in the venv hides the extra's
packages exactly as an absent package looks: ModuleNotFoundError on import.
"""

from __future__ import annotations

import os
import re
import shutil
import site
import subprocess
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path

import pytest
from tools import require_tools

from parr_codegen.target.extra import MODULES

REPO = Path(__file__).resolve().parent.parent
COMMITTED = REPO / "firmware_stub" / "generated"
HIDE_SWITCH = "PARR_TEST_HIDE_TARGET_EXTRA"
HIDER = f'''"""Test-only: with {HIDE_SWITCH}=1 the [target] extra's packages look uninstalled."""
import importlib.abc
import os
import sys

HIDDEN = {sorted(MODULES)!r}


class _HideTargetExtra(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in HIDDEN:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
        return None


if os.environ.get("{HIDE_SWITCH}") == "1":
    sys.meta_path.insert(0, _HideTargetExtra())
'''
#: what the source tree holds that is not source (build artefacts, caches, other checkouts' state)
NOT_SOURCE = shutil.ignore_patterns(".git", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache", ".venv")


@dataclass(frozen=True)
class Installed:
    wheel: Path
    venv: Path
    work: Path                  # an unrelated folder to run the tool from

    @property
    def tool(self) -> Path:
        return self.venv / "bin" / "parr-codegen"

    def run(self, *args: str, hide_extra: bool = False, timeout: float = 300) -> subprocess.CompletedProcess:
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", HIDE_SWITCH)}
        if hide_extra:
            env[HIDE_SWITCH] = "1"
        return subprocess.run([str(self.tool), *args], cwd=self.work, env=env, capture_output=True, text=True,
                              timeout=timeout)


def _site_dirs() -> list[str]:
    """The test environment's package folders (where numpy, sympy, typer ... live), none inside the repository."""
    dirs = [*site.getsitepackages(), site.getusersitepackages(), *sys.path]
    keep = []
    for d in dirs:
        p = Path(d)
        if ("site-packages" in p.parts or "dist-packages" in p.parts) and p.is_dir() \
                and REPO not in (p.resolve(), *p.resolve().parents) and str(p) not in keep:
            keep.append(str(p))
    return keep


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    tmp = tmp_path_factory.mktemp("packaging")
    src = tmp / "src"
    shutil.copytree(REPO, src, ignore=NOT_SOURCE)    # a clean tree: setuptools would pack a stale build/ into it
    dist = tmp / "dist"
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(src)],
                           capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    (wheel,) = dist.glob("parr_codegen-*.whl")
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, capture_output=True, timeout=300)
    py = venv / "bin" / "python"
    install = subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)],
                             capture_output=True, text=True, timeout=300)
    assert install.returncode == 0, install.stdout + install.stderr
    purelib = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                                  check=True, capture_output=True, text=True).stdout.strip())
    (purelib / "zz_parr_test_dependencies.pth").write_text("".join(f"{d}\n" for d in _site_dirs()))
    (purelib / "_parr_hide_target_extra.py").write_text(HIDER)
    (purelib / "_parr_hide_target_extra.pth").write_text("import _parr_hide_target_extra\n")
    work = tmp / "elsewhere"
    work.mkdir()
    return Installed(wheel, venv, work)


def test_the_wheel_carries_templates_data_and_the_firmware_stub(installed: Installed) -> None:
    names = set(zipfile.ZipFile(installed.wheel).namelist())
    for template in (REPO / "templates").rglob("*.j2"):
        assert f"parr_codegen/templates/{template.relative_to(REPO / 'templates').as_posix()}" in names
    for data in ("robot.toml", "calibration.toml", "paper/table8_do_validation.csv", "paper/fit_statistics.csv",
                 "paper/error_polynomials.csv"):
        assert f"parr_codegen/data/{data}" in names
    assert "parr_codegen/firmware_stub/sections.ld" in names and "parr_codegen/firmware_stub/startup.c" in names
    assert not any(n.startswith("parr_codegen/firmware_stub/generated/") for n in names)


def test_the_target_stack_is_an_optional_extra(installed: Installed) -> None:
    meta = zipfile.ZipFile(installed.wheel).read(
        next(n for n in zipfile.ZipFile(installed.wheel).namelist() if n.endswith(".dist-info/METADATA"))).decode()
    requires = [line.split(":", 1)[1].strip() for line in meta.splitlines() if line.startswith("Requires-Dist:")]
    for dist in MODULES.values():
        (entry,) = [r for r in requires if re.match(rf"{dist}\b", r, re.IGNORECASE)]
        assert 'extra == "target"' in entry, entry
    assert "Provides-Extra: target" in meta


def test_the_installed_tool_runs_from_an_unrelated_folder(installed: Installed) -> None:
    where = installed.run("--help")
    assert where.returncode == 0 and "generate" in where.stdout and "bench" in where.stdout, where.stderr
    imported = subprocess.run([str(installed.venv / "bin" / "python"), "-c", "import parr_codegen; print(parr_codegen.__file__)"],
                              cwd=installed.work, capture_output=True, text=True, check=True).stdout
    assert Path(imported.strip()).is_relative_to(installed.venv), imported   # the wheel, not the source tree

    r = installed.run("generate", "--out", "g")
    assert r.returncode == 0, r.stderr
    assert {p.name: p.read_bytes() for p in (installed.work / "g").iterdir()} == \
        {p.name: p.read_bytes() for p in COMMITTED.iterdir()}

    for args in (("simulate", "--seed", "0", "-o", "run.csv"),
                 ("calibrate", "run.csv", "-o", "cal.toml", "--report", "report"),
                 ("validate", "run.csv", "--calibration", "cal.toml", "--report", "vreport")):
        r = installed.run(*args)
        assert r.returncode == 0, f"{args}: {r.stdout}{r.stderr}"
    assert (installed.work / "report" / "index.html").is_file()
    assert (installed.work / "vreport" / "index.html").is_file()

    r = installed.run("check", "--out", "g")
    assert r.returncode == 0 and "up to date" in r.stdout, r.stdout + r.stderr

    r = installed.run("generate")   # no --out outside a checkout: refused, nothing created
    assert r.returncode == 2 and "--out" in r.stderr and "Traceback" not in r.stderr
    assert not (installed.work / "firmware_stub").exists()


def test_bench_without_the_target_extra_exits_2_naming_it(installed: Installed) -> None:
    assert installed.run("--help", hide_extra=True).returncode == 0
    r = installed.run("bench", "--points", "1", "--out", "b.md", hide_extra=True)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    assert "parr-codegen[target]" in r.stderr and all(d in r.stderr for d in MODULES.values()), r.stderr
    assert not (installed.work / "b.md").exists()


def test_bench_of_the_installed_tool_needs_no_checkout(installed: Installed) -> None:
    """With the extra and the ARM toolchain, the wheel's own copy of the firmware stub's linker sections serves."""
    require_tools("arm-none-eabi-gcc")
    r = installed.run("bench", "--points", "2", "--no-passes", "--out", "b.md")   # the pass table: test_cm3_bench
    assert r.returncode == 0, r.stdout + r.stderr
    text = (installed.work / "b.md").read_text()
    assert "parr_ik_dopl" in text and "## What each lowering pass buys" not in text
