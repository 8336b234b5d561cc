"""The bit-exact model of the lowered design: its range proofs hold and its error stays under the bound."""

from __future__ import annotations

import numpy as np

from parr_codegen.fixedpoint.model import PARR_OK, run
from parr_codegen.kinematics.reference import calibrated_lengths, ik_lengths


def test_full_ik_model_within_bound(lowered, robot):
    rng = np.random.default_rng(11)
    lq = lowered.limits_q
    args = [rng.integers(lq[ax][0], lq[ax][1] + 1, 200_000) for ax in ("alpha", "beta", "gamma")]
    status, out = run(lowered.function("parr_ik"), lowered, args, check=True)   # raises on a broken range proof
    assert np.all(status == PARR_OK)
    ref = ik_lengths(robot, *(a * 2.0**-lowered.angle_frac for a in args))
    assert np.abs(out * 2.0**-lowered.length_frac - ref).max() <= lowered.function("parr_ik").bound


def test_single_axis_model_within_bound(lowered, robot, cal):
    for fn, axis in (("parr_ik_dopl", "alpha"), ("parr_ik_inev", "beta")):
        lo, hi = lowered.limits_q[axis]
        x = np.arange(lo, hi + 1, 37)
        _, out = run(lowered.function(fn), lowered, [x], check=True)
        ref = calibrated_lengths(robot, cal, axis, x * 2.0**-lowered.angle_frac)
        assert np.abs(out * 2.0**-lowered.length_frac - ref).max() <= lowered.function(fn).bound


def test_pieces_cover_the_maw_without_gaps(lowered):
    for fn in lowered.functions:
        lo, hi = lowered.limits_q[fn.selector]
        edges = [(p.lo_q, p.hi_q) for p in fn.pieces]
        assert edges[0][0] == lo and edges[-1][1] == hi
        assert all(a[1] + 1 == b[0] for a, b in zip(edges, edges[1:]))
