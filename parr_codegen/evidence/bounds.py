"""Each header bound composed from its proven parts, and checked against the macro the header states.

Per function, at its worst output: the rounding part (the stages' rounding, each a Gappa goal, carried through
the kernels by their Lipschitz constants) plus the approximation part (each kernel's interval-checked bound,
the constants' residuals, and what the rounding of a kernel's input does). `compose` uses the generator's
claims, `compose(..., proven=...)` Gappa's best bounds in their place. The header's macro must be at least
the proven sum rounded up to the nm, and at most 1.05 times it (rounded up): so a bound scaled down fails,
and so does one the generator inflates.

parr_ik_track with an actuator model composes its per-call bound from parr_ik's (proven here), the h^-1
kernel's (a Gappa goal of its own) and the play dot product (its own Gappa goal): codegen.track.lower_leg.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from parr_codegen import api
from parr_codegen.fixedpoint.design import FunctionIR, Lowered, rates_function
from parr_codegen.fixedpoint.error_parts import goals, split

#: the header's bound may exceed the proven sum by at most this factor (then rounded up to the nm)
SLACK = 1.05


@dataclass(frozen=True)
class Composed:
    function: str
    macro: str
    rounding: float          # mm: the rounding part at the worst output
    approximation: float     # mm
    output: str              # the op of the worst output
    piece: str

    @property
    def total(self) -> float:
        return self.rounding + self.approximation

    @property
    def total_nm(self) -> int:
        return math.ceil(self.total * 1e6)

    @property
    def allowed_nm(self) -> int:
        """The largest header value the check accepts."""
        return math.ceil(SLACK * self.total * 1e6)


def compose(fn: FunctionIR, proven: Mapping[tuple[str, str], float] | None = None,
            outputs: Sequence[str] | None = None) -> Composed:
    """The function's bound from its parts; proven: {(piece label, goal op): proven rounding bound}; outputs:
    the ops the bound is of, when they are not the pieces' outputs (parr_jacobian's six elements)."""
    worst: Composed | None = None
    for p in fn.pieces:
        ops = list(p.ops)
        outs = list(outputs) if outputs is not None else list(p.outputs)
        gs = goals(ops, outs)
        override = {g: proven[(p.label, g)] for g in gs if (p.label, g) in proven} if proven is not None else None
        parts = split(ops, override)
        only_approx = split(ops, {g: 0.0 for g in gs})
        for out in outs:
            total = parts[out].total
            approx = only_approx[out].total
            c = Composed(fn.name, fn.api.bound_macro, total - approx, approx, out, p.label)
            if worst is None or c.total > worst.total:
                worst = c
    assert worst is not None
    return worst


def compose_all(low: Lowered, proven: Mapping[tuple[str, str, str], float] | None = None) -> list[Composed]:
    """compose() for every stateless function; proven keyed by (function, piece, goal)."""
    out = []
    for fn in low.functions:
        mine = None if proven is None else {(p, g): v for (f, p, g), v in proven.items() if f == fn.name}
        out.append(compose(fn, mine))
    return out


def compose_rates(low: Lowered, proven: Mapping[tuple[str, str, str], float] | None = None) -> list[Composed]:
    """Each rates-family function's bound (in its unit: mm/deg, mm/s) at its worst bounded output, as compose()
    does for a function of lengths."""
    out = []
    for rd in low.rates:
        mine = None if proven is None else {(p, g): v for (f, p, g), v in proven.items() if f == rd.name}
        out.append(compose(rates_function(rd), mine, list(rd.bounded)))
    return out


def compose_jacobian(low: Lowered, proven: Mapping[tuple[str, str, str], float] | None = None) -> Composed | None:
    """parr_jacobian's bound (mm/deg) at its worst element."""
    return next((c for c in compose_rates(low, proven) if c.function == api.RATES[0].name), None)


def rates_problem(c: Composed, unit: str, header: str) -> str | None:
    """What is wrong with a rates-family bound macro (in `unit`: nm/deg, nm/s, uN m, millionths of its outputs'
    unit) for the proven bound c, as macro_problem."""
    m = re.search(rf"^#define {c.macro} (\d+)\b", header, flags=re.M)
    return macro_problem(c.function, c.macro, int(m.group(1)) if m else None, c.total, unit=unit)


def header_macros(header: str) -> dict[str, int]:
    """{macro: value} of every `#define PARR_ERROR_BOUND_*_NM n` (and *_UDEG, the servo's) in a header's text."""
    return {m.group(1): int(m.group(2))
            for m in re.finditer(r"^#define (PARR_ERROR_BOUND_\w+_(?:NM|UDEG)) (\d+)\b", header, flags=re.M)}


def macro_problem(function: str, macro: str, stated: int | None, proven: float, detail: str = "",
                  unit: str = "nm") -> str | None:
    """What is wrong with a header macro for a bound proven to be `proven` (mm, or deg for the servo's): missing,
    below ceil(proven) in millionths (`unit`: nm, or udeg), or above ceil(SLACK x proven); None when it is within."""
    if stated is None:
        return f"{function}: the header defines no {macro}"
    if stated < math.ceil(proven * 1e6):
        return f"{function}: {macro} = {stated} {unit} is below the proven bound {proven * 1e6:.3f} {unit}{detail}"
    if stated > math.ceil(SLACK * proven * 1e6):
        return (f"{function}: {macro} = {stated} {unit} is more than {SLACK} x the proven bound "
                f"{proven * 1e6:.3f} {unit}")
    return None


def check(composed: list[Composed], header: str) -> list[str]:
    """Problems, one per function whose header macro is not within [proven sum, SLACK x proven sum]."""
    macros = header_macros(header)
    problems = []
    for c in composed:
        detail = (f" ({c.rounding * 1e6:.3f} nm rounding, Gappa + {c.approximation * 1e6:.3f} nm approximation, "
                  f"at {c.output} of {c.piece})")
        problem = macro_problem(c.function, c.macro, macros.get(c.macro), c.total, detail)
        if problem is not None:
            problems.append(problem)
    if api.BOUND_MACRO in macros and composed:
        overall = max(c.total_nm for c in composed)
        if macros[api.BOUND_MACRO] < overall:
            problems.append(f"{api.BOUND_MACRO} = {macros[api.BOUND_MACRO]} nm is below the proven {overall} nm")
    return problems


__all__ = ["Composed", "compose", "compose_all", "compose_jacobian", "compose_rates", "check", "rates_problem", "header_macros",
           "SLACK"]
