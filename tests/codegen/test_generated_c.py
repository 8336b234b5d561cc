"""Compile-and-run tests of the generated C (host gcc): golden vectors, bit-exactness, error bounds, statuses.

Three references: the bit-exact Python model of the same lowering (must match the C bit for bit), the float64
numpy reference (dense grids; its own error is checked against mpmath below, ~1e-13 mm), and mpmath at 40 digits.
"""

from __future__ import annotations

import itertools
import math
import re

import mpmath
import numpy as np
import pytest
from conftest import PRIOR, build_host, header_macro, paper_array

from parr_codegen import api
from parr_codegen.api import Family, Status
from parr_codegen.fixedpoint.model import run
from parr_codegen.inputs.calibration import AXIS_MOTIONS
from parr_codegen.kinematics.reference import function_lengths, ik_lengths, mp_function_lengths, mp_ik_lengths
from reach_helpers import assert_reach_exact

INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
SEED = 20201
IK = api.of_family(Family.IK)[0]                  # parr_ik: any pose, uncalibrated
SINGLE_AXIS = api.of_family(Family.SINGLE_AXIS)  # the calibrated one-angle functions
DOPL = api.single_axis_function("alpha")         # DO/PL, the motion of Table 8
PRIOR = (0x5A5A5A5A, -0x5A5A5A5A)                  # len before a call: outside the reach, so a write shows


def grid(lo_q: int, hi_q: int, step_deg: float, frac: int) -> np.ndarray:
    """Every step_deg over [lo, hi] (both ends included), in the angle format."""
    pts = np.arange(lo_q, hi_q + 1, int(step_deg * 2**frac))
    return np.unique(np.append(pts, hi_q))


def full_ik_vectors(lowered) -> list[np.ndarray]:
    lq = lowered.limits_q
    f = lowered.angle_frac
    axes = [grid(*lq[ax], 1.0, f) for ax in IK.angles]
    mesh = np.meshgrid(*axes, indexing="ij")
    pts = [m.ravel() for m in mesh]
    rng = np.random.default_rng(SEED)
    rand = [rng.integers(lq[ax][0], lq[ax][1] + 1, 10_000) for ax in IK.angles]
    corners = np.array(list(itertools.product(*[(lq[ax][0], 0, lq[ax][1]) for ax in IK.angles]))).T
    return [np.concatenate([p, r, c]) for p, r, c in zip(pts, rand, corners)]


def single_axis_vectors(lowered, fn: api.Function) -> np.ndarray:
    lo, hi = lowered.limits_q[fn.axis]
    rng = np.random.default_rng(SEED + 1)
    edges = []
    for p in lowered.function(fn.name).pieces:
        edges += [p.lo_q - 1, p.lo_q, p.lo_q + 1, p.hi_q - 1, p.hi_q, p.hi_q + 1]
    edges = [e for e in edges if lo <= e <= hi]
    return np.concatenate([grid(lo, hi, 0.05, lowered.angle_frac), rng.integers(lo, hi + 1, 10_000), edges])


def to_mm(q: np.ndarray, frac: int) -> np.ndarray:
    return q.astype(np.float64) * 2.0**-frac


# ---------------------------------------------------------------- parr_ik

@pytest.fixture(scope="module")
def ik_run(host, lowered, robot):
    args = full_ik_vectors(lowered)
    status, out = host.call(IK.name, args)
    return args, status, out


def test_parr_ik_bit_exact_with_model(ik_run, lowered):
    args, status, out = ik_run
    m_status, m_out = run(lowered.function(IK.name), lowered, args, prior=np.tile([0x5A5A5A5A, -0x5A5A5A5A], (len(args[0]), 1)))
    assert np.array_equal(status, m_status)
    mismatch = np.flatnonzero(np.any(out != m_out, axis=1))
    assert mismatch.size == 0, f"C and model disagree at {mismatch.size} points, first {[a[mismatch[0]] for a in args]}"


def test_parr_ik_error_within_proven_bound(ik_run, lowered, robot, generated_dir):
    args, status, out = ik_run
    f = lowered.angle_frac
    ref = ik_lengths(robot, *(a * 2.0**-f for a in args))
    prior = np.tile(PRIOR, (len(status), 1))
    assert_reach_exact(status, out, prior, ref, lowered, lowered.function(IK.name).bound, IK.name)
    ok = status == Status.OK
    err_nm = np.abs(to_mm(out[ok], lowered.length_frac) - ref[ok]).max() * 1e6
    bound = header_macro(generated_dir, IK.bound_macro)
    assert bound <= header_macro(generated_dir, api.BOUND_MACRO) <= 1000
    assert err_nm <= bound, f"measured {err_nm:.2f} nm > proven {bound} nm"
    print(f"{IK.name}: {len(args[0])} points, max |C - ref| = {err_nm:.2f} nm, bound {bound} nm")


def test_parr_ik_against_mpmath(host, lowered, robot):
    """The 40-digit reference on random poses and corners; also validates the float64 reference used above."""
    lq = lowered.limits_q
    rng = np.random.default_rng(SEED + 7)
    args = [np.concatenate([rng.integers(lq[ax][0], lq[ax][1] + 1, 150), lq[ax]]) for ax in IK.angles]
    status, out = host.call(IK.name, args)
    f = lowered.angle_frac
    worst = 0.0
    for i in range(len(args[0])):
        exact = mp_ik_lengths(robot, *(mpmath.mpf(int(a[i])) / 2**f for a in args))
        ref64 = ik_lengths(robot, *(a[i] * 2.0**-f for a in args))
        for leg in range(2):
            assert abs(float(exact[leg]) - ref64[leg]) < 1e-10
            if status[i] == Status.OK:
                worst = max(worst, abs(float(mpmath.mpf(int(out[i, leg])) / 2**lowered.length_frac - exact[leg])))
    assert worst * 1e6 <= lowered.function(IK.name).bound * 1e6


def test_parr_ik_reach_on_200k_random_poses(host, lowered, robot):
    """PARR_OUT_OF_REACH exactly where the exact lengths leave actuator.leg_length_mm (up to the bound), len
    untouched there; the float64 reference decides (its error, ~1e-13 mm, is checked against mpmath above), and
    every pose it puts within 10 bounds of the window's edge is decided again by mpmath at 40 digits."""
    lq, f = lowered.limits_q, lowered.angle_frac
    rng = np.random.default_rng(SEED + 11)
    args = [rng.integers(lq[ax][0], lq[ax][1] + 1, 200_000) for ax in IK.angles]
    prior = np.tile(PRIOR, (len(args[0]), 1))
    status, out = host.call(IK.name, args, PRIOR)
    ref = ik_lengths(robot, *(a * 2.0**-f for a in args))
    bound = lowered.function(IK.name).bound
    inside, outside = assert_reach_exact(status, out, prior, ref, lowered, bound, IK.name)
    edge = np.flatnonzero(np.any(np.abs(ref[:, :, None] - np.array(lowered.reach_mm)) < 10 * bound, axis=(1, 2)))
    for i in edge:
        exact = mp_ik_lengths(robot, *(mpmath.mpf(int(a[i])) / 2**f for a in args))
        row = np.array([[float(x) for x in exact]])
        assert_reach_exact(status[i:i + 1], out[i:i + 1], prior[i:i + 1], row, lowered, bound, f"{IK.name} at row {i}",
                           expect_both=False)
    print(f"{IK.name}: 200000 random MAW poses, {inside} surely inside the reach, {outside} surely beyond it "
          f"({outside / 2000:.1f}%), {edge.size} near its edge checked with mpmath")


# ---------------------------------------------------------------- single-axis functions

@pytest.mark.parametrize("fn", SINGLE_AXIS, ids=lambda f: f.name)
def test_single_axis_golden(host, lowered, robot, cal, generated_dir, fn):
    x = single_axis_vectors(lowered, fn)
    status, out = host.call(fn.name, [x])
    m_status, m_out = run(lowered.function(fn.name), lowered, [x])
    assert np.array_equal(status, m_status) and np.array_equal(out, m_out), "C and model disagree"
    theta = x * 2.0**-lowered.angle_frac
    ref = function_lengths(fn, robot, cal, theta)
    err_nm = np.abs(to_mm(out, lowered.length_frac) - ref).max() * 1e6
    bound = header_macro(generated_dir, fn.bound_macro)
    assert err_nm <= bound, f"{fn.name}: measured {err_nm:.2f} nm > proven {bound} nm"
    # statuses follow the domains: OK inside, OUTSIDE_CALIBRATION in the MAW beyond them
    pos, neg = AXIS_MOTIONS[fn.axis]
    inside = np.where(theta >= 0, _inside(cal.get(pos, "l1"), theta), _inside(cal.get(neg, "l1"), theta))
    assert np.array_equal(status == Status.OK, inside)
    assert np.all((status == Status.OK) | (status == Status.OUTSIDE_CALIBRATION))
    print(f"{fn.name}: {len(x)} points, max |C - ref| = {err_nm:.2f} nm, bound {bound} nm")


def _inside(poly, theta):
    lo, hi = poly.domain_deg
    return (theta >= lo) & (theta <= hi)


@pytest.mark.parametrize("fn", SINGLE_AXIS, ids=lambda f: f.name)
def test_single_axis_against_mpmath(host, lowered, robot, cal, fn):
    rng = np.random.default_rng(SEED + 3)
    lo, hi = lowered.limits_q[fn.axis]
    x = np.concatenate([rng.integers(lo, hi + 1, 120), [lo, hi, 0, -1, 1]])
    _, out = host.call(fn.name, [x])
    bound = lowered.function(fn.name).bound
    for i, xi in enumerate(x):
        exact = mp_function_lengths(fn, robot, cal, mpmath.mpf(int(xi)) / 2**lowered.angle_frac)
        for leg in range(2):
            assert abs(float(mpmath.mpf(int(out[i, leg])) / 2**lowered.length_frac - exact[leg])) <= bound


def test_hold_outside_domain_is_the_edge_correction(host, lowered, robot, cal):
    """Past DO's domain the correction is dl(edge), not an extrapolation (eq. 13 at 30 deg would be +699 mm)."""
    lo, hi = cal.get("DO", "l1").domain_deg
    x = np.array([lowered.limits_q[DOPL.axis][1]])
    status, out = host.call(DOPL.name, [x])
    geo = ik_lengths(robot, x * 2.0**-lowered.angle_frac)[0]
    dl = to_mm(out[0], lowered.length_frac) - geo
    assert status[0] == Status.OUTSIDE_CALIBRATION
    assert np.allclose(dl, cal.get("DO", "l1")(hi), atol=1e-5)
    assert abs(cal.get("DO", "l1")(30.0)) > 600   # what extrapolation would have commanded


# ---------------------------------------------------------------- Table 8

def test_table8_strokes(host, lowered, generated_dir):
    rows = paper_array("table8_do_validation.csv")
    alpha = np.round(rows[:, 1] * 2**lowered.angle_frac).astype(np.int64)
    l0 = header_macro(generated_dir, "PARR_L0")
    zero = np.zeros_like(alpha)
    _, no = host.call(IK.name, [alpha, zero, zero])
    _, yes = host.call(DOPL.name, [alpha])
    for col, got in ((2, no), (3, yes)):
        stroke = to_mm(got - l0, lowered.length_frac)
        assert np.abs(stroke[:, 0] - rows[:, col]).max() <= 0.0015
        assert np.array_equal(got[:, 0], got[:, 1])   # l1 == l2 in DO


# ---------------------------------------------------------------- bad input

def _edges(lo: int, hi: int) -> list[int]:
    return [INT32_MIN, INT32_MIN + 1, lo - 1, hi + 1, INT32_MAX - 1, INT32_MAX]


def test_out_of_range_returns_status_and_leaves_len(host, lowered):
    lq = lowered.limits_q
    prior = (123456789, -987654321)
    for fn in api.FUNCTIONS:
        for i, ax in enumerate(fn.angles):
            bad = np.array(_edges(*lq[ax]))
            args = [np.zeros_like(bad) for _ in fn.angles]
            args[i] = bad
            status, out = host.call(fn.name, args, prior)
            assert np.all(status == Status.OUT_OF_RANGE) and np.all(out == prior), (fn.name, ax)
            limits = np.array(lq[ax])
            args = [np.zeros_like(limits) for _ in fn.angles]
            args[i] = limits
            status, _ = host.call(fn.name, args, prior)
            assert np.all(status != Status.OUT_OF_RANGE), (fn.name, ax)   # the MAW limits themselves are accepted


#: UBSan and ASan in the runner: built to stop at the first report (-fno-sanitize-recover=all) and told to at run time
SANITIZE = ["-fsanitize=undefined,address", "-fno-sanitize-recover=all", "-g"]
SANITIZER_ENV = {"UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1", "ASAN_OPTIONS": "halt_on_error=1"}


def sanitizer_vectors(lowered) -> dict[str, list[np.ndarray]]:
    """Per function: the MAW at random, its limits and the int32 edges beyond (and, single-axis, the golden grid and
    random int32)."""
    lq = lowered.limits_q
    rng = np.random.default_rng(SEED + 5)
    vectors = {IK.name: [np.concatenate([rng.integers(lq[ax][0], lq[ax][1] + 1, 5000), lq[ax], _edges(*lq[ax])])
                         for ax in IK.angles]}
    for fn in SINGLE_AXIS:
        vectors[fn.name] = [np.concatenate([single_axis_vectors(lowered, fn), _edges(*lq[fn.axis]),
                                            rng.integers(INT32_MIN, INT32_MAX, 2000, endpoint=True)])]
    return vectors


def check_sanitized(san, lowered, vectors: dict[str, list[np.ndarray]]) -> None:
    """Each batch runs to its end with no sanitizer report, one result per call, bit for bit the model's."""
    for name, args in vectors.items():
        proc = san.run(name, args, env=SANITIZER_ENV)
        report = proc.stderr.decode(errors="replace")
        assert proc.returncode == 0 and "runtime error:" not in report and "Sanitizer" not in report, \
            f"{name}: exit {proc.returncode}\n{report[:4000]}"
        n = len(args[0])
        status, out = san.results(proc, n)
        m_status, m_out = run(lowered.function(name), lowered, args, prior=np.tile(PRIOR, (n, 1)))
        assert np.array_equal(status, m_status) and np.array_equal(out, m_out), f"{name}: C and model disagree"
        assert np.any(status == Status.OK) and np.any(status == Status.OUT_OF_RANGE), f"{name}: no paths exercised"


def test_sanitized_build_has_no_undefined_behaviour(generated_dir, lowered, tmp_path):
    """-fsanitize=undefined,address, recovery off: the golden vectors and junk run clean and as the model says."""
    check_sanitized(build_host(generated_dir, tmp_path, SANITIZE), lowered, sanitizer_vectors(lowered))


def test_the_sanitized_check_catches_injected_undefined_behaviour(generated_dir, lowered, tmp_path):
    """A signed overflow added to parr_ik_dopl, in a copy of the generated C: the same check must fail on it."""
    src = tmp_path / "src"
    src.mkdir()
    for f in generated_dir.iterdir():
        (src / f.name).write_text(f.read_text())
    c = src / "parr_kinematics.c"
    text, count = re.subn(r"(parr_ik_dopl\(int32_t alpha, int32_t len\[2\]\)\n\{\n)",
                          r"\1    len[0] = alpha * INT32_C(65536);\n", c.read_text(), count=1)
    assert count == 1, "parr_ik_dopl's definition not found"
    c.write_text(text)
    san = build_host(src, tmp_path, SANITIZE)
    with pytest.raises(AssertionError, match=r"parr_ik_dopl: exit [1-9].*\n.*runtime error: signed integer overflow"):
        check_sanitized(san, lowered, {DOPL.name: sanitizer_vectors(lowered)[DOPL.name]})


# ---------------------------------------------------------------- the text of the generated files

def _code_only(text: str) -> str:
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    text = re.sub(r"//[^\n]*", " ", text)
    return re.sub(r'"(?:\\.|[^"\\])*"', '""', text)


def test_generated_files_are_integer_only(generated_dir):
    for name in ("parr_kinematics.h", "parr_kinematics.c"):
        text = (generated_dir / name).read_text()
        code = _code_only(text)
        for word in ("float", "double", "math.h"):
            assert not re.search(rf"\b{re.escape(word)}\b", text), f"{name} mentions {word}"
        assert "/" not in code, f"{name} has a '/' operator in code"


def test_bound_macro_matches_design(generated_dir, lowered):
    assert header_macro(generated_dir, api.BOUND_MACRO) == lowered.bound_nm <= 1000
    for fn in lowered.functions:
        assert header_macro(generated_dir, fn.api.bound_macro) == math.ceil(fn.bound * 1e6)
    assert header_macro(generated_dir, "PARR_ANGLE_FRAC_BITS") >= 16
    assert header_macro(generated_dir, "PARR_LENGTH_FRAC_BITS") >= 16
