"""Eva results by content: a job proven once is not analysed again when the code it can reach is the same.

Why: `make prove` proves two builds of one robot (the bundled calibration, then an actuator-model one). Their
parr_ik and parr_jacobian are the same C, but the files around them differ (parr_ik_track, the single-axis
polynomials), so a key over whole files never matches, and those two functions' 990 boxes each cost about three
minutes of Eva CPU per build.

The key is what Eva analyses, not the files it was given: Frama-C's own normalised program (`-print`, with the
analysis flags, after preprocessing), cut to the globals reachable from the driver's `eva_main` by name
(`reachable`), hashed with Frama-C's version and every option of the analysis. Globals nothing reachable names
cannot change what Eva computes from `eva_main`, so the same key is the same analysis. The cut is conservative:
a global whose name the splitter cannot tell, and every top-level annotation that is not a function contract,
stays in. Only proven results are stored (a refusal always runs again); a hit writes a log that says it is one.
"""

from __future__ import annotations

import hashlib
import json
import re
import subprocess
import tempfile
from dataclasses import asdict
from pathlib import Path

from parr_codegen.evidence import eva
from parr_codegen.files import write_atomic

ROOT = "eva_main"
_IDENT = re.compile(r"[A-Za-z_]\w*")
_TAGGED = re.compile(r"\s*(typedef|struct|union|enum)\b")
_CONTRACT = re.compile(r"/\*@\s*(requires|ensures|assigns|behavior|terminates|exits|allocates|frees|complete|"
                       r"disjoint|decreases)\b")
_ATTRIBUTE = re.compile(r"__attribute__\s*\(\((?:[^()]|\([^()]*\))*\)\)")


def globals_of(text: str) -> list[tuple[str, str]]:
    """The top-level items of a printed program: (the annotations just before it, its text), in order. A
    top-level annotation that is not a function contract is an item of its own (kept by `reachable`)."""
    out: list[tuple[str, str]] = []
    start, depth, i, n, pending = 0, 0, 0, len(text), []
    while i < n:
        if text.startswith("/*", i):
            j = text.index("*/", i) + 2
            if depth == 0 and not text[start:i].strip():
                comment = text[i:j]
                if comment.startswith("/*@") and not _CONTRACT.match(comment):
                    out.append(("", comment))
                else:
                    pending.append(comment)
                start = j
            i = j
            continue
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        c = text[i]
        if c in "\"'":
            j = i + 1
            while text[j] != c:
                j += 2 if text[j] == "\\" else 1
            i = j + 1
            continue
        if c == "{":
            depth += 1
        elif c == "}":
            depth -= 1
            head = text[start:i].split("{", 1)[0]
            if depth == 0 and "(" in head and "=" not in head and not _TAGGED.match(head):   # a function body
                out.append(("".join(pending), text[start:i + 1]))
                pending, start = [], i + 1
        elif c == ";" and depth == 0:
            out.append(("".join(pending), text[start:i + 1]))
            pending, start = [], i + 1
        i += 1
    if text[start:].strip() or pending:
        out.append(("".join(pending), text[start:]))
    return out


def names_defined(item: str) -> set[str]:
    """The global names an item declares (a function, a variable, a typedef, a tag and its enumerators); empty
    when it cannot tell, and then `reachable` keeps the item."""
    s = item.strip()
    tagged = _TAGGED.match(s)
    if tagged:
        inner = re.findall(r"\{(.*)\}", s, re.S)
        is_enum = "enum" in s.split("{")[0]
        enumerators = set(_IDENT.findall(re.sub(r"=[^,}]*", "", inner[0]))) if inner and is_enum else set()
        if tagged.group(1) == "typedef":
            tail = _IDENT.findall(s.rstrip(";").rsplit("}", 1)[-1])
            return set(tail[-1:]) | enumerators
        tag = re.match(r"\s*(?:struct|union|enum)\s+(\w+)", s)
        return ({tag.group(1)} if tag else set()) | enumerators
    head = _ATTRIBUTE.sub(" ", s.split("{", 1)[0])
    head = re.sub(r"\(\s*([A-Za-z_]\w*)\s*\)\s*\(", r"\1(", head)   # ( name)(args): a parenthesised declarator
    before_init = head.split("=", 1)[0]
    function = re.search(r"([A-Za-z_]\w*)\s*\(", before_init)
    if function:
        return {function.group(1)}
    variable = re.search(r"([A-Za-z_]\w*)\s*(?:\[|=|;|$)", head)
    return {variable.group(1)} if variable else set()


def reachable(text: str, root: str = ROOT) -> str:
    """The printed program cut to what `root` can reach by name (module docstring), in the program's order."""
    items = globals_of(text)
    defs = [names_defined(body) for _, body in items]
    by_name: dict[str, list[int]] = {}
    for k, names in enumerate(defs):
        for name in names:
            by_name.setdefault(name, []).append(k)
    keep = {k for k, names in enumerate(defs) if root in names or not names or items[k][1].startswith("/*@")}
    todo = list(keep)
    while todo:
        k = todo.pop()
        for ident in set(_IDENT.findall(items[k][0] + items[k][1])):
            for j in by_name.get(ident, ()):
                if j not in keep:
                    keep.add(j)
                    todo.append(j)
    return "".join(items[k][0] + items[k][1] for k in sorted(keep))


def printed(files: list, workdir: Path) -> str:
    """Frama-C's normalised program of a job's files, with the analysis flags."""
    with tempfile.TemporaryDirectory(dir=workdir) as d:
        out = Path(d) / "printed.c"
        subprocess.run([eva.FRAMA_C, *eva.FLAGS, "-main", ROOT, *[str(f) for f in files], "-print", "-ocode",
                        str(out)], capture_output=True, text=True, check=True, cwd=workdir)
        return out.read_text()


def key(files: list, boxes: int, use_spec: tuple[str, ...], workdir: Path, frama_c: str) -> str:
    """The job's key: Frama-C's version, the analysis command's options and the reachable program."""
    options = eva.command([], ROOT, boxes, Path("report.csv"), use_spec)
    text = "\n".join([frama_c, " ".join(options), reachable(printed(files, workdir))])
    return hashlib.sha256(text.encode()).hexdigest()


class EvaCache:
    """Proven jobs by key (module docstring): one JSON file each, written by rename."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.frama_c = eva.version()

    def run_job(self, name: str, function: str, files: list, boxes: int, log_path: Path,
                use_spec: tuple[str, ...] = ()) -> eva.JobResult:
        """eva.run_job, unless a job with the same key was proven before (a program Frama-C cannot print has no
        key: Eva runs, and reports why it fails)."""
        try:
            k = key(files, boxes, use_spec, log_path.parent, self.frama_c)
        except subprocess.CalledProcessError:
            return eva.run_job(name, function, files, boxes, log_path, use_spec)
        entry = self.folder / f"eva_{k}.json"
        if entry.is_file():
            data = json.loads(entry.read_text())
            log_path.write_text(f"[parr-codegen] taken from the proof cache {entry}: the same reachable program "
                                f"and options were proven before ({data['name']}); its log follows.\n{data['log']}")
            return eva.JobResult(name, boxes, 0.0, properties={kind: tuple(v) for kind, v in
                                                                data["properties"].items()},
                                 complete=True, log=data["log"], cached=True)
        result = eva.run_job(name, function, files, boxes, log_path, use_spec)
        if result.proven:
            write_atomic(entry, json.dumps({k2: v for k2, v in asdict(result).items()
                                            if k2 in ("name", "properties", "log")}))
        return result


def run_all(jobs: list[tuple], folder: Path | None, workers: int = eva.JOBS) -> list[eva.JobResult]:
    """eva.run_all, through an EvaCache when a folder is given."""
    return eva.run_all(jobs, workers, eva.run_job if folder is None else EvaCache(folder).run_job)
