"""Amplitude-phase fusion: a cos(x) + b sin(x) = rho cos(x - psi), found and applied with SymPy.

l^2 (and its even and odd parts) is linear in the sin and cos of each angle: E = A c_x + B s_x + C, with A, B
polynomials in the other angles' sin/cos. Collect, for every monomial m of the other symbols, the pair
(a_m, b_m) of its coefficients in A and B. When every pair is parallel or perpendicular to one direction
(cos psi, sin psi) — checked exactly, the derivation's coefficients are rationals — then with x' = x - psi
each pair is a single term: a_m c_x + b_m s_x = r_m cos x' (parallel) or r_m sin x' (perpendicular), one
product instead of two and an add. For the PARR the rotation about x acts on (B_y, B_z) = (110, -4.5) of both
legs, so every alpha group has the phase atan2(4.5, 110) = 2.34 deg.

The kernel computes the sin/cos of x - psi_q, psi_q the phase rounded to its input's LSB; rewriting with
psi_q exactly leaves residual terms of size |r_m| |psi - psi_q|, which are dropped and whose sum (each sin/cos
monomial is at most 1 in magnitude) the caller adds to the error bound.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mpmath
import sympy as sp

#: a coefficient below this fraction of the largest one after the rewrite is a rounding residual
RESIDUAL = 1e-6
DIGITS = 40


@dataclass(frozen=True)
class Phase:
    psi_deg: float      # the phase of the common direction, in (-90, 90] degrees
    pairs: int          # pairs with both coefficients non-zero: the products fusion saves


def find_phase(exprs: Sequence[sp.Expr], s: sp.Symbol, c: sp.Symbol) -> Phase | None:
    """The common phase of all (cos, sin) coefficient pairs of (s, c) in exprs, or None (no pattern)."""
    pairs: list[tuple[sp.Rational, sp.Rational]] = []
    for e in exprs:
        poly = sp.Poly(sp.expand(e), s, c)
        if any(i + j > 1 for i, j in poly.monoms()):
            return None                    # not linear in this angle's sin and cos
        a_part = sp.expand(poly.coeff_monomial(c))
        b_part = sp.expand(poly.coeff_monomial(s))
        others = sorted((a_part.free_symbols | b_part.free_symbols), key=lambda x: x.name)
        pa = sp.Poly(a_part, *others).as_dict() if others else {(): a_part}
        pb = sp.Poly(b_part, *others).as_dict() if others else {(): b_part}
        for m in sorted(set(pa) | set(pb)):
            pairs.append((sp.Rational(pa.get(m, 0)), sp.Rational(pb.get(m, 0))))
    pairs = [p for p in pairs if p != (0, 0)]
    both = [p for p in pairs if p[0] != 0 and p[1] != 0]
    if len(both) < 2:
        return None
    a0, b0 = max(both, key=lambda p: p[0] ** 2 + p[1] ** 2)
    for a, b in pairs:
        if a * b0 - b * a0 != 0 and a * a0 + b * b0 != 0:
            return None
    # the direction nearest the cos axis: the smaller offset (parallel and perpendicular are both served)
    psi = math.degrees(math.atan2(float(b0), float(a0)))
    while psi > 45:
        psi -= 90
    while psi <= -45:
        psi += 90
    return Phase(psi, len(both))


def rotate(exprs: Sequence[sp.Expr], s: sp.Symbol, c: sp.Symbol, psi_deg: float) -> tuple[list[sp.Expr], float]:
    """exprs with x = x' + psi (s, c now stand for sin x', cos x'); returns (new exprs, dropped bound).

    psi_deg is the exact phase the kernel uses. Terms whose coefficient is a rounding residual are dropped;
    the bound is the sum of their |coefficients| over all exprs (their monomials are at most 1).
    """
    with mpmath.workdps(DIGITS):
        r = mpmath.radians(mpmath.mpf(psi_deg))
        cp, sn = sp.Float(mpmath.cos(r), DIGITS), sp.Float(mpmath.sin(r), DIGITS)
    out, dropped = [], 0.0
    for e in exprs:
        new = sp.expand(e.subs({c: cp * c - sn * s, s: sn * c + cp * s}, simultaneous=True))
        terms = sp.Add.make_args(new)
        big = max(abs(float(t.as_coeff_Mul()[0])) for t in terms if t.has(s) or t.has(c)) if new.has(s, c) else 0.0
        kept = []
        for t in terms:
            k, rest = t.as_coeff_Mul()
            coeff = abs(float(k))
            if (t.has(s) or t.has(c)) and coeff < RESIDUAL * big:
                dropped += coeff
            else:   # back to an exact rational (of the 40-digit value), as the derivation's coefficients are
                kept.append(sp.Rational(k) * rest)
        out.append(sp.Add(*kept))
    return out, dropped


__all__ = ["Phase", "find_phase", "rotate", "RESIDUAL"]
