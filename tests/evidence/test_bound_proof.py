"""Every error bound proven by parts: Gappa proves each stage's rounding from the IR, interval arithmetic each
kernel's approximation, and each header macro must lie within [proven sum, 1.05 x proven sum]. The breakages a
sampling test cannot see (an under-claimed bound sits below the measured error's slack) must each fail it, naming
what failed."""

from __future__ import annotations

import dataclasses

import pytest

from parr_codegen.codegen.generate import design
from parr_codegen.evidence import approx_check, bounds, gappa
from parr_codegen.evidence.bound_proof import prove_bounds
from parr_codegen.fixedpoint.ops import Kind
from parr_codegen.inputs.calibration import load_calibration

IK = "parr_ik"


def _with_piece(low, fn_name, piece):
    fns = tuple(dataclasses.replace(f, pieces=(piece,) + f.pieces[1:]) if f.name == fn_name else f
                for f in low.functions)
    return dataclasses.replace(low, functions=fns)


def _with_op(piece, name, **changes):
    return dataclasses.replace(piece, ops=tuple(dataclasses.replace(op, **changes) if op.name == name else op
                                                for op in piece.ops))


@pytest.fixture(scope="module")
def header(generated_dir):
    return (generated_dir / "parr_kinematics.h").read_text()


def test_bundled_bounds_proven(gappa_tool, lowered, robot, cal, header, tmp_path):
    bp = prove_bounds(lowered, robot, cal, header, tmp_path, certify=False)   # Coq: make prove, and the test below
    assert bp.problems == []
    assert len(bp.results) >= 70 and all(r.proven for r in bp.results)
    assert {c.function for c in bp.composed} == {IK, "parr_ik_dopl", "parr_ik_inev"}
    macros = bounds.header_macros(header)
    for c in bp.composed:   # the header holds the proven sum, within the slack
        assert c.total_nm <= macros[c.macro] <= c.allowed_nm
        assert c.rounding > 0 and c.approximation > 0
    # every script says what it proves and is written where the report points
    assert all((tmp_path / f"{r.script.name}.g").is_file() for r in bp.results)
    assert "fixed<-" in bp.results[0].script.text


def test_actuator_build_bounds_proven(gappa_tool, robot, bidirectional_calibration, tmp_path):
    from parr_codegen.codegen.generate import generate
    cal = load_calibration(bidirectional_calibration[1], robot)
    low = design(robot, cal)
    header = generate(robot, cal, lowered=low)["parr_kinematics.h"]
    bp = prove_bounds(low, robot, cal, header, tmp_path, certify=False)
    assert bp.problems == []
    track = [r for r in bp.results if r.script.function == "parr_ik_track"]
    # l1, l2 and the servo: an h^-1 kernel and a command each
    assert {r.script.piece for r in track} == {f"{ch} {what}" for ch in ("l1", "l2", "servo")
                                               for what in ("h^-1 kernel", "command")}
    assert bp.servo_bound is not None and 0 < bp.servo_bound * 1e6 <= low.track.servo_bound_udeg


def test_bound_scaled_by_0_7_fails(gappa_tool, lowered, robot, cal, header, tmp_path):
    macro = "PARR_ERROR_BOUND_IK_NM"
    stated = bounds.header_macros(header)[macro]
    scaled = header.replace(f"#define {macro} {stated}\n", f"#define {macro} {int(stated * 0.7)}\n")
    assert scaled != header
    results = gappa.run_all(gappa.scripts(lowered), tmp_path)
    from parr_codegen.evidence.bound_proof import proven_rounding
    problems = bounds.check(bounds.compose_all(lowered, proven_rounding(results)), scaled)
    assert len(problems) == 1 and problems[0].startswith(f"{IK}: {macro} = {int(stated * 0.7)} nm is below")


def test_horner_coefficient_off_by_one_lsb_fails(lowered):
    """c0 of cos(alpha)'s Horner scheme one LSB up, the bound left as it was: the interval check evaluates the
    polynomial the IR holds, so the approximation it carries no longer covers it."""
    piece = lowered.function(IK).pieces[0]
    k = next(k for k in piece.kernels if k.function.startswith("cos(alpha"))
    op = next(op for op in piece.ops if op.name == k.output)
    assert op.kind is Kind.ADDC
    before = [c for c in approx_check.sin_cos_checks(IK, piece) if c.kernel == k.function]
    assert before and all(c.ok for c in before)
    bad = _with_op(piece, op.name, const=op.const + 1)
    after = [c for c in approx_check.sin_cos_checks(IK, bad) if c.kernel == k.function]
    assert [c.ok for c in after] == [False], after
    assert after[0].rigorous > after[0].claimed


def test_shift_off_by_one_fails(gappa_tool, lowered, tmp_path):
    """One product of l^2 shifted one bit too far: the C's value is half its meaning, and Gappa refuses the
    stage's claim, naming the function, the piece and the goal."""
    piece = lowered.function(IK).pieces[0]
    op = next(op for op in piece.ops if op.kind is Kind.MUL and op.name.startswith("t"))
    bad = _with_op(piece, op.name, shift=op.shift + 1)
    results = gappa.run_all(gappa.piece_scripts(IK, bad.label, list(bad.ops), list(bad.outputs)), tmp_path)
    refused = [r for r in results if not r.proven]
    assert refused, "a shift off by one passed Gappa"
    assert all(r.script.function == IK and r.script.piece == piece.label for r in refused)
    assert {r.script.goal for r in refused} <= {"t_l1", "t_l2"}
    assert all(r.best is None or r.best > r.script.claim for r in refused)


def test_segment_bound_for_the_wrong_interval_fails(lowered):
    """The square-root table's worst segment with the bound of its neighbour's interval: the check bounds each
    segment on its own inputs, and names it."""
    piece = lowered.function(IK).pieces[0]
    (table,) = piece.tables
    j = max(range(table.n_segments - 1), key=lambda i: table.errors[i])
    errors = list(table.errors)
    errors[j] = table.errors[j + 1]
    bad = dataclasses.replace(table, errors=tuple(errors))
    failed = [c for c in approx_check.table_checks(IK, piece, bad) if not c.ok]
    assert [c.kernel for c in failed] == [f"{table.label}, segment {j}"]


def test_mulc_shift_off_by_one_in_l_squared_fails(robot, lowered):
    """A constant of E +- O read one bit off (its MULC's shift): Gappa cannot see it (the constant's format comes
    from the shift, in the C and the ideal alike); the l^2 check against the robot's kinematics does."""
    piece = lowered.function(IK).pieces[0]
    op = next(op for op in piece.ops if op.kind is Kind.MULC and op.name.startswith("t"))
    bad = _with_op(piece, op.name, shift=op.shift + 1)
    from parr_codegen.kinematics.symbolic import derive
    failed = [c for c in approx_check.polynomial_checks(IK, bad, derive(robot)) if not c.ok]
    assert failed and all(c.kernel.startswith(("t_l1", "t_l2")) for c in failed)


def test_argument_map_off_fails(robot, cal, lowered):
    """A single-axis piece whose kernel variable reads theta / 32 instead of theta / 16 (the exact view's shift):
    the check starts from the argument, so the polynomial no longer approximates l(theta)."""
    from parr_codegen.kinematics.symbolic import derive
    fn = lowered.function("parr_ik_dopl")
    piece = fn.pieces[0]
    scale = next(op for op in piece.ops if op.kind is Kind.SCALE)
    bad = _with_op(piece, scale.name, shift=scale.shift + 1)
    checks = approx_check.single_axis_checks(fn.name, bad, derive(robot), cal)
    assert checks and not any(c.ok for c in checks)


def test_wrong_gappa_hint_is_not_proven(gappa_tool, robot, bidirectional_calibration, tmp_path):
    """Gappa only warns when a rewriting hint is not an identity, and goes on with it: that warning fails."""
    low = design(robot, load_calibration(bidirectional_calibration[1], robot))
    script = gappa.track_script(low, low.track.legs[0])
    assert gappa.run_one(script, tmp_path / "good.g").proven
    hint = next(line for line in script.text.splitlines() if line.startswith("acc -> "))
    first = hint.split()[2]
    wrong = dataclasses.replace(script, text=script.text.replace(hint, hint.replace(first, "1b-3", 1)))
    result = gappa.run_one(wrong, tmp_path / "bad.g")
    assert not result.proven


def test_uncovered_approximation_fails(robot, cal, lowered):
    """An op that carries an approximation no interval check covers is named: its part of the bound would be
    the generator's word only."""
    from parr_codegen.evidence.bound_proof import uncovered
    fn = lowered.function("parr_ik_dopl")
    piece = fn.pieces[0]
    inner = next(op for op in piece.ops if op.kind is Kind.ADDC and op.name not in piece.outputs)
    bad = _with_piece(lowered, fn.name, _with_op(piece, inner.name, approx=1e-9))
    assert uncovered(lowered, approx_check.checks(lowered, robot, cal)) == []
    problems = uncovered(bad, approx_check.checks(bad, robot, cal))
    assert len(problems) == 1 and inner.name in problems[0] and piece.label in problems[0]


def test_gappa_certificates_are_checked_by_coq(coq_tool, lowered, tmp_path):
    """Gappa's proof of a goal, as a Coq script (gappa -Bcoq), is accepted by coqc; a goal Gappa cannot prove gets
    no certificate."""
    assert gappa.coq_available()
    piece = lowered.function("parr_ik_dopl").pieces[0]
    (script,) = gappa.piece_scripts("parr_ik_dopl", piece.label, list(piece.ops), list(piece.outputs))
    result = gappa.run_one(script, tmp_path / "goal.g", certify=True)
    assert result.proven and result.certified is True
    assert "Require Import Gappa.Gappa_library." in (tmp_path / "goal.v").read_text()
    tight = dataclasses.replace(script, claim=script.claim / 2,
                                text=script.text.replace(gappa.exact_literal(script.claim),
                                                         gappa.exact_literal(script.claim / 2)))
    refused = gappa.run_one(tight, tmp_path / "tight.g", certify=True)
    assert not refused.proven and refused.certified is None


def test_a_macro_problem_speaks_its_own_unit() -> None:
    """The servo's macro is in micro-degrees: its problems say udeg, the legs' nm (one rule, bounds.macro_problem)."""
    low = bounds.macro_problem("parr_ik_track", "PARR_ERROR_BOUND_IK_TRACK_SERVO_UDEG", 100, 120e-6, unit="udeg")
    assert low == ("parr_ik_track: PARR_ERROR_BOUND_IK_TRACK_SERVO_UDEG = 100 udeg is below the proven bound "
                   "120.000 udeg")
    high = bounds.macro_problem("parr_ik", "PARR_ERROR_BOUND_IK_NM", 1000, 28.7e-6)
    assert high is not None and high.startswith("parr_ik: PARR_ERROR_BOUND_IK_NM = 1000 nm is more than")
    assert bounds.macro_problem("parr_ik", "PARR_ERROR_BOUND_IK_NM", 29, 28.7e-6) is None
