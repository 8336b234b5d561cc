"""The proof of every error bound the header states: Gappa for the rounding, interval arithmetic for the
approximations, and the composition of both checked against each PARR_ERROR_BOUND_*_NM macro.

`make prove` (generate --evidence) runs it next to Eva and MISRA; a goal Gappa refuses, a kernel whose
rigorous error exceeds what the bound carries, or a macro outside [proven sum, 1.05 x proven sum] fails it,
named. See docs/evidence.md for what is proven where.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from parr_codegen import api
from parr_codegen.evidence import approx_check, bounds, gappa
from parr_codegen.codegen.track_view import PAPER_CALLEES, SERVO_BOUND_MACRO
from parr_codegen.fixedpoint.design import Lowered
from parr_codegen.fixedpoint.ops import Kind
from parr_codegen.fixedpoint.error_parts import goals, split


@dataclass
class BoundProof:
    results: list[gappa.Result]
    checks: list[approx_check.Check]
    composed: list[bounds.Composed]
    problems: list[str]
    seconds: float
    gappa_version: str
    certified: bool = False      # every goal's Gappa proof was checked by Coq
    coq_found: bool = False      # coqc with Gappa's Coq library is installed (certified may still be switched off)
    track_bound: float | None = None   # parr_ik_track's proven bound, mm (None: no track, or not proven)
    track_model: str = ""
    servo_bound: float | None = None   # parr_ik_track's *servo, proven, deg (None: no servo model, or not proven)
    #: the rates family's bounds from their proven parts, with their macros' units (nm/deg, nm/s, uN m)
    rates: tuple[tuple[bounds.Composed, str], ...] = ()

    @property
    def certificates(self) -> str:
        """What the report says of the Coq certificates."""
        if not self.certified:
            why = ("switched off" if self.coq_found else
                   "no coqc with Gappa's Coq library: Debian coq, libcoq-gappa")
            return f"Coq certificates: not checked ({why}).{self.reused}"
        n = sum(r.certified is True for r in self.results)
        return f"Coq certificates: {n} of {len(self.results)} checked by coqc (gappa -Bcoq).{self.reused}"

    @property
    def reused(self) -> str:
        """What the report says of the goals taken from a proof cache (gappa.ProofCache), if any."""
        n = sum(r.cached for r in self.results)
        return (f" {n} of the {len(self.results)} goals were taken from the proof cache: the same scripts proven "
                "before by the same Gappa (and Coq), not run again." if n else "")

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


def _channel_problems(low: Lowered, ch, e_y: float, proven: dict) -> tuple[list[str], float | None]:
    """One channel of parr_ik_track: its command bound (Gappa's, goal u), and what that goal assumes from proven
    parts: the y the h^-1 kernel reads is within e_y of the exact one (a leg: parr_ik's proven bound plus l0's
    rounding; the servo: 0, gamma is exact), and |v - exact v| <= e_v holds that plus the kernel's proven bound
    and its clamp at the rounded range edge. Returns (problems, the proven command bound or None)."""
    entry = api.STATEFUL[0]
    lsb = 2.0**-ch.frac
    per = ch.micro_unit
    problems = []
    u = proven.get((entry.name, gappa.command_piece(ch.branch), "u"))
    if u is None:
        problems.append(f"{entry.name}: {ch.branch}'s command bound is not proven by Gappa")
    kernel = 0.0
    if ch.kernel_ops:
        ops = list(ch.kernel_ops)
        yc = next(op for op in ops if op.kind is Kind.INPUT)
        if yc.approx < e_y:
            problems.append(f"{entry.name}: {ch.branch}'s h^-1 kernel assumes |y - exact| <= "
                            f"{yc.approx * 1e6:.3f} {per}, below the proven {e_y * 1e6:.3f} {per}")
        piece = gappa.h_inverse_piece(ch.branch)
        gs = {g: proven[(entry.name, piece, g)] for g in goals(ops, [ch.kernel_output])
              if (entry.name, piece, g) in proven}
        out = next(op for op in ops if op.name == ch.kernel_output)
        kernel = split(ops, gs)[ch.kernel_output].total + out.lipschitz * lsb
    if ch.v_error < e_y + kernel:
        problems.append(f"{entry.name}: {ch.branch}'s command assumes |v - exact| <= "
                        f"{ch.v_error * 1e6:.3f} {per}, below the proven {(e_y + kernel) * 1e6:.3f} {per}")
    return problems, (None if u is None else u + ch.offset_error)


def _track_problems(low: Lowered, header: str, proven: dict, composed: list[bounds.Composed]
                    ) -> tuple[list[str], float | None, float | None]:
    """parr_ik_track's macros. Paper model: the largest of the functions it calls. Actuator model: each leg's
    command bound plus l0's rounding (_channel_problems), and the servo's command bound against its own macro.
    Returns (problems, the legs' proven bound in mm or None, the servo's in deg or None)."""
    if low.track is None:
        return [], None, None
    entry = api.STATEFUL[0]
    problems = []
    servo = None
    macros = bounds.header_macros(header)
    if not low.track.legs:
        need = max(c.total for c in composed if c.function in PAPER_CALLEES)
    else:
        ik = next(c for c in composed if c.function == "parr_ik")
        need = 0.0
        for leg in low.track.legs:
            found, u = _channel_problems(low, leg, ik.total + low.l0_error, proven)
            problems += found
            need = max(need, u or 0.0)
        if low.track.servo is not None:
            found, servo = _channel_problems(low, low.track.servo, 0.0, proven)
            problems += found
            u = servo
            if u is not None:
                problem = bounds.macro_problem(entry.name, SERVO_BOUND_MACRO, macros.get(SERVO_BOUND_MACRO), u,
                                               unit=low.track.servo.micro_unit)
                problems += [problem] if problem is not None else []
    if problems:
        return problems, None, None
    problem = bounds.macro_problem(entry.name, entry.bound_macro, macros.get(entry.bound_macro), need)
    return ([problem], None, None) if problem is not None else ([], need, servo)


def uncovered(low: Lowered, checks: list[approx_check.Check]) -> list[str]:
    """Every op that carries an approximation (or another op's error by a Lipschitz constant) that no interval
    check vouches for: its part of a bound would be the generator's word only."""
    covered = {(c.function, c.piece, n) for c in checks for n in c.covers}
    seqs = [(f.name, p.label, p.ops) for f in low.functions for p in f.pieces]
    if low.track is not None:
        seqs += [(gappa.TRACK, gappa.h_inverse_piece(ch.branch), ch.kernel_ops) for ch in low.track.channels]
    seqs += [(rd.name, rd.piece.label, rd.piece.ops) for rd in low.rates]
    out = []
    for fn, label, ops in seqs:
        parts = split(list(ops))
        for op in ops:
            if op.kind is Kind.INPUT:
                continue   # an argument's error is what the caller proves (parr_ik_track: checked above)
            needs = op.approx > 0 or (op.carry and parts[op.carry].total > 0)
            if needs and (fn, label, op.name) not in covered:
                out.append(f"{fn}, {label}: {op.name} carries {op.approx:.3g} of approximation that no interval "
                           "check covers")
    return out


def prove_bounds(low: Lowered, robot, cal, header: str, out: Path, workers: int = 2,
                 certify: bool | None = None, cache: Path | None = None) -> BoundProof:
    """Write and run every Gappa script into out/, check every kernel, compose and check every macro.

    certify: check Gappa's proofs with Coq too (default: whenever coqc and Gappa's Coq library are installed).
    cache: a proof-cache folder (gappa.ProofCache): goals proven there before are not run again."""
    t0 = time.monotonic()
    found = gappa.coq_available()
    certify = found if certify is None else certify
    results = gappa.run_all(gappa.scripts(low), out, workers, certify, cache)
    problems = [f"Gappa refuses {r.script.where}: claimed {r.script.claim:.6g} {r.script.unit}, best bound "
                f"{'none' if r.best is None else f'{r.best:.6g}'} ({r.message})" for r in results if not r.proven]
    checks = approx_check.checks(low, robot, cal)
    problems += [f"approximation of {c.function} {c.kernel}: rigorous {c.rigorous:.6g} > carried {c.claimed:.6g}"
                 for c in checks if not c.ok]
    problems += uncovered(low, checks)
    proven = proven_rounding(results)
    composed = bounds.compose_all(low, proven)
    problems += bounds.check(composed, header)
    track_problems, track_bound, servo_bound = _track_problems(low, header, proven, composed)
    problems += track_problems
    rates = tuple(zip(bounds.compose_rates(low, proven), (rd.bound_unit for rd in low.rates)))
    problems += [p for p in (bounds.rates_problem(c, unit, header) for c, unit in rates) if p is not None]
    return BoundProof(results, checks, composed, problems, time.monotonic() - t0, gappa.version(), certify,
                      found, track_bound, low.track.model if low.track is not None else "", servo_bound, rates)


def report_lines(bp: BoundProof) -> list[str]:
    """The evidence report's section on the error bounds."""
    lines = ["## Error bounds: Gappa (rounding) + interval arithmetic (approximation)", "",
             f"{bp.gappa_version}; {len(bp.results)} goals, {sum(r.proven for r in bp.results)} proven, "
             f"{sum(r.seconds for r in bp.results):.1f} s of Gappa{' and Coq' if bp.certified else ''}; {len(bp.checks)} interval checks (mpmath.iv) of "
             f"approximations and Lipschitz constants; {bp.seconds:.0f} s in all. {bp.certificates}", "",
             "| function | header macro | proven rounding (Gappa) | approximation (interval-checked) | sum |",
             "|---|---|---|---|---|"]
    for c in bp.composed:
        lines.append(f"| `{c.function}` | `{c.macro}` | {c.rounding * 1e6:.3f} nm | {c.approximation * 1e6:.3f} nm | "
                     f"{c.total * 1e6:.3f} nm (at `{c.output}`, {c.piece}) |")
    if bp.track_bound is not None:
        how = ("each leg's command, a Gappa goal, + l0's rounding" if bp.track_model == "actuator"
               else "the largest of the functions it dispatches to")
        lines.append(f"| `parr_ik_track` | `{api.STATEFUL[0].bound_macro}` | {how} | | "
                     f"{bp.track_bound * 1e6:.3f} nm (along any sequence) |")
    if bp.servo_bound is not None:
        lines.append(f"| `parr_ik_track` `*servo` | `{SERVO_BOUND_MACRO}` | the servo's command, a Gappa goal | | "
                     f"{bp.servo_bound * 1e6:.3f} udeg (along any sequence) |")
    for c, u in bp.rates:
        lines.append(f"| `{c.function}` | `{c.macro}` ({u}) | {c.rounding * 1e6:.3f} {u} | "
                     f"{c.approximation * 1e6:.3f} {u} | {c.total * 1e6:.3f} {u} (at `{c.output}`, {c.piece}) |")
    lines += ["", "### Gappa goals", "", "| where | claimed | Gappa's best | proven | Coq | seconds |",
              "|---|---|---|---|---|---|"]
    for r in bp.results:
        best = "none" if r.best is None else f"{r.best:.6g}"
        coq = {True: "checked", False: "**refused**", None: "-"}[r.certified]
        lines.append(f"| {r.script.where} | {r.script.claim:.6g} {r.script.unit} | {best} | "
                     f"{'yes' if r.proven else '**NO**'} | {coq} | {r.seconds:.2f} |")
    lines += ["", "### Interval checks (mpmath.iv, on the IR's polynomials)", "",
              "| function | what | carried | rigorous value in | ok |", "|---|---|---|---|---|"]
    for c in bp.checks:
        lines.append(f"| `{c.function}` | {c.kernel} | {c.claimed:.6g} | [{c.lower:.6g}, {c.rigorous:.6g}] | "
                     f"{'yes' if c.ok else '**NO**'} |")
    return lines + [""]


__all__ = ["BoundProof", "prove_bounds", "report_lines", "proven_rounding"]
