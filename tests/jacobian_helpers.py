"""parr_jacobian's host build (tests/c/jacobian_runner.c) and its reference checks, shared by its tests."""

from __future__ import annotations

import subprocess
from pathlib import Path

import mpmath
import numpy as np

from parr_codegen.fixedpoint.design import Lowered
from parr_codegen.inputs.robot import Robot
from parr_codegen.kinematics.reference import mp_jacobian

REPO = Path(__file__).resolve().parent.parent
HOST_CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wconversion", "-Wsign-conversion", "-Werror", "-pedantic", "-O2"]
#: what jac holds before a call: outside every element's proven range, so a write shows
PRIOR = -0x7A5A5A5A


class JacobianHost:
    def __init__(self, exe: Path):
        self.exe = exe

    def call(self, args: list[np.ndarray], prior: int = PRIOR) -> tuple[np.ndarray, np.ndarray]:
        """(status (n,), jac (n, 2, 3)) of one call per pose."""
        n = len(args[0])
        rec = np.zeros((n, 4), dtype="<i4")
        for i, a in enumerate(args):
            rec[:, i] = a
        rec[:, 3] = prior
        proc = subprocess.run([str(self.exe)], input=rec.tobytes(), capture_output=True, check=True, timeout=600)
        out = np.frombuffer(proc.stdout, dtype="<i4").reshape(n, 7).astype(np.int64)
        return out[:, 0], out[:, 1:].reshape(n, 2, 3)


def build_jacobian_host(cc: str, src_dir: Path, out_dir: Path) -> JacobianHost:
    """tests/c/jacobian_runner.c with the generated C (-lm: a float backend's <math.h>)."""
    exe = out_dir / f"jacobian_runner_{Path(cc).name}"
    subprocess.run([cc, *HOST_CFLAGS, f"-I{src_dir}", str(src_dir / "parr_kinematics.c"),
                    str(REPO / "tests" / "c" / "jacobian_runner.c"), "-o", str(exe), "-lm"],
                   check=True, capture_output=True, text=True)
    return JacobianHost(exe)


def random_poses(low: Lowered, n: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.integers(low.limits_q[ax][0], low.limits_q[ax][1] + 1, n) for ax in ("alpha", "beta", "gamma")]


def mp_reference(robot: Robot, low: Lowered, args: list[np.ndarray], rows: np.ndarray) -> np.ndarray:
    """mp_jacobian (40 digits, mpmath.diff of eq. 4) at the given poses, rounded to float64: shape (len(rows), 2, 3)."""
    scale = 2.0**-low.angle_frac
    return np.array([[[float(x) for x in row] for row in mp_jacobian(robot, *(mpmath.mpf(int(a[n])) * scale
                                                                              for a in args))] for n in rows])


def worst_error_mm_per_deg(robot: Robot, low: Lowered, args: list[np.ndarray], jac: np.ndarray,
                           rows: np.ndarray) -> float:
    """max |jac - mp_jacobian| over the given poses, mm/deg."""
    if len(rows) == 0:
        return 0.0
    return float(np.abs(jac[rows] * 2.0**-low.jacobian.frac - mp_reference(robot, low, args, rows)).max())
