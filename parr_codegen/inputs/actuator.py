"""The `[[actuator]]` tables of a schema-2 calibration file: one Prandtl-Ishlinskii model per leg.

Why a module of its own: the paper-model loader (calibration.py) stays as it was, and the one place that knows the
actuator keys is this one (read and write), so the firmware generator and `calibrate` cannot disagree on them.
Every error names the file, the line and the key as a TOML user counts it (`actuator[1].gain` is the first table's),
through the same TableReader and locator as the rest of the calibration file.
"""

from __future__ import annotations

from typing import Any

from parr_codegen.models.hysteresis import HOME_SIGN, ActuatorHysteresis, HysteresisError, PIOperator
from parr_codegen.inputs.tomlio import TableReader, user_key

ACTUATOR_KEYS = {"leg", "gain", "play_widths_mm", "play_weights", "home_from", "output_poly", "extending_range_mm",
                 "retracting_range_mm", "take_up_smoothing_mm", "fit"}
LEGS = ("l1", "l2")


def range_pair(t: TableReader, key: str) -> tuple[float, float]:
    """An identified range [min, max] with min <= max (a leg's stroke range, the servo's gamma range)."""
    lo, hi = t.numbers(key, length=2)
    if not lo <= hi:
        raise t.error(key, f"expected [min, max] with min <= max, got [{lo:g}, {hi:g}]")
    return lo, hi


def operator_fields(t: TableReader, widths_key: str) -> tuple[float, tuple[float, ...], tuple[float, ...], str,
                                                               tuple[float, ...]]:
    """(gain, widths, weights, home_from, output_poly) of a PI model's table, a leg's or the servo's (its widths
    under widths_key): the structure every such table shares, each error through t.error."""
    gain = t.number("gain", positive=True)
    widths = t.numbers(widths_key, min_length=0)
    weights = t.numbers("play_weights", min_length=0)
    if len(widths) != len(weights):
        raise t.error("play_weights", f"{len(weights)} weights for {len(widths)} play widths (must be equal)")
    if any(w <= 0 for w in widths) or any(b <= a for a, b in zip(widths, widths[1:])):
        raise t.error(widths_key, f"play widths must be > 0 and strictly increasing, got {list(widths)}")
    home = t.string("home_from")
    if home not in HOME_SIGN:
        raise t.error("home_from", f"expected 'below' or 'above', got {home!r}")
    return gain, tuple(widths), tuple(weights), home, tuple(t.numbers("output_poly", min_length=2))


def fit_table(t: TableReader) -> dict[str, Any]:
    """The optional `fit` table of statistics."""
    fit = t.raw("fit") if t.has("fit") else {}
    if not isinstance(fit, dict):
        raise t.error("fit", "expected a table")
    return fit


def _one(t: TableReader) -> ActuatorHysteresis:
    """One [[actuator]] table; every error through t.error (file, line, 1-based key)."""
    t.reject_unknown(ACTUATOR_KEYS)
    leg = t.string("leg")
    if leg not in LEGS:
        raise t.error("leg", f"unknown leg {leg!r} (expected l1 or l2)")
    gain, widths, weights, home, poly = operator_fields(t, "play_widths_mm")
    ext, ret = range_pair(t, "extending_range_mm"), range_pair(t, "retracting_range_mm")
    smoothing = t.number("take_up_smoothing_mm") if t.has("take_up_smoothing_mm") else 0.0
    if smoothing < 0:
        raise t.error("take_up_smoothing_mm", f"must be >= 0, got {smoothing:g}")
    fit = fit_table(t)
    try:
        op = PIOperator(gain, widths, weights, home)  # type: ignore[arg-type]
        return ActuatorHysteresis(leg, op, poly, ext, ret, smoothing, fit)
    except HysteresisError as exc:
        raise t.error("gain", str(exc)) from None


def parse_actuators(root: TableReader, key: str = "actuator"
                    ) -> tuple[tuple[ActuatorHysteresis, ...], tuple[int, ...]]:
    """The [[actuator]] array of a schema-2 file: exactly one per leg, returned in the order l1, l2, with the
    index of each one's table in the file (for errors found later, Calibration.actuator_key).

    Structure only: whether a model is plausible for a robot is check_calibration's (inputs/plausible.py)."""
    items = root.raw(key)
    if not isinstance(items, list):
        raise root.error(key, "expected an array of tables [[actuator]]")
    tables = [TableReader(root.path, item, root.key(f"{key}[{i}]"), root.origin) for i, item in enumerate(items)]
    acts = [_one(t) for t in tables]
    for leg in LEGS:
        found = [i for i, a in enumerate(acts) if a.leg == leg]
        if not found:
            raise root.error(key, f"[[actuator]] for leg {leg} is missing")
        if len(found) > 1:
            raise tables[found[1]].error("leg", f"[[actuator]] for leg {leg} is given more than once (first as "
                                                f"{user_key(tables[found[0]].where)})")
    order = sorted(range(len(acts)), key=lambda i: LEGS.index(acts[i].leg))
    return tuple(acts[i] for i in order), tuple(order)


def actuator_to_doc(act: ActuatorHysteresis) -> dict[str, Any]:
    """One [[actuator]] table, keys in the contract's order (the writer keeps insertion order)."""
    doc: dict[str, Any] = {
        "leg": act.leg,
        "gain": float(act.operator.gain),
        "play_widths_mm": [float(w) for w in act.operator.widths],
        "play_weights": [float(w) for w in act.operator.weights],
        "home_from": act.operator.home_from,
        "output_poly": [float(c) for c in act.output_poly],
        "extending_range_mm": [float(x) for x in act.extending_range_mm],
        "retracting_range_mm": [float(x) for x in act.retracting_range_mm],
        "take_up_smoothing_mm": float(act.take_up_smoothing_mm),
    }
    if act.fit:
        doc["fit"] = act.fit
    return doc
