"""The proof of every error bound the header states: Gappa for the rounding, interval arithmetic for the
approximations, and the composition of both checked against each PARR_ERROR_BOUND_*_NM macro.

`make prove` (generate --evidence) runs it next to Eva and MISRA; a goal Gappa refuses, a kernel whose
rigorous error exceeds what the bound carries, or a macro outside [proven sum, 1.05 x proven sum] fails it,
named. See docs/evidence.md for what is proven where.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

from parr_codegen import api
from parr_codegen.evidence import approx_check, bounds, gappa
from parr_codegen.fixedpoint.design import Lowered


@dataclass
class BoundProof:
    results: list[gappa.Result]
    checks: list[approx_check.Check]
    composed: list[bounds.Composed]
    problems: list[str]
    seconds: float
    gappa_version: str

    @property
    def ok(self) -> bool:
        return not self.problems


def proven_rounding(results: list[gappa.Result]) -> dict[tuple[str, str, str], float]:
    """{(function, piece, goal): Gappa's best bound}, the largest over a goal's segments (proven goals only)."""
    out: dict[tuple[str, str, str], float] = {}
    for r in results:
        if r.proven and r.best is not None:
            key = (r.script.function, r.script.piece, r.script.goal)
            out[key] = max(out.get(key, 0.0), r.best)
    return out


def _track_problems(low: Lowered, header: str, proven: dict, composed: list[bounds.Composed]) -> list[str]:
    """parr_ik_track's macro: the paper model's is the largest of the functions it calls; the actuator model's
    is each leg's proven per-call bound (Gappa's, goal u) plus l0's rounding, and the bound it assumes for
    parr_ik's lengths must hold parr_ik's proven one."""
    if low.track is None:
        return []
    entry = api.STATEFUL[0]
    stated = bounds.header_macros(header).get(entry.bound_macro)
    if stated is None:
        return [f"{entry.name}: the header defines no {entry.bound_macro}"]
    if not low.track.legs:
        need = max(c.total for c in composed if c.function in ("parr_ik", "parr_ik_dopl", "parr_ik_inev"))
    else:
        e_l0 = abs(low.l0_q * 2.0**-gappa.LENGTH_FRAC_BITS - low.l0)
        legs = [proven.get((entry.name, f"{leg.branch} command", "u")) for leg in low.track.legs]
        if any(v is None for v in legs):
            return [f"{entry.name}: a leg's command bound is not proven by Gappa"]
        need = max(legs) + e_l0
        ik = next(c for c in composed if c.function == "parr_ik")
        assumed = low.track.legs[0].v_error   # e_v >= parr_ik's bound + l0's rounding (+ the h^-1 kernel's)
        if assumed < ik.total:
            return [f"{entry.name}: assumes |v - exact| <= {assumed * 1e6:.3f} nm, below parr_ik's proven "
                    f"{ik.total * 1e6:.3f} nm"]
    problems = []
    if stated < math.ceil(need * 1e6):
        problems.append(f"{entry.name}: {entry.bound_macro} = {stated} nm is below the proven {need * 1e6:.3f} nm")
    elif stated > math.ceil(bounds.SLACK * need * 1e6):
        problems.append(f"{entry.name}: {entry.bound_macro} = {stated} nm is more than {bounds.SLACK} x the "
                        f"proven {need * 1e6:.3f} nm")
    return problems


def prove_bounds(low: Lowered, robot, cal, header: str, out: Path, workers: int = 2) -> BoundProof:
    """Write and run every Gappa script into out/, check every kernel, compose and check every macro."""
    t0 = time.monotonic()
    results = gappa.run_all(gappa.scripts(low), out, workers)
    problems = [f"Gappa refuses {r.script.where}: claimed {r.script.claim:.6g} {r.script.unit}, best bound "
                f"{'none' if r.best is None else f'{r.best:.6g}'} ({r.message})" for r in results if not r.proven]
    checks = approx_check.checks(low, robot, cal)
    problems += [f"approximation of {c.function} {c.kernel}: rigorous {c.rigorous:.6g} > carried {c.claimed:.6g}"
                 for c in checks if not c.ok]
    proven = proven_rounding(results)
    composed = bounds.compose_all(low, proven)
    problems += bounds.check(composed, header)
    problems += _track_problems(low, header, proven, composed)
    return BoundProof(results, checks, composed, problems, time.monotonic() - t0, gappa.version())


def report_lines(bp: BoundProof) -> list[str]:
    """The evidence report's section on the error bounds."""
    lines = ["## Error bounds: Gappa (rounding) + interval arithmetic (approximation)", "",
             f"{bp.gappa_version}; {len(bp.results)} goals, {sum(r.proven for r in bp.results)} proven, "
             f"{sum(r.seconds for r in bp.results):.1f} s of Gappa; {len(bp.checks)} kernel approximations "
             f"checked with mpmath.iv; {bp.seconds:.0f} s in all. Coq certificates: not checked.", "",
             "| function | header macro | proven rounding (Gappa) | approximation (interval-checked) | sum |",
             "|---|---|---|---|---|"]
    for c in bp.composed:
        lines.append(f"| `{c.function}` | `{c.macro}` | {c.rounding * 1e6:.3f} nm | {c.approximation * 1e6:.3f} nm | "
                     f"{c.total * 1e6:.3f} nm (at `{c.output}`, {c.piece}) |")
    lines += ["", "### Gappa goals", "", "| where | claimed | Gappa's best | proven | seconds |", "|---|---|---|---|---|"]
    for r in bp.results:
        best = "none" if r.best is None else f"{r.best:.6g}"
        lines.append(f"| {r.script.where} | {r.script.claim:.6g} {r.script.unit} | {best} | "
                     f"{'yes' if r.proven else '**NO**'} | {r.seconds:.2f} |")
    lines += ["", "### Kernel approximations (mpmath.iv, on the IR's polynomial)", "",
              "| function | kernel | carried | rigorous sup in | ok |", "|---|---|---|---|---|"]
    for c in bp.checks:
        lines.append(f"| `{c.function}` | {c.kernel} | {c.claimed:.6g} | [{c.lower:.6g}, {c.rigorous:.6g}] | "
                     f"{'yes' if c.ok else '**NO**'} |")
    return lines + [""]


__all__ = ["BoundProof", "prove_bounds", "report_lines", "proven_rounding"]
