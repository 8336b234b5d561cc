"""The `[[actuator]]` tables of a schema-2 calibration file: one Prandtl-Ishlinskii model per leg.

Why a module of its own: the paper-model loader (calibration.py) stays as it was, and the one place that knows the
actuator keys is this one (read and write), so the firmware generator and `calibrate` cannot disagree on them.
Every error names the file, the dotted key and, where the table can be found in the text, the line.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from parr_codegen.calibration.hysteresis import HOME_SIGN, ActuatorHysteresis, HysteresisError, PIOperator
from parr_codegen.errors import InputError
from parr_codegen.inputs.tomlio import TableReader

ACTUATOR_KEYS = {"leg", "gain", "play_widths_mm", "play_weights", "home_from", "output_poly", "extending_range_mm",
                 "retracting_range_mm", "take_up_smoothing_mm", "fit"}
LEGS = ("l1", "l2")
#: points per mm at which h (output_poly) is checked to increase over the stroke range
H_CHECK_POINTS_PER_MM = 20


def _table_lines(text: str) -> list[int]:
    """1-based line of each `[[actuator]]` header, in file order (for errors that point into the file)."""
    return [i + 1 for i, line in enumerate(text.splitlines()) if re.match(r"\s*\[\[\s*actuator\s*\]\]", line)]


def _key_line(text: str, table_line: int | None, key: str) -> int | None:
    """The line of `key = ...` inside the table that starts at table_line (None when not found)."""
    if table_line is None:
        return None
    lines = text.splitlines()
    for i in range(table_line, len(lines)):
        if re.match(r"\s*\[", lines[i]):
            break
        if re.match(rf"\s*{re.escape(key)}\s*=", lines[i]):
            return i + 1
    return table_line


class _Located:
    """Raise InputError for one actuator table with the line of the offending key."""

    def __init__(self, path: Path, text: str, index: int):
        self.path, self.text = path, text
        heads = _table_lines(text)
        self.head = heads[index] if index < len(heads) else None
        self.where = f"actuator[{index}]"

    def error(self, key: str, message: str) -> InputError:
        return InputError(self.path, message, line=_key_line(self.text, self.head, key), field=f"{self.where}.{key}")


def _with_line(exc: InputError, loc: _Located) -> InputError:
    """The same error as TableReader raised (file, key, message), with the line of the key added."""
    key = (exc.field or "").removeprefix(loc.where + ".").split("[")[0]
    prefix = exc.path + (f":{exc.line}" if exc.line is not None else "") + (f": field '{exc.field}'" if exc.field else "")
    message = str(exc)[len(prefix) + 2:]
    return InputError(loc.path, message, line=_key_line(loc.text, loc.head, key), field=exc.field)


def _range(t: TableReader, loc: _Located, key: str) -> tuple[float, float]:
    lo, hi = t.numbers(key, length=2)
    if not lo <= hi:
        raise loc.error(key, f"expected [min, max] with min <= max, got [{lo}, {hi}]")
    return lo, hi


def _one(path: Path, text: str, index: int, item: Any) -> ActuatorHysteresis:
    loc = _Located(path, text, index)
    t = TableReader(path, item, loc.where)
    try:
        t.reject_unknown(ACTUATOR_KEYS)
        leg = t.string("leg")
        gain = t.number("gain", positive=True)
        widths = t.numbers("play_widths_mm", min_length=0)
        weights = t.numbers("play_weights", min_length=0)
        home = t.string("home_from")
        poly = t.numbers("output_poly", min_length=2)
        ext, ret = _range(t, loc, "extending_range_mm"), _range(t, loc, "retracting_range_mm")
        smoothing = t.number("take_up_smoothing_mm") if t.has("take_up_smoothing_mm") else 0.0
        fit = t.raw("fit") if t.has("fit") else {}
    except InputError as exc:
        raise _with_line(exc, loc) from None
    if leg not in LEGS:
        raise loc.error("leg", f"unknown leg {leg!r} (expected l1 or l2)")
    if len(widths) != len(weights):
        raise loc.error("play_weights", f"{len(weights)} weights for {len(widths)} play widths (must be equal)")
    if any(w <= 0 for w in widths) or any(b <= a for a, b in zip(widths, widths[1:])):
        raise loc.error("play_widths_mm", f"play widths must be > 0 and strictly increasing, got {list(widths)}")
    if any(w < 0 for w in weights):
        raise loc.error("play_weights", f"play weights must be >= 0, got {list(weights)}")
    if home not in HOME_SIGN:
        raise loc.error("home_from", f"expected 'below' or 'above', got {home!r}")
    if smoothing < 0:
        raise loc.error("take_up_smoothing_mm", f"must be >= 0, got {smoothing}")
    if not isinstance(fit, dict):
        raise loc.error("fit", "expected a table")
    try:
        op = PIOperator(gain, widths, weights, home)  # type: ignore[arg-type]
        act = ActuatorHysteresis(leg, op, poly, ext, ret, smoothing, fit)
    except HysteresisError as exc:
        raise loc.error("gain", str(exc)) from None
    lo, hi = act.stroke_range_mm
    v = np.linspace(lo, hi, max(2, int((hi - lo) * H_CHECK_POINTS_PER_MM) + 1))
    slope = np.polyval(np.polyder(np.asarray(poly, dtype=float)), v)
    if np.any(slope <= 0):
        where = float(v[int(np.argmax(slope <= 0))])
        raise loc.error("output_poly", f"h must increase over the stroke range [{lo:g}, {hi:g}] mm; its slope is "
                        f"{float(slope.min()):.4g} at {where:g} mm")
    return act


def parse_actuators(path: Path, text: str, items: Any) -> tuple[ActuatorHysteresis, ...]:
    """The [[actuator]] array of a schema-2 file: exactly one per leg, returned in the order l1, l2."""
    if not isinstance(items, list):
        raise InputError(path, "expected an array of tables [[actuator]]", field="actuator")
    acts = [_one(path, text, i, item) for i, item in enumerate(items)]
    heads = _table_lines(text)
    for leg in LEGS:
        found = [i for i, a in enumerate(acts) if a.leg == leg]
        if len(found) != 1:
            line = heads[found[1]] if len(found) > 1 and len(heads) > found[1] else None
            what = "missing" if not found else "given more than once"
            raise InputError(path, f"[[actuator]] for leg {leg} is {what}", line=line, field="actuator")
    return tuple(sorted(acts, key=lambda a: LEGS.index(a.leg)))


def actuator_to_doc(act: ActuatorHysteresis) -> dict[str, Any]:
    """One [[actuator]] table, keys in the contract's order (tomli_w keeps insertion order)."""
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
