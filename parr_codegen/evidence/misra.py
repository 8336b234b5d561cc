"""MISRA C:2012 with cppcheck's MISRA addon: no mandatory finding, and a deviation record for every other one
(parr_codegen/data/misra_deviations.toml); a required rule is deviated only inside one named function.

cppcheck's addon needs the rule texts (copyrighted, not shipped) to name categories, so the categories of
MISRA C:2012 (Amendments 1-2) are listed here: they are public, only the texts are not.
"""

from __future__ import annotations

import fnmatch
import re
import subprocess
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

ADDON = "misra"
_MANDATORY = {"9.1", "12.5", "13.6", "17.3", "17.4", "17.6", "19.1", "21.13", "21.17", "21.18", "21.19",
              "21.20", "22.2", "22.4", "22.5", "22.6"}
_ADVISORY = {"1.2", "2.3", "2.4", "2.5", "2.6", "2.7", "4.2", "5.9", "8.7", "8.9", "8.11", "8.13", "10.5",
             "11.4", "11.5", "12.1", "12.3", "12.4", "13.3", "13.4", "15.1", "15.4", "15.5", "17.5", "17.8",
             "18.4", "18.5", "19.2", "20.1", "20.5", "20.10", "21.12"}
_LINE = re.compile(r"^(?P<file>[^:]+):(?P<line>\d+): (?P<id>[\w.-]+): (?P<msg>.*)$")


def category(rule: str) -> str:
    """Mandatory, Required or Advisory; every rule not listed as mandatory or advisory is required."""
    return "Mandatory" if rule in _MANDATORY else "Advisory" if rule in _ADVISORY else "Required"


@dataclass(frozen=True)
class Finding:
    file: str
    line: int
    rule: str            # "10.1", or a cppcheck check id (an error cppcheck itself found)
    category: str
    message: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}: MISRA C:2012 rule {self.rule} ({self.category})"


@dataclass(frozen=True)
class Deviation:
    rule: str
    category: str
    files: tuple[str, ...]
    function: str | None
    scope: str
    reason: str

    def covers(self, f: Finding) -> bool:
        if f.rule != self.rule or f.category != self.category or f.category == "Mandatory":
            return False
        if not any(fnmatch.fnmatch(Path(f.file).name, g) for g in self.files):
            return False
        return self.function is None or f.line in function_lines(Path(f.file), self.function)


def function_lines(path: Path, function: str) -> range:
    """The lines of a function's definition: from its signature to the first closing brace in column 0."""
    try:
        lines = path.read_text().splitlines()
    except OSError:
        return range(0)
    sig = re.compile(rf"^\S.*\b{re.escape(function)}\s*\([^;]*$")
    for i, line in enumerate(lines):
        if sig.match(line):
            end = next((j for j in range(i + 1, len(lines)) if lines[j].startswith("}")), i)
            return range(i + 1, end + 2)
    return range(0)


def deviations(path: Path | None = None) -> list[Deviation]:
    text = path.read_text() if path else resources.files("parr_codegen").joinpath("data/misra_deviations.toml").read_text()
    devs = [Deviation(d["rule"], d["category"], tuple(d["files"]), d.get("function"), d["scope"],
                      " ".join(d["reason"].split())) for d in tomllib.loads(text)["deviation"]]
    for d in devs:
        if d.category != category(d.rule):
            raise ValueError(f"deviation of rule {d.rule}: category {d.category}, but the rule is {category(d.rule)}")
        if d.category == "Mandatory" or (d.category == "Required" and d.function is None):
            raise ValueError(f"deviation of {d.category.lower()} rule {d.rule} must name one function")
    return devs


def version() -> str:
    return subprocess.run(["cppcheck", "--version"], capture_output=True, text=True, check=True).stdout.strip()


def command(files: list[Path], include: list[Path]) -> list[str]:
    return ["cppcheck", f"--addon={ADDON}", "--std=c99", "-q", "--error-exitcode=0",
            *[f"-I{p}" for p in include], "--template={file}:{line}: {id}: {message}", *[str(f) for f in files]]


def run(files: list[Path], include: list[Path]) -> list[Finding]:
    proc = subprocess.run(command(files, include), capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"cppcheck failed: {proc.stderr.strip()}")
    out = []
    for line in (proc.stdout + proc.stderr).splitlines():
        m = _LINE.match(line.strip())
        if not m:
            continue
        rid = m["id"]
        rule = rid.removeprefix("misra-c2012-")
        cat = category(rule) if rid.startswith("misra-c2012-") else "cppcheck"
        out.append(Finding(m["file"], int(m["line"]), rule, cat, m["msg"]))
    return sorted(set(out), key=lambda f: (f.file, f.line, f.rule))


def verdict(findings: list[Finding], devs: list[Deviation]) -> tuple[list[Finding], dict[str, int]]:
    """(the findings that fail the check, {deviated rule: count}): every finding without a record that covers
    it fails, so do cppcheck's own errors and every mandatory finding."""
    failing, deviated = [], {}
    for f in findings:
        dev = next((d for d in devs if d.covers(f)), None)
        if dev is None:
            failing.append(f)
        else:
            deviated[f.rule] = deviated.get(f.rule, 0) + 1
    return failing, deviated
