"""Shared fixtures: the bundled inputs, the lowered design, generated files and a host build of them."""

from __future__ import annotations

import csv
import os
import re
import shutil
import subprocess
import tomllib
from collections.abc import Callable
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from typer.testing import Result
from tools import require_tools
from typer.testing import CliRunner

from parr_codegen import api
from parr_codegen.cli import app
from parr_codegen.codegen.generate import design, generate
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import load_robot
from parr_codegen.target.dispatch import write_dispatch

REPO = Path(__file__).resolve().parent.parent
HOST_CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wconversion", "-Wsign-conversion", "-Werror", "-pedantic", "-O2"]


def paper_data(name: str) -> Path:
    """One of the paper's tables as the package ships it (parr_codegen/data/paper/), read through the import system."""
    path = Path(str(resources.files("parr_codegen").joinpath("data", "paper", name)))
    assert path.is_file(), f"missing {path}: the package must carry the paper's tables"
    return path


def paper_rows(name: str) -> list[dict[str, str]]:
    """The rows of a bundled paper table (lines starting with # are its citation and notes)."""
    lines = [line for line in paper_data(name).read_text(encoding="utf-8").splitlines()
             if line and not line.startswith("#")]
    return list(csv.DictReader(lines))


def paper_array(name: str) -> np.ndarray:
    """A numeric paper table as a 2-D array, columns in file order."""
    rows = paper_rows(name)
    return np.array([[float(v) for v in r.values()] for r in rows])


@pytest.fixture
def require() -> Callable[..., dict[str, str]]:
    """tools.require_tools: the tools' paths; a missing one skips the test on a user's machine, fails it in CI."""
    return require_tools


@pytest.fixture(scope="session")
def robot():
    return load_robot()


@pytest.fixture(scope="session")
def cal():
    return load_calibration()


@pytest.fixture(scope="session")
def lowered(robot, cal):
    return design(robot, cal)


@pytest.fixture(scope="session")
def generated_dir(tmp_path_factory, robot, cal, lowered) -> Path:
    out = tmp_path_factory.mktemp("generated")
    for name, text in generate(robot, cal, lowered=lowered).items():
        (out / name).write_text(text)
    return out


def header_macro(folder: Path, name: str) -> int:
    """The integer value of a macro of the generated header in that folder (`#define NAME 29` or `INT32_C(-5)`)."""
    m = re.search(rf"#define {name} (?:INT32_C\()?(-?\d+)", (folder / "parr_kinematics.h").read_text())
    assert m, f"{name} not defined"
    return int(m.group(1))


def variant_file(tmp_path: Path, source: Path, old: str, new: str) -> Path:
    """A copy of an input file with one edit, named like the original (messages name the file)."""
    text = source.read_text()
    assert old in text, f"{old!r} not in {source.name}"
    path = tmp_path / source.name
    path.write_text(text.replace(old, new, 1))
    return path


#: what the runner presets len[] to, so a test sees that an out-of-range call leaves it untouched
PRIOR = (0x5A5A5A5A, -0x5A5A5A5A)


def snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    """Every file under folder with its bytes and mtime: proof that nothing was written or touched."""
    return {str(p.relative_to(folder)): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


def cli(*args: str | Path) -> Result:
    """One parr-codegen command line, in-process: its exit code, stdout and stderr."""
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="session")
def bidirectional_calibration(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(run.csv, cal.toml): `simulate --protocol bidirectional --seed 0` and the actuator-model calibration that
    `calibrate --model actuator` writes from it, by the real commands (about 8 s, once per session)."""
    folder = tmp_path_factory.mktemp("bidirectional")
    csv_path, cal_path = folder / "run.csv", folder / "cal.toml"
    result = cli("simulate", "--protocol", "bidirectional", "--seed", "0", "-o", csv_path)
    assert result.exit_code == 0, result.output
    result = cli("calibrate", csv_path, "--model", "actuator", "-o", cal_path)
    assert result.exit_code == 0, result.output
    return csv_path, cal_path


def edit_actuator_array(source: Path, folder: Path, table: int, key: str,
                        edit: Callable[[list[float]], tuple[list[float], int]]) -> tuple[Path, int, str]:
    """A copy of a calibration with one array of its table-th [[actuator]] (1-based) edited by hand.

    edit(values) returns the new values and the index of the element that should be refused; the result is the
    copy (named like the source), the line of the key and the element's key as errors name it (1-based)."""
    lines = source.read_text(encoding="utf-8").splitlines(keepends=True)
    heads = [i for i, line in enumerate(lines) if line.startswith("[[actuator]]")]
    at = next(i for i in range(heads[table - 1], len(lines)) if lines[i].startswith(f"{key} = "))
    values, culprit = edit(tomllib.loads(lines[at])[key])
    lines[at] = f"{key} = [{', '.join(repr(float(v)) for v in values)}]\n"
    path = folder / source.name
    path.write_text("".join(lines), encoding="utf-8")
    return path, at + 1, f"actuator[{table}].{key}[{culprit + 1}]"


#: four hand-damaged actuator calibrations (unit slips a user made): (1-based [[actuator]], key, edit), edit as
#: edit_actuator_array takes it; l1's first play has a weight in what `calibrate` fits to the seed-0 run
DAMAGES: dict[str, tuple[int, str, Callable[[list[float]], tuple[list[float], int]]]] = {
    "widths in micrometres": (1, "play_widths_mm", lambda w: ([x * 1000 for x in w], 0)),
    "one width of 500 mm": (1, "play_widths_mm", lambda w: (w[:-1] + [500.0], len(w) - 1)),
    "one width of 1e9 mm": (2, "play_widths_mm", lambda w: (w[:-1] + [1e9], len(w) - 1)),
    "one weight of 1e12": (1, "play_weights", lambda w: (w[:1] + [1e12] + w[2:], 1)),
}


class HostBuild:
    """The generated C compiled for the host with the test driver; call() runs a batch of API calls."""

    def __init__(self, exe: Path):
        self.exe = exe

    def run(self, fn: str, args: list[np.ndarray], prior: tuple[int, int] = PRIOR,
            env: dict[str, str] | None = None) -> subprocess.CompletedProcess[bytes]:
        """The runner on one batch, as it ended (exit status, stdout, stderr unchecked); env adds to os.environ."""
        n, k = len(args[0]), api.MAX_ANGLES
        rec = np.zeros((n, 1 + k + 2), dtype="<i4")   # {function number, angles, prior len} (host_runner.c)
        rec[:, 0] = api.function_id(fn)
        for i, a in enumerate(args):
            rec[:, 1 + i] = a
        rec[:, 1 + k], rec[:, 2 + k] = prior
        return subprocess.run([str(self.exe)], input=rec.tobytes(), capture_output=True, timeout=300,
                              env=None if env is None else {**os.environ, **env})

    @staticmethod
    def results(proc: subprocess.CompletedProcess[bytes], n: int) -> tuple[np.ndarray, np.ndarray]:
        """(status, len) of the n calls of a batch the runner finished."""
        assert len(proc.stdout) == 12 * n, f"{len(proc.stdout) // 12} results for {n} calls"
        out = np.frombuffer(proc.stdout, dtype="<i4").reshape(n, 3).astype(np.int64)
        return out[:, 0], out[:, 1:]

    def call(self, fn: str, args: list[np.ndarray], prior: tuple[int, int] = PRIOR
             ) -> tuple[np.ndarray, np.ndarray]:
        proc = self.run(fn, args, prior)
        proc.check_returncode()
        return self.results(proc, len(args[0]))


def build_host(src_dir: Path, out_dir: Path, extra_flags: list[str] | None = None,
               libs: list[str] | None = None) -> HostBuild:
    cc = shutil.which("gcc") or shutil.which("cc")
    assert cc, "a host C compiler (gcc) is needed"
    exe = out_dir / "host_runner"
    write_dispatch(out_dir)
    cmd = [cc, *HOST_CFLAGS, *(extra_flags or []), f"-I{src_dir}", f"-I{out_dir}", str(src_dir / "parr_kinematics.c"),
           str(REPO / "tests" / "c" / "host_runner.c"), "-o", str(exe), *(libs or [])]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return HostBuild(exe)


@pytest.fixture(scope="session")
def host(generated_dir, tmp_path_factory) -> HostBuild:
    return build_host(generated_dir, tmp_path_factory.mktemp("host"))
