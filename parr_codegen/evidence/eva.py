"""Frama-C Eva on the generated C: one analysis per job (a function's boxes, or a share of them), two at a time.

The verdict comes from Eva's own report: every alarm it emits (with file, line and the ACSL assertion that
could fail), every ACSL property (the ranges asserted in the code, the header's contracts) whose status is not
valid, and an analysis that did not complete. No alarm and every property valid: the job is proven.
"""

from __future__ import annotations

import re
import subprocess
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

FRAMA_C = "frama-c"
#: the machine model and the undefined behaviours Eva must rule out (int 32 bits, long long 64 bits, as on the M3)
FLAGS = ("-machdep", "x86_32", "-warn-signed-overflow", "-warn-signed-downcast",
         "-warn-left-shift-negative", "-warn-right-shift-negative")
#: the From plugin checks the contracts' assigns clauses on Eva's results
VERIFY = ("-from-verify-assigns",)
#: one job per process; the CI machine has 2 cores
JOBS = 2

_ALARM = re.compile(r"^\[eva:alarm\] (?P<file>[^:]+):(?P<line>\d+): Warning:\s*\n(?P<text>(?:  .*\n?)+)", re.MULTILINE)
_PROPS = re.compile(r"^\s+(?P<kind>[A-Z][a-z]+(?: [a-z]+)?)\s+(?P<valid>\d+) valid\s+(?P<unknown>\d+) unknown\s+"
                    r"(?P<invalid>\d+) invalid\s+(?P<total>\d+) total", re.MULTILINE)
_ALARMS = re.compile(r"(\d+|No) alarms? generated")


@dataclass(frozen=True)
class Finding:
    file: str
    line: int
    text: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}: {self.text}"


@dataclass
class JobResult:
    name: str
    boxes: int
    seconds: float
    alarms: list[Finding] = field(default_factory=list)
    unproven: list[Finding] = field(default_factory=list)     # ACSL properties not proven valid
    properties: dict[str, tuple[int, int, int]] = field(default_factory=dict)   # kind -> valid, unknown, invalid
    complete: bool = False
    log: str = ""
    cached: bool = False      # taken from the proof cache (evidence.eva_cache): proven before, not run again

    @property
    def proven(self) -> bool:
        return self.complete and not self.alarms and not self.unproven and \
            all(u == 0 and i == 0 for _, u, i in self.properties.values())


def version() -> str:
    out = subprocess.run([FRAMA_C, "-version"], capture_output=True, text=True, check=True)
    return out.stdout.strip()


def command(files: list[Path], entry: str, boxes: int, csv: Path, use_spec: tuple[str, ...] = ()) -> list[str]:
    """use_spec: functions Eva takes by their contract instead of their body (each proven by its own job)."""
    spec = [f"-eva-use-spec={','.join(use_spec)}"] if use_spec else []
    return [FRAMA_C, *FLAGS, "-eva", "-main", entry, f"-eva-split-limit={max(boxes, 100)}",
            "-eva-no-show-progress", *spec, *VERIFY, *[str(f) for f in files], "-then", "-report", "-report-csv",
            str(csv)]


def csv_unproven(csv: Path, function: str) -> list[Finding]:
    """Every property of the analysed function (its contract in the header, the range assertions in its body)
    and of the driver whose status is not Valid."""
    out = []
    rows = csv.read_text().splitlines()[1:] if csv.exists() else []
    for row in rows:
        _, file, line, fn, kind, status, prop = (row.split("\t") + [""] * 7)[:7]
        if fn in (function, "eva_main") and status != "Valid":
            out.append(Finding(file, int(line or 0), f"{kind} {status}: {prop}"))
    if not rows:
        out.append(Finding(str(csv), 0, "no property report"))
    return out


def parse(name: str, boxes: int, seconds: float, log: str) -> JobResult:
    res = JobResult(name, boxes, seconds, log=log)
    for m in _ALARM.finditer(log):
        res.alarms.append(Finding(m["file"], int(m["line"]), " ".join(m["text"].split())))
    for m in _PROPS.finditer(log):
        res.properties[m["kind"]] = (int(m["valid"]), int(m["unknown"]), int(m["invalid"]))
    count = _ALARMS.search(log)
    res.complete = "done for function" in log and count is not None and "ANALYSIS SUMMARY" in log \
        and "degeneration" not in log.lower()
    if count is not None and count.group(1) != "No" and int(count.group(1)) and not res.alarms:
        res.alarms.append(Finding("?", 0, f"{count.group(1)} alarms (not parsed): see the log"))
    return res


def run_job(name: str, function: str, files: list[Path], boxes: int, log_path: Path,
            use_spec: tuple[str, ...] = ()) -> JobResult:
    t0 = time.monotonic()
    csv = log_path.with_suffix(".csv")
    proc = subprocess.run(command(files, "eva_main", boxes, csv, use_spec), capture_output=True, text=True, check=False,
                          cwd=log_path.parent)
    seconds = time.monotonic() - t0
    log = proc.stdout + proc.stderr
    log_path.write_text(log)
    res = parse(name, boxes, seconds, log)
    res.unproven += csv_unproven(csv, function)
    if proc.returncode != 0:
        res.complete = False
    return res


def run_all(jobs: list[tuple], workers: int = JOBS, run: Callable[..., JobResult] = run_job) -> list[JobResult]:
    """Every job through `run` (run_job's arguments; evidence.eva_cache passes its cached run), `workers` at a
    time."""
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(lambda j: run(*j), jobs))
