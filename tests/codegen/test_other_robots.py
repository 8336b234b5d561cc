"""Nothing of the PARR is hard-coded: other robot files still give C within their proven bound.

The second robot has coordinates whose ratios are powers of two: two constants then round to the same integer
in different Q-formats, which once made the shared-subexpression cache return the wrong one (a 0.3 mm error
under a "proven" 12 nm bound, found in review).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import build_host

from parr_codegen import api
from parr_codegen.api import Family
from parr_codegen.codegen.generate import design, generate
from parr_codegen.fixedpoint.model import run
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import DEFAULT_ROBOT, load_robot
from parr_codegen.kinematics.reference import function_lengths, ik_lengths

ROBOTS = {"asymmetric": {
    "r_M = [0.0, 0.0, 0.0]": "r_M = [0.5, -1.0, 2.0]",
    "B1 = [120.0, 110.0, -4.5]": "B1 = [121.3, 108.2, -4.1]",
    "B2 = [-120.0, 110.0, -4.5]": "B2 = [-118.9, 111.7, -5.2]",
    "A1 = [175.0, 80.0, -406.0]": "A1 = [176.2, 79.4, -405.3]",
    "A2 = [-175.0, 80.0, -406.0]": "A2 = [-174.1, 81.3, -407.4]",
    "gamma = [-36.0, 36.0]": "gamma = [-30.0, 33.5]",
}, "power_of_two_ratios": {
    "B1 = [120.0, 110.0, -4.5]": "B1 = [176.0, 80.0, -4.0]",
    "B2 = [-120.0, 110.0, -4.5]": "B2 = [-176.0, 80.0, -4.0]",
    "A1 = [175.0, 80.0, -406.0]": "A1 = [96.0, 192.0, -400.0]",
    "A2 = [-175.0, 80.0, -406.0]": "A2 = [-96.0, 192.0, -400.0]",
}}

IK = api.of_family(Family.IK)[0]


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def asym(request, tmp_path_factory):
    d = tmp_path_factory.mktemp(request.param)
    text = DEFAULT_ROBOT.read_text()
    for old, new in ROBOTS[request.param].items():
        assert old in text
        text = text.replace(old, new)
    (d / "robot.toml").write_text(text)
    robot = load_robot(d / "robot.toml")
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
    assert np.abs(out * 2.0**-low.length_frac - ref).max() <= low.function(IK.name).bound <= 1e-3


def test_other_robot_single_axis(asym):
    robot, cal, low, host = asym
    for fn in api.of_family(Family.SINGLE_AXIS):
        lo, hi = low.limits_q[fn.axis]
        x = np.arange(lo, hi + 1, 1999)
        _, out = host.call(fn.name, [x])
        ref = function_lengths(fn, robot, cal, x * 2.0**-low.angle_frac)
        assert np.abs(out * 2.0**-low.length_frac - ref).max() <= low.function(fn.name).bound
