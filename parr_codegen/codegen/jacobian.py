"""Fixed-point lowering of parr_jacobian: J_ik = d l_i / d angle_k in mm/deg, proven like parr_ik.

J_ik = H_ik (pi/180) / l_i with H_ik = (1/2) d(l_i^2)/d theta_k (kinematics.jacobian). Why this shape:
* parr_ik's ops up to its lengths are reused as they are (lowering.ik_stage): the same sin/cos, the same l^2,
  the same l_i, hence the very same reach test and PARR_OUT_OF_REACH rule as parr_ik;
* H_ik = dE_k +- dO_k, with dE, dO the derivatives of parr_ik's E and O: the legs share the polynomials as
  parr_ik's l^2 = E +- O does, lowered by the same expression lowering in the same sin/cos symbols;
* (pi/180) / l_i comes from a table of cubic segments in t_li (parr_ik's normalised l^2), on the same proven
  interval as the square-root table: no division and no new transcendental function on the Cortex-M3;
* one product per element then lands in the Jacobian format, chosen from the proven range of all six.

The IR carries every rounding and approximation error to the outputs (fixedpoint.ir); the bound is the largest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import mpmath
import numpy as np
import sympy as sp

from parr_codegen import api
from parr_codegen.api import JACOBIAN_SHAPE, Function, Status
from parr_codegen.codegen.lowering import IKStage, LoweringContext, ik_stage, lower_expr, reach_checks
from parr_codegen.errors import GenerationError
from parr_codegen.fixedpoint.design import Piece
from parr_codegen.fixedpoint.factor import cheapest_nesting
from parr_codegen.fixedpoint.fusion import rotate
from parr_codegen.fixedpoint.ir import Builder
from parr_codegen.fixedpoint.kernel_info import KernelInfo
from parr_codegen.fixedpoint.kernels import raw_range, renormalize, table_kernel
from parr_codegen.fixedpoint.rates_design import (FORCE_GAIN_PREFIX, RSQRT_PARAM, OutputLimit, RangedArg, RatesDesign,
                                                  Written)
from parr_codegen.fixedpoint.rules import frac_for_range
from parr_codegen.fixedpoint.segments import SegmentTable, fit_table, horner_fits
from parr_codegen.inputs.robot import AXES
from parr_codegen.kinematics.jacobian import half_d_dtheta
from parr_codegen.kinematics.statics import MM_PER_DEG_TO_M_PER_RAD
from parr_codegen.kinematics.symbolic import HORNER_ORDER, TRIG, nested

RSQRT_TABLE = "parr_rsqrt_table"
RSQRT_DEGREE = 3
#: |(pi/180)/l approximation| relative to its largest value, each segment: 17 cubic segments on the bundled robot
#: (272 B of flash; 2e-8 took 33, 528 B, and the whole file past 4 KiB once parr_joint_torques joined). The
#: rates family's bounds stay far inside their 1e-5 share of full scale (parr_jacobian about 5 nm/deg of 160)
RSQRT_REL_TARGET = 1e-6
#: the bound may take at most this share of the output format's full-scale range (2^32 LSBs)
FULL_SCALE_SHARE = 1e-5
DEG = math.pi / 180


def rsqrt_table(b: Builder, ts: tuple[str, str], s_c: float, s_h: float) -> SegmentTable:
    """r = (pi/180) / sqrt(s_c + s_h t) as cubic segments over the integers parr_ik's t ops may hold.

    |r''(t)| = (3/4) (pi/180) s_h^2 (s_c + s_h t)^(-5/2): largest at a segment's low end."""
    lo_q, hi_q = raw_range(b, list(ts))
    frac = b[ts[0]].frac
    s_min = s_c + s_h * lo_q * 2.0**-frac
    if s_min <= 0:
        raise GenerationError(f"the proven l^2 interval reaches {s_min:.3g} mm^2: no 1/l table")
    r_max = DEG / math.sqrt(s_min)
    best_frac = frac_for_range(r_max * 1.001)

    def f2(a: float, _b: float) -> float:
        return 0.75 * DEG * s_h * s_h / (s_c + s_h * a) ** 2.5

    deg_mp = mpmath.pi / 180
    for relax in (1, 2, 4, 8):   # a wider l^2 interval (another robot) may need a coarser share
        # a segment may start below the proven l^2 interval, where r is larger: one bit less of format if the
        # Horner chain's range would not fit the finest
        for out_frac in (best_frac, best_frac - 1):
            try:
                table = fit_table(RSQRT_TABLE, "(pi/180)/l = (pi/180)/sqrt(s_c + s_h t)",
                                  lambda t: DEG / np.sqrt(s_c + s_h * t),
                                  lambda t: deg_mp / mpmath.sqrt(mpmath.mpf(s_c) + mpmath.mpf(s_h) * t), f2, lo_q,
                                  hi_q, frac, out_frac, RSQRT_DEGREE, relax * RSQRT_REL_TARGET * r_max,
                                  params=(("s_c", s_c), ("s_h", s_h), (RSQRT_PARAM, 1.0)), unit="rad/(deg mm)")
            except GenerationError:
                continue
            if horner_fits(table):
                return table
    raise GenerationError("no (pi/180)/l table within the flash limit meets the Jacobian's target")


def half_derivatives(ctx: LoweringContext, phases: dict[str, float]) -> tuple[list[sp.Expr], list[sp.Expr], float]:
    """(dE_k, dO_k for k = alpha, beta, gamma, the dropped bound): half the derivatives per radian of parr_ik's E
    and O (l_i^2 = E +- O, so H_1k = dE_k + dO_k, H_2k = dE_k - dO_k), in the symbols of parr_ik's kernels (rotated on a fused axis:
    d/d theta = d/d (theta - phase))."""
    d_even = [half_d_dtheta(ctx.deriv.even, ax) for ax in AXES]
    d_odd = [half_d_dtheta(ctx.deriv.odd, ax) for ax in AXES]
    dropped = 0.0
    for ax, psi in phases.items():
        exprs, d = rotate(d_even + d_odd, *TRIG[ax], psi)
        d_even, d_odd, dropped = exprs[:3], exprs[3:], dropped + d
    return d_even, d_odd, dropped


def _nest(expr: sp.Expr, factor: bool) -> sp.Expr:
    return cheapest_nesting(expr, HORNER_ORDER) if factor else nested(expr)


@dataclass
class HStage:
    """parr_ik's stage continued by H_ik (mm^2/rad, renormalised) and r_i = (pi/180)/l_i: what every function of
    the rates family starts from."""

    st: IKStage
    h: list[list[str]]             # [leg][axis]: H_ik, renormalised (an exact shift) for the product that reads it
    r: list[str]                   # (pi/180)/l_i, rad/(deg mm)
    kernels: list[KernelInfo]
    table: SegmentTable
    dropped: float

    @property
    def factors(self) -> tuple[str, ...]:
        return (*(n for row in self.h for n in row), *self.r)


def h_stage(ctx: LoweringContext, entry: Function) -> HStage:
    """parr_ik's stage, H = dE +- dO in the same sin/cos, and (pi/180)/l from a table in parr_ik's t_li."""
    st = ik_stage(ctx, entry)
    b = st.b
    d_even, d_odd, dropped = half_derivatives(ctx, st.phases)
    renorm = not ctx.passes.shifts
    h_names: list[list[str]] = [[], []]
    for k, ax in enumerate(AXES):
        de = lower_expr(b, _nest(d_even[k], ctx.passes.factor), st.env, renorm=renorm)
        do = lower_expr(b, _nest(d_odd[k], ctx.passes.factor), st.env, renorm=renorm)
        f = min(b[de].frac, b[do].frac, frac_for_range(b[de].max_abs + b[do].max_abs + 1e-6))
        de = b.rename(lower_expr(b, _nest(d_even[k], ctx.passes.factor), st.env, f, renorm), f"de_{ax}")
        do = b.rename(lower_expr(b, _nest(d_odd[k], ctx.passes.factor), st.env, f, renorm), f"do_{ax}")
        if dropped:   # each monomial of the rotated polynomials is at most 1 (fusion.rotate)
            b.widen_error(de, dropped)
            b.widen_error(do, dropped)
        h_names[0].append(b.add(de, do, name=f"h_l1_{ax}", comment=f"H_1{ax} = (1/2) d(l1^2)/d {ax} = dE + dO, mm^2/rad"))
        h_names[1].append(b.add(de, do, name=f"h_l2_{ax}", negate_b=True,
                                comment=f"H_2{ax} = (1/2) d(l2^2)/d {ax} = dE - dO, mm^2/rad"))
    table = rsqrt_table(b, st.t, st.s_c, st.s_h)
    r_names, kernels = [], list(st.kernels)
    for i, t in enumerate(st.t):
        # |r'(t)| = (pi/180) s_h / (2 l^3), largest at the smallest l^2 either value can take
        out, info = table_kernel(b, t, table, f"r{i + 1}", DEG * st.s_h / (2 * st.s_min[i] ** 1.5),
                                 unit=table.unit)
        r_names.append(out)
        kernels.append(info)
    h = [[renormalize(b, n) for n in row] for row in h_names]
    return HStage(st, h, r_names, kernels, table, dropped)


def _piece(ctx: LoweringContext, entry: Function, hs: HStage, outputs: list[str], reach_q: tuple[int, int],
           bound: float, label: str) -> Piece:
    """The function's one piece over the MAW: parr_ik's lengths as its outputs (so parr_ik's reach tests)."""
    st, b = hs.st, hs.st.b
    lo_q, hi_q = ctx.limits_q[entry.angles[0]]
    piece = Piece(lo_q, hi_q, Status.OK, tuple(b.live_ops(outputs + list(st.lengths))), st.lengths, label, bound,
                  tuple(hs.kernels), (*st.tables, hs.table))
    return replace(piece, reach=reach_checks(piece, reach_q))


def _check_share(entry: Function, bound: float, frac: int, unit: str) -> None:
    full_scale = 2.0 ** (32 - frac)
    if bound > FULL_SCALE_SHARE * full_scale:
        raise GenerationError(f"{entry.name}'s proven bound {bound:.3g} {unit} exceeds {FULL_SCALE_SHARE:g} of its "
                              f"format's full-scale range ({full_scale:g} {unit})")


@dataclass
class JacobianStage:
    """parr_jacobian's ops in their builder (h_stage, then the six products in the Jacobian format): its design, and
    what parr_ik_rates continues from (its C calls parr_jacobian and parr_ik for them: one copy in flash)."""

    hs: HStage
    jac: tuple[tuple[str, ...], ...]
    frac: int

    @property
    def flat(self) -> tuple[str, ...]:
        """The six elements, row by row (l1's, then l2's)."""
        return tuple(n for row in self.jac for n in row)


def jacobian_stage(ctx: LoweringContext, entry: Function) -> JacobianStage:
    hs = h_stage(ctx, entry)
    b = hs.st.b
    factors = [[(h, hs.r[i]) for h in row] for i, row in enumerate(hs.h)]
    trial = [[b.mul(h, r, comment=f"d l{i + 1} / d {AXES[k]} = H (pi/180)/l{i + 1}, mm/deg")
              for k, (h, r) in enumerate(row)] for i, row in enumerate(factors)]
    frac = min(frac_for_range(b[n].max_abs) for row in trial for n in row)
    # renamed: a trial product already in the Jacobian format is the same op (the builder shares it)
    jac = tuple(tuple(b.rename(b.mul(h, r, frac=frac, comment=f"d l{i + 1} / d {AXES[k]} = H (pi/180)/l{i + 1}, "
                                                                 "mm/deg"), f"jac_l{i + 1}_{AXES[k]}")
                      for k, (h, r) in enumerate(factors[i])) for i in range(JACOBIAN_SHAPE[0]))
    return JacobianStage(hs, jac, frac)


def lower_jacobian(ctx: LoweringContext, entry: Function, reach_q: tuple[int, int]) -> RatesDesign:
    """parr_jacobian's design: parr_ik's stage, H, (pi/180)/l and the six products in one proven format."""
    js = jacobian_stage(ctx, entry)
    hs, b, frac = js.hs, js.hs.st.b, js.frac
    flat = list(js.flat)
    bound = max(b[n].err for n in flat)
    written = tuple(Written(f"{api.JACOBIAN_PARAM}[{i}][{k}]", js.jac[i][k], f"d l{i + 1}/d {ax}", "mm/deg", frac)
                    for i in range(JACOBIAN_SHAPE[0]) for k, ax in enumerate(entry.angles))
    piece = _piece(ctx, entry, hs, flat, reach_q, bound, "the Jacobian of eqs. 4-5 over the MAW")
    _check_share(entry, bound, frac, "mm/deg")
    return RatesDesign(entry, piece, written, tuple(flat), frac, bound, "mm/deg", hs.dropped,
                       factors=hs.factors)


def lower_ik_rates(ctx: LoweringContext, entry: Function, reach_q: tuple[int, int]) -> RatesDesign:
    """parr_ik_rates' design: parr_jacobian's ops (its lengths and J), then rate_i = sum_k J_ik w_k.

    The C calls parr_jacobian for J and parr_ik for the lengths (one copy of their code in flash: the whole file
    stays within 4 KiB; their statuses, and parr_ik's reach test on parr_ik's lengths), then multiplies: the angle rates w_k are arguments in the rate format (|w_k| <=
    max_rate_deg_s, tested first); each J_ik w_k is one product in a format shared by the leg's three (their
    sum's range decides it), and their sum lands in the speed format, chosen from the proven range of both legs'
    speeds. The C then tests each speed against max_speed_mm_s less the proven bound, so PARR_OK proves every true
    speed within it."""
    robot = ctx.robot
    js = jacobian_stage(ctx, api.RATES[0])
    hs, b = js.hs, js.hs.st.b
    core_ops = tuple(op.name for op in b.live_ops([*js.flat, *hs.st.lengths]))
    rate_frac = frac_for_range(robot.max_rate_deg_s)
    rate_q = math.floor(robot.max_rate_deg_s * 2**rate_frac)
    w_max = rate_q * 2.0**-rate_frac
    ws = [b.input(a, rate_frac, -w_max, w_max, comment=f"d {ax}/dt, deg/s")
          for a, ax in zip(entry.rate_args, entry.angles)]
    sums = []
    for i, row in enumerate(js.jac):
        what = [f"d l{i + 1}/d {ax} d {ax}/dt, mm/s" for ax in entry.angles]
        trial = [b.mul(j, w, comment=c) for j, w, c in zip(row, ws, what)]
        f = min(min(b[n].frac for n in trial), frac_for_range(sum(b[n].max_abs for n in trial)))
        terms = [b.rename(b.mul(j, w, frac=f, comment=c), f"jw_l{i + 1}_{ax}")
                 for j, w, c, ax in zip(row, ws, what, entry.angles)]
        acc = terms[0]
        for t in terms[1:]:
            acc = b.add(acc, t, comment=f"d l{i + 1}/dt = sum_k (d l{i + 1}/d angle_k) d angle_k/dt, mm/s")
        sums.append(acc)
    frac = min(b[n].frac for n in sums)
    rates = [b.rename(n if b[n].frac == frac else b.scale(n, frac - b[n].frac, comment="to the speed format (exact)"),
                      f"rate_l{i + 1}") for i, n in enumerate(sums)]
    bound = max(b[n].err for n in rates)
    lengths = hs.st.lengths
    lf = b[lengths[0]].frac
    written = (Written(f"{api.OUT_PARAM}[0]", lengths[0], "l1", "mm", lf),
               Written(f"{api.OUT_PARAM}[1]", lengths[1], "l2", "mm", lf),
               Written(f"{api.RATE_PARAM}[0]", rates[0], "d l1/dt", "mm/s", frac),
               Written(f"{api.RATE_PARAM}[1]", rates[1], "d l2/dt", "mm/s", frac))
    piece = _piece(ctx, entry, hs, rates, reach_q, bound, "leg speeds from eqs. 4-5 over the MAW")
    _check_share(entry, bound, frac, "mm/s")
    speed_q = math.floor(robot.actuator.max_speed_mm_s * 2**frac)
    test_q = speed_q - math.ceil(bound * 2**frac)
    if speed_q > 2**31 - 1 or test_q <= 0:
        raise GenerationError(f"actuator.max_speed_mm_s = {robot.actuator.max_speed_mm_s:g} mm/s cannot be tested in "
                              f"the speed format Q{31 - frac}.{frac} with the proven bound {bound:.3g} mm/s")
    args = tuple(RangedArg(a, rate_q, api.MAX_RATE_MACRO, rate_frac, "deg/s") for a in entry.rate_args)
    limit = OutputLimit(tuple(rates), speed_q, test_q, api.MAX_SPEED_MACRO, Status.OVER_LIMIT)
    return RatesDesign(entry, piece, written, tuple(rates), frac, bound, "mm/s", hs.dropped, args, limit,
                       factors=hs.factors, inner=js.flat, core=api.RATES[0].name, core_ops=core_ops)


def lower_joint_torques(ctx: LoweringContext, entry: Function, reach_q: tuple[int, int]) -> RatesDesign:
    """parr_joint_torques' design: parr_jacobian's J, then torque = J^T force + e_gamma servo_torque (J in m/rad).

    The C calls parr_jacobian for J (one copy of its code in flash; its statuses and parr_ik's reach test). The
    forces are arguments in the force format (|force_i| <= actuator.max_force_n, tested first, like the servo's
    torque); g_i = force_i 180/(1000 pi) turns J in mm/deg into m/rad (kinematics.statics), so torque_k =
    J_1k g_1 + J_2k g_2: two products in the torque format, whose range holds the largest proven |torque_k| and
    servo.max_torque_nm, so servo_torque is read in that format as it is and adds to the torque about gamma."""
    robot = ctx.robot
    js = jacobian_stage(ctx, api.RATES[0])
    hs, b = js.hs, js.hs.st.b
    core_ops = tuple(op.name for op in b.live_ops(list(js.flat)))
    force_frac = frac_for_range(robot.actuator.max_force_n)
    force_q = math.floor(robot.actuator.max_force_n * 2**force_frac)
    f_max = force_q * 2.0**-force_frac
    forces = [b.input(f"force_l{i + 1}", force_frac, -f_max, f_max, comment=f"{api.FORCE_PARAM}[{i}]: leg {i + 1}'s "
                      "force, N (positive extends it)") for i in range(api.N_OUTPUTS)]
    gains = [b.rename(b.mulc(f, MM_PER_DEG_TO_M_PER_RAD, comment=f"g{i + 1} = force[{i}] 180/(1000 pi): N m/rad per "
                             "mm/deg"), f"{FORCE_GAIN_PREFIX}{i + 1}") for i, f in enumerate(forces)]
    servo_max = robot.servo.max_torque_nm
    pairs = [[(js.jac[i][k], gains[i]) for i in range(api.N_OUTPUTS)] for k in range(len(entry.angles))]
    what = [[f"d l{i + 1}/d {ax} g{i + 1}: leg {i + 1}'s torque about {ax}, N m" for i in range(api.N_OUTPUTS)]
            for ax in entry.angles]
    trial = [[b.mul(j, g, comment=c) for (j, g), c in zip(row, cs)] for row, cs in zip(pairs, what)]
    largest = max(sum(b[n].max_abs for n in row) for row in trial) + servo_max
    frac = min(min(b[n].frac for row in trial for n in row), frac_for_range(largest))
    servo_q = math.floor(servo_max * 2**frac)
    servo = b.input(api.SERVO_TORQUE_PARAM, frac, -servo_q * 2.0**-frac, servo_q * 2.0**-frac,
                    comment="the AD/AB servo's torque, N m (the torque format)")
    torques = []
    for ax, row, cs in zip(entry.angles, pairs, what):
        terms = [b.rename(b.mul(j, g, frac=frac, comment=c), f"tau_l{i + 1}_{ax}")
                 for i, ((j, g), c) in enumerate(zip(row, cs))]
        acc = b.add(terms[0], terms[1], comment=f"J_1{ax} g1 + J_2{ax} g2: the legs' torque about {ax}, N m")
        if ax == AXES[-1]:
            acc = b.add(acc, servo, comment=f"plus the servo's own torque about {ax}, N m")
        torques.append(b.rename(acc, f"torque_{ax}"))
    bound = max(b[n].err for n in torques)
    written = tuple(Written(f"{api.TORQUE_PARAM}[{k}]", n, f"torque about {ax}", "N m", frac)
                    for k, (n, ax) in enumerate(zip(torques, entry.angles)))
    piece = _piece(ctx, entry, hs, torques, reach_q, bound, "joint torques from eqs. 4-5 over the MAW")
    _check_share(entry, bound, frac, "N m")
    args = (*(RangedArg(f, force_q, api.MAX_FORCE_MACRO, force_frac, "N", f"{api.FORCE_PARAM}[{i}]")
              for i, f in enumerate(forces)),
            RangedArg(servo, servo_q, api.MAX_SERVO_TORQUE_MACRO, frac, "N m"))
    return RatesDesign(entry, piece, written, tuple(torques), frac, bound, "N m", hs.dropped, args,
                       factors=hs.factors, inner=js.flat, core=api.RATES[0].name, core_ops=core_ops)


#: the rates family's lowerings by name (api.RATES)
LOWERINGS = {"parr_jacobian": lower_jacobian, "parr_ik_rates": lower_ik_rates,
             "parr_joint_torques": lower_joint_torques}


def lower_rates(ctx: LoweringContext, reach_q: tuple[int, int]) -> tuple[RatesDesign, ...]:
    """Every function of api.RATES on one context (they share its ik_stage)."""
    return tuple(LOWERINGS[entry.name](ctx, entry, reach_q) for entry in api.RATES)
