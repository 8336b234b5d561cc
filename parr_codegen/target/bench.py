"""The instruction-count bench: fixed, float32 and float64 builds of the same kinematics on an emulated M3.

Deterministic by construction: executed instructions are counted (not timed) in unicorn, over fixed-seed
points, and the accuracy is measured against the mpmath reference at the same quantised inputs.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import mpmath

from parr_codegen import api
from parr_codegen.api import Status
from parr_codegen.inputs.calibration import Calibration
from parr_codegen.inputs.robot import Robot
from parr_codegen.kinematics.reference import mp_function_lengths
from parr_codegen.kinematics.reference import calibrated_lengths, ik_lengths
from parr_codegen.kinematics.track_reference import servo_commands, track_commands
from parr_codegen.target.build import API, SOURCE, build_object, header_constants, link_call_image
from parr_codegen.target.counter import STATE, CortexM3
from parr_codegen.target.elfinfo import section_sizes
from parr_codegen.target.jacobian_bench import (CallCount, JacobianCount, count_ik_rates, count_jacobian,
                                                count_joint_torques, max_error_nm_per_deg, max_rate_error_nm_s,
                                                max_torque_error_unm, rates_args, seeded_args)
from parr_codegen.target.profile import LineMap, profile
from parr_codegen.target.vectors import N_POINTS, Limits, random_points, track_path

VARIANTS = ("fixed", "float32", "float64")
STATUS_OK = 0
#: mean executed instructions per call, over calls inside the calibration domain (api.Function.instructions_max)
TARGETS = {f.name: f.instructions_max for f in api.FUNCTIONS}
#: limits of the fixed-point build: proven PARR_ERROR_BOUND_IK_NM, flash of every function, static RAM, stack
BOUND_TARGET_NM, FLASH_TARGET, RAM_TARGET, STACK_TARGET = 50, 2304, 0, 64
#: parr_ik_track: at most this many instructions in ANY call along the bench's path, and this many state bytes
TRACK_TARGET, TRACK_STATE_TARGET = 400, 64
#: with a servo model too (three channels in one call): at most this many in any call
TRACK_SERVO_TARGET = 300
TRACK_WALK = 400   # combined-pose ticks after the DO/PL and IN/EV cycles of the track path
CORE_MHZ = 72


@dataclass(frozen=True)
class FunctionStats:
    function: str
    calls: int
    in_domain: int
    mean_in_domain: float
    max_in_domain: int
    mean_all: float
    max_all: int
    cycles_mean: float
    cycles_max: int
    stack_bytes: int
    max_error_nm: float
    mix: tuple[tuple[str, float], ...]  # mean executed instructions per call by class, largest first
    parts: tuple[tuple[str, float], ...] = ()  # fixed parr_ik: mean executed instructions per call by part
    max_servo_error_udeg: float = 0.0           # parr_ik_track: |*servo - the exact servo command|, micro-degrees


@dataclass(frozen=True)
class VariantReport:
    numeric: str
    object_code: int     # .text + .rodata of the generated object
    object_ram: int      # .data + .bss of the generated object
    linked_code: int     # flash of the functions with what they pull in (libgcc, libm)
    static_stack: int    # worst -fstack-usage of the generated functions
    error_bound_nm: int
    functions: tuple[FunctionStats, ...]
    track_state_bytes: int = 0   # sizeof(parr_track_t)
    function_bounds_nm: dict[str, int] = field(default_factory=dict)   # PARR_ERROR_BOUND_IK_NM, ... (-1: none)
    track_servo: bool = False    # parr_ik_track commands the servo from a servo model (PARR_TRACK_SERVO_MODEL)
    servo_bound_udeg: int = 0    # PARR_ERROR_BOUND_IK_TRACK_SERVO_UDEG
    jacobian: JacobianRow | None = None   # parr_jacobian at parr_ik's points (None: the build has none)
    #: parr_ik_rates at parr_ik's points (none: the build has none)
    calls: tuple[CallRow, ...] = ()


@dataclass(frozen=True)
class JacobianRow:
    """parr_jacobian of one variant: its counts next to parr_ik's at the same poses, and its largest error."""

    count: JacobianCount
    max_error_nm_per_deg: float
    bound_nm_per_deg: int        # PARR_ERROR_BOUND_JACOBIAN (-1: a float baseline, unproven)


@dataclass(frozen=True)
class CallRow:
    """parr_ik_rates of one variant: counts next to parr_ik's, and its largest error."""

    function: str
    count: CallCount
    max_error: float             # millionths of its unit (nm/s)
    bound: int                   # its bound macro (-1: a float baseline, unproven)


Reference = dict[str, list[tuple[mpmath.mpf, mpmath.mpf]]]


def reference_lengths(robot: Robot, cal: Calibration, points: dict[str, list[tuple[int, ...]]],
                      angle_frac_bits: int) -> Reference:
    """mpmath lengths (mm) at the exact quantised angles of every point."""
    scale = mpmath.mpf(2) ** angle_frac_bits
    return {fn.name: [mp_function_lengths(fn, robot, cal, *(mpmath.mpf(x) / scale for x in p))
                      for p in points[fn.name]] for fn in api.FUNCTIONS}


def track_reference(robot: Robot, cal: Calibration, path: list[tuple[int, ...]], angle_frac_bits: int
                    ) -> list[tuple[float, float, float]]:
    """What parr_ik_track must command along the path (float64: the actuator model's commands; for a paper
    model the single-axis corrections, or the uncalibrated lengths on combined poses), and the servo's command
    (its exact model's, or gamma)."""
    deg = [[x * 2.0**-angle_frac_bits for x in axis] for axis in zip(*path)]
    servo = servo_commands(cal, deg[2])
    if cal.actuators:
        out = track_commands(robot, cal, *deg)
    else:
        out = ik_lengths(robot, *deg)
        for k, (a, b, g) in enumerate(zip(*deg)):
            if b == 0 and g == 0:
                out[k] = calibrated_lengths(robot, cal, "alpha", a)
            elif a == 0 and g == 0:
                out[k] = calibrated_lengths(robot, cal, "beta", b)
    return [(float(x), float(y), float(g)) for (x, y), g in zip(out, servo)]


def measure_track(cpu: CortexM3, path: list[tuple[int, ...]], ref: list[tuple[float, float, float]],
                  length_frac_bits: int, angle_frac_bits: int = 16) -> FunctionStats:
    """parr_ik_track along the path on one state from parr_track_init (the state lives in the emulator's RAM)."""
    cpu.paint_stack()
    cpu.call("parr_track_init", STATE)
    counts, inside, cycles, errors, servo_errors = [], [], [], [], []
    mix: Counter[str] = Counter()
    for p, r in zip(path, ref):
        res = cpu.call("parr_ik_track", STATE, *p, servo_out=True)
        mix.update(cpu.last_mix())
        counts.append(res.instructions)
        cycles.append(res.cycles)
        if res.ret == STATUS_OK:
            inside.append(res.instructions)
        if res.ret == Status.OUT_OF_REACH:   # the reference below has no reach rule: the path must stay inside
            raise RuntimeError(f"the bench's parr_ik_track path left the actuators' reach at {p}")
        errors.append(max(abs(o * 2.0**-length_frac_bits - x) for o, x in zip(res.out, r[:2])) * 1e6)
        assert res.servo is not None
        servo_errors.append(abs(res.servo * 2.0**-angle_frac_bits - r[2]) * 1e6)
    mean_mix = tuple((cls, n / len(path)) for cls, n in sorted(mix.items(), key=lambda kv: (-kv[1], kv[0])))
    return FunctionStats("parr_ik_track", len(path), len(inside), _mean(inside), max(inside, default=0),
                         _mean(counts), max(counts), _mean(cycles), max(cycles), cpu.stack_high_water(), max(errors),
                         mean_mix, max_servo_error_udeg=max(servo_errors))


def _error_nm(out: tuple[int, int], ref: tuple[mpmath.mpf, mpmath.mpf], length_frac_bits: int) -> float:
    scale = mpmath.mpf(2) ** length_frac_bits
    return float(max(abs(mpmath.mpf(o) / scale - r) for o, r in zip(out, ref)) * 1_000_000)


def _mean(xs: list[int]) -> float:
    return sum(xs) / len(xs) if xs else float("nan")


def measure_function(cpu: CortexM3, fn: str, points: list[tuple[int, ...]], ref: list[tuple[mpmath.mpf, mpmath.mpf]],
                     length_frac_bits: int, lines: tuple[LineMap, str] | None = None) -> FunctionStats:
    """lines: (line map, source text) of a -g build, for the per-part profile."""
    cpu.paint_stack()
    counts, inside, cycles, errors = [], [], [], []
    mix: Counter[str] = Counter()
    addresses: Counter[int] = Counter()
    for p, r in zip(points, ref):
        res = cpu.call(fn, *p)
        mix.update(cpu.last_mix())
        if lines is not None:
            addresses.update(cpu.last_addresses())
        counts.append(res.instructions)
        cycles.append(res.cycles)
        if res.ret == Status.OK:
            inside.append(res.instructions)
        if res.ret in api.WRITTEN:   # a refused call (out of range or of reach) writes nothing to measure
            errors.append(_error_nm(res.out, r, length_frac_bits))
    mean_mix = tuple((cls, n / len(points)) for cls, n in sorted(mix.items(), key=lambda kv: (-kv[1], kv[0])))
    parts = tuple(profile(addresses, lines[0], lines[1], len(points)).items()) if lines is not None else ()
    return FunctionStats(fn, len(points), len(inside), _mean(inside), max(inside, default=0), _mean(counts),
                         max(counts), _mean(cycles), max(cycles), cpu.stack_high_water(), max(errors, default=0.0),
                         mean_mix, parts)


def bench_variant(numeric: str, gen_dir: Path, work: Path, points: dict[str, list[tuple[int, ...]]],
                  ref: Reference, angle_frac_bits: int, robot: Robot | None = None) -> VariantReport:
    """points/ref may carry "parr_ik_track": a path, called in order on one state."""
    """Cross-compile one variant, call each API function on every point, summarise."""
    work.mkdir(parents=True, exist_ok=True)
    report = build_object(gen_dir, work, debug=numeric == "fixed")
    consts = header_constants(gen_dir, work)
    if consts["ANGLE_FRAC_BITS"] != angle_frac_bits:
        raise ValueError(f"{numeric}: PARR_ANGLE_FRAC_BITS differs from the fixed variant's; points not comparable")
    elf = link_call_image([report.obj], work / f"bench_{numeric}.elf")
    cpu = CortexM3(elf)
    lines = (LineMap(elf, SOURCE), (gen_dir / SOURCE).read_text()) if numeric == "fixed" else None
    stats = tuple(measure_function(cpu, fn, points[fn], ref[fn], consts["LENGTH_FRAC_BITS"],
                                   lines if fn == "parr_ik" else None) for fn in API)
    if "parr_ik_track" in points:
        stats += (measure_track(cpu, points["parr_ik_track"], ref["parr_ik_track"],  # type: ignore[arg-type]
                                consts["LENGTH_FRAC_BITS"], consts["ANGLE_FRAC_BITS"]),)
    linked = section_sizes(elf)
    jac = None
    poses = [(int(a), int(b), int(g)) for a, b, g in points["parr_ik"]]   # the rates family's, at parr_ik's points
    if robot is not None and consts["JACOBIAN_FRAC_BITS"] >= 0:
        count = count_jacobian(gen_dir, work / "jacobian", poses, report)
        jac = JacobianRow(count, max_error_nm_per_deg(robot, count, poses, angle_frac_bits,
                                                      consts["JACOBIAN_FRAC_BITS"]), consts["ERROR_BOUND_JACOBIAN"])
    calls: tuple[CallRow, ...] = ()
    if robot is not None and consts["SPEED_FRAC_BITS"] >= 0:
        rc = count_ik_rates(gen_dir, work / "ik_rates", rates_args(poses, consts["MAX_RATE"]), report)
        calls += (CallRow("parr_ik_rates", rc, max_rate_error_nm_s(robot, rc, angle_frac_bits, consts["RATE_FRAC_BITS"],
                                                                   consts["SPEED_FRAC_BITS"]),
                          consts["ERROR_BOUND_IK_RATES_NM_S"]),)
    if robot is not None and consts["TORQUE_FRAC_BITS"] >= 0:
        limits = (consts["MAX_FORCE"], consts["MAX_FORCE"], consts["MAX_SERVO_TORQUE"])
        tc = count_joint_torques(gen_dir, work / "joint_torques", seeded_args(poses, limits), report)
        calls += (CallRow("parr_joint_torques", tc, max_torque_error_unm(robot, tc, angle_frac_bits,
                                                                         consts["FORCE_FRAC_BITS"],
                                                                         consts["TORQUE_FRAC_BITS"]),
                          consts["ERROR_BOUND_JOINT_TORQUES_UNM"]),)
    return VariantReport(numeric, report.sizes.code, report.sizes.static_ram, linked.code + linked.data,
                         report.worst_stack, consts["ERROR_BOUND_NM"], stats, consts["TRACK_STATE_BYTES"],
                         {fn: consts[f"ERROR_BOUND_{fn[5:].upper()}_NM"] for fn in API},
                         bool(consts.get("TRACK_SERVO_MODEL", 0)), consts.get("ERROR_BOUND_IK_TRACK_SERVO_UDEG", 0),
                         jac, calls)


def run_bench(generate_into: Callable[[str, Path], None], robot: Robot, cal: Calibration, work: Path,
              n_points: int = N_POINTS, progress: Callable[[str], None] = lambda _m: None) -> list[VariantReport]:
    """generate_into(numeric, folder) writes one variant's sources; everything else happens here."""
    dirs = {}
    for numeric in VARIANTS:
        dirs[numeric] = work / numeric / "src"
        generate_into(numeric, dirs[numeric])
    consts = header_constants(dirs["fixed"], work)
    points = random_points(Limits.from_constants(consts), n_points)
    progress(f"reference: {len(api.FUNCTIONS) * n_points} mpmath evaluations")
    ref = reference_lengths(robot, cal, points, consts["ANGLE_FRAC_BITS"])
    points["parr_ik_track"] = track_path(Limits.from_constants(consts), TRACK_WALK)  # type: ignore[assignment]
    ref["parr_ik_track"] = track_reference(robot, cal, points["parr_ik_track"], consts["ANGLE_FRAC_BITS"])  # type: ignore[assignment]
    reports = []
    for numeric in VARIANTS:
        progress(f"{numeric}: cross-compiling and counting")
        reports.append(bench_variant(numeric, dirs[numeric], work / numeric, points, ref, consts["ANGLE_FRAC_BITS"],
                                     robot))
    return reports


@dataclass(frozen=True)
class PassReport:
    """parr_ik with one lowering pass switched off (or all: name "none"), against the full lowering."""

    name: str
    instructions: float     # mean per call
    bound_nm: int           # PARR_ERROR_BOUND_IK_NM
    code_bytes: int
    calls: int              # how many points the mean is over


#: calls per variant of the pass table (parr_ik runs the same straight-line code for every pose)
PASS_POINTS = 100


def run_passes(generate_without: Callable[[tuple[str, ...], Path], int], names: tuple[str, ...], work: Path,
               points: list[tuple[int, ...]]) -> list[PassReport]:
    """parr_ik's count with each pass off, then with all off; generate_without(off, folder) -> its IK bound."""
    out = []
    for name, off in [("all on", ()), *((n, (n,)) for n in names), ("all off", names)]:
        folder = work / f"pass_{name.replace(' ', '_')}"
        bound = generate_without(off, folder / "src")
        report = build_object(folder / "src", folder)
        cpu = CortexM3(link_call_image([report.obj], folder / "ik.elf"))
        counts = [cpu.call("parr_ik", *p).instructions for p in points[:PASS_POINTS]]
        out.append(PassReport(name, _mean(counts), bound, report.sizes.code, len(counts)))
    return out
