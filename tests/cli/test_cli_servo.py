"""The servo's calibration from the command line: calibrate stores and prints it, validate and simulate --compare
judge it, the report shows it."""

from __future__ import annotations

import tomllib
from pathlib import Path

from parr_codegen.inputs.calibration import load_calibration
from tests.conftest import cli


def test_the_actuator_calibration_carries_the_servo(bidirectional_calibration: tuple[Path, Path]) -> None:
    cal = load_calibration(bidirectional_calibration[1])
    assert cal.servo is not None and cal.servo.leg == "servo"
    doc = tomllib.loads(bidirectional_calibration[1].read_text(encoding="utf-8"))["servo"]
    assert doc["fit"]["n_passes"] == 4 and doc["fit"]["n_points"] == 204      # 2 MIX and 2 ADAB passes
    assert 0.0 < doc["fit"]["cv_rms_increasing_deg"] < 0.01 and 0.0 < doc["fit"]["cv_rms_decreasing_deg"] < 0.01
    assert -24.5 < doc["increasing_range_deg"][0] < -23 and 23 < doc["decreasing_range_deg"][1] < 24.5


def test_calibrate_prints_and_reports_the_servo(bidirectional_calibration: tuple[Path, Path], tmp_path: Path) -> None:
    out, rep = tmp_path / "cal.toml", tmp_path / "rep"
    result = cli("calibrate", bidirectional_calibration[0], "--model", "auto", "--no-uncertainty", "-o", out,
                 "--report", rep)
    assert result.exit_code == 0, result.output
    servo = [line for line in result.stdout.splitlines() if line.startswith("servo: gain")]
    assert len(servo) == 1 and "plays up to" in servo[0] and "deg" in servo[0]
    assert "leave-one-pass-out RMS 0.00" in result.stdout and "gamma increasing [" in result.stdout
    assert "126 ADAB" in result.stderr                                # the paper model skipped them
    html = (rep / "index.html").read_text(encoding="utf-8")
    assert 'id="servo-model"' in html and 'id="summary-servo-cv"' in html and "servo, decreasing" in html
    for name in ("servo_error.png", "servo_loop.png", "servo_residuals.png"):
        assert (rep / name).is_file() and f'src="{name}"' in html


def test_compare_and_validate_judge_the_servo(bidirectional_calibration: tuple[Path, Path], tmp_path: Path) -> None:
    result = cli("simulate", "--protocol", "bidirectional", "--seed", "0", "--compare", bidirectional_calibration[1])
    assert result.exit_code == 0, result.output
    rows = {line.split()[0]: line.split() for line in result.stdout.splitlines()
            if line.startswith(("uncalibrated  ", "calibrated  "))}
    assert float(rows["calibrated"][2]) <= 0.02 and float(rows["uncalibrated"][2]) > 0.3
    check = tmp_path / "check.csv"
    assert cli("simulate", "--protocol", "bidirectional", "--seed", "0", "--run", "1", "-o", check).exit_code == 0
    result = cli("validate", check, "--calibration", bidirectional_calibration[1])
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("the servo, per direction of travel"))
    for line in lines[start + 2: start + 4]:
        direction, n, uncal, _, model, _ = line.split()
        assert direction in ("increasing", "decreasing") and int(n) > 50
        assert float(model) < 0.01 and float(uncal) > 10 * float(model)


def _servo_gain_times(source: Path, folder: Path, factor: float) -> Path:
    """A copy of a calibration whose [servo] gain is scaled (the legs' tables untouched)."""
    lines = source.read_text(encoding="utf-8").splitlines(keepends=True)
    head = lines.index("[servo]\n")
    at = next(i for i in range(head, len(lines)) if lines[i].startswith("gain = "))
    lines[at] = f"gain = {float(lines[at].split('=')[1]) * factor!r}\n"
    path = folder / "servo_changed.toml"
    path.write_text("".join(lines), encoding="utf-8")
    return path


def test_diff_decides_on_the_servo_too(bidirectional_calibration: tuple[Path, Path], tmp_path: Path) -> None:
    """The legs unchanged (their verdict: within repeatability), the servo's gain 2 % up: its command moves along
    the AD/AB cycle by more than the gate, so diff says regenerate (exit 1); the same file again is within it, and a
    looser --servo-tolerance-mdeg waives the change."""
    cal = bidirectional_calibration[1]
    changed = _servo_gain_times(cal, tmp_path, 1.02)
    same = cli("diff", cal, cal)
    assert same.exit_code == 0, same.output
    assert "AD/AB     servo: no change of the servo command" in same.stdout
    assert "servo: rms change 0.000 mdeg along the AD/AB cycle within --servo-tolerance-mdeg 10" in same.stdout
    moved = cli("diff", cal, changed)
    assert moved.exit_code == 1, moved.output
    gate = next(line for line in moved.stdout.splitlines() if line.startswith("servo: rms change"))
    rms = float(gate.split()[3])
    assert rms > 10.0 and "exceeds --servo-tolerance-mdeg 10" in gate, gate
    assert "no significant change: the change is within repeatability" in moved.stdout      # the legs' verdict
    assert "the legs are within repeatability, but the servo's command changed beyond --servo-tolerance-mdeg 10: " \
           "regenerate (exit 1)" in moved.stdout
    waived = cli("diff", cal, changed, "--servo-tolerance-mdeg", f"{rms + 1:.0f}")
    assert waived.exit_code == 0, waived.output
    bad = cli("diff", cal, changed, "--servo-tolerance-mdeg", "-1")
    assert bad.exit_code == 2 and "--servo-tolerance-mdeg" in bad.output
