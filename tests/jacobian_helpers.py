"""The rates family's host builds (tests/c/jacobian_runner.c, rates_runner.c, torques_runner.c) and reference
checks, shared by their tests."""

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


class RecordHost:
    """A runner that reads {`n_args` int32 arguments, prior} records and writes {status, `width` outputs} records
    (tests/c/*_runner.c); `shape` reshapes the outputs of one call (parr_jacobian's 2 x 3)."""

    def __init__(self, exe: Path, n_args: int, width: int, shape: tuple[int, ...] = ()):
        self.exe, self.n_args, self.width, self.shape = exe, n_args, width, shape or (width,)

    def call(self, args: list[np.ndarray], prior: int = PRIOR) -> tuple[np.ndarray, np.ndarray]:
        """(status (n,), outputs (n, *shape)) of one call per argument tuple."""
        n = len(args[0])
        rec = np.zeros((n, self.n_args + 1), dtype="<i4")
        for i, a in enumerate(args):
            rec[:, i] = a
        rec[:, self.n_args] = prior
        proc = subprocess.run([str(self.exe)], input=rec.tobytes(), capture_output=True, check=True, timeout=600)
        out = np.frombuffer(proc.stdout, dtype="<i4").reshape(n, 1 + self.width).astype(np.int64)
        return out[:, 0], out[:, 1:].reshape(n, *self.shape)


def _build(runner: str, cc: str, src_dir: Path, out_dir: Path, extra: tuple[str, ...] = ()) -> Path:
    """tests/c/<runner>.c with the generated C (-lm: a float backend's <math.h>; extra: e.g. the sanitizers')."""
    exe = out_dir / f"{runner}_{Path(cc).name}{'_san' if extra else ''}"
    subprocess.run([cc, *HOST_CFLAGS, *extra, f"-I{src_dir}", str(src_dir / "parr_kinematics.c"),
                    str(REPO / "tests" / "c" / f"{runner}.c"), "-o", str(exe), "-lm"],
                   check=True, capture_output=True, text=True)
    return exe


def build_jacobian_host(cc: str, src_dir: Path, out_dir: Path) -> RecordHost:
    """tests/c/jacobian_runner.c: outputs jac (2 x 3)."""
    return RecordHost(_build("jacobian_runner", cc, src_dir, out_dir), 3, 6, (2, 3))


def generate_variant(name: str, folder: Path) -> tuple[Robot, Lowered]:
    """An asymmetric test robot (robot_variants), designed and generated into folder."""
    from robot_variants import write_robot

    from parr_codegen.codegen.generate import design, generate
    from parr_codegen.inputs.calibration import load_calibration
    from parr_codegen.inputs.robot import load_robot
    robot = load_robot(write_robot(name, folder))
    cal = load_calibration()
    low = design(robot, cal)
    for file, body in generate(robot, cal, lowered=low).items():
        (folder / file).write_text(body)
    return robot, low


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


def any_int32_calls(low: Lowered, rd, n: int, seed: int) -> tuple[list[np.ndarray], np.ndarray]:
    """(argument arrays, which calls have every argument within its limit) for a rates-family function: n calls
    of random int32 arguments, then each argument just outside each of its limits and at INT32_MIN and INT32_MAX,
    the others 0 (inside)."""
    rng = np.random.default_rng(seed)
    limits = [low.limits_q[ax] for ax in rd.api.angles] + [(-a.limit_q, a.limit_q) for a in rd.args]
    args = [rng.integers(-(2**31), 2**31 - 1, n, endpoint=True) for _ in limits]
    edges = [[v if j == k else 0 for j in range(len(limits))]
             for k, (lo, hi) in enumerate(limits) for v in (lo - 1, hi + 1, -(2**31), 2**31 - 1)]
    args = [np.concatenate([a, np.array(edges)[:, k]]) for k, a in enumerate(args)]
    inside = np.ones(len(args[0]), dtype=bool)
    for (lo, hi), a in zip(limits, args):
        inside &= (a >= lo) & (a <= hi)
    assert (~inside).sum() >= len(edges)
    return args, inside


# ---------------------------------------------------------------- parr_ik_rates

def build_rates_host(cc: str, src_dir: Path, out_dir: Path, extra: tuple[str, ...] = ()) -> RecordHost:
    """tests/c/rates_runner.c: outputs len[0], len[1], rate[0], rate[1]; extra: e.g. the sanitizers' flags."""
    return RecordHost(_build("rates_runner", cc, src_dir, out_dir, extra), 6, 4)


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



# ---------------------------------------------------------------- parr_joint_torques

def build_torques_host(cc: str, src_dir: Path, out_dir: Path, extra: tuple[str, ...] = ()) -> RecordHost:
    """tests/c/torques_runner.c: outputs torque[0..2]; extra: e.g. the sanitizers' flags."""
    return RecordHost(_build("torques_runner", cc, src_dir, out_dir, extra), 6, 3)


def random_efforts(low: Lowered, n: int, seed: int, share: float = 1.0) -> list[np.ndarray]:
    """Random poses of the MAW, leg forces and a servo torque within `share` of their limits: six argument arrays."""
    rd = low.rate_design("parr_joint_torques")
    rng = np.random.default_rng(seed)
    return random_poses(low, n, seed) + [rng.integers(-int(a.limit_q * share), int(a.limit_q * share) + 1, n)
                                         for a in rd.args]


def mp_torques(robot: Robot, low: Lowered, args: list[np.ndarray], rows: np.ndarray) -> np.ndarray:
    """torque = J_SI^T force + e_gamma servo_torque with J from mp_jacobian (40 digits, mpmath.diff of eq. 4) at the
    given calls, N m: shape (len(rows), 3)."""
    rd = low.rate_design("parr_joint_torques")
    a_scale = 2.0**-low.angle_frac
    f_scale, t_scale = mpmath.mpf(2) ** -rd.args[0].frac, mpmath.mpf(2) ** -rd.args[2].frac
    si = 180 / (1000 * mpmath.pi)
    out = []
    for n in rows:
        J = mp_jacobian(robot, *(mpmath.mpf(int(a[n])) * a_scale for a in args[:3]))
        f = [mpmath.mpf(int(args[3 + i][n])) * f_scale for i in range(2)]
        servo = mpmath.mpf(int(args[5][n])) * t_scale
        out.append([float(si * mpmath.fsum(J[i][k] * f[i] for i in range(2)) + (servo if k == 2 else 0))
                    for k in range(3)])
    return np.array(out)
