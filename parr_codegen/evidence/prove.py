"""The evidence run: Frama-C Eva over every int32 input of every generated function, cppcheck's MISRA addon,
Gappa and interval arithmetic on every error bound (evidence.bound_proof), and a short report a firmware team can file (tool versions, flags, functions, boxes, alarms, MISRA summary and
deviations, sha256 of every analysed file). `generate --evidence DIR` and `make prove` call it."""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass
from pathlib import Path

from parr_codegen.codegen.backend import HEADER, SOURCE
from parr_codegen.evidence import driver, eva, eva_cache, misra, track
from parr_codegen.evidence.bound_proof import BoundProof, prove_bounds, report_lines
from parr_codegen.evidence.boxes import FunctionBoxes
from parr_codegen.fixedpoint.design import Lowered


@dataclass
class Evidence:
    parts: list[FunctionBoxes]
    eva_results: list[eva.JobResult]
    misra_findings: list[misra.Finding]
    misra_failing: list[misra.Finding]
    misra_deviated: dict[str, int]
    seconds: float
    report: Path
    state_box: tuple = ()        # parr_ik_track's invariant box (evidence.track.StateWord), if it has one
    bounds: BoundProof | None = None   # the error bounds' proof (Gappa, interval arithmetic)

    @property
    def proven(self) -> bool:
        return all(r.proven for r in self.eva_results)

    @property
    def ok(self) -> bool:
        return self.proven and not self.misra_failing and (self.bounds is None or self.bounds.ok)

    def problems(self) -> list[str]:
        out = []
        for r in self.eva_results:
            out += [f"Eva alarm ({r.name}): {a}" for a in r.alarms]
            out += [f"Eva unproven ({r.name}): {u}" for u in r.unproven]
            if not r.complete:
                out.append(f"Eva ({r.name}): the analysis did not complete, see {r.name}.log")
        out += [f"{f} not allowed: {f.message}" for f in self.misra_failing]
        if self.bounds is not None:
            out += [f"error bound: {p}" for p in self.bounds.problems]
        return out


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def prove(low: Lowered, generated: Path, out: Path, extra_misra: list[Path] = (), workers: int = eva.JOBS,
          robot=None, cal=None, proof_cache: Path | None = None) -> Evidence:
    """Analyse the generated files in `generated`; write drivers, logs, Gappa scripts (gappa/) and report.md into
    `out`. The error bounds are proven too when the robot and calibration are given (the approximation check
    derives what each kernel stands for from them); proof_cache: the folder of proven Eva jobs and Gappa goals by
    content (evidence.eva_cache, gappa.ProofCache)."""
    t0 = time.monotonic()
    out.mkdir(parents=True, exist_ok=True)
    source, header = (generated / SOURCE).resolve(), (generated / HEADER).resolve()
    parts = driver.partition(low)
    jobs = driver.jobs(low, parts, workers)
    specs = []
    for j in jobs:
        path = out / f"eva_{j.name}.c"
        path.write_text(j.driver)
        files = [path.resolve()] if j.includes_source else [path.resolve(), source]
        specs.append((j.name, j.function, [*files, f"-cpp-extra-args=-I{generated.resolve()}"],
                      len(j.boxes), (out / f"{j.name}.log").resolve(), j.use_spec))
    results = eva_cache.run_all(specs, proof_cache, workers)
    devs = misra.deviations()
    findings = misra.run([source, *extra_misra], [generated.resolve()])
    failing, deviated = misra.verdict(findings, devs)
    box = track.state_box(low.track) if low.track is not None else ()
    bp = None if robot is None else prove_bounds(low, robot, cal, header.read_text(), out / "gappa", workers,
                                                  cache=proof_cache)
    ev = Evidence(parts, results, findings, failing, deviated, time.monotonic() - t0, out / "report.md", box, bp)
    analysed = [header, source, *[out / f"eva_{j.name}.c" for j in jobs], *extra_misra]
    ev.report.write_text(report_text(ev, devs, analysed, generated))
    return ev


def report_text(ev: Evidence, devs: list[misra.Deviation], analysed: list[Path], generated: Path) -> str:
    bound_verdict = ("" if ev.bounds is None else
                     f", error bounds {'proven' if ev.bounds.ok else 'NOT proven'} (Gappa, interval arithmetic)")
    lines = ["# Evidence: Frama-C Eva, Gappa and MISRA C:2012 on the generated C", "",
             (f"Verdict: **{'PASS' if ev.ok else 'FAIL'}** (Eva {'proven' if ev.proven else 'NOT proven'}, "
             f"MISRA {len(ev.misra_failing)} finding(s) without a deviation record{bound_verdict}). "
             f"Wall time {ev.seconds:.0f} s."), "",
             "## Tools", "", (f"- Frama-C {eva.version()} (Eva, From), flags: `{' '.join(eva.FLAGS)} {' '.join(eva.VERIFY)}`, "
             f"{eva.JOBS} analyses in parallel"), f"- {misra.version()}, `--addon={misra.ADDON} --std=c99`", "",
             "## Eva: every int32 input of every function", "",
             "| function | boxes (out of range + MAW) | analyses | alarms | properties valid / not valid | seconds |",
             "|---|---|---|---|---|---|"]
    for fb in ev.parts:
        rs = [r for r in ev.eva_results if r.name == fb.function
              or (r.name.startswith(fb.function + "_") and r.name[len(fb.function) + 1].isdigit())]
        valid = sum(v for r in rs for v, _, _ in r.properties.values())
        bad = sum(u + i for r in rs for _, u, i in r.properties.values()) + sum(len(r.unproven) for r in rs)
        lines.append(f"| `{fb.function}({', '.join(fb.args)})` | {len(fb.boxes)} ({fb.count('out of range')} + "
                     f"{len(fb.boxes) - fb.count('out of range')}) | {len(rs)} | {sum(len(r.alarms) for r in rs)} | "
                     f"{valid} / {bad} | {sum(r.seconds for r in rs):.0f} |")
    reused = sum(r.cached for r in ev.eva_results)
    if reused:
        lines += ["", (f"{reused} of the {len(ev.eva_results)} analyses were taken from the proof cache "
                       "(evidence/eva_cache.py): the same reachable program, as Frama-C normalises it, with the same "
                       "options, proven before; their logs say so.")]
    lines += ["", ("Properties: the header's ACSL contract of each function (postconditions and assigns clauses per "
              "behaviour; `complete`/`disjoint behaviors` are not checked) and the range assertion of every "
              "intermediate in the .c (the generator's claims). Boxes: parr_codegen/evidence/boxes.py, listed in "
              "the drivers below."), ""]
    if ev.state_box:
        lines += [("`parr_ik_track`: one call from ANY state of its invariant box, asserted to hold "
                   "parr_track_init's state and to hold the state after the call again (so every reachable state; "
                   "callees by their proven contracts in the MAW): "
                   + "; ".join(f"`{w.field}` in [{w.lo}, {w.hi}]" for w in ev.state_box) + "."), ""]
    problems = ev.problems()
    if problems:
        lines += ["## Problems", ""] + [f"- {p}" for p in problems] + [""]
    if ev.bounds is not None:
        lines += report_lines(ev.bounds)
    lines += ["## MISRA C:2012 (cppcheck addon)", "",
              f"{len(ev.misra_findings)} finding(s): "
              + (", ".join(f"{c} {sum(1 for f in ev.misra_findings if f.category == c)}"
                           for c in ("Mandatory", "Required", "Advisory", "cppcheck")) or "none"),
              "", "| deviated rule | findings | files | scope | reason |", "|---|---|---|---|---|"]
    for d in devs:
        lines.append(f"| {d.rule} ({d.category}) | {ev.misra_deviated.get(d.rule, 0)} | {', '.join(d.files)} | "
                     f"{d.scope} | {d.reason} |")
    lines += ["", "## Analysed files (sha256)", ""]
    for p in analysed:
        lines.append(f"- `{p.name}` {_sha(Path(p))}")
    return "\n".join(lines) + "\n"
