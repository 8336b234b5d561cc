"""Each kernel's approximation error, verified rigorously by interval arithmetic (mpmath.iv).

Independent of approx.approximation_error (sampling plus the h^2/8 remainder): here the input interval is
partitioned, and on each part X (midpoint m, h = X - m) the error e = f - p of the rounded polynomial is enclosed
by its Taylor form e(m) + e1(m) h + e2(m) h^2/2 + e3(X) h^3/6 (ek: k-th derivative; the remainder in Lagrange
form), every term evaluated in interval arithmetic; parts are split where the enclosure is not yet within 1/256
of the largest error found (branch and bound). Each kernel's claimed error must hold that rigorous sup (sound),
must not exceed it by more than the sampling method's own slack (tight), and must be carried into the error
bound of the kernel's output op (so into PARR_ERROR_BOUND_*). Run on the bundled robot and on the other robot
files of tests/robot_variants.py.
"""

from __future__ import annotations

import mpmath
import pytest
from mpmath import iv
from robot_variants import ROBOTS, write_robot

from parr_codegen.codegen.generate import design
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import DEFAULT_ROBOT, load_robot

iv.dps = 30


@pytest.fixture(scope="module", params=["bundled", *sorted(ROBOTS)])
def case(request, tmp_path_factory):
    """(robot, calibration, lowered design) for one robot file."""
    path = DEFAULT_ROBOT if request.param == "bundled" else write_robot(request.param, tmp_path_factory.mktemp("r"))
    robot, cal = load_robot(path), load_calibration()
    return robot, cal, design(robot, cal)


@pytest.fixture(scope="module")
def lowered(case):
    return case[2]


def _cuts(lo: float, hi: float, parts: int) -> list:
    """parts + 1 points from exactly lo to exactly hi (neighbouring parts share a point: they cover [lo, hi])."""
    a, b = mpmath.mpf(lo), mpmath.mpf(hi)
    return [a] + [a + j * (b - a) / parts for j in range(1, parts)] + [b]


def _float_enclosure(x: float):
    """An interval holding every real that rounds to the float64 x (a scale such as pi/180 * 2^m, stored rounded)."""
    ulp = iv.mpf(2) ** -52
    return iv.mpf(x) * iv.mpf([1 - ulp.a, 1 + ulp.b])


def _poly(coeffs, x):
    acc = iv.mpf(coeffs[-1])
    for c in reversed(coeffs[:-1]):
        acc = acc * x + iv.mpf(c)
    return acc


def _derivative(coeffs):
    return [k * c for k, c in enumerate(coeffs)][1:] or [0.0]


def _part(fs, ps, x0, x1) -> tuple[float, float]:
    """On [x0, x1]: a lower bound of |e| at its midpoint and an upper bound of |e| over the part (Taylor form)."""
    x = iv.mpf([x0, x1])
    m = iv.mpf((x0 + x1) / 2)   # any point of x will do: h = x - m is exact in interval arithmetic
    h = x - m
    e = [fs[k](m) - _poly(ps[k], m) for k in range(3)] + [fs[3](x) - _poly(ps[3], x)]
    enc = e[0] + e[1] * h + e[2] * h**2 / 2 + e[3] * h**3 / 6
    at_mid = 0.0 if e[0].a <= 0 <= e[0].b else float(min(abs(e[0].a), abs(e[0].b)))
    return at_mid, float(max(abs(enc.a), abs(enc.b)))


def enclose_sup(fs, coeffs, lo, hi, parts: int = 64, rel: float = 1 / 256, depth: int = 8) -> tuple[float, float]:
    """(L, U) with L <= sup |f - p| on [lo, hi] <= U, both rigorous; fs: f and its first three derivatives as
    interval functions.

    Branch and bound: a part whose upper bound exceeds (1 + rel) L is split in 4 (at most `depth` times), so U
    ends within a factor 1 + rel of the true sup wherever the depth suffices."""
    ps = [list(coeffs)]
    for _ in range(3):
        ps.append(_derivative(ps[-1]))
    cuts = _cuts(lo, hi, parts)
    todo = [(x0, x1, depth, *_part(fs, ps, x0, x1)) for x0, x1 in zip(cuts, cuts[1:])]
    lower = max(item[3] for item in todo)
    upper = 0.0
    while todo:
        x0, x1, d, at_mid, up = todo.pop()
        lower = max(lower, at_mid)
        if up > (1 + rel) * lower and d > 0:
            sub = _cuts(x0, x1, 4)
            todo += [(s0, s1, d - 1, *_part(fs, ps, s0, s1)) for s0, s1 in zip(sub, sub[1:])]
        else:
            upper = max(upper, up)
    return lower, upper


def assert_carried(piece, kernel, rigorous: float) -> None:
    """The kernel's output op carries at least the rigorous approximation error in its own error bound, so the
    error propagation (and with it PARR_ERROR_BOUND_*) starts from it: a generator that checked a kernel but left
    its error out of the bound fails here (the measured errors cannot tell: they sit below the bound's slack)."""
    op = next(op for op in piece.ops if op.name == kernel.output)
    assert op.err >= rigorous, f"{kernel.function}: {kernel.output} carries {op.err:.3g} < {rigorous:.3g}"


def assert_sound_and_tight(claim: float, upper: float, magnitude: float, what: str) -> None:
    """upper (rigorous, within 1/256 of the true sup) <= claim, and the claim is not loose: the generator's bound
    is a grid's max (at most the sup) plus an h^2/8 term its grid keeps within 1/64 of that max, plus a float64
    allowance of 1e-13 (|f| + 1); the only other slack is float64's rounding of the samples."""
    assert upper <= claim, f"{what}: rigorous {upper:.6g} > claimed {claim:.6g}"
    slack = upper / 64 + 1e-13 * (magnitude + 1.0) + 8 * 2.0**-52 * (magnitude + 1.0)
    assert claim <= upper + slack, f"{what}: claimed {claim:.6g}, rigorous {upper:.6g}: too loose"


def test_enclosure_is_sound_and_tight():
    """On cases with a known error: p = 0 approximating sin on [0, 1] (sup |e| = sin 1, at the end), and
    p = t approximating sin on [-1, 1] (sup |e| = 1 - sin 1, at both ends)."""
    fs = (iv.sin, iv.cos, lambda t: -iv.sin(t), lambda t: -iv.cos(t))
    for coeffs, lo, truth in (([0.0], 0.0, mpmath.sin(1)), ([0.0, 1.0], -1.0, 1 - mpmath.sin(1))):
        low, up = enclose_sup(fs, coeffs, lo, 1.0)
        assert low <= float(truth) <= up <= float(truth) * (1 + 1 / 256)


def test_sin_cos_kernels(lowered):
    kernels = [k for k in lowered.function("parr_ik").pieces[0].kernels if k.poly]
    assert len(kernels) == 6
    for k in kernels:
        s = _float_enclosure(k.scale)   # the kernel approximates sin/cos(scale t) for the exact scale near k.scale

        def sin(t, s=s):
            return iv.sin(s * t)

        def cos(t, s=s):
            return iv.cos(s * t)

        if k.function.startswith("sin"):
            fs = (sin, lambda t, s=s: s * cos(t), lambda t, s=s: -s**2 * sin(t), lambda t, s=s: -s**3 * cos(t))
        else:
            fs = (cos, lambda t, s=s: -s * sin(t), lambda t, s=s: -s**2 * cos(t), lambda t, s=s: s**3 * sin(t))
        _, upper = enclose_sup(fs, list(k.poly), *k.domain)
        assert_sound_and_tight(k.approx_error, upper, 1.0, k.function)
        assert_carried(lowered.function("parr_ik").pieces[0], k, upper)


def test_sqrt_table_every_segment(lowered):
    """The square-root table: each segment against its own claimed bound, on its exact local-variable range."""
    piece = lowered.function("parr_ik").pieces[0]
    (table,) = piece.tables
    params = dict(table.params)
    s_c, s_h = iv.mpf(params["s_c"]), iv.mpf(params["s_h"])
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
        _, upper = enclose_sup(fs, table.coefficients(j), table.v_of(lo_q), table.v_of(hi_q), parts=16)
        assert_sound_and_tight(table.errors[j], upper, float(iv.sqrt(A + B).b), f"segment {j}")
        worst = max(worst, upper)
    roots = [k for k in piece.kernels if not k.poly]   # the two legs' square roots read this table
    assert len(roots) == 2
    for k in roots:
        assert_carried(piece, k, worst)


def test_single_axis_piece_kernels(case):
    """Each piece of parr_ik_dopl/_inev: l_i(theta) = sqrt(l_i^2(theta)) + dl_i(theta, or held), from the robot
    and the calibration afresh (SymPy, differentiated three times, evaluated in interval arithmetic)."""
    import sympy as sp

    from sympy.printing.pycode import MpmathPrinter

    from parr_codegen.kinematics.symbolic import TRIG, derive

    robot, cal, lowered = case
    deriv = derive(robot)
    t = sp.Symbol("t", real=True)
    # constants enter as intervals: a Rational p/q as mpf(p)/mpf(q) (MpmathPrinter), a Float as its exact value
    ivmod = {"sin": iv.sin, "cos": iv.cos, "sqrt": iv.sqrt, "pi": iv.pi,
             "mpf": lambda x: iv.mpf(mpmath.mpf(x)) if isinstance(x, tuple) else iv.mpf(x)}
    printer = MpmathPrinter({"fully_qualified_modules": False, "inline": True, "allow_unknown_functions": True,
                             "user_functions": {}})
    checked = 0
    for fn in ("parr_ik_dopl", "parr_ik_inev"):
        for piece in lowered.function(fn).pieces:
            for k in piece.kernels:
                axis, motion, branch, hold = k.source
                c0, scale = (sp.Rational(x) for x in k.theta)   # dyadic floats: exactly
                theta = c0 + scale * t
                s_sym, c_sym = TRIG[axis]
                rad = sp.pi * theta / 180
                l_sq = deriv.single_axis_l_sq(axis)[0 if branch == "l1" else 1]
                coeffs = [sp.Rational(repr(x)) for x in cal.get(motion, branch).coefficients]
                at = sp.Rational(repr(hold)) if hold is not None else theta
                dl = sum(cf * at ** (len(coeffs) - 1 - j) for j, cf in enumerate(coeffs))
                f = sp.sqrt(l_sq.subs({s_sym: sp.sin(rad), c_sym: sp.cos(rad)})) + dl
                fs = [sp.lambdify(t, sp.diff(f, t, n), modules=[ivmod], printer=printer) for n in range(4)]
                _, upper = enclose_sup(fs, list(k.poly), *k.domain, parts=16)
                magnitude = max(abs(c) for c in k.poly) * len(k.poly)
                assert_sound_and_tight(k.approx_error, upper, magnitude, f"{fn} {k.function}")
                assert_carried(piece, k, upper)
                checked += 1
    assert checked >= 8
