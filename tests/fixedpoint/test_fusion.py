"""Amplitude-phase fusion: found where every (cos, sin) pair shares a phase, exact, and refused otherwise."""

from __future__ import annotations

import math

import sympy as sp

from parr_codegen.fixedpoint.factor import _count, cheapest_nesting
from parr_codegen.fixedpoint.fusion import find_phase, rotate
from parr_codegen.inputs.robot import load_robot
from parr_codegen.kinematics.symbolic import HORNER_ORDER, TRIG, derive

s, c, y, z = sp.symbols("s c y z")


def test_common_phase_is_found_and_rotation_collapses_pairs():
    # 3 cos + 4 sin and (4 cos - 3 sin) y: parallel and perpendicular to one direction (atan2(4, 3))
    e = 3 * c + 4 * s + (4 * c - 3 * s) * y + 7 * z
    ph = find_phase([e], s, c)
    assert ph is not None and ph.pairs == 2
    # the direction's angle, brought into (-45, 45] by quarter turns (cos and sin swap roles)
    assert -45 < ph.psi_deg <= 45 and math.isclose(ph.psi_deg, math.degrees(math.atan2(4, 3)) - 90)
    (new,), dropped = rotate([e], s, c, ph.psi_deg)
    assert dropped < 1e-12   # the residual of psi as a float64, carried in the bound
    assert len(sp.Add.make_args(sp.expand(new))) == 3     # one term per pair, and 7 z
    # the rewrite is exact: at any angle, old(x) == new(x - psi)
    for x in (0.3, -1.1, 2.0):
        old = e.subs({s: math.sin(x), c: math.cos(x), y: 0.7, z: -0.2})
        r = x - math.radians(ph.psi_deg)
        assert math.isclose(float(old), float(new.subs({s: math.sin(r), c: math.cos(r), y: 0.7, z: -0.2})),
                            rel_tol=1e-12)


def test_no_pattern_no_fusion():
    assert find_phase([3 * c + 4 * s + (1 * c + 1 * s) * y], s, c) is None     # two different phases
    assert find_phase([3 * c + 4 * s], s, c) is None                           # one pair: nothing to save
    assert find_phase([s * c + s], s, c) is None                               # not linear in sin, cos


def test_parr_alpha_has_the_phase_of_its_b_vectors():
    d = derive(load_robot())
    ph = find_phase([d.even, d.odd], *TRIG["alpha"])
    assert ph is not None and math.isclose(ph.psi_deg, math.degrees(math.atan2(4.5, 110)), rel_tol=1e-12)
    assert find_phase([d.even, d.odd], *TRIG["beta"]) is None


def test_cheapest_nesting_is_equal_and_not_dearer_than_horner():
    d = derive(load_robot())
    from parr_codegen.kinematics.symbolic import nested
    for e in (d.even, d.odd):
        best = cheapest_nesting(e, HORNER_ORDER)
        assert sp.expand(best - e) == 0
        assert _count(best) <= _count(nested(e))
