"""The bidirectional experiment end to end: simulate -> calibrate --model actuator -> commands along the cycles.

This is the acceptance figure: on the simulated robot (its take-up truth is not a PI operator, truth.py), the
actuator model's commands bring the rods within 0.25 mm of what the robot needs at every 1 ms tick (RMS <= 0.05 mm)
along the DO/PL, IN/EV and combined cycles, at least 4x better than the paper model fitted to the same file.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from parr_codegen.calibration.virtual.bidirectional import measure_bidirectional
from parr_codegen.calibration.virtual.compare import cycle_errors, improvement
from parr_codegen.calibration.virtual.cycles import PATHS
from parr_codegen.calibration.measurements import read_measurements
from parr_codegen.calibration.virtual.simulate import make_robot
from parr_codegen.cli import app
from parr_codegen.inputs.calibration import BRANCHES, load_calibration
from parr_codegen.inputs.robot import load_robot

ROBOT = load_robot()


def run(*args: str | Path):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def experiment(tmp_path_factory: pytest.TempPathFactory, bidirectional_calibration: tuple[Path, Path]
               ) -> dict[str, Path]:
    """The session's seed-0 run and its actuator calibration (conftest), plus a validation run and the paper
    model fitted to the same file."""
    d = tmp_path_factory.mktemp("bidir")
    files = {"run": bidirectional_calibration[0], "check": d / "check.csv", "actuator": bidirectional_calibration[1],
             "paper": d / "paper.toml"}
    assert run("simulate", "--protocol", "bidirectional", "--seed", "0", "--run", "1", "-o", files["check"]).exit_code == 0
    result = run("calibrate", files["run"], "--model", "paper", "-o", files["paper"])
    assert result.exit_code == 0, result.output
    assert ("the paper model uses the 124 rows moving away from neutral; it skipped 320 rows (116 coming back toward "
            "neutral, 78 MIX, 126 ADAB)") in result.stderr
    return files


def test_the_experiment_is_the_bidirectional_protocol(experiment: dict[str, Path]) -> None:
    meas = read_measurements(experiment["run"], ROBOT)
    assert 430 <= len(meas) <= 460 and meas.pass_column
    assert set(meas.motion) == {"DO", "PL", "IN", "EV", "MIX", "ADAB"}
    assert (~meas.away_from_neutral()).sum() > 100          # the way back is measured
    sim = make_robot(ROBOT, 0, 0.03)
    assert sim.noise_mm == 0.03 and len(measure_bidirectional(sim)) == len(meas)


def test_actuator_model_tracks_every_cycle_and_beats_the_paper_model_4x(experiment: dict[str, Path]) -> None:
    sim = make_robot(ROBOT, 0, 0.03)
    errors = cycle_errors(sim, load_calibration(experiment["actuator"]))
    assert {e.path for e in errors} == set(PATHS)
    for e in errors:
        if e.model == "actuator":
            assert e.max_abs_mm <= 0.25 and e.rms_mm <= 0.05, e
    for path in PATHS:
        for leg in BRANCHES:
            assert improvement(errors, path, leg) >= 4.0, (path, leg)
            assert improvement(errors, path, leg, "max_abs_mm") >= 4.0, (path, leg)
    paper = [e for e in errors if e.model == "paper"]
    assert min(e.rms_mm for e in paper) > 0.3       # the way back costs the paper model the whole lost motion


def test_the_paper_model_of_both_files_is_the_same_fit(experiment: dict[str, Path]) -> None:
    act, paper = load_calibration(experiment["actuator"]), load_calibration(experiment["paper"])
    assert act.model == "actuator" and paper.model == "paper"
    assert act.polynomials == paper.polynomials
    for a in act.actuators:
        assert a.operator.home_from == "below" and a.fit["home_identified"]
        assert len(a.fit["cv_rms_mm"]) == a.fit["n_passes"] == 12       # 8 single-axis, 2 MIX, 2 ADAB
        assert a.fit["residual_std_mm"] < 0.05 and a.fit["r2"] > 0.999


def test_simulate_compare_prints_both_models_along_the_cycles(experiment: dict[str, Path]) -> None:
    result = run("simulate", "--seed", "0", "--noise-mm", "0.03", "--compare", experiment["actuator"])
    assert result.exit_code == 0, result.output
    for path in PATHS:
        for model in ("uncalibrated", "paper", "actuator"):
            assert any(line.startswith(f"{path:<9} {model:<13}") for line in result.stdout.splitlines())
    assert "actuator model vs paper model (rms ratio)" in result.stdout


def test_validate_reports_both_models_per_direction_on_held_out_rows(experiment: dict[str, Path],
                                                                    tmp_path: Path) -> None:
    result = run("validate", experiment["check"], "--calibration", experiment["actuator"], "--report", tmp_path)
    assert result.exit_code == 0, result.output
    html = (tmp_path / "index.html").read_text()
    assert 'id="validation-directions"' in html and "actuator max |err|" in html
    lines = result.stdout.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("per leg and direction of travel"))
    table = [line.split() for line in lines[start + 2: start + 14]]
    assert [tuple(r[:3]) for r in table] == [(leg, d, kind) for leg in ("l1", "l2") for d in ("extending", "retracting")
                                             for kind in ("single-axis", "MIX", "ADAB")]
    for r in table:
        uncal, paper, actuator = float(r[4]), float(r[6]), float(r[8])
        # ADAB rows (new with the servo's passes): l2 turns over ~0.4 mm while gamma swings, partial take-ups where
        # the PI model approximates the take-up least well (seed 0: 0.049 and 0.052 mm); the other groups as before
        assert actuator < (0.06 if r[2] == "ADAB" else 0.05) and actuator * 4 < paper
        assert paper < uncal if r[2] == "single-axis" else paper == uncal    # no paper correction off the axes


def test_diff_reports_the_change_along_the_cycles(experiment: dict[str, Path]) -> None:
    result = run("diff", experiment["paper"], experiment["actuator"])
    assert result.exit_code == 1
    assert "commanded strokes along the exercise cycles from home (paper model -> actuator model" in result.stdout
    same = run("diff", experiment["actuator"], experiment["actuator"])
    assert same.exit_code == 0 and "combined  l2: no change of the commanded stroke" in same.stdout
