"""Nothing of the PARR is hard-coded: other robot files (tests/robot_variants.py) still give C within their proven
bound, and that bound within the 50 nm the bundled robot is held to.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PRIOR, build_host
from reach_helpers import assert_reach_exact
from robot_variants import ROBOTS, write_robot

from parr_codegen import api
from parr_codegen.api import Family, Status
from parr_codegen.codegen.generate import design, generate
from parr_codegen.fixedpoint.model import run
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import load_robot
from parr_codegen.kinematics.reference import function_lengths, ik_lengths

IK = api.of_family(Family.IK)[0]
#: PARR_ERROR_BOUND_IK_NM's limit for the bundled robot (the performance issue), held on these robots too
BOUND_LIMIT_MM = 50e-6


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def asym(request, tmp_path_factory):
    d = tmp_path_factory.mktemp(request.param)
    robot = load_robot(write_robot(request.param, d))
    cal = load_calibration()
    low = design(robot, cal)
    for name, body in generate(robot, cal, lowered=low).items():
        (d / name).write_text(body)
    return robot, cal, low, build_host(d, d)


def test_other_robot_full_ik(asym):
    robot, _, low, host = asym
    rng = np.random.default_rng(5)
    lq = low.limits_q
    args = [rng.integers(lq[ax][0], lq[ax][1] + 1, 20_000) for ax in IK.angles]
    prior = np.tile(PRIOR, (len(args[0]), 1))
    status, out = host.call(IK.name, args, PRIOR)
    m_status, m_out = run(low.function(IK.name), low, args, prior=prior)
    assert np.array_equal(status, m_status) and np.array_equal(out, m_out)
    ref = ik_lengths(robot, *(a * 2.0**-low.angle_frac for a in args))
    bound = low.function(IK.name).bound
    assert_reach_exact(status, out, prior, ref, low, bound, f"{IK.name} ({robot.source_name})", expect_both=False)
    written = status != Status.OUT_OF_REACH
    assert np.abs(out[written] * 2.0**-low.length_frac - ref[written]).max() <= bound <= BOUND_LIMIT_MM


def test_other_robot_single_axis(asym):
    robot, cal, low, host = asym
    for fn in api.of_family(Family.SINGLE_AXIS):
        lo, hi = low.limits_q[fn.axis]
        x = np.arange(lo, hi + 1, 1999)
        prior = np.tile(PRIOR, (len(x), 1))
        status, out = host.call(fn.name, [x], PRIOR)
        m_status, m_out = run(low.function(fn.name), low, [x], prior=prior)
        assert np.array_equal(status, m_status) and np.array_equal(out, m_out)
        ref = function_lengths(fn, robot, cal, x * 2.0**-low.angle_frac)
        bound = low.function(fn.name).bound
        assert_reach_exact(status, out, prior, ref, low, bound, fn.name, expect_both=False)
        if any(p.reach for p in low.function(fn.name).pieces):   # a piece that tests the reach is seen refusing
            assert np.any(status == Status.OUT_OF_REACH), fn.name
        written = status != Status.OUT_OF_REACH
        assert np.abs(out[written] * 2.0**-low.length_frac - ref[written]).max() <= bound
