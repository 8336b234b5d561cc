"""The Eva analysis drivers, one C file per job, rendered from the box partition (templates/evidence/)."""

from __future__ import annotations

from dataclasses import dataclass

from parr_codegen import __version__, templating
from parr_codegen.codegen.backend import HEADER
from parr_codegen.evidence.boxes import Box, FunctionBoxes, function_boxes
from parr_codegen.fixedpoint.design import Lowered

#: a function with more boxes than this is analysed in shares, so the two processes stay busy
SHARE_BOXES = 200


@dataclass(frozen=True)
class Job:
    name: str            # file stem of the driver and its log
    function: str
    boxes: tuple[Box, ...]
    driver: str          # C text


def partition(low: Lowered) -> list[FunctionBoxes]:
    return [function_boxes(fn, low) for fn in low.functions]


def jobs(low: Lowered, parts: list[FunctionBoxes], workers: int = 2) -> list[Job]:
    """Drivers for every function; large partitions are cut into `workers` or more shares of similar size."""
    env = templating.environment()
    tmpl = env.get_template("evidence/eva_driver.c.j2")
    out = []
    for fb in parts:
        n_shares = 1 if len(fb.boxes) <= SHARE_BOXES else max(workers, -(-len(fb.boxes) // (4 * SHARE_BOXES)))
        for s in range(n_shares):
            share = fb.boxes[s::n_shares]
            name = fb.function if n_shares == 1 else f"{fb.function}_{s + 1}of{n_shares}"
            note = "" if n_shares == 1 else f" (share {s + 1} of {n_shares}: every {n_shares}th box of {len(fb.boxes)})"
            text = tmpl.render(function=fb.function, version=__version__, boxes=share, chunk_note=note,
                               args=fb.args, header=HEADER, entry="eva_main", prior=(low.l0_q, -low.l0_q))
            out.append(Job(name, fb.function, share, text))
    return out
