"""parr_jacobian's view for templates/_jacobian.{h,c}.j2: every name, constant and comment, from its design only."""

from __future__ import annotations

from typing import Any

from parr_codegen import api
from parr_codegen.codegen.fixed_backend import ops_view, piece_view
from parr_codegen.fixedpoint.design import Lowered
from parr_codegen.fixedpoint.jacobian_design import JacobianDesign
from parr_codegen.fixedpoint.ops import Op

#: the unit of PARR_ERROR_BOUND_JACOBIAN, stated in the header
BOUND_UNIT = "nm/deg"


def element_checks(jd: JacobianDesign) -> list[dict[str, Any]]:
    """Each element's proven int32 range when written, with its value in mm/deg."""
    out = []
    scale = 2.0**-jd.frac
    for i, row in enumerate(jd.jac):
        for k, name in enumerate(row):
            lo, hi = jd.range_q(i, k)
            out.append({"i": i, "k": k, "name": name, "lo": lo, "hi": hi, "axis": jd.api.angles[k],
                        "lo_text": f"{lo * scale:.4f}", "hi_text": f"{hi * scale:.4f}"})
    return out


def untouched(jd: JacobianDesign) -> str:
    """The ACSL clause "jac is as before the call", element by element (Eva evaluates no quantifier well)."""
    p = api.JACOBIAN_PARAM
    return " && ".join(f"{p}[{i}][{k}] == \\old({p}[{i}][{k}])" for i in range(len(jd.jac)) for k in range(len(jd.jac[0])))


def emission_order(jd: JacobianDesign) -> tuple[tuple[Op, ...], tuple[Op, ...]]:
    """(the ops parr_ik's lengths need, the rest): the C tests the reach between them, so a refused pose returns
    before any of the Jacobian's own work, and emits the rest element by element (each op just before the first
    element that needs it): shorter live ranges, fewer spills on the Cortex-M3. Any order of the ops that keeps
    their dependencies computes the same values; the model evaluates them in the design's order."""
    by_name = {op.name: op for op in jd.ops}
    done: dict[str, Op] = {}

    def visit(name: str) -> None:
        stack = [(name, False)]
        while stack:
            n, expanded = stack.pop()
            if not n or n in done:
                continue
            if expanded:
                done[n] = by_name[n]
                continue
            stack.append((n, True))
            stack.extend((d, False) for d in reversed(by_name[n].operands))

    for n in jd.piece.outputs:
        visit(n)
    first = tuple(done.values())
    for row in jd.jac:
        for n in row:
            visit(n)
    return first, tuple(done.values())[len(first):]


def jacobian_view(jd: JacobianDesign, low: Lowered) -> dict[str, Any]:
    entry = jd.api
    checks = [(api.limit_macro(a, "MIN"), a, api.limit_macro(a, "MAX")) for a in entry.angles]
    rows, cols = len(jd.jac), len(jd.jac[0])
    first, rest = emission_order(jd)
    rows_view = ops_view(first + rest)   # one view: an op's comment reads its operands' formats
    first_names = {op.name for op in first}
    return {
        "name": entry.name, "signature": entry.signature, "doc": entry.doc, "method": entry.method,
        "param": api.JACOBIAN_PARAM, "rows": rows, "cols": cols,
        "frac_macro": api.JACOBIAN_FRAC_MACRO, "frac": jd.frac, "full_scale": f"{jd.full_scale:g}",
        "bound_macro": entry.bound_macro, "bound": jd.bound_nm_per_deg, "bound_unit": BOUND_UNIT,
        "bound_share": f"{jd.bound / jd.full_scale:.2g}",
        "checks": [{"arg": a, "min": lo, "max": hi} for lo, a, hi in checks],
        "outside": " || ".join(f"{a} < {lo} || {hi} < {a}" for lo, a, hi in checks),
        "inside": " && ".join(f"{lo} <= {a} <= {hi}" for lo, a, hi in checks),
        "piece": piece_view(jd.piece), "elements": element_checks(jd), "untouched": untouched(jd),
        "lengths_ops": [r for r in rows_view if r["name"] in first_names],
        "rest_ops": [r for r in rows_view if r["name"] not in first_names],
        "reach": api.Status.OUT_OF_REACH.c_name if jd.piece.reach else "",
        "ok": api.Status.OK.c_name, "out_of_range": api.Status.OUT_OF_RANGE.c_name,
    }
