"""simulate --repeats, and what validate and calibrate make of a file of several runs (ISO 9283 repeatability)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from parr_codegen.calibration.measurements import read_measurements
from parr_codegen.cli import app
from parr_codegen.inputs.robot import load_robot

ROBOT = load_robot()
PROTOCOLS = ("paper", "bidirectional")


def run(*args: str | Path):
    return CliRunner().invoke(app, [str(a) for a in args])


def data_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if not line.startswith("#")]


@pytest.fixture(scope="module")
def three(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """--repeats 3 of each protocol, seed 0."""
    folder = tmp_path_factory.mktemp("runs")
    out = {}
    for protocol in PROTOCOLS:
        out[protocol] = folder / f"{protocol}.csv"
        result = run("simulate", "--protocol", protocol, "--repeats", "3", "-o", out[protocol])
        assert result.exit_code == 0, result.output
    return out


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_one_repeat_is_the_default_file_byte_for_byte(protocol: str) -> None:
    default = run("simulate", "--protocol", protocol, "--run", "1")
    once = run("simulate", "--protocol", protocol, "--run", "1", "--repeats", "1")
    assert default.exit_code == once.exit_code == 0
    assert once.stdout == default.stdout and "run" not in data_lines(default.stdout)[0].split(",")


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_three_repeats_are_three_runs_of_the_same_commands_with_fresh_noise(three: dict[str, Path],
                                                                             protocol: str) -> None:
    meas = read_measurements(three[protocol], ROBOT)
    assert meas.run_column and meas.run_names == ("0", "1", "2")
    runs = meas.run_ids()
    n = int((runs == 0).sum())
    assert runs.tolist() == [0] * n + [1] * n + [2] * n
    u = meas.stroke_mm.reshape(3, n, 2)
    assert np.array_equal(u[0], u[1]) and np.array_equal(u[0], u[2])
    assert meas.motion[:n] == meas.motion[n:2 * n] == meas.motion[2 * n:]
    alpha = meas.alpha_deg.reshape(3, n)
    assert not np.array_equal(alpha[0], alpha[1]) and not np.array_equal(alpha[1], alpha[2])
    # run k of the file is `simulate --run k`, the run column added after the motion
    for k in (0, 2):
        alone = data_lines(run("simulate", "--protocol", protocol, "--run", str(k)).stdout)
        mine = [line for line in data_lines(three[protocol].read_text(encoding="utf-8"))[1:]
                if line.split(",")[1] == str(k)]
        assert [",".join(c[:1] + c[2:]) for c in (line.split(",") for line in mine)] == alone[1:]
    first = three[protocol].read_text(encoding="utf-8").splitlines()[0]
    assert "--run 0 --repeats 3" in first and "3 runs in a run column" in first


def test_repeats_start_at_the_run_given(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    assert run("simulate", "--run", "4", "--repeats", "2", "--passes", "1", "-o", out).exit_code == 0
    assert read_measurements(out, ROBOT).run_names == ("4", "5")


@pytest.mark.parametrize("protocol, model", [("paper", "paper"), ("paper", "actuator"), ("bidirectional", "actuator")])
def test_calibrate_fits_every_run_together(three: dict[str, Path], tmp_path: Path, protocol: str, model: str) -> None:
    out = tmp_path / "cal.toml"
    # the bootstrap over the runs is what the paper-protocol cases exercise; on the bidirectional runs it would
    # add two minutes to a test of how the rows are pooled
    extra = ("--no-uncertainty",) if protocol == "bidirectional" else ()
    result = run("calibrate", three[protocol], "--model", model, "-o", out, *extra)
    assert result.exit_code == 0, result.output
    cal = tomllib.loads(out.read_text(encoding="utf-8"))
    meas = read_measurements(three[protocol], ROBOT)
    passes_per_run = int(np.unique(meas.pass_ids()[meas.run_ids() == 0]).size)
    if model == "actuator":
        assert [a["fit"]["n_passes"] for a in cal["actuator"]] == [3 * passes_per_run] * 2
    away = meas.away_from_neutral() & np.array([m != "MIX" for m in meas.motion])
    points = {p["motion"]: p["n_points"] for p in cal["polynomial"] if p["branch"] == "l1"}
    for motion in ("DO", "PL", "IN", "EV"):      # DO and PL pool both legs' errors: two points per row
        rows = int(sum(away[i] for i in meas.indices(motion)))
        assert points[motion] == rows * (2 if motion in ("DO", "PL") else 1) and rows > 0


@pytest.fixture(scope="module")
def calibration(three: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("cal") / "cal.toml"
    assert run("calibrate", three["paper"], "-o", out).exit_code == 0
    return out


def test_validate_prints_the_repeatability_of_several_runs(three: dict[str, Path], calibration: Path) -> None:
    result = run("validate", three["paper"], "--calibration", calibration)
    assert result.exit_code == 0, result.output
    text = result.stdout
    head = text.index("repeatability (ISO 9283) over 3 runs, 186 poses")
    section = text[head:].split("\n\n")[0]             # the table ends at the next blank line (coverage follows)
    table = section.splitlines()[3:]
    assert [line.split()[:2] for line in table] == [[m, q] for m in ("DO", "PL", "IN", "EV")
                                                   for q in ("l1", "l2", "alpha" if m in ("DO", "PL") else "beta")] \
        + [["all", "l1"], ["all", "l2"]]
    lines = three["paper"].read_text(encoding="utf-8").splitlines()
    for row in table:
        cells = row.split()
        rp_mean, rp_max, rp_line = float(cells[-3]), float(cells[-2]), int(cells[-1])
        assert 0 < rp_mean <= rp_max
        if cells[0] != "all":      # the worst pose's line is a row of that motion in the first run
            assert lines[rp_line - 1].startswith(f"{cells[0]},0,")
    # the legs' RP: 3 runs of noise 0.16 mm; E[RP] = (0.80 + 3 * 0.60) * sigma * sqrt(2 / 3) ~ 2.1 sigma = 0.34 mm
    # for many runs, less for 3 (l_bar and S_l of 3 points are small): between 1 and 2.2 sigma
    legs = [line.split() for line in table if line.split()[1] in ("l1", "l2")]
    assert all(0.16 <= float(c[-3]) <= 0.35 for c in legs), legs


def test_validate_of_one_run_says_nothing_about_repeatability(calibration: Path, tmp_path: Path) -> None:
    one = tmp_path / "one.csv"
    assert run("simulate", "--run", "1", "-o", one).exit_code == 0
    result = run("validate", one, "--calibration", calibration)
    assert result.exit_code == 0 and "repeatab" not in result.output.lower()


def test_runs_that_are_no_repetitions_are_refused_by_validate(three: dict[str, Path], calibration: Path,
                                                              tmp_path: Path) -> None:
    lines = three["paper"].read_text(encoding="utf-8").splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("DO,1,"))
    cells = lines[k].split(",")
    cells[4] = "2.000000"
    lines[k] = ",".join(cells)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n", encoding="utf-8")
    result = run("validate", bad, "--calibration", calibration)
    assert result.exit_code == 2
    assert f"{bad}:{k + 1}: field 'l1_stroke_mm'" in result.stderr and result.stdout == ""


def test_the_calibration_report_has_a_repeatability_section_only_for_several_runs(three: dict[str, Path],
                                                                                  tmp_path: Path) -> None:
    many, one = tmp_path / "many", tmp_path / "one"
    assert run("calibrate", three["paper"], "-o", tmp_path / "a.toml", "--report", many).exit_code == 0
    html = (many / "index.html").read_text(encoding="utf-8")
    assert 'id="repeatability-summary"' in html and "over 3 runs (0, 1, 2), 186 poses" in html
    assert html.count('<tr data-motion="') >= 14
    single = tmp_path / "single.csv"
    assert run("simulate", "-o", single).exit_code == 0
    assert run("calibrate", single, "-o", tmp_path / "b.toml", "--report", one).exit_code == 0
    text = (one / "index.html").read_text(encoding="utf-8")
    assert 'id="repeatability-summary"' not in text and 'id="summary-repeatability"' not in text
    assert 'id="summary-repeatability-missing"' in text        # the summary says why there is none
