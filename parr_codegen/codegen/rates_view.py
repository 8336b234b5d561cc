"""The rates family's view for templates/_rates.c.j2 and its header parts (_jacobian.h.j2, _ik_rates.h.j2): every
name, constant and comment, from its design only."""

from __future__ import annotations

from typing import Any

from parr_codegen import api
from parr_codegen.codegen.fixed_backend import ops_view, piece_view
from parr_codegen.fixedpoint.design import Lowered
from parr_codegen.fixedpoint.ops import Op
from parr_codegen.fixedpoint.rates_design import RatesDesign

#: each function's header part
HEADERS = {"parr_jacobian": "_jacobian.h.j2", "parr_ik_rates": "_ik_rates.h.j2",
           "parr_joint_torques": "_joint_torques.h.j2"}


def written_checks(rd: RatesDesign, reach_q: tuple[int, int]) -> list[dict[str, Any]]:
    """Each written int32's proven range, with its value in the unit it stands for: a length the C tests against
    the actuators' reach lies in the reach too."""
    out = []
    tested = {c.output for c in rd.piece.reach}
    for w in rd.written:
        lo, hi = rd.op(w.op).range_q
        if w.op in tested:
            lo, hi = max(lo, reach_q[0]), min(hi, reach_q[1])
        scale = 2.0**-w.frac
        out.append({"lvalue": w.lvalue, "name": w.op, "what": w.what, "unit": w.unit, "lo": lo, "hi": hi,
                    "lo_text": f"{lo * scale:.4f}", "hi_text": f"{hi * scale:.4f}"})
    return out


def untouched(rd: RatesDesign) -> str:
    """The ACSL clause "every output is as before the call", element by element (Eva evaluates no quantifier well)."""
    return " && ".join(f"{w.lvalue} == \\old({w.lvalue})" for w in rd.written)


def emission_order(rd: RatesDesign) -> tuple[tuple[Op, ...], tuple[Op, ...]]:
    """(the ops parr_ik's lengths need, the rest): the C tests the reach between them, so a refused pose returns
    before any of the function's own work, and emits the rest output by output (each op just before the first
    output that needs it): shorter live ranges, fewer spills on the Cortex-M3. Any order of the ops that keeps
    their dependencies computes the same values; the model evaluates them in the design's order."""
    by_name = {op.name: op for op in rd.ops}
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

    for n in rd.piece.outputs:
        visit(n)
    first = tuple(done.values())
    for n in rd.bounded:
        visit(n)
    return first, tuple(done.values())[len(first):]


def _arg_checks(rd: RatesDesign, by_core: bool = False) -> list[tuple[str, str, str]]:
    """(low limit, argument, high limit) of every argument the C tests first: the angles, then the others (rates,
    forces). by_core: only the others, by the names of their local copies (the core a function calls tests the
    angles: parr_ik_rates' call of parr_jacobian's; an array input is copied once and its copies tested, so the
    values tested are the values used even if the caller's array changes); otherwise as the contract reads them
    (force[0])."""
    angles = [] if by_core else [(api.limit_macro(a, "MIN"), a, api.limit_macro(a, "MAX")) for a in rd.api.angles]
    return angles + [(f"-{a.macro}", a.name if by_core else a.reads, a.macro) for a in rd.args]


def limit_view(rd: RatesDesign) -> dict[str, Any] | None:
    lim = rd.limit
    if lim is None:
        return None
    scale = 2.0**-rd.frac
    return {"test": " ||\n        ".join(f"({n} > {lim.test_q}) || ({n} < -{lim.test_q})" for n in lim.ops),
            "test_q": lim.test_q, "test_text": f"{lim.test_q * scale:.6f}", "macro": lim.macro,
            "limit_q": lim.limit_q, "status": lim.status.c_name,
            "ensures": [f"-{lim.test_q} <= {w.lvalue} <= {lim.test_q}" for w in rd.written if w.op in lim.ops]}


#: the longest declaration line; a longer one continues its parameters under the first
SIGNATURE_WIDTH = 116


def wrapped_signature(entry: api.Function, prefix: str) -> str:
    """`prefix name(params)` with its parameters continued under the first one past SIGNATURE_WIDTH columns."""
    head = f"{prefix}{entry.name}("
    lines, line = [], head
    for k, p in enumerate(entry.params):
        piece = p + (", " if k < len(entry.params) - 1 else ")")
        if len(line) + len(piece.rstrip()) > SIGNATURE_WIDTH and line.strip() != head.strip():
            lines.append(line.rstrip())
            line = " " * len(head)
        line += piece
    return "\n".join(lines + [line])


#: the local arrays a function reads its callees' results from (parr_ik_rates: parr_ik's lengths, parr_jacobian's J)
CORE_LEN, CORE_JAC = "core_len", "core_jac"


def cheap_in(lo: int, hi: int) -> int:
    """A value in [lo, hi] that the Cortex-M3 loads in one instruction (an 8-bit value shifted, or its negation):
    0 when the range holds it, else the one with the fewest significant bits, smallest first."""
    if lo <= 0 <= hi:
        return 0
    for width in range(1, 9):   # candidates m 2^k with 2^(width-1) <= m < 2^width, by increasing width
        for k in range(31):
            for m in range(1 << (width - 1), 1 << width):
                v = m << k
                if v > 2**31:
                    break
                for c in (v, -v):
                    if lo <= c <= hi:
                        return c
    return lo


def core_view(rd: RatesDesign, low: Lowered) -> dict[str, Any]:
    """What a function that calls others for its first ops reads from them (parr_ik_rates: parr_ik's lengths and
    parr_jacobian's elements, one copy of their code in flash), each as a named int32.

    Eva's intervals cannot carry "PARR_OK ==> written" across the calls, so what the arrays hold before the calls is
    joined with what the calls write: it must be initialised, and a length (written as it is read, and asserted in
    its range) starts inside its range (cheap_in: a start the M3 loads in one instruction). J's elements only
    enter products whose proven ranges hold 0 too: they start at 0 and are not asserted again on reading. A
    refused call returns before any read."""
    provider = low.rate_design(rd.core)
    assert provider is not None
    lengths = provider.piece.outputs
    with_len = any(w.op in lengths for w in rd.written)   # parr_ik_rates writes len; parr_joint_torques does not
    reads = [{"name": lengths[i], "expr": f"{CORE_LEN}[{i}]"} for i in range(api.N_OUTPUTS)] if with_len else []
    for r in reads:   # written as read: inside the actuators' reach too (parr_ik's test), as the contract says
        lo, hi = provider.op(r["name"]).range_q
        r["lo_q"], r["hi_q"] = max(lo, low.reach_q[0]), min(hi, low.reach_q[1])
    reads += [{"name": w.op, "expr": w.lvalue.replace(api.JACOBIAN_PARAM, CORE_JAC, 1), "lo_q": None, "hi_q": None}
              for w in provider.written]
    return {"jacobian": provider.name, "ik": api.FUNCTIONS[0].name if with_len else "", "len": CORE_LEN,
            "jac": CORE_JAC,
            "shape": f"[{len(provider.jac)}][{len(provider.jac[0])}]", "reads": reads, "args": ", ".join(rd.api.angles),
            "init": [{"lvalue": r["expr"], "value": cheap_in(r["lo_q"], r["hi_q"]) if r["lo_q"] is not None else 0}
                     for r in reads]}


def rates_view(rd: RatesDesign, low: Lowered) -> dict[str, Any]:
    entry = rd.api
    checks = _arg_checks(rd)
    first, rest = emission_order(rd)
    if rd.core:   # the core computes its ops: only the rest is this function's
        first, rest = (), tuple(op for op in rest if op.name not in set(rd.core_ops))
    rows_view = ops_view(first + rest)   # one view: an op's comment reads its operands' formats
    first_names = {op.name for op in first}
    reach = api.Status.OUT_OF_REACH.c_name if rd.piece.reach else ""
    limit = limit_view(rd)
    results = [api.Status.OK.c_name, *([reach] if reach else []), *([limit["status"]] if limit else [])]
    written = written_checks(rd, low.reach_q)
    return {
        "name": entry.name, "header": HEADERS[entry.name], "signature": entry.signature,
        "definition": wrapped_signature(entry, "PARR_OUT_OF_LINE parr_status_t "),
        "declaration": wrapped_signature(entry, "parr_status_t "), "doc": entry.doc, "method": entry.method,
        "param": api.JACOBIAN_PARAM, "rows": api.JACOBIAN_SHAPE[0], "cols": api.JACOBIAN_SHAPE[1],
        "frac_macro": api.JACOBIAN_FRAC_MACRO, "frac": rd.frac, "full_scale": f"{rd.full_scale:g}",
        "bound_macro": entry.bound_macro, "bound": rd.bound_value, "bound_unit": rd.bound_unit,
        "bound_share": f"{rd.bound / rd.full_scale:.2g}",
        "checks": [{"arg": a, "min": lo, "max": hi} for lo, a, hi in _arg_checks(rd, bool(rd.core))],
        "outside": " || ".join(f"{a} < {lo} || {hi} < {a}" for lo, a, hi in checks),
        "inside": " && ".join(f"{lo} <= {a} <= {hi}" for lo, a, hi in checks),
        "piece": piece_view(rd.piece), "written": written, "untouched": untouched(rd),
        "lengths_ops": [r for r in rows_view if r["name"] in first_names],
        "rest_ops": [r for r in rows_view if r["name"] not in first_names],
        "reach": reach, "results": " || ".join(f"\\result == {s}" for s in results), "limit": limit,
        "written_results": " || ".join(f"\\result == {s}" for s in [api.Status.OK.c_name]
                                       + ([limit["status"]] if limit else [])),
        "ok": api.Status.OK.c_name, "out_of_range": api.Status.OUT_OF_RANGE.c_name,
        "out_param": api.OUT_PARAM, "rate_param": api.RATE_PARAM, "n_outputs": api.N_OUTPUTS,
        "rate_frac_macro": api.RATE_FRAC_MACRO, "speed_frac_macro": api.SPEED_FRAC_MACRO,
        "args": [{"name": a.name, "reads": a.reads, "macro": a.macro, "limit_q": a.limit_q, "frac": a.frac,
                  "limit_text": f"{a.limit_q * 2.0**-a.frac:g}", "unit": a.unit} for a in rd.args],
        "array_reads": [{"name": a.name, "expr": a.c_expr} for a in rd.args if a.c_expr],
        "force_param": api.FORCE_PARAM, "servo_param": api.SERVO_TORQUE_PARAM, "torque_param": api.TORQUE_PARAM,
        "force_frac_macro": api.FORCE_FRAC_MACRO, "torque_frac_macro": api.TORQUE_FRAC_MACRO,
        "rate_frac": rd.args[0].frac if rd.args else None,
        "uses_core": core_view(rd, low) if rd.core else None,
    }
