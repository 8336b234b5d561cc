"""The calibration commands from the command line: simulate -> calibrate -> validate, determinism, bad input."""

from __future__ import annotations

import hashlib
import tomllib
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from parr_codegen.calibration.fitting.calibrate import EXTEND_TO_NEUTRAL_DEG, fit_domain
from parr_codegen.cli import app
from parr_codegen.inputs.calibration import load_calibration

HEADER = "motion,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm"


def run(*args: str | Path):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def sim_csv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("sim") / "sim.csv"
    result = run("simulate", "--seed", "0", "-o", path)
    assert result.exit_code == 0, result.output
    return path


def test_simulate_is_deterministic_and_writes_stdout_without_o(sim_csv: Path) -> None:
    result = run("simulate", "--seed", "0")
    assert result.exit_code == 0
    assert result.stdout == sim_csv.read_text(encoding="utf-8")
    other = run("simulate", "--seed", "1")
    assert other.stdout != result.stdout


def test_simulate_calibrate_validate(sim_csv: Path, tmp_path: Path) -> None:
    cal_path, rep, vrep = tmp_path / "cal.toml", tmp_path / "rep", tmp_path / "vrep"
    result = run("calibrate", sim_csv, "-o", cal_path, "--report", rep)
    assert result.exit_code == 0, result.output
    assert "DO l1+l2: order" in result.stdout and "Var" in result.stdout
    assert "pieces of l1 differ by" in result.stderr and "more than one actuator pulse" in result.stderr
    cal = load_calibration(cal_path)
    assert cal.source["measurements_sha256"] == hashlib.sha256(sim_csv.read_bytes()).hexdigest()
    assert all(p.fit["selection"] == "criterion" for p in cal.polynomials)
    assert (rep / "index.html").is_file() and (rep / "fit_DO.png").is_file()
    assert (rep / "workspace_alpha_beta.png").is_file() and 'id="workspace"' in (rep / "index.html").read_text()
    result = run("validate", sim_csv, "--calibration", cal_path, "--report", vrep)
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith(f"{sim_csv} (sha256 {hashlib.sha256(sim_csv.read_bytes()).hexdigest()}) "
                                    f"against {cal_path} (sha256 {hashlib.sha256(cal_path.read_bytes()).hexdigest()})")
    assert "mean|err| before" in result.stdout and "EV     l2" in result.stdout
    assert (vrep / "index.html").is_file() and (vrep / "validation_mean.png").is_file()
    result = run("simulate", "--seed", "0", "--compare", cal_path)
    assert result.exit_code == 0 and "max |fit - injected|" in result.stdout
    # the comparison is with the robot's truth: neither the protocol nor the noise of a run changes it
    for other in (("--protocol", "bidirectional"), ("--noise-mm", "0.05")):
        assert run("simulate", "--seed", "0", "--compare", cal_path, *other).stdout == result.stdout


def test_calibrate_is_byte_identical_across_runs_and_folders(sim_csv: Path, tmp_path: Path) -> None:
    a, b = tmp_path / "a" / "calibration.toml", tmp_path / "b" / "calibration.toml"
    copy = tmp_path / "b" / "sim.csv"
    copy.parent.mkdir()
    copy.write_bytes(sim_csv.read_bytes())
    assert run("calibrate", sim_csv, "-o", a).exit_code == 0
    assert run("calibrate", copy, "-o", b).exit_code == 0
    assert a.read_bytes() == b.read_bytes()
    assert b"20" + b"26-" not in a.read_bytes()         # no date in the file


@pytest.mark.parametrize("rule", ["loocv", "bic"])
def test_other_selection_rules(sim_csv: Path, tmp_path: Path, rule: str) -> None:
    out = tmp_path / "cal.toml"
    assert run("calibrate", sim_csv, "-o", out, "--select", rule).exit_code == 0
    for p in load_calibration(out).polynomials:
        key = "loocv_rmse" if rule == "loocv" else "bic"
        best = min(p.fit["candidates"], key=lambda c: (c[key], c["order"]))
        assert p.fit["selection"] == rule and p.order == best["order"]


def test_no_order_meets_the_criterion(sim_csv: Path, tmp_path: Path) -> None:
    out = tmp_path / "cal.toml"
    result = run("calibrate", sim_csv, "-o", out, "--std-max", "0.05")
    assert result.exit_code == 2
    assert "no order meets criterion (12)" in result.stderr and "--fallback" in result.stderr
    assert not out.exists()
    result = run("calibrate", sim_csv, "-o", out, "--std-max", "0.05", "--fallback", "bic")
    assert result.exit_code == 0, result.output
    assert {p.fit["selection"] for p in load_calibration(out).polynomials} == {"criterion, fallback bic"}


def test_a_mistyped_stroke_that_fails_every_order_is_named_by_line(sim_csv: Path, tmp_path: Path) -> None:
    """1.8 mm added to one DO row's l1 stroke: no order meets criterion (12), and the error names that row and
    column as the likely typo; the unedited file's strict-threshold failure (above) names none (no row stands out)."""
    lines = sim_csv.read_text(encoding="utf-8").splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("motion,"))
    col = lines[header].split(",").index("l1_stroke_mm")
    at = next(i for i in range(header + 1, len(lines)) if lines[i].startswith("DO,")) + 5
    cells = lines[at].split(",")
    cells[col] = f"{float(cells[col]) + 1.8:.6f}"
    lines[at] = ",".join(cells)
    bad = tmp_path / "typo.csv"
    bad.write_text("\n".join(lines) + "\n", encoding="utf-8")
    out = tmp_path / "cal.toml"
    result = run("calibrate", bad, "-o", out, "--no-uncertainty")
    assert result.exit_code == 2 and not out.exists()
    assert "no order meets criterion (12)" in result.stderr
    assert f"is at {bad}:{at + 1}: field 'l1_stroke_mm' (or that row's angles): a mistyped value?" in result.stderr
    strict = run("calibrate", sim_csv, "-o", out, "--std-max", "0.05", "--no-uncertainty")
    assert strict.exit_code == 2 and "mistyped" not in strict.stderr


def _with(sim_csv: Path, tmp_path: Path, edit) -> Path:
    lines = sim_csv.read_text(encoding="utf-8").splitlines()
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(edit(lines)) + "\n", encoding="utf-8")
    return path


def _first(lines: list[str], motion: str) -> int:
    return next(i for i, l in enumerate(lines) if l.startswith(motion + ","))


def _set(lines: list[str], index: int, column: int, value: str) -> list[str]:
    cells = lines[index].split(",")
    cells[column] = value
    return lines[:index] + [",".join(cells)] + lines[index + 1:]


# (name, edit of the simulated file's lines, the column the message must name, the line or None for "computed")
BAD = [
    ("empty file", lambda ls: [], "motion"),
    ("missing column", lambda ls: [l.rsplit(",", 1)[0] for l in ls], "l2_stroke_mm"),
    ("unknown column", lambda ls: [l + ",x" if i == 4 else l + ",1" if i > 4 else l for i, l in enumerate(ls)], "x"),
    ("non-numeric", lambda ls: _set(ls, _first(ls, "PL"), 3, "1.8.7"), "l1_stroke_mm"),
    ("NaN", lambda ls: _set(ls, _first(ls, "IN"), 2, "NaN"), "beta_deg"),
    ("inf", lambda ls: _set(ls, _first(ls, "EV"), 4, "inf"), "l2_stroke_mm"),
    ("unknown motion", lambda ls: _set(ls, _first(ls, "EV"), 0, "AB"), "motion"),
    ("sign does not match motion", lambda ls: _set(ls, _first(ls, "DO"), 1, "-0.5"), "alpha_deg"),
    ("outside the MAW", lambda ls: _set(ls, _first(ls, "IN"), 2, "22.5"), "beta_deg"),
    ("too few points", lambda ls: [l for l in ls if not l.startswith("PL,")] + [l for l in ls if l.startswith("PL,")][:7],
     "alpha_deg"),
    ("all angles identical", lambda ls: [_set([l], 0, 2, "-3.000")[0] if l.startswith("EV,") else l for l in ls],
     "beta_deg"),
    ("motion with no rows", lambda ls: [l for l in ls if not l.startswith("IN,")], "motion"),
]


@pytest.mark.parametrize("name, edit, column", BAD, ids=[b[0] for b in BAD])
def test_bad_input_names_file_line_column_and_leaves_files_alone(sim_csv: Path, tmp_path: Path, name: str, edit,
                                                                 column: str) -> None:
    bad = _with(sim_csv, tmp_path, edit)
    fresh, existing, rep = tmp_path / "new.toml", tmp_path / "old.toml", tmp_path / "rep"
    existing.write_bytes(b"# an existing calibration, to be left as it was\n")
    before = existing.stat().st_mtime_ns
    for out in (fresh, existing):
        result = run("calibrate", bad, "-o", out, "--report", rep)
        assert result.exit_code == 2, (name, result.output)
        message = result.stderr
        assert f"{bad}:" in message and f"field '{column}'" in message, (name, message)
        line = int(message.split(f"{bad}:")[1].split(":")[0])           # a line number follows the file name
        assert 1 <= line <= max(1, len(bad.read_text().splitlines()))
    assert not fresh.exists() and not rep.exists()
    assert existing.read_bytes() == b"# an existing calibration, to be left as it was\n"
    assert existing.stat().st_mtime_ns == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []      # no temporary files left


def test_bad_line_number_points_at_the_bad_row(sim_csv: Path, tmp_path: Path) -> None:
    bad = _with(sim_csv, tmp_path, lambda ls: _set(ls, _first(ls, "PL"), 3, "oops"))
    line = _first(bad.read_text().splitlines(), "PL") + 1
    result = run("calibrate", bad, "-o", tmp_path / "c.toml")
    assert result.exit_code == 2 and f"{bad}:{line}: field 'l1_stroke_mm': expected a number, got 'oops'" in result.stderr



def test_a_decimal_comma_gets_a_hint(sim_csv: Path, tmp_path: Path) -> None:
    """'14,481' in a comma-separated file splits into two cells: the message says why the row is too long."""
    bad = _with(sim_csv, tmp_path, lambda ls: _set(ls, _first(ls, "PL"), 3, "14,481"))
    line = _first(bad.read_text().splitlines(), "PL") + 1
    result = run("calibrate", bad, "-o", tmp_path / "c.toml")
    assert result.exit_code == 2 and f"{bad}:{line}: field '<extra>': expected" in result.stderr
    assert "a decimal comma? a number written 14,481 reads as two cells" in result.stderr and not (tmp_path / "c.toml").exists()

def test_validate_and_bad_options_exit_2(sim_csv: Path, tmp_path: Path) -> None:
    bad = _with(sim_csv, tmp_path, lambda ls: _set(ls, _first(ls, "DO"), 1, "-1"))
    result = run("validate", bad, "--report", tmp_path / "vrep")
    assert result.exit_code == 2 and f"{bad}:" in result.stderr and not (tmp_path / "vrep").exists()
    assert run("calibrate", sim_csv, "-o", tmp_path / "c.toml", "--max-order", "1").exit_code == 2
    assert run("calibrate", sim_csv, "-o", tmp_path / "c.toml", "--select", "best").exit_code == 2
    assert run("simulate", "--passes", "0").exit_code == 2
    assert not (tmp_path / "c.toml").exists()


def test_pulse_columns_give_the_same_calibration(sim_csv: Path, tmp_path: Path) -> None:
    """Strokes in pulses (53.333 per mm) are the same measurements as strokes in mm."""
    lines = sim_csv.read_text(encoding="utf-8").splitlines()
    out = []
    for l in lines:
        if l.startswith("motion,"):
            out.append("motion,alpha_deg,beta_deg,l1_pulses,l2_pulses")
        elif l[0].isalpha() and not l.startswith("#"):
            m, a, b, l1, l2 = l.split(",")
            out.append(f"{m},{a},{b},{float(l1) * 100 / 1.875!r},{float(l2) * 100 / 1.875!r}")
        else:
            out.append(l)
    pulses = tmp_path / "pulses.csv"
    pulses.write_text("\n".join(out) + "\n", encoding="utf-8")
    assert run("calibrate", sim_csv, "-o", tmp_path / "mm.toml").exit_code == 0
    assert run("calibrate", pulses, "-o", tmp_path / "p.toml").exit_code == 0
    mm, p = load_calibration(tmp_path / "mm.toml"), load_calibration(tmp_path / "p.toml")
    for a, b in zip(mm.polynomials, p.polynomials):
        assert a.order == b.order
        assert a.coefficients == pytest.approx(b.coefficients, rel=1e-9, abs=1e-12)


def test_dash_reads_the_measurements_from_stdin(sim_csv: Path, tmp_path: Path) -> None:
    """`simulate | calibrate -` gives the file's calibration; messages and provenance name <stdin>."""
    text = sim_csv.read_text(encoding="utf-8")
    piped = CliRunner().invoke(app, ["calibrate", "-", "-o", str(tmp_path / "piped.toml")], input=text)
    assert piped.exit_code == 0, piped.output
    assert run("calibrate", sim_csv, "-o", tmp_path / "file.toml").exit_code == 0
    a, b = load_calibration(tmp_path / "piped.toml"), load_calibration(tmp_path / "file.toml")
    assert a.polynomials == b.polynomials and a.sha256 != b.sha256
    assert a.source["measurements"] == "<stdin>" and a.source["measurements_sha256"] == b.source["measurements_sha256"]
    validated = CliRunner().invoke(app, ["validate", "-", "--calibration", str(tmp_path / "file.toml")], input=text)
    assert validated.exit_code == 0 and validated.stdout.startswith("<stdin> (sha256")
    bad = CliRunner().invoke(app, ["calibrate", "-", "-o", str(tmp_path / "bad.toml")], input=HEADER + "\nDO,x,0,1,1\n")
    assert bad.exit_code == 2 and "<stdin>:2: field 'alpha_deg'" in bad.stderr
    assert not (tmp_path / "bad.toml").exists()


def test_generate_accepts_a_simulated_calibration(sim_csv: Path, tmp_path: Path) -> None:
    generate = pytest.importorskip("parr_codegen.codegen.generate", reason="the generator is not installed")
    from parr_codegen.inputs.robot import load_robot
    out = tmp_path / "cal.toml"
    assert run("calibrate", sim_csv, "-o", out).exit_code == 0
    files = generate.generate(load_robot(), load_calibration(out))
    assert files, "generate returned no files"
    doc = tomllib.loads(out.read_text(encoding="utf-8"))
    assert len(doc["polynomial"]) == 8


def test_an_unwritable_output_is_bad_input(sim_csv: Path, tmp_path: Path) -> None:
    (tmp_path / "taken").mkdir()
    result = run("calibrate", sim_csv, "-o", tmp_path / "taken")
    assert result.exit_code == 2 and "cannot write" in result.stderr


def test_rows_far_off_their_axis_are_warned_about(sim_csv: Path, tmp_path: Path) -> None:
    """One DO row moved 2.5 deg off its axis, its strokes moved with the nominal IK so that its error is unchanged."""
    from parr_codegen.inputs.robot import load_robot
    from parr_codegen.kinematics.reference import ik_lengths

    def tilt(lines: list[str]) -> list[str]:
        i = _first(lines, "DO")
        motion, alpha, beta, l1, l2 = lines[i].split(",")
        shift = ik_lengths(load_robot(), float(alpha), -2.5) - ik_lengths(load_robot(), float(alpha), float(beta))
        return _set(_set(_set(lines, i, 2, "-2.5"), i, 3, repr(float(l1) + float(shift[0]))), i, 4,
                    repr(float(l2) + float(shift[1])))

    bad = _with(sim_csv, tmp_path, tilt)
    line = _first(bad.read_text().splitlines(), "DO") + 1
    result = run("calibrate", bad, "-o", tmp_path / "c.toml")
    assert result.exit_code == 0, result.output
    assert f"warning: {bad}:{line}: DO row 2.5 deg off its axis" in result.stderr
    assert "off its axis" not in run("calibrate", sim_csv, "-o", tmp_path / "d.toml").stderr


def test_validate_prints_every_row_as_table8(sim_csv: Path, tmp_path: Path) -> None:
    """With --rows, per motion and branch, each row: commanded stroke, angle, l_no, l_yes, err_no, err_yes, then the
    summary."""
    from parr_codegen.calibration.measurements import read_measurements
    from parr_codegen.calibration.checking.validate import validate
    from parr_codegen.inputs.robot import load_robot
    cal_path = tmp_path / "cal.toml"
    assert run("calibrate", sim_csv, "-o", cal_path).exit_code == 0
    result = run("validate", sim_csv, "--calibration", cal_path, "--rows")
    assert result.exit_code == 0, result.output
    table, summary = result.stdout.split("\n\n")[1:3]
    rows = [l.split() for l in table.splitlines()[1:]]
    expected = validate(read_measurements(sim_csv, load_robot()), load_robot(), load_calibration(cal_path))
    assert len(rows) == sum(len(r.lines) for r in expected)
    first, last = expected[0], expected[-1]
    assert rows[0] == [first.motion, first.branch] + [f"{v:.4f}" if i != 1 else f"{v:.3f}" for i, v in enumerate(
        (first.commanded[0], first.theta_deg[0], first.l_no[0], first.l_yes[0], first.err_no[0], first.err_yes[0]))] \
        + [str(first.lines[0])]
    assert rows[-1][:2] == [last.motion, last.branch] and float(rows[-1][7]) == pytest.approx(last.err_yes[-1], abs=5e-5)
    assert summary.startswith("motion branch  rows  mean|err| before")


# ------------------------------------------------------------------------------- domain towards neutral (hazard 1)

@pytest.mark.parametrize("motion", ["DO", "PL", "IN", "EV"])
def test_domain_is_extended_to_neutral_only_across_a_small_gap(motion: str) -> None:
    sign = 1.0 if motion in ("DO", "IN") else -1.0
    far = sign * 14.0
    near = np.array([sign * EXTEND_TO_NEUTRAL_DEG, far])
    assert fit_domain(motion, near) == tuple(sorted((0.0, far)))
    gap = np.array([sign * (EXTEND_TO_NEUTRAL_DEG + 0.001), far])
    assert fit_domain(motion, gap) == tuple(sorted((gap[0], far)))


def test_simulated_domains_reach_neutral_without_a_warning(sim_csv: Path, tmp_path: Path) -> None:
    out = tmp_path / "cal.toml"
    result = run("calibrate", sim_csv, "-o", out)
    assert result.exit_code == 0 and "nearest neutral" not in result.stderr
    for p in load_calibration(out).polynomials:
        assert 0.0 in p.domain_deg and "domain extended to neutral (0 deg) across" in p.note


def test_a_gap_at_neutral_is_not_extrapolated_but_warned_about(sim_csv: Path, tmp_path: Path) -> None:
    """DO rows below 5 deg removed: the DO domain stays the measured range; the firmware holds the correction there."""
    bad = _with(sim_csv, tmp_path, lambda ls: [l for l in ls if not (l.startswith("DO,") and float(l.split(",")[1]) < 5)])
    do_rows = [(i + 1, float(l.split(",")[1])) for i, l in enumerate(bad.read_text().splitlines()) if l.startswith("DO,")]
    line, first = min(do_rows, key=lambda r: r[1])
    out = tmp_path / "cal.toml"
    result = run("calibrate", bad, "-o", out)
    assert result.exit_code == 0, result.output
    assert (f"warning: {bad}:{line}: field 'alpha_deg': the DO measurement nearest neutral is at {first:g} deg, "
            f"{first:g} deg from 0 (more than {EXTEND_TO_NEUTRAL_DEG:g} deg): the DO domain is kept at the measured "
            f"[{first:g}, ") in result.stderr
    assert "PARR_OUTSIDE_CALIBRATION" in result.stderr and result.stderr.count("nearest neutral") == 1
    cal = load_calibration(out)
    for branch in ("l1", "l2"):
        p = cal.get("DO", branch)
        assert p.domain_deg == (first, max(a for _, a in do_rows)) and "NOT extended" in p.note
        held = float(cal.correction("alpha", branch, 0.0))
        assert held == float(p(first)) and float(cal.correction("alpha", branch, first / 2)) == held
    assert all(0.0 in cal.get(m, b).domain_deg for m in ("PL", "IN", "EV") for b in ("l1", "l2"))
    assert "domain_rule" in cal.source and f"within {EXTEND_TO_NEUTRAL_DEG:g} deg" in cal.source["domain_rule"]


# ------------------------------------------------------------------------------- option checks

SIMULATE_BAD = [("--seed", "-1"), ("--noise-mm", "nan"), ("--noise-mm", "inf"), ("--noise-mm", "100"),
                ("--noise-mm", "-0.1"), ("--passes", "0"), ("--passes", "101"), ("--run", "-1"),
                ("--protocol", "both"), ("--repeats", "0"), ("--repeats", "21")]


@pytest.mark.parametrize("option, value", SIMULATE_BAD, ids=[f"{o}={v}" for o, v in SIMULATE_BAD])
def test_simulate_rejects_bad_arguments(tmp_path: Path, option: str, value: str) -> None:
    out = tmp_path / "s.csv"
    result = run("simulate", option, value, "-o", out)
    assert result.exit_code == 2, result.output
    assert f"parr-codegen simulate: error: <command line>: field '{option}'" in result.stderr
    assert "Traceback" not in result.output and not out.exists() and result.stdout == ""


CALIBRATE_BAD = [("--var-max", "nan", "finite"), ("--var-max", "inf", "finite"), ("--var-max", "0", "> 0"),
                 ("--std-max", "-0.2", "> 0"), ("--std-max", "nan", "finite"), ("--r2-min", "2", "[0, 1]"),
                 ("--r2-min", "-0.1", "[0, 1]"), ("--r2-min", "nan", "finite")]


@pytest.mark.parametrize("option, value, words", CALIBRATE_BAD, ids=[f"{o}={v}" for o, v, _ in CALIBRATE_BAD])
def test_calibrate_rejects_bad_thresholds(sim_csv: Path, tmp_path: Path, option: str, value: str, words: str) -> None:
    out = tmp_path / "c.toml"
    result = run("calibrate", sim_csv, "-o", out, option, value)
    assert result.exit_code == 2, result.output
    assert f"<command line>: field '{option}': must" in result.stderr and words in result.stderr
    assert not out.exists()


@pytest.mark.parametrize("rule", ["loocv", "bic"])
def test_a_fallback_needs_the_criterion(sim_csv: Path, tmp_path: Path, rule: str) -> None:
    out = tmp_path / "c.toml"
    result = run("calibrate", sim_csv, "-o", out, "--select", rule, "--fallback", "bic")
    assert result.exit_code == 2 and not out.exists()
    assert ("field '--fallback': bic applies only to --select criterion" in result.stderr
            and f"--select {rule} always chooses" in result.stderr)
    assert run("calibrate", sim_csv, "-o", out, "--select", rule, "--fallback", "none").exit_code == 0


def test_calibrate_prints_its_warnings_also_when_it_fails(sim_csv: Path, tmp_path: Path) -> None:
    """Rows far off their axis spoil the fit; the warning that says so comes before the criterion (12) error."""
    def tilt(lines: list[str]) -> list[str]:
        for i, line in enumerate(lines):
            if line.startswith("DO,") and i % 3 == 0:       # every third DO row 3 deg off its axis
                lines = _set(lines, i, 2, "-3.0")
        return lines

    bad = _with(sim_csv, tmp_path, tilt)
    out = tmp_path / "c.toml"
    result = run("calibrate", bad, "-o", out)
    assert result.exit_code == 2, result.output
    err = result.stderr.splitlines()
    warning = next(i for i, ln in enumerate(err) if ln.startswith(f"warning: {bad}:") and "3 deg off its axis" in ln)
    failure = next(i for i, ln in enumerate(err) if "error:" in ln and "no order meets criterion (12)" in ln)
    assert warning < failure and not out.exists()


def test_duplicate_rows_are_warned_about_by_calibrate_and_validate(sim_csv: Path, tmp_path: Path) -> None:
    lines = sim_csv.read_text().splitlines()
    i = _first(lines, "IN")
    doubled = tmp_path / "doubled.csv"
    doubled.write_text("\n".join(lines[: i + 1] + [lines[i]] + lines[i + 1:]) + "\n")
    expected = f"warning: {doubled}:{i + 2}: field 'motion': this row repeats line {i + 1} in every column"
    cal = tmp_path / "c.toml"
    for args in (["calibrate", doubled, "-o", cal], ["validate", doubled, "--calibration", cal]):
        result = run(*args)
        assert result.exit_code == 0 and expected in result.stderr, (args[0], result.stderr)
    assert "repeats line" not in run("validate", sim_csv, "--calibration", cal).stderr


def test_simulate_steps_inside_a_small_maw_even_without_noise(tmp_path: Path) -> None:
    from parr_codegen.inputs.robot import DEFAULT_ROBOT
    robot = tmp_path / "robot.toml"
    robot.write_text(DEFAULT_ROBOT.read_text().replace("alpha = [-45.0, 30.0]", "alpha = [-12.0, 12.0]")
                     .replace("beta = [-22.0, 22.0]", "beta = [-12.0, 12.0]"))
    result = run("simulate", "--robot", robot, "--noise-mm", "0", "-o", tmp_path / "s.csv")
    assert result.exit_code == 0, result.output
    rows = [ln.split(",") for ln in (tmp_path / "s.csv").read_text().splitlines()[5:]]
    assert rows and all(abs(float(r[1])) <= 12.0 and abs(float(r[2])) <= 12.0 for r in rows)


@pytest.mark.parametrize("orders, field", [(("--min-order", "0"), "--min-order"), (("--max-order", "11"), "--max-order"),
                                           (("--min-order", "5", "--max-order", "4"), "--max-order")])
def test_a_bad_order_range_names_the_option_at_fault(sim_csv: Path, tmp_path: Path, orders, field) -> None:
    out = tmp_path / "c.toml"
    result = run("calibrate", sim_csv, "-o", out, *orders)
    assert result.exit_code == 2 and f"<command line>: field '{field}': need 1 <= --min-order" in result.stderr
    assert not out.exists()
