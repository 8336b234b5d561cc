"""The layout that shows the pipeline, held by tests: imports point one way, and no file cites an issue number."""

from __future__ import annotations

import ast
import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
PACKAGE = REPO / "parr_codegen"


def _imports(path: Path) -> set[str]:
    """Every parr_codegen module a file imports (at any level, lazy imports included)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {m for m in out if m.startswith("parr_codegen")}


def _modules(sub: str) -> list[Path]:
    return sorted((PACKAGE / sub).glob("*.py")) if sub else [PACKAGE / "api.py"]


@pytest.mark.parametrize("sub, forbidden", [
    ("", ("parr_codegen.",)),                                           # the API is a leaf
    ("fixedpoint", ("parr_codegen.codegen", "parr_codegen.cli", "parr_codegen.target")),
    ("kinematics", ("parr_codegen.codegen", "parr_codegen.fixedpoint", "parr_codegen.cli", "parr_codegen.target")),
    ("inputs", ("parr_codegen.codegen", "parr_codegen.fixedpoint", "parr_codegen.cli", "parr_codegen.target")),
])
def test_imports_point_down_the_pipeline(sub, forbidden):
    for path in _modules(sub):
        bad = sorted(m for m in _imports(path) if m.startswith(forbidden))
        assert not bad, f"{path.relative_to(REPO)} imports {bad}"


@pytest.mark.parametrize("name", ["render.py", "backend.py", "fixed_backend.py", "float_backend.py"])
def test_rendering_reads_only_the_design(name):
    """No input file, no lowering, no derivation: the lowered design carries what the templates need."""
    imports = _imports(PACKAGE / "codegen" / name)
    bad = sorted(m for m in imports if m.startswith(("parr_codegen.codegen.lowering", "parr_codegen.codegen.generate",
                                                     "parr_codegen.inputs.tomlio", "parr_codegen.inputs.robot.",
                                                     "parr_codegen.kinematics.symbolic.derive")))
    assert not bad, f"{name} imports {bad}"
    assert not any(m.startswith("parr_codegen.inputs") for m in imports) or name == "float_backend.py", imports


def test_no_issue_numbers_in_code_docs_or_generated_files():
    files = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True, check=True).stdout.split()
    pattern = re.compile(r"\bissues?[\s-]*(?:#|no\.?|number)?\s*\d", re.IGNORECASE)
    hits = []
    for name in files:
        path = REPO / name
        if path.suffix in {".png", ".pdf", ".svg", ".ico"} or not path.is_file():
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        hits += [f"{name}:{i}: {line.strip()}" for i, line in enumerate(text.splitlines(), 1) if pattern.search(line)]
    assert not hits, "\n".join(hits[:20])


def _module_graph() -> dict[str, set[str]]:
    """{module: the parr_codegen modules it imports}, every import (lazy ones too) resolved to a module file."""
    modules = {}
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(REPO).with_suffix("")
        name = ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)
        modules[name] = path
    graph = {}
    for name, path in modules.items():
        deps = set()
        for m in _imports(path):
            while m and m not in modules:
                m = m.rpartition(".")[0]
            if m and m != name and m != "parr_codegen":
                deps.add(m)
        graph[name] = deps
    return graph


def test_no_import_cycles():
    """No module reaches itself through imports (Tarjan's strongly connected components)."""
    graph = _module_graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


@pytest.mark.parametrize("sub, allowed", [
    ("models", ("parr_codegen.errors", "parr_codegen.models")),          # the models are a layer below the rest
])
def test_the_model_layer_is_below_the_rest(sub, allowed):
    for path in _modules(sub):
        bad = sorted(m for m in _imports(path) if not m.startswith(allowed))
        assert not bad, f"{path.relative_to(REPO)} imports {bad}"


def test_inputs_never_import_the_calibration_package():
    for path in _modules("inputs"):
        bad = sorted(m for m in _imports(path) if m.startswith("parr_codegen.calibration"))
        assert not bad, f"{path.relative_to(REPO)} imports {bad}"
