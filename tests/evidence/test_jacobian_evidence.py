"""parr_jacobian's evidence: its box partition covers int32^3, Eva proves its contract on the boxes outside the
MAW and on MAW boxes, the interval checks vouch for every approximation it carries (and catch a wrong constant),
Gappa proves its rounding goals, and the bound composed from the proven parts is the header's macro."""

from __future__ import annotations

import dataclasses

import pytest

from parr_codegen.codegen.generate import generate
from parr_codegen.evidence import approx_check, boxes, bound_proof, bounds, driver, eva, gappa
from parr_codegen.fixedpoint.design import rates_function
from parr_codegen.fixedpoint.ops import Kind
from parr_codegen.kinematics.symbolic import derive

#: MAW boxes Eva analyses here (the whole partition is `generate --evidence`'s: about 140 s)
MAW_BOXES = 6


@pytest.fixture(scope="module")
def jfb(lowered):
    return boxes.function_boxes(rates_function(lowered.jacobian), lowered)


def test_partition_covers_int32_exactly(jfb):
    assert jfb.unresolved == 0
    assert jfb.count("out of range") == 6
    assert jfb.function == "parr_jacobian"


@pytest.mark.usefixtures("frama_c")
def test_eva_proves_the_contract_on_out_of_range_and_maw_boxes(lowered, robot, cal, jfb, tmp_path):
    for name, text in generate(robot, cal, lowered=lowered).items():
        (tmp_path / name).write_text(text)
    maw = [b for b in jfb.boxes if not b.region.startswith("out of range")]
    some = boxes.FunctionBoxes(jfb.function, jfb.args, tuple(b for b in jfb.boxes if b.region.startswith("out of"))
                               + tuple(maw[:: max(1, len(maw) // MAW_BOXES)][:MAW_BOXES]), 0)
    (job,) = driver.jobs(lowered, [some])
    assert "int32_t jac[2][3]" in job.driver
    (tmp_path / "eva_drv.c").write_text(job.driver)
    res = eva.run_job(job.name, job.function, [tmp_path / "eva_drv.c", tmp_path / "parr_kinematics.c",
                                               f"-cpp-extra-args=-I{tmp_path}"], len(job.boxes), tmp_path / "drv.log")
    assert res.proven, res.alarms + res.unproven
    assert res.properties["Assertions"][0] > 150


def _jacobian_checks(low, robot):
    jd = low.jacobian
    out = approx_check.sin_cos_checks(jd.name, jd.piece)
    for table in jd.piece.tables:
        out += approx_check.table_checks(jd.name, jd.piece, table)
    return out + approx_check.jacobian_checks(jd, derive(robot))


def test_interval_checks_cover_every_approximation(lowered, robot):
    checks = _jacobian_checks(lowered, robot)
    assert all(c.ok for c in checks), [c for c in checks if not c.ok]
    assert sum("(pi/180)/l" in c.kernel for c in checks) >= 10   # the 1/l table's segments
    assert sum(c.kernel.startswith("H_") for c in checks) == 6
    assert not [u for u in bound_proof.uncovered(lowered, checks) if u.startswith("parr_jacobian")]


def test_a_wrong_h_constant_fails_its_interval_check(lowered, robot):
    jd = lowered.jacobian
    ops = list(jd.piece.ops)
    ik = {op.name for op in lowered.function("parr_ik").pieces[0].ops}
    k = next(i for i, op in enumerate(ops) if op.kind is Kind.MULC and op.name not in ik)   # a constant of H
    ops[k] = dataclasses.replace(ops[k], const=ops[k].const + 4096)
    bad = dataclasses.replace(jd, piece=dataclasses.replace(jd.piece, ops=tuple(ops)))
    checks = approx_check.jacobian_checks(bad, derive(robot))
    assert not all(c.ok for c in checks)


@pytest.mark.usefixtures("gappa_tool")
def test_gappa_proves_its_goals_and_the_macro_holds_their_sum(lowered, robot, cal, tmp_path):
    jd = lowered.jacobian
    scripts = [s for s in gappa.scripts(lowered) if s.function == jd.name]
    assert {s.goal for s in scripts} >= {n for row in jd.jac for n in row}
    sample = {s.goal: s for s in scripts}.values()   # one segment of each goal (all: generate --evidence)
    results = gappa.run_all(list(sample), tmp_path, 2, False)
    assert all(r.proven for r in results), [r.script.where for r in results if not r.proven]
    proven = bound_proof.proven_rounding(results)
    composed = bounds.compose_jacobian(lowered, proven)
    header = generate(robot, cal, lowered=lowered)["parr_kinematics.h"]
    assert bounds.rates_problem(composed, "nm/deg", header) is None
    assert composed.total <= jd.bound * 1.0000001
