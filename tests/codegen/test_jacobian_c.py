"""parr_jacobian compiled for the host (gcc and clang, the warning flags of every host build): bit for bit the
model's result, within PARR_ERROR_BOUND_JACOBIAN of the 40-digit reference, parr_ik's statuses, jac untouched
when refused; the same on the asymmetric robot variants."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import build_host, header_macro
from jacobian_helpers import generate_variant, PRIOR, build_jacobian_host, mp_reference, random_poses, worst_error_mm_per_deg
from robot_variants import ROBOTS
from tools import require_tools

from parr_codegen import api
from parr_codegen.api import Status
from parr_codegen.codegen.generate import design, generate
from parr_codegen.fixedpoint.model import run_jacobian
from parr_codegen.kinematics.jacobian import jacobian

INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
ENTRY = api.RATES[0]
N_POSES = 100_000         # against the model and the float64 evaluator (whose own error mpmath checks)
N_MP = 1_500              # against mp_jacobian itself (~6 ms a pose)
FLOAT64_SLACK = 1e-9      # mm/deg: what the float64 evaluator may be off by (checked against mpmath below)


@pytest.fixture(scope="module", params=["gcc", "clang"])
def jac_host(request, generated_dir, tmp_path_factory):
    cc = require_tools(request.param)[request.param]
    return build_jacobian_host(cc, generated_dir, tmp_path_factory.mktemp(f"jac_{request.param}"))


@pytest.fixture(scope="module")
def jac_run(jac_host, lowered):
    args = random_poses(lowered, N_POSES, 7)
    corners = np.array([[lowered.limits_q[ax][e] for ax in ENTRY.angles] for e in (0, 1)]).T
    args = [np.concatenate([a, c, [0]]) for a, c in zip(args, corners)]
    return args, *jac_host.call(args)


def test_bit_exact_with_model(jac_run, lowered):
    args, status, jac = jac_run
    m_status, m_jac = run_jacobian(lowered.jacobian, lowered, args, prior=np.full((len(args[0]), 2, 3), PRIOR))
    assert np.array_equal(status, m_status)
    bad = np.flatnonzero(np.any(jac != m_jac, axis=(1, 2)))
    assert bad.size == 0, f"C and model disagree at {bad.size} poses, first {[int(a[bad[0]]) for a in args]}"


def test_statuses_are_parr_iks_and_refusal_leaves_jac_untouched(jac_run, host):
    args, status, jac = jac_run
    ik_status, _ = host.call("parr_ik", args)
    assert np.array_equal(status, ik_status)
    assert {int(s) for s in np.unique(status)} <= {Status.OK, Status.OUT_OF_REACH}
    refused = status != Status.OK
    assert refused.any() and np.all(jac[refused] == PRIOR)
    assert np.all(jac[~refused] != PRIOR)


def test_out_of_range_for_any_int32_leaves_jac_untouched(jac_host, lowered):
    rng = np.random.default_rng(11)
    n = 20_000
    args = [rng.integers(INT32_MIN, INT32_MAX, n, endpoint=True) for _ in ENTRY.angles]
    edges = []
    for k, ax in enumerate(ENTRY.angles):   # just outside each limit, the other angles inside
        lo, hi = lowered.limits_q[ax]
        for v in (lo - 1, hi + 1, INT32_MIN, INT32_MAX):
            edges.append([v if j == k else 0 for j in range(3)])
    args = [np.concatenate([a, np.array(edges)[:, k]]) for k, a in enumerate(args)]
    inside = np.ones(len(args[0]), dtype=bool)
    for ax, a in zip(ENTRY.angles, args):
        inside &= (a >= lowered.limits_q[ax][0]) & (a <= lowered.limits_q[ax][1])
    status, jac = jac_host.call(args)
    assert np.all(status[~inside] == Status.OUT_OF_RANGE) and (~inside).sum() >= len(edges)
    assert np.all(jac[~inside] == PRIOR)


def test_within_the_bound_of_the_references(jac_run, lowered, robot, generated_dir):
    args, status, jac = jac_run
    frac = header_macro(generated_dir, api.JACOBIAN_FRAC_MACRO)
    bound_mm = header_macro(generated_dir, ENTRY.bound_macro) * 1e-6   # nm/deg
    assert frac == lowered.jacobian.frac
    assert bound_mm <= 1e-5 * 2.0 ** (32 - frac)       # at most 1e-5 of the output's full-scale range
    ok = np.flatnonzero(status == Status.OK)
    deg = [a[ok] * 2.0**-lowered.angle_frac for a in args]
    ref = jacobian(robot, *deg)
    err = np.abs(jac[ok] * 2.0**-frac - ref).max()
    assert err <= bound_mm - FLOAT64_SLACK, f"{err * 1e6:.3f} nm/deg over the float64 evaluator"
    rows = ok[:: max(1, len(ok) // N_MP)][:N_MP]
    mp_ref = mp_reference(robot, lowered, args, rows)
    worst = np.abs(jac[rows] * 2.0**-frac - mp_ref).max()
    assert worst <= bound_mm, f"{worst * 1e6:.3f} nm/deg over mp_jacobian"
    float_err = np.abs(ref[np.searchsorted(ok, rows)] - mp_ref).max()   # the float64 evaluator's own error
    assert float_err <= FLOAT64_SLACK, float_err


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def variant(request, tmp_path_factory):
    d = tmp_path_factory.mktemp(f"jac_{request.param}")
    robot, low = generate_variant(request.param, d)
    return robot, low, build_jacobian_host("gcc", d, d), build_host(d, d)


def test_other_robots(variant):
    robot, low, jhost, host = variant
    args = random_poses(low, 20_000, 3)
    status, jac = jhost.call(args)
    m_status, m_jac = run_jacobian(low.jacobian, low, args, prior=np.full((len(args[0]), 2, 3), PRIOR))
    assert np.array_equal(status, m_status) and np.array_equal(jac, m_jac)
    assert np.array_equal(status, host.call("parr_ik", args)[0])
    assert low.jacobian.bound <= 1e-5 * low.jacobian.full_scale
    ok = np.flatnonzero(status == Status.OK)
    worst = worst_error_mm_per_deg(robot, low, args, jac, ok[:300])
    assert worst <= low.jacobian.bound


@pytest.mark.parametrize("numeric, tolerance", [("float64", 2.0**-28), ("float32", 1e-4)])
def test_float_backends_print_it_too(robot, cal, tmp_path, numeric, tolerance):
    """The float baselines: the same statuses as their own parr_ik, and values near the reference (float64
    within an LSB of the format; float32 as float32 allows)."""
    low = design(robot, cal)
    for name, body in generate(robot, cal, numeric, lowered=low).items():
        (tmp_path / name).write_text(body)
    jhost, host = build_jacobian_host("gcc", tmp_path, tmp_path), build_host(tmp_path, tmp_path, libs=["-lm"])
    args = random_poses(low, 5_000, 17)
    status, jac = jhost.call(args)
    assert np.array_equal(status, host.call("parr_ik", args)[0])
    ok = np.flatnonzero(status == Status.OK)
    ref = jacobian(robot, *(a[ok] * 2.0**-low.angle_frac for a in args))
    assert np.abs(jac[ok] * 2.0**-low.jacobian.frac - ref).max() <= tolerance
    assert np.all(jac[status != Status.OK] == PRIOR)
