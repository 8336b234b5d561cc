"""The Eva analysis drivers, one C file per job, rendered from the box partition (templates/evidence/)."""

from __future__ import annotations

from dataclasses import dataclass, replace

from parr_codegen import __version__, api, templating
from parr_codegen.codegen.backend import HEADER, SOURCE
from parr_codegen.codegen.track_view import GEOMETRY
from parr_codegen.evidence import track
from parr_codegen.evidence.boxes import Box, FunctionBoxes, function_boxes, rates_function_boxes
from parr_codegen.fixedpoint.design import Lowered

#: a function with more boxes than this is analysed in shares, so the two processes stay busy
SHARE_BOXES = 200


#: what the drivers start with in len[]: outside the actuators' reach, so that "a refused command leaves len
#: untouched" and "a written length lies in the reach" are two different claims for Eva
PRIOR = (0, -1)
#: what parr_jacobian's driver starts with in every element of jac: outside every element's proven range, for the
#: same reason
JACOBIAN_PRIOR = -2147483647


def output_of(low: Lowered, function: str) -> tuple[str, str]:
    """(declarations with their prior values, arguments) of the output arrays a driver passes to the function."""
    rd = low.rate_design(function)
    if rd is None:
        return f"int32_t {api.OUT_PARAM}[{api.N_OUTPUTS}] = {{ {PRIOR[0]}, {PRIOR[1]} }};", api.OUT_PARAM
    if function == api.RATES[0].name:   # parr_jacobian: jac[2][3]
        rows, cols = len(rd.jac), len(rd.jac[0])
        row = "{" + ", ".join([str(JACOBIAN_PRIOR)] * cols) + "}"
        return f"int32_t {api.JACOBIAN_PARAM}[{rows}][{cols}] = {{{', '.join([row] * rows)}}};", api.JACOBIAN_PARAM
    arrays: dict[str, int] = {}
    for w in rd.written:   # "len[0]", "rate[1]": one-dimensional arrays, in the order of the parameters
        name = w.lvalue.split("[")[0]
        arrays[name] = arrays.get(name, 0) + 1
    decls = [f"int32_t {name}[{n}] = {{ {PRIOR[0]}, {PRIOR[1]} }};" if name == api.OUT_PARAM else
             f"int32_t {name}[{n}] = {{ {', '.join([str(JACOBIAN_PRIOR)] * n)} }};" for name, n in arrays.items()]
    return " ".join(decls), ", ".join(arrays)


def call_args(low: Lowered, function: str, args: tuple[str, ...]) -> tuple[list[str], list[str]]:
    """(declarations, call arguments) of what a driver passes besides the boxes' int32 values: a rates-family
    function's array inputs (force[2]) are built from their elements' box values (force_l1, force_l2); every other
    argument is its box value."""
    rd = low.rate_design(function)
    if rd is None:
        return [], list(args)
    arrays: dict[str, list[str]] = {}
    for a in rd.args:
        if a.c_expr:
            arrays.setdefault(a.c_expr.split("[")[0], []).append(a.name)
    decls = [f"const int32_t {name}[{len(els)}] = {{ {', '.join(els)} }};" for name, els in arrays.items()]
    in_arrays = {e for els in arrays.values() for e in els}
    order = [p.split()[-1].split("[")[0] for p in rd.api.params]
    call = sorted([a for a in args if a not in in_arrays] + list(arrays), key=order.index)
    return decls, call


@dataclass(frozen=True)
class Job:
    name: str            # file stem of the driver and its log
    function: str
    boxes: tuple[Box, ...]
    driver: str          # C text
    use_spec: tuple[str, ...] = ()   # callees Eva takes by their (separately proven) contracts
    includes_source: bool = False    # the driver #includes the .c (a static function): analyse it alone


def partition(low: Lowered) -> list[FunctionBoxes]:
    """The stateless functions' partitions (and parr_ik_geometry's, a static function the actuator model's
    parr_ik_track calls), then parr_ik_track's input boxes (its state: track.state_box)."""
    parts = [function_boxes(fn, low) for fn in low.functions]
    if low.uses_geometry:
        parts.append(replace(function_boxes(low.geometry, low), function=GEOMETRY))
    if low.track is not None:
        entry = api.STATEFUL[0]
        parts.append(FunctionBoxes(entry.name, entry.angles, track.input_boxes(low), 0))
    parts += [rates_function_boxes(rd, low) for rd in low.rates]
    return parts


def jobs(low: Lowered, parts: list[FunctionBoxes], workers: int = 2) -> list[Job]:
    """Drivers for every function; large partitions are cut into `workers` or more shares of similar size."""
    env = templating.environment()
    tmpl = env.get_template("evidence/eva_driver.c.j2")
    out = []
    for fb in parts:
        if low.track is not None and fb.function == api.STATEFUL[0].name:
            out += track_jobs(low, fb)
            continue
        n_shares = 1 if len(fb.boxes) <= SHARE_BOXES else max(workers, -(-len(fb.boxes) // (4 * SHARE_BOXES)))
        for s in range(n_shares):
            share = fb.boxes[s::n_shares]
            name = fb.function if n_shares == 1 else f"{fb.function}_{s + 1}of{n_shares}"
            note = "" if n_shares == 1 else f" (share {s + 1} of {n_shares}: every {n_shares}th box of {len(fb.boxes)})"
            static = fb.function == GEOMETRY
            out_decl, out_arg = output_of(low, fb.function)
            text = tmpl.render(function=fb.function, version=__version__, boxes=share, chunk_note=note,
                               args=list(fb.args), header=SOURCE if static else HEADER, entry="eva_main",
                               out_decl=out_decl, out_arg=out_arg, call=call_args(low, fb.function, fb.args))
            out.append(Job(name, fb.function, share, text, includes_source=static))
    return out


def track_jobs(low: Lowered, fb: FunctionBoxes) -> list[Job]:
    """parr_ik_track: one call from any state of the invariant box, every int32 input (evidence/track.py).

    Two analyses: the MAW with the callees' proven contracts, and the out-of-range boxes (the paper model's
    callees run there with their bodies and return at their range checks; the actuator model's contract serves
    there too). Both models pass a local array to their callees and write len themselves, after their own test
    of the reach, so "refused ==> len untouched, written ==> inside the reach" follows from parr_ik_track's code
    and not from a relation between a callee's status and its output (which Eva's intervals cannot carry).
    """
    entry = api.STATEFUL[0]
    tmpl = templating.environment().get_template("evidence/eva_track.c.j2")
    callees = track.callees(low.track)
    groups = ([b for b in fb.boxes if b.region.startswith("out of range")], callees if low.track.legs else ()), \
        ([b for b in fb.boxes if not b.region.startswith("out of range")], callees)
    out = []
    for n, (share, use_spec) in enumerate(groups, start=1):
        text = tmpl.render(function=fb.function, version=__version__, boxes=share, args=fb.args, header=HEADER,
                           entry="eva_main", prior=PRIOR, state=track.state_box(low.track),
                           init=entry.state.init, callees=use_spec, share=f"share {n} of {len(groups)}",
                           total=len(fb.boxes))
        out.append(Job(f"{fb.function}_{n}of{len(groups)}", fb.function, tuple(share), text, use_spec))
    return out
