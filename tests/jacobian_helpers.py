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


# ---------------------------------------------------------------- parr_ik_rates

class SevenWordHost:
    """A runner that reads {six int32 arguments, prior} records and writes {status, `width` outputs} records."""

    def __init__(self, exe: Path, width: int):
        self.exe = exe
        self.width = width

    def call(self, args: list[np.ndarray], prior: int = PRIOR) -> tuple[np.ndarray, np.ndarray]:
        """(status (n,), outputs (n, width)) of one call per argument tuple."""
        n = len(args[0])
        rec = np.zeros((n, 7), dtype="<i4")
        for i, a in enumerate(args):
            rec[:, i] = a
        rec[:, 6] = prior
        proc = subprocess.run([str(self.exe)], input=rec.tobytes(), capture_output=True, check=True, timeout=600)
        out = np.frombuffer(proc.stdout, dtype="<i4").reshape(n, 1 + self.width).astype(np.int64)
        return out[:, 0], out[:, 1:]


def _build(runner: str, width: int, cc: str, src_dir: Path, out_dir: Path, extra: tuple[str, ...]) -> SevenWordHost:
    exe = out_dir / f"{runner}_{Path(cc).name}{'_san' if extra else ''}"
    subprocess.run([cc, *HOST_CFLAGS, *extra, f"-I{src_dir}", str(src_dir / "parr_kinematics.c"),
                    str(REPO / "tests" / "c" / f"{runner}.c"), "-o", str(exe), "-lm"],
                   check=True, capture_output=True, text=True)
    return SevenWordHost(exe, width)


def build_rates_host(cc: str, src_dir: Path, out_dir: Path, extra: tuple[str, ...] = ()) -> SevenWordHost:
    """tests/c/rates_runner.c (outputs len[0], len[1], rate[0], rate[1]); extra: e.g. the sanitizers' flags."""
    return _build("rates_runner", 4, cc, src_dir, out_dir, extra)


def random_rates(low: Lowered, n: int, seed: int, share: float = 1.0) -> list[np.ndarray]:
    """Random poses of the MAW and angle rates within `share` of PARR_MAX_RATE: six argument arrays."""
    rd = low.rate_design("parr_ik_rates")
    rng = np.random.default_rng(seed)
    limit = int(rd.args[0].limit_q * share)
    return random_poses(low, n, seed) + [rng.integers(-limit, limit + 1, n) for _ in rd.args]


def mp_rates(robot: Robot, low: Lowered, args: list[np.ndarray], rows: np.ndarray) -> np.ndarray:
    """d l_i/dt = mp_jacobian . w (40 digits, mpmath.diff of eq. 4) at the given calls, mm/s: shape (len(rows), 2)."""
    rd = low.rate_design("parr_ik_rates")
    a_scale, r_scale = 2.0**-low.angle_frac, mpmath.mpf(2) ** -rd.args[0].frac
    out = []
    for n in rows:
        J = mp_jacobian(robot, *(mpmath.mpf(int(a[n])) * a_scale for a in args[:3]))
        w = [mpmath.mpf(int(a[n])) * r_scale for a in args[3:]]
        out.append([float(mpmath.fsum(J[i][k] * w[k] for k in range(3))) for i in range(2)])
    return np.array(out)

