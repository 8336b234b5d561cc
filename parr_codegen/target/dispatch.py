"""The test runners' call of API function number `id`, generated from the API so no runner names a function.

The host test driver (tests/c/host_runner.c) and the golden runner (target/c/golden_runner.c) include the
header this writes (templates/api_dispatch.h.j2) and call `parr_api_call(id, args, len)`; the numbers are the
functions' indices in `api.FUNCTIONS` (api.function_id).
"""

from __future__ import annotations

from pathlib import Path

from parr_codegen import api, templating

DISPATCH_HEADER = "parr_api_dispatch.h"


def _call_args(fn: api.Function) -> str:
    state = [f"&parr_api_state_{fn.name}"] if fn.state else []
    return ", ".join([*state, *(f"args[{i}]" for i in range(len(fn.angles))), api.OUT_PARAM])


def render_dispatch() -> str:
    functions = [{"id": api.function_id(f.name), "name": f.name, "state": f.state, "call": _call_args(f)}
                 for f in api.FUNCTIONS]
    return templating.environment().get_template("api_dispatch.h.j2").render(
        file_name=DISPATCH_HEADER, functions=functions, max_angles=api.MAX_ANGLES)


def write_dispatch(folder: Path) -> Path:
    """Write the dispatch header into folder (a build's include folder); returns its path."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / DISPATCH_HEADER
    path.write_text(render_dispatch())
    return path
