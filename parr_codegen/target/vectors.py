"""Golden input vectors for the generated API: fixed-seed random points of the MAW, corners, edges, junk.

The same list feeds the host build and the emulated Cortex-M3, so their outputs can be compared line by line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parr_codegen.inputs.calibration import AXIS_MOTIONS, Calibration

FUNCTIONS = ("parr_ik", "parr_ik_dopl", "parr_ik_inev", "parr_ik_track", "parr_track_init")
#: the isokinetic exercise of the issue: +-14 deg at 10 deg/s, here at a 100 Hz control tick
CYCLE_AMPLITUDE_DEG, CYCLE_SPEED_DEG_S, TICK_HZ = 14.0, 10.0, 100.0
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
SEED = 20200417
#: random MAW points per function in the bench
N_POINTS = 1000


@dataclass(frozen=True)
class Limits:
    """The MAW in the angle format, read from the generated header (PARR_ALPHA_MIN, ...)."""

    angle_frac_bits: int
    alpha: tuple[int, int]
    beta: tuple[int, int]
    gamma: tuple[int, int]

    @classmethod
    def from_constants(cls, c: dict[str, int]) -> Limits:
        return cls(c["ANGLE_FRAC_BITS"], (c["ALPHA_MIN"], c["ALPHA_MAX"]), (c["BETA_MIN"], c["BETA_MAX"]),
                   (c["GAMMA_MIN"], c["GAMMA_MAX"]))


@dataclass(frozen=True)
class Case:
    function: str
    args: tuple[int, ...]

    @property
    def row(self) -> tuple[int, int, int, int]:
        a = self.args + (0,) * (3 - len(self.args))
        return (FUNCTIONS.index(self.function), a[0], a[1], a[2])


def random_points(lim: Limits, n: int, seed: int = SEED) -> dict[str, list[tuple[int, ...]]]:
    """n uniform integer points of the MAW per function (the bench's and the golden run's random part)."""
    rng = np.random.default_rng(seed)
    draw = lambda lo_hi: rng.integers(lo_hi[0], lo_hi[1], endpoint=True, size=n)  # noqa: E731
    a, b, g = draw(lim.alpha), draw(lim.beta), draw(lim.gamma)
    return {"parr_ik": [(int(x), int(y), int(z)) for x, y, z in zip(a, b, g)],
            "parr_ik_dopl": [(int(x),) for x in draw(lim.alpha)],
            "parr_ik_inev": [(int(x),) for x in draw(lim.beta)]}


def isokinetic_cycle(amplitude_deg: float = CYCLE_AMPLITUDE_DEG, speed_deg_s: float = CYCLE_SPEED_DEG_S,
                     tick_hz: float = TICK_HZ, frac_bits: int = 16) -> list[int]:
    """One exercise cycle from home: out to +amplitude, back through home to -amplitude, and home again."""
    step = speed_deg_s / tick_hz
    n = int(round(amplitude_deg / step))
    quarter = [k * step for k in range(n + 1)]
    degs = quarter + quarter[-2::-1] + [-x for x in quarter[1:]] + [-x for x in quarter[-2::-1]]
    return [int(round(d * 2**frac_bits)) for d in degs]


def track_path(lim: Limits, n_walk: int, seed: int = SEED) -> list[tuple[int, int, int]]:
    """A control sequence for parr_ik_track from homing: a DO/PL cycle, an IN/EV cycle, then a combined random
    walk of alpha, beta and gamma with frequent reversals inside the middle half of the MAW."""
    cyc = isokinetic_cycle(frac_bits=lim.angle_frac_bits)
    path = [(a, 0, 0) for a in cyc] + [(0, b, 0) for b in cyc]
    rng = np.random.default_rng(seed)
    pos, direction = [0, 0, 0], [1, 1, 1]
    step = 0.3 * 2**lim.angle_frac_bits
    for _ in range(n_walk):
        for k, (lo, hi) in enumerate((lim.alpha, lim.beta, lim.gamma)):
            if rng.random() < 0.05:
                direction[k] = -direction[k]
            pos[k] = int(np.clip(pos[k] + direction[k] * rng.uniform(0, step), lo // 2, hi // 2))
        path.append((pos[0], pos[1], pos[2]))
    return path


def track_cases(lim: Limits, n_walk: int = 600) -> list[Case]:
    """Golden cases for parr_ik_track on one state: init, the track path with an out-of-MAW call every 50
    ticks (it must change nothing), a re-init half way."""
    cases = [Case("parr_track_init", ())]
    path = track_path(lim, n_walk)
    junk = [(INT32_MIN, 0, 0), (0, INT32_MAX, 0), (0, 0, lim.gamma[1] + 1), (lim.alpha[0] - 1, 0, 0)]
    for k, p in enumerate(path):
        if k == len(path) // 2:
            cases.append(Case("parr_track_init", ()))
        if k % 50 == 25:
            cases.append(Case("parr_ik_track", junk[(k // 50) % len(junk)]))
        cases.append(Case("parr_ik_track", p))
    return cases


def _edges(lo: int, hi: int) -> list[int]:
    """Values at and around an axis' limits, neutral and the int32 extremes."""
    return [INT32_MIN, INT32_MIN + 1, lo - 1, lo, lo + 1, -1, 0, 1, hi - 1, hi, hi + 1, INT32_MAX - 1, INT32_MAX]


def domain_edges(cal: Calibration, axis: str, frac_bits: int) -> list[int]:
    """The calibration domain edges of an axis in the angle format, with their neighbours."""
    out: set[int] = set()
    for motion in AXIS_MOTIONS[axis]:
        for branch in ("l1", "l2"):
            for edge in cal.get(motion, branch).domain_deg:
                k = int(round(edge * 2**frac_bits))
                out.update((k - 1, k, k + 1))
    return sorted(out)


def golden_cases(lim: Limits, cal: Calibration, n_random: int = 1000) -> list[Case]:
    """Random points, every MAW corner, per-axis edges (others at 0) and calibration domain edges."""
    cases: list[Case] = []
    for fn, pts in random_points(lim, n_random).items():
        cases += [Case(fn, p) for p in pts]
    for a in lim.alpha:
        for b in lim.beta:
            for g in lim.gamma:
                cases.append(Case("parr_ik", (a, b, g)))
    for i, axis in enumerate((lim.alpha, lim.beta, lim.gamma)):
        for v in _edges(*axis):
            args = [0, 0, 0]
            args[i] = v
            cases.append(Case("parr_ik", tuple(args)))
    cases += [Case("parr_ik", (INT32_MIN, INT32_MIN, INT32_MIN)), Case("parr_ik", (INT32_MAX, INT32_MAX, INT32_MAX))]
    for fn, name, span in (("parr_ik_dopl", "alpha", lim.alpha), ("parr_ik_inev", "beta", lim.beta)):
        for v in _edges(*span) + domain_edges(cal, name, lim.angle_frac_bits):
            cases.append(Case(fn, (v,)))
    return cases


def render_header(cases: list[Case]) -> str:
    """golden_vectors.h for golden_runner.c."""
    rows = ",\n".join(f"    {{{r[0]}, {', '.join(_c_int(x) for x in r[1:])}}}" for r in (c.row for c in cases))
    return ("/* Generated by parr_codegen.target.vectors for one test run; not a source file. */\n"
            "#include <stdint.h>\n"
            f"#define PARR_GOLDEN_N {len(cases)}\n"
            f"static const int32_t parr_golden[{len(cases)}][4] = {{\n{rows}\n}};\n")


def _c_int(v: int) -> str:
    return "INT32_MIN" if v == INT32_MIN else str(v)
