"""The one way to load a jinja2 template: through the installed package, never a path into the source tree."""

from __future__ import annotations

import jinja2


def environment(*, autoescape: bool = False) -> jinja2.Environment:
    """A strict environment over `parr_codegen.templates` (the repository's top-level templates/ folder)."""
    return jinja2.Environment(loader=jinja2.PackageLoader("parr_codegen.templates", "."),
                              undefined=jinja2.StrictUndefined, autoescape=autoescape,
                              trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True)
