"""`simulate --protocol`, `calibrate --model` and their refusals from the command line."""

from __future__ import annotations

import hashlib
import tomllib
from pathlib import Path

import pytest
from typer.testing import CliRunner

from parr_codegen.cli import app
from parr_codegen.inputs.calibration import load_calibration

#: sha256 of `simulate --seed 0` before the bidirectional protocol existed: the paper protocol is unchanged
PAPER_SEED0_SHA256 = "301599638a26e641a9b2525bce1588e09bc4890f50608906a297ff100a01abc5"


def run(*args: str | Path):
    return CliRunner().invoke(app, [str(a) for a in args])


def test_the_paper_protocol_is_the_default_and_byte_identical_to_before() -> None:
    default, explicit = run("simulate", "--seed", "0"), run("simulate", "--seed", "0", "--protocol", "paper")
    assert default.exit_code == 0 and default.stdout == explicit.stdout
    assert hashlib.sha256(default.stdout.encode()).hexdigest() == PAPER_SEED0_SHA256


def test_the_bidirectional_protocol_is_deterministic_and_has_a_pass_column() -> None:
    a, b = (run("simulate", "--protocol", "bidirectional", "--seed", "3") for _ in range(2))
    assert a.exit_code == 0 and a.stdout == b.stdout
    lines = [line for line in a.stdout.splitlines() if not line.startswith("#")]
    assert lines[0] == "motion,pass,alpha_deg,beta_deg,gamma_deg,servo_deg,l1_stroke_mm,l2_stroke_mm"
    assert "noise 0.03 mm" in a.stdout and "lost motion" in a.stdout
    assert "# servo (homed from below): gain" in a.stdout and "gamma measured with noise 0.005 deg" in a.stdout


@pytest.mark.parametrize("args, field", [
    (("simulate", "--protocol", "both"), "--protocol"),
    (("calibrate", "x.csv", "--model", "pi"), "--model"),
])
def test_unknown_choices_are_exit_2(args: tuple[str, ...], field: str, tmp_path: Path) -> None:
    result = run(*args)
    assert result.exit_code == 2 and field in result.stderr


def test_actuator_model_on_a_paper_file_infers_the_passes(tmp_path: Path) -> None:
    csv, out, rep = tmp_path / "paper.csv", tmp_path / "cal.toml", tmp_path / "rep"
    assert run("simulate", "--seed", "0", "-o", csv).exit_code == 0
    result = run("calibrate", csv, "--model", "actuator", "-o", out, "--report", rep)
    assert result.exit_code == 0, result.output
    assert "data cannot tell the home state" in result.stderr       # every first step crosses the whole slack
    cal = load_calibration(out)
    assert cal.model == "actuator" and cal.actuators[0].fit["n_passes"] == 12
    for name in ("actuator_l1_error.png", "actuator_l2_loop.png", "actuator_l2_residuals.png"):
        assert (rep / name).is_file()
    assert 'id="actuators"' in (rep / "index.html").read_text()
    again = tmp_path / "again.toml"
    assert run("calibrate", csv, "--model", "actuator", "-o", again).exit_code == 0
    assert again.read_bytes() == out.read_bytes()                   # deterministic, byte for byte
    validated, paper = run("validate", csv, "--calibration", out), run("validate", csv)
    assert validated.exit_code == 0 and paper.exit_code == 0
    assert "the paper model (this calibration's polynomials) on the single-axis rows" in validated.stdout
    assert "paper model (this" not in paper.stdout                   # a paper calibration has only that model
    text = out.read_text()
    doc = tomllib.loads(text)
    fits = [p["fit"] for p in doc["polynomial"]] + [a["fit"] for a in doc["actuator"]]
    rows = sum(len(f["candidates"]) for f in fits)
    assert rows > 40 and all("cv_rms_mm" in a["fit"] and "r2" in a["fit"] for a in doc["actuator"])
    bands = len(doc["uncertainty"]["band"])
    assert sum(line.startswith("    { ") for line in text.splitlines()) == rows + bands   # one line per candidate, band
    assert "coefficients = [" in text and "coefficients = [\n" not in text          # arrays on one line
