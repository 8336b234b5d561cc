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
