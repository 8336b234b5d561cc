"""parr_ik_track's view for templates/_track.{h,c}.j2: every name, constant and comment, from the design only."""

from __future__ import annotations

import math

from parr_codegen import api
from parr_codegen.codegen.fixed_backend import ops_summary, ops_view
from parr_codegen.fixedpoint.ops import c_int
from parr_codegen.fixedpoint.track_design import TrackDesign

LENGTH_FRAC_BITS = 20


def _mm(q: int) -> str:
    return f"{q * 2.0**-LENGTH_FRAC_BITS:.6f} mm"


def track_view(track: TrackDesign) -> dict:
    """Plain dicts for templates/_track.{h,c}.j2: every name, constant and comment computed here."""

    legs, slot = [], 0
    for i, leg in enumerate(track.legs):
        plays = []
        for p in leg.plays:
            plays.append({"slot": slot, "width": c_int(p.width_q), "weight": c_int(p.weight_q),
                          "home": c_int(p.home_q),
                          "comment": f"r' = {p.width:.6g} mm, w' = {p.weight:.9g} (Q{leg.shift}), "
                                     f"state in [{p.state_range[0]:.4g}, {p.state_range[1]:.4g}] mm, "
                                     f"|state - exact| <= {p.error * 1e6:.3g} nm along any sequence"})
            slot += 1
        kern = "; ".join(f"{k.function}: degree {k.degree}, approx. error {k.approx_error:.2g} mm" for k in leg.kernels)
        legs.append({
            "index": i, "branch": leg.branch, "y_lo": c_int(leg.y_lo_q), "y_hi": c_int(leg.y_hi_q),
            "y_lo_mm": _mm(leg.y_lo_q), "y_hi_mm": _mm(leg.y_hi_q),
            "yc": leg.kernel_input or "yc", "c": leg.kernel_output,
            "kernel_title": kern or "h is the identity: v = y",
            "ops": ops_view(leg.kernel_ops), "ops_summary": ops_summary(leg.kernel_ops),
            "gain": c_int(leg.gain_q), "gain_mm": f"{leg.gain:.9g}", "shift": leg.shift, "plays": plays,
            "v_home": c_int(leg.v_home_q), "v_home_mm": _mm(leg.v_home_q),
            "v_error_nm": f"{leg.v_error * 1e6:.3g}", "bound_nm": math.ceil(leg.bound * 1e6),
        })
    entry = api.STATEFUL[0]
    return {"signature": entry.signature, "bound_macro": entry.bound_macro, "init": entry.state.init,
            "c_type": entry.state.c_type, "model": track.model, "legs": legs, "state_words": track.state_words, "n_plays": track.n_plays,
            "state_bytes": 4 * track.state_words, "bound_nm": track.bound_nm}
