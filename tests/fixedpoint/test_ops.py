"""The op table: one row per kind, and hash-consing keyed on everything an op is except its presentation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from parr_codegen.fixedpoint.ir import Builder
from parr_codegen.fixedpoint.model import eval_ops
from parr_codegen.fixedpoint.ops import RULES, Kind, Op


def test_every_kind_has_a_c_expression_and_an_evaluation():
    assert set(RULES) == set(Kind)
    for kind, rule in RULES.items():
        assert callable(rule.evaluate)
        assert (rule.c_expression is None) == (kind is Kind.INPUT)


def test_key_ignores_only_name_and_comment():
    op = Op("t1", Kind.MULC, 20, -1.0, 1.0, 1e-6, a="x", const=3, shift=32, comment="one")
    assert dataclasses.replace(op, name="t9", comment="other").key() == op.key()
    semantic = [f.name for f in dataclasses.fields(Op) if f.name not in ("name", "comment")]
    changed = {"kind": Kind.ADDC, "frac": 21, "lo": -2.0, "hi": 2.0, "err": 2e-6, "a": "y", "b": "z", "const": 4,
               "shift": 33, "table": "tab", "rows": ((1, 2),), "approx": 1e-7, "carry": "w", "lipschitz": 2.0}
    assert sorted(changed) == sorted(semantic), "a new Op field must be part of the key (add it here)"
    for field, value in changed.items():
        assert dataclasses.replace(op, **{field: value}).key() != op.key(), field


def test_commutative_operands_share_and_others_do_not():
    b = Builder()
    x = b.input("x", 20, -1.0, 1.0)
    y = b.input("y", 20, -0.5, 0.5)
    assert b.add(x, y) == b.add(y, x)
    assert b.add(x, y, negate_b=True) != b.add(y, x, negate_b=True)


def test_equal_integer_constants_in_different_formats_are_not_shared():
    """The power-of-two CSE bug: q = 1 in Q30 and in Q31 are different constants."""
    b = Builder()
    x = b.input("x", 20, -1.0, 1.0)
    half, quarter = b.mulc(x, 0.5, frac=20), b.mulc(x, 0.25, frac=20)
    assert b[half].const == b[quarter].const   # the same integer, read in another format
    assert half != quarter
    xs = np.arange(-(2**20), 2**20 + 1, 4099)
    env = eval_ops(b.live_ops([half, quarter]), {"x": xs})
    assert np.array_equal(env[half], xs >> 1) and np.array_equal(env[quarter], xs >> 2)


def test_inputs_are_distinct_even_with_equal_ranges():
    b = Builder()
    assert b.input("alpha", 16, -1.0, 1.0) != b.input("beta", 16, -1.0, 1.0)
    with pytest.raises(ValueError):
        b.input("alpha", 16, -2.0, 2.0)   # another argument under a taken name
