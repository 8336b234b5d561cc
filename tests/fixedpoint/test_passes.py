"""Each lowering pass can be switched off, and the design stays proven and bit-exact either way."""

from __future__ import annotations

import numpy as np
import pytest

from parr_codegen.codegen.generate import design
from parr_codegen.fixedpoint.model import run
from parr_codegen.fixedpoint.passes import DESCRIPTIONS, Passes
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import load_robot
from parr_codegen.kinematics.reference import ik_lengths


def test_unknown_pass_is_refused():
    with pytest.raises(ValueError, match="unknown lowering pass"):
        Passes.without("magic")


@pytest.mark.parametrize("off", [(), *((n,) for n in DESCRIPTIONS), tuple(DESCRIPTIONS)])
def test_all_on_each_pass_off_and_all_off_stay_within_the_bound(off):
    """The eight configurations the bench measures; lengths against the float64 reference (its own error is ~1e-13 mm)."""
    robot = load_robot()
    low = design(robot, load_calibration(), Passes.without(*off))
    fn = low.function("parr_ik")
    assert (len(fn.pieces[0].tables) == 1) == ("segments" not in off)
    rng = np.random.default_rng(3)
    args = [rng.integers(low.limits_q[ax][0], low.limits_q[ax][1] + 1, 5000) for ax in ("alpha", "beta", "gamma")]
    _, out = run(low.geometry, low, args)   # parr_ik without its reach test: every pose written; the model checks every proven range
    ref = ik_lengths(robot, *(a * 2.0**-low.angle_frac for a in args))
    assert np.abs(out * 2.0**-low.length_frac - ref).max() <= fn.bound <= 50e-6
