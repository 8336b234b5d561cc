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
import tomli_w

from parr_codegen.calibration.hysteresis import ActuatorHysteresis
from parr_codegen.errors import InputError
from parr_codegen.inputs.actuator import actuator_to_doc, parse_actuators
from parr_codegen.inputs.tomlio import TableReader, read_toml, sha256_hex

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

_POLY_KEYS = {"motion", "branch", "equation", "coefficients", "domain_deg", "domain_assumed", "note", "n_points", "fit"}


@dataclass(frozen=True)
class ErrorPolynomial:
    """dl(theta) in mm for theta in degrees, valid on domain_deg only."""

    motion: str
    branch: str
    coefficients: tuple[float, ...]          # highest power first, as in the paper
    domain_deg: tuple[float, float]
    domain_assumed: bool = False
    equation: str = ""
    note: str = ""
    n_points: int | None = None
    fit: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)

    @property
    def order(self) -> int:
        return len(self.coefficients) - 1

    def __call__(self, theta_deg: Any) -> Any:
        return np.polyval(np.asarray(self.coefficients, dtype=float), theta_deg)

    def clamp(self, theta_deg: Any) -> Any:
        """The angle at which the correction is evaluated: held at the nearer domain edge outside it."""
        lo, hi = self.domain_deg
        return np.clip(theta_deg, lo, hi)


@dataclass(frozen=True)
class Calibration:
    polynomials: tuple[ErrorPolynomial, ...]
    description: str = ""
    source: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)
    source_name: str = "calibration.toml"
    sha256: str = ""
    #: direction-aware actuator models (one per leg, l1 then l2), empty for a paper-model calibration
    actuators: tuple[ActuatorHysteresis, ...] = ()

    @property
    def model(self) -> str:
        """'actuator' when the file carries PI actuator models, else 'paper' (per-motion polynomials only)."""
        return "actuator" if self.actuators else "paper"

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
        for a in self.actuators:
            op = a.operator
            numbers = (op.gain, *op.widths, *op.weights, *a.output_poly, *a.extending_range_mm,
                       *a.retracting_range_mm, a.take_up_smoothing_mm)
            blob += f"|{a.leg}|{op.home_from}|{len(op.widths)}|{len(a.output_poly)}|".encode()
            blob += struct.pack(f"<{len(numbers)}d", *numbers)
        return zlib.crc32(bytes(blob)) & 0xFFFFFFFF


def _check_domain(path: Path, key: str, motion: str, domain: tuple[float, float]) -> None:
    lo, hi = domain
    if not lo < hi:
        raise InputError(path, f"domain must satisfy min < max, got [{lo}, {hi}]", field=key)
    sign = MOTION_SIGN[motion]
    if (sign > 0 and lo < 0) or (sign < 0 and hi > 0):
        side = ">= 0" if sign > 0 else "<= 0"
        raise InputError(path, f"{motion} angles are {side}; domain [{lo}, {hi}] crosses neutral", field=key)


def load_calibration(path: str | Path = DEFAULT_CALIBRATION) -> Calibration:
    """Load and validate; every motion/branch pair must appear exactly once."""
    p = Path(path)
    doc, raw = read_toml(p)
    root = TableReader(p, doc)
    schema = root.string("schema")
    if schema not in (CALIBRATION_SCHEMA, ACTUATOR_SCHEMA):
        raise InputError(p, f"unsupported schema {schema!r} (expected {CALIBRATION_SCHEMA!r} or {ACTUATOR_SCHEMA!r})",
                         field="schema")
    actuator_file = schema == ACTUATOR_SCHEMA
    root.reject_unknown({"schema", "description", "source", "polynomial"} | ({"model", "actuator"} if actuator_file else set()))
    if actuator_file:
        model = root.string("model")
        if model != "actuator":
            raise InputError(p, f"schema {ACTUATOR_SCHEMA!r} needs model = \"actuator\", got {model!r}", field="model")
    items = root.raw("polynomial")
    if not isinstance(items, list):
        raise InputError(p, "expected an array of tables [[polynomial]]", field="polynomial")
    polys: list[ErrorPolynomial] = []
    for i, item in enumerate(items):
        t = TableReader(p, item, f"polynomial[{i}]")
        t.reject_unknown(_POLY_KEYS)
        motion, branch = t.string("motion"), t.string("branch")
        if motion not in MOTIONS:
            raise InputError(p, f"unknown motion {motion!r} (expected one of {', '.join(MOTIONS)})", field=t.key("motion"))
        if branch not in BRANCHES:
            raise InputError(p, f"unknown branch {branch!r} (expected l1 or l2)", field=t.key("branch"))
        coeffs = t.numbers("coefficients", min_length=1)
        domain = t.numbers("domain_deg", length=2)
        _check_domain(p, t.key("domain_deg"), motion, (domain[0], domain[1]))
        n_points = t.integer("n_points", minimum=1) if t.has("n_points") else None
        fit = t.raw("fit") if t.has("fit") else {}
        if not isinstance(fit, dict):
            raise InputError(p, "expected a table", field=t.key("fit"))
        polys.append(ErrorPolynomial(motion, branch, coeffs, (domain[0], domain[1]), t.boolean("domain_assumed", False),
                                     t.string("equation", ""), t.string("note", ""), n_points, fit))
    seen = [(q.motion, q.branch) for q in polys]
    for m in MOTIONS:
        for b in BRANCHES:
            if seen.count((m, b)) != 1:
                what = "missing" if (m, b) not in seen else "given more than once"
                raise InputError(p, f"polynomial for motion {m}, branch {b} is {what}", field="polynomial")
    source = root.raw("source") if root.has("source") else {}
    if not isinstance(source, dict):
        raise InputError(p, "expected a table", field="source")
    actuators = parse_actuators(p, raw.decode("utf-8"), root.raw("actuator")) if actuator_file else ()
    return Calibration(tuple(polys), root.string("description", ""), source, p.name, sha256_hex(raw), actuators)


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
    text = tomli_w.dumps(doc)
    prefix = "".join(f"# {line}\n" if line else "#\n" for line in header_comment.splitlines())
    return prefix + text
