"""Identify one Prandtl-Ishlinskii actuator model per leg from every pass of a measurement file.

Data: at each row, the command u of a leg (its commanded stroke) and the rod stroke it reached, y = IK(measured
pose) - l0 of that leg, so every motion's rows (DO, PL, IN, EV and MIX) inform the same model. Each pass starts
right after homing, so the play operators restart from the home state at each pass, and between rows the command
moves monotonically, so evaluating them at the rows is exact.

The model y = h(P[u]) (hysteresis.py) with h(v) = v + c0 + a_2 v^2 + ... (slope 1 at 0 fixes the scale that P and h
would otherwise trade). Method, for a fixed grid of play widths, home state and order of h, by alternating least
squares: with h fixed, P is linear in (gain, weights) and is fitted by non-negative least squares (scipy nnls, gain
>= GAIN_MIN so P stays invertible with a bounded inverse gain) to h^-1(y), each row weighted by h'(v) so that the
step minimises the output error to first order; with P fixed, h is an ordinary linear least-squares fit of y - v
on powers of v. Each step is a convex problem solved exactly, so the output SSR cannot rise much and the loop
converges in a few rounds (h is close to the identity: its nonlinear part is the actuator's bow). Why not one
joint nonlinear solve: the alternation keeps the weights' non-negativity exact (NNLS) without a constrained
nonlinear optimiser, and each sub-problem has a unique answer.

Selection: the home state (homing from below or above) is the one with the smaller SSR on all the data, when the
two differ by more than HOME_MARGIN residual variances (otherwise no move after homing was shorter than the slack,
the data cannot tell, and DEFAULT_HOME is kept and flagged in the file's statistics); the play widths and the order
of h are chosen by leave-one-pass-out cross-validation: each pass in turn is predicted, from its homing on, by a
model fitted to all the other passes; the candidate with the smallest pooled RMS wins (ties: the fewer parameters,
then the first in candidates()' order: narrow ladder, tail, order of h).

The candidate widths come from the data. First the lost motion L (the command distance the rod loses across a whole
reversal) from a pilot fit on a fine ladder (lost_motion): every reversal the data cross completely pins it. Then
each candidate is a narrow ladder ending at c = L/2, the play a sharp take-up needs (c/ratio^k below it, for the
gradual part), followed by a tail of wider plays (uniform widths as the former grid's, max * (1..n)/n). Why: after
a reversal the data mostly show the rod only once the slack is crossed, so "a narrow play" and "a gain near 0.5 and
a play twice as wide" fit them almost equally, and cross-validation between uniform grids (whose first width was
max/n, often 0.2 mm) chose the second by chance: the commands then stepped too little right after homing and every
reversal of a narrow (0.1 mm) play. With the ladder anchored at L/2 the narrow play is always a candidate at the
right place, and a tail play of width r is offered only where at least TAIL_ROWS rows lie past the lost motion
but inside its slack (L < distance since the last reversal < 2 r): the rows that tell its weight apart from the gain.
At most MAX_PLAYS_PER_LEG plays, so that both legs fit parr_ik_track's state (codegen/track.py MAX_PLAYS).

The AD/AB servo is identified by the same machinery (identify_servo: u = the commanded servo angle, y = the
measured gamma, on every row of every pass that gives servo_deg), in degrees. What differs is a Channel: the unit
and the width constants, which are a screw's in mm (LEG) and a gear train's in degrees (SERVO_CHANNEL). Its lost
motion is a few tenths of a degree, so the pilot ladder is finer (0.02 to 0.4 deg) and the narrowest play 0.005
deg; and its take-up is gradual over about a whole lost motion, so its tails are counted in lost motions L (max
0.75, 1, 1.25 or 1.5 L; 1, 2, 3 or 5 widths) instead of the legs' fixed 0.3 to 1 mm, which would sit beyond its
slack where no row pins them. Why: on simulated servos (seeds 0-5) the narrow ladders with the legs' kind of tail
(0.2 to 0.6 deg) left up to 0.02 deg on the AD/AB cycle right after each reversal, noise-free data too (the model
could not take the shape up); with the tails in lost motions at most 0.015 deg.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import nnls

from parr_codegen.models.hysteresis import ActuatorHysteresis, PIOperator, play
from parr_codegen.calibration.measurements import SERVO_COLUMN, Measurements, pass_segments, travel_direction
from parr_codegen.errors import InputError
from parr_codegen.inputs.calibration import BRANCHES
from parr_codegen.inputs.robot import Robot
from parr_codegen.inputs.servo import SERVO as SERVO_LEG
from parr_codegen.kinematics.reference import home_length, ik_lengths

#: the smallest PI gain (rod speed right after a reversal, per unit of command) the fit may choose: keeps the
#: inverse's gain 1/gain <= 50, i.e. at most a 50-fold command step across the slack
GAIN_MIN = 0.02
#: the pilot fit that measures the lost motion (order-1 h, home from below): a fine uniform ladder of widths
PILOT_WIDTHS_MM = tuple(0.05 * (j + 1) for j in range(20))
#: the narrowest a candidate's play may be (mm), when the data show (almost) no lost motion
NARROW_MIN_MM = 0.02
#: the narrow ladders: (count, ratio) -> widths c / ratio^(count-1), ..., c / ratio, c, with c half the lost motion
NARROW_LADDERS = ((1, 1.0), (3, 1.25), (3, 1.6), (5, 1.6))
#: the tails: uniform widths max * (1..n) / n, each kept only if wider than c and pinned by the data (TAIL_ROWS)
TAIL_MAX_MM = (0.3, 0.45, 0.6, 0.8, 1.0)
TAIL_COUNTS = (1, 2, 3)
#: a tail play of width r is offered only when at least this many rows lie between the lost motion and its onset
#: (lost motion < distance since the last reversal < 2 r): the rows that tell its weight apart from the gain
TAIL_ROWS = 2
#: plays per leg: parr_ik_track holds 14 in all (codegen/track.py MAX_PLAYS), so 7 a leg always fit
MAX_PLAYS_PER_LEG = 7
OUTPUT_ORDERS = (1, 2, 3)
ALS_ROUNDS = 12
#: the home states count as told apart when their SSRs differ by more than this many residual variances (the
#: AIC's price of one parameter); otherwise the data hold no move after homing shorter than the slack
HOME_MARGIN = 2.0
#: what homing does when the data cannot tell: approach home extending, the usual limit-switch homing
DEFAULT_HOME = "below"
#: scale of v in h's least-squares columns (mm), for conditioning
V_SCALE_MM = 30.0


@dataclass(frozen=True)
class Channel:
    """What differs between a leg and the servo: the unit and the width constants (module docstring), the scale
    of v in h's columns, and the words for the two directions of travel."""

    unit: str
    pilot_widths: tuple[float, ...]
    narrow_min: float
    tail_max: tuple[float, ...]
    v_scale: float
    directions: tuple[str, str] = ("extending", "retracting")
    #: whether tail_max counts in lost motions (the widths follow the data) rather than in the unit
    tails_in_lost_motions: bool = False
    tail_counts: tuple[int, ...] = TAIL_COUNTS

    def key(self, name: str) -> str:
        """A statistic's key in the fit table, with the channel's unit: cv_rms -> cv_rms_mm / cv_rms_deg."""
        return f"{name}_{self.unit}"


LEG = Channel("mm", PILOT_WIDTHS_MM, NARROW_MIN_MM, TAIL_MAX_MM, V_SCALE_MM)
#: the servo's gear train (module docstring); v scaled by 20 deg, about the AD/AB exercises' amplitude
SERVO_CHANNEL = Channel("deg", tuple(0.02 * (j + 1) for j in range(20)), 0.005, (0.75, 1.0, 1.25, 1.5), 20.0,
                ("increasing", "decreasing"), True, (1, 2, 3, 5))
METHOD_DOC = ("y = h(P[u]); P by NNLS (gain >= {gmin}) and h (slope 1 at 0) by least squares, alternated "
              "{rounds} rounds; home state by SSR; widths: a narrow ladder {ladders} (count, ratio) ending at half "
              "the lost motion, plus a tail (max {tails} {unit}, {counts} widths) of the plays the data pin, at most "
              "{plays} plays; widths and order of h {orders} by leave-one-pass-out cross-validation (pooled RMS)")


@dataclass(frozen=True)
class Candidate:
    """One structure: the play widths (a narrow ladder, then a tail) and the order of h."""

    widths: tuple[float, ...]
    order: int
    ladder: tuple[int, float] = (1, 1.0)      # the narrow ladder's (count, ratio)
    tail: tuple[int, float] = (0, 0.0)        # the tail grid's (count, max width) it came from; (0, 0) none

    @property
    def count(self) -> int:
        return len(self.widths)

    @property
    def parameters(self) -> int:
        return 1 + self.count + self.order


@dataclass(frozen=True)
class LegFit:
    """What the report shows for one leg (or the servo): the data, the model, its residuals and the
    cross-validation, in the channel's unit."""

    leg: str
    actuator: ActuatorHysteresis
    u: np.ndarray
    y: np.ndarray
    passes: np.ndarray
    direction: np.ndarray      # +1 extending (increasing), -1 retracting (decreasing) into each row
    residual: np.ndarray       # y - model, in the channel's unit
    cv_rms_mm: tuple[float, ...]   # per pass (in pass order), in the channel's unit
    channel: Channel = LEG


def reached_strokes(meas: Measurements, robot: Robot) -> np.ndarray:
    """(n, 2) the stroke each leg had at each row: IK of the measured pose minus l0."""
    return ik_lengths(robot, meas.alpha_deg, meas.beta_deg, meas.gamma_deg) - home_length(robot)


def features(u: np.ndarray, passes: np.ndarray, widths: tuple[float, ...], home_from: str) -> np.ndarray:
    """(n, 1 + len(widths)): u and each play operator's output, every pass restarted from the home state."""
    sign = -1.0 if home_from == "below" else 1.0
    out = np.empty((u.size, 1 + len(widths)))
    out[:, 0] = u
    for s, e in pass_segments(passes):
        for j, r in enumerate(widths):
            out[s:e, 1 + j] = play(r, u[s:e], sign * r)
    return out


def _h_and_dh(a: np.ndarray, v: np.ndarray, scale: float = V_SCALE_MM) -> tuple[np.ndarray, np.ndarray]:
    """(h(v), h'(v)) with h(v) = v + a[0] + sum_k a[k-1] (v/S)^k for k >= 2 (a holds c0 then the scaled higher
    coefficients), sharing v / S and its powers: the Newton steps of every fit need both, thousands of times per
    calibration."""
    x = v / scale
    powers = {k: x ** k for k in range(1, len(a) + 1)}
    h = v + a[0]
    dh = np.ones_like(v)
    for k, coef in enumerate(a[1:], start=2):
        h = h + coef * powers[k]
        dh = dh + coef * k * powers[k - 1] / scale
    return h, dh


def _h(a: np.ndarray, v: np.ndarray, scale: float = V_SCALE_MM) -> np.ndarray:
    return _h_and_dh(a, v, scale)[0]


def _dh(a: np.ndarray, v: np.ndarray, scale: float = V_SCALE_MM) -> np.ndarray:
    return _h_and_dh(a, v, scale)[1]


def _h_columns(v: np.ndarray, order: int, scale: float) -> np.ndarray:
    """The least-squares columns of h - v: 1, then (v/S)^k for k = 2..order."""
    return np.stack([np.ones_like(v)] + [(v / scale) ** k for k in range(2, order + 1)], axis=1)


def _fit_p(phi: np.ndarray, target: np.ndarray, weight: np.ndarray, with_offset: bool) -> tuple[np.ndarray, float]:
    """NNLS for (gain - GAIN_MIN, weights) [and a free offset], rows weighted."""
    cols = [phi]
    if with_offset:
        cols.append(np.stack([np.ones(len(target)), -np.ones(len(target))], axis=1))
    a = np.concatenate(cols, axis=1) * weight[:, None]
    b = (target - GAIN_MIN * phi[:, 0]) * weight
    x, _ = nnls(a, b, maxiter=50 * a.shape[1])
    theta = x[: phi.shape[1]].copy()
    theta[0] += GAIN_MIN
    return theta, float(x[-2] - x[-1]) if with_offset else 0.0


def fit(phi: np.ndarray, y: np.ndarray, order: int, scale: float = V_SCALE_MM) -> tuple[np.ndarray, np.ndarray]:
    """(theta = gain and weights, a = h's coefficients as in _h) minimising sum (y - h(phi theta))^2 (module doc)."""
    theta, c0 = _fit_p(phi, y, np.ones(len(y)), with_offset=True)
    a = np.zeros(order)
    a[0] = c0
    if order == 1:
        return theta, a
    for _ in range(ALS_ROUNDS):
        v = phi @ theta
        a = np.linalg.lstsq(_h_columns(v, order, scale), y - v, rcond=None)[0]
        target = v.copy()
        for _ in range(6):          # Newton for h(target) = y, from the current v
            h, dh = _h_and_dh(a, target, scale)
            target -= (h - y) / dh
        theta, _ = _fit_p(phi, target, np.abs(_dh(a, v, scale)), with_offset=False)
    v = phi @ theta
    a = np.linalg.lstsq(_h_columns(v, order, scale), y - v, rcond=None)[0]
    return theta, a


def predict(phi: np.ndarray, theta: np.ndarray, a: np.ndarray, scale: float = V_SCALE_MM) -> np.ndarray:
    return _h(a, phi @ theta, scale)


def output_poly(a: np.ndarray, scale: float = V_SCALE_MM) -> tuple[float, ...]:
    """h's coefficients in the channel's unit, highest power first (the file's output_poly)."""
    order = len(a)
    powers = {0: float(a[0]), 1: 1.0}
    for k in range(2, order + 1):
        powers[k] = float(a[k - 1]) / scale ** k
    return tuple(powers[k] for k in range(max(order, 1), -1, -1))


def _cv(phi: np.ndarray, y: np.ndarray, passes: np.ndarray, order: int,
        scale: float = V_SCALE_MM) -> tuple[np.ndarray, np.ndarray]:
    """Held-out residuals of every row and the RMS per pass (leave one pass out)."""
    resid = np.empty_like(y)
    ids = np.unique(passes)
    per = np.empty(ids.size)
    for i, p in enumerate(ids):
        test = passes == p
        theta, a = fit(phi[~test], y[~test], order, scale)
        resid[test] = y[test] - predict(phi[test], theta, a, scale)
        per[i] = float(np.sqrt(np.mean(resid[test] ** 2)))
    return resid, per


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x ** 2))) if x.size else float("nan")


def lost_motion(u: np.ndarray, y: np.ndarray, passes: np.ndarray, channel: Channel = LEG) -> float:
    """The command distance the rod loses across a whole reversal (mm), from a pilot fit (order-1 h, home from
    below) on the channel's fine ladder (PILOT_WIDTHS_MM for a leg): 2 sum_j w_j r_j / (gain + sum_j w_j). Every
    reversal the data cross completely pins it, so it is well determined even when the take-up's shape is not."""
    widths = channel.pilot_widths
    theta, _ = fit(features(u, passes, widths, "below"), y, 1, channel.v_scale)
    return 2.0 * float(np.dot(theta[1:], widths)) / float(np.sum(theta))


def reversal_distances(u: np.ndarray, passes: np.ndarray, from_home: bool = False) -> np.ndarray:
    """Per row, the command distance since the last reversal of its pass: inf before the first one, or, with
    `from_home`, the distance from home (homing counts as a reversal: its slack may be untaken)."""
    out = np.full(u.size, np.inf)
    for s, e in pass_segments(passes):
        prev, direction, turn = 0.0, 0, (0.0 if from_home else None)
        for k in range(s, e):
            step = float(np.sign(u[k] - prev))
            if step:
                if direction and step != direction:
                    turn = prev
                direction = int(step)
            if turn is not None:
                out[k] = abs(u[k] - turn)
            prev = float(u[k])
    return out


def candidates(lost_mm: float, distances: np.ndarray, channel: Channel = LEG) -> list[Candidate]:
    """The candidate structures of one leg (or the servo), in the tie rule's order (module docstring): each narrow
    ladder ending at c = half the lost motion, alone and then with each tail, each with every order of h."""
    c = max(lost_mm / 2.0, channel.narrow_min)
    ladders = [(count, ratio, tuple(c / ratio ** k for k in range(count - 1, -1, -1)))
               for count, ratio in NARROW_LADDERS]
    tails: list[tuple[int, float, tuple[float, ...]]] = [(0, 0.0, ())]
    scale = lost_mm if channel.tails_in_lost_motions else 1.0
    for rmax in (m * scale for m in channel.tail_max):
        for count in channel.tail_counts:
            tail = tuple(w for w in (rmax * (j + 1) / count for j in range(count)) if w > c * (1 + 1e-6)
                         and np.count_nonzero((distances > lost_mm) & (distances < 2 * w)) >= TAIL_ROWS)
            if tail and all(tail != t[2] for t in tails):
                tails.append((count, rmax, tail))
    out = []
    for count, ratio, ladder in ladders:
        for tcount, tmax, tail in tails:
            if len(ladder) + len(tail) <= MAX_PLAYS_PER_LEG:
                out += [Candidate(ladder + tail, order, (count, ratio), (tcount, tmax)) for order in OUTPUT_ORDERS]
    return out


def home_identified(ssr: dict[str, float], dof: int) -> bool:
    """Whether the data tell the home states apart: their SSRs differ by more than HOME_MARGIN residual variances."""
    best = min(ssr.values())
    return max(ssr.values()) - best > HOME_MARGIN * best / max(dof, 1)


def choose_home(ssr: dict[str, float], dof: int) -> str:
    """The home state with the smaller SSR; DEFAULT_HOME when the data cannot tell (home_identified)."""
    if not home_identified(ssr, dof):
        return DEFAULT_HOME
    return min(ssr, key=lambda h: ssr[h])


def _ranges(u: np.ndarray, direction: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
    def hull(mask: np.ndarray) -> tuple[float, float]:
        return (float(u[mask].min()), float(u[mask].max())) if mask.any() else (0.0, 0.0)
    return hull(direction > 0), hull(direction < 0)


def identify_leg(meas: Measurements, leg: int, y: np.ndarray) -> LegFit:
    """Choose and fit one leg's model (module docstring)."""
    return identify_channel(BRANCHES[leg], meas.stroke_mm[:, leg], y, meas.pass_ids(),
                            meas.leg_direction()[:, leg], LEG)


def identify_channel(name: str, u: np.ndarray, y: np.ndarray, passes: np.ndarray, direction: np.ndarray,
                     channel: Channel, covered: np.ndarray | None = None) -> LegFit:
    """Choose and fit the model of one commanded channel (a leg, the servo) from its commands u and the outputs y
    reached at each row, the rows' passes and directions of travel (module docstring). `covered`: the values whose
    hull per direction the model records as its ranges (default the commands, as a leg's file states them)."""
    named, scale = channel.key, channel.v_scale
    table: list[dict[str, Any]] = []
    best: tuple[float, int, Candidate, str, np.ndarray, np.ndarray] | None = None
    homes: dict[Candidate, dict[str, float]] = {}
    lost = lost_motion(u, y, passes, channel)
    counts = np.bincount(np.searchsorted(np.unique(passes), passes))
    computed: dict[tuple[tuple[float, ...], str], np.ndarray] = {}

    def phi_of(widths: tuple[float, ...], home: str) -> np.ndarray:
        """features() once per structure and home: each order of h and the CV reuse them (the same array)."""
        if (widths, home) not in computed:
            computed[(widths, home)] = features(u, passes, widths, home)
        return computed[(widths, home)]

    for cand in candidates(lost, reversal_distances(u, passes), channel):
        ssr = {}
        for home in ("below", "above"):
            phi = phi_of(cand.widths, home)
            theta, a = fit(phi, y, cand.order, scale)
            ssr[home] = float(np.sum((y - predict(phi, theta, a, scale)) ** 2))
        home = choose_home(ssr, u.size - cand.parameters)
        homes[cand] = ssr
        held, per = _cv(phi_of(cand.widths, home), y, passes, cand.order, scale)
        pooled = float(np.sqrt(np.sum(per ** 2 * counts) / u.size))
        table.append({named("widths"): list(cand.widths), "ladder": list(cand.ladder), "tail": list(cand.tail),
                      "output_order": cand.order, "home_from": home,
                      named("train_rms"): float(np.sqrt(ssr[home] / u.size)), named("cv_rms"): pooled})
        key = (pooled, cand.parameters)
        if best is None or key < (best[0], best[1]):
            best = (pooled, cand.parameters, cand, home, per, held)
    assert best is not None
    _, _, cand, home, per, held_out = best
    phi = phi_of(cand.widths, home)
    theta, a = fit(phi, y, cand.order, scale)
    resid = y - predict(phi, theta, a, scale)
    ext, ret = _ranges(u if covered is None else covered, direction)
    n = u.size
    up, down = channel.directions
    sst = float(np.sum((y - y.mean()) ** 2))
    stats: dict[str, Any] = {
        "method": METHOD_DOC.format(gmin=GAIN_MIN, rounds=ALS_ROUNDS, ladders=[list(x) for x in NARROW_LADDERS],
                                    tails=list(channel.tail_max), counts=list(channel.tail_counts),
                                    plays=MAX_PLAYS_PER_LEG, orders=list(OUTPUT_ORDERS),
                                    unit="lost motions" if channel.tails_in_lost_motions else channel.unit),
        "n_points": n, "n_passes": int(np.unique(passes).size),
        named("lost_motion"): lost, "n_widths": cand.count, named("max_width"): cand.widths[-1],
        "ladder": list(cand.ladder), "tail": list(cand.tail), "output_order": cand.order,
        "home_from": home, named("home_ssr") + "2": homes[cand],
        "home_identified": home_identified(homes[cand], n - cand.parameters),
        named("residual_std"): float(np.std(resid, ddof=1)), named("residual_max"): float(np.max(np.abs(resid))),
        "r2": 1.0 - float(np.sum(resid ** 2)) / sst if sst > 0 else float("nan"),
        named("cv_rms_pooled"): best[0], named("cv_rms"): [float(x) for x in per],
        "cv_passes": [int(p) + 1 for p in np.unique(passes)],
        named(f"cv_rms_{up}"): _rms(held_out[direction > 0]), named(f"cv_rms_{down}"): _rms(held_out[direction < 0]),
        "candidates": table,
    }
    op = PIOperator(float(theta[0]), cand.widths, tuple(float(w) for w in theta[1:]), home)  # type: ignore[arg-type]
    act = ActuatorHysteresis(name, op, output_poly(a, scale), ext, ret, 0.0, stats)
    return LegFit(name, act, u, y, passes, direction, resid, tuple(float(x) for x in per), channel)


def identify(meas: Measurements, robot: Robot) -> tuple[LegFit, LegFit]:
    """Both legs; needs at least two passes (cross-validation leaves one out)."""
    _require_passes(meas, meas.pass_ids(), "the actuator model", "pass")
    y = reached_strokes(meas, robot)
    return identify_leg(meas, 0, y[:, 0]), identify_leg(meas, 1, y[:, 1])


def identify_servo(meas: Measurements) -> LegFit | None:
    """The servo's model (module docstring) from every row that gives servo_deg: u = that command, y = the
    measured gamma, each pass from its homing; its ranges are the measured gamma's per direction of travel (the
    [servo] table's increasing/decreasing ranges). None when no row gives servo_deg."""
    rows = meas.servo_rows()
    if not rows.any():
        return None
    sub = meas.subset(rows)
    passes = sub.pass_ids()
    _require_passes(sub, passes, "the servo model (rows with servo_deg)", SERVO_COLUMN)
    u = sub.servo_commands()
    direction = travel_direction(passes, u[:, None])[:, 0]
    return identify_channel(SERVO_LEG, u, sub.gamma_deg, passes, direction, SERVO_CHANNEL, covered=sub.gamma_deg)


def _require_passes(meas: Measurements, passes: np.ndarray, what: str, field: str) -> None:
    """Leave-one-pass-out cross-validation needs at least two passes (InputError at the last row otherwise)."""
    count = np.unique(passes).size
    if count < 2:
        last = meas.lines[-1] if meas.lines else meas.header_line
        raise InputError(meas.path, f"{what} needs at least 2 passes for leave-one-pass-out cross-validation, "
                         f"found {count}", line=last, field=field)
