"""The default --out of `generate` and `check`: the firmware folder of the parr-codegen checkout you are in.

Why a rule: `firmware_stub/generated/` means something only inside a checkout of this repository, where the
firmware stub builds from it and CI checks it. An installed tool run from any other folder must not invent
`./firmware_stub/generated/` there, so outside a checkout --out is required (exit 2 with a message). Inside a
checkout, from its root or any folder below it, the default is the checkout's own `firmware_stub/generated/`, so
running from `firmware_stub/` does not create `firmware_stub/firmware_stub/generated/`.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

from parr_codegen.cli.errors import bad_option

#: where the generated firmware lives in a checkout, relative to its root
CHECKOUT_OUT = Path("firmware_stub") / "generated"
PROJECT_NAME = "parr-codegen"


def is_checkout(folder: Path) -> bool:
    """A parr-codegen source tree: its pyproject.toml names the project and it has the firmware stub."""
    pyproject = folder / "pyproject.toml"
    if not (pyproject.is_file() and (folder / "firmware_stub").is_dir()):
        return False
    try:
        doc = tomllib.loads(pyproject.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False
    project = doc.get("project")
    return isinstance(project, dict) and project.get("name") == PROJECT_NAME


def find_checkout(start: Path | None = None) -> Path | None:
    """The root of the checkout holding `start` (default: the current folder), or None outside any."""
    here = (start if start is not None else Path.cwd()).resolve()
    return next((folder for folder in (here, *here.parents) if is_checkout(folder)), None)


def resolve_out(out: Path | None) -> Path:
    """--out as given, or the checkout's firmware folder (relative to the current folder when below it)."""
    if out is not None:
        return out
    root = find_checkout()
    if root is None:
        raise bad_option("--out", f"required outside a {PROJECT_NAME} checkout (the default "
                                  f"{CHECKOUT_OUT.as_posix()}/ exists only in one); give the output folder")
    return Path(os.path.relpath(root / CHECKOUT_OUT))
