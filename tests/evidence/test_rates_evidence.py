"""parr_ik_rates' and parr_joint_torques' evidence: each partition covers int32^6 (the angles' boxes, and each
further argument's rejection: angle rates, forces, the servo's torque), Eva
proves its contract on the rejecting boxes and on MAW boxes, the interval checks vouch for every approximation it
carries, Gappa proves the rounding of each speed from its factors (and refuses a product shifted one bit off), and
the bound composed from the proven parts is the header's macro."""

from __future__ import annotations

import dataclasses

import pytest

from parr_codegen.codegen.generate import generate
from parr_codegen.evidence import approx_check, bound_proof, bounds, boxes, driver, eva, gappa
from parr_codegen.fixedpoint.ops import Kind

FUNCTIONS = ("parr_ik_rates", "parr_joint_torques")
#: MAW boxes Eva analyses here (the whole partition is `generate --evidence`'s: about a minute per function)
MAW_BOXES = 4


@pytest.fixture(scope="module", params=FUNCTIONS)
def rd(request, lowered):
    return lowered.rate_design(request.param)


def test_partition_covers_int32_exactly(rd, lowered):
    fb = boxes.rates_function_boxes(rd, lowered)
    assert fb.unresolved == 0 and fb.args == (*rd.api.angles, *(a.name for a in rd.args))
    # the angles' 6 rejections, then 2 per further argument
    assert fb.count("out of range") == 6 + 2 * len(rd.args)
    maw = [b for b in fb.boxes if not b.region.startswith("out of range")]
    assert all(b.lo[3:] == tuple(-a.limit_q for a in rd.args) for b in maw)


@pytest.mark.usefixtures("frama_c")
def test_eva_proves_the_contract_on_rejecting_and_maw_boxes(lowered, robot, cal, rd, tmp_path):
    for name, text in generate(robot, cal, lowered=lowered).items():
        (tmp_path / name).write_text(text)
    fb = boxes.rates_function_boxes(rd, lowered)
    maw = [b for b in fb.boxes if not b.region.startswith("out of range")]
    some = boxes.FunctionBoxes(fb.function, fb.args, tuple(b for b in fb.boxes if b.region.startswith("out of"))
                               + tuple(maw[:: max(1, len(maw) // MAW_BOXES)][:MAW_BOXES]), 0)
    (job,) = driver.jobs(lowered, [some])
    (tmp_path / "eva_drv.c").write_text(job.driver)
    res = eva.run_job(job.name, job.function, [tmp_path / "eva_drv.c", tmp_path / "parr_kinematics.c",
                                               f"-cpp-extra-args=-I{tmp_path}"], len(job.boxes), tmp_path / "drv.log")
    assert res.proven, res.alarms + res.unproven
    assert res.properties["Assertions"][0] > 150


def test_interval_checks_cover_every_approximation(lowered, robot, cal, rd):
    checks = [c for c in approx_check.checks(lowered, robot, cal) if c.function == rd.name]
    assert all(c.ok for c in checks), [c for c in checks if not c.ok]
    assert sum(c.kernel.startswith("H_") for c in checks) == 6
    assert not [u for u in bound_proof.uncovered(lowered, checks) if u.startswith(rd.name)]


@pytest.mark.usefixtures("gappa_tool")
def test_gappa_proves_its_goals_and_the_macro_holds_their_sum(lowered, robot, cal, rd, tmp_path):
    scripts = gappa.rates_scripts(rd)
    assert {s.goal for s in scripts} >= set(rd.bounded)
    sample = {s.goal: s for s in scripts}.values()   # one segment of each goal (all: generate --evidence)
    results = gappa.run_all(list(sample), tmp_path, 2, False)
    assert all(r.proven for r in results), [r.script.where for r in results if not r.proven]
    proven = bound_proof.proven_rounding(results)
    (composed,) = [c for c in bounds.compose_rates(lowered, proven) if c.function == rd.name]
    header = generate(robot, cal, lowered=lowered)["parr_kinematics.h"]
    assert bounds.rates_problem(composed, rd.bound_unit, header) is None
    assert composed.total <= rd.bound * 1.0000001


@pytest.mark.usefixtures("gappa_tool")
def test_gappa_refuses_an_output_whose_shift_is_off_by_one(rd, tmp_path):
    """The tail script spells the C's ops: a product shifted one bit too far halves the output, and the claim fails."""
    by_name = {op.name: op for op in rd.piece.ops}
    core, todo, target = set(rd.core_ops), [rd.bounded[0]], None
    while target is None:   # a product of the speed's own stage (not parr_jacobian's)
        op = by_name[todo.pop(0)]
        if op.kind is Kind.MUL and op.name not in core:
            target = op
        todo += [n for n in op.operands if n in by_name]
    ops = tuple(dataclasses.replace(op, shift=op.shift + 1) if op.name == target.name else op for op in rd.piece.ops)
    bad = dataclasses.replace(rd, piece=dataclasses.replace(rd.piece, ops=ops))
    script = next(s for s in gappa.rates_scripts(bad) if s.goal == rd.bounded[0])
    (result,) = gappa.run_all([script], tmp_path, 1, False)
    assert not result.proven
