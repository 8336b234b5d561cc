"""The float32/float64 backends: the same API and kinematics in plain floating-point C with <math.h>.

They are the baseline a user would otherwise write (or use on a controller with an FPU): the bench compares
their instruction counts and accuracy with the fixed-point backend. Expressions come from the same SymPy
derivation; the printer only formats them.
"""

from __future__ import annotations

import math
from typing import Any

from sympy.codegen.ast import float32, real
from sympy.printing.c import C99CodePrinter

from parr_codegen.fixedpoint.design import Lowered
from parr_codegen.inputs.calibration import AXIS_MOTIONS, BRANCHES, Calibration
from parr_codegen.kinematics.symbolic import TRIG, Derivation, nested

NUMERIC = {
    "float64": {"real": "double", "sin": "sin", "cos": "cos", "sqrt": "sqrt", "floor": "floor", "suffix": ""},
    "float32": {"real": "float", "sin": "sinf", "cos": "cosf", "sqrt": "sqrtf", "floor": "floorf", "suffix": "F"},
}


def _printer(numeric: str) -> C99CodePrinter:
    return C99CodePrinter({"type_aliases": {real: float32}} if numeric == "float32" else {})


def _lit(x: float, numeric: str) -> str:
    return f"{x!r}{NUMERIC[numeric]['suffix']}"


def _horner_c(coeffs: tuple[float, ...], var: str, numeric: str) -> str:
    expr = _lit(coeffs[0], numeric)
    for c in coeffs[1:]:
        expr = f"({expr}) * {var} + {_lit(c, numeric)}"
    return expr


def view(cal: Calibration, deriv: Derivation, low: Lowered, numeric: str) -> dict[str, Any]:
    pr = _printer(numeric)
    single = {}
    for axis, (pos, neg) in AXIS_MOTIONS.items():
        l_sq = deriv.single_axis_l_sq(axis)
        pieces = []
        for motion in (pos, neg):
            lo, hi = cal.get(motion, "l1").domain_deg
            pieces.append({
                "motion": motion, "lo": _lit(lo, numeric), "hi": _lit(hi, numeric),
                "dl": [_horner_c(cal.get(motion, b).coefficients, "th", numeric) for b in BRANCHES],
                "equations": "/".join(sorted({cal.get(motion, b).equation for b in BRANCHES if cal.get(motion, b).equation})),
            })
        single[axis] = {"s": TRIG[axis][0].name, "c": TRIG[axis][1].name,
                        "l_sq": [pr.doprint(e) for e in l_sq], "pos": pieces[0], "neg": pieces[1]}
    return {
        **NUMERIC[numeric],
        "deg_to_rad": _lit(math.pi / 180 * 2.0**-low.angle_frac, numeric),
        "lsb_deg": _lit(2.0**-low.angle_frac, numeric),
        "length_scale": _lit(2.0**low.length_frac, numeric),
        "half": _lit(0.5, numeric),
        "even": pr.doprint(nested(deriv.even)), "odd": pr.doprint(nested(deriv.odd)),
        "trig": [{"axis": ax, "s": TRIG[ax][0].name, "c": TRIG[ax][1].name} for ax in ("alpha", "beta", "gamma")],
        "dopl": single["alpha"], "inev": single["beta"],
    }
