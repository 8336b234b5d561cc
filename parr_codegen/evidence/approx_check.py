"""Every kernel's approximation error, checked by interval arithmetic (mpmath.iv) on the polynomial the IR holds.

The generator bounds a kernel's error by sampling plus an h^2/8 remainder (fixedpoint.approx). This check is
independent of it, and of the coefficients the generator records: the polynomial is the IR's own ops from the
kernel's variable to its output, evaluated in exact arithmetic (Taylor arithmetic to third order, every
coefficient an interval), so a constant changed in the IR changes what is checked. The error e = f - p is
enclosed on each part X of the domain (midpoint m, h = X - m) by its Taylor form
e(m) + e'(m) h + e''(m) h^2/2 + e'''(X) h^3/6; parts are split while their enclosure is above 1/256 of the
largest error found (branch and bound). f is what the kernel stands for, from the robot file afresh:

* sin/cos of an axis: sin(scale t) or cos(scale t), scale = pi/180 * 2^m (the float64 scale, enclosed);
* each segment of a square-root table: sqrt(s_c + s_h x) on the segment's own inputs;
* each single-axis piece: sqrt(l_i^2(theta)) + dl_i(theta) (SymPy from the robot file and the calibration);
* each h^-1 kernel of parr_ik_track: c(y) = h^-1(y) - y, by the inverse function's derivatives.

A kernel passes when the approximation it carries into the bound (the op's `approx`, and the per-segment
bounds of a table) holds the rigorous upper end.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mpmath
import sympy as sp
from mpmath import iv

from parr_codegen.fixedpoint.design import KernelInfo, Lowered, Piece
from parr_codegen.fixedpoint.error_parts import stage_ops
from parr_codegen.fixedpoint.ops import Kind, Op
from parr_codegen.fixedpoint.segments import SegmentTable

iv.dps = 30
ORDER = 4          # Taylor coefficients 0..3
REL = 1 / 256      # branch and bound stops within this factor of the largest error found


@dataclass(frozen=True)
class Check:
    function: str
    kernel: str            # what the kernel approximates (and the segment)
    claimed: float         # the approximation the bound carries
    rigorous: float        # the interval enclosure's upper end of sup |f - p|
    lower: float           # ... and a lower bound of it

    @property
    def ok(self) -> bool:
        return self.rigorous <= self.claimed


Series = list  # ORDER iv values: the Taylor coefficients (k-th derivative / k!)


def _mul(a: Series, b: Series) -> Series:
    return [sum((a[i] * b[k - i] for i in range(k + 1)), iv.mpf(0)) for k in range(ORDER)]


def _const(c) -> Series:
    return [iv.mpf(c)] + [iv.mpf(0)] * (ORDER - 1)


def ideal_series(ops: Sequence[Op], variable: str, output: str, t: Series,
                 row: int | None = None) -> Series:
    """The Taylor series of the output's ideal value (the IR's ops in exact arithmetic) in the variable, whose
    series is t; row: the segment a table's coefficients come from."""
    every = {op.name: op for op in ops}
    env: dict[str, Series] = {variable: t}
    for op in stage_ops(ops, output):
        if op.name in env:
            continue
        x = env.get(op.a)
        if op.kind is Kind.LOAD:
            env[op.name] = _const(iv.mpf(op.rows[row][op.const]) * iv.mpf(2) ** -op.frac)
        elif x is None:
            continue   # before the variable (or on another path): not part of this polynomial
        elif op.kind is Kind.SCALE:
            env[op.name] = [c * iv.mpf(2) ** -op.shift for c in x]
        elif op.kind is Kind.OFFSET:
            env[op.name] = [x[0] - iv.mpf(op.const) * iv.mpf(2) ** -every[op.a].frac] + x[1:]
        elif op.kind is Kind.ADDC:
            env[op.name] = [x[0] + iv.mpf(op.const) * iv.mpf(2) ** -op.frac] + x[1:]
        elif op.kind in (Kind.ADD, Kind.SUB):
            y = env[op.b]
            env[op.name] = [p + q for p, q in zip(x, y)] if op.kind is Kind.ADD else [p - q for p, q in zip(x, y)]
        elif op.kind is Kind.MUL:
            env[op.name] = _mul(x, env[op.b])
        elif op.kind is Kind.MULC:
            c = iv.mpf(op.const) * iv.mpf(2) ** -(op.frac + op.shift - every[op.a].frac)
            env[op.name] = [p * c for p in x]
        else:
            raise ValueError(f"{op.name}: {op.kind} in a kernel's polynomial")
    return env[output]


def _cuts(lo, hi, parts: int) -> list:
    a, b = mpmath.mpf(lo), mpmath.mpf(hi)
    return [a] + [a + j * (b - a) / parts for j in range(1, parts)] + [b]


Derivatives = Sequence[Callable]   # f, f', f'', f''' as interval functions


def _part(fs: Derivatives, p: Callable[[Series], Series], x0, x1) -> tuple[float, float]:
    x = iv.mpf([x0, x1])
    m = iv.mpf((x0 + x1) / 2)
    h = x - m
    at_m = p([m, iv.mpf(1), iv.mpf(0), iv.mpf(0)])
    over = p([x, iv.mpf(1), iv.mpf(0), iv.mpf(0)])
    fact = (1, 1, 2, 6)
    e = [fs[k](m) / fact[k] - at_m[k] for k in range(3)] + [fs[3](x) / 6 - over[3]]
    enc = e[0] + e[1] * h + e[2] * h**2 + e[3] * h**3
    at_mid = 0.0 if e[0].a <= 0 <= e[0].b else float(min(abs(e[0].a), abs(e[0].b)))
    return at_mid, float(max(abs(enc.a), abs(enc.b)))


def enclose_sup(fs: Derivatives, p: Callable[[Series], Series], lo, hi, parts: int = 32,
                depth: int = 8) -> tuple[float, float]:
    """(L, U): L <= sup |f - p| on [lo, hi] <= U, both rigorous (branch and bound on the Taylor form)."""
    cuts = _cuts(lo, hi, parts)
    todo = [(x0, x1, depth, *_part(fs, p, x0, x1)) for x0, x1 in zip(cuts, cuts[1:])]
    lower = max(item[3] for item in todo)
    upper = 0.0
    while todo:
        x0, x1, d, at_mid, up = todo.pop()
        lower = max(lower, at_mid)
        if up > (1 + REL) * lower and d > 0:
            sub = _cuts(x0, x1, 4)
            todo += [(s0, s1, d - 1, *_part(fs, p, s0, s1)) for s0, s1 in zip(sub, sub[1:])]
        else:
            upper = max(upper, up)
    return lower, upper


def _float_enclosure(x: float):
    ulp = iv.mpf(2) ** -52
    return iv.mpf(x) * iv.mpf([1 - ulp.a, 1 + ulp.b])


def _carried(ops: Sequence[Op], output: str) -> float:
    return next(op.approx for op in ops if op.name == output)


def sin_cos_checks(fn: str, piece: Piece) -> list[Check]:
    out = []
    for k in piece.kernels:
        if not k.poly or k.source or not k.variable:
            continue
        s = _float_enclosure(k.scale)
        sin = (lambda t, s=s: iv.sin(s * t))
        cos = (lambda t, s=s: iv.cos(s * t))
        if k.function.startswith("sin"):
            fs = (sin, lambda t, s=s: s * cos(t), lambda t, s=s: -s**2 * sin(t), lambda t, s=s: -s**3 * cos(t))
        else:
            fs = (cos, lambda t, s=s: -s * sin(t), lambda t, s=s: -s**2 * cos(t), lambda t, s=s: s**3 * sin(t))
        p = (lambda t, k=k: ideal_series(piece.ops, k.variable, k.output, t))
        low, up = enclose_sup(fs, p, *k.domain)
        out.append(Check(fn, k.function, min(k.approx_error, _carried(piece.ops, k.output)), up, low))
    return out


def table_checks(fn: str, piece: Piece, table: SegmentTable) -> list[Check]:
    """Each segment against its own bound, on its own inputs; the kernels reading the table carry the largest."""
    params = dict(table.params)
    s_c, s_h = iv.mpf(params["s_c"]), iv.mpf(params["s_h"])
    readers = [k for k in piece.kernels if not k.poly and k.variable]
    out = []
    worst = 0.0
    for j in range(table.n_segments):
        lo_q, hi_q = table.segment_inputs(j)
        half = 2 ** (table.shift - 1)
        mid = iv.mpf(lo_q + half) * iv.mpf(2) ** -table.in_frac
        h = iv.mpf(half) * iv.mpf(2) ** -table.in_frac
        A, B = s_c + s_h * mid, s_h * h    # f(v) = sqrt(A + B v)
        fs = (lambda v, A=A, B=B: iv.sqrt(A + B * v),
              lambda v, A=A, B=B: B / 2 / iv.sqrt(A + B * v),
              lambda v, A=A, B=B: -B**2 / 4 / (A + B * v) / iv.sqrt(A + B * v),
              lambda v, A=A, B=B: 3 * B**3 / 8 / (A + B * v) ** 2 / iv.sqrt(A + B * v))
        k = readers[0]
        p = (lambda t, k=k, j=j: ideal_series(piece.ops, k.variable, k.output, t, row=j))
        low, up = enclose_sup(fs, p, table.v_of(lo_q), table.v_of(hi_q), parts=16)
        out.append(Check(fn, f"{table.label}, segment {j}", table.errors[j], up, low))
        worst = max(worst, up)
    for k in readers:
        out.append(Check(fn, f"{k.function} ({k.output} carries the table's largest)",
                         _carried(piece.ops, k.output), worst, worst))
    return out


def _interval_functions():
    from sympy.printing.pycode import MpmathPrinter
    ivmod = {"sin": iv.sin, "cos": iv.cos, "sqrt": iv.sqrt, "pi": iv.pi,
             "mpf": lambda x: iv.mpf(mpmath.mpf(x)) if isinstance(x, tuple) else iv.mpf(x)}
    printer = MpmathPrinter({"fully_qualified_modules": False, "inline": True, "allow_unknown_functions": True,
                             "user_functions": {}})
    return ivmod, printer


def single_axis_checks(fn: str, piece: Piece, deriv, cal) -> list[Check]:
    """l_i(theta) = sqrt(l_i^2(theta)) + dl_i(theta, or held), differentiated by SymPy from the robot file."""
    from parr_codegen.kinematics.symbolic import TRIG
    ivmod, printer = _interval_functions()
    t = sp.Symbol("t", real=True)
    out = []
    for k in piece.kernels:
        if not k.source:
            continue
        axis, motion, branch, hold = k.source
        c0, scale = (sp.Rational(x) for x in k.theta)
        theta = c0 + scale * t
        s_sym, c_sym = TRIG[axis]
        rad = sp.pi * theta / 180
        l_sq = deriv.single_axis_l_sq(axis)[0 if branch == "l1" else 1]
        coeffs = [sp.Rational(repr(x)) for x in cal.get(motion, branch).coefficients]
        at = sp.Rational(repr(hold)) if hold is not None else theta
        dl = sum(cf * at ** (len(coeffs) - 1 - j) for j, cf in enumerate(coeffs))
        f = sp.sqrt(l_sq.subs({s_sym: sp.sin(rad), c_sym: sp.cos(rad)})) + dl
        fs = [sp.lambdify(t, sp.diff(f, t, n), modules=[ivmod], printer=printer) for n in range(4)]
        p = (lambda tt, k=k: ideal_series(piece.ops, k.variable, k.output, tt))
        low, up = enclose_sup(fs, p, *k.domain, parts=16)
        out.append(Check(fn, k.function, min(k.approx_error, _carried(piece.ops, k.output)), up, low))
    return out


def h_inverse_checks(low: Lowered, cal) -> list[Check]:
    """c(y) = h^-1(y) - y with v = h^-1(y): c' = 1/h'(v) - 1, c'' = -h''/h'^3, c''' = (3 h''^2 - h' h''')/h'^5;
    v enclosed at the ends of y's interval by bisection (h increasing, checked on the enclosure)."""
    out: list[Check] = []
    if low.track is None:
        return out
    by_leg = {a.leg: a for a in cal.actuators}
    for leg in low.track.legs:
        if not leg.kernel_ops:
            continue
        (k,) = leg.kernels
        hc = [iv.mpf(mpmath.mpf(x)) for x in by_leg[leg.branch].output_poly]   # highest power first
        d1 = [c * (len(hc) - 1 - i) for i, c in enumerate(hc[:-1])]
        d2 = [c * (len(d1) - 1 - i) for i, c in enumerate(d1[:-1])] or [iv.mpf(0)]
        d3 = [c * (len(d2) - 1 - i) for i, c in enumerate(d2[:-1])] or [iv.mpf(0)]

        def poly(cs, x):
            acc = iv.mpf(0)
            for c in cs:
                acc = acc * x + c
            return acc

        hm = [mpmath.mpf(x) for x in by_leg[leg.branch].output_poly]

        def inverse(y) -> mpmath.mpf:
            lo, hi = mpmath.mpf(y) - 50, mpmath.mpf(y) + 50
            for _ in range(200):
                mid = (lo + hi) / 2
                lo, hi = (mid, hi) if mpmath.polyval(hm, mid) < y else (lo, mid)
            return lo, hi

        def v_of(y):
            a, b = iv.mpf(y).a, iv.mpf(y).b
            return iv.mpf([inverse(mpmath.mpf(a))[0] - mpmath.mpf(10) ** -25, inverse(mpmath.mpf(b))[1] + mpmath.mpf(10) ** -25])

        unit = iv.mpf(k.scale)   # y = unit * w

        def derivs(w):
            y = unit * w
            v = v_of(y)
            h1, h2, h3 = poly(d1, v), poly(d2, v), poly(d3, v)
            if not h1.a > 0:
                raise ValueError(f"{leg.branch}: h' not positive on {v}")
            return v - y, h1, h2, h3

        fs = (lambda w: derivs(w)[0],
              lambda w: unit * (1 / derivs(w)[1] - 1),
              lambda w: -unit**2 * derivs(w)[2] / derivs(w)[1] ** 3,
              lambda w: unit**3 * (3 * derivs(w)[2] ** 2 - derivs(w)[1] * derivs(w)[3]) / derivs(w)[1] ** 5)
        p = (lambda tt, k=k, leg=leg: ideal_series(leg.kernel_ops, k.variable, k.output, tt))
        lo_b, up = enclose_sup(fs, p, *k.domain, parts=16)
        out.append(Check("parr_ik_track", k.function, min(k.approx_error, _carried(leg.kernel_ops, k.output)),
                         up, lo_b))
    return out


def checks(low: Lowered, robot, cal) -> list[Check]:
    """Every kernel of every function of the design."""
    from parr_codegen.kinematics.symbolic import derive
    deriv = derive(robot)
    out: list[Check] = []
    for fn in low.functions:
        for piece in fn.pieces:
            out += sin_cos_checks(fn.name, piece)
            for table in piece.tables:
                out += table_checks(fn.name, piece, table)
            out += single_axis_checks(fn.name, piece, deriv, cal)
    out += h_inverse_checks(low, cal)
    return out


__all__ = ["Check", "checks", "enclose_sup", "ideal_series"]
