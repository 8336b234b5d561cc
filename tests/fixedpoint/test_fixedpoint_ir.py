"""The fixed-point rule and the IR builder: formats from ranges, floor products, overflow refused."""

from __future__ import annotations

import numpy as np
import pytest

from parr_codegen.fixedpoint.ir import Builder
from parr_codegen.fixedpoint.model import eval_ops
from parr_codegen.fixedpoint.rules import SAFE_MAX, frac_for_range, mul_floor, quantize


def test_frac_for_range_is_the_finest_that_fits():
    for m in (1e-6, 0.3, 1.0, 1.7, 400.0, 527.2):
        f = frac_for_range(m)
        assert m * 2.0**f <= SAFE_MAX < m * 2.0 ** (f + 1)


def test_mul_floor_rounds_towards_minus_infinity():
    a = np.array([7, -7, 3, -3, -(2**31), 2**31 - 1])
    b = np.array([3, 3, -1, -1, 2**31 - 1, 2**31 - 1])
    for s in (1, 2, 31, 32, 40):
        expect = [(int(x) * int(y)) // 2**s for x, y in zip(a, b)]   # Python // is floor
        assert list(mul_floor(a, b, s)) == expect


def test_quantize_rejects_overflow():
    assert quantize(0.5, 31) == 2**30
    with pytest.raises(OverflowError):
        quantize(1.0, 31)


def test_builder_tracks_range_format_and_error():
    b = Builder()
    x = b.input("x", 16, -45.0, 30.0)
    y = b.scale(x, 9, unit_exp=6)              # x / 64, exact
    assert b[y].frac == 31 and b[y].hi == pytest.approx(30 / 64) and b[y].err == 0
    z = b.mul(y, y)
    assert b[z].frac == 30 and b[z].lo <= 0 and b[z].hi >= (45 / 64) ** 2 and b[z].err == 2.0**-30
    c = b.mulc(z, 0.1)
    assert b[c].err >= 0.1 * b[z].err          # the input error, scaled, plus rounding
    # shared sub-expressions are built once
    assert b.mul(y, y) == z


def test_builder_result_matches_model_within_error():
    b = Builder()
    x = b.input("x", 16, -45.0, 30.0)
    y = b.scale(x, 9, unit_exp=6)
    z = b.addc(b.mulc(b.mul(y, y), 0.3), -0.25)
    xs = np.arange(-45 * 2**16, 30 * 2**16 + 1, 997)
    env = eval_ops(b.live_ops([z]), {"x": xs})
    exact = 0.3 * (xs / 2**16 / 64) ** 2 - 0.25
    assert np.max(np.abs(env[z] * 2.0 ** -b[z].frac - exact)) <= b[z].err


def test_overflowing_format_is_refused():
    b = Builder()
    x = b.input("x", 30, -1.9, 1.9)
    with pytest.raises(OverflowError):
        b.mulc(x, 1.0, frac=31)
