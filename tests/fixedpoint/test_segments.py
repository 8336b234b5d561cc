"""Segment tables: the integer evaluation is the model's, each segment meets its bound, bad tables are refused."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest

from parr_codegen.errors import GenerationError
from parr_codegen.fixedpoint.segments import evaluate, fit_table, lsb_error

S_C, S_H = 182307.0, 95666.6


def _sqrt_table(target=4e-6, lo=-536_800_000, hi=536_800_000, max_bytes=1024):
    return fit_table("tab", "sqrt", lambda t: np.sqrt(S_C + S_H * t),
                     lambda t: mpmath.sqrt(mpmath.mpf(S_C) + mpmath.mpf(S_H) * t),
                     lambda a, _b: S_H**2 / (4 * (S_C + S_H * a) ** 1.5), lo, hi, 29, 20, 3, target,
                     max_bytes=max_bytes)


def test_fewest_segments_that_meet_the_target():
    t = _sqrt_table()
    assert t.n_segments == 33 and t.nbytes == 528 and t.bound <= 4e-6 and t.centred()
    assert t.base_q <= -536_800_000 and t.segment_inputs(32)[1] == 536_800_000
    finer = _sqrt_table(target=1e-6, max_bytes=2048)
    assert finer.n_segments == 65 and finer.centred()


def test_integer_evaluation_within_bound_plus_rounding():
    t = _sqrt_table()
    x = np.linspace(-536_800_000, 536_800_000, 100_001).astype(np.int64)
    y = evaluate(t, x) * 2.0**-20
    err = np.abs(y - np.sqrt(S_C + S_H * x * 2.0**-29))
    assert err.max() <= t.bound + lsb_error(t) + 2.0**-20   # approximation + Horner floors + output LSB
    assert err.max() > 0.3 * t.bound


def test_local_variable_is_exact():
    t = _sqrt_table()
    for j in (0, 7, t.n_segments - 1):
        lo, hi = t.segment_inputs(j)
        assert t.v_of(lo) == -1.0 and t.v_of(lo + 2 ** (t.shift - 1)) == 0.0 and t.v_of(hi) < 1.0
        # what the C computes: x << (32 - shift) as an int32, in Q31
        for x in (lo, lo + 12345, hi):
            u = (x << (32 - t.shift)) & 0xFFFFFFFF
            assert (u - (1 << 32) * (u >= 1 << 31)) / 2.0**31 == t.v_of(x)


def test_too_small_a_table_budget_is_an_error():
    with pytest.raises(GenerationError, match="no table"):
        fit_table("tab", "sqrt", lambda t: np.sqrt(S_C + S_H * t),
                  lambda t: mpmath.sqrt(mpmath.mpf(S_C) + mpmath.mpf(S_H) * t),
                  lambda a, _b: S_H**2 / (4 * (S_C + S_H * a) ** 1.5), -536_800_000, 536_800_000, 29, 20, 3,
                  1e-9, max_bytes=256)
