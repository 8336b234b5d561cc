"""The Eva analysis of parr_ik_track: every int32 input together with every state of a box that holds every
state reachable from parr_track_init.

The state box (`state_box`): each channel's (leg's, and the servo's) previous v in an interval that contains v at home and every v one call
can compute, and each play word d = z - v_prev in [-r', r'] (the invariant the C's one-sided updates rely on;
the C keeps d, not z, so the invariant is a box). The driver starts ONE call from ANY state in that box, with
every int32 input, and asserts that the state after it lies in the box again; parr_track_init's state lies in
it (checked here and asserted in the driver). By induction every reachable state lies in the box, so "no alarm
and every property valid from any state of the box" covers every call of every sequence.

parr_ik, parr_ik_dopl and parr_ik_inev are taken by their contracts (Eva's -eva-use-spec): their own analyses
prove those contracts for all int32 inputs, so this is assume-guarantee, not an assumption.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from parr_codegen.codegen.track_view import GEOMETRY, PAPER_CALLEES
from parr_codegen.evidence.boxes import Box, out_of_range_boxes
from parr_codegen.fixedpoint.design import Lowered
from parr_codegen.fixedpoint.model import track_init
from parr_codegen.fixedpoint.rules import INT32_MAX, INT32_MIN
from parr_codegen.fixedpoint.track_design import TrackDesign

#: the callees whose proven contracts stand for their bodies in the analysis of parr_ik_track: the paper model's,
#: and the actuator model's (parr_ik's lengths without its reach test, a static function of the .c)
CALLEES = PAPER_CALLEES
ACTUATOR_CALLEES = (GEOMETRY,)


def callees(design: TrackDesign) -> tuple[str, ...]:
    """The functions parr_ik_track calls, for this calibration's model."""
    return ACTUATOR_CALLEES if design.legs else CALLEES
@dataclass(frozen=True)
class StateWord:
    """lo <= t->field <= hi for every reachable state."""

    field: str          # "v[0]", "play[3]", "unused"
    lo: int
    hi: int
    what: str


def state_box(track: TrackDesign) -> tuple[StateWord, ...]:
    """The invariant box of parr_track_t, word by word (parr_track_t's order)."""
    if not track.legs:
        return (StateWord("unused", INT32_MIN, INT32_MAX, "never read"),)
    words, slot = [], 0
    for i, leg in enumerate(track.channels):
        scale = 2**leg.frac
        lo = min(math.floor(leg.v_range[0] * scale), leg.v_home_q)
        hi = max(math.ceil(leg.v_range[1] * scale), leg.v_home_q)
        words.append(StateWord(f"v[{i}]", lo, hi, f"{leg.branch}: v_prev, the proven range of v and v at home"))
    for leg in track.channels:
        for p in leg.plays:
            words.append(StateWord(f"play[{slot}]", -p.width_q, p.width_q, f"{leg.branch}: d = z - v_prev in [-r', r']"))
            slot += 1
    init = track_init(track)
    for w, x in zip(words, init):
        if not w.lo <= x <= w.hi:
            raise AssertionError(f"parr_track_init's {w.field} = {x} lies outside the state box [{w.lo}, {w.hi}]")
    return tuple(words)


def input_boxes(low: Lowered) -> tuple[Box, ...]:
    """parr_ik's range checks (parr_ik_track makes them by calling it), then the MAW as one box."""
    fn = low.function("parr_ik")
    maw = [low.limits_q[a] for a in fn.args]
    return (*out_of_range_boxes(fn, low), Box(tuple(r[0] for r in maw), tuple(r[1] for r in maw), "MAW"))
