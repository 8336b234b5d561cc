"""parr_ik_track's view for templates/_track.{h,c}.j2: every name, constant and comment, from the design only."""

from __future__ import annotations

import math

from parr_codegen import api
from parr_codegen.codegen.fixed_backend import ops_summary, ops_view, written_condition, written_range_q
from parr_codegen.fixedpoint.design import Lowered
from parr_codegen.fixedpoint.ops import c_int
from parr_codegen.fixedpoint.track_design import TrackDesign

LENGTH_FRAC_BITS = 20


def _mm(q: int) -> str:
    return f"{q * 2.0**-LENGTH_FRAC_BITS:.6f} mm"


#: the function parr_ik_track's actuator model calls for the lengths the pose needs: parr_ik without its reach
#: test (the reach is tested on the command parr_ik_track would write, not on the uncalibrated geometry)
GEOMETRY = "parr_ik_geometry"
#: the functions the paper model's parr_ik_track dispatches to
PAPER_CALLEES = ("parr_ik", "parr_ik_dopl", "parr_ik_inev")


def command_range_q(track: TrackDesign, low: Lowered, index: int) -> tuple[int, int]:
    """The int32 range of the command len[index] the actuator model computes inside the MAW: PARR_L0 + the
    proven range of u, before the reach test."""
    u_lo, u_hi = track.legs[index].u_range
    return (low.l0_q + math.floor(u_lo * 2**LENGTH_FRAC_BITS), low.l0_q + math.ceil(u_hi * 2**LENGTH_FRAC_BITS))


def output_range_q(track: TrackDesign, low: Lowered, index: int) -> tuple[int, int]:
    """The int32 range of len[index] whenever parr_ik_track writes it: the command's range cut to the actuators'
    reach where it is tested (actuator model), or the union of the written ranges of the three functions it
    dispatches to (paper model)."""
    if track.legs:
        lo, hi = command_range_q(track, low, index)
        return max(lo, low.reach_q[0]), min(hi, low.reach_q[1])
    ranges = [written_range_q(low.function(name), low, index) for name in PAPER_CALLEES]
    return min(r[0] for r in ranges), max(r[1] for r in ranges)


def reach_test(track: TrackDesign, low: Lowered) -> list[str]:
    """The C condition on cmd[] that refuses a command outside the actuators' reach: each leg's tests a line, on
    each side its proven range crosses ([] when none can); the template joins the lines with ||."""
    lo_m, hi_m = api.REACH_MACROS
    lines = []
    for i in range(len(track.legs)):
        lo, hi = command_range_q(track, low, i)
        terms = [f"(cmd[{i}] < {lo_m})"] if lo < low.reach_q[0] else []
        terms += [f"(cmd[{i}] > {hi_m})"] if hi > low.reach_q[1] else []
        lines += [" || ".join(terms)] if terms else []
    return lines


def can_refuse(track: TrackDesign, low: Lowered) -> bool:
    """parr_ik_track may return PARR_OUT_OF_REACH: its own test (actuator model) or a callee's (paper model)."""
    if track.legs:
        return bool(reach_test(track, low))
    return any(p.reach for name in PAPER_CALLEES for p in low.function(name).pieces)


def contract_view(track: TrackDesign, low: Lowered) -> dict:
    """The header's ACSL contract of parr_ik_track: parr_ik's MAW test, the statuses, each written length's int32
    range (inside the actuators' reach), and that a refused command leaves len and *t untouched."""
    fn = low.function("parr_ik")
    checks = [(api.limit_macro(a, "MIN"), a, api.limit_macro(a, "MAX")) for a in fn.args]
    outputs = []
    for i in range(2):
        lo, hi = output_range_q(track, low, i)
        outputs.append({"index": i, "lo": lo, "hi": hi, "lo_mm": f"{lo * 2.0 ** -LENGTH_FRAC_BITS:.3f}",
                        "hi_mm": f"{hi * 2.0 ** -LENGTH_FRAC_BITS:.3f}"})
    refuse = can_refuse(track, low)
    statuses = (*api.WRITTEN, *((api.Status.OUT_OF_REACH,) if refuse else ()))
    return {"outside": " || ".join(f"{a} < {lo} || {hi} < {a}" for lo, a, hi in checks),
            "inside": " && ".join(f"{lo} <= {a} <= {hi}" for lo, a, hi in checks),
            "statuses": " || ".join(f"\\result == {st.c_name}" for st in statuses), "outputs": outputs,
            "written": written_condition(),
            "reach": api.Status.OUT_OF_REACH.c_name if refuse else ""}


def track_view(track: TrackDesign, low: Lowered) -> dict:
    """Plain dicts for templates/_track.{h,c}.j2: every name, constant and comment computed here."""

    legs, slot = [], 0
    for i, leg in enumerate(track.legs):
        plays = []
        for p in leg.plays:
            plays.append({"slot": slot, "width": c_int(p.width_q), "weight": c_int(p.weight_q),
                          "home": c_int(p.home_q),
                          "comment": f"r' = {p.width:.6g} mm, w' = {p.weight:.9g} (Q{leg.shift}), "
                                     f"z = v_prev + d in [{p.state_range[0]:.4g}, {p.state_range[1]:.4g}] mm, "
                                     f"|state - exact| <= {p.error * 1e6:.3g} nm along any sequence"})
            slot += 1
        kern = "; ".join(f"{k.function}: degree {k.degree}, approx. error {k.approx_error:.2g} mm" for k in leg.kernels)
        legs.append({
            "index": i, "branch": leg.branch, "y_lo": c_int(leg.y_lo_q), "y_hi": c_int(leg.y_hi_q),
            "y_lo_mm": _mm(leg.y_lo_q), "y_hi_mm": _mm(leg.y_hi_q),
            "yc": leg.kernel_input or "yc", "c": leg.kernel_output,
            "kernel_title": kern or "h is the identity: v = y",
            "ops": ops_view(leg.kernel_ops), "ops_summary": ops_summary(leg.kernel_ops),
            "gain": c_int(leg.gain_q), "slope": f"INT64_C({leg.slope_q})", "gain_mm": f"{leg.gain:.9g}", "shift": leg.shift, "plays": plays,
            "v_home": c_int(leg.v_home_q), "v_home_mm": _mm(leg.v_home_q),
            "v_error_nm": f"{leg.v_error * 1e6:.3g}", "bound_nm": math.ceil(leg.bound * 1e6),
            "cmd_lo_mm": f"{command_range_q(track, low, i)[0] * 2.0**-LENGTH_FRAC_BITS:.3f}",
            "cmd_hi_mm": f"{command_range_q(track, low, i)[1] * 2.0**-LENGTH_FRAC_BITS:.3f}",
        })
    entry = api.STATEFUL[0]
    return {"signature": entry.signature, "bound_macro": entry.bound_macro, "init": entry.state.init,
            "c_type": entry.state.c_type, "model": track.model, "legs": legs, "state_words": track.state_words, "n_plays": track.n_plays,
            "state_bytes": 4 * track.state_words, "bound_nm": track.bound_nm,
            "contract": contract_view(track, low), "geometry": GEOMETRY,
            "reach": reach_test(track, low) if track.legs else []}
