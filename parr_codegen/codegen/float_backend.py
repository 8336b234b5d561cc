"""The float32/float64 backends: the same API and kinematics in plain floating-point C with <math.h>.

They are the baseline a user would otherwise write (or use on a controller with an FPU): the bench compares
their instruction counts and accuracy with the fixed-point backend. Expressions come from the design's exact
kinematics (the same SymPy derivation); the printer only formats them, every literal in the backend's type.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from sympy.codegen.ast import float32, real
from sympy.printing.c import C99CodePrinter

from parr_codegen.api import Family, limit_macro
from parr_codegen.codegen.backend import Backend
from parr_codegen.codegen.fixed_backend import helpers_used
from parr_codegen.fixedpoint.design import FunctionIR, Lowered
from parr_codegen.inputs.calibration import AXIS_MOTIONS, BRANCHES
from parr_codegen.kinematics.statics import MM_PER_DEG_TO_M_PER_RAD
from parr_codegen.kinematics.symbolic import TRIG


def _range_check(checks: list[tuple[str, str, str]], indent: str = "    ", width: int = 120) -> str:
    """`if (a < MIN || a > MAX || ...) {` for every angle argument, wrapped greedily at `width` columns."""
    terms = [f"{a} < {lo} || {a} > {hi}" for a, lo, hi in checks]
    lines = [f"{indent}if ({terms[0]}"]
    for t in terms[1:]:
        if len(lines[-1]) + len(f" || {t}") + len(") {") > width:
            lines[-1] += " ||"
            lines.append(f"{indent}    {t}")
        else:
            lines[-1] += f" || {t}"
    return "\n".join(lines) + ") {"


class FloatBackend(Backend):
    """One floating-point type: its C type, its <math.h> functions, its literal suffix."""

    source_template = "float_kinematics.c.j2"

    def __init__(self, name: str, real_type: str, suffix: str, math_suffix: str):
        self.name = name
        self.real = real_type
        self.suffix = suffix                 # of a literal: "F" for float
        self.math = {f: f + math_suffix for f in ("sin", "cos", "sqrt", "floor")}
        self._families: dict[Family, Callable[[FunctionIR, Lowered], dict[str, Any]]] = {
            Family.IK: self._ik_view, Family.SINGLE_AXIS: self._single_axis_view}

    @property
    def families(self) -> frozenset[Family]:
        """The API families this backend can print."""
        return frozenset(self._families)

    def printer(self) -> C99CodePrinter:
        return C99CodePrinter({"type_aliases": {real: float32}} if self.real == "float" else {})

    def lit(self, x: float) -> str:
        return f"{x!r}{self.suffix}"

    def horner(self, coeffs: tuple[float, ...], var: str) -> str:
        expr = self.lit(coeffs[0])
        for c in coeffs[1:]:
            expr = f"({expr}) * {var} + {self.lit(c)}"
        return expr

    def view(self, low: Lowered) -> dict[str, Any]:
        return {"real": self.real, **self.math, "suffix": self.suffix,
                "deg_to_rad": self.lit(math.pi / 180 * 2.0**-low.angle_frac),
                "lsb_deg": self.lit(2.0**-low.angle_frac),
                "length_scale": self.lit(2.0**low.length_frac),
                "half": self.lit(0.5),
                "helpers": helpers_used(low, functions=False)}

    def function_view(self, fn: FunctionIR, low: Lowered) -> dict[str, Any]:
        entry = fn.api
        v = self._families[entry.family](fn, low)
        v["range_check"] = _range_check([(a, limit_macro(a, "MIN"), limit_macro(a, "MAX")) for a in entry.angles])
        v["family"] = entry.family.value
        return v

    def _ik_view(self, fn: FunctionIR, low: Lowered) -> dict[str, Any]:
        pr = self.printer()
        return {"even": pr.doprint(low.exact.even), "odd": pr.doprint(low.exact.odd),
                "trig": [{"axis": ax, "s": TRIG[ax][0].name, "c": TRIG[ax][1].name} for ax in fn.args]}

    def jacobian_view(self, low: Lowered) -> dict[str, Any] | None:
        """parr_jacobian in this type: parr_ik's lengths and reach test, then H (pi/180)/l from E's and O's half
        derivatives, each element rounded to the Jacobian format the fixed design chose."""
        jd = low.jacobian
        if jd is None:
            return None
        pr, exact = self.printer(), low.exact
        axes = jd.api.angles
        return {"trig": [{"axis": ax, "s": TRIG[ax][0].name, "c": TRIG[ax][1].name} for ax in axes],
                "even": pr.doprint(exact.even), "odd": pr.doprint(exact.odd),
                "terms": [{"axis": ax, "de": pr.doprint(de), "do": pr.doprint(do)}
                          for ax, de, do in zip(axes, exact.half_d_even, exact.half_d_odd)],
                "k": self.lit(math.pi / 180), "scale": self.lit(2.0**jd.frac), **self._rates_scales(low)}

    def _rates_scales(self, low: Lowered) -> dict[str, str]:
        """parr_ik_rates' and parr_joint_torques' formats in this type: scales, LSBs and the torque constant."""
        out = {}
        rd = low.rate_design("parr_ik_rates")
        if rd is not None:
            out |= {"speed_scale": self.lit(2.0**rd.frac), "rate_lsb": self.lit(2.0**-rd.args[0].frac)}
        td = low.rate_design("parr_joint_torques")
        if td is not None:
            out |= {"torque_scale": self.lit(2.0**td.frac), "torque_lsb": self.lit(2.0**-td.frac),
                    "force_lsb": self.lit(2.0**-td.args[0].frac), "torque_per_force": self.lit(MM_PER_DEG_TO_M_PER_RAD)}
        return out

    def _single_axis_view(self, fn: FunctionIR, low: Lowered) -> dict[str, Any]:
        pr, axis, exact = self.printer(), fn.api.axis, low.exact
        pieces = []
        for motion in AXIS_MOTIONS[axis]:
            corr = [exact.correction(motion, b) for b in BRANCHES]
            pieces.append({
                "motion": motion, "lo": self.lit(corr[0].lo_deg), "hi": self.lit(corr[0].hi_deg),
                "dl": [self.horner(c.coefficients, "th") for c in corr],
                "equations": "/".join(sorted({c.equation for c in corr if c.equation})),
            })
        return {"arg": axis, "s": TRIG[axis][0].name, "c": TRIG[axis][1].name,
                "l_sq": [pr.doprint(e) for e in exact.single_axis_l_sq[axis]], "pos": pieces[0], "neg": pieces[1]}


FLOAT32 = FloatBackend("float32", "float", "F", "f")
FLOAT64 = FloatBackend("float64", "double", "", "")
