"""The bench harness: deterministic, accurate where it must be, and its CLI writes the table."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest

from parr_codegen import api
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import load_robot
from parr_codegen.target.bench import VariantReport

N = 30  # points per function: enough to exercise every path of the harness, quick


@pytest.fixture(scope="module")
def reports(emulator: None, tmp_path_factory: pytest.TempPathFactory) -> list[list[VariantReport]]:
    from parr_codegen.cli.bench import _generate_into
    from parr_codegen.target.bench import run_bench

    robot, cal = load_robot(), load_calibration()
    runs = [run_bench(_generate_into(robot, cal), robot, cal, tmp_path_factory.mktemp(f"bench{i}"), N)
            for i in range(2)]
    return runs


def test_bench_is_deterministic(reports: list[list[VariantReport]]) -> None:
    first, second = reports
    assert first == second


def test_fixed_point_errors_within_its_bound(reports: list[list[VariantReport]]) -> None:
    fixed = next(r for r in reports[0] if r.numeric == "fixed")
    for f in fixed.functions:
        own = fixed.function_bounds_nm.get(f.function, fixed.error_bound_nm)   # parr_ik_track: its own test
        assert 0 <= f.max_error_nm <= own <= fixed.error_bound_nm, f


def test_profile_accounts_for_every_instruction(reports: list[list[VariantReport]]) -> None:
    """The per-part profile of parr_ik sums to its count, and each part is really there."""
    fixed = next(r for r in reports[0] if r.numeric == "fixed")
    ik = next(f for f in fixed.functions if f.function == "parr_ik")
    parts = dict(ik.parts)
    assert set(parts) == {"trig", "l^2", "square roots", "range checks", "reach test", "entry/exit"}
    assert abs(sum(parts.values()) - ik.mean_all) < 1e-9
    assert all(n > 0 for n in parts.values()), parts
    assert parts["reach test"] <= 8, parts   # the budget of the actuators' reach test
    assert not any(f.parts for f in fixed.functions if f.function != "parr_ik")


def test_integer_code_is_cheaper_than_soft_float(reports: list[list[VariantReport]]) -> None:
    by = {r.numeric: {f.function: f for f in r.functions} for r in reports[0]}
    for fn in by["fixed"]:
        fixed, f32, f64 = (by[v][fn].mean_all for v in ("fixed", "float32", "float64"))
        assert 0 < fixed < f32 < f64, (fn, fixed, f32, f64)
        assert by["fixed"][fn].calls == (N if fn != "parr_ik_track" else len(track_path_points()))


def test_jacobian_rows_within_its_bound_and_cheaper_than_soft_float(reports: list[list[VariantReport]]) -> None:
    """parr_jacobian is benched in every variant at parr_ik's points: the fixed build within its proven macro of
    the float64 derivative, the floats no better than float32's precision allows, and the integer code cheaper."""
    by = {r.numeric: r.jacobian for r in reports[0]}
    assert all(j is not None for j in by.values())
    fixed, f32, f64 = by["fixed"], by["float32"], by["float64"]
    assert fixed.count.calls == f32.count.calls == f64.count.calls > N // 2
    assert 0 <= fixed.max_error_nm_per_deg <= fixed.bound_nm_per_deg
    assert f32.bound_nm_per_deg == f64.bound_nm_per_deg == -1    # baselines: no proven bound
    assert 0 < fixed.count.mean < f32.count.mean < f64.count.mean
    assert f64.max_error_nm_per_deg < 0.01                       # the int32 format's LSB is 0.0037 nm/deg
    assert fixed.count.ratio == fixed.count.mean / fixed.count.ik_mean


def test_ik_rates_rows_within_its_bound_and_cheaper_than_soft_float(reports: list[list[VariantReport]]) -> None:
    """parr_ik_rates is benched in every variant at parr_ik's points with seeded angle rates: the fixed build within
    its proven macro of J w (float64), the float64 build at its format's LSB, and the integer code cheaper."""
    by = {r.numeric: next(c for c in r.calls if c.function == "parr_ik_rates") for r in reports[0]}
    fixed, f32, f64 = by["fixed"], by["float32"], by["float64"]
    assert fixed.count.calls == f32.count.calls == f64.count.calls > N // 2
    assert 0 <= fixed.max_error <= fixed.bound and f32.bound == f64.bound == -1
    assert 0 < fixed.count.mean < f32.count.mean < f64.count.mean
    assert f64.max_error < 0.2        # the speed format's LSB is 0.24 nm/s: float64 rounds to it
    assert fixed.count.ratio == fixed.count.mean / fixed.count.ik_mean


def test_joint_torques_rows_within_its_bound_and_cheaper_than_soft_float(reports: list[list[VariantReport]]) -> None:
    """parr_joint_torques is benched in every variant at parr_ik's points with seeded forces and servo torques: the
    fixed build within its proven macro of J_SI^T force (float64), the float64 build near its format's LSB, and the
    integer code cheaper."""
    by = {r.numeric: next(c for c in r.calls if c.function == "parr_joint_torques") for r in reports[0]}
    fixed, f32, f64 = by["fixed"], by["float32"], by["float64"]
    assert fixed.count.calls == f32.count.calls == f64.count.calls > N // 2
    assert 0 <= fixed.max_error <= fixed.bound and f32.bound == f64.bound == -1
    assert 0 < fixed.count.mean < f32.count.mean < f64.count.mean
    assert f64.max_error < 1.0        # the torque format's LSB is 0.95 uN m: float64 rounds to it
    assert fixed.count.ratio == fixed.count.mean / fixed.count.ik_mean


def test_bench_cli_writes_the_table_and_measures_every_pass(emulator: None, tmp_path: Path) -> None:
    """The CLI's file: every variant's row per function, and the pass table (parr_ik with each lowering pass off,
    then all off): one row per pass, none cheaper than all on, and all off costs instructions."""
    from typer.testing import CliRunner

    from parr_codegen.cli import app
    from parr_codegen.fixedpoint.passes import DESCRIPTIONS

    out = tmp_path / "BENCHMARKS.md"
    result = CliRunner().invoke(app, ["bench", "--points", "5", "--out", str(out)])
    assert result.exit_code == 0, result.output
    text = out.read_text()
    assert "make bench" in text
    for variant in ("fixed", "float32", "float64"):
        for fn in api.FUNCTIONS:
            assert f"| {variant} | `{fn.name}` |" in text
    for title in ("## `parr_jacobian`", "## `parr_ik_rates`", "## `parr_joint_torques`"):   # each: 3 variants, budget
        start = text.index(title)
        section = text[start:text.index("\n## ", start + 1)]
        assert [line.split("|")[1].strip() for line in section.splitlines()
                if line.startswith("| f")] == ["fixed", "float32", "float64"], title
        assert "x `parr_ik`'s instructions, budget <= 1.6 x: **" in section, title
    table = text[text.index("## What each lowering pass buys"):].split("\n")
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in table
            if line.startswith("| ") and ("without `" in line or line.startswith(("| all on", "| all off")))]
    assert [r[0] for r in rows] == ["all on", *(f"without `{n}`" for n in DESCRIPTIONS), "all off"]
    counts = [float(r[2]) for r in rows]
    bound_on = int(rows[0][4])
    assert counts[-1] > counts[0] and 0 < bound_on <= 50
    assert all(c >= counts[0] for c in counts[1:]), rows


def test_fixed_point_meets_instruction_targets(reports: list[list[VariantReport]]) -> None:
    """Counts are deterministic for a given compiler: a generator change that costs speed fails here."""
    fixed = next(r for r in reports[0] if r.numeric == "fixed")
    for f in fixed.functions:
        if f.function == "parr_ik_track":
            continue   # its own budget: test_track_cost_within_budget
        limit = api.function(f.function).instructions_max
        if f.in_domain:
            assert f.mean_in_domain <= limit, f
        assert f.mean_all <= limit, f
    assert [f.function for f in fixed.functions if f.function != "parr_ik_track"] == [f.name for f in api.FUNCTIONS]


def track_path_points() -> list[tuple[int, ...]]:
    from parr_codegen.target.bench import TRACK_WALK
    from parr_codegen.target.build import header_constants
    from parr_codegen.target.vectors import Limits, track_path
    from target.conftest import COMMITTED_GEN

    with tempfile.TemporaryDirectory() as tmp:
        return track_path(Limits.from_constants(header_constants(COMMITTED_GEN, Path(tmp))), TRACK_WALK)


@pytest.fixture(scope="module", params=["mild", "backlash+servo"])
def actuator_report(request, emulator: None, tmp_path_factory: pytest.TempPathFactory) -> tuple[VariantReport, int]:
    """The fixed-point build of an actuator-model calibration (built in Python: tests/track_helpers.py)."""
    from track_helpers import actuator_calibration

    from parr_codegen.codegen.generate import design, generate
    from parr_codegen.codegen.track import lower_track
    from parr_codegen.target.bench import (
        bench_variant,
        reference_lengths,
        track_reference,
    )
    from parr_codegen.target.build import header_constants
    from parr_codegen.target.vectors import Limits, random_points, track_path

    robot = load_robot()
    cal = actuator_calibration(load_calibration(), request.param)
    work = tmp_path_factory.mktemp(f"bench_{request.param}")
    src = work / "src"
    src.mkdir()
    for name, text in generate(robot, cal).items():
        (src / name).write_text(text)
    consts = header_constants(src, work)
    points = random_points(Limits.from_constants(consts), N)
    ref = reference_lengths(robot, cal, points, consts["ANGLE_FRAC_BITS"])
    from parr_codegen.target.bench import TRACK_WALK
    points["parr_ik_track"] = track_path(Limits.from_constants(consts), TRACK_WALK)
    ref["parr_ik_track"] = track_reference(robot, cal, points["parr_ik_track"], consts["ANGLE_FRAC_BITS"])
    bound_nm = lower_track(cal, design(robot, cal)).bound_nm
    return bench_variant("fixed", src, work, points, ref, consts["ANGLE_FRAC_BITS"]), bound_nm


def test_track_cost_within_budget(actuator_report: tuple[VariantReport, int]) -> None:
    """parr_ik_track with an actuator model: <= 400 instructions in every call of the path, <= 64 B of state."""
    from parr_codegen.target.bench import TRACK_STATE_TARGET, TRACK_TARGET

    actuator_report = actuator_report[0]
    track = next(f for f in actuator_report.functions if f.function == "parr_ik_track")
    ik = next(f for f in actuator_report.functions if f.function == "parr_ik")
    assert track.max_all <= TRACK_TARGET, track
    assert 0 < actuator_report.track_state_bytes <= TRACK_STATE_TARGET
    assert track.mean_all > ik.mean_all          # it runs parr_ik's kernels and then the actuator model
    print(f"parr_ik_track: mean {track.mean_all:.1f}, max {track.max_all} instructions "
          f"(parr_ik {ik.mean_all:.1f}), state {actuator_report.track_state_bytes} B")


def test_track_errors_within_its_bound_on_target(actuator_report: tuple[VariantReport, int]) -> None:
    """On the emulated M3 too, along the whole path (cycles with reversals, combined walk)."""
    report, bound_nm = actuator_report
    track = next(f for f in report.functions if f.function == "parr_ik_track")
    assert 0 < track.max_error_nm <= bound_nm, track
    if report.track_servo:      # the servo's command too, against its exact model and its own proven bound
        assert 0 < track.max_servo_error_udeg <= report.servo_bound_udeg, track
    else:                       # *servo is gamma, exactly
        assert track.max_servo_error_udeg == 0.0, track
