"""The recalibration path from the command line: --version, `calibrate --model auto`, the paper model's warnings
labelled in an actuator calibration, broken passes refused before fitting, and `validate`'s summary by default."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from parr_codegen import __version__
from parr_codegen.cli import app
from parr_codegen.inputs.calibration import load_calibration


def run(*args: str | Path):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def bidir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("bidir") / "run.csv"
    assert run("simulate", "--protocol", "bidirectional", "--seed", "0", "-o", path).exit_code == 0
    return path


def test_version_prints_the_package_version_and_exits_0() -> None:
    result = run("--version")
    assert result.exit_code == 0 and result.stdout == f"parr-codegen {__version__}\n"


def test_auto_fits_the_actuator_model_on_bidirectional_data_and_says_so(bidir: Path, tmp_path: Path) -> None:
    out = tmp_path / "cal.toml"
    result = run("calibrate", bidir, "--model", "auto", "--no-uncertainty", "-o", out)   # the bands: elsewhere
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith("model: actuator (--model auto: 320 of 444 rows come back toward neutral")
    assert load_calibration(out).model == "actuator"
    steps = [w for w in result.stderr.splitlines() if "pieces of" in w]
    assert steps and all(w.startswith("warning: paper model: ") for w in steps)


def test_auto_keeps_the_paper_model_on_one_way_data(tmp_path: Path) -> None:
    csv, out = tmp_path / "paper.csv", tmp_path / "cal.toml"
    assert run("simulate", "--seed", "0", "-o", csv).exit_code == 0
    result = run("calibrate", csv, "--model", "auto", "-o", out)
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith("model: paper (--model auto: no pass column")
    assert "warning: paper model:" not in result.stderr        # a paper calibration has only that model
    assert load_calibration(out).model == "paper"


def test_a_row_counter_in_pass_is_refused_before_fitting(bidir: Path, tmp_path: Path) -> None:
    lines = bidir.read_text().splitlines()
    data = [k for k, line in enumerate(lines) if line and not line.startswith("#")][1:]
    for n, k in enumerate(data):
        cells = lines[k].split(",")
        lines[k] = ",".join([cells[0], str(n)] + cells[2:])
    broken, out = tmp_path / "counter.csv", tmp_path / "cal.toml"
    broken.write_text("\n".join(lines) + "\n")
    for command in (("calibrate", broken, "--fallback", "loocv", "-o", out), ("validate", broken)):
        result = run(*command)
        assert result.exit_code == 2
        assert f"{broken}:{data[0] + 1}: field 'pass': pass '0' has 1 row" in result.stderr
        assert "criterion (12)" not in result.output
    assert not out.exists()


def test_validate_prints_the_summaries_and_the_rows_on_request(bidirectional_calibration: tuple[Path, Path]) -> None:
    bidir, cal = bidirectional_calibration      # the same simulate run, calibrated once per session
    short, full = run("validate", bidir, "--calibration", cal), run("validate", bidir, "--calibration", cal, "--rows")
    assert short.exit_code == 0 and full.exit_code == 0
    # the summaries only: 41 lines on seed 0 (the ADAB rows' four groups and the servo's table added 9), --rows 500+
    assert len(short.stdout.splitlines()) < 50 < 400 < len(full.stdout.splitlines())
    for text in (short.stdout, full.stdout):
        assert "actuator mean|err|" in text and "all    l2" in text
    assert "--rows prints each" in short.stdout and "err_yes (mm)" in full.stdout
    assert "err_yes (mm)" not in short.stdout
