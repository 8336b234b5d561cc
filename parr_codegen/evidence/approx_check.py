"""Every approximation the error bounds carry, checked by interval arithmetic (mpmath.iv) on the IR itself.

The generator bounds a kernel's error by sampling plus an h^2/8 remainder (fixedpoint.approx), and records
residuals and Lipschitz constants of its own. This check is independent of all of them and of the
coefficients the generator records beside the IR: every polynomial is the IR's own ops, from the function's
ARGUMENT (so the map from argument to kernel variable, its offsets and shifts, is checked too) to the kernel's
output, evaluated in exact arithmetic (Taylor arithmetic to third order, every coefficient an interval). f is
what the kernel stands for, from the robot file afresh:

* sin/cos of an axis: sin or cos of (angle - phase) degrees, with pi exact;
* each segment of a square-root table: sqrt(s_c + s_h x) on the segment the IR's index and local variable
  select, and the table's Lipschitz constant over every value the C's or the true input can take;
* each single-axis piece: sqrt(l_i^2(theta)) + dl_i(theta) (SymPy from the robot file and the calibration);
* each h^-1 kernel of parr_ik_track: c(y) = h^-1(y) - y (the inverse function's derivatives), and its
  Lipschitz constant;
* parr_ik's l^2 polynomial E +- O between the sin/cos kernels and the square roots: the IR's ops with the kernels'
  outputs as symbols, against the robot's exact (l_i^2 - s_c)/s_h rotated by the fused phases; the difference
  (every rounded constant, every dropped residual) bounded over the kernels' ranges.

The error e = f - p is enclosed on each part X of the domain (midpoint m, h = X - m) by its Taylor form
e(m) + e'(m) h + e''(m) h^2/2 + e'''(X) h^3/6; parts are split while their enclosure is above 1/256 of the
largest error found (branch and bound). A check passes when what the bound carries holds the rigorous upper end.
Each check names the ops whose recorded approximation it vouches for (`covers`): evidence.bound_proof fails on
any op that carries an approximation no check covers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import mpmath
import sympy as sp
from mpmath import iv

from parr_codegen.evidence.gappa import TRACK, h_inverse_piece
from parr_codegen.fixedpoint.design import Lowered, Piece
from parr_codegen.fixedpoint.error_parts import split, stage_ops
from parr_codegen.fixedpoint.rates_design import FORCE_GAIN_PREFIX, RSQRT_PARAM, RatesDesign
from parr_codegen.fixedpoint.ops import ARITHMETIC, Kind, Op, ideal
from parr_codegen.fixedpoint.segments import SegmentTable

iv.dps = 30
ORDER = 4          # Taylor coefficients 0..3
REL = 1 / 256      # branch and bound stops within this factor of the largest error found
INVERSE_DIGITS = 60


@dataclass(frozen=True)
class Check:
    function: str
    piece: str             # the piece (or track leg) label whose ops it covers
    kernel: str            # what is checked
    claimed: float         # what the bound carries
    rigorous: float        # the interval enclosure's upper end
    lower: float           # ... and a lower bound of the true value
    covers: tuple[str, ...] = ()   # the ops whose recorded approximation (and Lipschitz carry) this vouches for

    @property
    def ok(self) -> bool:
        return self.rigorous <= self.claimed


Series = list  # ORDER iv values: the Taylor coefficients (k-th derivative / k!)


class _Taylor:
    """A truncated Taylor series in interval arithmetic, with the + - * that fixedpoint.ops.ideal needs."""

    __slots__ = ("c",)

    def __init__(self, c: Series):
        self.c = list(c)

    @staticmethod
    def _of(x) -> _Taylor:
        return x if isinstance(x, _Taylor) else _Taylor([iv.mpf(x)] + [iv.mpf(0)] * (ORDER - 1))

    def __add__(self, o) -> _Taylor:
        return _Taylor([p + q for p, q in zip(self.c, self._of(o).c)])

    def __sub__(self, o) -> _Taylor:
        return _Taylor([p - q for p, q in zip(self.c, self._of(o).c)])

    def __mul__(self, o) -> _Taylor:
        if not isinstance(o, _Taylor):
            return _Taylor([p * o for p in self.c])
        return _Taylor([sum((self.c[i] * o.c[k - i] for i in range(k + 1)), iv.mpf(0)) for k in range(ORDER)])


def _exp2(e: int):
    return iv.mpf(2) ** e


def _iv_const(k: int, e: int):
    return iv.mpf(k) * _exp2(e)


def polynomial(ops: Sequence[Op], variable: str, output: str, row: int | None = None
               ) -> Callable[[Series], Series]:
    """The output's ideal value (the IR's ops in exact arithmetic, fixedpoint.ops.ideal) as a function of the
    variable's Taylor series; row: the segment a table's coefficients come from. The ops from the variable to
    the output are found once. An exact view of a kernel's input is read as what it means, like every op."""
    every = {op.name: op for op in ops}
    path = [op for op in _path(ops, output) if op.name != variable]

    def evaluate(t: Series) -> Series:
        env: dict[str, _Taylor] = {variable: _Taylor(t)}
        for op in path:
            if op.kind is Kind.LOAD:
                env[op.name] = _Taylor._of(_iv_const(op.rows[row][op.const], -op.frac))
            elif op.kind in ARITHMETIC and op.a in env:
                a_frac = every[op.a].frac
                env[op.name] = ideal(op, a_frac, env[op.a], env.get(op.b), _iv_const)
            # else: before the variable (or on another path), not part of this polynomial
        return env[output].c

    return evaluate


def _path(ops: Sequence[Op], output: str) -> list[Op]:
    """Every op the output depends on, through the kernels' exact views (an argument to a kernel's output)."""
    by_name = {op.name: op for op in ops}
    keep, todo = set(), [output]
    while todo:
        n = todo.pop()
        if n in keep or n not in by_name:
            continue
        keep.add(n)
        todo.extend(by_name[n].operands)
    return [op for op in ops if op.name in keep]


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


def _op(ops: Sequence[Op], name: str) -> Op:
    return next(op for op in ops if op.name == name)


def _argument(ops: Sequence[Op], output: str) -> Op:
    """The function argument a kernel's polynomial starts from (its one INPUT)."""
    inputs = [op for op in _path(ops, output) if op.kind is Kind.INPUT]
    if len(inputs) != 1:
        raise ValueError(f"{output}: a kernel of {len(inputs)} arguments")
    return inputs[0]


def _domain(op: Op) -> tuple[mpmath.mpf, mpmath.mpf]:
    lo, hi = op.range_q
    return mpmath.mpf(lo) * mpmath.mpf(2) ** -op.frac, mpmath.mpf(hi) * mpmath.mpf(2) ** -op.frac


def sin_cos_checks(fn: str, piece: Piece) -> list[Check]:
    """sin/cos of (angle - phase) degrees, from the angle argument through the IR's scale and offset."""
    out = []
    for k in piece.kernels:
        if not k.poly or k.source:
            continue
        arg = _argument(piece.ops, k.output)
        rad = iv.pi / 180
        phase = iv.mpf(k.phase)
        sin = (lambda a: iv.sin(rad * (a - phase)))
        cos = (lambda a: iv.cos(rad * (a - phase)))
        if k.function.startswith("sin"):
            fs = (sin, lambda a: rad * cos(a), lambda a: -rad**2 * sin(a), lambda a: -rad**3 * cos(a))
        else:
            fs = (cos, lambda a: -rad * sin(a), lambda a: -rad**2 * cos(a), lambda a: rad**3 * sin(a))
        low, up = enclose_sup(fs, polynomial(piece.ops, arg.name, k.output), *_domain(arg))
        out.append(Check(fn, piece.label, k.function, _op(piece.ops, k.output).approx, up, low, (k.output,)))
    return out


def table_checks(fn: str, piece: Piece, table: SegmentTable) -> list[Check]:
    """Each segment the IR's index can select, on the inputs it selects it for, against its own bound; each
    reader carries the largest; and the readers' Lipschitz constant over every value their input can take."""
    params = dict(table.params)
    s_c, s_h = iv.mpf(params["s_c"]), iv.mpf(params["s_h"])
    # k / sqrt (parr_jacobian's (pi/180)/l, with pi exact), or sqrt itself
    k = iv.mpf(params[RSQRT_PARAM]) * iv.pi / 180 if RSQRT_PARAM in params else None
    readers = [op for op in piece.ops if op.carry and any(
        o.kind is Kind.LOAD and o.table == table.name for o in stage_ops(piece.ops, op.name))]
    reach: dict[int, tuple[int, int]] = {}      # segment -> the hull of the raw inputs that select it
    for r in readers:
        ops = stage_ops(piece.ops, r.name)
        index = next(op for op in ops if op.kind is Kind.SEG_INDEX)
        src = _op(piece.ops, index.a)
        lo_q, hi_q = src.range_q
        for j in range(max(0, (lo_q - index.const) >> index.shift),
                       min(len(table.rows) - 1, (hi_q - index.const) >> index.shift) + 1):
            s_lo = index.const + (j << index.shift)
            part = (max(s_lo, lo_q), min(s_lo + (1 << index.shift) - 1, hi_q))
            old = reach.get(j, part)
            reach[j] = (min(old[0], part[0]), max(old[1], part[1]))
    r0 = readers[0]
    ops0 = stage_ops(piece.ops, r0.name)
    index = next(op for op in ops0 if op.kind is Kind.SEG_INDEX)
    local = next(op for op in ops0 if op.kind is Kind.SEG_LOCAL)
    in_frac = _op(piece.ops, index.a).frac
    half = 1 << (index.shift - 1)
    out = []
    worst = 0.0
    for j in sorted(reach):   # the whole segment the IR's index selects (to the table's last input): what is claimed
        lo_q = index.const + (j << index.shift)
        hi_q = min(lo_q + (1 << index.shift) - 1, table.last_q)
        if reach[j][1] > hi_q:
            out.append(Check(fn, piece.label, f"{table.label}, segment {j}: inputs beyond the table's last",
                             0.0, float("inf"), float("inf")))
        mid_q = index.const + (j << index.shift) + half
        mid, h = iv.mpf(mid_q) * _exp2(-in_frac), iv.mpf(half) * _exp2(-in_frac)
        A, B = s_c + s_h * mid, s_h * h    # f(v) = sqrt(A + B v) or k / sqrt(A + B v), v = (x - centre) / 2^(shift - 1)
        fs = _root_derivatives(A, B, k)
        p = polynomial(piece.ops, local.name, r0.name, row=j)
        v_lo = mpmath.mpf(lo_q - mid_q) / half
        v_hi = mpmath.mpf(hi_q - mid_q) / half
        low, up = enclose_sup(fs, p, v_lo, v_hi, parts=16)
        out.append(Check(fn, piece.label, f"{table.label}, segment {j}", table.errors[j], up, low))
        worst = max(worst, up)
    for r in readers:
        src = _op(piece.ops, r.carry)
        t_min = iv.mpf(src.range_q[0]) * _exp2(-src.frac) - iv.mpf(src.err)   # C's value or the true one
        u_min = s_c + s_h * t_min
        lipschitz = s_h / (2 * iv.sqrt(u_min)) if k is None else k * s_h / (2 * u_min * iv.sqrt(u_min))
        out.append(Check(fn, piece.label, f"{r.name}: carries the table's largest segment error", r.approx, worst,
                         worst, (r.name,)))
        what = "sqrt" if k is None else "(pi/180)/sqrt"
        out.append(Check(fn, piece.label, f"{r.name}: Lipschitz constant of {what} over {r.carry}'s values",
                         r.lipschitz, float(lipschitz.b), float(lipschitz.a), (r.name,)))
    return out


def _root_derivatives(A, B, k) -> Derivatives:
    """f(v) = sqrt(A + B v) (k None) or k (A + B v)^(-1/2) and its first three derivatives, in intervals."""
    if k is None:
        return (lambda v: iv.sqrt(A + B * v),
                lambda v: B / 2 / iv.sqrt(A + B * v),
                lambda v: -B**2 / 4 / (A + B * v) / iv.sqrt(A + B * v),
                lambda v: 3 * B**3 / 8 / (A + B * v) ** 2 / iv.sqrt(A + B * v))
    return (lambda v: k / iv.sqrt(A + B * v),
            lambda v: -k * B / 2 / (A + B * v) / iv.sqrt(A + B * v),
            lambda v: 3 * k * B**2 / 4 / (A + B * v) ** 2 / iv.sqrt(A + B * v),
            lambda v: -15 * k * B**3 / 8 / (A + B * v) ** 3 / iv.sqrt(A + B * v))


def _interval_functions():
    from sympy.printing.pycode import MpmathPrinter
    ivmod = {"sin": iv.sin, "cos": iv.cos, "sqrt": iv.sqrt, "pi": iv.pi,
             "mpf": lambda x: iv.mpf(mpmath.mpf(x)) if isinstance(x, tuple) else iv.mpf(x)}
    printer = MpmathPrinter({"fully_qualified_modules": False, "inline": True, "allow_unknown_functions": True,
                             "user_functions": {}})
    return ivmod, printer


def single_axis_checks(fn: str, piece: Piece, deriv, cal) -> list[Check]:
    """l_i(theta) = sqrt(l_i^2(theta)) + dl_i(theta, or held) in the angle argument itself, differentiated by
    SymPy from the robot file and the calibration."""
    from parr_codegen.kinematics.symbolic import TRIG
    ivmod, printer = _interval_functions()
    theta = sp.Symbol("theta", real=True)
    out = []
    for k in piece.kernels:
        if not k.source:
            continue
        axis, motion, branch, hold = k.source
        s_sym, c_sym = TRIG[axis]
        rad = sp.pi * theta / 180
        l_sq = deriv.single_axis_l_sq(axis)[0 if branch == "l1" else 1]
        coeffs = [sp.Rational(repr(x)) for x in cal.get(motion, branch).coefficients]
        at = sp.Rational(repr(hold)) if hold is not None else theta
        dl = sum(cf * at ** (len(coeffs) - 1 - j) for j, cf in enumerate(coeffs))
        f = sp.sqrt(l_sq.subs({s_sym: sp.sin(rad), c_sym: sp.cos(rad)})) + dl
        fs = [sp.lambdify(theta, sp.diff(f, theta, n), modules=[ivmod], printer=printer) for n in range(4)]
        arg = _argument(piece.ops, k.output)
        low, up = enclose_sup(fs, polynomial(piece.ops, arg.name, k.output), *_domain(arg), parts=16)
        out.append(Check(fn, piece.label, k.function, _op(piece.ops, k.output).approx, up, low, (k.output,)))
    return out


class _Inverse:
    """h^-1 of an increasing polynomial h, enclosed rigorously: a bisection at INVERSE_DIGITS digits, whose
    bracket is then verified in interval arithmetic (h(lo) < y < h(hi))."""

    def __init__(self, coeffs_high_first: Sequence[float]):
        self.mp = [mpmath.mpf(x) for x in coeffs_high_first]
        self.iv = [iv.mpf(mpmath.mpf(x)) for x in coeffs_high_first]
        self._known: dict[str, tuple[mpmath.mpf, mpmath.mpf]] = {}

    def h(self, x):
        acc = iv.mpf(0)
        for c in self.iv:
            acc = acc * x + c
        return acc

    def of(self, y: mpmath.mpf) -> tuple[mpmath.mpf, mpmath.mpf]:
        with mpmath.workdps(INVERSE_DIGITS):
            key = mpmath.nstr(y, INVERSE_DIGITS)
        if key not in self._known:
            self._known[key] = self._bracket(y)
        return self._known[key]

    def _bracket(self, y: mpmath.mpf) -> tuple[mpmath.mpf, mpmath.mpf]:
        with mpmath.workdps(INVERSE_DIGITS):
            y = mpmath.mpf(y)
            lo, hi = y - 100, y + 100
            for _ in range(INVERSE_DIGITS * 4):
                mid = (lo + hi) / 2
                lo, hi = (mid, hi) if mpmath.polyval(self.mp, mid) < y else (lo, mid)
            pad = mpmath.mpf(2) ** -80   # well above the interval evaluation's width, so the bracket verifies
            lo, hi = lo - pad, hi + pad
        if not (self.h(iv.mpf(lo)) < iv.mpf(y) and self.h(iv.mpf(hi)) > iv.mpf(y)):
            raise ValueError(f"h^-1({y}): the bracket does not verify")
        return lo, hi

    def enclose(self, y):
        """An interval holding h^-1 of every y in the interval y."""
        y = iv.mpf(y)
        with mpmath.workdps(INVERSE_DIGITS):   # the ends exactly (an iv endpoint has fewer bits than this)
            lo, hi = mpmath.mpf(y.a), mpmath.mpf(y.b)
        return iv.mpf([self.of(lo)[0], self.of(hi)[1]])


def _derivative(cs: list) -> list:
    n = len(cs) - 1
    return [c * (n - i) for i, c in enumerate(cs[:-1])] or [iv.mpf(0)]


def h_inverse_checks(low: Lowered, cal) -> list[Check]:
    """c(y) = h^-1(y) - y with v = h^-1(y): c' = 1/h'(v) - 1, c'' = -h''/h'^3, c''' = (3 h''^2 - h' h''')/h'^5,
    h' > 0 checked on every enclosure; and the kernel's Lipschitz constant sup |c'| over every value the C's or
    the true y can take."""
    out: list[Check] = []
    if low.track is None:
        return out
    by_leg = {a.leg: a for a in (*cal.actuators, *((cal.servo,) if cal.servo is not None else ()))}
    for leg in low.track.channels:
        if not leg.kernel_ops:
            continue
        inv = _Inverse([float(x) for x in by_leg[leg.branch].output_poly])
        d1 = _derivative(inv.iv)
        d2 = _derivative(d1)
        d3 = _derivative(d2)

        def poly(cs, x):
            acc = iv.mpf(0)
            for c in cs:
                acc = acc * x + c
            return acc

        def derivs(y, leg=leg):
            v = inv.enclose(y)
            h1 = poly(d1, v)
            if not h1.a > 0:
                raise ValueError(f"{leg.branch}: h' is not positive on {v}")
            return v - y, h1, poly(d2, v), poly(d3, v)

        fs = (lambda y: derivs(y)[0],
              lambda y: 1 / derivs(y)[1] - 1,
              lambda y: -derivs(y)[2] / derivs(y)[1] ** 3,
              lambda y: (3 * derivs(y)[2] ** 2 - derivs(y)[1] * derivs(y)[3]) / derivs(y)[1] ** 5)
        output = leg.kernel_output
        arg = _argument(leg.kernel_ops, output)
        lo_b, up = enclose_sup(fs, polynomial(leg.kernel_ops, arg.name, output), *_domain(arg), parts=16)
        label = h_inverse_piece(leg.branch)
        kernel = leg.kernels[0].function
        out.append(Check(TRACK, label, kernel, _op(leg.kernel_ops, output).approx, up, lo_b, (output,)))
        # sup |c'| over [lo - err, hi + err] of the argument (the C's clamped value or the true y)
        lo, hi = _domain(arg)
        cuts = _cuts(lo - arg.err, hi + arg.err, 256)
        slope = max(float(abs(fs[1](iv.mpf([a, b]))).b) for a, b in zip(cuts, cuts[1:]))
        carrier = _op(leg.kernel_ops, output)
        out.append(Check(TRACK, label, f"{kernel}: Lipschitz constant", carrier.lipschitz, slope, slope,
                         (output,)))
    return out


def polynomial_checks(fn: str, piece: Piece, deriv) -> list[Check]:
    """parr_ik's l^2 stage: the IR's ops from the sin/cos kernels' outputs to t_l1, t_l2 (each (l_i^2 - s_c) / s_h),
    exactly, against the robot's kinematics rotated by the kernels' phases; the difference's coefficients (the
    constants' rounding, the dropped residuals) bounded over the kernels' values, against the part of the
    approximation the IR carries for them (everything but the kernels' own)."""
    if not piece.tables:
        return []
    params = dict(piece.tables[0].params)
    s_c, s_h = sp.Rational(params["s_c"]), sp.Rational(params["s_h"])
    targets = list(dict.fromkeys(op.carry for op in piece.ops if op.carry))   # the square roots' inputs: t_l1, t_l2
    true_l_sq = [deriv.even + deriv.odd, deriv.even - deriv.odd]
    return _difference_checks(fn, piece, [(t, (true_l_sq[i] - s_c) / s_h, f"{t} = (l{i + 1}^2 - s_c)/s_h")
                                          for i, t in enumerate(targets)])


def jacobian_checks(jd: RatesDesign, deriv) -> list[Check]:
    """A rates-family function's H stage (parr_jacobian's, parr_ik_rates'): each H_ik op's ideal value (in the
    sin/cos kernels' outputs) against the robot's exact (1/2) d(l_i^2)/d theta_k rotated by the fused phases, as
    polynomial_checks does for l^2 (whose check the piece needs too: it shares parr_ik's ops)."""
    from parr_codegen.kinematics.jacobian import derive_jacobian
    H = derive_jacobian(deriv).half_dl_sq
    axes = jd.api.angles
    targets = [(f"h_l{i + 1}_{ax}", H[i, k], f"H_{i + 1}{ax} = (1/2) d(l{i + 1}^2)/d {ax}")
               for i in range(H.rows) for k, ax in enumerate(axes)]
    return polynomial_checks(jd.name, jd.piece, deriv) + _difference_checks(jd.name, jd.piece, targets)


def _same_h_stage(a: RatesDesign, b: RatesDesign) -> bool:
    """b computes every op of a (parr_ik_rates: parr_jacobian's lengths and J, through its core) with the same
    kernels and tables, and its other ops carry no approximation of their own but the force gains' constants
    (torque_scale_checks checks those): a's checks hold for b."""
    mine = set(a.piece.ops)
    extra = [op for op in b.piece.ops if op not in mine]
    return (a.piece.tables == b.piece.tables and a.piece.kernels == b.piece.kernels and mine <= set(b.piece.ops)
            and not any(op.carry or (op.approx and not _is_force_gain(op)) for op in extra))


def _is_force_gain(op: Op) -> bool:
    return op.kind is Kind.MULC and op.name.startswith(FORCE_GAIN_PREFIX)


def torque_scale_checks(rd: RatesDesign) -> list[Check]:
    """parr_joint_torques' g_i = force_i 180/(1000 pi) (J in mm/deg to m/rad): the rounded constant's residual
    times the largest |force_i|, with pi exact in interval arithmetic, against the approximation the IR carries."""
    every = {op.name: op for op in rd.piece.ops}
    out = []
    for op in rd.piece.ops:
        if _is_force_gain(op):
            x = every[op.a]
            c_q = iv.mpf(op.const) * iv.mpf(2) ** -(op.frac + op.shift - x.frac)
            residual = abs(c_q - iv.mpf(180) / (1000 * iv.pi)) * iv.mpf(x.max_abs + x.err)
            out.append(Check(rd.name, rd.piece.label, f"{op.name} = {x.name} 180/(1000 pi): the constant's residual",
                             op.approx, float(residual.b), 0.0, (op.name,)))
    return out


def _difference_checks(fn: str, piece: Piece, targets: list[tuple[str, sp.Expr, str]]) -> list[Check]:
    """Each target op's ideal value, a polynomial in the sin/cos kernels' outputs, minus its true expression
    in the robot's sin/cos (rotated by the kernels' phases): bounded over the kernels' ranges, against the
    approximation the IR carries for it without the kernels' own."""
    from parr_codegen.kinematics.symbolic import TRIG
    trig = [k for k in piece.kernels if k.poly and not k.source]
    if not trig or not targets:
        return []
    symbol = {k.output: sp.Symbol(f"K_{k.output}") for k in trig}
    by_axis: dict[str, dict[str, sp.Symbol]] = {}
    phase: dict[str, float] = {}
    for k in trig:
        axis = k.function.split("(")[1].split()[0]
        by_axis.setdefault(axis, {})["sin" if k.function.startswith("sin") else "cos"] = symbol[k.output]
        phase[axis] = k.phase
    c_phi = {ax: sp.Symbol(f"cphi_{ax}") for ax in by_axis}
    s_phi = {ax: sp.Symbol(f"sphi_{ax}") for ax in by_axis}
    subs = {}
    for ax, sc in by_axis.items():   # sin(x) = sin(x' + phi) with x' = x - phi: what the kernels compute
        s_sym, c_sym = TRIG[ax]
        S, C = sc["sin"], sc["cos"]
        subs[s_sym] = S * c_phi[ax] + C * s_phi[ax]
        subs[c_sym] = C * c_phi[ax] - S * s_phi[ax]
    ideal_values = _symbolic_ideal(piece.ops, symbol, [t for t, _, _ in targets])
    every = {op.name: op for op in piece.ops}
    ranges = {symbol[n]: iv.mpf([max(-1.0, every[n].lo - every[n].err), min(1.0, every[n].hi + every[n].err)])
              for n in symbol}
    rad = iv.pi / 180
    values = dict(ranges)
    for ax in by_axis:
        values[c_phi[ax]] = iv.cos(rad * iv.mpf(phase[ax]))
        values[s_phi[ax]] = iv.sin(rad * iv.mpf(phase[ax]))
    kernel_free = [op if op.name not in symbol else _without_approx(op) for op in piece.ops]
    carried = split(kernel_free)
    out = []
    for t, truth, label in targets:
        diff = sp.expand(ideal_values[t] - truth.subs(subs, simultaneous=True))
        # per monomial of the kernels' values: its coefficient (a polynomial in the phases' cos and sin, whose
        # parts cancel only together) in intervals, times the monomial's range
        bound = iv.mpf(0)
        for monomial, coeff in sp.Poly(diff, *symbol.values()).terms():
            c = sum((_iv_eval(term, values) for term in sp.Add.make_args(sp.expand(coeff))), iv.mpf(0))
            m = iv.mpf(1)
            for sym, e in zip(symbol.values(), monomial):
                m = m * values[sym] ** e
            bound += abs(c * m)
        covers = tuple(op.name for op in stage_ops(piece.ops, t) if op.approx and op.name not in symbol)
        out.append(Check(fn, piece.label, f"{label}: constants and residuals", carried[t].approximation,
                         float(bound.b), 0.0, covers))
    return out


def _without_approx(op: Op) -> Op:
    return replace(op, approx=0.0)


def _symbolic_ideal(ops: Sequence[Op], symbol: dict[str, sp.Symbol], targets: list[str]) -> dict[str, sp.Expr]:
    """The targets' ideal values (fixedpoint.ops.ideal) in SymPy, from the given ops' values as symbols."""
    every = {op.name: op for op in ops}
    env: dict[str, sp.Expr] = dict(symbol)

    def const(k: int, e: int) -> sp.Rational:
        return sp.Rational(k) * sp.Rational(2) ** e

    for op in ops:
        binary = op.kind in (Kind.ADD, Kind.SUB, Kind.MUL)
        if op.name in env or op.kind not in ARITHMETIC or op.a not in env or (binary and op.b not in env):
            continue
        env[op.name] = ideal(op, every[op.a].frac, env[op.a], env.get(op.b), const)
    return {t: env[t] for t in targets}


def _iv_eval(term: sp.Expr, values: dict) -> object:
    coeff, factors = term.as_coeff_mul()
    acc = iv.mpf(mpmath.mpf(sp.Rational(coeff).p)) / iv.mpf(mpmath.mpf(sp.Rational(coeff).q))
    for f in factors:
        base, exp = f.as_base_exp()
        acc = acc * values[base] ** int(exp)
    return acc


def checks(low: Lowered, robot, cal) -> list[Check]:
    """Every approximation of every function of the design."""
    from parr_codegen.kinematics.symbolic import derive
    deriv = derive(robot)
    out: list[Check] = []
    for fn in low.functions:
        for piece in fn.pieces:
            out += sin_cos_checks(fn.name, piece)
            for table in piece.tables:
                out += table_checks(fn.name, piece, table)
            out += single_axis_checks(fn.name, piece, deriv, cal)
            out += polynomial_checks(fn.name, piece, deriv)
    out += h_inverse_checks(low, cal)
    first: tuple[RatesDesign, list[Check]] | None = None
    for rd in low.rates:
        if first is not None and _same_h_stage(first[0], rd):   # the same ops: the same checks, under its name
            mine = [replace(c, function=rd.name, piece=rd.piece.label) for c in first[1]]
        else:
            mine = sin_cos_checks(rd.name, rd.piece)
            for table in rd.piece.tables:
                mine += table_checks(rd.name, rd.piece, table)
            mine += jacobian_checks(rd, deriv)
            first = first or (rd, mine)
        out += mine + torque_scale_checks(rd)
    return out


__all__ = ["Check", "checks", "enclose_sup", "polynomial", "sin_cos_checks", "table_checks",
           "single_axis_checks", "h_inverse_checks", "polynomial_checks", "jacobian_checks", "torque_scale_checks"]
