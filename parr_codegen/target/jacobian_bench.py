"""parr_jacobian and parr_ik_rates on the emulated Cortex-M3: its executed instructions next to parr_ik's at the same poses, and
its results as the emulated core computes them (bit for bit what the model computes, the tests check), for the
fixed-point build and the float baselines alike (they write the same int32 format).

Apart from target/bench.py because the bench's call convention is len[2]: parr_jacobian writes six words, and
parr_ik_rates takes three more arguments and writes len[2] and rate[2].
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from parr_codegen import api
from parr_codegen.api import Status
from parr_codegen.inputs.robot import Robot
from parr_codegen.kinematics.jacobian import jacobian
from parr_codegen.target.build import RATES_API, ObjectReport, build_object, link_call_image
from parr_codegen.target.counter import SCRATCH, STATE, CortexM3
from parr_codegen.target.elfinfo import function_symbols

ENTRY = api.RATES[0]
#: the instruction budget: this many times parr_ik's mean count at the same poses
RATIO_BUDGET = 1.6


@dataclass(frozen=True)
class JacobianCount:
    calls: int                   # poses both functions accepted (PARR_OK)
    mean: float                  # parr_jacobian, mean executed instructions per call
    max: int
    ik_mean: float               # parr_ik at the same poses
    stack_bytes: int             # -fstack-usage of the worst generated function
    code_bytes: int              # parr_jacobian's own code (its symbol's size; the tables are apart)
    results: tuple[tuple[int, tuple[int, ...]], ...]   # per pose: (status, the six words of jac)

    @property
    def ratio(self) -> float:
        return self.mean / self.ik_mean


def max_error_nm_per_deg(robot: Robot, count: JacobianCount, poses: list[tuple[int, int, int]],
                         angle_frac_bits: int, jacobian_frac_bits: int) -> float:
    """max |jac - J| over the calls that wrote jac, nm/deg, J from kinematics.jacobian (float64, its own
    derivative of the robot's kinematics, at the same quantised angles)."""
    worst = 0.0
    for (status, words), pose in zip(count.results, poses):
        if status != Status.OK:
            continue
        exact = jacobian(robot, *(q * 2.0**-angle_frac_bits for q in pose)).reshape(-1)
        got = np.array(words, dtype=float) * 2.0**-jacobian_frac_bits
        worst = max(worst, float(np.max(np.abs(got - exact))) * 1e6)
    return worst


def count_jacobian(gen_dir: Path, work: Path, poses: list[tuple[int, int, int]],
                   report: ObjectReport | None = None) -> JacobianCount:
    """Cross-compile the generated C (or take the object a caller already built, `report`), call parr_jacobian
    (and parr_ik) at every pose."""
    work.mkdir(parents=True, exist_ok=True)
    report = build_object(gen_dir, work) if report is None else report
    elf = link_call_image([report.obj], work / "jacobian.elf", RATES_API)
    cpu = CortexM3(elf)
    counts, ik_counts, results = [], [], []
    words = 6
    for p in poses:
        res = cpu.call(ENTRY.name, *p)
        jac = struct.unpack(f"<{words}i", bytes(cpu.uc.mem_read(SCRATCH, 4 * words)))
        results.append((res.ret, jac))
        if res.ret == Status.OK:
            counts.append(res.instructions)
            ik_counts.append(cpu.call("parr_ik", *p).instructions)
    mean = sum(counts) / len(counts) if counts else float("nan")
    ik_mean = sum(ik_counts) / len(ik_counts) if ik_counts else float("nan")
    code = function_symbols(elf)[ENTRY.name][1]
    return JacobianCount(len(counts), mean, max(counts, default=0), ik_mean, report.worst_stack, code,
                         tuple(results))


RATES_ENTRY = api.RATES[1]
#: the angle rates the bench passes: uniform within this share of their limit (most calls within the speed
#: limit), seeded
RATE_SHARE = 1 / 3
RATES_SEED = 23


@dataclass(frozen=True)
class CallCount:
    """parr_ik_rates called at the bench's poses with seeded angle rates."""

    calls: int                   # calls that wrote (PARR_OK, or PARR_OVER_LIMIT)
    over_limit: int              # of which PARR_OVER_LIMIT
    mean: float                  # mean executed instructions per call (lengths and rates together)
    max: int
    ik_mean: float               # parr_ik at the same poses
    code_bytes: int              # the function's own code
    results: tuple[tuple[int, tuple[int, ...]], ...]   # per call: (status, the words it writes)
    calls_args: tuple[tuple[int, ...], ...]            # the six arguments of each call

    @property
    def ratio(self) -> float:
        return self.mean / self.ik_mean


def seeded_args(poses: list[tuple[int, int, int]], limits_q: tuple[int, ...]) -> list[tuple[int, ...]]:
    """Each pose with one more argument per limit (seeded, uniform within RATE_SHARE of it)."""
    rng = np.random.default_rng(RATES_SEED)
    w = np.stack([rng.integers(-int(q * RATE_SHARE), int(q * RATE_SHARE) + 1, len(poses)) for q in limits_q], axis=1)
    return [(*p, *(int(x) for x in r)) for p, r in zip(poses, w)]


def rates_args(poses: list[tuple[int, int, int]], max_rate_q: int) -> list[tuple[int, ...]]:
    """parr_ik_rates' arguments: each pose with three angle rates."""
    return seeded_args(poses, (max_rate_q,) * 3)


def _count(gen_dir: Path, work: Path, entry: api.Function, calls: list[tuple[int, ...]], words: int,
           one: Callable[[CortexM3, tuple[int, ...]], tuple[int, int]], report: ObjectReport | None) -> CallCount:
    work.mkdir(parents=True, exist_ok=True)
    report = build_object(gen_dir, work) if report is None else report
    elf = link_call_image([report.obj], work / f"{entry.name}.elf", RATES_API)
    cpu = CortexM3(elf)
    counts, ik_counts, results = [], [], []
    over = 0
    for c in calls:
        status, n = one(cpu, c)
        results.append((status, struct.unpack(f"<{words}i", bytes(cpu.uc.mem_read(SCRATCH, 4 * words)))))
        if status in (Status.OK, Status.OVER_LIMIT):
            over += status == Status.OVER_LIMIT
            counts.append(n)
            ik_counts.append(cpu.call("parr_ik", *c[:3]).instructions)
    mean = sum(counts) / len(counts) if counts else float("nan")
    ik_mean = sum(ik_counts) / len(ik_counts) if ik_counts else float("nan")
    code = function_symbols(elf)[entry.name][1]
    return CallCount(len(counts), over, mean, max(counts, default=0), ik_mean, code, tuple(results), tuple(calls))


def count_ik_rates(gen_dir: Path, work: Path, calls: list[tuple[int, ...]],
                   report: ObjectReport | None = None) -> CallCount:
    """Call parr_ik_rates (and parr_ik at the same pose) with each argument tuple on the emulated core."""
    def one(cpu: CortexM3, c: tuple[int, ...]) -> tuple[int, int]:
        res = cpu.call(RATES_ENTRY.name, *c, servo_out=True)   # len at SCRATCH, rate at SCRATCH + 8
        return res.ret, res.instructions
    return _count(gen_dir, work, RATES_ENTRY, calls, 4, one, report)


TORQUES_ENTRY = api.RATES[2]


def count_joint_torques(gen_dir: Path, work: Path, calls: list[tuple[int, ...]],
                        report: ObjectReport | None = None) -> CallCount:
    """Call parr_joint_torques (force[2] at STATE, torque[3] at SCRATCH) with each argument tuple (alpha, beta,
    gamma, force[0], force[1], servo_torque), and parr_ik at the same pose."""
    def one(cpu: CortexM3, c: tuple[int, ...]) -> tuple[int, int]:
        cpu.uc.mem_write(STATE, struct.pack("<2i", c[3], c[4]))
        res = cpu.call(TORQUES_ENTRY.name, *c[:3], STATE, c[5])
        return res.ret, res.instructions
    return _count(gen_dir, work, TORQUES_ENTRY, calls, 3, one, report)


def max_torque_error_unm(robot: Robot, count: CallCount, angle_frac_bits: int, force_frac_bits: int,
                         torque_frac_bits: int) -> float:
    """max |torque - (J_SI^T force + e_gamma servo_torque)| over the calls that wrote, uN m, J from
    kinematics.jacobian (float64) at the same quantised arguments."""
    from parr_codegen.kinematics.statics import joint_torques, to_si
    rows = [(c, w) for c, (st, w) in zip(count.calls_args, count.results) if st == Status.OK]
    if not rows:
        return float("nan")
    args = np.array([c for c, _ in rows], dtype=float)
    got = np.array([w for _, w in rows], dtype=float) * 2.0**-torque_frac_bits
    deg = args[:, :3] * 2.0**-angle_frac_bits
    ref = joint_torques(to_si(jacobian(robot, deg[:, 0], deg[:, 1], deg[:, 2])), args[:, 3:5] * 2.0**-force_frac_bits,
                        args[:, 5] * 2.0**-torque_frac_bits)
    return float(np.max(np.abs(got - ref))) * 1e6


def max_rate_error_nm_s(robot: Robot, count: CallCount, angle_frac_bits: int, rate_frac_bits: int,
                        speed_frac_bits: int) -> float:
    """max |rate - J w| over the calls that wrote, nm/s, J from kinematics.jacobian (float64) at the same
    quantised arguments."""
    from parr_codegen.kinematics.jacobian import leg_speeds
    rows = [(c, w) for c, (st, w) in zip(count.calls_args, count.results) if st in (Status.OK, Status.OVER_LIMIT)]
    if not rows:
        return float("nan")
    args = np.array([c for c, _ in rows], dtype=float)
    got = np.array([w[2:] for _, w in rows], dtype=float) * 2.0**-speed_frac_bits
    ref = leg_speeds(robot, args[:, :3] * 2.0**-angle_frac_bits, args[:, 3:] * 2.0**-rate_frac_bits)
    return float(np.max(np.abs(got - ref))) * 1e6
