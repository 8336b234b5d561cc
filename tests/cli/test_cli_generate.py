"""`parr-codegen generate` from the command line: defaults, summary, exit codes, nothing half-written."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

from conftest import header_macro

from parr_codegen import api
from parr_codegen.codegen.generate import OUT_PLACEHOLDER, generate
from parr_codegen.inputs.robot import DEFAULT_ROBOT

REPO = Path(__file__).resolve().parents[2]


def cli(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "parr_codegen", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


#: a function's line of the summary: "  parr_ik_dopl: <= 2.4 nm (PARR_ERROR_BOUND_IK_DOPL_NM = 3), 4 piece(s), ..."
#: or "  parr_ik_track (the calibrated entry point): <= 28.7 nm along any sequence (...)"
BOUND_LINE = re.compile(r"^\s*(parr_\w+)(?: \([^)]*\))?: <= (\d+(?:\.\d+)?) nm(.*)$", re.MULTILINE)


def printed_bounds(summary: str) -> dict[str, tuple[float, str]]:
    """{function: (its printed bound in nm, the rest of its line)}, whatever order the lines come in."""
    found = BOUND_LINE.findall(summary)
    names = [name for name, _, _ in found]
    assert len(set(names)) == len(names), f"a function printed twice: {names}"
    return {name: (float(nm), rest) for name, nm, rest in found}


def test_generate_writes_files_and_summary(tmp_path):
    r = cli("generate", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["parr_kinematics.c", "parr_kinematics.h"]
    assert "Q11.20" in r.stdout and "mul" in r.stdout
    bounds = printed_bounds(r.stdout)
    assert set(bounds) == {f.name for f in (*api.FUNCTIONS, *api.STATEFUL)}, r.stdout
    for fn in (*api.FUNCTIONS, *api.STATEFUL):
        nm, _ = bounds[fn.name]
        macro = header_macro(tmp_path, fn.bound_macro)
        # the macro is the bound rounded up to a whole nm; printed to 0.1 nm, the bound is within 0.05 of nm
        assert math.ceil(nm - 0.05) <= macro <= math.ceil(nm + 0.05), f"{fn.name}: {nm} nm, {fn.bound_macro} {macro}"
    assert "along any sequence" in bounds["parr_ik_track"][1]
    overall = re.search(rf"^{api.BOUND_MACRO} = (\d+):", r.stdout, re.MULTILINE)
    assert overall, r.stdout
    assert int(overall[1]) == header_macro(tmp_path, api.BOUND_MACRO) == max(
        header_macro(tmp_path, fn.bound_macro) for fn in api.FUNCTIONS)


def test_generate_matches_committed_default_output(robot, cal, lowered):
    """firmware_stub/generated/ is what `parr-codegen generate` (no options) writes for the bundled inputs."""
    files = generate(robot, cal, lowered=lowered)
    for name, text in files.items():
        assert text == (REPO / "firmware_stub" / "generated" / name).read_text()


def test_bad_robot_exits_2_and_writes_nothing(tmp_path):
    bad = tmp_path / "robot.toml"
    bad.write_text(DEFAULT_ROBOT.read_text().replace("B1 = [120.0, 110.0, -4.5]", 'B1 = [120.0, "x", -4.5]'))
    out = tmp_path / "out"
    out.mkdir()
    (out / "parr_kinematics.h").write_text("previous\n")
    r = cli("generate", "--robot", str(bad), "--out", str(out))
    assert r.returncode == 2
    assert "robot.toml" in r.stderr and "robot.toml:11: field 'geometry.B1[2]'" in r.stderr
    assert sorted(p.name for p in out.iterdir()) == ["parr_kinematics.h"]
    assert (out / "parr_kinematics.h").read_text() == "previous\n"


def test_missing_calibration_exits_2(tmp_path):
    r = cli("generate", "--calibration", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "none.toml" in r.stderr and not (tmp_path / "o").exists()


def test_unknown_backend_exits_2(tmp_path):
    r = cli("generate", "--numeric", "float16", "--out", str(tmp_path))
    assert r.returncode == 2 and "float16" in r.stderr


def test_unwritable_output_exits_2_and_leaves_old_files(tmp_path):
    """All or nothing: when one file cannot be written, neither generated file is replaced."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "parr_kinematics.h").write_text("old header\n")
    (out / "parr_kinematics.c").mkdir()          # a folder where a file should go: the rename fails
    r = cli("generate", "--out", str(out))
    assert r.returncode == 2 and "cannot write" in r.stderr
    assert (out / "parr_kinematics.h").read_text() == "old header\n"
    assert sorted(p.name for p in out.iterdir()) == ["parr_kinematics.c", "parr_kinematics.h"]   # no temp left


def banner_command(folder: Path) -> str:
    return (folder / "parr_kinematics.c").read_text().splitlines()[2].split("regenerate with: ", 1)[1]


def test_banner_command_reproduces_the_files(tmp_path):
    """The banner's 'regenerate with:' is exact: run from the folder of the inputs, with <this folder> filled
    in, it rewrites the same bytes; the command names the inputs by file name and never the output folder."""
    work = tmp_path / "work"
    (work / "in").mkdir(parents=True)
    cal = (REPO / "parr_codegen" / "data" / "calibration.toml").read_text().replace("-0.136]", "-0.140]")
    (work / "in" / "mine.toml").write_text(cal)
    assert cli("generate", "--calibration", "in/mine.toml", "--out", "gen", cwd=work).returncode == 0
    first = {p.name: p.read_bytes() for p in (work / "gen").iterdir()}
    command = banner_command(work / "gen")
    assert command == f"parr-codegen generate --calibration mine.toml --out {OUT_PLACEHOLDER}"
    for p in (work / "gen").iterdir():
        p.unlink()
    args = command.replace(OUT_PLACEHOLDER, str(work / "gen")).split()[1:]
    assert cli(*args, cwd=work / "in").returncode == 0
    assert {p.name: p.read_bytes() for p in (work / "gen").iterdir()} == first


def test_banner_has_no_path_at_all(tmp_path):
    """Inputs are named by file name, the output not at all: no absolute or relative path reaches a file."""
    cal = tmp_path / "cal.toml"
    cal.write_text((REPO / "parr_codegen" / "data" / "calibration.toml").read_text())
    assert cli("generate", "--calibration", str(cal), "--out", str(tmp_path / "outfolder")).returncode == 0
    text = (tmp_path / "outfolder" / "parr_kinematics.h").read_text()
    assert str(tmp_path) not in text and "outfolder" not in text
    assert f"--calibration cal.toml --out {OUT_PLACEHOLDER}" in text


def test_same_inputs_same_bytes_from_any_folder_into_any_out(tmp_path):
    """From a folder outside the checkout, and from firmware_stub/ inside it, into two different --out folders:
    both give the committed files byte for byte."""
    committed = {p.name: p.read_bytes() for p in (REPO / "firmware_stub" / "generated").iterdir()}
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    assert cli("generate", "--out", "a/b", cwd=elsewhere).returncode == 0
    assert cli("generate", "--out", str(tmp_path / "c"), cwd=REPO / "firmware_stub").returncode == 0
    for folder in (elsewhere / "a" / "b", tmp_path / "c"):
        assert {p.name: p.read_bytes() for p in folder.iterdir()} == committed, folder


def test_crlf_inputs_give_the_same_bytes(tmp_path):
    """The inputs' sha256 reads CRLF as LF: a Windows copy of the bundled files generates the committed bytes."""
    data = REPO / "parr_codegen" / "data"
    for name in ("robot.toml", "calibration.toml"):
        raw = (data / name).read_bytes()
        assert b"\r" not in raw
        (tmp_path / name).write_bytes(raw.replace(b"\n", b"\r\n"))
    r = cli("generate", "--robot", "robot.toml", "--calibration", "calibration.toml", "--out", "g", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    for p in (REPO / "firmware_stub" / "generated").iterdir():
        assert (tmp_path / "g" / p.name).read_bytes() == p.read_bytes(), p.name


def test_no_out_outside_a_checkout_exits_2_and_creates_nothing(tmp_path):
    for command in ("generate", "check"):
        r = cli(command, cwd=tmp_path)
        assert r.returncode == 2, r.stdout + r.stderr
        assert "--out" in r.stderr and "required outside a parr-codegen checkout" in r.stderr
        assert list(tmp_path.iterdir()) == []


def test_an_unknown_numeric_backend_exits_2_and_creates_nothing(tmp_path):
    for command in ("generate", "check"):
        r = cli(command, "--numeric", "fixed16", "--out", "g", cwd=tmp_path)
        assert r.returncode == 2, r.stdout + r.stderr
        assert ("<command line>: field '--numeric': must be one of fixed, float32, float64, got 'fixed16'"
                in r.stderr), r.stderr
        assert list(tmp_path.iterdir()) == []


def test_robot_without_leg_length_is_refused_naming_the_key(tmp_path):
    robot = tmp_path / "robot.toml"
    text = DEFAULT_ROBOT.read_text().replace("leg_length_mm = [320.2, 470.2]\n", "")
    robot.write_text("\n".join(line for line in text.splitlines() if not line.startswith("leg_length_assumed")))
    out = tmp_path / "out"
    out.mkdir()
    r = cli("generate", "--robot", str(robot), "--out", str(out))
    assert r.returncode == 2 and "robot.toml" in r.stderr and "leg_length_mm" in r.stderr, r.stderr
    assert list(out.iterdir()) == []


def test_summary_names_each_bound_with_the_calibrated_entry_point_first(robot, lowered):
    """parr_ik_track's bound comes first, each function's on its own line with its name, bound and macro; the
    last line says PARR_ERROR_BOUND_NM is the stateless functions' maximum, not the entry point's bound."""
    from parr_codegen import api
    from parr_codegen.cli.generate import summary

    lines = summary(lowered, Path("g"), ["parr_kinematics.c"], "fixed", robot).splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("proven error bounds"))
    bounds = lines[first + 1:-1]
    track = lowered.track
    assert bounds[0] == (f"  parr_ik_track (the calibrated entry point): <= {track.bound * 1e6:.1f} nm along any "
                         f"sequence (PARR_ERROR_BOUND_IK_TRACK_NM = {track.bound_nm}), " + bounds[0].split("), ", 1)[1])
    assert bounds[1] == "  parr_ik_track *servo: gamma itself (no servo model in the calibration)"
    assert [line.split()[0].rstrip(":") for line in bounds[2:]] == [f.name for f in lowered.functions]
    for line, fn in zip(bounds[2:], lowered.functions):
        assert line.startswith(f"  {fn.name}: <= {fn.bound * 1e6:.1f} nm ({api.function(fn.name).bound_macro} = ")
    assert lines[-1] == (f"PARR_ERROR_BOUND_NM = {lowered.bound_nm}: the maximum over the stateless functions "
                         "(parr_ik, parr_ik_dopl, parr_ik_inev), not parr_ik_track's bound")


def test_summary_tells_the_reachable_workspace(robot, lowered):
    from dataclasses import replace

    from parr_codegen.cli.generate import summary
    from parr_codegen.kinematics.workspace import analyse

    text = summary(lowered, Path("g"), ["parr_kinematics.c"], "fixed", robot)
    ws = analyse(robot)
    assert "reachable workspace: both legs' uncalibrated lengths inside actuator.leg_length_mm [320.2, 470.2] mm" in text
    assert f"  {100 * ws.fraction.fraction:.2f}% of the MAW box is reachable" in text and "  method: midpoint" in text
    for axis in ("alpha (DO/PL)", "beta (IN/EV)", "gamma (AD/AB)"):
        assert f"  {axis}, the others 0: the whole MAW" in text
    assert "stroke -76.658..+54.374 mm from home" in text
    assert text.index("reachable workspace") < text.index("proven error bounds")
    bare = replace(robot, actuator=replace(robot.actuator, leg_length_mm=None))
    assert ("reachable workspace: unknown, the robot file has no actuator.leg_length_mm"
            in summary(lowered, Path("g"), ["x.c"], "float64", bare))


def test_summary_tells_the_isokinetic_speeds_and_the_conditioning(robot, lowered):
    from parr_codegen.cli.generate import summary

    text = summary(lowered, Path("g"), ["parr_kinematics.c"], "fixed", robot)
    assert "isokinetic speeds: the fastest constant speed of each motion at which no leg exceeds " \
           "actuator.max_speed_mm_s = 30 mm/s" in text
    assert "  IN/EV (beta over [-22, 22] deg, alpha = gamma = 0): up to 20.91 mm/s of leg speed at 10 deg/s; allowed " \
           "up to 14.35 deg/s (the fastest leg, l1, at alpha 0.00, beta -9.78, gamma 0.00 deg" in text
    for motion in ("DO/PL", "AD/AB", "combined"):
        assert f"\n  {motion} (" in text
    assert "SLOWER" not in text
    assert "conditioning: |det d(l1, l2)/d(alpha, beta)| >= 3.641 mm^2/deg^2 over the reachable workspace" in text
    assert text.index("reachable workspace") < text.index("isokinetic speeds") < text.index("proven error bounds")


def test_a_singular_robot_exits_2_naming_the_file(tmp_path):
    robot = tmp_path / "robot.toml"
    robot.write_text(DEFAULT_ROBOT.read_text().replace("110.0, -4.5]", "0.0, -4.5]").replace("80.0, -406.0]", "0.0, -406.0]"))
    out = tmp_path / "out"
    out.mkdir()
    r = cli("generate", "--robot", str(robot), "--out", str(out))
    assert r.returncode == 2 and "robot.toml: the legs' Jacobian" in r.stderr and "singular" in r.stderr, r.stderr
    assert list(out.iterdir()) == []
