"""Kernels lowered to IR ops: Horner polynomials, sin/cos of an angle in degrees, sqrt on a proven interval.

Each kernel picks the lowest polynomial degree whose approximation error meets its target, lowers the Horner
scheme op by op (formats from the builder's range analysis), then bounds the approximation error of the
*rounded* coefficients soundly (approx.approximation_error) and adds it to the output op's error.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mpmath
import numpy as np

from parr_codegen.errors import GenerationError
from parr_codegen.fixedpoint.approx import (
    FLOAT64_ALLOWANCE,
    approximation_error,
    fit_monomial,
    poly_value,
    second_derivative_bound,
)
from parr_codegen.fixedpoint.kernel_info import KernelInfo
from parr_codegen.fixedpoint.ir import Builder
from parr_codegen.fixedpoint.minimax import remez
from parr_codegen.fixedpoint.rules import SAFE_MAX, frac_for_range
from parr_codegen.fixedpoint.segments import SegmentTable

MAX_DEGREE = 16


def horner(b: Builder, v: str, coeffs: list[float], out_frac: int | None, prefix: str,
           comment: str, shift_free: bool = False, immediate_tol: float = 0.0) -> tuple[str, list[float]]:
    """Lower p(v) = sum coeffs[j] v^j; returns (output op, the coefficients as rounded).

    shift_free: the formats are chosen as a chain, h_j in Q(f_0 + j (32 - frac(v))), so every product is the
    SMULL high word with no shift before or after it (see shift_free_formats); otherwise each step takes the
    finest format its range allows and renormalises. immediate_tol (shift-free only): a coefficient whose
    integer is within this much of one the Cortex-M3 encodes in the ADD itself (a Thumb-2 modified
    immediate: 8 significant bits) takes that one, which saves a literal load; the caller bounds the
    approximation error with the coefficients as rounded, so this moves the bound, never its soundness.
    """
    n = len(coeffs) - 1
    if n < 1:
        raise ValueError("a kernel polynomial needs degree >= 1")
    if shift_free:
        fracs = shift_free_formats(coeffs, b[v].max_abs, b[v].frac, out_frac)
        if fracs is not None:
            return _horner_chain(b, v, coeffs, fracs, prefix, comment, immediate_tol)
    acc, rounded = _horner_head(b, v, coeffs, out_frac if n == 1 else None, prefix, comment,
                                reserve=abs(coeffs[n - 1]))
    for j in range(n - 2, -1, -1):
        fmt = out_frac if j == 0 else None
        prod = b.mul(v, acc, frac=fmt, reserve=abs(coeffs[j]), comment=f"v * h{j + 1}",
                     name=f"{prefix}_h{j}" if coeffs[j] == 0 else f"{prefix}_p{j}")
        if fmt is None:
            prod = renormalize(b, prod, abs(coeffs[j]), name=f"{prefix}_q{j}")
        acc = _add_coeff(b, prod, coeffs[j], rounded, j, f"{prefix}_h{j}", comment)
    return acc, rounded


def shift_free_formats(coeffs: list[float], v_max: float, v_frac: int, out_frac: int | None) -> list[int] | None:
    """Formats f_j of the Horner values h_j = c_j + v h_(j+1) with f_(j+1) = f_j + 32 - v_frac (no shifts).

    f_0 is the finest that keeps every h_j inside its format (|h_j| <= |c_j| + v_max |h_(j+1)|, with a margin
    for rounding); None when the chain cannot hold out_frac or gives a coefficient no bits.
    """
    n = len(coeffs) - 1
    step = 32 - v_frac
    mags = [0.0] * (n + 1)
    mags[n] = abs(coeffs[n])
    for j in range(n - 1, -1, -1):
        mags[j] = abs(coeffs[j]) + v_max * mags[j + 1]
    f0 = min(frac_for_range(m * (1 + 1e-6) + 2.0**-40) - j * step for j, m in enumerate(mags))
    if out_frac is not None:
        if out_frac > f0:
            return None
        f0 = out_frac
    fracs = [f0 + j * step for j in range(n + 1)]
    if any(abs(c) * 2.0**f < 2**20 for c, f in zip(coeffs, fracs) if c != 0) or fracs[-1] > 62:
        return None   # a coefficient with fewer than 20 significant bits: the chain wastes too much
    return fracs


def thumb2_immediate(q: int) -> int:
    """The nearest integer to q that ADD or SUB encodes as a Thumb-2 modified immediate (8 significant bits)."""
    mag = abs(q)
    p = max(0, mag.bit_length() - 8)
    near = ((mag + (1 << p >> 1)) >> p) << p if p else mag
    if near.bit_length() - max(0, near.bit_length() - 8) > 8 or near >= 2**31:
        near = mag
    return near if q >= 0 else -near


def _horner_chain(b: Builder, v: str, coeffs: list[float], fracs: list[int], prefix: str,
                  comment: str, immediate_tol: float = 0.0) -> tuple[str, list[float]]:
    n = len(coeffs) - 1
    if immediate_tol > 0:
        v_max = b[v].max_abs
        coeffs = list(coeffs)
        for j in range(n):   # the added coefficients (c_n is the constant of a product, never an immediate)
            q = int(round(coeffs[j] * 2.0 ** fracs[j]))
            near = thumb2_immediate(q)
            if near != q and abs(near - q) * 2.0 ** -fracs[j] * v_max**j <= immediate_tol / n:
                coeffs[j] = near * 2.0 ** -fracs[j]
    acc, rounded = _horner_head(b, v, coeffs, fracs[n - 1], prefix, comment)
    for j in range(n - 2, -1, -1):
        prod = b.mul(v, acc, frac=fracs[j], comment=f"v * h{j + 1}",
                     name=f"{prefix}_h{j}" if coeffs[j] == 0 else f"{prefix}_p{j}")
        acc = _add_coeff(b, prod, coeffs[j], rounded, j, f"{prefix}_h{j}", comment)
    return acc, rounded


def _horner_head(b: Builder, v: str, coeffs: list[float], frac: int | None, prefix: str, comment: str,
                 reserve: float = 0.0) -> tuple[str, list[float]]:
    """h_(n-1) = c_(n-1) + c_n v, the start of both Horner forms; records c_n as the product rounded it."""
    n = len(coeffs) - 1
    rounded = [0.0] * (n + 1)
    acc = b.mulc(v, coeffs[n], frac=frac, exact_const=True, reserve=reserve,
                 name=f"{prefix}_h{n - 1}" if coeffs[n - 1] == 0 else f"{prefix}_p{n - 1}",
                 comment=f"{comment}; Horner: c{n} * v")
    op = b[acc]
    rounded[n] = op.const * 2.0 ** -(op.frac + op.shift - b[v].frac)
    return _add_coeff(b, acc, coeffs[n - 1], rounded, n - 1, f"{prefix}_h{n - 1}", comment), rounded


def renormalize(b: Builder, prod: str, reserve: float = 0.0, name: str | None = None) -> str:
    """Shift a product left (exactly) so the sum that follows uses the whole int32 range.

    The next Horner product then rounds at a finer format; on the Cortex-M3 the shift folds into the add
    (ADD.W with a shifted operand), so it costs nothing.
    """
    p = b[prod]
    k = frac_for_range(p.max_abs + reserve) - p.frac
    return b.scale(prod, k, name=name, comment="renormalise (exact)") if k > 0 else prod


def _add_coeff(b: Builder, acc: str, c: float, rounded: list[float], j: int, name: str, comment: str) -> str:
    if c == 0:
        return acc
    out = b.addc(acc, c, exact_const=True, name=name, comment=f"h{j} = c{j} + v * h{j + 1}")
    rounded[j] = b[out].const * 2.0 ** -b[out].frac
    return out


def choose_degree(f: Callable[[np.ndarray], np.ndarray], f_mp: Callable[[mpmath.mpf], mpmath.mpf], lo: float,
                  hi: float, target: float, center: float, min_degree: int = 1,
                  weight: Callable[[np.ndarray], np.ndarray] | None = None) -> tuple[int, list[float]]:
    """Lowest degree whose (sampled) weighted error is below half the target (the rest is for rounding).

    f (numpy) samples the error; f_mp (mpmath) is what the coefficients are fitted to, deterministically.
    weight: fit the minimax polynomial of max |weight (f - p)| (Remez, fixedpoint.minimax) instead of the
    Chebyshev interpolant (center must be 0 then).
    """
    x = np.linspace(lo, hi, 4001)
    fx = f(x)
    w = np.ones_like(x) if weight is None else weight(x)
    for deg in range(min_degree, MAX_DEGREE + 1):
        coeffs = fit_monomial(f_mp, lo, hi, deg, center) if weight is None else remez(f_mp, lo, hi, deg, weight)
        if float(np.max(w * np.abs(poly_value(coeffs, x - center) - fx))) <= target / 2:
            return deg, coeffs
    raise GenerationError(f"no polynomial of degree <= {MAX_DEGREE} meets {target:g} on [{lo:g}, {hi:g}]")


def normalize(b: Builder, a: str, name: str, comment: str, exact_view: bool = False) -> tuple[str, int]:
    """An exact copy of a in units of 2**m with |value| <= 1, shifted left as far as int32 allows.

    Returns (op, m): the op's value is a / 2**m. Kernels evaluate their polynomial in this variable.
    exact_view: see Builder.scale (the kernel bounds its input's error by a Lipschitz constant instead).
    """
    x = b[a]
    m = max(0, math.ceil(math.log2(x.max_abs))) if x.max_abs > 0 else 0
    k = 0
    while 0 < x.max_abs and x.max_abs * 2.0 ** (x.frac + k + 1) <= SAFE_MAX:   # a zero range stays as it is
        k += 1
    if k == 0 and m == 0 and (not exact_view or x.err == 0):
        return a, 0
    return b.scale(a, k, unit_exp=m, name=name, comment=comment.replace("{unit}", str(2**m)),
                   exact_view=exact_view), m


def sin_cos_deg(b: Builder, angle: str, axis: str, target: float,
                cos_target: float | None = None, shift_free: bool = False,
                phase_deg: float = 0.0, minimax: bool = False) -> tuple[str, str, list[KernelInfo]]:
    """sin and cos of an angle given in degrees, as x*P(x^2) and Q(x^2) on the proven |x| <= X.

    target bounds the sin approximation, cos_target (default: the same) the cos one. phase_deg: compute
    sin and cos of (angle - phase) instead, the phase rounded to the normalised variable's LSB (the exact
    phase used is in the KernelInfo); skipped (phase 0) when the shifted variable would not fit.
    """
    cos_target = target if cos_target is None else cos_target
    x, m = normalize(b, angle, f"{axis}_x", f"x = {axis} / {{unit}} deg (exact)")
    phase = 0.0
    if phase_deg and b[x].max_abs + abs(phase_deg) * 2.0**-m < 1 - 2.0**-20:
        x, c = b.offset(x, phase_deg * 2.0**-m, name=f"{axis}_xp",
                        comment=f"x - {phase_deg:.6f} deg / {2**m}: the fused phase (exact)")
        phase = c * 2.0**m
    X = b[x].max_abs                      # |x| <= X <= 1, x = (angle - phase) / 2^m
    u = b.mul(x, x, name=f"{axis}_u", comment="u = x^2")
    U = X * X
    k = math.pi / 180 * 2.0**m            # sin(angle) = sin(k x)
    k_mp = mpmath.pi / 180 * mpmath.mpf(2) ** m

    def sin_over_x(uu: np.ndarray) -> np.ndarray:
        r = np.sqrt(np.maximum(uu, 1e-300))
        return np.where(uu > 0, np.sin(k * r) / r, k)

    def sin_over_x_mp(uu: mpmath.mpf) -> mpmath.mpf:
        return mpmath.sin(k_mp * mpmath.sqrt(uu)) / mpmath.sqrt(uu) if uu > 0 else k_mp

    if minimax:   # the weight's floor keeps the exchange regular at u = 0, where sin's error vanishes anyway
        _, ps = choose_degree(sin_over_x, sin_over_x_mp, 0.0, U, target, 0.0,
                              weight=lambda uu: np.sqrt(np.abs(uu)) + 1e-3 * X)
    else:
        _, ps = choose_degree(sin_over_x, sin_over_x_mp, 0.0, U, target / X, 0.0)
    _, pc = choose_degree(lambda uu: np.cos(k * np.sqrt(np.abs(uu))), lambda uu: mpmath.cos(k_mp * mpmath.sqrt(uu)),
                          0.0, U, cos_target, 0.0, weight=(lambda uu: np.ones_like(uu)) if minimax else None)
    ps_name, ps_q = horner(b, u, ps, None, f"{axis}_sp", f"sin({axis})/{axis} polynomial in u", shift_free,
                           target / (4 * X))
    s = b.mul(x, ps_name, name=f"s_{axis}", comment=f"sin({axis}) = x * P(u)")
    c, pc_q = horner(b, u, pc, None, f"c_{axis}", f"cos({axis}) polynomial in u", shift_free, cos_target / 4)
    infos = []
    for kind, out, q in (("sin", s, ps_q), ("cos", c, pc_q)):
        mono = [0.0] * (2 * len(q) + 1)
        for j, cj in enumerate(q):
            mono[2 * j + (1 if kind == "sin" else 0)] = cj
        mono = _trim(mono)
        trig = np.sin if kind == "sin" else np.cos

        def fn(t: np.ndarray, g: Callable[[np.ndarray], np.ndarray] = trig) -> np.ndarray:
            return g(k * t)

        def pn(t: np.ndarray, m: list[float] = mono) -> np.ndarray:
            return poly_value(m, t)

        bound = approximation_error(fn, pn, -X, X, k * k, second_derivative_bound(mono, X),
                                    resolution=(target if kind == "sin" else cos_target) / 64)
        b.widen_error(out, bound.total)
        what = f"{kind}({axis} - {phase:.6g} deg)" if phase else f"{kind}({axis} deg)"
        infos.append(KernelInfo(out, what, len(mono) - 1, bound.total, "", tuple(mono), (-X, X), k, phase,
                                variable=x))
    return s, c, infos


def _trim(coeffs: list[float]) -> list[float]:
    while len(coeffs) > 1 and coeffs[-1] == 0:
        coeffs = coeffs[:-1]
    return coeffs


def poly_kernel(b: Builder, v: str, f: Callable[[np.ndarray], np.ndarray],
                f_mp: Callable[[mpmath.mpf], mpmath.mpf], lo: float, hi: float, f2_bound: float,
                out_frac: int | None, target: float, prefix: str, label: str,
                lipschitz: float = 0.0, min_degree: int = 1) -> tuple[str, KernelInfo]:
    """f(v) on the proven [lo, hi] of v's true value, by one polynomial in v (Horner).

    v is first brought to full int32 range with |value| <= 1 (exact), so no Horner step wastes bits. The
    error of v is not pushed through the Horner ops (interval propagation would overstate it); instead
    |K^(v^) - f(v)| <= rounding(K^ at v^) + |K - f| on the widened domain + lipschitz * err(v),
    with lipschitz >= sup |f'| given by the caller.
    """
    e_v = b[v].err
    w, m = normalize(b, v, f"{prefix}_w", f"{v} / {{unit}}, full range (exact)", exact_view=True)
    unit = 2.0**m
    fw = (lambda t: f(t * unit)) if m else f
    fw_mp = (lambda t: f_mp(t * unit)) if m else f_mp
    lo, hi, f2_bound = (lo - e_v) / unit, (hi + e_v) / unit, f2_bound * unit * unit
    if hi <= lo:   # a piece of one input value: its output is a constant
        return _constant_kernel(b, w, float(fw_mp(mpmath.mpf(lo))), out_frac, prefix, label)
    _, coeffs = choose_degree(fw, fw_mp, lo, hi, target, 0.0, min_degree)
    out, q = horner(b, w, coeffs, out_frac, prefix, label)
    q = _trim(q)
    bound = approximation_error(fw, lambda t: poly_value(q, t), lo, hi, f2_bound,
                                second_derivative_bound(q, max(abs(lo), abs(hi))), resolution=target / 64)
    b.widen_error(out, bound.total, carry=v, lipschitz=lipschitz)
    return out, KernelInfo(out, label, len(q) - 1, bound.total, "mm", tuple(q), (lo, hi), unit, variable=w)


def _constant_kernel(b: Builder, w: str, value: float, out_frac: int | None, prefix: str,
                     label: str) -> tuple[str, KernelInfo]:
    """f at the only input a piece has: 0 * w + f, so the op still reads its argument."""
    zero = b.mulc(w, 1.0, frac=out_frac, exact_const=True, comment=f"{label}: one input, 0 here")
    out = b.addc(zero, value, name=f"{prefix}_h0", comment=f"{label}: the value at its one input")
    b.widen_error(out, FLOAT64_ALLOWANCE * (abs(value) + 1.0))
    return out, KernelInfo(out, label, 0, 0.0, "mm")


def raw_range(b: Builder, names: list[str]) -> tuple[int, int]:
    """The integers the ops may hold (the union of their proven ranges): a table's input interval."""
    f = b[names[0]].frac
    if any(b[n].frac != f for n in names):
        raise ValueError("a table's inputs must share one format")
    return (min(math.ceil(b[n].lo * 2.0**f) for n in names), max(math.floor(b[n].hi * 2.0**f) for n in names))


def table_kernel(b: Builder, x: str, table: SegmentTable, prefix: str, lipschitz: float,
                 unit: str = "mm") -> tuple[str, KernelInfo]:
    """f(x) by the table's segment polynomial: index and local variable from x's bits, Horner on the row.

    Coefficient k is in Q(out_frac + k), so each product v * h is the SMULL high word (shift 32) and lands in
    the next coefficient's format. Rounding is carried by the IR; the approximation error is the table's
    largest segment bound, and x's own error enters as lipschitz * err(x) (lipschitz >= sup |f'|).
    """
    idx, v = b.segment(x, table.base_q, table.shift, table.n_segments, prefix)
    cols = list(zip(*table.rows))

    def load(k: int) -> str:
        scale = 2.0 ** -(table.out_frac + k)
        return b.load(table.name, table.rows, idx, k, table.out_frac + k, min(cols[k]) * scale, max(cols[k]) * scale,
                      name=f"{prefix}_c{k}", comment=f"c{k} of the segment (Q{table.out_frac + k})")

    acc = load(table.degree)
    for k in range(table.degree - 1, -1, -1):
        p = b.mul(v, acc, frac=table.out_frac + k, name=f"{prefix}_p{k}", comment=f"v * h{k + 1}")
        acc = b.add(p, load(k), name=f"{prefix}_h{k}", comment=f"h{k} = c{k} + v * h{k + 1}")
    b.widen_error(acc, table.bound, carry=x, lipschitz=lipschitz)
    info = KernelInfo(acc, f"{table.label}: {table.n_segments} segments", table.degree, table.bound, unit,
                      variable=v)
    return acc, info


__all__ = ["horner", "table_kernel", "raw_range", "sin_cos_deg", "poly_kernel", "normalize", "renormalize"]
