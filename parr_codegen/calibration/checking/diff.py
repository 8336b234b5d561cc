"""Semantic diff of two calibrations (`parr-codegen diff OLD.toml NEW.toml`).

After a recalibration the question is not "which numbers changed" but "how far does the robot move differently".
With the same robot the geometry term of l_i = |R_OM B_i - A_i| + dl_i(theta) cancels, so the change of the
commanded length is the change of the correction dl. This module reports, for each motion and branch, the order
and coefficient changes, the domain change and the largest |dl_new - dl_old| over the common domain, in
micrometres and in actuator pulses, with the angle where it happens.

The per-piece figure alone would miss what the firmware does outside the domains (it holds the correction at the
nearer edge), so a second figure per axis and branch covers the whole MAW range of the axis with the calibration's
own evaluation (Calibration.correction: piece rule theta >= 0 -> DO/IN, theta < 0 -> PL/EV, hold outside the
domain). That figure is what --tolerance-um gates: it is the largest change of any commanded length. Beside it
stands the set-point step at neutral, dl(0+) - dl(0-), before and after (docs/mathematics.md, hazard 2), since a
recalibration can make crossing neutral better or worse.

When either calibration carries an actuator model, its commands depend on the path travelled, not only on the pose,
so a third figure compares the commanded strokes tick by tick along the exercise cycles (cycles.py), each calibration
commanding with the model its firmware uses (actuator when it has one, else paper); --tolerance-um gates it too.

When either calibration carries a servo model, a fourth figure compares the AD/AB servo's commands tick by tick
along the servo's own AD/AB cycle and the exercise cycles (each calibration with its own servo model, gamma itself
without one), in millidegrees. No servo model has uncertainty bands yet, so the servo's change is gated on its own:
the RMS change along the AD/AB cycle against --servo-tolerance-mdeg (SERVO_TOLERANCE_MDEG by default: three
independent runs of the simulated robot of seed 0 differ by 1.2 to 1.8 mdeg RMS there, another robot by 475; the
largest differences between such runs, 27 to 34 mdeg, sit in the take-up right after the reversals, which is why the
gate is the RMS).

Maxima are searched on a dense grid (<= GRID_STEP_DEG) plus the exact candidates of a piecewise polynomial: every
breakpoint (MAW ends, 0, domain edges) and every real critical point of the difference on each piece. The maximum
of |a polynomial| on an interval lies at one of those, so the figure is exact, not just grid-accurate. At theta = 0
the DO/IN piece is commanded; the PL/EV side ends at the largest double below zero (printed -0.0000 deg), its
limit from below, both in the per-piece and the per-axis figures.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np

from parr_codegen.calibration.fitting.calibrate import steps_at_zero
from parr_codegen.inputs.calibration import (
    AXIS_MOTIONS,
    BRANCHES,
    MOTION_AXIS,
    MOTION_SIGN,
    MOTIONS,
    Calibration,
    ErrorPolynomial,
    check_calibration,
)
from parr_codegen.inputs.robot import Robot

#: grid spacing of the dense search, degrees (the exact critical points make it a cross-check, not the answer)
GRID_STEP_DEG = 0.01
#: the largest double below zero: where the PL/EV piece is last commanded before the DO/IN piece takes over at 0
BELOW_ZERO = float(np.nextafter(0.0, -1.0))


@dataclass(frozen=True)
class CoefficientChange:
    power: int
    old: float      # 0.0 when the old polynomial has no term of this power
    new: float

    @property
    def delta(self) -> float:
        return self.new - self.old


@dataclass(frozen=True)
class MaxChange:
    """The largest |change of commanded length| on a range, and the angle (deg) where it is reached."""

    mm: float
    angle_deg: float
    pulses_per_mm: float

    @property
    def um(self) -> float:
        return self.mm * 1000.0

    @property
    def pulses(self) -> float:
        return self.mm * self.pulses_per_mm


@dataclass(frozen=True)
class PieceDiff:
    """One motion and branch: what changed in its polynomial, and by how much it moves the actuator."""

    motion: str
    branch: str
    old: ErrorPolynomial
    new: ErrorPolynomial
    coefficients: tuple[CoefficientChange, ...]     # only the powers whose coefficient changed
    common_domain: tuple[float, float] | None       # None: the two domains do not overlap
    max_change: MaxChange | None                    # over the common domain; None without one

    @property
    def changed(self) -> bool:
        return bool(self.coefficients) or self.old.domain_deg != self.new.domain_deg


@dataclass(frozen=True)
class AxisDiff:
    """One axis and branch over the whole MAW range of the axis, with the piece and hold rules applied."""

    axis: str
    branch: str
    range_deg: tuple[float, float]
    max_change: MaxChange
    step_mm: tuple[float, float]    # set-point step dl(0+) - dl(0-) at neutral (docs/mathematics.md, hazard 2): old, new


@dataclass(frozen=True)
class CycleDiff:
    """One exercise cycle and leg: the largest change of the commanded stroke between the two calibrations, each
    commanding with its own model (cycles.firmware_model), and the tick where it happens."""

    path: str
    leg: str
    models: tuple[str, str]         # old, new
    max_change: MaxChange           # angle_deg holds the time of the tick, seconds from home
    rms_mm: float


#: the servo gate's default, mdeg of RMS change of the servo command along the AD/AB cycle (module docstring)
SERVO_TOLERANCE_MDEG = 10.0


@dataclass(frozen=True)
class ServoDiff:
    """One path: the change of the servo command between the two calibrations, each commanding with its own servo
    model (cycles.servo_commanded: gamma itself without one), its largest and its RMS, and the tick of the largest."""

    path: str
    models: tuple[str, str]         # old, new: "calibrated" or "uncalibrated"
    max_deg: float
    at_s: float
    rms_deg: float


@dataclass(frozen=True)
class CalibrationDiff:
    old_id: int
    new_id: int
    pieces: tuple[PieceDiff, ...]
    axes: tuple[AxisDiff, ...]
    cycles: tuple[CycleDiff, ...] = ()   # only when either calibration has an actuator model
    #: the per-tick changes the cycles summarise (cycle_deltas), for the verdict: computed once
    cycle_deltas: dict[tuple[str, str], np.ndarray] = field(default_factory=dict, compare=False, repr=False)
    servo: tuple[ServoDiff, ...] = ()    # only when either calibration has a servo model; the AD/AB cycle first

    def servo_gate_mdeg(self) -> float:
        """The RMS change of the servo command along the AD/AB cycle, mdeg (0 without a servo model in either)."""
        return self.servo[0].rms_deg * 1000.0 if self.servo else 0.0

    def servo_exceeds(self, tolerance_mdeg: float) -> bool:
        return self.servo_gate_mdeg() > tolerance_mdeg

    def worst_um(self) -> float:
        """The largest change of any commanded length over the MAW, um, and along the exercise cycles when an
        actuator model is involved (its commands depend on the path, not only on the pose): what --tolerance-um gates."""
        return max([a.max_change.um for a in self.axes] + [c.max_change.um for c in self.cycles])

    def exceeds(self, tolerance_um: float) -> bool:
        return self.worst_um() > tolerance_um


# ---------------------------------------------------------------- polynomial pieces

def _by_power(p: ErrorPolynomial) -> dict[int, float]:
    return {p.order - i: c for i, c in enumerate(p.coefficients)}


def coefficient_changes(old: ErrorPolynomial, new: ErrorPolynomial) -> tuple[CoefficientChange, ...]:
    """Align the coefficients by power (they are stored highest power first) and keep the changed ones."""
    o, n = _by_power(old), _by_power(new)
    powers = sorted(set(o) | set(n), reverse=True)
    changes = (CoefficientChange(k, o.get(k, 0.0), n.get(k, 0.0)) for k in powers)
    return tuple(c for c in changes if c.old != c.new)


def common_domain(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float] | None:
    lo, hi = max(a[0], b[0]), min(a[1], b[1])
    return (lo, hi) if lo <= hi else None


def _held_polynomial(poly: ErrorPolynomial, lo: float, hi: float) -> np.poly1d:
    """dl on (lo, hi) as one polynomial in theta: the polynomial itself inside its domain, a constant when held."""
    mid = 0.5 * (lo + hi)
    d_lo, d_hi = poly.domain_deg
    if d_lo <= mid <= d_hi:
        return np.poly1d(poly.coefficients)
    return np.poly1d([float(poly(poly.clamp(mid)))])


def _critical_points(diff: np.poly1d, lo: float, hi: float) -> list[float]:
    """Real roots of d/dtheta of the difference inside [lo, hi]: where |difference| can peak inside."""
    if diff.order < 2:
        return []
    roots = np.roots(diff.deriv().coeffs)
    real = roots[np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots.real))].real
    return [float(r) for r in real if lo <= r <= hi]


def _grid(lo: float, hi: float, extra: list[float]) -> np.ndarray:
    n = max(2, int(np.ceil((hi - lo) / GRID_STEP_DEG)) + 1)
    return np.unique(np.concatenate([np.linspace(lo, hi, n), np.asarray(extra, dtype=float)]))


#: values within this relative distance of the maximum are ties (a constant offset differs only by rounding)
TIE_RTOL = 1e-12


def _argmax(theta: np.ndarray, delta_mm: np.ndarray, pulses_per_mm: float) -> MaxChange:
    """The largest |delta| and the lowest angle reaching it; without the tie rule a constant offset would be
    reported at whichever angle float rounding happens to favour."""
    mag = np.abs(delta_mm)
    peak = float(np.max(mag))
    i = int(np.argmax(mag >= peak * (1.0 - TIE_RTOL)))
    return MaxChange(peak, float(theta[i]), pulses_per_mm)


def piece_max_change(old: ErrorPolynomial, new: ErrorPolynomial, dom: tuple[float, float],
                     pulses_per_mm: float) -> MaxChange:
    """Largest |dl_new - dl_old| of one piece over the common domain, each evaluated as the calibration does."""
    lo, hi = dom
    diff = np.poly1d(new.coefficients) - np.poly1d(old.coefficients)
    theta = _grid(lo, hi, [lo, hi, *_critical_points(diff, lo, hi)])
    return _argmax(theta, new(new.clamp(theta)) - old(old.clamp(theta)), pulses_per_mm)


# ---------------------------------------------------------------- whole axis (piece + hold rules)

def _breakpoints(old: Calibration, new: Calibration, axis: str, branch: str, lim: tuple[float, float]) -> list[float]:
    """Where either calibration's commanded dl switches formula: MAW ends, neutral, every domain edge."""
    pts = {lim[0], lim[1], 0.0}
    for cal in (old, new):
        for motion in AXIS_MOTIONS[axis]:
            pts.update(cal.get(motion, branch).domain_deg)
    return sorted(p for p in pts if lim[0] <= p <= lim[1])


def _axis_candidates(old: Calibration, new: Calibration, axis: str, branch: str,
                     lim: tuple[float, float]) -> list[float]:
    """Breakpoints, the limit below 0, and the critical points of the difference between consecutive breakpoints."""
    bps = _breakpoints(old, new, axis, branch, lim)
    cands = list(bps)
    if lim[0] < 0.0 <= lim[1]:
        cands.append(BELOW_ZERO)
    for lo, hi in pairwise(bps):
        pos, neg = AXIS_MOTIONS[axis]
        motion = pos if 0.5 * (lo + hi) >= 0 else neg
        diff = (_held_polynomial(new.get(motion, branch), lo, hi)
                - _held_polynomial(old.get(motion, branch), lo, hi))
        cands += _critical_points(diff, lo, hi)
    return cands


def axis_max_change(old: Calibration, new: Calibration, robot: Robot, axis: str, branch: str) -> AxisDiff:
    """Largest change of the commanded dl over the MAW range of the axis (Calibration.correction on both)."""
    lim = robot.limit(axis)
    theta = _grid(lim[0], lim[1], _axis_candidates(old, new, axis, branch, lim))
    delta = new.correction(axis, branch, theta) - old.correction(axis, branch, theta)
    key = f"{axis}_{branch}"
    steps = (steps_at_zero(old)[key], steps_at_zero(new)[key])
    return AxisDiff(axis, branch, lim, _argmax(theta, delta, robot.actuator.pulses_per_mm), steps)


# ---------------------------------------------------------------- the diff

def _commanded_part(motion: str, dom: tuple[float, float]) -> tuple[float, float]:
    """The part of a PL/EV domain where that piece is commanded: at theta = 0 the DO/IN piece takes over."""
    if MOTION_SIGN[motion] < 0 and dom[1] == 0.0 and dom[0] < 0.0:
        return dom[0], BELOW_ZERO
    return dom


def diff_piece(old: Calibration, new: Calibration, motion: str, branch: str, pulses_per_mm: float) -> PieceDiff:
    po, pn = old.get(motion, branch), new.get(motion, branch)
    dom = common_domain(po.domain_deg, pn.domain_deg)
    mc = piece_max_change(po, pn, _commanded_part(motion, dom), pulses_per_mm) if dom is not None else None
    return PieceDiff(motion, branch, po, pn, coefficient_changes(po, pn), dom, mc)


def cycle_deltas(old: Calibration, new: Calibration, robot: Robot) -> dict[tuple[str, str], np.ndarray]:
    """(path, leg) -> the change of the commanded stroke at every tick (1 ms, from home), each calibration
    commanding with its firmware model: what diff_cycles summarises and the verdict judges."""
    from parr_codegen.calibration.virtual.cycles import commanded_strokes, exercise_paths, firmware_model
    out = {}
    for path in exercise_paths():
        delta = (commanded_strokes(new, robot, path, firmware_model(new))
                 - commanded_strokes(old, robot, path, firmware_model(old)))
        for b, leg in enumerate(BRANCHES):
            out[(path.name, leg)] = delta[:, b]
    return out


def diff_cycles(old: Calibration, new: Calibration, robot: Robot,
                deltas: dict[tuple[str, str], np.ndarray]) -> tuple[CycleDiff, ...]:
    """The change of the commanded strokes along each exercise cycle (cycle_deltas), largest and RMS per leg."""
    from parr_codegen.calibration.virtual.cycles import TICK_HZ, firmware_model
    ppm = robot.actuator.pulses_per_mm
    models = (firmware_model(old), firmware_model(new))
    out = []
    for (path, leg), delta in deltas.items():
        time_s = np.arange(len(delta)) / TICK_HZ
        out.append(CycleDiff(path, leg, models, _argmax(time_s, delta, ppm), float(np.sqrt(np.mean(delta ** 2)))))
    return tuple(out)


def diff_servo(old: Calibration, new: Calibration) -> tuple[ServoDiff, ...]:
    """The change of the servo command along the AD/AB cycle, then each exercise cycle (module docstring)."""
    from parr_codegen.calibration.virtual.cycles import TICK_HZ, exercise_paths, servo_commanded, servo_path
    models = tuple("calibrated" if cal.servo is not None else "uncalibrated" for cal in (old, new))
    out = []
    for path in (servo_path(), *exercise_paths()):
        delta = servo_commanded(new, path, models[1]) - servo_commanded(old, path, models[0])
        k = int(np.argmax(np.abs(delta)))
        out.append(ServoDiff(path.name, models, float(abs(delta[k])), k / TICK_HZ,  # type: ignore[arg-type]
                             float(np.sqrt(np.mean(delta ** 2)))))
    return tuple(out)


def diff_calibrations(old: Calibration, new: Calibration, robot: Robot) -> CalibrationDiff:
    """The full semantic diff; pure (no I/O), so the CLI and the tests share it. Both calibrations must pass the
    loader's rules for this robot (check_calibration), as for any other command."""
    check_calibration(old, robot)
    check_calibration(new, robot)
    ppm = robot.actuator.pulses_per_mm
    pieces = tuple(diff_piece(old, new, m, b, ppm) for m in MOTIONS for b in BRANCHES)
    axes = tuple(axis_max_change(old, new, robot, axis, b) for axis in AXIS_MOTIONS for b in BRANCHES)
    deltas = cycle_deltas(old, new, robot) if (old.actuators or new.actuators) else {}
    servo = diff_servo(old, new) if (old.servo is not None or new.servo is not None) else ()
    return CalibrationDiff(old.content_id(), new.content_id(), pieces, axes, diff_cycles(old, new, robot, deltas),
                           deltas, servo)


# ---------------------------------------------------------------- text report

def _fmt_change(mc: MaxChange, axis: str) -> str:
    if mc.mm == 0.0:
        return "no change of the commanded length"
    return f"max |delta l| = {mc.um:.3f} um = {mc.pulses:.4f} pulses at {axis} = {mc.angle_deg:+.4f} deg"


def _fmt_domain(d: tuple[float, float]) -> str:
    return f"[{d[0]:g}, {d[1]:g}]"


def _format_piece(p: PieceDiff) -> list[str]:
    axis = MOTION_AXIS[p.motion]
    head = f"{p.motion} {p.branch}: "
    if not p.changed:
        return [head + "unchanged"]
    lines = [head + f"order {p.old.order} -> {p.new.order}"]
    for c in p.coefficients:
        unit = "mm" if c.power == 0 else f"mm/deg^{c.power}"
        lines.append(f"    theta^{c.power}: {c.old:.6g} -> {c.new:.6g} {unit} (delta {c.delta:+.6g})")
    if p.old.domain_deg != p.new.domain_deg:
        lines.append(f"    domain: {_fmt_domain(p.old.domain_deg)} -> {_fmt_domain(p.new.domain_deg)} deg")
    if p.common_domain is None:
        lines.append("    no common domain: the two fits cover disjoint angle ranges")
    else:
        assert p.max_change is not None
        lines.append(f"    over the common domain {_fmt_domain(p.common_domain)} deg: {_fmt_change(p.max_change, axis)}")
    return lines


def servo_lines(d: CalibrationDiff, tolerance_mdeg: float) -> list[str]:
    """The servo's figures and its gate's outcome (empty without a servo model in either file)."""
    if not d.servo:
        return []
    old_m, new_m = d.servo[0].models
    lines = ["", f"AD/AB servo commands from home ({old_m} -> {new_m} servo model, 1 ms ticks):"]
    for c in d.servo:
        change = ("no change of the servo command" if c.max_deg == 0.0 else
                  f"max |delta| = {c.max_deg * 1000.0:.3f} mdeg at t = {c.at_s:.3f} s, rms {c.rms_deg * 1000.0:.3f} mdeg")
        lines.append(f"  {c.path:<9} servo: {change}")
    word = "exceeds" if d.servo_exceeds(tolerance_mdeg) else "within"
    lines.append(f"servo: rms change {d.servo_gate_mdeg():.3f} mdeg along the AD/AB cycle {word} "
                 f"--servo-tolerance-mdeg {tolerance_mdeg:g} (no servo model carries uncertainty bands: this gate "
                 "decides for the servo)")
    return lines


def format_diff(d: CalibrationDiff, old_name: str, new_name: str, tolerance_um: float, gate: bool = True) -> str:
    """What `parr-codegen diff` prints; every line is deterministic (fixed order, fixed formats). `gate`: the
    tolerance decides (no uncertainty bands); otherwise the verdict does, and the last line says so."""
    lines = [f"calibration diff: {old_name} -> {new_name}",
             f"PARR_CALIBRATION_ID: 0x{d.old_id:08X} -> 0x{d.new_id:08X}", ""]
    for p in d.pieces:
        lines += _format_piece(p)
    lines += ["", "commanded length over the MAW (piece rule at 0, correction held outside each domain):"]
    for a in d.axes:
        lines.append(f"  {a.axis:5s} {a.branch}, {_fmt_domain(a.range_deg)} deg: {_fmt_change(a.max_change, a.axis)}")
        lines.append(f"        step at {a.axis} = 0 (dl(0+) - dl(0-)): {a.step_mm[0]:+.4f} -> {a.step_mm[1]:+.4f} mm")
    if d.cycles:
        old_m, new_m = d.cycles[0].models
        lines += ["", f"commanded strokes along the exercise cycles from home ({old_m} model -> {new_m} model, "
                  "1 ms ticks):"]
        for c in d.cycles:
            mc = c.max_change
            change = ("no change of the commanded stroke" if mc.mm == 0.0 else
                      f"max |delta l| = {mc.um:.3f} um = {mc.pulses:.4f} pulses at t = {mc.angle_deg:.3f} s, "
                      f"rms {c.rms_mm * 1000.0:.3f} um")
            lines.append(f"  {c.path:<9} {c.leg}: {change}")
    if gate:
        verdict = "exceeds" if d.exceeds(tolerance_um) else "within"
        lines += ["", f"largest change {d.worst_um():.3f} um {verdict} the tolerance of {tolerance_um:g} um"]
    else:
        lines += ["", f"largest change {d.worst_um():.3f} um; both files carry uncertainty bands, so the verdict below "
                  "decides (--tolerance-um only waives a significant change up to it)"]
    return "\n".join(lines) + "\n"
