"""Golden input vectors for the generated API: fixed-seed random points of the MAW, corners, edges, junk.

The same list feeds the host build and the emulated Cortex-M3, so their outputs can be compared line by line.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from parr_codegen import api
from parr_codegen.inputs.calibration import AXIS_MOTIONS, Calibration

INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
#: the golden runner's numbers of the stateful calls (golden_runner.c: PARR_GOLDEN_TRACK, +1)
TRACK_IDS = {"parr_ik_track": 100, "parr_track_init": 101}
#: the isokinetic exercise: +-14 deg at 10 deg/s, here at a 100 Hz control tick
CYCLE_AMPLITUDE_DEG, CYCLE_SPEED_DEG_S, TICK_HZ = 14.0, 10.0, 100.0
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

    def of(self, axis: str) -> tuple[int, int]:
        """The limits of one axis (alpha, beta, gamma)."""
        return getattr(self, axis)


@dataclass(frozen=True)
class Case:
    function: str
    args: tuple[int, ...]

    @property
    def row(self) -> tuple[int, ...]:
        """{function number, angles padded to api.MAX_ANGLES}: a record of the runners' dispatch."""
        fid = TRACK_IDS[self.function] if self.function in TRACK_IDS else api.function_id(self.function)
        return (fid, *self.args, *(0,) * (api.MAX_ANGLES - len(self.args)))


def random_points(lim: Limits, n: int, seed: int = SEED) -> dict[str, list[tuple[int, ...]]]:
    """n uniform integer points of the MAW per function (the bench's and the golden run's random part)."""
    rng = np.random.default_rng(seed)
    points = {}
    for fn in api.FUNCTIONS:
        draws = [rng.integers(lim.of(ax)[0], lim.of(ax)[1], endpoint=True, size=n) for ax in fn.angles]
        points[fn.name] = [tuple(int(x) for x in p) for p in zip(*draws)]
    return points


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
    """Random points, then per function: every corner of its MAW box, each angle's edges with the others at 0
    (and, for a calibrated function, the calibration domain edges), every angle at the int32 extremes at once."""
    cases: list[Case] = []
    for fn, pts in random_points(lim, n_random).items():
        cases += [Case(fn, p) for p in pts]
    for fn in api.FUNCTIONS:
        cases += _edge_cases(fn, lim, cal)
    return cases


def _edge_cases(fn: api.Function, lim: Limits, cal: Calibration) -> list[Case]:
    spans = [lim.of(ax) for ax in fn.angles]
    n = len(spans)
    cases = [Case(fn.name, corner) for corner in itertools.product(*spans)] if n > 1 else []
    for i, axis in enumerate(fn.angles):
        values = _edges(*spans[i])
        if fn.calibrated and axis in AXIS_MOTIONS:
            values += domain_edges(cal, axis, lim.angle_frac_bits)
        for v in values:
            args = [0] * n
            args[i] = v
            cases.append(Case(fn.name, tuple(args)))
    if n > 1:
        cases += [Case(fn.name, (INT32_MIN,) * n), Case(fn.name, (INT32_MAX,) * n)]
    return cases


def render_header(cases: list[Case]) -> str:
    """golden_vectors.h for golden_runner.c: one {function number, angles} row per case."""
    rows = ",\n".join(f"    {{{r[0]}, {', '.join(_c_int(x) for x in r[1:])}}}" for r in (c.row for c in cases))
    return ("/* Generated by parr_codegen.target.vectors for one test run; not a source file. */\n"
            "#include <stdint.h>\n"
            f"#define PARR_GOLDEN_N {len(cases)}\n"
            f"static const int32_t parr_golden[{len(cases)}][{1 + api.MAX_ANGLES}] = {{\n{rows}\n}};\n")


def _c_int(v: int) -> str:
    return "INT32_MIN" if v == INT32_MIN else str(v)
