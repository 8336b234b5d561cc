"""The Eva analysis drivers, one C file per job, rendered from the box partition (templates/evidence/)."""

from __future__ import annotations

from dataclasses import dataclass, replace

from parr_codegen import __version__, api, templating
from parr_codegen.codegen.backend import HEADER, SOURCE
from parr_codegen.codegen.track_view import GEOMETRY
from parr_codegen.evidence import track
from parr_codegen.evidence.boxes import Box, FunctionBoxes, function_boxes
from parr_codegen.fixedpoint.design import Lowered

#: a function with more boxes than this is analysed in shares, so the two processes stay busy
SHARE_BOXES = 200


#: what the drivers start with in len[]: outside the actuators' reach, so that "a refused command leaves len
#: untouched" and "a written length lies in the reach" are two different claims for Eva
PRIOR = (0, -1)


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
            text = tmpl.render(function=fb.function, version=__version__, boxes=share, chunk_note=note,
                               args=fb.args, header=SOURCE if static else HEADER, entry="eva_main", prior=PRIOR)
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
