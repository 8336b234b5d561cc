"""Gappa scripts from the IR: one per stage of every piece (and per table segment), each proving that the C's
rounding stays within the part of the error bound the generator claims for it; and the run that checks them.

A script is derived from the ops the C is rendered from (fixedpoint.ops), never from the C text: every op is
spelled from its integer fields (kind, frac, shift, const, rows) as the C computes it, in real units, with
Gappa's `fixed<-k,dn>` for a product's floor; its ideal twin is the op's meaning (a product of the ideal
operands, the same constant). So a product's shift off by one makes the C's value half or twice the ideal, and
the claim fails. A constant's format is the one its op's shift implies, so a MULC's shift off by one changes the
constant in the C and in the ideal alike: that is the approximation check's to catch (evidence.approx_check
reads the constants the same way and compares with the true kinematics). The formats an op assumes (both
operands of a sum in one format, a segment's centres) are asserted as it is spelled. What is a stage, and which
part of the bound is whose: fixedpoint.error_parts.

A segment table is one script per segment the stage's input can reach: there the row is a set of constants and
the local variable v = (x - centre) 2^(1 - shift) is exact, under the hypothesis that x lies in the segment.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import shutil
import subprocess
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

from parr_codegen import __version__, api
from parr_codegen.files import write_atomic
from parr_codegen.fixedpoint.design import Lowered
from parr_codegen.fixedpoint.error_parts import Parts, goals, split, stage_ops, starts_stage
from parr_codegen.fixedpoint.rates_design import RatesDesign
from parr_codegen.fixedpoint.ops import Kind, Op, ideal
from parr_codegen.fixedpoint.track_design import TrackLeg
from parr_codegen.templating import environment

#: seconds one script may take before it counts as not proven
TIMEOUT_S = 120
#: seconds Coq may take to check one certificate
COQ_TIMEOUT_S = 600
#: the generator sums its bounds in float64 (round to nearest): a claim is its rounding part times this, so the
#: few dozen roundings of those sums (each <= 2^-53 relative) cannot put the claim an ulp below the exact sum
FLOAT_SUM_MARGIN = 1 + 2.0**-40


def claimed(p: Parts, margin: float = FLOAT_SUM_MARGIN) -> tuple[float, float]:
    """The interval a goal claims for fixed - ideal: the generator's signed rounding interval (error_parts), each end
    widened by `margin`. Every rounding interval holds 0, so each end is a sum of terms of one sign (no
    cancellation in its float64 sums)."""
    return p.rounding_lo * margin, p.rounding_hi * margin



@dataclass(frozen=True)
class Script:
    """One Gappa goal: goal - ideal in [claim_lo, claim_hi] over the stage's inputs (|goal - ideal| <= claim)."""

    function: str
    piece: str
    segment: str              # "" or "segment j of TABLE"
    goal: str                 # the op whose rounding is claimed
    claim: float              # the generator's rounding part at that op (fixedpoint.error_parts), real units
    unit: str
    text: str

    @property
    def name(self) -> str:
        seg = re.sub(r"\D+", "_", self.segment).strip("_")
        stem = f"{self.function}_{self.piece}_{self.goal}" + (f"_s{seg}" if seg else "")
        return re.sub(r"[^A-Za-z0-9_]+", "_", stem).strip("_")

    @property
    def where(self) -> str:
        return f"{self.function}, {self.piece}" + (f", {self.segment}" if self.segment else "") + f", {self.goal}"


@dataclass(frozen=True)
class Result:
    script: Script
    proven: bool
    best: float | None        # Gappa's best bound on |goal - ideal| (exact dyadic, as a float rounded up)
    seconds: float
    message: str = ""
    #: Gappa's proof checked by Coq (gappa -Bcoq, then coqc): True, False (refused), None (not checked)
    certified: bool | None = None
    #: taken from the proof cache: the same script proven before by the same tools (ProofCache)
    cached: bool = False


def _lit(k: int, e: int) -> str:
    """k * 2^e as a Gappa literal (exact)."""
    return "0" if k == 0 else (f"{k}b{e}" if e else str(k))


def exact_literal(x: float) -> str:
    """The float x exactly, as a Gappa dyadic literal."""
    num, den = Fraction(x).as_integer_ratio()
    return _lit(num, -(den.bit_length() - 1))


def _range(op: Op) -> tuple[str, str]:
    lo, hi = op.range_q
    return _lit(lo, -op.frac), _lit(hi, -op.frac)


@dataclass(frozen=True)
class _Definition:
    name: str
    fixed: str
    ideal: str
    comment: str


@dataclass(frozen=True)
class _Hypothesis:
    text: str
    why: str


class _Spelling(str):
    """An ideal value as Gappa text, with the + - * that fixedpoint.ops.ideal needs (each op is its own
    definition and its operands are names or literals, so no parentheses are needed)."""

    def __add__(self, o: str) -> _Spelling:
        return _Spelling(f"{self} + {o}")

    def __sub__(self, o: str) -> _Spelling:
        return _Spelling(f"{self} - {o}")

    def __mul__(self, o: str) -> _Spelling:
        return _Spelling(f"{self} * {o}")


def _spelled_const(k: int, e: int) -> _Spelling:
    return _Spelling(_lit(k, e))


class _Stage:
    """Spells the ops of one stage (with one segment chosen per table input)."""

    def __init__(self, ops: list[Op], every: dict[str, Op], segment: dict[str, int]):
        self.by_name = {op.name: op for op in ops}
        self.every = every          # the whole sequence: a stage's input is an op of an earlier stage
        self.segment = segment
        self.index_source = {op.name: op.a for op in ops if op.kind is Kind.SEG_INDEX}

    def ideal(self, name: str) -> str:
        op = self.by_name.get(name)
        return name if op is None or starts_stage(op, self.every) else f"M{name}"

    def frac(self, name: str) -> int:
        return self.every[name].frac

    def spell(self, op: Op) -> _Definition | None:
        n, a, b, k = op.name, op.a, op.b, op.kind
        comment = f"{k.value}: {op.comment}" if op.comment else k.value
        if k is Kind.INPUT:
            return _Definition(n, f"fixed<-{op.frac},dn>({n}_arg)", "", f"{comment} (the int32 argument)")
        if k is Kind.SEG_INDEX:
            return None     # the row it selects is fixed by the segment's hypothesis
        if k is Kind.SEG_LOCAL:
            base = next(o.const for o in self.by_name.values() if o.kind is Kind.SEG_INDEX and o.a == a)
            centre = base + (self.segment[a] << op.shift) + (1 << (op.shift - 1))
            fa = self.frac(a)
            # (int32)(a << (32 - shift)) is a - centre, in Q31, only when every centre is a multiple of 2^shift
            _require(op.frac == 31 and centre % (1 << op.shift) == 0, op, "a segment's centre is not a multiple "
                     f"of 2^{op.shift} (or the local variable is not Q31)")
            return _Definition(n, f"({a} - {_lit(centre, -fa)}) * {_lit(1, fa + 1 - op.shift)}", "",
                               f"{comment} (segment {self.segment[a]}: exact)")
        if k is Kind.LOAD:
            row = op.rows[self.segment[self.index_source[a]]]
            return _Definition(n, _lit(row[op.const], -op.frac), "", f"{comment} (the segment's row)")
        fa = self.frac(a)
        # the ideal twin: the op's one meaning (fixedpoint.ops.ideal), spelled on its operands' ideal names
        ideal_text = "" if k is Kind.SCALE and starts_stage(op, self.every) else str(
            ideal(op, fa, _Spelling(self.ideal(a)), _Spelling(self.ideal(b)) if b else None, _spelled_const))
        if k is Kind.SCALE:   # q * const in Q(frac); meaning: a / 2^shift
            fixed = f"{a} * {_lit(op.const, fa - op.frac)}"
            why = f"{comment} (the kernel's exact view of {a})" if not ideal_text else comment
            return _Definition(n, fixed, ideal_text, why)
        if k is Kind.OFFSET:
            _require(fa == op.frac, op, "an offset that changes the format")
            return _Definition(n, f"{a} - {_lit(op.const, -fa)}", ideal_text, comment)
        if k is Kind.ADDC:
            _require(fa == op.frac, op, "a constant added in another format")
            return _Definition(n, f"{a} + {_lit(op.const, -op.frac)}", ideal_text, comment)
        if k in (Kind.ADD, Kind.SUB):
            _require(self.frac(a) == self.frac(b) == op.frac, op, "a sum of operands in different formats")
            return _Definition(n, f"{a} {'+' if k is Kind.ADD else '-'} {b}", ideal_text, comment)
        if k in (Kind.MUL, Kind.MULC):
            if k is Kind.MUL:
                fb, rhs = self.frac(b), b
            else:   # the constant's format is the one its shift implies (ops.RULES const_frac)
                fb = op.frac + op.shift - fa
                rhs = _lit(op.const, -fb)
            g = fa + fb - op.shift   # floor(qa qb / 2^shift) = floor(a b 2^g) in units of 2^-g
            fixed = f"fixed<-{g},dn>({a} * {rhs})" + (f" * {_lit(1, g - op.frac)}" if g != op.frac else "")
            return _Definition(n, fixed, ideal_text, comment)
        raise ValueError(f"{n}: no Gappa spelling for {k}")


def _require(ok: bool, op: Op, what: str) -> None:
    if not ok:
        raise ScriptError(f"{op.name}: {what}: the C and its Gappa spelling would differ")


class ScriptError(ValueError):
    """An op whose fields break an assumption its spelling makes (a lowering bug, or a mutated IR)."""


def _segments(ops: list[Op], by_name: dict[str, Op]) -> tuple[str, list[int]] | None:
    """(the table input, the segments its proven range can reach) of a stage, or None without a table."""
    idx = [op for op in ops if op.kind is Kind.SEG_INDEX]
    if not idx:
        return None
    if len({op.a for op in idx}) > 1:
        raise ValueError("a stage with two table inputs")
    op = idx[0]
    src = by_name.get(op.a)
    n_rows = len(next(o.rows for o in ops if o.kind is Kind.LOAD))
    lo_q, hi_q = src.range_q if src is not None else (op.const, op.const + (n_rows << op.shift) - 1)
    first = max(0, (lo_q - op.const) >> op.shift)
    last = min(n_rows - 1, (hi_q - op.const) >> op.shift)
    return op.a, list(range(first, last + 1))


def _script(function: str, piece: str, all_ops: list[Op], goal: str, interval: tuple[float, float], unit: str,
            seg: tuple[str, int] | None) -> Script:
    claim = max(-interval[0], interval[1])
    ops = stage_ops(all_ops, goal)
    every = {op.name: op for op in all_ops}
    stage = _Stage(ops, every, {seg[0]: seg[1]} if seg else {})
    defs = [d for d in (stage.spell(op) for op in ops) if d is not None]
    hyps: list[_Hypothesis] = []
    cuts: list[str] = []
    for op in ops:
        if op.kind is Kind.INPUT:
            lo, hi = _range(op)
            hyps.append(_Hypothesis(f"{op.name} in [{lo}, {hi}]", "the argument's range (the C tests it first)"))
        elif starts_stage(op, every) and op.kind is Kind.SCALE:
            src = every[op.a]
            lo, hi = _range(src)
            cuts.append(op.name)
            hyps.append(_Hypothesis(f"{src.name} in [{lo}, {hi}]", f"{src.name}'s range, proven by Eva"))
    segment = ""
    if seg:
        src_name, j = seg
        src = every[src_name]
        index = next(op for op in ops if op.kind is Kind.SEG_INDEX)
        table = next(op.table for op in ops if op.kind is Kind.LOAD)
        s_lo = index.const + (j << index.shift)
        lo_q, hi_q = max(s_lo, src.range_q[0]), min(s_lo + (1 << index.shift) - 1, src.range_q[1])
        hyps.append(_Hypothesis(f"{src_name} in [{_lit(lo_q, -src.frac)}, {_lit(hi_q, -src.frac)}]",
                                f"segment {j}: the row the C loads ({src_name}'s range, proven by Eva, within it)"))
        cuts.append(next(op.name for op in ops if op.kind is Kind.SEG_LOCAL))
        segment = f"segment {j} of {table}"
    text = environment().get_template("evidence/gappa.g.j2").render(
        function=function, piece=piece, segment=segment, version=__version__, goal=goal,
        claim=exact_literal(claim), claim_text=f"{claim:.6g} {unit}".strip(), cuts=cuts, definitions=defs,
        claim_lo=exact_literal(interval[0]), claim_hi=exact_literal(interval[1]),
        hypotheses=hyps, hints=[], claim_is="the rounding part of the bound that the generator claims")
    return Script(function, piece, segment, goal, claim, unit, text)


def piece_scripts(function: str, piece: str, ops: list[Op], outputs: list[str], unit: str = "mm") -> list[Script]:
    """Every goal of one straight-line op sequence (a piece, a kernel), per segment where a table is read."""
    parts = split(ops)
    out = []
    for g in goals(ops, outputs):
        interval = claimed(parts[g])
        if interval == (0.0, 0.0):
            continue
        stage = stage_ops(ops, g)
        segs = _segments(stage, {op.name: op for op in ops})
        if segs is None:
            out.append(_script(function, piece, ops, g, interval, unit, None))
        else:
            out += [_script(function, piece, ops, g, interval, unit, (segs[0], j)) for j in segs[1]]
    return out


#: parr_ik_track's name, and the labels its goals and interval checks carry (the "pieces" of a track leg)
TRACK = api.STATEFUL[0].name


def h_inverse_piece(branch: str) -> str:
    return f"{branch} h^-1 kernel"


def command_piece(branch: str) -> str:
    return f"{branch} command"


def track_script(low: Lowered, leg: TrackLeg) -> Script:
    """parr_ik_track's command of one leg, one call (codegen.track, templates/_track.c.j2):
    u = v + floor((slope' v + sum w'_j d_j) / 2^s) with d_j = z_j - v, against the exact model
    u = gain v + sum w_j z_j (the calibration's float64 constants, exactly).

    The play clamps are not spelled: Gappa has no min/max. What they give is stated as hypotheses, each proven
    elsewhere: -r'_j <= d_j <= r'_j (the invariant box Eva proves preserved by every call from any state in
    it), |z_j - exact z_j| <= e_z (a clamp is 1-Lipschitz, so by induction over any sequence of calls;
    codegen.track), and |v - exact v| <= e_v (parr_ik's bound, the h^-1 kernel's and the held edge)."""
    lsb_exp = -leg.frac
    grid = f"fixed<{lsb_exp},dn>"
    s = leg.shift
    claim = (leg.bound - leg.offset_error) * FLOAT_SUM_MARGIN
    what = "the servo's angle" if leg.is_servo else "the leg's stroke"
    defs = [_Definition("v", f"{grid}(v_arg)", "", f"v = y + c(yc): {what} before the plays, Q{leg.frac}")]
    hyps = [_Hypothesis(f"v in [{exact_literal(leg.v_range[0])}, {exact_literal(leg.v_range[1])}]",
                        "v's proven range"),
            _Hypothesis(f"v - Mv in [-{exact_literal(leg.v_error)}, {exact_literal(leg.v_error)}]",
                        "|v - exact v| <= e_v: parr_ik's bound, the h^-1 kernel's, the held edge")]
    acc, ideal, hint = [f"{_lit(leg.slope_q, -s)} * v"], [f"{exact_literal(leg.gain - 1.0)} * Mv"], \
        [f"{_lit(leg.gain_q, -s)} * v"]
    for j, p in enumerate(leg.plays):
        defs += [_Definition(f"d{j}", f"{grid}(d{j}_arg)", "", f"play {j}: the state word d = z - v after its clamp"),
                 _Definition(f"z{j}", f"v + d{j}", "", f"play {j}: its value z")]
        hyps += [_Hypothesis(f"d{j} in [{_lit(-p.width_q, lsb_exp)}, {_lit(p.width_q, lsb_exp)}]",
                             "the invariant box -r' <= d <= r' (Eva: preserved by every call)"),
                 _Hypothesis(f"z{j} - Mz{j} in [-{exact_literal(p.error)}, {exact_literal(p.error)}]",
                             "|z - exact z| <= e_z along any sequence (a clamp is 1-Lipschitz)")]
        acc.append(f"{_lit(p.weight_q, -s)} * d{j}")
        ideal.append(f"{exact_literal(p.weight)} * Mz{j}")
        hint.append(f"{_lit(p.weight_q, -s)} * z{j}")
    defs += [_Definition("acc", " + ".join(acc), " + ".join(ideal),
                         "the 64-bit dot product (exact in the C); ideal: (gain - 1) v + sum w z, exact model"),
             _Definition("u", f"v + {grid}(acc)", "Mv + Macc",
                         f"u = v + floor(acc / 2^{s}): parr_floor64, in {leg.unit}")]
    text = environment().get_template("evidence/gappa.g.j2").render(
        function=TRACK, piece=command_piece(leg.branch), segment="", version=__version__, goal="u",
        claim=exact_literal(claim), claim_text=f"{claim:.6g} {leg.unit}", cuts=[], definitions=defs, hypotheses=hyps,
        claim_is=("the per-call bound the generator claims (PARR_ERROR_BOUND_IK_TRACK_SERVO_UDEG)" if leg.is_servo
                  else "the per-call bound the generator claims (PARR_ERROR_BOUND_IK_TRACK_NM without l0's rounding)"),
        hints=[_Hypothesis(f"acc -> {' + '.join(hint)}", "the same sum: slope' = (gain' - 1) + sum w', z = v + d")])
    return Script(TRACK, command_piece(leg.branch), "", "u", claim, leg.unit, text)


def scripts(low: Lowered) -> list[Script]:
    """Every Gappa goal of a design: each function's pieces, parr_ik_track's h^-1 kernels and commands, and
    parr_jacobian's piece (its six outputs, and the l^2 stage its (pi/180)/l table reads)."""
    out = []
    for fn in low.functions:
        for p in fn.pieces:
            out += piece_scripts(fn.name, p.label, list(p.ops), list(p.outputs))
    if low.track is not None:
        for leg in low.track.channels:
            if leg.kernel_ops:
                out += piece_scripts(TRACK, h_inverse_piece(leg.branch), list(leg.kernel_ops),
                                     [leg.kernel_output], leg.unit)
            out.append(track_script(low, leg))
    for rd in low.rates:
        out += rates_scripts(rd)
    return out


def rates_scripts(rd: RatesDesign) -> list[Script]:
    """A rates-family function's goals in three stages: H_ik (from the sin/cos kernels, as parr_ik's l^2),
    (pi/180)/l_i (per segment of its table), and each bounded output from those factors (tail_script: the factors'
    proven ranges and rounding errors as hypotheses, then the products and sums that follow them in the C). Cut
    there, no script holds H's polynomial and a table segment at once (which would be one large script per
    segment and output)."""
    ops = list(rd.piece.ops)
    by_name = {op.name: op for op in ops}
    factors = [by_name[n] for n in rd.factors]
    # a renormalised H (an exact shift) is cut at the sum it shifts: its rounding is that sum's
    cut = list(dict.fromkeys(f.a if f.kind is Kind.SCALE else f.name for f in factors))
    out = piece_scripts(rd.name, rd.piece.label, ops, cut, rd.unit)
    parts = split(ops)
    m = FLOAT_SUM_MARGIN   # the factors' goals claim their intervals widened by it
    if rd.inner:   # the inner outputs from the factors (parr_jacobian's own goals), the bounded ones from them
        out += [tail_script(rd, by_name[n], by_name, parts, rd.factors, m) for n in rd.inner]
        return out + [tail_script(rd, by_name[n], by_name, parts, rd.inner, m * m) for n in rd.bounded]
    return out + [tail_script(rd, by_name[n], by_name, parts, rd.factors, m) for n in rd.bounded]


def tail_script(rd: RatesDesign, goal: Op, by_name: dict[str, Op], parts: dict, factors: tuple[str, ...],
                factor_margin: float = FLOAT_SUM_MARGIN) -> Script:
    """One output from the factors it is computed from: each factor enters with its proven int32 range (Eva) and
    the rounding its own goal claims (Gappa proves those: its interval widened by factor_margin), an argument with
    its range, and every op between them and the output is spelled as the C computes it. The goal is the output's
    rounding part; it is linear in the factors' errors, so it is widened by FLOAT_SUM_MARGIN beyond factor_margin."""
    cuts = set(factors)
    tail: dict[str, Op] = {}
    todo = [goal.name]
    while todo:
        n = todo.pop()
        if n in tail:
            continue
        tail[n] = by_name[n]
        if n not in cuts and by_name[n].kind is not Kind.INPUT:
            todo.extend(by_name[n].operands)
    ordered = [op for op in rd.piece.ops if op.name in tail]
    stage = _Stage(ordered, by_name, {})
    defs, hyps, hints = [], [], []
    for op in ordered:
        if op.name in cuts:
            lo, hi = _range(op)
            e_lo, e_hi = (exact_literal(e) for e in claimed(parts[op.name], factor_margin))
            defs.append(_Definition(op.name, f"fixed<-{op.frac},dn>({op.name}_arg)", "", f"{op.name}: {op.comment}"))
            hyps += [_Hypothesis(f"{op.name} in [{lo}, {hi}]", f"{op.name}'s range, proven by Eva"),
                     _Hypothesis(f"{op.name} - M{op.name} in [{e_lo}, {e_hi}]",
                                 f"{op.name}'s rounding, its own Gappa goal")]
            continue
        d = stage.spell(op)
        if d is not None:
            defs.append(d)
        if op.kind is Kind.INPUT:
            lo, hi = _range(op)
            hyps.append(_Hypothesis(f"{op.name} in [{lo}, {hi}]", "the argument's range (the C tests it first)"))
        elif op.kind is Kind.MUL:
            a, b = op.a, op.b
            ma, mb = stage.ideal(a), stage.ideal(b)
            # the IR's decomposition (error_parts): a's C value times b's error, b's ideal value times a's error
            terms = [f"({op.name} - {a} * {b})"] + ([f"{a} * ({b} - {mb})"] if mb != b else []) \
                + ([f"{mb} * ({a} - {ma})"] if ma != a else [])
            hints.append(_Hypothesis(f"{op.name} - M{op.name} -> {' + '.join(terms)}",
                                     "a product's error: its floor, and each factor's error times the other factor"))
    c_lo, c_hi = claimed(parts[goal.name], factor_margin * FLOAT_SUM_MARGIN)
    claim = max(-c_lo, c_hi)
    text = environment().get_template("evidence/gappa.g.j2").render(
        function=rd.name, piece=rd.piece.label, segment="", version=__version__, goal=goal.name,
        claim=exact_literal(claim), claim_text=f"{claim:.6g} {rd.unit}", cuts=[], definitions=defs,
        claim_lo=exact_literal(c_lo), claim_hi=exact_literal(c_hi),
        hypotheses=hyps, claim_is="the rounding part of the bound that the generator claims", hints=hints)
    return Script(rd.name, rd.piece.label, "", goal.name, claim, rd.unit, text)


# ---------------------------------------------------------------- running Gappa

_DYADIC = r"(-?\d+(?:b-?\d+)?)"
_RESULT = re.compile(r"in \[" + _DYADIC + r"(?: \{[^}]*\})?, " + _DYADIC + r"(?: \{[^}]*\})?\]")


def _dyadic(text: str) -> Fraction:
    m, _, e = text.partition("b")
    return Fraction(int(m)) * Fraction(2) ** int(e or 0)


def _round_up(x: Fraction) -> float:
    f = float(x)
    return f if Fraction(f) >= x else math.nextafter(f, math.inf)


def parse(output: str, goal: str) -> tuple[bool, float | None]:
    """(every claim proven, the best bound on |goal - ideal| Gappa printed) from Gappa's output.

    Any warning but Gappa's renaming of an identifier counts as not proven: Gappa warns, and goes on, when a
    rewriting hint is not an identity, so a wrong hint would otherwise pass."""
    warnings = [line for line in output.splitlines() if line.startswith("Warning")
                and not line.startswith("Warning: renaming identifier")]
    proven = "some properties were not satisfied" not in output and "Error" not in output and not warnings
    best = None
    result = re.compile(re.escape(f"{goal} - M{goal}") + r"\|? " + _RESULT.pattern)   # x - Mx in .., |x - Mx| in ..
    for m in result.finditer(output):
        lo, hi = _dyadic(m.group(1)), _dyadic(m.group(2))
        best = _round_up(max(abs(lo), abs(hi)))
    m = re.search(r"best: \[" + _DYADIC + r"?[^,]*, " + r"([0-9.e+-]+)\]", output)
    if best is None and m:
        best = float(m.group(2))   # the failure line prints decimals only: reported, never used in a bound
    return proven, best


def version(tool: str = "gappa") -> str:
    """The first line `tool --version` prints ("not installed" without it): Gappa's for the report, Gappa's and
    coqc's for the proof cache's key."""
    exe = shutil.which(tool)
    if exe is None:
        return "not installed"
    run = subprocess.run([exe, "--version"], capture_output=True, text=True)
    text = (run.stdout + run.stderr).strip()
    return text.splitlines()[0] if text else tool


def coq_available() -> bool:
    """Whether Coq and Gappa's Coq library (Debian coq, libcoq-gappa) can check a certificate here."""
    exe = shutil.which("coqc")
    if exe is None:
        return False
    with tempfile.TemporaryDirectory() as d:
        probe = Path(d) / "probe.v"
        probe.write_text("Require Import Gappa.Gappa_library.\n")
        run = subprocess.run([exe, "-q", str(probe)], capture_output=True, text=True, cwd=d, timeout=TIMEOUT_S)
    return run.returncode == 0


def _coq_proof(path: Path) -> tuple[str | None, str]:
    """Gappa's proof of the script at path as a Coq file (path.v): (its text, "") or (None, why not)."""
    try:
        made = subprocess.run(["gappa", "-Bcoq", str(path)], capture_output=True, text=True, timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return None, "gappa -Bcoq timed out"
    if made.returncode != 0:
        return None, "gappa -Bcoq: " + made.stderr.strip()[-200:]
    path.with_suffix(".v").write_text(made.stdout)
    return made.stdout, ""


def _coqc(proof: Path) -> tuple[bool, str]:
    try:
        run = subprocess.run(["coqc", "-q", proof.name], capture_output=True, text=True, cwd=proof.parent,
                             timeout=COQ_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return False, "the Coq check timed out"
    return run.returncode == 0, "" if run.returncode == 0 else "coqc: " + (run.stdout + run.stderr).strip()[-300:]


def _certify(path: Path) -> tuple[bool, str]:
    """Gappa's proof of the script as a Coq file (path.v), checked by coqc: (accepted, message)."""
    text, why = _coq_proof(path)
    return (False, why) if text is None else _coqc(path.with_suffix(".v"))


#: proofs checked by one coqc run: loading Gappa's Coq library takes 0.9 s, most of a table segment's check
COQ_BATCH = 16
_REQUIRE = "Require Import Gappa.Gappa_library."


def batch_text(proofs: list[str]) -> str:
    """Several of Gappa's Coq proofs as one file: the library required once, each proof in a module of its own
    (its definitions and lemmas keep their names apart), every one checked as it stands."""
    parts = [_REQUIRE]
    for k, text in enumerate(proofs, start=1):
        body = text.replace(_REQUIRE, "", 1)
        parts += [f"Module Goal{k}.", body.strip(), f"End Goal{k}."]
    return "\n".join(parts) + "\n"


def _certify_all(paths: list[Path], out: Path, workers: int) -> list[tuple[bool, str]]:
    """_certify for every path, with the Coq checks in batches of COQ_BATCH (batch_text); a batch Coq refuses is
    checked proof by proof, so a refusal is told of the goal it belongs to."""
    with ThreadPoolExecutor(max_workers=workers) as pool:
        made = list(pool.map(_coq_proof, paths))
    verdict: list[tuple[bool, str] | None] = [None if text is not None else (False, why) for text, why in made]
    ready = [k for k, (text, _) in enumerate(made) if text is not None]
    n_batches = max(1, -(-len(ready) // COQ_BATCH))
    batches = [ready[i::n_batches] for i in range(n_batches)]   # interleaved: the slow H and l^2 proofs spread

    def check(n_batch: tuple[int, list[int]]) -> None:
        n, members = n_batch
        if not members:
            return
        proof = out / f"coq_batch_{n + 1}.v"
        proof.write_text(batch_text([made[k][0] or "" for k in members]))
        ok, _ = _coqc(proof)
        for k in members:
            verdict[k] = (True, "") if ok else _coqc(paths[k].with_suffix(".v"))

    with ThreadPoolExecutor(max_workers=workers) as pool:
        list(pool.map(check, enumerate(batches)))
    return [v if v is not None else (False, "not checked") for v in verdict]


def run_one(script: Script, path: Path, certify: bool = False) -> Result:
    """Gappa on one script; with certify, its proof is also checked by Coq (once Gappa has proven the claim)."""
    path.write_text(script.text)
    t0 = time.monotonic()
    try:
        run = subprocess.run(["gappa", str(path)], capture_output=True, text=True, timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return Result(script, False, None, time.monotonic() - t0, f"timed out after {TIMEOUT_S} s")
    text = run.stdout + run.stderr
    proven, best = parse(text, script.goal)
    proven = proven and run.returncode == 0 and best is not None and best <= script.claim
    message = "" if proven else " ".join(line.strip() for line in text.strip().splitlines()[-3:])
    certified = None
    if certify and proven:
        certified, why = _certify(path)
        if not certified:
            proven, message = False, f"Gappa proved it, Coq refused its certificate: {why}"
    return Result(script, proven, best, time.monotonic() - t0, message, certified)


class ProofCache:
    """Proven goals by content: the sha256 of a script's text, its goal and claim, Gappa's version and whether Coq
    checked it. Why: `make prove` proves two builds whose stateless functions (parr_ik, parr_jacobian) give the
    very same scripts, and each Coq check of an l^2 or H goal takes 10-20 s. A hit is the same question put to the
    same tools, answered before; only proven (and, with certify, Coq-accepted) results are stored, so a refusal is
    always re-run. Each entry is a JSON file and, with certify, the Coq proof, both written by rename."""

    def __init__(self, folder: Path, certify: bool):
        self.folder, self.certify = folder, certify
        self.tools = f"{version()}; coq {version('coqc') if certify else 'off'}"

    def key(self, script: Script) -> str:
        text = f"{self.tools}\n{self.certify}\n{script.goal}\n{script.claim!r}\n{question(script)[0]}"
        return hashlib.sha256(text.encode()).hexdigest()

    def get(self, script: Script, path: Path) -> Result | None:
        """The cached result of `script` (its .g, and its .v with certify, written to path), or None."""
        entry = self.folder / f"{self.key(script)}.json"
        if not entry.is_file():
            return None
        data = json.loads(entry.read_text())
        path.write_text(script.text)
        if self.certify:
            path.with_suffix(".v").write_text(entry.with_suffix(".v").read_text())
        return Result(script, True, data["best"], 0.0, "", data["certified"], cached=True)

    def put(self, result: Result, path: Path) -> None:
        if not result.proven or (self.certify and result.certified is not True):
            return
        key = self.key(result.script)
        if self.certify:   # the proof before the entry that points to it: a reader never finds one without it
            write_atomic(self.folder / f"{key}.v", path.with_suffix(".v").read_text())
        write_atomic(self.folder / f"{key}.json", json.dumps({"best": result.best, "certified": result.certified,
                                                              "where": result.script.where}))


def question(s: Script) -> tuple[str, str, float]:
    """What a script asks: its text without the first line (which names the function and piece it is for), its
    goal and claim. parr_jacobian's and parr_ik_rates' H and (pi/180)/l goals, and their l^2 goals (parr_ik's),
    are the same question under other names."""
    return s.text.split("\n", 1)[1], s.goal, s.claim


def run_all(items: list[Script], out: Path, workers: int = 2, certify: bool = False,
            cache: Path | None = None) -> list[Result]:
    """Run every script (written into out/, one .g file each, and its Coq proof .v with certify), `workers`
    processes at a time; with certify, the proofs Gappa found are checked by Coq in batches (_certify_all). With a
    cache folder, a script proven before (ProofCache) is not run again. Scripts that put the same question
    (question(): parr_jacobian's l^2 goals are parr_ik's) run once, and each gets its own files."""
    out.mkdir(parents=True, exist_ok=True)
    store = None if cache is None else ProofCache(cache, certify)

    def search(s: Script) -> Result:
        path = out / f"{s.name}.g"
        hit = None if store is None else store.get(s, path)
        return hit if hit is not None else run_one(s, path)

    first: dict[tuple[str, str, float], Script] = {}
    for s in items:
        first.setdefault(question(s), s)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        found = list(pool.map(search, first.values()))
    if certify:
        todo = [k for k, r in enumerate(found) if r.proven and not r.cached]
        t0 = time.monotonic()
        verdicts = _certify_all([out / f"{found[k].script.name}.g" for k in todo], out, workers)
        share = (time.monotonic() - t0) / max(1, len(todo))
        for k, (ok, why) in zip(todo, verdicts):
            r = found[k]
            found[k] = Result(r.script, ok, r.best, r.seconds + share,
                              "" if ok else f"Gappa proved it, Coq refused its certificate: {why}", ok)
    if store is not None:
        for r in found:
            if not r.cached:
                store.put(r, out / f"{r.script.name}.g")
    answered = dict(zip(first, found))
    results = []
    for s in items:
        r = answered[question(s)]
        if r.script is not s:   # the same question under another name: its files, and the answer
            (out / f"{s.name}.g").write_text(s.text)
            if certify and r.proven:
                (out / f"{s.name}.v").write_text((out / f"{r.script.name}.v").read_text())
            r = Result(s, r.proven, r.best, 0.0, r.message, r.certified, r.cached)
        results.append(r)
    return results


__all__ = ["Script", "Result", "ProofCache", "scripts", "piece_scripts", "run_all", "run_one", "parse", "version",
           "exact_literal"]
