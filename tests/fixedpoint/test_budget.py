"""Error budgets: sensitivities of l_i to each sin/cos term, and the equal-contribution allocation."""

from __future__ import annotations

import math

import sympy as sp

from parr_codegen.fixedpoint.budget import allocate, sensitivities
from parr_codegen.inputs.robot import load_robot
from parr_codegen.kinematics.symbolic import TRIG, derive


def test_sensitivity_matches_a_finite_difference():
    robot = load_robot()
    deriv = derive(robot)
    s_a = TRIG["alpha"][0]
    sens = sensitivities(deriv.l_sq, [s_a], TRIG, robot.limits_deg)
    # at one pose: dl1/ds_alpha = d(l1^2)/ds_alpha / (2 l1); the scan's max is at least that
    pose = {s: (0.0 if s.name.startswith("s_") else 1.0) for ax in TRIG for s in TRIG[ax]}
    d = float(sp.diff(deriv.l_sq[0], s_a).subs(pose)) / (2 * math.sqrt(float(deriv.l_sq[0].subs(pose))))
    assert sens[s_a] >= abs(d) > 0


def test_allocation_gives_equal_contributions():
    a, b, c = sp.symbols("a b c")
    out = allocate({a: 100.0, b: 10.0, c: 0.0}, 6e-6)
    assert math.isclose(out[a] * 100.0, out[b] * 10.0) and math.isclose(out[a] * 100.0, 3e-6)
    assert out[c] == 1e-2     # no effect on l: the coarsest fit
