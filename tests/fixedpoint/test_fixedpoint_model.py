"""The bit-exact model of the lowered design: its range proofs hold and its error stays under the bound."""

from __future__ import annotations

import numpy as np

from parr_codegen import api
from parr_codegen.api import Family, Status
from parr_codegen.fixedpoint.model import run
from parr_codegen.kinematics.reference import function_lengths, ik_lengths
from reach_helpers import assert_reach_exact

IK = api.of_family(Family.IK)[0]


def test_full_ik_model_within_bound(lowered, robot):
    rng = np.random.default_rng(11)
    lq = lowered.limits_q
    args = [rng.integers(lq[ax][0], lq[ax][1] + 1, 200_000) for ax in IK.angles]
    prior = np.tile([0, -1], (len(args[0]), 1))
    status, out = run(lowered.function(IK.name), lowered, args, prior=prior, check=True)   # raises on a broken proof
    ref = ik_lengths(robot, *(a * 2.0**-lowered.angle_frac for a in args))
    bound = lowered.function(IK.name).bound
    inside, outside = assert_reach_exact(status, out, prior, ref, lowered, bound, IK.name)
    assert 0.1 < outside / len(status) < 0.4   # about a fifth of the MAW box needs a leg beyond the reach
    written = status == Status.OK
    assert np.abs(out[written] * 2.0**-lowered.length_frac - ref[written]).max() <= bound
    # without its reach test (what parr_ik_track's actuator model calls) every pose of the MAW is written
    g_status, g_out = run(lowered.geometry, lowered, args, check=True)
    assert np.all(g_status == Status.OK) and np.array_equal(g_out[written], out[written])
    assert np.abs(g_out * 2.0**-lowered.length_frac - ref).max() <= bound


def test_single_axis_model_within_bound(lowered, robot, cal):
    for fn in api.of_family(Family.SINGLE_AXIS):
        lo, hi = lowered.limits_q[fn.axis]
        x = np.arange(lo, hi + 1, 37)
        _, out = run(lowered.function(fn.name), lowered, [x], check=True)
        ref = function_lengths(fn, robot, cal, x * 2.0**-lowered.angle_frac)
        assert np.abs(out * 2.0**-lowered.length_frac - ref).max() <= lowered.function(fn.name).bound


def test_pieces_cover_the_maw_without_gaps(lowered):
    for fn in lowered.functions:
        lo, hi = lowered.limits_q[fn.selector]
        edges = [(p.lo_q, p.hi_q) for p in fn.pieces]
        assert edges[0][0] == lo and edges[-1][1] == hi
        assert all(a[1] + 1 == b[0] for a, b in zip(edges, edges[1:]))
