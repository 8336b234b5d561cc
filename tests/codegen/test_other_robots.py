"""Nothing of the PARR is hard-coded: other robot files (tests/robot_variants.py) still give C within their proven
bound, and that bound within the 50 nm the bundled robot is held to.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import build_host
from robot_variants import ROBOTS, write_robot

from parr_codegen import api
from parr_codegen.api import Family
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
    status, out = host.call(IK.name, args)
    m_status, m_out = run(low.function(IK.name), low, args)
    assert np.array_equal(out, m_out)
    ref = ik_lengths(robot, *(a * 2.0**-low.angle_frac for a in args))
    assert np.abs(out * 2.0**-low.length_frac - ref).max() <= low.function(IK.name).bound <= BOUND_LIMIT_MM


def test_other_robot_single_axis(asym):
    robot, cal, low, host = asym
    for fn in api.of_family(Family.SINGLE_AXIS):
        lo, hi = low.limits_q[fn.axis]
        x = np.arange(lo, hi + 1, 1999)
        _, out = host.call(fn.name, [x])
        ref = function_lengths(fn, robot, cal, x * 2.0**-low.angle_frac)
        assert np.abs(out * 2.0**-low.length_frac - ref).max() <= low.function(fn.name).bound
