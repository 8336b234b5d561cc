"""The fixed-point backend: integer-only C99, every op of the lowered design one statement with its proof.

Each op is spelled by its kind's row of fixedpoint.ops (the table the bit-exact model evaluates); a function's
pieces become a binary decision tree on its selector argument.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

from parr_codegen import api
from parr_codegen.codegen.backend import Backend
from parr_codegen.fixedpoint.design import FunctionIR, Lowered, Piece
from parr_codegen.errors import GenerationError
from parr_codegen.fixedpoint.ops import RULES, Kind, Op, c_int
from parr_codegen.fixedpoint.segments import SegmentTable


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
    rows: list[dict[str, Any]] = [{"name": o.name, "expr": op_expression(o), "comment": op_comment(o, fracs),
                                   "lo_q": o.range_q[0], "hi_q": o.range_q[1]}
                                  for o in ops if RULES[o.kind].c_expression is not None]
    width = max((len(r["name"]) + len(r["expr"]) for r in rows), default=0)
    for r in rows:
        r["pad"] = width - len(r["name"]) - len(r["expr"])
    return rows


def ops_summary(ops: tuple[Op, ...]) -> str:
    counts = Counter(RULES[o.kind].family for o in ops if o.kind is not Kind.INPUT)
    return ", ".join(f"{counts[k]} {k}" for k in ("mul", "add", "scale", "table") if counts[k])


def _nm(mm: float) -> int:
    return math.ceil(mm * 1e6)


def reach_test(piece: Piece) -> list[str]:
    """The C condition that refuses a length outside the actuators' reach, one output's tests a line ([] when
    none can leave it); the template joins the lines with ||."""
    lo, hi = api.REACH_MACROS
    return [" || ".join(t for t, side in ((f"({c.output} < {lo})", c.below), (f"({c.output} > {hi})", c.above))
                        if side) for c in piece.reach]


def piece_view(piece: Piece) -> dict[str, Any]:
    kernels = [f"{k.function}: degree {k.degree}, approx. error {k.approx_error:.2g}" + (f" {k.unit}" if k.unit else "")
               for k in piece.kernels]
    inside = [o for o in dict.fromkeys(piece.outputs) if o not in {c.output for c in piece.reach}]
    return {"title": piece.label, "kernels": kernels, "ops": ops_view(piece.ops), "ops_summary": ops_summary(piece.ops),
            "bound_nm": _nm(piece.bound), "out0": piece.outputs[0], "out1": piece.outputs[1],
            "status": piece.status.c_name, "reach": reach_test(piece), "reach_status": api.Status.OUT_OF_REACH.c_name,
            "reach_proven": ", ".join(inside)}


def _tree(fn: FunctionIR, pieces: tuple[Piece, ...], angle_frac: int) -> dict[str, Any]:
    if len(pieces) == 1:
        return {"leaf": True, "piece": piece_view(pieces[0])}
    mid = len(pieces) // 2
    t = pieces[mid - 1].hi_q
    return {"leaf": False, "arg": fn.selector, "threshold": c_int(t),
            "threshold_comment": f"{t * 2.0 ** -angle_frac:.6f} deg",
            "left": _tree(fn, pieces[:mid], angle_frac), "right": _tree(fn, pieces[mid:], angle_frac)}


def extra_pieces(low: Lowered) -> list[Piece]:
    """The pieces of the integer functions outside low.functions that this backend emits: the rates family's."""
    return [rd.piece for rd in low.rates]


def tables_view(low: Lowered) -> list[dict[str, Any]]:
    """Every table the functions read, once (a kernel shared by several functions shares its table)."""
    seen: dict[str, SegmentTable] = {}
    for piece in [p for fn in low.functions for p in fn.pieces] + extra_pieces(low):
        for t in piece.tables:
            if seen.setdefault(t.name, t) != t:
                raise GenerationError(f"two different tables named {t.name}")
    out = []
    for t in seen.values():
        rows, unit = [], f" {t.unit}" if t.unit else ""
        for j, row in enumerate(t.rows):
            lo, hi = t.segment_inputs(j)
            rows.append({"ints": ", ".join(c_int(c, f"{t.name}[{j}]") for c in row),
                         "comment": f"raw input {lo}..{hi}, approx. error <= {t.errors[j]:.2g}{unit}"})
        fracs = ", ".join(f"Q{f}" for f in t.coefficient_fracs())
        out.append({"name": t.name, "n": t.n_segments, "m": t.degree + 1, "rows": rows, "bytes": t.nbytes,
                    "doc": f"{t.label}: {t.n_segments} segments of degree {t.degree}, each 2^{t.shift} input "
                           f"values (Q{t.in_frac}) from {t.base_q}; coefficients c0..c{t.degree} in {fracs}; "
                           f"{t.nbytes} B of flash; approx. error <= {t.bound:.2g}{unit} (largest segment)"})
    return out


#: the static helpers of the generated C, each with the helpers it calls: the rounding rule's helpers
#: (templates/_runtime.c.j2, emitted when used), the segment-table helpers (templates/_tables.c.j2, with the tables)
#: and parr_floor64 (templates/_track.c.j2, with the actuator model's track)
HELPERS = {"parr_s32": (), "parr_mulhi": ("parr_s32",), "parr_sqhi": ("parr_s32",), "parr_mullo": ("parr_s32",),
           "parr_asr": (), "parr_seg_index": ("parr_s32",), "parr_seg_local": ("parr_s32",),
           "parr_floor64": ("parr_s32",)}

#: the helpers that the track template's own C calls (not an op's expression), by calibration model
TRACK_TEMPLATE_CALLS = {"actuator": ("parr_floor64",), "paper": ()}


def helpers_used(low: Lowered, *, functions: bool = True) -> list[str]:
    """The helpers the emitted C calls (and theirs): only those are emitted (clang: no unused function).

    functions=False counts parr_ik_track's own code only (a float backend emits just that part in integers)."""
    ops = [op for p in [p for fn in low.functions for p in fn.pieces] + extra_pieces(low) for op in p.ops] \
        if functions else []
    calls: set[str] = set()
    if low.track is not None:
        ops += [op for ch in low.track.channels for op in ch.kernel_ops]
        calls.update(TRACK_TEMPLATE_CALLS[low.track.model])
    exprs = [op_expression(op) for op in ops if RULES[op.kind].c_expression is not None]
    calls.update(h for h in HELPERS if any(f"{h}(" in e for e in exprs))
    return sorted(calls | {dep for h in calls for dep in HELPERS[h]})


def written_range_q(fn: FunctionIR, low: Lowered, index: int) -> tuple[int, int]:
    """The int32 range of len[index] whenever the function writes it: each piece's proven range of that output,
    cut to the actuators' reach where the piece tests it (a piece without a test is proven inside)."""
    lo, hi = None, None
    for p in fn.pieces:
        op = next(o for o in p.ops if o.name == p.outputs[index])
        a, b = op.range_q
        if any(c.output == op.name for c in p.reach):
            a, b = max(a, low.reach_q[0]), min(b, low.reach_q[1])
        lo, hi = (a, b) if lo is None else (min(lo, a), max(hi, b))
    return lo, hi


def written_condition() -> str:
    """The ACSL premise "the function wrote len" (api.WRITTEN), for every contract's envelope clause."""
    return "(" + " || ".join(f"\\result == {st.c_name}" for st in api.WRITTEN) + ")"


def contract_view(fn: FunctionIR, low: Lowered) -> dict[str, Any]:
    """What the header's ACSL contract states: the MAW test, the statuses, each length's proven int32 range
    when written (inside the actuators' reach), and that a refused command leaves len untouched."""
    checks = [(api.limit_macro(a, "MIN"), a, api.limit_macro(a, "MAX")) for a in fn.args]
    outputs = []
    for i in range(2):
        lo, hi = written_range_q(fn, low, i)
        outputs.append({"index": i, "lo": lo, "hi": hi, "lo_mm": f"{lo * 2.0 ** -low.length_frac:.3f}",
                        "hi_mm": f"{hi * 2.0 ** -low.length_frac:.3f}"})
    statuses = sorted({p.status.c_name for p in fn.pieces} |
                      ({api.Status.OUT_OF_REACH.c_name} if any(p.reach for p in fn.pieces) else set()))
    return {"outside": " || ".join(f"{a} < {lo} || {hi} < {a}" for lo, a, hi in checks),
            "inside": " && ".join(f"{lo} <= {a} <= {hi}" for lo, a, hi in checks),
            "statuses": " || ".join(f"\\result == {st}" for st in statuses), "outputs": outputs,
            "written": written_condition(),
            "reach": api.Status.OUT_OF_REACH.c_name if any(p.reach for p in fn.pieces) else "",
            "outside_calibration": fn.api.outside_calibration,
            "proven_inside": all(low.reach_q[0] <= o["lo"] and o["hi"] <= low.reach_q[1] for o in outputs),
            "out_of_range": api.Status.OUT_OF_RANGE.c_name, "args": ", ".join(fn.args)}


class FixedBackend(Backend):
    name = "fixed"
    proven = True
    source_template = "parr_kinematics.c.j2"

    def function_view(self, fn: FunctionIR, low: Lowered) -> dict[str, Any]:
        all_ops = tuple(op for p in fn.pieces for op in p.ops)
        return {"ops_summary": ops_summary(all_ops) + (f" in all {len(fn.pieces)} pieces (one runs per call)"
                                                       if len(fn.pieces) > 1 else ""),
                "tree": _tree(fn, fn.pieces, low.angle_frac), "contract": contract_view(fn, low)}

    def view(self, low: Lowered) -> dict[str, Any]:
        tables = tables_view(low)
        return {"helpers": helpers_used(low), "tables": tables}


FIXED = FixedBackend()
