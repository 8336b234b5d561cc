"""The cheapest nesting of a polynomial in the sin/cos symbols: an exhaustive search over factorings.

Multivariate Horner nests in one fixed symbol order. Here every way of writing P = x Q + R (x a symbol, Q the
terms that contain x, divided by x) is tried recursively, with memoisation, and the nesting with the fewest
operations wins (ties: the first in symbol order, so the result is deterministic). Costs count what the
lowering emits: a product per multiplication by a symbol or by a coefficient other than +-1, an add per
sum. The polynomials of l^2 have at most a dozen terms in six symbols, so the search is instant.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import sympy as sp

Term = tuple[tuple[int, ...], sp.Rational]     # exponents per symbol, coefficient


def cheapest_nesting(expr: sp.Expr, symbols: Sequence[sp.Symbol]) -> sp.Expr:
    """expr (a polynomial in symbols) nested with the fewest products and adds, as an unevaluated tree."""
    poly = sp.Poly(sp.expand(expr), *symbols)
    const = poly.coeff_monomial(1)
    terms = tuple(sorted((m, sp.Rational(c)) for m, c in poly.terms() if any(m)))
    syms = tuple(symbols)

    @lru_cache(maxsize=None)
    def best(ts: tuple[Term, ...]) -> tuple[int, sp.Expr]:
        flat = _flat(ts, syms)
        options = [flat]
        for i in range(len(syms)):
            inside = tuple((_dec(m, i), c) for m, c in ts if m[i] > 0)
            if len(inside) < 2:
                continue                      # factoring x out of one term saves nothing
            rest = tuple((m, c) for m, c in ts if m[i] == 0)
            cost_q, expr_q = best(inside)
            q_times_x = sp.Mul(syms[i], expr_q, evaluate=False) if not _is_one(expr_q) else syms[i]
            if rest:
                cost_r, expr_r = best(rest)
                options.append((cost_q + 1 + cost_r + 1, _add([q_times_x, expr_r])))
            else:
                options.append((cost_q + 1, q_times_x))
        return min(options, key=lambda o: o[0])

    if not terms:
        return sp.Rational(const)
    _, nested = best(terms)
    return _add([nested, sp.Rational(const)]) if const != 0 else nested


def cost(expr: sp.Expr, symbols: Sequence[sp.Symbol]) -> int:
    """Operations of the nesting cheapest_nesting finds (products and adds, constants' adds excluded)."""
    poly = sp.Poly(sp.expand(expr), *symbols)
    return _count(cheapest_nesting(sp.expand(expr) - poly.coeff_monomial(1), symbols))


def _count(e: sp.Expr) -> int:
    if e.is_Add:
        return len(e.args) - 1 + sum(_count(a) for a in e.args)
    if e.is_Mul:
        coeff, factors = e.as_coeff_mul()
        return len(factors) - 1 + (abs(coeff) != 1) + sum(_count(f) for f in factors)
    if e.is_Pow:
        return int(e.exp) - 1
    return 0


def _dec(m: tuple[int, ...], i: int) -> tuple[int, ...]:
    return m[:i] + (m[i] - 1,) + m[i + 1:]


def _is_one(e: sp.Expr) -> bool:
    return e == 1


def _flat(ts: tuple[Term, ...], syms: tuple[sp.Symbol, ...]) -> tuple[int, sp.Expr]:
    """The terms summed as they are: each a product of its symbols and coefficient."""
    total, parts = len(ts) - 1, []
    for m, c in ts:
        factors = [s for s, k in zip(syms, m) for _ in range(k)]
        total += len(factors) - 1 + (abs(c) != 1)
        if not factors:
            parts.append(c)
            continue
        mono = sp.Mul(*factors, evaluate=False) if len(factors) > 1 else factors[0]
        parts.append(mono if c == 1 else sp.Mul(c, mono, evaluate=False))
    return total, _add(parts)


def _add(parts: list[sp.Expr]) -> sp.Expr:
    """An unevaluated sum with its number first (where the lowering's as_coeff_add looks for it)."""
    nums = [p for p in parts if p.is_Number]
    if len(parts) == 1:
        return parts[0]
    return sp.Add(*nums, *[p for p in parts if not p.is_Number], evaluate=False)


__all__ = ["cheapest_nesting", "cost"]
