"""Each kernel's approximation error, verified rigorously by interval arithmetic (mpmath.iv).

Independent of approx.approximation_error (sampling plus the h^2/8 remainder): here the input interval is
partitioned, and on each part X (midpoint m, h = X - m) the error e = f - p of the rounded polynomial is enclosed
by its Taylor form e(m) + e1(m) h + e2(m) h^2/2 + e3(X) h^3/6 (ek: k-th derivative; the remainder in Lagrange
form), every term evaluated in interval arithmetic. The enclosure's largest magnitude must not exceed the
bound the generator claims and carries into PARR_ERROR_BOUND_*. Run on the bundled robot and on the other robot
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
PARTS = 200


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


def enclose_error(fs, coeffs, lo, hi, parts=PARTS) -> float:
    """Rigorous sup |f - p| on [lo, hi]; fs = (f, f', f'', f''') as interval functions."""
    ps = [list(coeffs)]
    for _ in range(3):
        ps.append(_derivative(ps[-1]))
    worst = mpmath.mpf(0)
    cuts = _cuts(lo, hi, parts)
    for x0, x1 in zip(cuts, cuts[1:]):
        x = iv.mpf([x0, x1])
        m = iv.mpf((x0 + x1) / 2)   # any point of x will do: h = x - m is exact in interval arithmetic
        h = x - m
        e = [fs[k](m) - _poly(ps[k], m) for k in range(3)] + [fs[3](x) - _poly(ps[3], x)]
        enc = e[0] + e[1] * h + e[2] * h**2 / 2 + e[3] * h**3 / 6
        worst = max(worst, abs(enc.a), abs(enc.b))
    return float(worst)


def enclose_adaptive(fs, coeffs, lo, hi, claim: float, parts: int = 16, depth: int = 5) -> float:
    """As enclose_error, but a part whose enclosure exceeds `claim` is split in 4 (up to `depth` times): the
    result is still a rigorous bound (the max over the final parts), with work only where it is needed."""
    worst = 0.0
    cuts = _cuts(lo, hi, parts)
    stack = [(x0, x1, depth) for x0, x1 in zip(cuts, cuts[1:])]
    while stack:
        x0, x1, d = stack.pop()
        e = enclose_error(fs, coeffs, x0, x1, parts=1)
        if e > claim and d > 0:
            sub = _cuts(x0, x1, 4)
            stack += [(s0, s1, d - 1) for s0, s1 in zip(sub, sub[1:])]
        else:
            worst = max(worst, e)
    return worst


def assert_carried(piece, kernel, rigorous: float) -> None:
    """The kernel's output op carries at least the rigorous approximation error in its own error bound, so the
    error propagation (and with it PARR_ERROR_BOUND_*) starts from it: a generator that checked a kernel but left
    its error out of the bound fails here (the measured errors cannot tell: they sit below the bound's slack)."""
    op = next(op for op in piece.ops if op.name == kernel.output)
    assert op.err >= rigorous, f"{kernel.function}: {kernel.output} carries {op.err:.3g} < {rigorous:.3g}"


def assert_sampled_below(sampled: float, rigorous: float, magnitude: float, what: str) -> None:
    """The claim's sampled part (claim minus its h^2/8 and float64 allowances) is |f - p| at grid points, so at most
    the true sup, which the enclosure holds: above it, the sampling or the enclosure is wrong. The slack is float64's
    own rounding of those samples (a few ulps of the values' magnitude), nothing else."""
    slop = 8 * 2.0**-52 * (magnitude + 1.0)
    assert sampled <= rigorous + slop, f"{what}: sampled {sampled:.6g} > rigorous {rigorous:.6g}"


def test_enclosure_is_sound_and_tight():
    """On a case with a known error: p = 0 approximating sin on [0, 1], sup |e| = sin(1)."""
    fs = (iv.sin, iv.cos, lambda t: -iv.sin(t), lambda t: -iv.cos(t))
    got = enclose_error(fs, [0.0], 0.0, 1.0, parts=50)
    assert float(mpmath.sin(1)) <= got <= float(mpmath.sin(1)) * (1 + 1e-4)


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
        rigorous = enclose_error(fs, list(k.poly), *k.domain)
        assert rigorous <= k.approx_error, f"{k.function}: {rigorous:.3g} > claimed {k.approx_error:.3g}"
        assert_carried(lowered.function("parr_ik").pieces[0], k, rigorous)
        assert_sampled_below(k.approx_error - k.approx_remainder, rigorous, 1.0, k.function)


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
        rigorous = enclose_error(fs, table.coefficients(j), table.v_of(lo_q), table.v_of(hi_q), parts=64)
        assert rigorous <= table.errors[j], f"segment {j}: {rigorous:.3g} > claimed {table.errors[j]:.3g}"
        assert_sampled_below(table.errors[j] - table.remainders[j], rigorous, float(iv.sqrt(A + B).b), f"segment {j}")
        worst = max(worst, rigorous)
    roots = [k for k in piece.kernels if not k.poly]   # the two legs' square roots read this table
    assert len(roots) == 2
    for k in roots:
        assert_carried(piece, k, worst)


def test_single_axis_piece_kernels(case):
    """Each piece of parr_ik_dopl/_inev: l_i(theta) = sqrt(l_i^2(theta)) + dl_i(theta, or held), from the robot
    and the calibration afresh (SymPy, differentiated three times, evaluated in interval arithmetic)."""
    import sympy as sp

    from parr_codegen.kinematics.symbolic import TRIG, derive

    robot, cal, lowered = case
    deriv = derive(robot)
    t = sp.Symbol("t", real=True)
    ivmod = {"sin": iv.sin, "cos": iv.cos, "sqrt": iv.sqrt, "pi": iv.pi}
    checked = 0
    for fn in ("parr_ik_dopl", "parr_ik_inev"):
        for piece in lowered.function(fn).pieces:
            for k in piece.kernels:
                axis, motion, branch, hold = k.source
                c0, scale = (sp.Rational(repr(x)) for x in k.theta)
                theta = c0 + scale * t
                s_sym, c_sym = TRIG[axis]
                rad = sp.pi * theta / 180
                l_sq = deriv.single_axis_l_sq(axis)[0 if branch == "l1" else 1]
                coeffs = [sp.Rational(repr(x)) for x in cal.get(motion, branch).coefficients]
                at = sp.Rational(repr(hold)) if hold is not None else theta
                dl = sum(cf * at ** (len(coeffs) - 1 - j) for j, cf in enumerate(coeffs))
                f = sp.sqrt(l_sq.subs({s_sym: sp.sin(rad), c_sym: sp.cos(rad)})) + dl
                fs = [sp.lambdify(t, sp.diff(f, t, n), modules=[ivmod]) for n in range(4)]
                rigorous = enclose_adaptive(fs, list(k.poly), *k.domain, claim=k.approx_error)
                assert rigorous <= k.approx_error, f"{fn} {k.function}: {rigorous:.3g} > {k.approx_error:.3g}"
                assert_carried(piece, k, rigorous)
                magnitude = max(abs(c) for c in k.poly) * len(k.poly)
                assert_sampled_below(k.approx_error - k.approx_remainder, rigorous, magnitude, f"{fn} {k.function}")
                checked += 1
    assert checked >= 8
