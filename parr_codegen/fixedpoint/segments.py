"""Segment tables: a kernel as short polynomials on equal segments of its proven input interval.

The raw int32 input x (Q`in_frac`) is split by its bits. Segment j is centred on c_j = base + j 2^shift +
2^(shift-1), and base is chosen so that every centre is a multiple of 2^shift: the segment is then
(uint32)(x - base) >> shift, and the local variable v = (x - c_j) / 2^(shift-1) in [-1, 1) is simply the
int32 x << (32 - shift) (modulo 2^32, c_j << (32 - shift) vanishes), an exact Q31 value in one shift. Segment j holds coefficients c_0..c_d of
p_j(v) = sum c_k v^k, coefficient k in Q(out_frac + k): each Horner product v * h is then the high word of
SMULL with no further shift. The table lives in flash (`static const`), one row per segment.

Every segment is fitted on its own (Chebyshev nodes in v, in mpmath so the constants are the same on every
machine), its coefficients rounded to their formats with the constant term re-centred on the rounded
polynomial's error, and its approximation error bounded on its own input interval (sampling plus the
h^2/8 remainder, approx.approximation_error). The kernel's bound is the largest segment bound.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import mpmath
import numpy as np

from parr_codegen.errors import GenerationError
from parr_codegen.fixedpoint.approx import approximation_error, fit_monomial, poly_value, second_derivative_bound
from parr_codegen.fixedpoint.rules import INT32_MAX, INT32_MIN

#: flash a single table may take (bytes); the generator prefers fewer segments to more
MAX_TABLE_BYTES = 1024


@dataclass(frozen=True)
class SegmentTable:
    """A fitted, rounded table, with everything the C, the model and the proofs need."""

    name: str                              # C identifier of the table
    label: str                             # what it approximates, for comments
    in_frac: int                           # Q-format of the raw input x
    base_q: int                            # raw x at which segment 0 starts
    shift: int                             # a segment spans 2^shift raw input values
    out_frac: int                          # Q-format of the result (coefficient k is in Q(out_frac + k))
    rows: tuple[tuple[int, ...], ...]      # per segment: integer coefficients c_0..c_d
    errors: tuple[float, ...]              # per segment: bound on |f - p_j| over the segment's inputs
    last_q: int                            # the largest raw x the table serves
    params: tuple[tuple[str, float], ...] = ()   # of the function approximated (for independent checks)
    unit: str = ""                         # of f and of the errors ("mm"; "" for a dimensionless f)

    @property
    def degree(self) -> int:
        return len(self.rows[0]) - 1

    @property
    def n_segments(self) -> int:
        return len(self.rows)

    @property
    def nbytes(self) -> int:
        return 4 * self.n_segments * (self.degree + 1)

    @property
    def bound(self) -> float:
        return max(self.errors)

    def coefficient_fracs(self) -> tuple[int, ...]:
        return tuple(self.out_frac + k for k in range(self.degree + 1))

    def segment_inputs(self, j: int) -> tuple[int, int]:
        """The raw inputs [lo, hi] of segment j (the last one ends at last_q)."""
        lo = self.base_q + (j << self.shift)
        return lo, min(lo + (1 << self.shift) - 1, self.last_q)

    def coefficients(self, j: int) -> list[float]:
        """Segment j's polynomial in v, as the reals its rounded integers stand for."""
        return [c * 2.0 ** -(self.out_frac + k) for k, c in enumerate(self.rows[j])]

    def v_of(self, x_q: int) -> float:
        """The local variable v of raw input x: (x - centre of its segment) / 2^(shift-1)."""
        d = (x_q - self.base_q) & ((1 << self.shift) - 1)
        return d / 2.0 ** (self.shift - 1) - 1.0

    def centred(self) -> bool:
        """Every segment centre is a multiple of 2^shift (what lets v be x << (32 - shift))."""
        return (self.base_q + (1 << (self.shift - 1))) % (1 << self.shift) == 0


def segment_local_range(table: SegmentTable, j: int) -> tuple[float, float]:
    lo, hi = table.segment_inputs(j)
    return table.v_of(lo), table.v_of(hi)


def _fit_rounded(g_mp: Callable[[mpmath.mpf], mpmath.mpf], g: Callable[[np.ndarray], np.ndarray],
                 degree: int, fracs: tuple[int, ...]) -> tuple[int, ...]:
    """Chebyshev fit of g on v in [-1, 1], rounded to the coefficient formats, c_0 re-centred.

    Rounding c_1..c_d moves the error curve; re-centring c_0 on the rounded polynomial's error spends the
    last coefficient's bits on the worst case instead of on its own rounding.
    """
    real = fit_monomial(g_mp, -1.0, 1.0, degree)
    q = [int(round(c * 2.0**f)) for c, f in zip(real, fracs)]
    v = np.linspace(-1.0, 1.0, 513)
    p = poly_value([c * 2.0**-f for c, f in zip(q, fracs)], v)
    e = g(v) - p
    q[0] += int(round((float(e.max()) + float(e.min())) / 2 * 2.0 ** fracs[0]))
    for c in q:
        if not INT32_MIN <= c <= INT32_MAX:
            raise GenerationError(f"segment coefficient {c} does not fit an int32")
    return tuple(q)


def fit_table(name: str, label: str, f: Callable[[np.ndarray], np.ndarray],
              f_mp: Callable[[mpmath.mpf], mpmath.mpf], f2_bound: Callable[[float, float], float],
              lo_q: int, hi_q: int, in_frac: int, out_frac: int, degree: int, target: float,
              max_bytes: int = MAX_TABLE_BYTES, params: tuple[tuple[str, float], ...] = (),
              unit: str = "") -> SegmentTable:
    """The fewest equal segments (a power of two wide) whose rounded polynomials all meet `target`.

    f, f_mp: the function of the real input x = x_q / 2^in_frac (numpy and mpmath); f2_bound(a, b) >= sup |f''|
    on [a, b]. lo_q..hi_q: the proven raw input interval (the fixed-point value, errors included).
    """
    if hi_q < lo_q:
        raise ValueError("empty input interval")
    shift = max(1, (hi_q - lo_q).bit_length())
    fracs = tuple(out_frac + k for k in range(degree + 1))
    while shift >= 1:
        half = 1 << (shift - 1)
        base = ((lo_q + half) >> shift << shift) - half    # the last start <= lo_q whose centre is aligned
        n = ((hi_q - base) >> shift) + 1
        if 4 * n * (degree + 1) > max_bytes:
            break
        table = _try(name, label, f, f_mp, f2_bound, base, hi_q, in_frac, out_frac, shift, n, fracs, target)
        if table is not None:
            return replace(table, params=params, unit=unit)
        shift -= 1
    raise GenerationError(f"{label}: no table of degree {degree} within {max_bytes} B meets {target:g}")


def _try(name, label, f, f_mp, f2_bound, lo_q, hi_q, in_frac, out_frac, shift, n, fracs, target):
    rows, errors = [], []
    half_q = 2 ** (shift - 1)
    unit = 2.0**-in_frac
    for j in range(n):
        seg_lo = lo_q + (j << shift)
        mid_q = seg_lo + half_q               # v = 0; x = (mid_q + half_q v) / 2^in_frac
        half = half_q * unit
        mid = mid_q * unit

        def g(v: np.ndarray, mid: float = mid, half: float = half) -> np.ndarray:
            return f(mid + half * v)

        mid_mp, half_mp = mpmath.mpf(mid_q) * mpmath.mpf(2) ** -in_frac, mpmath.mpf(half_q) * mpmath.mpf(2) ** -in_frac

        def g_mp(v: mpmath.mpf, mid_mp: mpmath.mpf = mid_mp, half_mp: mpmath.mpf = half_mp) -> mpmath.mpf:
            return f_mp(mid_mp + half_mp * v)

        row = _fit_rounded(g_mp, g, len(fracs) - 1, fracs)
        coeffs = [c * 2.0**-fr for c, fr in zip(row, fracs)]
        v_lo = -1.0
        v_hi = (min(seg_lo + 2 * half_q - 1, hi_q) - mid_q) / half_q
        f2 = f2_bound(mid + half * v_lo, mid + half * v_hi) * half * half
        bound = approximation_error(g, lambda v, c=coeffs: poly_value(c, v), v_lo, max(v_hi, v_lo + 1e-12), f2,
                                    second_derivative_bound(coeffs, 1.0), resolution=target / 64).total
        if bound > target:
            return None
        rows.append(row)
        errors.append(bound)
    return SegmentTable(name, label, in_frac, lo_q, shift, out_frac, tuple(rows), tuple(errors), hi_q)


def evaluate(table: SegmentTable, x_q: np.ndarray) -> np.ndarray:
    """Bit-exact integer evaluation (floor products), as the C does it: the model and the tests use this."""
    x = np.asarray(x_q, dtype=np.int64)
    idx = ((x - table.base_q) & 0xFFFFFFFF) >> table.shift
    v = ((x & 0xFFFFFFFF) << (32 - table.shift)) & 0xFFFFFFFF
    v = v - (1 << 32) * (v >= (1 << 31))
    rows = np.asarray(table.rows, dtype=np.int64)[idx]
    acc = rows[:, table.degree]
    for k in range(table.degree - 1, -1, -1):
        acc = ((v * acc) >> 32) + rows[:, k]
    return acc


def horner_fits(table: SegmentTable) -> bool:
    """Whether every step of the Horner chain kernels.table_kernel builds on the table fits its int32 format: h_k =
    c_k + v h_(k+1) in Q(out_frac + k), each coefficient over its column's extremes (what the IR's load claims) and
    |v| <= 1. A table whose segments reach past the proven input interval may need a coarser output format."""
    cols = list(zip(*table.rows))
    lo = hi = 0.0
    for k in range(table.degree, -1, -1):
        scale = 2.0 ** -(table.out_frac + k)
        m = max(abs(lo), abs(hi))   # v h_(k+1) in [-m, m], floored
        lo, hi = min(cols[k]) * scale - m - scale, max(cols[k]) * scale + m
        if max(-lo, hi) * 2.0 ** (table.out_frac + k) > 2**31 - 1:
            return False
    return True


def lsb_error(table: SegmentTable) -> float:
    """Rounding of the Horner chain: one floor per product at Q(out_frac + k), each carried through |v| <= 1."""
    return sum(2.0 ** -(table.out_frac + k) for k in range(table.degree))


__all__ = ["SegmentTable", "fit_table", "evaluate", "horner_fits", "lsb_error", "segment_local_range",
           "MAX_TABLE_BYTES"]
