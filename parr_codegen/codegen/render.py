"""Rendering: the lowered design -> the view every backend shares + the backend's own view -> jinja2 -> texts.

It reads the lowered design (fixedpoint.design) and the backend (codegen.backend) and nothing else: no input
file, no calibration, no lowering. The templates under templates/ receive plain dicts and do no arithmetic. The
renderer injects the provenance banner (tool version, input names and sha256, "DO NOT EDIT") so no template
repeats it.
"""

from __future__ import annotations

import hashlib
import math
from typing import Any

import jinja2

from parr_codegen import __version__, api, templating
from parr_codegen.codegen.backend import HEADER, Backend
from parr_codegen.codegen.rates_view import rates_view
from parr_codegen.codegen.track_view import GEOMETRY, track_view
from parr_codegen.fixedpoint.design import FunctionIR, Lowered
from parr_codegen.fixedpoint.ops import c_int


def environment() -> jinja2.Environment:
    return templating.environment()


def function_view(fn: FunctionIR, low: Lowered, backend: Backend) -> dict[str, Any]:
    """One API function as every backend shows it, with the backend's own view under `backend`."""
    entry = fn.api
    return {
        "name": fn.name, "signature": entry.signature, "doc": entry.doc, "method": entry.method,
        "bound_nm": math.ceil(fn.bound * 1e6), "bound_macro": entry.bound_macro,
        "checks": [{"arg": a, "min": api.limit_macro(a, "MIN"), "max": api.limit_macro(a, "MAX")} for a in fn.args],
        "backend": backend.function_view(fn, low),
    }


def geometry_view(low: Lowered, backend: Backend) -> dict[str, Any] | None:
    """parr_ik without its reach test (parr_ik_track's actuator model calls it), as function_view shows parr_ik."""
    if not low.uses_geometry:
        return None
    view = function_view(low.geometry, low, backend)
    return view | {"name": GEOMETRY, "signature": view["signature"].replace(low.geometry.name + "(", GEOMETRY + "(", 1)}


def statuses_view() -> list[dict[str, Any]]:
    """parr_status_t's members, their comments aligned in one column (a long comment continues under itself)."""
    members = list(api.Status)
    decls = [s.c_name + (f" = {int(s)}" if i == 0 else "") + ("," if i < len(members) - 1 else "")
             for i, s in enumerate(members)]
    width = max(len(d) for d in decls) + 2
    return [{"decl": d, "pad": width - len(d), "doc": s.doc, "indent": 4 + width + 3}
            for d, s in zip(decls, members)]


def generation_id(texts_key: str) -> str:
    return "0x" + hashlib.sha256(texts_key.encode()).hexdigest()[:8] + "u"


def context(low: Lowered, backend: Backend) -> dict[str, Any]:
    """The templates' context: the shared view of the design, then the backend's."""
    af, lf = low.angle_frac, low.length_frac
    lsb = 2.0**-af
    limits = []
    for ax, limits_q in low.limits_q.items():
        for end, q in zip(("MIN", "MAX"), limits_q):
            limits.append({"name": api.limit_macro(ax, end), "value": c_int(q), "comment": f"{q * lsb:g} deg"})
    domains = []
    for d in low.domains:
        note = " (assumed)" if d.assumed else ""
        for end, q, deg in (("MIN", d.lo_q, d.lo_deg), ("MAX", d.hi_q, d.hi_deg)):
            domains.append({"name": api.domain_macro(d.motion, end), "value": c_int(q), "comment": f"{deg:g} deg{note}"})
    act = low.actuator
    funcs = [function_view(f, low, backend) for f in low.functions]
    rates = [rates_view(rd, low) for rd in low.rates]   # each once: the float templates read them by name
    rates_by_name = {v["name"]: v for v in rates}
    bound_detail = ", ".join(f"{f['name']} {f['bound_nm']} nm" for f in funcs)
    return {
        "version": __version__, "numeric": backend.name, "calibration_id": f"0x{low.inputs.calibration_id:08X}u",
        "angle_frac": af, "length_frac": lf, "l0_mm": f"{low.l0:.6f}", "l0": c_int(low.l0_q),
        "proven": backend.proven, "bound_nm": low.bound_nm, "bound_detail": bound_detail,
        "limits": limits, "domains": domains, "functions": funcs, "statuses": statuses_view(),
        "status": {st.name: st.c_name for st in api.Status},
        "bound_macro": api.BOUND_MACRO,
        "pulses_per_step": act.pulses_per_step, "mm_per_step": f"{act.mm_per_step:g}", "stroke_mm": f"{act.stroke_mm:g}",
        "step_length": c_int(act.step_q), "stroke_length": c_int(act.stroke_q),
        "reach_lo": c_int(low.reach_q[0]), "reach_hi": c_int(low.reach_q[1]),
        "reach_lo_mm": f"{low.reach_mm[0]:g}", "reach_hi_mm": f"{low.reach_mm[1]:g}",
        "reach_assumed": low.reach_assumed,
        "header": HEADER, "guard": "PARR_KINEMATICS_H",
        "track": track_view(low.track, low) if low.track is not None else None,
        "geometry": geometry_view(low, backend), "geometry_name": GEOMETRY,
        # the rates family's header parts (every backend) and sources (the fixed backend), and a float backend's own body for it
        "rates": rates,
        "jacobian": rates_by_name.get("parr_jacobian"),
        "ik_rates": rates_by_name.get("parr_ik_rates"),
        "joint_torques": rates_by_name.get("parr_joint_torques"),
        "float_jacobian": backend.jacobian_view(low) if not backend.proven else None,
        **backend.view(low),
    }


def bounds_by_function(low: Lowered) -> list[tuple[str, int, str]]:
    """(function, proven bound in nm rounded up, note): parr_ik_track first, then the API functions in order."""
    rows = []
    if low.track is not None:
        entry = api.STATEFUL[0]
        rows.append((entry.name, low.track.bound_nm, f" along any sequence ({entry.bound_macro}; the calibrated "
                                                     f"entry point, {low.track.model} model)"))
    rows += [(f.name, math.ceil(f.bound * 1e6), f" ({f.api.bound_macro})") for f in low.functions]
    return rows


def banner(file_name: str, low: Lowered, command: str, numeric: str, bound_nm: int | None) -> str:
    """Provenance: tool version, input names and sha256, "DO NOT EDIT" and the command; never a date, an
    absolute path or anything else of the environment."""
    inputs = low.inputs
    lines = [
        f"{file_name}: generated by parr-codegen {__version__}, numeric backend: {numeric}",
        f"DO NOT EDIT - regenerate with: {command}",
        "Inputs:",
        f"  robot        {inputs.robot_name}  sha256 {inputs.robot_sha256}",
        f"  calibration  {inputs.calibration_name}  sha256 {inputs.calibration_sha256}",
    ]
    if bound_nm is not None:
        lines += ["Proven |C - exact model| over the MAW, per function (the calibrated entry point first):",
                  *(f"  {name:<14}{nm:>5} nm{note}" for name, nm, note in bounds_by_function(low))]
    return "/*\n" + "".join(f" * {ln}".rstrip() + "\n" for ln in lines) + " */\n"


def render(low: Lowered, backend: Backend, command: str) -> dict[str, str]:
    """The design through the backend's templates: {file name: text}, each with its banner."""
    env = environment()
    ctx = context(low, backend)
    templates = backend.templates
    body_h = env.get_template(templates[HEADER]).render(ctx, generation_id="")
    inputs = low.inputs
    ctx["generation_id"] = generation_id(inputs.robot_sha256 + inputs.calibration_sha256 + backend.name
                                         + __version__ + body_h)
    bound = low.bound_nm if backend.proven else None
    return {name: banner(name, low, command, backend.name, bound) + "\n" + env.get_template(tmpl).render(ctx)
            for name, tmpl in templates.items()}
