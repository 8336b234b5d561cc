"""Rendering: a thin view layer that computes every C name, constant and comment, then the jinja2 templates.

The templates under templates/ receive plain dicts and do no arithmetic. The renderer injects the provenance
banner (tool version, input names and sha256, "DO NOT EDIT") so no template repeats it.
"""

from __future__ import annotations

import hashlib
import math
from collections import Counter
from dataclasses import dataclass
from typing import Any

import jinja2

from parr_codegen import __version__, templating
from parr_codegen.codegen.lowering import domain_q
from parr_codegen.fixedpoint.design import FunctionIR, Lowered, Piece
from parr_codegen.errors import GenerationError
from parr_codegen.fixedpoint.ops import RULES, Kind, Op, c_int, fits_int32
from parr_codegen.fixedpoint.segments import SegmentTable
from parr_codegen.inputs.calibration import AXIS_MOTIONS, Calibration
from parr_codegen.inputs.robot import Robot
from parr_codegen.inputs.tomlio import Origin

HEADER = "parr_kinematics.h"
SOURCE = "parr_kinematics.c"

SIGNATURES = {
    "parr_ik": "parr_ik(int32_t alpha, int32_t beta, int32_t gamma, int32_t len[2])",
    "parr_ik_dopl": "parr_ik_dopl(int32_t alpha, int32_t len[2])",
    "parr_ik_inev": "parr_ik_inev(int32_t beta, int32_t len[2])",
}
DOCS = {
    "parr_ik": "Uncalibrated inverse kinematics, eqs. 4-5: l_i = |R_OM B_i - A_i| for any pose of the MAW.",
    "parr_ik_dopl": "Calibrated lengths in DO/PL (beta = gamma = 0), eqs. 19-20: l_i = |R_OM B_i - A_i| + dl(alpha), "
                    "dl from eq. 13 (alpha >= 0) or eq. 14 (alpha < 0).",
    "parr_ik_inev": "Calibrated lengths in IN/EV (alpha = gamma = 0), eqs. 21-22: l_i = |R_OM B_i - A_i| + dl_i(beta), "
                    "dl_i from eqs. 15/17 (beta >= 0) or eqs. 16/18 (beta < 0).",
}
METHODS = {
    "parr_ik": "sin/cos by polynomials in a normalised angle{phase}; l^2 = E +- O (eq. 4 squared, legs share E and O); "
               "sqrt by {sqrt} on the proven l^2 interval of the MAW.",
    "parr_ik_dopl": "geometry and calibration folded into one polynomial per piece, fitted at generation time.",
    "parr_ik_inev": "geometry and calibration folded into one polynomial per piece and branch, fitted at generation time.",
}


@dataclass(frozen=True)
class Provenance:
    """What the banner says about the inputs; never a date, an absolute path or anything of the environment."""

    robot_name: str
    robot_sha256: str
    calibration_name: str
    calibration_sha256: str
    command: str


def environment() -> jinja2.Environment:
    return templating.environment()


# ---------------------------------------------------------------- ops -> C

def op_expression(op: Op) -> str:
    """The op's C right-hand side, from its kind's row of fixedpoint.ops.RULES."""
    expr = RULES[op.kind].c_expression
    if expr is None:
        raise ValueError(f"{op.name}: a {op.kind.value} op is not a C statement")
    return expr(op)


def op_comment(op: Op, fracs: dict[str, int]) -> str:
    """Format, proven range and error of the op, its constant (a product's with the constant's own format)."""
    rule = RULES[op.kind]
    const = ""
    if rule.const_frac is not None:
        fc = rule.const_frac(op, fracs[op.a])
        const = f"c = {op.const * 2.0 ** -fc:.9g}" + (f" (Q{fc}); " if rule.family == "mul" else "; ")
    text = f"Q{op.frac}, [{op.lo:.6g}, {op.hi:.6g}], err <= {op.err:.3g}; {const}{op.comment}"
    return text.replace("*/", "* /")


def ops_view(ops: tuple[Op, ...]) -> list[dict[str, Any]]:
    fracs = {o.name: o.frac for o in ops}
    rows: list[dict[str, Any]] = [{"name": o.name, "expr": op_expression(o), "comment": op_comment(o, fracs)}
                                  for o in ops if RULES[o.kind].c_expression is not None]
    width = max((len(r["name"]) + len(r["expr"]) for r in rows), default=0)
    for r in rows:
        r["pad"] = width - len(r["name"]) - len(r["expr"])
    return rows


def ops_summary(ops: tuple[Op, ...]) -> str:
    counts = Counter(RULES[o.kind].family for o in ops if o.kind is not Kind.INPUT)
    return ", ".join(f"{counts[k]} {k}" for k in ("mul", "add", "scale", "table") if counts[k])


# ---------------------------------------------------------------- functions

def _nm(mm: float) -> int:
    return math.ceil(mm * 1e6)


def _piece_view(piece: Piece) -> dict[str, Any]:
    kernels = "; ".join(f"{k.function}: degree {k.degree}, approx. error {k.approx_error:.2g}"
                        + (f" {k.unit}" if k.unit else "") for k in piece.kernels)
    return {"title": f"{piece.label} — {kernels}", "ops": ops_view(piece.ops), "ops_summary": ops_summary(piece.ops),
            "bound_nm": _nm(piece.bound), "out0": piece.outputs[0], "out1": piece.outputs[1], "status": piece.status}


def _tree(fn: FunctionIR, pieces: tuple[Piece, ...], angle_frac: int) -> dict[str, Any]:
    if len(pieces) == 1:
        return {"leaf": True, "piece": _piece_view(pieces[0])}
    mid = len(pieces) // 2
    t = pieces[mid - 1].hi_q
    return {"leaf": False, "arg": fn.selector, "threshold": c_int(t),
            "threshold_comment": f"{t * 2.0 ** -angle_frac:.6f} deg",
            "left": _tree(fn, pieces[:mid], angle_frac), "right": _tree(fn, pieces[mid:], angle_frac)}


def _method(fn: FunctionIR) -> str:
    """How the function computes, as lowered (which kernels the passes chose)."""
    piece = fn.pieces[0]
    tables = [t for p in fn.pieces for t in p.tables]
    phased = [k.function for k in piece.kernels if k.phase]
    return METHODS[fn.name].format(
        phase=f" (of angle - phase where every (cos, sin) pair of E and O shares one: {', '.join(phased)})"
        if phased else "",
        sqrt=f"a table of {tables[0].n_segments} segments of degree {tables[0].degree} ({tables[0].nbytes} B of flash)"
        if tables else "one polynomial")


def function_view(fn: FunctionIR, low: Lowered) -> dict[str, Any]:
    all_ops = tuple(op for p in fn.pieces for op in p.ops)
    return {
        "name": fn.name, "signature": SIGNATURES[fn.name], "doc": DOCS[fn.name], "method": _method(fn),
        "bound_nm": _nm(fn.bound), "bound_macro": f"PARR_ERROR_BOUND_{fn.name[5:].upper()}_NM",
        "ops_summary": ops_summary(all_ops) + (f" in all {len(fn.pieces)} pieces (one runs per call)"
                                               if len(fn.pieces) > 1 else ""),
        "checks": [{"arg": a, "min": f"PARR_{a.upper()}_MIN", "max": f"PARR_{a.upper()}_MAX"} for a in fn.args],
        "tree": _tree(fn, fn.pieces, low.angle_frac),
    }


def tables_view(low: Lowered) -> list[dict[str, Any]]:
    """Every table the functions read, once (a kernel shared by several functions shares its table)."""
    seen: dict[str, SegmentTable] = {}
    for fn in low.functions:
        for piece in fn.pieces:
            for t in piece.tables:
                if seen.setdefault(t.name, t) != t:
                    raise GenerationError(f"two different tables named {t.name}")
    out = []
    for t in seen.values():
        rows = []
        for j, row in enumerate(t.rows):
            lo, hi = t.segment_inputs(j)
            rows.append({"ints": ", ".join(c_int(c, f"{t.name}[{j}]") for c in row),
                         "comment": f"raw input {lo}..{hi}, approx. error <= {t.errors[j]:.2g}"})
        fracs = ", ".join(f"Q{f}" for f in t.coefficient_fracs())
        out.append({"name": t.name, "n": t.n_segments, "m": t.degree + 1, "rows": rows, "bytes": t.nbytes,
                    "doc": f"{t.label}: {t.n_segments} segments of degree {t.degree}, each 2^{t.shift} input "
                           f"values (Q{t.in_frac}) from {t.base_q}; coefficients c0..c{t.degree} in {fracs}; "
                           f"{t.nbytes} B of flash; approx. error <= {t.bound:.2g} (largest segment)"})
    return out


def generation_id(texts_key: str) -> str:
    return "0x" + hashlib.sha256(texts_key.encode()).hexdigest()[:8] + "u"


def context(robot: Robot, cal: Calibration, low: Lowered, numeric: str) -> dict[str, Any]:
    af, lf = low.angle_frac, low.length_frac
    lsb = 2.0**-af
    limits = []
    def macro(name: str, value: int, origin: Origin, key: str, literal: bool = True) -> str | int:
        """A header constant computed from an input key: one that does not fit int32_t names that key."""
        try:
            return c_int(value, name) if literal else fits_int32(value, name)
        except GenerationError as exc:
            raise origin.error(key, str(exc)) from exc

    for ax in ("alpha", "beta", "gamma"):
        lo, hi = low.limits_q[ax]
        for end, q, k in (("MIN", lo, 0), ("MAX", hi, 1)):
            name = f"PARR_{ax.upper()}_{end}"
            limits.append({"name": name, "value": macro(name, q, robot.origin, f"limits_deg.{ax}[{k}]"),
                           "comment": f"{q * lsb:g} deg"})
    domains = []
    for motions in AXIS_MOTIONS.values():
        for motion in motions:
            p = cal.get(motion, "l1")
            q_lo, q_hi = domain_q(p.domain_deg)   # the same inputs the pieces treat as inside the domain
            note = " (assumed)" if p.domain_assumed else ""
            for end, q, k in (("MIN", q_lo, 0), ("MAX", q_hi, 1)):
                name = f"PARR_{motion}_DOMAIN_{end}"
                domains.append({"name": name, "value": macro(name, q, cal.origin, f"{cal.key(p)}.domain_deg[{k}]"),
                                "comment": f"{p.domain_deg[k]:g} deg{note}"})
    act = robot.actuator
    length_format = f"mm * 2^{lf}, the length format"
    funcs = [function_view(f, low) for f in low.functions]
    bound_detail = ", ".join(f"{f['name']} {f['bound_nm']} nm" for f in funcs)
    return {
        "version": __version__, "numeric": numeric, "calibration_id": f"0x{cal.content_id():08X}u",
        "angle_frac": af, "length_frac": lf, "l0_mm": f"{low.l0:.6f}",
        "l0": macro(f"PARR_L0 ({low.l0:g} {length_format})", low.l0_q, robot.origin, "geometry"),
        "proven": numeric == "fixed", "bound_nm": low.bound_nm, "bound_detail": bound_detail,
        "limits": limits, "domains": domains, "functions": funcs, "tables": tables_view(low),
        "pulses_per_step": macro("PARR_PULSES_PER_STEP", act.pulses_per_step, robot.origin, "actuator.pulses_per_step",
                                 literal=False),
        "mm_per_step": f"{act.mm_per_step:g}", "stroke_mm": f"{act.stroke_mm:g}",
        "step_length": macro(f"PARR_STEP_LENGTH ({act.mm_per_step:g} {length_format})",
                             round(act.mm_per_step * 2**lf), robot.origin, "actuator.mm_per_step"),
        "stroke_length": macro(f"PARR_STROKE_LENGTH ({act.stroke_mm:g} {length_format})",
                               round(act.stroke_mm * 2**lf), robot.origin, "actuator.stroke_mm"),
        "header": HEADER, "guard": "PARR_KINEMATICS_H",
    }


def banner(file_name: str, prov: Provenance, numeric: str, bound_nm: int | None) -> str:
    lines = [
        f"{file_name}: generated by parr-codegen {__version__}, numeric backend: {numeric}",
        f"DO NOT EDIT \u2014 regenerate with: {prov.command}",
        "Inputs:",
        f"  robot        {prov.robot_name}  sha256 {prov.robot_sha256}",
        f"  calibration  {prov.calibration_name}  sha256 {prov.calibration_sha256}",
    ]
    if bound_nm is not None:
        lines.append(f"Proven error bound over the MAW: {bound_nm} nm (PARR_ERROR_BOUND_NM).")
    return "/*\n" + "".join(f" * {ln}".rstrip() + "\n" for ln in lines) + " */\n"


def render(ctx: dict[str, Any], prov: Provenance, source_template: str) -> dict[str, str]:
    env = environment()
    ctx = dict(ctx)
    body_h = env.get_template("parr_kinematics.h.j2").render(ctx, generation_id="")
    gid = generation_id(prov.robot_sha256 + prov.calibration_sha256 + ctx["numeric"] + __version__ + body_h)
    ctx["generation_id"] = gid
    out = {}
    bound = ctx["bound_nm"] if ctx["proven"] else None
    for name, tmpl in ((HEADER, "parr_kinematics.h.j2"), (SOURCE, source_template)):
        text = env.get_template(tmpl).render(ctx)
        out[name] = banner(name, prov, ctx["numeric"], bound) + "\n" + text
    return out
