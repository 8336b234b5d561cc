"""The SymPy derivation agrees with the independent float64 reference and with eq. 6."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from parr_codegen.kinematics.reference import ik_lengths
from parr_codegen.kinematics.symbolic import TRIG, derive, nested, theta


@pytest.fixture(scope="module")
def deriv(robot):
    return derive(robot)


def _trig_values(a, b, g):
    return {TRIG["alpha"][0]: np.sin(a), TRIG["alpha"][1]: np.cos(a), TRIG["beta"][0]: np.sin(b),
            TRIG["beta"][1]: np.cos(b), TRIG["gamma"][0]: np.sin(g), TRIG["gamma"][1]: np.cos(g)}


def test_expanded_l_squared_matches_reference(robot, deriv):
    rng = np.random.default_rng(4)
    for _ in range(50):
        a, b, g = (rng.uniform(*robot.limits_deg[ax]) for ax in ("alpha", "beta", "gamma"))
        vals = _trig_values(*np.radians([a, b, g]))
        ref = ik_lengths(robot, a, b, g)
        for i in range(2):
            assert float(deriv.l_sq[i].subs(vals)) == pytest.approx(ref[i] ** 2, rel=1e-12)
        e, o = float(nested(deriv.even).subs(vals)), float(nested(deriv.odd).subs(vals))
        assert e + o == pytest.approx(ref[0] ** 2, rel=1e-12) and e - o == pytest.approx(ref[1] ** 2, rel=1e-12)


def test_home_length_is_eq6(deriv):
    home = {s: (0 if s.name.startswith("s_") else 1) for pair in TRIG.values() for s in pair}
    assert float(sp.sqrt(deriv.l_sq[0].subs(home))) == pytest.approx(406.358524, abs=1e-6)
    assert deriv.home_length() == pytest.approx(406.358524, abs=1e-6)


def test_legs_share_terms(deriv):
    """The even/odd split: each part has fewer terms than one leg (the mirror symmetry of the PARR)."""
    n_leg = len(sp.Add.make_args(deriv.l_sq[0]))
    assert len(sp.Add.make_args(deriv.even)) < n_leg and len(sp.Add.make_args(deriv.odd)) < n_leg


def test_single_axis_specialisation(robot, deriv):
    for axis in ("alpha", "beta"):
        f = [sp.lambdify(theta, e, "numpy") for e in deriv.single_axis_lengths(axis)]
        x = np.linspace(*robot.limits_deg[axis], 101)
        zero = np.zeros_like(x)
        ref = ik_lengths(robot, x, zero, zero) if axis == "alpha" else ik_lengths(robot, zero, x, zero)
        assert np.allclose(f[0](x), ref[:, 0], rtol=1e-13) and np.allclose(f[1](x), ref[:, 1], rtol=1e-13)
