"""The reference: float64 and 40-digit mpmath agree, and reproduce Table 8's l_no and l_yes."""

from __future__ import annotations

import mpmath
import numpy as np
from conftest import paper_array

from parr_codegen.kinematics.reference import (
    calibrated_lengths,
    home_length,
    ik_lengths,
    mp_calibrated_lengths,
    mp_ik_lengths,
)


def test_float64_agrees_with_mpmath(robot, cal):
    rng = np.random.default_rng(9)
    for _ in range(40):
        a, b, g = (rng.uniform(*robot.limits_deg[ax]) for ax in ("alpha", "beta", "gamma"))
        exact = mp_ik_lengths(robot, a, b, g)
        assert np.allclose(ik_lengths(robot, a, b, g), [float(x) for x in exact], rtol=0, atol=1e-11)
    for axis in ("alpha", "beta"):
        for t in np.linspace(*robot.limits_deg[axis], 17):
            exact = mp_calibrated_lengths(robot, cal, axis, t)
            assert np.allclose(calibrated_lengths(robot, cal, axis, t), [float(x) for x in exact], atol=1e-11)


def test_mpmath_uses_enough_digits(robot):
    a = mpmath.mpf(1) / 3
    with mpmath.workdps(60):
        fine = mp_ik_lengths(robot, a, 0, 0)[0]
    assert abs(mp_ik_lengths(robot, a, 0, 0)[0] - fine) < mpmath.mpf(10) ** -30


def test_table8(robot, cal):
    rows = paper_array("table8_do_validation.csv")
    alpha = rows[:, 1]
    l0 = home_length(robot)[0]
    zero = np.zeros_like(alpha)
    assert np.abs(ik_lengths(robot, alpha, zero, zero)[:, 0] - l0 - rows[:, 2]).max() <= 0.0015
    assert np.abs(calibrated_lengths(robot, cal, "alpha", alpha)[:, 0] - l0 - rows[:, 3]).max() <= 0.0015
