"""Fixed-point lowering of the API functions (parr_codegen.api): formats, ranges, kernels, the proven bound.

One lowering per family of functions (LOWERINGS); they share the analyses of the MAW (LoweringContext).

Input: the Robot, the Calibration and the symbolic Derivation. Output: a `Lowered` design (fixedpoint.design,
plain dataclasses) that both the C templates and the bit-exact Python model (fixedpoint.model) consume, so they
cannot disagree.
"""

from __future__ import annotations

import copy
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import mpmath
import numpy as np
import sympy as sp

from parr_codegen import api
from parr_codegen.api import Family, Function, Status
from parr_codegen.codegen.track import lower_track
from parr_codegen.errors import GenerationError
from parr_codegen.fixedpoint.approx import second_derivative_bound
from parr_codegen.fixedpoint.design import (
    Actuator,
    Correction,
    Domain,
    ExactKinematics,
    FunctionIR,
    Inputs,
    Lowered,
)
from parr_codegen.fixedpoint.budget import allocate, sensitivities
from parr_codegen.fixedpoint.factor import cheapest_nesting
from parr_codegen.fixedpoint.fusion import find_phase, rotate
from parr_codegen.fixedpoint.ir import Builder
from parr_codegen.fixedpoint.rates_design import RatesDesign
from parr_codegen.fixedpoint.kernel_info import KernelInfo
from parr_codegen.fixedpoint.kernels import (
    normalize,
    poly_kernel,
    raw_range,
    renormalize,
    sin_cos_deg,
    table_kernel,
)
from parr_codegen.fixedpoint.ops import Kind, fits_int32
from parr_codegen.fixedpoint.passes import Passes
from parr_codegen.fixedpoint.piece import Piece, ReachCheck
from parr_codegen.fixedpoint.segments import SegmentTable, fit_table
from parr_codegen.fixedpoint.rules import frac_for_range
from parr_codegen.inputs.calibration import AXIS_MOTIONS, BRANCHES, Calibration, ErrorPolynomial, check_calibration
from parr_codegen.inputs.robot import AXES, Robot
from parr_codegen.inputs.tomlio import Origin
from parr_codegen.kinematics.jacobian import half_d_dtheta
from parr_codegen.kinematics.symbolic import HORNER_ORDER, TRIG, Derivation, nested, theta

ANGLE_FRAC_BITS = 16          # angle argument = degrees * 2^16 (resolution 1.5e-5 deg)
LENGTH_FRAC_BITS = 20         # length result  = mm * 2^20 (resolution 0.95 nm; l <= 2048 mm)
TRIG_TARGET = 1.5e-8          # |sin, cos approximation error| (dimensionless), every kernel, without the budget pass
TRIG_BUDGET = 90e-6           # mm: sum of (max |dl_i/d term| x target) the budget pass allocates to the sin/cos
                              # kernels: a design knob, not a share of the proven bound (the degrees land below
                              # their targets, the maxima do not coincide; the bound is what the IR derives)
SQRT_TARGET = 2e-5            # mm: sqrt kernel of parr_ik as one polynomial (degree 10), without the segments pass
SQRT_TABLE_TARGET = 4e-6      # mm: each segment of the sqrt table (segments pass)
SQRT_TABLE_DEGREE = 3         # cubic segments (fit_table picks how many: 33 for the PARR's l^2 interval)
SQRT_TABLE = "parr_sqrt_table"
SHIFT_BUDGET = 10e-6          # mm: what dropping symbols' renormalising shifts may add to parr_ik's bound, in all
PIECE_TARGET = 3e-6           # mm: single-axis polynomials (geometry + calibration folded)
GRID_STEP_DEG = 0.5           # workspace grid of the l^2 range analysis
T_MARGIN = 1e-4               # |t| <= 1 - T_MARGIN, so t fits Q31 with no wasted bit
BOUND_LIMIT_NM = 1000         # the hard limit on the proven bound (nm) the tool accepts

# ---------------------------------------------------------------- helpers

def angle_limits_q(robot: Robot) -> dict[str, tuple[int, int]]:
    """The MAW in the angle format, rounded inwards so an accepted input never lies outside the MAW."""
    scale = 2**ANGLE_FRAC_BITS
    out = {}
    for ax, (lo, hi) in robot.limits_deg.items():
        q = (math.ceil(lo * scale), math.floor(hi * scale))
        out[ax] = tuple(_fitting(q[k], api.limit_macro(ax, end), robot.origin, f"limits_deg.{ax}[{k}]")
                        for k, end in enumerate(("MIN", "MAX")))
    return out


def domain_q(domain_deg: tuple[float, float]) -> tuple[int, int]:
    """A calibration domain in the angle format, rounded inwards: the inputs that count as inside it."""
    scale = 2**ANGLE_FRAC_BITS
    return math.ceil(domain_deg[0] * scale), math.floor(domain_deg[1] * scale)


def _lsq_numeric(deriv: Derivation):
    syms = [s for ax in AXES for s in TRIG[ax]]
    return [sp.lambdify(syms, e, "numpy") for e in deriv.l_sq]


def l_sq_range(robot: Robot, deriv: Derivation) -> tuple[tuple[float, float], ...]:
    """Proven range of l_i^2 over the MAW: grid extremes widened by a Lipschitz margin.

    |d(l_i^2)/d angle| <= 2 |D_i||B_i| per radian for each angle (a rotation moves R B at speed <= |B|), so
    any pose lies within half a grid step of a grid pose in each angle.
    """
    grids = []
    for ax in AXES:
        lo, hi = robot.limits_deg[ax]
        n = int(math.ceil((hi - lo) / GRID_STEP_DEG)) + 1
        grids.append(np.linspace(lo, hi, n))
    a, b, g = np.meshgrid(*[np.radians(x) for x in grids], indexing="ij", sparse=True)
    trig = [np.sin(a), np.cos(a), np.sin(b), np.cos(b), np.sin(g), np.cos(g)]
    out = []
    for fn, lever in zip(_lsq_numeric(deriv), deriv.lever):
        vals = np.broadcast_to(fn(*trig), np.broadcast_shapes(a.shape, b.shape, g.shape))
        steps = [x[1] - x[0] for x in grids]
        margin = sum(2 * lever * math.radians(h) / 2 for h in steps)
        # rounded outwards to whole mm^2: a last-bit difference in a CPU's sin/cos cannot move the result,
        # so the generated constants are the same on every machine
        out.append((float(math.floor(float(vals.min()) - margin)), float(math.ceil(float(vals.max()) + margin))))
    return tuple(out)


# ---------------------------------------------------------------- expression lowering

def _interval_of(b: Builder, names: list[str]) -> tuple[float, float]:
    return sum(b[n].lo for n in names), sum(b[n].hi for n in names)


def lower_expr(b: Builder, expr: sp.Expr, env: dict[sp.Symbol, str], frac: int | None = None,
               renorm: bool = True, plain: frozenset[sp.Symbol] = frozenset()) -> str:
    """Lower a polynomial expression in the trig symbols; frac forces the result's format (coarser only).

    renorm: shift each factor of a product to the full int32 range first (finest rounding, one shift each);
    without it (the shifts pass) only the sin/cos symbols are renormalised (once each, shared by every
    product), and a product or sum enters the next SMULL in the format it has: no instruction is spent on
    renormalising intermediates. plain: symbols never renormalised (the shifts pass drops a symbol's
    shift where it costs almost nothing in the bound).
    """
    if expr.is_Symbol:
        name = env[expr]
        if frac is None or b[name].frac == frac:
            return name
        return b.mulc(name, 1.0, frac=frac, exact_const=True, comment=f"{name} in Q{frac}")
    if expr.is_Mul:
        coeff, factors = expr.as_coeff_mul()
        # operands at full int32 range: the product's floor then costs the fewest bits (an exact shift)
        names = [lower_expr(b, f, env, renorm=renorm, plain=plain) for f in factors]
        # without renorm, a sin/cos symbol is still renormalised (once, shared) when it meets another factor
        # in a product; times a constant it enters as it is (the constant takes the format that keeps shift 32)
        names = [renormalize(b, n) if renorm or (f.is_Symbol and len(factors) > 1 and f not in plain) else n
                 for n, f in zip(names, factors)]
        p = names[0]
        for k, n in enumerate(names[1:]):
            last = k == len(names) - 2 and coeff == 1
            p = b.mul(p, n, frac=frac if last else None, comment=_short(sp.Mul(*factors[: k + 2])))
        if coeff != 1:
            return b.mulc(p, float(coeff), frac=frac, comment=_short(expr))
        if len(names) == 1 and frac is not None:
            return lower_expr(b, factors[0], env, frac, renorm, plain)
        return p
    if expr.is_Add:
        const, terms = expr.as_coeff_add()
        names = [lower_expr(b, t, env, renorm=renorm, plain=plain) for t in terms]
        lo, hi = _interval_of(b, names)
        f = min(min(b[n].frac for n in names), frac_for_range(max(abs(lo), abs(hi)) + abs(float(const)) + 1e-9))
        if frac is not None:
            if frac > f:
                raise GenerationError(f"cannot hold {_short(expr)} in Q{frac}")
            f = frac
        names = [n if b[n].frac == f else lower_expr(b, t, env, f, renorm, plain) for n, t in zip(names, terms)]
        s = names[0]
        for k, n in enumerate(names[1:]):
            s = b.add(s, n, comment=_short(sp.Add(*terms[: k + 2])))
        if const != 0:
            s = b.addc(s, float(const), comment=_short(expr))
        return s
    if expr.is_Pow and expr.exp.is_Integer and expr.exp > 1:
        return lower_expr(b, sp.Mul(expr.base, expr.base ** (expr.exp - 1), evaluate=False), env, frac, renorm, plain)
    raise GenerationError(f"cannot lower {expr!r}")


@functools.lru_cache(maxsize=8192)   # bounded: a long process (the tests) designs many robots
def _short(expr: sp.Expr, limit: int = 70) -> str:
    """The expression an op computes, for its C comment: 4 significant digits, at most `limit` characters.

    Cached: the lowering meets the same subexpressions many times (E and O are lowered twice, and the factor
    search tries many nestings), and sp.N of a large expression is the slowest step of `generate`."""
    text = str(sp.N(expr, 4)).replace("**", "^")
    return text if len(text) <= limit else text[: limit - 3] + "..."


# ---------------------------------------------------------------- what every function's lowering shares

@dataclass(frozen=True)
class LoweringContext:
    """The inputs of every function's lowering, and the analyses of the MAW they share (computed once)."""

    robot: Robot
    cal: Calibration
    deriv: Derivation
    limits_q: dict[str, tuple[int, int]]
    l_sq_ranges: tuple[tuple[float, float], ...]   # proven range of l_i^2 over the MAW, mm^2, per leg
    l_range: tuple[float, float]                   # proven range of l over the MAW, mm
    passes: Passes = field(default_factory=Passes)  # the optional lowering passes that are on
    #: ik_stage's result per angle tuple: parr_ik and parr_jacobian share it, and its kernels' Remez fits take
    #: about 4 s (not part of the context's value: compare=False)
    stages: dict[tuple[str, ...], IKStage] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def build(cls, robot: Robot, cal: Calibration, deriv: Derivation,
              limits_q: dict[str, tuple[int, int]], passes: Passes = Passes()) -> LoweringContext:
        ranges = l_sq_range(robot, deriv)
        s_lo, s_hi = min(r[0] for r in ranges), max(r[1] for r in ranges)
        if s_lo <= 0:
            raise robot.origin.error("geometry", f"a leg length may reach zero inside the MAW "
                                                 f"(l^2 >= {s_lo:.1f} mm^2 is all the analysis can prove)")
        l_max = 2.0 ** (31 - LENGTH_FRAC_BITS)
        if math.sqrt(s_hi) >= l_max:
            raise robot.origin.error("geometry", f"a leg length may reach {math.sqrt(s_hi):.1f} mm inside the MAW; the "
                                                 f"length format Q{31 - LENGTH_FRAC_BITS}.{LENGTH_FRAC_BITS} holds "
                                                 f"lengths below {l_max:g} mm")
        return cls(robot, cal, deriv, limits_q, ranges, (math.sqrt(s_lo), math.sqrt(s_hi)), passes)


# ---------------------------------------------------------------- parr_ik (eqs. 4/5)

def trig_targets(robot: Robot, deriv: Derivation, passes: Passes,
                 phases: dict[str, float] | None = None) -> dict[sp.Symbol, float]:
    """Each sin/cos kernel's approximation target: its share of TRIG_BUDGET by sensitivity, or TRIG_TARGET.

    phases: axes whose kernels compute sin/cos of (angle - phase); their sensitivities are those of the
    rotated l^2 over the shifted limits.
    """
    terms = [s for ax in AXES for s in TRIG[ax]]
    if not passes.budget:
        return {t: TRIG_TARGET for t in terms}
    l_sq, limits = list(deriv.l_sq), dict(robot.limits_deg)
    for ax, psi in (phases or {}).items():
        l_sq, _ = rotate(l_sq, *TRIG[ax], psi)
        limits[ax] = (limits[ax][0] - psi, limits[ax][1] - psi)
    return allocate(sensitivities(l_sq, terms, TRIG, limits), TRIG_BUDGET)



def fusion_phases(deriv: Derivation, passes: Passes) -> dict[str, float]:
    """The axes where every (cos, sin) pair of E and O shares one phase (amplitude-phase fusion)."""
    if not passes.fusion:
        return {}
    found = {ax: find_phase([deriv.even, deriv.odd], *TRIG[ax]) for ax in AXES}
    return {ax: ph.psi_deg for ax, ph in found.items() if ph is not None and ph.psi_deg != 0}



@dataclass
class IKStage:
    """parr_ik's ops up to its lengths, in their builder: what a function sharing parr_ik's trigonometry and
    lengths (parr_jacobian) continues from, so it computes the very same l_i (and the same reach test)."""

    b: Builder
    env: dict[sp.Symbol, str]      # each trig symbol's op (sin/cos of angle - phase on a fused axis)
    kernels: list[KernelInfo]
    t: tuple[str, str]             # t_li = (l_i^2 - s_c) / s_h
    s_c: float
    s_h: float
    s_min: tuple[float, float]     # the smallest l_i^2 either the C's or the true value can take, mm^2
    lengths: tuple[str, str]       # l1, l2 (length format)
    tables: tuple[SegmentTable, ...]
    phases: dict[str, float]       # the axes whose symbols stand for sin/cos(angle - phase), degrees


def lower_full_ik(ctx: LoweringContext, api_fn: Function) -> FunctionIR:
    """Eqs. 4-5 for any pose of the MAW: sin/cos kernels, l^2 = E +- O, a sqrt kernel (or table) per leg."""
    st = ik_stage(ctx, api_fn)
    b, outs = st.b, list(st.lengths)
    ops = tuple(b.live_ops(outs))
    bound = max(b[o].err for o in outs)
    lo_q, hi_q = ctx.limits_q[api_fn.angles[0]]
    piece = Piece(lo_q, hi_q, Status.OK, ops, (outs[0], outs[1]), "eqs. 4-5 over the MAW", bound, tuple(st.kernels),
                  st.tables)
    return FunctionIR(api_fn, (piece,), bound)


def ik_stage(ctx: LoweringContext, api_fn: Function) -> IKStage:
    """parr_ik's sin/cos kernels, l^2 = E +- O and its sqrt kernel (or table) per leg, in one builder: built once
    per context and angles, and each caller gets its own copy (it goes on adding ops to the builder)."""
    key = tuple(api_fn.angles)
    if key not in ctx.stages:
        ctx.stages[key] = _build_ik_stage(ctx, api_fn)
    return copy.deepcopy(ctx.stages[key])


def _build_ik_stage(ctx: LoweringContext, api_fn: Function) -> IKStage:
    robot, deriv, limits_q, passes = ctx.robot, ctx.deriv, ctx.limits_q, ctx.passes
    b = Builder(prefix="t")
    env: dict[sp.Symbol, str] = {}
    kernels: list[KernelInfo] = []
    phases = fusion_phases(deriv, passes)
    targets = trig_targets(robot, deriv, passes, phases)
    even, odd, dropped = deriv.even, deriv.odd, 0.0
    applied: dict[str, float] = {}
    for ax in api_fn.angles:
        lo, hi = limits_q[ax]
        name = b.input(ax, ANGLE_FRAC_BITS, lo * 2.0**-ANGLE_FRAC_BITS, hi * 2.0**-ANGLE_FRAC_BITS,
                       comment=f"{ax}, degrees (Q{ANGLE_FRAC_BITS})")
        s, c, infos = sin_cos_deg(b, name, ax, targets[TRIG[ax][0]], targets[TRIG[ax][1]], passes.shifts,
                                  phases.get(ax, 0.0), passes.minimax)
        env[TRIG[ax][0]], env[TRIG[ax][1]] = s, c
        kernels += infos
        if infos[0].phase:   # the symbols of this axis now stand for sin/cos(angle - phase), exactly
            (even, odd), d = rotate([even, odd], *TRIG[ax], infos[0].phase)
            dropped += d
            applied[ax] = infos[0].phase
    ranges = ctx.l_sq_ranges
    s_lo, s_hi = min(r[0] for r in ranges), max(r[1] for r in ranges)   # LoweringContext.build checked l < 2^11 mm
    s_c, s_h = (s_lo + s_hi) / 2, (s_hi - s_lo) / 2 * (1 + T_MARGIN)
    # normalised l^2: t_i = (l_i^2 - s_c) / s_h in [-1, 1]; E and O carry the scaling in their constants
    if passes.factor:   # the cheapest nesting of E and O (an exhaustive search), else multivariate Horner
        e_n = cheapest_nesting((even - sp.Rational(s_c)) / sp.Rational(s_h), HORNER_ORDER)
        o_n = cheapest_nesting(odd / sp.Rational(s_h), HORNER_ORDER)
    else:
        e_n = nested((even - sp.Rational(s_c)) / sp.Rational(s_h))
        o_n = nested(odd / sp.Rational(s_h))
    renorm = not passes.shifts
    plain: frozenset[sp.Symbol] = frozenset()
    b_try, e_name, o_name = _lower_even_odd(copy.deepcopy(b), e_n, o_n, env, renorm, plain)
    if passes.shifts:   # drop sin/cos symbols' renormalising shifts, cheapest first, within SHIFT_BUDGET
        lipschitz = s_h / (2 * math.sqrt(s_lo))
        start_err = max(b_try[e_name].err, b_try[o_name].err)
        while True:
            best = None
            for sym in [x for ax in AXES for x in TRIG[ax] if x not in plain]:
                cand = _lower_even_odd(copy.deepcopy(b), e_n, o_n, env, renorm, plain | {sym})
                cost = (max(cand[0][cand[1]].err, cand[0][cand[2]].err) - start_err) * lipschitz
                if _shifts(cand[0]) < _shifts(b_try) and cost <= SHIFT_BUDGET and (best is None or cost < best[0]):
                    best = (cost, sym, cand)
            if best is None:
                break
            plain, (b_try, e_name, o_name) = plain | {best[1]}, best[2]
    b = b_try
    if dropped:   # the rounding residuals of the fused phases, each monomial at most 1 (fusion.rotate)
        b.widen_error(e_name, dropped / s_h)
        b.widen_error(o_name, dropped / s_h)
    t_ranges = [((lo - s_c) / s_h, (hi - s_c) / s_h) for lo, hi in ranges]
    norm = f"s_c = {s_c:.1f} mm^2, s_h = {s_h:.1f} mm^2"
    t1 = b.add(e_name, o_name, name="t_l1", true_range=t_ranges[0],
               comment=f"t_l1 = (l1^2 - s_c)/s_h = E + O (eq. 4 squared), {norm}")
    t2 = b.add(e_name, o_name, name="t_l2", negate_b=True, true_range=t_ranges[1],
               comment=f"t_l2 = (l2^2 - s_c)/s_h = E - O, {norm}")
    outs = []
    tables: tuple[SegmentTable, ...] = ()
    table = sqrt_table(b, (t1, t2), s_c, s_h) if passes.segments else None
    if table is not None:
        tables = (table,)
    for i, t in enumerate((t1, t2)):
        t_lo, t_hi = t_ranges[i]
        label = f"l{i + 1} = sqrt(s_c + s_h t_l{i + 1})"
        # the smallest l^2 either the C's value or the true one can take: the square root's Lipschitz constant
        # holds between them (evidence.approx_check checks it over the same hull)
        s_min = s_c + s_h * (min(t_lo, b[t].lo) - b[t].err)
        if table is not None:
            out, info = table_kernel(b, t, table, f"l{i + 1}", s_h / (2 * math.sqrt(s_min)))
            outs.append(out)
            kernels.append(info)
            continue
        out, info = poly_kernel(b, t, lambda x: np.sqrt(s_c + s_h * x),
                                lambda x: mpmath.sqrt(mpmath.mpf(s_c) + mpmath.mpf(s_h) * x), t_lo, t_hi,
                                s_h * s_h / (4 * s_min**1.5),
                                LENGTH_FRAC_BITS, SQRT_TARGET, prefix=f"l{i + 1}", label=label,
                                lipschitz=s_h / (2 * math.sqrt(s_min)))
        outs.append(out)
        kernels.append(info)
    s_mins = tuple(s_c + s_h * (min(t_ranges[i][0], b[t].lo) - b[t].err) for i, t in enumerate((t1, t2)))
    return IKStage(b, env, kernels, (t1, t2), s_c, s_h, (s_mins[0], s_mins[1]), (outs[0], outs[1]), tables, applied)



def _lower_even_odd(b: Builder, e_n: sp.Expr, o_n: sp.Expr, env: dict[sp.Symbol, str], renorm: bool,
                    plain: frozenset[sp.Symbol]) -> tuple[Builder, str, str]:
    """E and O lowered into b in one common format (the finest both fit)."""
    e_name = lower_expr(b, e_n, env, renorm=renorm, plain=plain)
    o_name = lower_expr(b, o_n, env, renorm=renorm, plain=plain)
    f = min(b[e_name].frac, b[o_name].frac, frac_for_range(1.0 + 1e-6))
    e_name = b.rename(lower_expr(b, e_n, env, f, renorm, plain), "e_even")
    o_name = b.rename(lower_expr(b, o_n, env, f, renorm, plain), "o_odd")
    return b, e_name, o_name



def _shifts(b: Builder) -> int:
    """Renormalising shifts among the ops E and O depend on."""
    return sum(1 for op in b.live_ops(["e_even", "o_odd"]) if op.kind is Kind.SCALE and "renormalise" in op.comment)



def sqrt_table(b: Builder, ts: tuple[str, ...], s_c: float, s_h: float) -> SegmentTable | None:
    """l = sqrt(s_c + s_h t) as cubic segments over the integers the t ops may hold (both legs share it);
    None when no table within segments.MAX_TABLE_BYTES meets even 4 SQRT_TABLE_TARGET (one polynomial then)."""
    lo_q, hi_q = raw_range(b, list(ts))
    frac = b[ts[0]].frac
    s_min = s_c + s_h * lo_q * 2.0**-frac
    if s_min <= 0:
        raise GenerationError(f"the proven l^2 interval reaches {s_min:.3g} mm^2: no square root table")

    def f2(a: float, _b: float) -> float:   # |l''(t)| = s_h^2 / (4 l^3), largest at the segment's low end
        return s_h * s_h / (4 * (s_c + s_h * a) ** 1.5)

    for relax in (1, 2, 4):   # a wider l^2 interval (another robot) may need a coarser share of the bound
        try:
            return fit_table(SQRT_TABLE, "l = sqrt(s_c + s_h t)", lambda t: np.sqrt(s_c + s_h * t),
                             lambda t: mpmath.sqrt(mpmath.mpf(s_c) + mpmath.mpf(s_h) * t), f2, lo_q, hi_q, frac,
                             LENGTH_FRAC_BITS, SQRT_TABLE_DEGREE, relax * SQRT_TABLE_TARGET,
                             params=(("s_c", s_c), ("s_h", s_h)), unit="mm")
        except GenerationError:
            continue
    return None


# ---------------------------------------------------------------- single-axis functions (eqs. 19-22)

@dataclass(frozen=True)
class _Span:
    lo_q: int
    hi_q: int
    motion: str
    hold: float | None     # the domain edge the correction is held at, or None inside the domain


def single_axis_spans(axis: str, cal: Calibration, limits_q: tuple[int, int]) -> list[_Span]:
    """Split the MAW of one axis into integer input ranges: inside a domain, or held at its nearer edge."""
    pos_m, neg_m = AXIS_MOTIONS[axis]
    spans: list[_Span] = []
    for motion, (lo_q, hi_q) in ((neg_m, (limits_q[0], min(limits_q[1], -1))), (pos_m, (max(limits_q[0], 0), limits_q[1]))):
        if lo_q > hi_q:
            continue
        dlo, dhi = cal.get(motion, "l1").domain_deg   # one per motion: check_calibration proved l1's = l2's
        d_lo_q, d_hi_q = domain_q((dlo, dhi))
        in_lo, in_hi = max(lo_q, d_lo_q), min(hi_q, d_hi_q)
        if in_lo > in_hi:   # cannot happen after check_calibration (inside the MAW, wider than one angle step)
            raise cal.error(cal.get(motion, "l1"), "domain_deg", f"domain [{dlo:g}, {dhi:g}] deg holds no angle of "
                            f"the Q{ANGLE_FRAC_BITS} angle format inside the MAW")
        if lo_q < in_lo:
            spans.append(_Span(lo_q, in_lo - 1, motion, dlo))
        spans.append(_Span(in_lo, in_hi, motion, None))
        if in_hi < hi_q:
            spans.append(_Span(in_hi + 1, hi_q, motion, dhi))
    return spans


def _geometry_f2_bound(robot: Robot, l_range: tuple[float, float]) -> float:
    """sup |l''(theta)| in mm/deg^2 for a single-axis rotation: l'' <= (l |v''| + |v'|^2) / l, |v'|,|v''| <= |B| k^n."""
    k = math.pi / 180
    B = max(math.sqrt(sum(x * x for x in b)) for b in robot.B)
    l_min, l_max = l_range
    return k * k * B * (l_max + B) / l_min


@dataclass(frozen=True)
class _PieceFunction:
    """l_i(theta) + dl_i(theta, or its held domain edge) on one piece, in the kernel variable w = (theta - c)/unit."""

    geo: Callable[[np.ndarray], np.ndarray]
    geo_mp: Callable[[mpmath.mpf], mpmath.mpf]
    poly: ErrorPolynomial
    hold: float | None
    c: float
    unit: float

    def __call__(self, w: np.ndarray) -> np.ndarray:
        theta = self.c + self.unit * w
        dl = self.poly(self.hold) + 0 * w if self.hold is not None else self.poly(theta)
        return self.geo(theta) + dl

    def mp(self, w: mpmath.mpf) -> mpmath.mpf:
        theta = mpmath.mpf(self.c) + mpmath.mpf(self.unit) * w
        at = mpmath.mpf(self.hold) if self.hold is not None else theta
        return self.geo_mp(theta) + mpmath.polyval([mpmath.mpf(x) for x in self.poly.coefficients], at)


def _legs_identical(deriv: Derivation, cal: Calibration, axis: str, motion: str) -> bool:
    """l1 == l2 on this motion, proven symbolically: the same l^2 polynomial and the same correction."""
    l_sq = deriv.single_axis_l_sq(axis)
    p1, p2 = cal.get(motion, "l1"), cal.get(motion, "l2")
    return bool(sp.expand(l_sq[0] - l_sq[1]) == 0) and p1.coefficients == p2.coefficients


@dataclass(frozen=True)
class _AxisGeometry:
    """What every piece of one axis shares: l_i(theta) in numpy and mpmath, and the bound on l''."""

    geo: tuple[Callable[[np.ndarray], np.ndarray], ...]
    geo_mp: tuple[Callable[[mpmath.mpf], mpmath.mpf], ...]
    f2: float


def lower_piece(cal: Calibration, deriv: Derivation, axis: str, span: _Span, axis_geo: _AxisGeometry) -> Piece:
    """One piece of a single-axis function: offset, normalise, one polynomial per distinct leg."""
    scale = 2.0**-ANGLE_FRAC_BITS
    tag = span.motion.lower()
    lo, hi = span.lo_q * scale, span.hi_q * scale
    center_q = (span.lo_q + span.hi_q) // 2
    b = Builder(prefix=tag)
    x = b.input(axis, ANGLE_FRAC_BITS, lo, hi, comment=f"{axis}, degrees (Q{ANGLE_FRAC_BITS})")
    d, c = b.offset(x, center_q * scale, name=f"{tag}_d", comment=f"{axis} - {center_q * scale:.6f} deg (exact)")
    v, m = normalize(b, d, f"{tag}_v", f"({axis} - {center_q * scale:.6f}) / {{unit}} deg (exact)")
    unit = 2.0**m
    w_lo, w_hi = (lo - c) / unit, (hi - c) / unit
    shared = _legs_identical(deriv, cal, axis, span.motion)
    outs: list[str] = []
    kernels: list[KernelInfo] = []
    for i, branch in enumerate(BRANCHES):
        if i == 1 and shared:
            outs.append(outs[0])
            continue
        poly = cal.get(span.motion, branch)
        fn = _PieceFunction(axis_geo.geo[i], axis_geo.geo_mp[i], poly, span.hold, c, unit)
        dl_f2 = 0.0 if span.hold is not None else second_derivative_bound(list(reversed(poly.coefficients)),
                                                                          max(abs(lo), abs(hi)))
        where = "inside" if span.hold is None else f"held at {span.hold:g} deg,"
        label = (f"{'l1 = l2' if shared else branch} in {span.motion} ({where} domain "
                 f"{poly.domain_deg[0]:g}..{poly.domain_deg[1]:g} deg), eq. {poly.equation or '?'}")
        out, info = poly_kernel(b, v, fn, fn.mp, w_lo, w_hi, (axis_geo.f2 + dl_f2) * unit * unit, LENGTH_FRAC_BITS,
                                PIECE_TARGET, prefix=f"{tag}_{branch}", label=label)
        if info.poly:   # what the independent interval check needs: the angle of t, and what l is
            info = replace(info, theta=(c, unit * info.scale), source=(axis, span.motion, branch, span.hold))
        outs.append(out)
        kernels.append(info)
    status = Status.OK if span.hold is None else Status.OUTSIDE_CALIBRATION
    return Piece(span.lo_q, span.hi_q, status, tuple(b.live_ops(outs)), (outs[0], outs[1]),
                 f"{span.motion} {'inside its domain' if span.hold is None else 'outside its domain'}",
                 max(b[o].err for o in outs), tuple(kernels))


def lower_single_axis(ctx: LoweringContext, api_fn: Function) -> FunctionIR:
    """Eqs. 19-22: one angle, geometry and correction folded into one polynomial per piece (and leg)."""
    axis = api_fn.axis
    lengths = ctx.deriv.single_axis_lengths(axis)
    axis_geo = _AxisGeometry(tuple(sp.lambdify(theta, e, "numpy") for e in lengths),
                             tuple(sp.lambdify(theta, e, "mpmath") for e in lengths),
                             _geometry_f2_bound(ctx.robot, ctx.l_range))
    pieces = tuple(lower_piece(ctx.cal, ctx.deriv, axis, span, axis_geo)
                   for span in single_axis_spans(axis, ctx.cal, ctx.limits_q[axis]))
    return FunctionIR(api_fn, pieces, max(p.bound for p in pieces))


#: how each family of API functions is lowered; a new API function of a new family adds its lowering here
LOWERINGS: dict[Family, Callable[[LoweringContext, Function], FunctionIR]] = {
    Family.IK: lower_full_ik,
    Family.SINGLE_AXIS: lower_single_axis,
}


# ---------------------------------------------------------------- all of it

#: the rates family's lowering (codegen.jacobian.lower_rates): it continues from this module's ik_stage, so
#: the caller passes it in rather than this module importing it (no import cycle)
RatesLowering = Callable[[LoweringContext, tuple[int, int]], tuple[RatesDesign, ...]]


def lower(robot: Robot, cal: Calibration, deriv: Derivation, passes: Passes = Passes(),
          rates: RatesLowering | None = None) -> Lowered:
    """The whole design; a robot or calibration the fixed-point scheme cannot serve is a GenerationError.

    The calibration is checked against this robot first (the loader's rules, check_calibration): a calibration
    loaded for another robot, or built in memory, gets the same checks as a file given to any command.
    rates: lowers the rates family on the same context (its ik_stage shared with parr_ik); None: none of it."""
    check_calibration(cal, robot)
    try:
        return _lower(robot, cal, deriv, passes, rates)
    except (OverflowError, ValueError, ZeroDivisionError) as exc:
        raise GenerationError(f"cannot lower {robot.source_name} with {cal.source_name} to fixed point: {exc}. "
                              "Check the geometry (leg lengths, MAW) and the calibration domains.") from exc


def _lower(robot: Robot, cal: Calibration, deriv: Derivation, passes: Passes,
           rates: RatesLowering | None) -> Lowered:
    # the header constants first: one that cannot be emitted names its input key before any kernel is fitted
    limits_q, domains = angle_limits_q(robot), _domains(cal)
    ctx = LoweringContext.build(robot, cal, deriv, limits_q, passes)   # refuses legs the length format cannot hold
    l0 = deriv.home_length()
    length_format = f"mm * 2^{LENGTH_FRAC_BITS}, the length format"
    l0_q = _fitting(round(l0 * 2**LENGTH_FRAC_BITS), f"PARR_L0 ({l0:g} {length_format})", robot.origin, "geometry")
    actuator = _actuator(robot)
    reach_mm, reach_q = _reach(robot, l0_q)
    unchecked = tuple(LOWERINGS[fn.family](ctx, fn) for fn in api.FUNCTIONS)
    functions = tuple(with_reach(f, reach_q) for f in unchecked)
    inputs = Inputs(robot.source_name, robot.sha256, cal.source_name, cal.sha256, cal.content_id())
    low = Lowered(ANGLE_FRAC_BITS, LENGTH_FRAC_BITS, limits_q, l0, l0_q, functions, ctx.l_range, inputs,
                  domains, actuator, _exact(cal, deriv), reach_mm, reach_q, robot.actuator.leg_length_assumed)
    if low.bound_nm > BOUND_LIMIT_NM:
        raise GenerationError(f"proven error bound {low.bound_nm} nm exceeds {BOUND_LIMIT_NM} nm")
    low = replace(low, geometry=next(f for f in unchecked if f.name == "parr_ik"))
    if rates is not None:
        low = replace(low, rates=rates(ctx, reach_q))
    return replace(low, track=lower_track(cal, low))


# ---------------------------------------------------------------- the actuators' reach

def _reach(robot: Robot, l0_q: int) -> tuple[tuple[float, float], tuple[int, int]]:
    """actuator.leg_length_mm in mm and in the length format, rounded inwards; it must hold the home pose."""
    lo, hi = robot.leg_window()   # a robot file without the key: an error naming it
    scale = 2**LENGTH_FRAC_BITS
    q = (_fitting(math.ceil(lo * scale), "PARR_LEG_LENGTH_MIN", robot.origin, "actuator.leg_length_mm[0]"),
         _fitting(math.floor(hi * scale), "PARR_LEG_LENGTH_MAX", robot.origin, "actuator.leg_length_mm[1]"))
    if not q[0] <= l0_q <= q[1]:
        raise robot.origin.error("actuator.leg_length_mm", f"[{lo:g}, {hi:g}] mm does not hold the home length")
    return (lo, hi), q


def reach_checks(piece: Piece, reach_q: tuple[int, int]) -> tuple[ReachCheck, ...]:
    """The reach tests a piece needs: each distinct output, on each side its proven int32 range crosses."""
    out = []
    for name in dict.fromkeys(piece.outputs):   # l1 = l2 on a symmetric piece: one test
        op = next(o for o in piece.ops if o.name == name)
        lo_q, hi_q = op.range_q
        if lo_q < reach_q[0] or hi_q > reach_q[1]:
            out.append(ReachCheck(name, lo_q < reach_q[0], hi_q > reach_q[1]))
    return tuple(out)


def with_reach(fn: FunctionIR, reach_q: tuple[int, int]) -> FunctionIR:
    """The function with each piece's reach tests: a length it would write outside the window is refused."""
    return replace(fn, pieces=tuple(replace(p, reach=reach_checks(p, reach_q)) for p in fn.pieces))


# ---------------------------------------------------------------- what the header and the float baselines need

def _fitting(value: int, what: str, origin: Origin, key: str) -> int:
    """A header constant computed from an input key: one that does not fit int32_t is an error naming that key."""
    try:
        return fits_int32(value, what)
    except GenerationError as exc:
        raise origin.error(key, str(exc)) from exc


def _domains(cal: Calibration) -> tuple[Domain, ...]:
    """Every motion's domain, rounded as the pieces test it (domain_q); one per motion (check_calibration)."""
    out = []
    for motions in AXIS_MOTIONS.values():
        for motion in motions:
            p = cal.get(motion, "l1")
            q = domain_q(p.domain_deg)
            lo_q, hi_q = (_fitting(q[k], api.domain_macro(motion, end), cal.origin, f"{cal.key(p)}.domain_deg[{k}]")
                          for k, end in enumerate(("MIN", "MAX")))
            out.append(Domain(motion, p.domain_deg[0], p.domain_deg[1], lo_q, hi_q, p.domain_assumed))
    return tuple(out)


def _actuator(robot: Robot) -> Actuator:
    act, lf = robot.actuator, LENGTH_FRAC_BITS
    length_format = f"mm * 2^{lf}, the length format"
    return Actuator(
        _fitting(act.pulses_per_step, "PARR_PULSES_PER_STEP", robot.origin, "actuator.pulses_per_step"),
        act.mm_per_step, act.stroke_mm,
        _fitting(round(act.mm_per_step * 2**lf), f"PARR_STEP_LENGTH ({act.mm_per_step:g} {length_format})",
                 robot.origin, "actuator.mm_per_step"),
        _fitting(round(act.stroke_mm * 2**lf), f"PARR_STROKE_LENGTH ({act.stroke_mm:g} {length_format})",
                 robot.origin, "actuator.stroke_mm"))


def _exact(cal: Calibration, deriv: Derivation) -> ExactKinematics:
    corrections = tuple(Correction(p.motion, p.branch, tuple(p.coefficients), p.domain_deg[0], p.domain_deg[1],
                                   p.equation)
                        for motions in AXIS_MOTIONS.values() for p in (cal.get(m, b) for m in motions for b in BRANCHES))
    half_d = [[nested(half_d_dtheta(e, ax)) for ax in AXES] for e in (deriv.even, deriv.odd)]
    return ExactKinematics(nested(deriv.even), nested(deriv.odd),
                           {axis: deriv.single_axis_l_sq(axis) for axis in AXIS_MOTIONS}, corrections,
                           tuple(half_d[0]), tuple(half_d[1]))
