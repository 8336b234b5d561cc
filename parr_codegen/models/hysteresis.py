"""The Prandtl-Ishlinskii (PI) actuator model: rod stroke reached against the motor command, and its exact inverse.

Why: the CAHB-10's screw and gearing lose motion at every reversal, and the take-up is gradual. A PI operator is
the established rate-independent model of that: a weighted sum of play (backlash) operators of several widths.
With a fixed grid of widths it is linear in its weights (identification by non-negative least squares), and its
inverse is again a PI operator whose widths and weights follow in closed form, so the firmware can invert it
exactly with additions, comparisons and constant products (no division on the target).

The model of one actuator, every quantity in mm from home:

    v(t) = P[u](t) = gain * u(t) + sum_j weights[j] * F_{widths[j]}[u](t)      (the PI operator)
    y(t) = h(v(t)),   h = polyval(output_poly, v), increasing on the stroke range (gain error, bow)

u is the command (where the motor was told to go), y the rod stroke actually reached. The play operator is

    F_r[u](t) = max(u(t) - r, min(u(t) + r, F_r[u](t - 1)))

and its state right after homing is -r when homing approaches home from below (the last move extended), +r
from above. Between two samples the command must move monotonically (the operator is then exact).

The inverse (Kuhnen; Krejci & Kuhnen 2001): with W_j = gain + weights[0] + ... + weights[j-1] (W_0 = gain),

    widths'[j]  = gain * r_j + sum_{i<j} weights[i] * (r_j - r_i)
    gain'       = 1 / gain
    weights'[j] = -weights[j] / (W_j * W_{j+1})

and u = P^-1[v] = gain' * v + sum_j weights'[j] * F_{widths'[j]}[v]. Its plays are driven by v, which arrives
at v_home = P[0] when the command arrives at home, so their initial states are v_home - widths' (homing from
below) or v_home + widths' (from above). Everything here is float64; the generator lowers the same formulas to integers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from parr_codegen.errors import ParrError

HomeFrom = Literal["below", "above"]
HOME_SIGN: dict[str, float] = {"below": -1.0, "above": +1.0}
#: bisection steps of the float inversion of h (each halves a bracket of at most the stroke range)
H_INVERSE_ITERATIONS = 80
#: how far beyond the identified stroke range (besides one span of it) h is inverted, mm (h_bracket)
H_BRACKET_MARGIN_MM = 10.0
#: how far beyond the identified range the float (and mpmath) references bracket their bisection for h^-1
COMMAND_BRACKET_MM = 50.0


class HysteresisError(ParrError):
    """An actuator model that is not invertible (non-positive gain, unsorted widths, h not increasing)."""


def h_bracket(y_lo: float, y_hi: float) -> tuple[float, float]:
    """The v interval on which h is inverted for strokes in [y_lo, y_hi]: the generator's bracket (codegen/track.py)
    and where the loader proves h increasing, one function so that the two cannot disagree. h^-1(y) lies within a
    few mm of y for any sensible h, so one span and H_BRACKET_MARGIN_MM on either side is generous."""
    span = y_hi - y_lo
    return y_lo - span - H_BRACKET_MARGIN_MM, y_hi + span + H_BRACKET_MARGIN_MM


def play(width: float, u: Sequence[float] | np.ndarray, state: float) -> np.ndarray:
    """The play operator F_r over a command sequence, from the given state before the first sample."""
    out = np.empty(len(u))
    z = float(state)
    for k, uk in enumerate(np.asarray(u, dtype=float)):
        z = max(uk - width, min(uk + width, z))
        out[k] = z
    return out


@dataclass(frozen=True)
class PIOperator:
    """gain * u + sum_j weights[j] * F_{widths[j]}[u], with every play's state at home = home_sign * width."""

    gain: float
    widths: tuple[float, ...]
    weights: tuple[float, ...]
    home_from: HomeFrom = "below"
    #: the operator's input at home: 0 for the command, P[0] for the inverse (its plays are driven by v)
    home_input: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.gain) and self.gain > 0):
            raise HysteresisError(f"PI gain must be finite and > 0, got {self.gain}")
        if len(self.widths) != len(self.weights):
            raise HysteresisError(f"{len(self.widths)} play widths but {len(self.weights)} weights")
        w = np.asarray(self.widths, dtype=float)
        if w.size and (not np.all(np.isfinite(w)) or w[0] <= 0 or np.any(np.diff(w) <= 0)):
            raise HysteresisError(f"play widths must be finite, > 0 and strictly increasing: {list(self.widths)}")
        if not np.all(np.isfinite(self.weights)):
            raise HysteresisError("PI weights must be finite")
        if self.home_from not in HOME_SIGN:
            raise HysteresisError(f"home_from must be 'below' or 'above', got {self.home_from!r}")

    def home_states(self) -> tuple[float, ...]:
        """Each play's state right after homing: the input has just arrived at home_input from below or above."""
        return tuple(self.home_input + HOME_SIGN[self.home_from] * r for r in self.widths)

    def home_output(self) -> float:
        """The operator's output at home (for the forward operator, the PI part of the rod's offset at home)."""
        return self.gain * self.home_input + sum(w * z for w, z in zip(self.weights, self.home_states()))

    def __call__(self, u: Sequence[float] | np.ndarray) -> np.ndarray:
        """P[u] over a whole sequence that starts right after homing."""
        u = np.asarray(u, dtype=float)
        v = self.gain * u
        for r, w, z0 in zip(self.widths, self.weights, self.home_states()):
            v = v + w * play(r, u, z0)
        return v

    def inverse(self) -> PIOperator:
        """The exact inverse PI operator (module docstring); it needs every W_j > 0."""
        widths, weights = [], []
        cumulative = self.gain          # W_j
        for j, (r, w) in enumerate(zip(self.widths, self.weights)):
            widths.append(self.gain * r + sum(self.weights[i] * (r - self.widths[i]) for i in range(j)))
            nxt = cumulative + w
            if cumulative <= 0 or nxt <= 0:
                raise HysteresisError("PI operator not invertible: a partial gain W_j <= 0")
            weights.append(-w / (cumulative * nxt))
            cumulative = nxt
        return PIOperator(1.0 / self.gain, tuple(widths), tuple(weights), self.home_from, self.home_output())


@dataclass(frozen=True)
class ActuatorHysteresis:
    """One actuator: y = h(P[u]) (module docstring), with the stroke range its identification covered."""

    leg: str                                   # "l1" or "l2"
    operator: PIOperator
    output_poly: tuple[float, ...] = (1.0, 0.0)   # h, highest power first
    #: commanded strokes covered by the measurements (mm from home), per direction of travel
    extending_range_mm: tuple[float, float] = (0.0, 0.0)
    retracting_range_mm: tuple[float, float] = (0.0, 0.0)
    #: optional spreading of the step at a reversal over this command distance (mm); 0 = exact inverse
    take_up_smoothing_mm: float = 0.0
    fit: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)

    @property
    def stroke_range_mm(self) -> tuple[float, float]:
        """Reached strokes for which the model was identified: the hull of both directions' ranges."""
        return (min(self.extending_range_mm[0], self.retracting_range_mm[0]),
                max(self.extending_range_mm[1], self.retracting_range_mm[1]))

    def h(self, v: Any) -> Any:
        return np.polyval(np.asarray(self.output_poly, dtype=float), v)

    def h_inverse(self, y: Any, bracket: tuple[float, float]) -> np.ndarray:
        """v with h(v) = y by bisection on an interval where h increases (bounded: H_INVERSE_ITERATIONS)."""
        y = np.atleast_1d(np.asarray(y, dtype=float))
        lo = np.full_like(y, bracket[0])
        hi = np.full_like(y, bracket[1])
        if np.any(self.h(lo) > y) or np.any(self.h(hi) < y):
            raise HysteresisError(f"{self.leg}: stroke outside h's range on [{bracket[0]}, {bracket[1]}] mm")
        for _ in range(H_INVERSE_ITERATIONS):
            mid = 0.5 * (lo + hi)
            below = self.h(mid) < y
            lo = np.where(below, mid, lo)
            hi = np.where(below, hi, mid)
        return 0.5 * (lo + hi)

    def reached(self, u: Sequence[float] | np.ndarray) -> np.ndarray:
        """The rod strokes a command sequence (starting right after homing) reaches."""
        return np.asarray(self.h(self.operator(u)))

    def held_h_inverse(self, y: Sequence[float] | np.ndarray, margin_mm: float = COMMAND_BRACKET_MM) -> np.ndarray:
        """v = h^-1(y) inside the identified range; outside it h^-1(edge) + (y - edge). The firmware's rule:
        parr_ik_track holds h^-1's stroke-dependent part at the nearer edge (and says PARR_OUTSIDE_CALIBRATION),
        so every figure computed from commands() (diff, compare, the bands) sees what the C commands."""
        y = np.atleast_1d(np.asarray(y, dtype=float))
        lo, hi = self.stroke_range_mm
        yc = np.clip(y, lo, hi)
        return self.h_inverse(yc, (lo - margin_mm, hi + margin_mm)) + (y - yc)

    def commands(self, y: Sequence[float] | np.ndarray, margin_mm: float = COMMAND_BRACKET_MM) -> np.ndarray:
        """The command sequence that makes the rod follow y exactly inside the identified range, with the
        firmware's hold outside it (held_h_inverse): the float reference of parr_ik_track."""
        return self.operator.inverse()(self.held_h_inverse(y, margin_mm))
