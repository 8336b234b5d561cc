"""One loader for every command: the same robot and calibration files are refused by all, with exit 2, the same
message naming the file, the line and the key, and no output written."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from parr_codegen.cli import app
from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION
from parr_codegen.inputs.robot import DEFAULT_ROBOT

DO_L1_COEFFS = "coefficients = [1.4469e-4, -0.0056, 0.0781, -0.4739, 1.2322, -0.136]"
DOMAIN = "domain_deg = [0.0, 14.481]"
ROWS = "motion,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm\n" + "".join(
    f"DO,{a:.3f},0.000,{s:.6f},{s:.6f}\n" for a, s in ((1.0, 1.875), (2.0, 3.75), (3.0, 5.625), (4.0, 7.5)))


def run(*args: str | Path):
    return CliRunner().invoke(app, [str(a) for a in args])


def _edit(folder: Path, source: Path, old: str, new: str) -> Path:
    text = source.read_text(encoding="utf-8")
    assert old in text
    path = folder / source.name
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


def _line(path: Path, text: str, nth: int = 1) -> int:
    return [i for i, ln in enumerate(path.read_text().splitlines(), 1) if text in ln][nth - 1]


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _commands(tmp: Path, robot: Path, cal: Path, out: Path) -> dict[str, list[str | Path]]:
    """Every command that reads a calibration, given these inputs, writing (if at all) below `out`."""
    csv = tmp / "rows.csv"
    csv.write_text(ROWS)
    return {
        "generate": ["generate", "--robot", robot, "--calibration", cal, "--out", out / "gen"],
        "check": ["check", "--robot", robot, "--calibration", cal, "--out", out / "gen"],
        "diff (new)": ["diff", DEFAULT_CALIBRATION, cal, "--robot", robot],
        "diff (old)": ["diff", cal, DEFAULT_CALIBRATION, "--robot", robot],
        "validate": ["validate", csv, "--calibration", cal, "--robot", robot, "--report", out / "report"],
        "simulate --compare": ["simulate", "--robot", robot, "--compare", cal, "-o", out / "sim.csv"],
        "bench": ["bench", "--robot", robot, "--calibration", cal, "--out", out / "BENCH.md"],
    }


BAD_CALIBRATIONS = [   # (old, new, the text on the line the error names, its occurrence, key, words)
    (DOMAIN, "domain_deg = [0.0, 40.0]", "[0.0, 40.0]", 1, "polynomial[1].domain_deg",
     "DO l1: domain [0, 40] deg leaves the MAW of alpha, [-45, 30] deg"),
    (DO_L1_COEFFS, DO_L1_COEFFS.replace("1.4469e-4", "1e30"), "1e30", 1, "polynomial[1].coefficients",
     "DO l1: |dl| reaches"),
    (DOMAIN, "domain_deg = [0.0, 10.0]", DOMAIN, 1, "polynomial[2].domain_deg",
     "DO l2: domain [0, 14.481] deg differs from DO l1's [0, 10] deg (polynomial[1].domain_deg, line 19)"),
]


@pytest.mark.parametrize("old, new, at, nth, key, words", BAD_CALIBRATIONS)
def test_every_command_refuses_the_same_calibration(tmp_path: Path, old, new, at, nth, key, words) -> None:
    cal = _edit(tmp_path, DEFAULT_CALIBRATION, old, new)
    out = tmp_path / "out"
    (out / "gen").mkdir(parents=True)
    (out / "gen" / "parr_kinematics.h").write_text("previous\n")
    before = _snapshot(out)
    expected = f"{cal}:{_line(cal, at, nth)}: field '{key}': "
    messages = {}
    for name, args in _commands(tmp_path, DEFAULT_ROBOT, cal, out).items():
        result = run(*args)
        assert result.exit_code == 2, (name, result.output)
        first = result.stderr.splitlines()[0]
        messages[name] = first.split(": error: ", 1)[1]
        assert messages[name].startswith(expected) and words in messages[name], (name, first)
    assert len(set(messages.values())) == 1, messages                       # word for word the same
    assert _snapshot(out) == before                                         # nothing written, nothing touched


def test_a_robot_whose_maw_excludes_the_calibration_is_refused_by_all(tmp_path: Path) -> None:
    """The MAW check uses the command's --robot: alpha max 12 deg puts the DO domain 0..14.481 outside it."""
    robot = _edit(tmp_path, DEFAULT_ROBOT, "alpha = [-45.0, 30.0]", "alpha = [-45.0, 12.0]")
    out = tmp_path / "out"
    out.mkdir()
    line = _line(DEFAULT_CALIBRATION, DOMAIN)
    for name, args in _commands(tmp_path, robot, DEFAULT_CALIBRATION, out).items():
        if name == "diff (old)":
            continue    # the same files as diff (new)
        result = run(*args)
        assert result.exit_code == 2, (name, result.output)
        assert (f"{DEFAULT_CALIBRATION}:{line}: field 'polynomial[1].domain_deg': DO l1: domain [0, 14.481] deg "
                f"leaves the MAW of alpha, [-45, 12] deg (robot.toml)") in result.stderr, (name, result.stderr)
    assert _snapshot(out) == {}


def test_stroke_5000_is_refused_by_every_command_that_emits_it(tmp_path: Path) -> None:
    """stroke_mm = 5000 cannot be PARR_STROKE_LENGTH in the length format (5242880000 > INT32_MAX)."""
    robot = _edit(tmp_path, DEFAULT_ROBOT, "stroke_mm = 150.0", "stroke_mm = 5000.0")
    out = tmp_path / "gen"
    out.mkdir()
    (out / "parr_kinematics.h").write_text("previous\n")
    expected = (f"{robot}:{_line(robot, 'stroke_mm')}: field 'actuator.stroke_mm': PARR_STROKE_LENGTH (5000 mm * "
                "2^20, the length format) = 5242880000 does not fit int32_t [-2147483648, 2147483647]")
    for numeric in ("fixed", "float64"):
        for command in ("generate", "check"):
            result = run(command, "--robot", robot, "--out", out, "--numeric", numeric)
            assert result.exit_code == 2 and expected in result.stderr, (command, numeric, result.output)
    assert _snapshot(out) == {"parr_kinematics.h": b"previous\n"}


def test_a_step_only_a_unit_slip_explains_is_refused_before_any_header_constant(tmp_path: Path) -> None:
    """mm_per_step = 4096 would overflow PARR_STEP_LENGTH, but no lead screw moves 4 m a step: the loader refuses
    it as implausible (naming its key) before the header constants are formed (stroke_mm above shows that check)."""
    robot = _edit(tmp_path, DEFAULT_ROBOT, "mm_per_step = 1.875", "mm_per_step = 4096.0")
    result = run("generate", "--robot", robot, "--out", tmp_path / "gen")
    assert result.exit_code == 2 and not (tmp_path / "gen").exists()
    assert (f"{robot}:{_line(robot, 'mm_per_step')}: field 'actuator.mm_per_step': 4096 mm per 100 pulses is 40.96 "
            "mm per pulse, outside the plausible [0.0001, 1] mm" in result.stderr), result.stderr


def test_calibrate_refuses_the_robot_every_command_refuses(tmp_path: Path) -> None:
    robot = _edit(tmp_path, DEFAULT_ROBOT, "beta = [-22.0, 22.0]", "beta = [-22.0, 95.0]")
    csv = tmp_path / "rows.csv"
    csv.write_text(ROWS)
    messages = set()
    for args in (["calibrate", csv, "--robot", robot, "-o", tmp_path / "c.toml"],
                 ["simulate", "--robot", robot, "-o", tmp_path / "s.csv"],
                 ["generate", "--robot", robot, "--out", tmp_path / "gen"],
                 ["diff", DEFAULT_CALIBRATION, DEFAULT_CALIBRATION, "--robot", robot]):
        result = run(*args)
        assert result.exit_code == 2, (args[0], result.output)
        messages.add(result.stderr.splitlines()[0].split(": error: ", 1)[1])
    assert messages == {f"{robot}:{_line(robot, 'beta = [')}: field 'limits_deg.beta': limits must satisfy -90 < min "
                        "<= 0 <= max < 90 (the home pose lies in the MAW), got [-22.0, 95.0]"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot.toml", "rows.csv"]


def test_legs_too_long_for_the_length_format_name_the_geometry(tmp_path: Path) -> None:
    robot = _edit(tmp_path, DEFAULT_ROBOT, "A1 = [175.0, 80.0, -406.0]", "A1 = [175.0, 80.0, -3000.0]")
    robot = _edit(tmp_path, robot, "A2 = [-175.0, 80.0, -406.0]", "A2 = [-175.0, 80.0, -3000.0]")
    robot = _edit(tmp_path, robot, "leg_length_mm = [320.2, 470.2]", "leg_length_mm = [2940.0, 3090.0]")  # holds l0
    result = run("generate", "--robot", robot, "--out", tmp_path / "gen")
    assert result.exit_code == 2 and not (tmp_path / "gen").exists()
    assert (f"{robot}:{_line(robot, '[geometry]')}: field 'geometry': a leg length may reach" in result.stderr
            and "holds lengths below 2048 mm" in result.stderr), result.stderr
