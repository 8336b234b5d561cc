"""parr_jacobian on the emulated Cortex-M3: its executed instructions next to parr_ik's at the same poses, and
its results as the emulated core computes them (bit for bit what the model computes, the tests check), for the
fixed-point build and the float baselines alike (they write the same int32 format).

Apart from target/bench.py because the bench's call convention is len[2]: parr_jacobian writes six words.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from parr_codegen import api
from parr_codegen.api import Status
from parr_codegen.inputs.robot import Robot
from parr_codegen.kinematics.jacobian import jacobian
from parr_codegen.target.build import RATES_API, ObjectReport, build_object, link_call_image
from parr_codegen.target.counter import SCRATCH, CortexM3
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
