"""The `[servo]` table of a schema-2 calibration file: the AD/AB servo's Prandtl-Ishlinskii model, in degrees.

Why the same model as a leg's: the servo turns the platform about Z through a gear train, whose lost motion and
gain error are what a screw's are, in degrees instead of millimetres: gamma = h(P[servo command]), every
quantity in degrees from home (models/hysteresis.py). It is read into an ActuatorHysteresis whose `leg` is
"servo" and whose ranges are the identified gamma ranges while gamma increased and decreased, so that the
plausibility rules, the float reference and the generator's lowering are the legs' own, with the servo's units.

Optional: a file without it has no servo model, and parr_ik_track's *servo equals gamma.
"""

from __future__ import annotations

from typing import Any

from parr_codegen.inputs.plausible import ModelLimits, check_actuator
from parr_codegen.inputs.robot import Robot
from parr_codegen.inputs.tomlio import TableReader
from parr_codegen.inputs.actuator import fit_table, operator_fields, range_pair
from parr_codegen.models.hysteresis import ActuatorHysteresis, HysteresisError, PIOperator

SERVO = "servo"
SERVO_KEYS = {"gain", "play_widths_deg", "play_weights", "home_from", "output_poly", "increasing_range_deg",
              "decreasing_range_deg", "fit"}


def servo_limits(robot: Robot) -> ModelLimits:
    """The servo model's plausibility limits: the robot file's [servo] max_correction_deg and operator_slope."""
    return ModelLimits(robot.servo.max_correction_deg, robot.servo.operator_slope, "deg", "play_widths_deg",
                       "servo.max_correction_deg", "servo.operator_slope", robot.source_name, what="angle",
                       typo_hint="a width typed in arcminutes is 60x its value in degrees")


def parse_servo(root: TableReader, key: str = SERVO) -> ActuatorHysteresis | None:
    """The [servo] table, or None without one. Structure only: check_servo judges plausibility."""
    if not root.has(key):
        return None
    item = root.raw(key)
    if not isinstance(item, dict):
        raise root.error(key, "expected a table [servo]")
    t = TableReader(root.path, item, root.key(key), root.origin)
    t.reject_unknown(SERVO_KEYS)
    gain, widths, weights, home, poly = operator_fields(t, "play_widths_deg")
    inc, dec = range_pair(t, "increasing_range_deg"), range_pair(t, "decreasing_range_deg")
    fit = fit_table(t)
    try:
        op = PIOperator(gain, widths, weights, home)  # type: ignore[arg-type]
        return ActuatorHysteresis(SERVO, op, poly, inc, dec, 0.0, fit)
    except HysteresisError as exc:
        raise t.error("gain", str(exc)) from None


def check_servo(servo: ActuatorHysteresis, robot: Robot, error: Any) -> None:
    """The legs' plausibility rules with the robot's servo limits, and an identified range inside the MAW of gamma.
    error(key, message) locates a key below [servo]."""
    g_lo, g_hi = robot.limit("gamma")
    for key, (lo, hi) in (("increasing_range_deg", servo.extending_range_mm),
                          ("decreasing_range_deg", servo.retracting_range_mm)):
        if lo < g_lo or hi > g_hi:
            raise error(key, f"servo: identified range [{lo:g}, {hi:g}] deg leaves the MAW of gamma, [{g_lo:g}, "
                             f"{g_hi:g}] deg ({robot.source_name})")
    check_actuator(servo, robot, error, servo_limits(robot))


def servo_to_doc(servo: ActuatorHysteresis) -> dict[str, Any]:
    """The [servo] table, keys in the reader's order."""
    op = servo.operator
    doc: dict[str, Any] = {
        "gain": float(op.gain),
        "play_widths_deg": [float(w) for w in op.widths],
        "play_weights": [float(w) for w in op.weights],
        "home_from": op.home_from,
        "output_poly": [float(c) for c in servo.output_poly],
        "increasing_range_deg": [float(x) for x in servo.extending_range_mm],
        "decreasing_range_deg": [float(x) for x in servo.retracting_range_mm],
    }
    if servo.fit:
        doc["fit"] = servo.fit
    return doc
