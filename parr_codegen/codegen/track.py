"""Lowering of parr_ik_track: the calibrated command of each actuator from the pose, with its hysteresis state.

Per call and leg i (every quantity in mm from home, the length format Q20):

    y_i  = l_i - l0                       (the stroke the pose needs; l_i from parr_ik's kernels, by a call)
    yc_i = clamp(y_i, stroke range)       (outside the identified range the stroke-dependent part is held)
    v_i  = y_i + c_i(yc_i),  c_i = h_i^-1 - id   (one polynomial kernel, fitted here, with its proven error)
    z_ij = clamp(z_ij, v_i - r'_j, v_i + r'_j)   (the inverse PI operator's plays: exact integer clamps)
    u_i  = v_i + floor(((gain' - 1) v_i + sum_j w'_j z_ij) / 2^s)   (one 64-bit dot product, one floor)
    len[i] = l0 + u_i

Why the bound holds along ANY sequence of calls, not only per call: a play update is a clamp, and
clamp(z, v - r, v + r) is 1-Lipschitz in (z, v, r) in the max norm. So if every v the C sees is within e_v of
the exact one, its widths within e_r, and its initial states within e_0, then by induction every state stays
within max(e_0, e_v + e_r) of the exact model's, at every tick, whatever the history. The output bound is then
a per-call sum (TrackLeg.bound) that no sequence can grow.

With a paper-model calibration there is no state: single-axis poses get the paper's correction (the results of
parr_ik_dopl / parr_ik_inev), combined poses the uncalibrated parr_ik with PARR_OUTSIDE_CALIBRATION.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mpmath
import numpy as np

from parr_codegen.models.hysteresis import ActuatorHysteresis, h_bracket
from parr_codegen.errors import GenerationError, InputError
from parr_codegen.fixedpoint.approx import FLOAT64_ALLOWANCE, second_derivative_bound
from parr_codegen.fixedpoint.design import Lowered
from parr_codegen.fixedpoint.kernel_info import KernelInfo
from parr_codegen.fixedpoint.ir import Builder
from parr_codegen.fixedpoint.kernels import poly_kernel
from parr_codegen.fixedpoint.ops import Op
from parr_codegen.fixedpoint.rules import SAFE_MAX, frac_for_range, quantize
from parr_codegen.fixedpoint.track_design import SERVO, TrackDesign, TrackLeg, TrackPlay
from parr_codegen.inputs.calibration import BRANCHES, Calibration
from parr_codegen.inputs.plausible import Locate

H_INV_TARGET = 2e-5           # mm: approximation target of the h^-1 kernel
LENGTH_FRAC_BITS = 20         # the API's length format (lowering.LENGTH_FRAC_BITS; checked in lower_track)
STATE_WORDS = 16              # the state budget: 64 B of parr_track_t, each channel's previous v and every play
MAX_PLAYS = STATE_WORDS - 2   # the legs' plays in all without a servo model (with one: a word less, and its plays)
MAX_SHIFT = 32                # floor(acc / 2^s) with s <= 32 is the high word (or a 64-bit shift) on the M3
INT64_SAFE = 2**62            # the accumulator's proven magnitude stays below this


# ---------------------------------------------------------------- h^-1 as c(y) = h^-1(y) - y

@dataclass(frozen=True)
class _HInverse:
    """c(y) = h^-1(y) - y for an increasing polynomial h, in numpy (Newton) and mpmath (bracketed root)."""

    coeffs: tuple[float, ...]           # h, highest power first
    v_bracket: tuple[float, float]      # h is increasing here and its image covers every y asked for

    def __call__(self, y: np.ndarray) -> np.ndarray:
        c = np.asarray(self.coeffs, dtype=float)
        d = np.polyder(c)
        y = np.asarray(y, dtype=float)
        v = y.copy()
        for _ in range(60):
            v = v - (np.polyval(c, v) - y) / np.polyval(d, v)
        if np.any(np.abs(np.polyval(c, v) - y) > 1e-12 * (1 + np.abs(y))):
            raise GenerationError("h^-1: Newton did not converge (h not increasing on the stroke range?)")
        return v - y

    def mp(self, y: mpmath.mpf) -> mpmath.mpf:
        cs = [mpmath.mpf(x) for x in self.coeffs]
        y = mpmath.mpf(y)
        lo, hi = mpmath.mpf(self.v_bracket[0]), mpmath.mpf(self.v_bracket[1])
        for _ in range(200):   # bisection: deterministic, and exact to far below float64 at 40 digits
            mid = (lo + hi) / 2
            if mpmath.polyval(cs, mid) < y:
                lo = mid
            else:
                hi = mid
        return (lo + hi) / 2 - y


def _h_derivative_bounds(act: ActuatorHysteresis, v_lo: float, v_hi: float) -> tuple[float, float, float]:
    """(min h', max h', sup |h''|) on [v_lo, v_hi]: a fine grid widened by a Lipschitz margin of h'."""
    low_to_high = list(reversed([float(x) for x in act.output_poly]))
    h2 = second_derivative_bound(low_to_high, max(abs(v_lo), abs(v_hi)))
    grid = np.linspace(v_lo, v_hi, 20001)
    d = np.polyval(np.polyder(np.asarray(act.output_poly, dtype=float)), grid)
    margin = h2 * (grid[1] - grid[0]) / 2
    return float(d.min()) - margin, float(d.max()) + margin, h2


def _lower_h_inverse(act: ActuatorHysteresis, branch: str, y_lo_q: int, y_hi_q: int, e_y: float, error: Locate,
                     frac: int = LENGTH_FRAC_BITS, unit: str = "mm"
                     ) -> tuple[tuple[Op, ...], str, str, tuple[KernelInfo, ...], float]:
    """The kernel c(yc) in Q(frac) on the identified output range: its ops, input, output, and sup |c'|."""
    if tuple(float(x) for x in act.output_poly) == (1.0, 0.0):
        return (), "", "", (), 0.0
    lsb = 2.0**-frac
    y_lo, y_hi = y_lo_q * lsb, y_hi_q * lsb
    # v = h^-1(y) lies within a few mm of y for any sensible h; bracket generously and check monotonicity there
    v_lo, v_hi = h_bracket(y_lo, y_hi)
    h = np.poly1d(np.asarray(act.output_poly, dtype=float))
    if not (h(v_lo) < y_lo - e_y and h(v_hi) > y_hi + e_y):
        raise error("output_poly", f"{branch}: h does not cover the identified range [{y_lo:g}, {y_hi:g}] {unit}")
    d_min, d_max, h2 = _h_derivative_bounds(act, v_lo, v_hi)
    if d_min <= 0:
        raise error("output_poly", f"{branch}: the model's output term h is not increasing on "
                              f"[{v_lo:g}, {v_hi:g}] {unit} (min h' = {d_min:g}); it cannot be inverted")
    fn = _HInverse(tuple(float(x) for x in act.output_poly), (v_lo, v_hi))
    b = Builder(prefix=f"{branch}_h")
    yc = b.input("yc", frac, y_lo, y_hi,
                 comment=f"{branch}: needed output held to the identified range, {unit}")
    b.widen_error(yc, e_y)
    lipschitz = max(abs(1 / d_min - 1), abs(1 / d_max - 1))
    f2 = h2 / d_min**3                                  # |(h^-1)''| = |h''| / h'^3
    out, info = poly_kernel(b, yc, fn, fn.mp, y_lo, y_hi, f2, frac, H_INV_TARGET,
                            prefix=f"{branch}_c", label=f"{branch}: c = h^-1(y) - y on {y_lo:g}..{y_hi:g} {unit}",
                            lipschitz=lipschitz)
    return tuple(b.live_ops([out])), yc, out, (info,), lipschitz


# ---------------------------------------------------------------- one leg

def _constant_shift(values: list[float]) -> int:
    """The common Q-format of the dot product's constants: the finest that holds all of them, at most MAX_SHIFT."""
    biggest = max((abs(v) for v in values), default=0.0)
    return min(MAX_SHIFT, frac_for_range(biggest)) if biggest > 0 else MAX_SHIFT


@dataclass(frozen=True)
class Channel:
    """What differs between a leg's channel and the servo's: the format, the inputs the C may see, their error,
    and the offset added to the command (len = PARR_L0 + u for a leg; the servo's command is u itself)."""

    branch: str
    frac: int
    y_all: tuple[float, float]      # every y the C can see (a leg: parr_ik's claimed range less l0; the servo: the MAW)
    e_y: float                      # |y - exact y|
    offset_q: int                   # PARR_L0, or 0
    offset_error: float             # |offset_q - exact offset|
    unit: str
    range_key: str                  # the table's key of the identified range (errors)


def leg_channel(act: ActuatorHysteresis, low: Lowered, e_l: float) -> Channel:
    """A leg: y = l - l0 in Q20, from parr_ik's lengths (their proven bound e_l) and l0 rounded."""
    lsb = 2.0**-LENGTH_FRAC_BITS
    l_lo_q, l_hi_q = ik_output_range_q(low, BRANCHES.index(act.leg))
    y_all = ((l_lo_q - low.l0_q) * lsb, (l_hi_q - low.l0_q) * lsb)
    return Channel(act.leg, LENGTH_FRAC_BITS, y_all, e_l + low.l0_error, low.l0_q, low.l0_error, "mm",
                   "extending_range_mm")


def servo_channel(low: Lowered) -> Channel:
    """The AD/AB servo: y = gamma itself, exact, in the angle format, over the MAW of gamma (the only gammas that
    reach it: parr_ik_track refuses the others first)."""
    lo_q, hi_q = low.limits_q["gamma"]
    lsb = 2.0**-low.angle_frac
    return Channel(SERVO, low.angle_frac, (lo_q * lsb, hi_q * lsb), 0.0, 0, 0.0, "deg", "increasing_range_deg")


def lower_leg(act: ActuatorHysteresis, low: Lowered, e_l: float, error: Locate) -> TrackLeg:
    """One leg's design (lower_channel on leg_channel)."""
    return lower_channel(act, leg_channel(act, low, e_l), error)


def lower_channel(act: ActuatorHysteresis, ch: Channel, error: Locate) -> TrackLeg:
    """One channel's design; error(key, message) locates a failure at a key of the model's table (its values are
    what cannot be lowered). Every quantity in the channel's unit (mm for a leg, deg for the servo)."""
    branch = act.leg
    lf = ch.frac
    lsb = 2.0**-lf
    unit = ch.unit
    e_y = ch.e_y
    y_lo, y_hi = act.stroke_range_mm
    y_lo_q, y_hi_q = math.ceil(y_lo * 2**lf), math.floor(y_hi * 2**lf)
    if y_lo_q >= y_hi_q:
        raise error(ch.range_key, f"{branch}: empty identified range [{y_lo:g}, {y_hi:g}] {unit}")
    y_all = ch.y_all
    poly = tuple(float(x) for x in act.output_poly)
    c_const_q = 0
    if len(poly) == 2 and poly[0] == 1.0:
        # h(v) = v + c0: c = h^-1(y) - y = -c0 whatever y, so no kernel: one rounded constant, exact to half an LSB
        ops, yc, c_out, kernels = (), "", "", ()
        c_const_q = quantize(-poly[1], lf)
        c_err = abs(c_const_q * lsb + poly[1]) + FLOAT64_ALLOWANCE * (1 + abs(poly[1]))
        v_range, e_v = (y_all[0] + c_const_q * lsb, y_all[1] + c_const_q * lsb), e_y + c_err
    else:
        ops, yc, c_out, kernels, c_lipschitz = _lower_h_inverse(act, branch, y_lo_q, y_hi_q, e_y, error, lf, unit)
        if c_out:
            c = next(op for op in ops if op.name == c_out)
            # + the clamp at the range rounded inwards (by < 1 LSB) instead of the exact edge
            # the sum carries a float64 allowance: the evidence run re-adds the same parts in another order
            v_range = (y_all[0] + c.lo, y_all[1] + c.hi)
            e_v = (e_y + c.err + c_lipschitz * lsb) * (1 + FLOAT64_ALLOWANCE)
        else:
            v_range, e_v = y_all, e_y
    inv = act.operator.inverse()
    keep = [j for j, w in enumerate(inv.weights) if w != 0.0]     # a zero weight is a play that changes nothing
    # the plays start from v_home_q -/+ width_q exactly, so that every state satisfies
    # v_prev - width_q <= z <= v_prev + width_q: then a play can only move up when v rises and down when it falls,
    # and the C updates each play with one comparison in the direction of travel (the same integers as the clamp).
    # The C keeps d = z - v_prev, so that invariant is the box -width_q <= d <= width_q, one per play (what
    # Frama-C Eva checks is preserved by a call from any state in it, and parr_track_init starts in it)
    v_home_q = quantize(inv.home_input, lf)
    sign = -1 if inv.home_from == "below" else 1
    c0 = inv.gain - 1.0
    shift = _constant_shift([c0] + [inv.weights[j] for j in keep])
    gain_q = quantize(c0, shift)
    # the dot product: |sum| <= sum |C_q| max|x_q|; and the error of u
    x_max = max(abs(v_range[0]), abs(v_range[1]))
    acc_max = abs(gain_q) * x_max * 2**lf
    e_u = lsb + e_v + abs(c0) * e_v + abs(gain_q * 2.0**-shift - c0) * x_max + FLOAT64_ALLOWANCE * x_max
    # u - v = (C0 + sum w'_j) v + sum w'_j (z_j - v) with |z_j - v| <= r'_j after the update: the terms cancel
    # (right after a reversal gain' may be 15 and w' -14), so the range of u follows from this form, not term by term
    slope_q = gain_q
    spread = 0.0
    plays = []
    d_max = 0                                   # sum |w_q| r_q: the plays' part of the dot product as the C forms it
    for j in keep:
        r, w, z0 = inv.widths[j], inv.weights[j], inv.home_states()[j]
        r_q, w_q = quantize(r, lf), quantize(w, shift)
        if r_q < 0:
            raise error(f"play_widths_{unit}[{j}]", f"{branch}: inverse play width {r:g} {unit} is negative")
        z0_q = v_home_q + sign * r_q
        rq = r_q * lsb
        z_range = (min(v_range[0] - rq, z0_q * lsb), max(v_range[1] + rq, z0_q * lsb))
        d_max += abs(w_q) * r_q
        e_z = max(abs(z0_q * lsb - z0), e_v + abs(rq - r)) + FLOAT64_ALLOWANCE * (1 + abs(z0))
        z_max = max(abs(z_range[0]), abs(z_range[1]))
        acc_max += abs(w_q) * z_max * 2**lf
        e_u += abs(w) * e_z + abs(w_q * 2.0**-shift - w) * z_max
        slope_q += w_q
        spread += abs(w_q * 2.0**-shift) * rq
        plays.append(TrackPlay(r_q, w_q, sign * r_q, r, w, z0, (-rq, rq), z_range, e_z))
    # the C forms slope_q v + sum w_q d (the same value as gain_q v + sum w_q z); both forms' bounds must hold
    if acc_max >= INT64_SAFE or abs(slope_q) * x_max * 2**lf + d_max >= INT64_SAFE:
        raise error("play_weights", f"{branch}: the play dot product may overflow 64 bits")
    lo, hi = _product_range(slope_q * 2.0**-shift, v_range)
    u_range = (v_range[0] + lo - spread - lsb, v_range[1] + hi + spread)
    l0 = ch.offset_q * lsb
    r_max = max((p.width_q * lsb for p in plays), default=0.0)
    # every int32 the C forms: v -/+ r', offset + v, u, offset + u (offset: PARR_L0 for a leg, 0 for the servo)
    sums = (x_max + r_max, max(abs(l0 + v_range[0]), abs(l0 + v_range[1])),
            max(abs(u_range[0]), abs(u_range[1])), max(abs(l0 + u_range[0]), abs(l0 + u_range[1])))
    if max(sums) * 2**lf > SAFE_MAX:
        raise error("", f"{branch}: the command range {u_range} {unit} (or v -/+ r') does not fit the "
                        f"Q{lf} format")
    bound = e_u + ch.offset_error
    return TrackLeg(branch, y_lo_q, y_hi_q, (y_lo, y_hi), ops, yc, c_out, kernels, gain_q, slope_q, inv.gain, shift,
                    v_home_q, tuple(plays), v_range, e_v, u_range, bound, lf, ch.offset_q, ch.offset_error, unit,
                    c_const_q)


def ik_output_range_q(low: Lowered, index: int) -> tuple[int, int]:
    """The int32 range of parr_ik's len[index] over the MAW: the claimed range of its output op in every piece
    (the header's contract states it, Eva proves it)."""
    fn = low.function("parr_ik")
    ops = [next(op for op in p.ops if op.name == p.outputs[index]) for p in fn.pieces]
    return min(op.range_q[0] for op in ops), max(op.range_q[1] for op in ops)


def _product_range(c: float, x: tuple[float, float]) -> tuple[float, float]:
    p = (c * x[0], c * x[1])
    return min(p), max(p)


# ---------------------------------------------------------------- all of it

def _lower_located(cal: Calibration, act: ActuatorHysteresis, ch: Channel) -> TrackLeg:
    """lower_channel with every failure located at the model's table in the calibration file: a constant that does
    not fit its format comes from the calibration's values, so the error names the file, the line and the key."""
    def error(name: str, message: str) -> InputError:
        return cal.actuator_error(act, name, message)

    try:
        return lower_channel(act, ch, error)
    except (GenerationError, OverflowError, ValueError, ZeroDivisionError) as exc:
        what = "servo" if act.leg == SERVO else "actuator"
        raise error("", f"{act.leg}: cannot lower the {what} model to fixed point: {exc}") from exc


def lower_track(cal: Calibration, low: Lowered) -> TrackDesign:
    """parr_ik_track's design for this calibration (paper model: no state, the single-axis functions' bounds)."""
    if low.length_frac != LENGTH_FRAC_BITS:
        raise GenerationError(f"parr_ik_track is written for Q{LENGTH_FRAC_BITS} lengths, not Q{low.length_frac}")
    ik_bound = low.function("parr_ik").bound
    if not cal.actuators:
        bound = max(low.function(n).bound for n in ("parr_ik", "parr_ik_dopl", "parr_ik_inev"))
        return TrackDesign("paper", (), bound)
    for a in cal.actuators:
        if a.take_up_smoothing_mm > 0:
            raise cal.actuator_error(a, "take_up_smoothing_mm",
                                     f"{a.take_up_smoothing_mm:g} mm of take-up smoothing is not supported by "
                                     "parr_ik_track, which inverts the actuator model exactly (the command steps "
                                     "across the slack at a reversal): set it to 0 or leave it out")
    by_leg = {a.leg: a for a in cal.actuators}
    if sorted(by_leg) != sorted(BRANCHES) or len(cal.actuators) != len(BRANCHES):
        raise cal.origin.error("actuator", f"the actuator model needs exactly one actuator per leg "
                                           f"({', '.join(BRANCHES)}), got {[a.leg for a in cal.actuators]}")
    legs = tuple(_lower_located(cal, by_leg[b], leg_channel(by_leg[b], low, ik_bound)) for b in BRANCHES)
    servo = _lower_located(cal, cal.servo, servo_channel(low)) if cal.servo is not None else None
    design = TrackDesign("actuator", legs, max(leg.bound for leg in legs), servo)
    if design.state_words > STATE_WORDS:
        n, room = design.n_plays, STATE_WORDS - len(design.channels)
        raise cal.origin.error("servo" if servo is not None else "actuator",
                               f"the models have {n} plays with a non-zero weight "
                               f"({' + '.join(f'{ch.branch} {len(ch.plays)}' for ch in design.channels)}); "
                               f"parr_ik_track's {4 * STATE_WORDS}-byte state holds {room} beside the channels' "
                               "previous inputs (each play costs about 9 Cortex-M3 instructions per call)")
    return design
