"""Plausibility of an actuator model against the robot's limits: what check_calibration applies to every [[actuator]].

Why: a calibration with a unit slip (play widths typed in micrometres, a weight of 1e12) is valid TOML with finite,
sorted, positive numbers, and the generator would either turn it into commands metres away from the needed
stroke or fail deep inside the fixed-point lowering with a message that names no input. These rules refuse it in
the one loader, naming the file, the line and the key, with the limits of the robot file ([actuator]
max_correction_mm and operator_slope).

Every bound here is proven, not sampled: polynomials are enclosed by interval arithmetic in float64 with each
operation rounded outwards (enclose), on pieces of the interval.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from parr_codegen.models.hysteresis import ActuatorHysteresis, HysteresisError, h_bracket
from parr_codegen.errors import InputError
from parr_codegen.inputs.robot import Robot
from parr_codegen.inputs.tomlio import user_key

#: (key below the actuator's table, message) -> the located error; key "" is the table itself
Locate = Callable[[str, str], InputError]
Interval = tuple[float, float]

#: pieces an interval is cut into for an enclosure (their width sets how much the enclosure overestimates)
PIECES = 1024
#: halvings of an unproven piece before h' > 0 counts as not provable (a zero of h' that only touches 0)
MAX_HALVINGS = 30
#: relative slack on every float parameter (1/slope, the inverse's weights and widths): their rounding, generously
PARAMETER_SLACK = 1e-12


# ---------------------------------------------------------------- sound polynomial enclosures

def _down(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x, -np.inf)


def _up(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x, np.inf)


def interval_coefficients(coeffs: Sequence[float], slack: float = 0.0) -> list[Interval]:
    """Each coefficient as an interval, widened by `slack` relative (0: the exact float)."""
    return [(float(_down(np.float64(c - slack * abs(c)))) if slack else float(c),
             float(_up(np.float64(c + slack * abs(c)))) if slack else float(c)) for c in coeffs]


def enclose(coeffs: Sequence[Interval], lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of sum_k c_k v^(n-k) (highest power first) over every v in [lo, hi] and c_k in its interval.

    Horner in interval arithmetic; round-to-nearest errs by at most half an ulp, so moving each result one ulp
    outwards keeps the true range inside. An overflow becomes an infinite (never a NaN) bound.
    """
    a_lo = np.full(np.shape(lo), coeffs[0][0])
    a_hi = np.full(np.shape(lo), coeffs[0][1])
    with np.errstate(all="ignore"):
        for c_lo, c_hi in coeffs[1:]:
            p = np.stack([a_lo * lo, a_lo * hi, a_hi * lo, a_hi * hi])
            a_lo = _down(_down(_nan_as(p, -np.inf).min(axis=0)) + c_lo)
            a_hi = _up(_up(_nan_as(p, np.inf).max(axis=0)) + c_hi)
        return _nan_as(a_lo, -np.inf), _nan_as(a_hi, np.inf)


def _nan_as(x: np.ndarray, fill: float) -> np.ndarray:
    """inf * 0 or inf - inf (after an overflow) as the unbounded side, keeping every infinity as it is."""
    return np.where(np.isnan(x), fill, x)


def _pieces(lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    edges = np.linspace(lo, hi, PIECES + 1)      # exact at both ends; neighbours share an edge, so nothing is missed
    return edges[:-1], edges[1:]


def abs_bound(coeffs: Sequence[Interval], lo: float, hi: float) -> float:
    """A proven upper bound of |p(v)| over [lo, hi]."""
    p_lo, p_hi = enclose(coeffs, *_pieces(lo, hi))
    return float(max(p_hi.max(), -p_lo.min()))


def first_not_positive(coeffs: Sequence[Interval], lo: float, hi: float) -> float | None:
    """None when p > 0 is proven on all of [lo, hi]; else a v where it is not: p(v) <= 0 proven there, or the
    leftmost piece still unproven after MAX_HALVINGS (p touches 0, or its enclosure cannot tell)."""
    a, b = _pieces(lo, hi)
    for _ in range(MAX_HALVINGS):
        low, _ = enclose(coeffs, a, b)
        unproven = low <= 0
        if not unproven.any():
            return None
        a, b = a[unproven], b[unproven]
        if len(a) > PIECES:                     # bounded work: that many open pieces is no isolated touch of 0
            return float(a.min())
        mid = 0.5 * (a + b)
        _, at_mid = enclose(coeffs, mid, mid)
        if (at_mid <= 0).any():
            return float(mid[at_mid <= 0].min())
        a, b = np.concatenate([a, mid]), np.concatenate([mid, b])
    return float(a.min())


# ---------------------------------------------------------------- the rules

@dataclass(frozen=True)
class CorrectionBound:
    """max |u - y| over the identified stroke range and every reachable state, and its two parts (mm)."""

    total: float
    stroke_part: float      # max |S' v - h(v)|: h and the overall slope
    plays_part: float       # sum |w'_j| r'_j: the slack of the inverse's plays


def correction_bound(act: ActuatorHysteresis) -> CorrectionBound:
    """A proven bound of |command - needed stroke| of the exact inverse model, for every y in the identified
    stroke range and every state the plays can reach. Needs h increasing on h_bracket (checked before).

    Derivation. The command for a needed stroke y is u = gain' v + sum_j w'_j z_j with v = h^-1(y) (module
    docstring of models/hysteresis.py), and after each update every play satisfies |z_j - v| <= r'_j, from
    whatever history (it is a clamp to [v - r'_j, v + r'_j]; the home states lie on its edge). Writing
    z_j = v + (z_j - v) and S' = gain' + sum_j w'_j,

        u - y = S' v - h(v) + sum_j w'_j (z_j - v),   so   |u - y| <= max_v |S' v - h(v)| + sum_j |w'_j| r'_j,

    with v over h^-1([y_lo, y_hi]). The two terms are kept together in S' v - h(v) (gain' may be 15 and the
    w' near -14: term by term the bound would be useless). S' telescopes to 1 / (gain + sum_j weights[j]), the
    reciprocal of the forward slope, and S' v - h(v) is a polynomial in v: it is enclosed by interval arithmetic
    on [v_a, v_b] with h(v_a) < y_lo and h(v_b) > y_hi proven (a superset of h^-1's range, h being increasing),
    every float parameter widened by PARAMETER_SLACK.
    """
    op = act.operator
    slope = op.gain + sum(op.weights)
    inv = op.inverse()
    plays = sum(abs(w) * r for w, r in zip(inv.weights, inv.widths)) * (1 + PARAMETER_SLACK)
    g = interval_coefficients([-c for c in act.output_poly])
    s_lo, s_hi = interval_coefficients([1.0 / slope], PARAMETER_SLACK)[0]
    g[-2] = (float(_down(np.float64(g[-2][0] + s_lo))), float(_up(np.float64(g[-2][1] + s_hi))))
    stroke_part = abs_bound(g, *_v_range(act))
    return CorrectionBound(stroke_part + plays, stroke_part, plays)


def _v_range(act: ActuatorHysteresis) -> Interval:
    """[v_a, v_b] inside h_bracket with h(v_a) < y_lo and h(v_b) > y_hi proven: it holds h^-1(stroke range)."""
    y_lo, y_hi = act.stroke_range_mm
    b_lo, b_hi = h_bracket(y_lo, y_hi)
    h = interval_coefficients(act.output_poly)
    try:
        v_lo, v_hi = (float(v) for v in act.h_inverse([y_lo, y_hi], (b_lo, b_hi)))
    except HysteresisError:                     # a float h at the bracket's edge: the bracket itself is sound
        return b_lo, b_hi
    v_a = max(b_lo, v_lo - 1e-6 * (1 + abs(v_lo)))
    v_b = min(b_hi, v_hi + 1e-6 * (1 + abs(v_hi)))
    if not enclose(h, np.array([v_a]), np.array([v_a]))[1][0] < y_lo:
        v_a = b_lo
    if not enclose(h, np.array([v_b]), np.array([v_b]))[0][0] > y_hi:
        v_b = b_hi
    return v_a, v_b


@dataclass(frozen=True)
class ModelLimits:
    """What a plausible PI model may do, and how its messages name things: a leg's in mm from the robot file's
    [actuator] table (leg_limits), the AD/AB servo's in degrees (inputs/servo.py SERVO_LIMITS)."""

    max_correction: float           # largest |command - needed output|, and the widest play
    slope: tuple[float, float]      # range of gain + sum of weights
    unit: str                       # "mm" or "deg"
    widths_key: str                 # the table's key of the play widths
    correction_key: str             # where max_correction and slope come from, as the messages name them
    slope_key: str
    source: str                     # the file (or the module) that sets them
    what: str = "stroke"            # the model's output: "stroke" (a rod) or "angle" (the servo)
    typo_hint: str = "a width typed in micrometres is 1000x its value in mm"


def leg_limits(robot: Robot) -> ModelLimits:
    """A leg actuator's limits: [actuator] max_correction_mm and operator_slope of the robot file."""
    return ModelLimits(robot.actuator.max_correction_mm, robot.actuator.operator_slope, "mm", "play_widths_mm",
                       "actuator.max_correction_mm", "actuator.operator_slope", robot.source_name)


def _check_plays(act: ActuatorHysteresis, lim: ModelLimits, error: Locate) -> None:
    """Weights >= 0, and every play that counts (non-zero weight) no wider than the largest plausible correction."""
    op = act.operator
    u = lim.unit
    for j, w in enumerate(op.weights):
        if w < 0:
            raise error(f"play_weights[{j}]", f"{act.leg}: play weights must be >= 0, got {w:g} (a negative play "
                                              "weight makes the output move against its command)")
    for j, (r, w) in enumerate(zip(op.widths, op.weights)):
        if w != 0 and not 0 < r <= lim.max_correction:
            raise error(f"{lim.widths_key}[{j}]", f"{act.leg}: play width {r:g} {u} (weight {w:g}) lies outside (0, "
                                                  f"{lim.max_correction:g}] {u}, {lim.correction_key} of {lim.source}: no backlash "
                                                  f"is that wide ({lim.typo_hint})")


def _check_slope(act: ActuatorHysteresis, lim: ModelLimits, error: Locate) -> None:
    """gain + sum of weights (output per unit of command once the slack is taken up) in the slope range; the
    error names the largest term, the likeliest typo."""
    op = act.operator
    slope = op.gain + sum(op.weights)
    s_lo, s_hi = lim.slope
    if s_lo <= slope <= s_hi:
        return
    terms = {"gain": op.gain} | {f"play_weights[{j}]": w for j, w in enumerate(op.weights)}
    key = max(terms, key=lambda k: terms[k])
    raise error(key, f"{act.leg}: the operator's overall slope, gain + sum of play_weights = {slope:g}, lies outside "
                     f"{lim.slope_key} [{s_lo:g}, {s_hi:g}] ({lim.source}): the output would "
                     f"move {slope:g} {lim.unit} per {lim.unit} commanded once the slack is taken up (the largest "
                     f"term is {user_key(key)} = {terms[key]:g})")


def _check_h(act: ActuatorHysteresis, lim: ModelLimits, error: Locate) -> None:
    """h strictly increasing (h' > 0 proven) on the bracket the generator inverts it on, and covering the output
    range there: otherwise h has no inverse where the firmware needs one."""
    y_lo, y_hi = act.stroke_range_mm
    v_lo, v_hi = h_bracket(y_lo, y_hi)
    u, what = lim.unit, lim.what
    where = f"[{v_lo:g}, {v_hi:g}] {u} (the identified {what} range [{y_lo:g}, {y_hi:g}] {u}, widened as the " \
            "generator inverts h)"
    slope_poly = np.polyder(np.asarray(act.output_poly, dtype=float)) if len(act.output_poly) > 1 else np.zeros(1)
    bad = first_not_positive(interval_coefficients(slope_poly, PARAMETER_SLACK), v_lo, v_hi)
    if bad is not None:
        slope = float(np.polyval(slope_poly, bad))
        raise error("output_poly", f"{act.leg}: h must increase over {where}; its slope is {slope:.4g} at {bad:g} {u}")
    h = interval_coefficients(act.output_poly)
    at = np.array([v_lo, v_hi])
    low, high = enclose(h, at, at)
    if not (high[0] < y_lo and low[1] > y_hi):
        raise error("output_poly", f"{act.leg}: h does not cover the {what} range [{y_lo:g}, {y_hi:g}] {u} on "
                                   f"{where}: it cannot be inverted there")


def _check_correction(act: ActuatorHysteresis, lim: ModelLimits, error: Locate) -> None:
    """The model's largest |command - needed output| (correction_bound) at most the limit's max_correction."""
    b = correction_bound(act)
    if b.total <= lim.max_correction:
        return
    y_lo, y_hi = act.stroke_range_mm
    u, what = lim.unit, lim.what
    key = "output_poly" if b.stroke_part >= b.plays_part else lim.widths_key
    raise error(key, f"{act.leg}: the command may differ from the {what} it serves by up to {b.total:.4g} {u} over the "
                     f"identified {what} range [{y_lo:g}, {y_hi:g}] {u} ({b.stroke_part:.4g} {u} from h and the "
                     f"overall slope, {b.plays_part:.4g} {u} from the plays), more than {lim.correction_key} = "
                     f"{lim.max_correction:g} {u} ({lim.source}): not a plausible "
                     "correction")


def check_actuator(act: ActuatorHysteresis, robot: Robot, error: Locate, limits: ModelLimits | None = None) -> None:
    """Every plausibility rule on one PI model (a leg's, or with `limits` the servo's), cheapest and most specific
    first (the gain is > 0 by construction: PIOperator refuses anything else)."""
    lim = leg_limits(robot) if limits is None else limits
    _check_plays(act, lim, error)
    _check_slope(act, lim, error)
    _check_h(act, lim, error)
    _check_correction(act, lim, error)
