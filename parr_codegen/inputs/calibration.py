"""Calibration file: one length-error polynomial per motion and branch (eqs. 13-18), each with its domain.

Schema "parr-calibration/1" holds only those (the paper model). Schema "parr-calibration/2" (model = "actuator")
holds them too, fitted on the rows moving away from neutral so that parr_ik_dopl/inev keep working, plus one
[[actuator]] table per leg: the direction-aware Prandtl-Ishlinskii model (inputs/actuator.py).

The same format is written by `parr-codegen calibrate` and read by `parr-codegen generate`.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from parr_codegen.errors import InputError
from parr_codegen.inputs.robot import Robot, load_robot
from parr_codegen.inputs.actuator import actuator_to_doc, parse_actuators
from parr_codegen.inputs.plausible import check_actuator
from parr_codegen.inputs.servo import SERVO, check_servo, parse_servo, servo_to_doc
from parr_codegen.inputs.tomlio import Origin, TableReader, dumps_toml, read_toml_located, sha256_hex, user_key
from parr_codegen.models.hysteresis import ActuatorHysteresis
from parr_codegen.inputs.uncertainty import check_uncertainty, parse_uncertainty, uncertainty_to_doc
from parr_codegen.models.paper import ErrorPolynomial, max_abs  # the paper's model, read from the file here
from parr_codegen.models.uncertainty import Uncertainty

CALIBRATION_SCHEMA = "parr-calibration/1"
#: the schema of a calibration that also carries one actuator model per leg ([[actuator]], inputs/actuator.py)
ACTUATOR_SCHEMA = "parr-calibration/2"
MODELS = ("paper", "actuator")
DEFAULT_CALIBRATION = Path(__file__).resolve().parent.parent / "data" / "calibration.toml"

MOTIONS = ("DO", "PL", "IN", "EV")
BRANCHES = ("l1", "l2")
#: which platform angle drives each motion, and the sign of that angle during it (docs/mathematics.md; misprint of section 4.2)
MOTION_AXIS = {"DO": "alpha", "PL": "alpha", "IN": "beta", "EV": "beta"}
MOTION_SIGN = {"DO": +1, "PL": -1, "IN": +1, "EV": -1}
#: the two motions of each single-axis exercise: (theta >= 0 piece, theta < 0 piece)
AXIS_MOTIONS = {"alpha": ("DO", "PL"), "beta": ("IN", "EV")}

#: the narrowest domain accepted, degrees: far below any encoder's resolution, and wider than the generated code's
#: angle step (2^-16 deg), so that every domain contains at least one input the firmware treats as inside it
MIN_DOMAIN_DEG = 1e-3

_POLY_KEYS = {"motion", "branch", "equation", "coefficients", "domain_deg", "domain_assumed", "note", "n_points", "fit"}


@dataclass(frozen=True)
class Calibration:
    polynomials: tuple[ErrorPolynomial, ...]
    description: str = ""
    source: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)
    source_name: str = "calibration.toml"
    sha256: str = ""
    #: direction-aware actuator models (one per leg, l1 then l2), empty for a paper-model calibration
    actuators: tuple[ActuatorHysteresis, ...] = ()
    #: the file and the line of each key (polynomials[i] is the file's polynomial[i]), for errors found later
    origin: Origin = field(default_factory=lambda: Origin(Path("calibration.toml")), compare=False, hash=False,
                           repr=False)
    #: the file's [[actuator]] index of each of actuators (they are kept in leg order); empty: the same order
    actuator_tables: tuple[int, ...] = field(default=(), compare=False, hash=False, repr=False)
    #: the bands of the commanded corrections (inputs/uncertainty.py); None in a file without [uncertainty]. Not
    #: part of content_id: it changes no command
    uncertainty: Uncertainty | None = field(default=None, compare=False, hash=False, repr=False)
    #: the AD/AB servo's model (inputs/servo.py; leg "servo", in degrees), None without one. Schema 2 only
    servo: ActuatorHysteresis | None = None

    @property
    def model(self) -> str:
        """'actuator' when the file carries PI actuator models, else 'paper' (per-motion polynomials only)."""
        return "actuator" if self.actuators else "paper"

    def key(self, p: ErrorPolynomial) -> str:
        """The polynomial's table in the file (0-based internal path; messages show it 1-based)."""
        index = next((i for i, q in enumerate(self.polynomials) if q is p), None)   # a copy-pasted twin is equal
        return f"polynomial[{self.polynomials.index(p) if index is None else index}]"

    def error(self, p: ErrorPolynomial, name: str, message: str) -> InputError:
        """An InputError at key `name` of polynomial p, naming its motion and branch as well."""
        return self.origin.error(f"{self.key(p)}.{name}", f"{p.motion} {p.branch}: {message}")

    def actuator_key(self, a: ActuatorHysteresis) -> str:
        """The actuator's table in the file (0-based internal path, as key() for a polynomial)."""
        index = next((i for i, q in enumerate(self.actuators) if q is a), None)
        index = self.actuators.index(a) if index is None else index
        return f"actuator[{self.actuator_tables[index] if self.actuator_tables else index}]"

    def actuator_error(self, a: ActuatorHysteresis, name: str, message: str) -> InputError:
        """An InputError at key `name` of actuator a's table (name "" is the table itself), or of [servo]."""
        table = SERVO if a.leg == SERVO else self.actuator_key(a)
        return self.origin.error(f"{table}.{name}" if name else table, message)

    def get(self, motion: str, branch: str) -> ErrorPolynomial:
        for p in self.polynomials:
            if p.motion == motion and p.branch == branch:
                return p
        raise KeyError((motion, branch))

    def correction(self, axis: str, branch: str, theta_deg: Any) -> Any:
        """dl of one branch for a single-axis motion, with the piece rule theta >= 0 -> DO/IN, < 0 -> PL/EV."""
        pos, neg = (self.get(m, branch) for m in AXIS_MOTIONS[axis])
        theta = np.asarray(theta_deg, dtype=float)
        return np.where(theta >= 0, pos(pos.clamp(theta)), neg(neg.clamp(theta)))

    def content_id(self) -> int:
        """A 32-bit identity of the calibration's content (not its formatting): CRC-32 of a canonical encoding."""
        blob = bytearray((ACTUATOR_SCHEMA if self.actuators else CALIBRATION_SCHEMA).encode())
        for p in sorted(self.polynomials, key=lambda q: (MOTIONS.index(q.motion), q.branch)):
            blob += f"|{p.motion}|{p.branch}|".encode()
            blob += struct.pack(f"<{len(p.coefficients) + 2}d", *p.coefficients, *p.domain_deg)
        for a in self.actuators + ((self.servo,) if self.servo is not None else ()):
            op = a.operator
            numbers = (op.gain, *op.widths, *op.weights, *a.output_poly, *a.extending_range_mm,
                       *a.retracting_range_mm, a.take_up_smoothing_mm)
            blob += f"|{a.leg}|{op.home_from}|{len(op.widths)}|{len(a.output_poly)}|".encode()
            blob += struct.pack(f"<{len(numbers)}d", *numbers)
        return zlib.crc32(bytes(blob)) & 0xFFFFFFFF


def _check_polynomial(cal: Calibration, p: ErrorPolynomial, robot: Robot) -> None:
    """One polynomial against the robot: a domain inside the MAW on its motion's side, a plausible correction."""
    lo, hi = p.domain_deg
    if not lo < hi:
        raise cal.error(p, "domain_deg", f"domain must satisfy min < max, got [{lo:g}, {hi:g}] deg")
    if hi - lo < MIN_DOMAIN_DEG:
        raise cal.error(p, "domain_deg", f"domain [{lo:g}, {hi:g}] deg is narrower than {MIN_DOMAIN_DEG:g} deg")
    sign, axis = MOTION_SIGN[p.motion], MOTION_AXIS[p.motion]
    if (sign > 0 and lo < 0) or (sign < 0 and hi > 0):
        side = ">= 0" if sign > 0 else "<= 0"
        raise cal.error(p, "domain_deg", f"{p.motion} angles are {side} ({axis}); domain [{lo:g}, {hi:g}] deg "
                                         "crosses neutral")
    m_lo, m_hi = robot.limit(axis)
    if lo < m_lo or hi > m_hi:
        raise cal.error(p, "domain_deg", f"domain [{lo:g}, {hi:g}] deg leaves the MAW of {axis}, [{m_lo:g}, "
                                         f"{m_hi:g}] deg ({robot.source_name}): a correction is never evaluated "
                                         "outside the workspace")
    limit = robot.actuator.max_correction_mm
    worst, at = max_abs(p, lo, hi)
    if not worst <= limit:
        raise cal.error(p, "coefficients", f"|dl| reaches {worst:g} mm at {at:g} deg inside the domain, more than "
                                           f"actuator.max_correction_mm = {limit:g} mm ({robot.source_name}): not a "
                                           "plausible length correction (the paper's stay below about 2 mm)")


def check_calibration(cal: Calibration, robot: Robot) -> None:
    """The semantic rules every command applies to a calibration (one place, so all accept and refuse alike).

    Each polynomial: min < max, at least MIN_DOMAIN_DEG wide, on its motion's side of neutral (DO/IN >= 0,
    PL/EV <= 0; touching 0 is allowed), inside the robot's MAW of its axis (inclusive), and |dl| at most the
    robot's actuator.max_correction_mm over the domain. Each motion: l1 and l2 share one domain (the firmware has
    one per motion). Every motion/branch pair once. Each actuator model: plausible against the same robot
    (inputs/plausible.py: play widths, overall slope, h increasing, largest correction). A violation is an
    InputError naming the file, the line and the key.
    """
    seen: dict[tuple[str, str], ErrorPolynomial] = {}
    for p in cal.polynomials:
        if (p.motion, p.branch) in seen:
            first = cal.key(seen[(p.motion, p.branch)])
            raise cal.error(p, "branch", f"given more than once (first as {user_key(first)})")
        seen[(p.motion, p.branch)] = p
        _check_polynomial(cal, p, robot)
    for m in MOTIONS:
        for b in BRANCHES:
            if (m, b) not in seen:
                raise cal.origin.error("polynomial", f"the polynomial for motion {m}, branch {b} is missing")
    for m in MOTIONS:
        p1, p2 = cal.get(m, "l1"), cal.get(m, "l2")
        if p1.domain_deg != p2.domain_deg:
            later, other = (p2, p1) if cal.polynomials.index(p2) > cal.polynomials.index(p1) else (p1, p2)
            line = cal.origin.line(f"{cal.key(other)}.domain_deg")
            raise cal.error(later, "domain_deg", f"domain [{later.domain_deg[0]:g}, {later.domain_deg[1]:g}] deg "
                            f"differs from {m} {other.branch}'s [{other.domain_deg[0]:g}, {other.domain_deg[1]:g}] "
                            f"deg ({user_key(cal.key(other))}.domain_deg{f', line {line}' if line else ''}): the "
                            "firmware has one domain per motion, give l1 and l2 the same one")
    for a in cal.actuators:
        check_actuator(a, robot, lambda name, message, a=a: cal.actuator_error(a, name, message))
    if cal.servo is not None:
        check_servo(cal.servo, robot, lambda name, message: cal.actuator_error(cal.servo, name, message))
    if cal.uncertainty is not None:
        check_uncertainty(cal.uncertainty, {m: cal.get(m, "l1").domain_deg for m in MOTIONS},
                          robot.actuator.max_correction_mm, cal.origin.error)


def load_calibration(path: str | Path = DEFAULT_CALIBRATION, robot: Robot | None = None) -> Calibration:
    """Load and validate against a robot (the bundled one when None): structure here, semantics in
    check_calibration. Every command loads its calibration through this function with its --robot."""
    p = Path(path)
    doc, raw, origin = read_toml_located(p)
    root = TableReader(p, doc, origin=origin)
    schema = root.string("schema")
    if schema not in (CALIBRATION_SCHEMA, ACTUATOR_SCHEMA):
        raise root.error("schema", f"unsupported schema {schema!r} (expected {CALIBRATION_SCHEMA!r} or "
                         f"{ACTUATOR_SCHEMA!r})")
    actuator_file = schema == ACTUATOR_SCHEMA
    root.reject_unknown({"schema", "description", "source", "polynomial", "uncertainty"}
                        | ({"model", "actuator", SERVO} if actuator_file else set()))
    if actuator_file and root.string("model") != "actuator":
        raise root.error("model", f"schema {ACTUATOR_SCHEMA!r} needs model = \"actuator\", got {root.string('model')!r}")
    items = root.raw("polynomial")
    if not isinstance(items, list):
        raise root.error("polynomial", "expected an array of tables [[polynomial]]")
    polys: list[ErrorPolynomial] = []
    for i, item in enumerate(items):
        t = TableReader(p, item, f"polynomial[{i}]", origin)
        t.reject_unknown(_POLY_KEYS)
        motion, branch = t.string("motion"), t.string("branch")
        if motion not in MOTIONS:
            raise t.error("motion", f"unknown motion {motion!r} (expected one of {', '.join(MOTIONS)})")
        if branch not in BRANCHES:
            raise t.error("branch", f"unknown branch {branch!r} (expected l1 or l2)")
        coeffs = t.numbers("coefficients", min_length=1)
        domain = t.numbers("domain_deg", length=2)
        n_points = t.integer("n_points", minimum=1) if t.has("n_points") else None
        fit = t.raw("fit") if t.has("fit") else {}
        if not isinstance(fit, dict):
            raise t.error("fit", "expected a table")
        polys.append(ErrorPolynomial(motion, branch, coeffs, (domain[0], domain[1]), t.boolean("domain_assumed", False),
                                     t.string("equation", ""), t.string("note", ""), n_points, fit))
    source = root.raw("source") if root.has("source") else {}
    if not isinstance(source, dict):
        raise root.error("source", "expected a table")
    actuators, tables = parse_actuators(root, "actuator") if actuator_file else ((), ())
    cal = Calibration(tuple(polys), root.string("description", ""), source, p.name, sha256_hex(raw), actuators,
                      origin=origin, actuator_tables=tables, uncertainty=parse_uncertainty(root),
                      servo=parse_servo(root) if actuator_file else None)
    check_calibration(cal, robot if robot is not None else load_robot())
    return cal


def calibration_to_toml(cal: Calibration, header_comment: str = "") -> str:
    """Serialise deterministically (key order fixed, no timestamps): what `calibrate` writes."""
    doc: dict[str, Any] = {"schema": ACTUATOR_SCHEMA if cal.actuators else CALIBRATION_SCHEMA}
    if cal.actuators:
        doc["model"] = "actuator"
    doc |= {"description": cal.description, "source": dict(cal.source)}
    polys = []
    for q in cal.polynomials:
        item: dict[str, Any] = {"motion": q.motion, "branch": q.branch}
        if q.equation:
            item["equation"] = q.equation
        item["coefficients"] = [float(c) for c in q.coefficients]
        item["domain_deg"] = [float(q.domain_deg[0]), float(q.domain_deg[1])]
        item["domain_assumed"] = q.domain_assumed
        if q.note:
            item["note"] = q.note
        if q.n_points is not None:
            item["n_points"] = q.n_points
        if q.fit:
            item["fit"] = q.fit
        polys.append(item)
    doc["polynomial"] = polys
    if cal.actuators:
        doc["actuator"] = [actuator_to_doc(a) for a in cal.actuators]
    if cal.servo is not None:
        doc["servo"] = servo_to_doc(cal.servo)
    if cal.uncertainty is not None:
        doc["uncertainty"] = uncertainty_to_doc(cal.uncertainty)
    text = dumps_toml(doc)
    prefix = "".join(f"# {line}\n" if line else "#\n" for line in header_comment.splitlines())
    return prefix + text
