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
#: the servo command's proven bound, micro-degrees (0: *servo = gamma exactly)
SERVO_BOUND_MACRO = "PARR_ERROR_BOUND_IK_TRACK_SERVO_UDEG"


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


def _channel_view(track: TrackDesign, low: Lowered, i: int, slot: int) -> dict:
    """One channel's names, constants and comments: a leg (index 0, 1) or the servo (index 2)."""
    leg = track.channels[i]
    q = 2.0**-leg.frac
    unit = leg.unit

    def amount(x: float) -> str:
        return f"{x * 1e6:.3g} {leg.micro_unit}"

    plays = []
    for p in leg.plays:
        plays.append({"slot": slot, "width": c_int(p.width_q), "weight": c_int(p.weight_q),
                      "home": c_int(p.home_q),
                      "comment": f"r' = {p.width:.6g} {unit}, w' = {p.weight:.9g} (Q{leg.shift}), "
                                 f"z = v_prev + d in [{p.state_range[0]:.4g}, {p.state_range[1]:.4g}] {unit}, "
                                 f"|state - exact| <= {amount(p.error)} along any sequence"})
        slot += 1
    kern = "; ".join(f"{k.function}: degree {k.degree}, approx. error {k.approx_error:.2g} {unit}"
                     for k in leg.kernels)
    lo_q, hi_q = channel_range_q(track, low, i)
    if leg.is_servo:
        io = {"input": "gamma", "input_comment": "the AD/AB angle the pose needs, angle format", "out": "srv",
              "out_name": "*servo", "offset": "", "bound_text": f"{track.servo_bound_udeg} udeg"}
    else:
        io = {"input": f"l[{i}] - PARR_L0", "input_comment": "the stroke the pose needs", "out": f"cmd[{i}]",
              "out_name": f"len[{i}]", "offset": "PARR_L0 + ", "bound_text": f"{math.ceil(leg.bound * 1e6)} nm"}
    return io | {
        "index": i, "branch": leg.branch, "y_lo": c_int(leg.y_lo_q), "y_hi": c_int(leg.y_hi_q),
        "y_lo_mm": f"{leg.y_lo_q * q:.6f} {unit}", "y_hi_mm": f"{leg.y_hi_q * q:.6f} {unit}",
        "yc": leg.kernel_input or "yc", "c": leg.kernel_output,
        "c_const": c_int(leg.c_const_q) if leg.c_const_q else "",
        "c_const_text": f"-c0 = {leg.c_const_q * q:.6f} {unit}",
        "kernel_title": kern or ("h is v + c0: v = y - c0" if leg.c_const_q else "h is the identity: v = y"),
        "ops": ops_view(leg.kernel_ops), "ops_summary": ops_summary(leg.kernel_ops),
        "gain": c_int(leg.gain_q), "slope": f"INT64_C({leg.slope_q})", "gain_mm": f"{leg.gain:.9g}",
        "shift": leg.shift, "plays": plays,
        "v_home": c_int(leg.v_home_q), "v_home_mm": f"{leg.v_home_q * q:.6f} {unit}",
        "v_error_text": amount(leg.v_error), "v_error_nm": f"{leg.v_error * 1e6:.3g}",
        "bound_nm": math.ceil(leg.bound * 1e6),
        "cmd_lo_text": f"{lo_q * q:.3f} {unit}", "cmd_hi_text": f"{hi_q * q:.3f} {unit}",
    }


def channel_range_q(track: TrackDesign, low: Lowered, index: int) -> tuple[int, int]:
    """The int32 range of a channel's command before any reach test: command_range_q for a leg; for the servo the
    proven range of u (its command is u itself)."""
    ch = track.channels[index]
    if not ch.is_servo:
        return command_range_q(track, low, index)
    return math.floor(ch.u_range[0] * 2**ch.frac), math.ceil(ch.u_range[1] * 2**ch.frac)


def servo_range_q(track: TrackDesign, low: Lowered) -> tuple[int, int]:
    """The int32 range of *servo whenever parr_ik_track writes it: the servo channel's, or the MAW of gamma."""
    if track.servo is None:
        return low.limits_q["gamma"]
    return channel_range_q(track, low, len(track.legs))


def track_view(track: TrackDesign, low: Lowered) -> dict:
    """Plain dicts for templates/_track.{h,c}.j2: every name, constant and comment computed here."""
    channels = []
    for i in range(len(track.channels)):
        channels.append(_channel_view(track, low, i, track.first_slot(i)))
    legs = channels[:len(track.legs)]
    servo = channels[len(track.legs)] if track.servo is not None else None
    s_lo, s_hi = servo_range_q(track, low)
    entry = api.STATEFUL[0]
    return {"signature": entry.signature, "bound_macro": entry.bound_macro, "init": entry.state.init,
            "c_type": entry.state.c_type, "model": track.model, "legs": legs, "servo": servo,
            "channels": channels, "state_words": track.state_words, "n_plays": track.n_plays,
            "n_v": len(track.channels), "state_bytes": 4 * track.state_words, "bound_nm": track.bound_nm,
            "servo_bound_udeg": track.servo_bound_udeg, "servo_bound_macro": SERVO_BOUND_MACRO,
            "servo_lo": s_lo, "servo_hi": s_hi, "servo_lo_deg": f"{s_lo * 2.0**-low.angle_frac:.4f}",
            "servo_hi_deg": f"{s_hi * 2.0**-low.angle_frac:.4f}",
            "contract": contract_view(track, low), "geometry": GEOMETRY,
            "reach": reach_test(track, low) if track.legs else []}
