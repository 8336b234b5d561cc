"""A numeric backend: the templates it renders and the typed view it builds from the lowered design.

Like SymForce's CodegenConfig: the renderer (codegen.render) builds what every backend shares (the API, the
header constants, the banner) and asks the backend for the rest. A backend reads the lowered design and nothing
else, and formats every number in its own type (int32 literals for fixed point, float or double literals).
"""

from __future__ import annotations

from typing import Any

from parr_codegen.fixedpoint.design import FunctionIR, Lowered

HEADER = "parr_kinematics.h"
SOURCE = "parr_kinematics.c"


class Backend:
    """The interface of a numeric backend; subclasses fill in the source template and the two views."""

    name: str = ""
    #: True: the C is integer-only with a proven bound (the header defines the bound macros)
    proven: bool = False
    source_template: str = ""
    header_template: str = "parr_kinematics.h.j2"

    @property
    def templates(self) -> dict[str, str]:
        """Output file -> template, the header first (the generation id is taken from its body)."""
        return {HEADER: self.header_template, SOURCE: self.source_template}

    def view(self, low: Lowered) -> dict[str, Any]:
        """What the templates of this backend need beyond the shared view (numeric type, literals)."""
        return {}

    def jacobian_view(self, low: Lowered) -> dict[str, Any] | None:
        """This backend's own view of parr_jacobian (None: the shared view is all its template needs)."""
        return None

    def function_view(self, fn: FunctionIR, low: Lowered) -> dict[str, Any]:
        """This backend's view of one API function (the template reads it as `f.backend`)."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name}>"
