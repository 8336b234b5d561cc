"""parr_ik_rates compiled for the host (gcc and clang, the warning flags of every host build; UBSan and ASan):
bit for bit the model's result, rates within PARR_ERROR_BOUND_IK_RATES_NM_S of the 40-digit reference, lengths
parr_ik's, its statuses (PARR_OVER_LIMIT exactly where a speed passes the tested limit), outputs untouched when
refused, for any int32 argument; the same on the asymmetric robot variants and in the float baselines."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import build_host, header_macro
from jacobian_helpers import PRIOR, any_int32_calls, build_rates_host, generate_variant, mp_rates, random_rates
from robot_variants import ROBOTS
from tools import require_tools

from parr_codegen import api
from parr_codegen.api import Status
from parr_codegen.codegen.generate import design, generate
from parr_codegen.fixedpoint.model import run_rates
from parr_codegen.kinematics.jacobian import leg_speeds

INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
ENTRY = api.RATES[1]
N_CALLS = 100_000         # against the model and the float64 evaluator (whose own error mpmath checks)
N_MP = 1_000              # against mp_jacobian . w itself
FLOAT64_SLACK = 1e-9      # mm/s: what the float64 evaluator may be off by (checked against mpmath below)
SANITIZE = ("-fsanitize=undefined,address", "-fno-sanitize-recover=all", "-g")


def design_of(low):
    return low.rate_design(ENTRY.name)


@pytest.fixture(scope="module", params=["gcc", "clang"])
def rates_host(request, generated_dir, tmp_path_factory):
    cc = require_tools(request.param)[request.param]
    return build_rates_host(cc, generated_dir, tmp_path_factory.mktemp(f"rates_{request.param}"))


@pytest.fixture(scope="module")
def rates_run(rates_host, lowered):
    # half of the calls at up to a third of the rate limit (mostly PARR_OK), half up to the limit (often over)
    args = [np.concatenate(p) for p in zip(random_rates(lowered, N_CALLS // 2, 7, 1 / 3),
                                            random_rates(lowered, N_CALLS // 2, 8))]
    return args, *rates_host.call(args)


def test_bit_exact_with_model(rates_run, lowered):
    args, status, out = rates_run
    m_status, m_out = run_rates(design_of(lowered), lowered, args, prior=np.full((len(args[0]), 4), PRIOR))
    assert np.array_equal(status, m_status)
    bad = np.flatnonzero(np.any(out != m_out, axis=1))
    assert bad.size == 0, f"C and model disagree at {bad.size} calls, first {[int(a[bad[0]]) for a in args]}"


def test_lengths_and_statuses_are_parr_iks_and_the_speed_limit_is_tested(rates_run, host, lowered):
    args, status, out = rates_run
    ik_status, ik_len = host.call("parr_ik", args[:3])
    rd = design_of(lowered)
    written = (status == Status.OK) | (status == Status.OVER_LIMIT)
    assert np.array_equal(written, ik_status == Status.OK)
    assert np.array_equal(status[~written], ik_status[~written])
    assert np.array_equal(out[written, :2], ik_len[written])
    speed = np.abs(out[written, 2:]).max(axis=1)
    assert np.array_equal(status[written] == Status.OVER_LIMIT, speed > rd.limit.test_q)
    assert (status == Status.OVER_LIMIT).sum() > 1000 and (status == Status.OK).sum() > 1000
    assert np.all(out[~written] == PRIOR) and (~written).any()


def test_out_of_range_for_any_int32_leaves_both_outputs_untouched(rates_host, lowered):
    args, inside = any_int32_calls(lowered, design_of(lowered), 20_000, 11)
    status, out = rates_host.call(args)
    assert np.all(status[~inside] == Status.OUT_OF_RANGE)
    assert np.all(out[~inside] == PRIOR)


def test_within_the_bound_of_the_references(rates_run, lowered, robot, generated_dir):
    args, status, out = rates_run
    rd = design_of(lowered)
    frac = header_macro(generated_dir, api.SPEED_FRAC_MACRO)
    bound = header_macro(generated_dir, ENTRY.bound_macro) * 1e-6   # nm/s -> mm/s
    assert frac == rd.frac and header_macro(generated_dir, api.RATE_FRAC_MACRO) == rd.args[0].frac
    assert bound <= 1e-5 * 2.0 ** (32 - frac)          # at most 1e-5 of the output's full-scale range
    ok = np.flatnonzero((status == Status.OK) | (status == Status.OVER_LIMIT))
    poses = np.stack([a[ok] * 2.0**-lowered.angle_frac for a in args[:3]], axis=-1)
    w = np.stack([a[ok] * 2.0**-rd.args[0].frac for a in args[3:]], axis=-1)
    ref = leg_speeds(robot, poses, w)
    err = np.abs(out[ok, 2:] * 2.0**-frac - ref).max()
    assert err <= bound - FLOAT64_SLACK, f"{err * 1e6:.3f} nm/s over the float64 evaluator"
    rows = ok[:: max(1, len(ok) // N_MP)][:N_MP]
    mp_ref = mp_rates(robot, lowered, args, rows)
    worst = np.abs(out[rows, 2:] * 2.0**-frac - mp_ref).max()
    assert worst <= bound, f"{worst * 1e6:.3f} nm/s over mp_jacobian . w"
    float_err = np.abs(ref[np.searchsorted(ok, rows)] - mp_ref).max()   # the float64 evaluator's own error
    assert float_err <= FLOAT64_SLACK, float_err
    # PARR_OK proves every true speed within actuator.max_speed_mm_s
    ok_only = status[ok] == Status.OK
    assert np.abs(ref[ok_only]).max() <= robot.actuator.max_speed_mm_s


def test_no_undefined_behaviour_under_the_sanitizers(generated_dir, lowered, tmp_path):
    cc = require_tools("gcc")["gcc"]
    san = build_rates_host(cc, generated_dir, tmp_path, SANITIZE)
    rng = np.random.default_rng(5)
    n = 5_000
    args = [np.concatenate(p) for p in zip(random_rates(lowered, n, 9),
                                            [rng.integers(INT32_MIN, INT32_MAX, n, endpoint=True) for _ in range(6)])]
    status, out = san.call(args)   # the runner stops at the first report (check=True raises)
    m_status, m_out = run_rates(design_of(lowered), lowered, args, prior=np.full((len(args[0]), 4), PRIOR))
    assert np.array_equal(status, m_status) and np.array_equal(out, m_out)


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def variant(request, tmp_path_factory):
    d = tmp_path_factory.mktemp(f"rates_{request.param}")
    robot, low = generate_variant(request.param, d)
    return robot, low, build_rates_host("gcc", d, d), build_host(d, d)


def test_other_robots(variant):
    robot, low, rhost, host = variant
    rd = design_of(low)
    args = random_rates(low, 20_000, 3, 1 / 3)
    status, out = rhost.call(args)
    m_status, m_out = run_rates(rd, low, args, prior=np.full((len(args[0]), 4), PRIOR))
    assert np.array_equal(status, m_status) and np.array_equal(out, m_out)
    assert np.array_equal(status != Status.OUT_OF_REACH, host.call("parr_ik", args[:3])[0] == Status.OK)
    assert rd.bound <= 1e-5 * rd.full_scale
    ok = np.flatnonzero((status == Status.OK) | (status == Status.OVER_LIMIT))[:300]
    worst = np.abs(out[ok, 2:] * 2.0**-rd.frac - mp_rates(robot, low, args, ok)).max()
    assert worst <= rd.bound


@pytest.mark.parametrize("numeric, tolerance", [("float64", 2.0**-21), ("float32", 2e-3)])
def test_float_backends_print_it_too(robot, cal, tmp_path, numeric, tolerance):
    """The float baselines: the same statuses as the fixed build's wherever a speed is not at the limit's edge,
    and values near the reference (float64 within an LSB of the speed format; float32 as float32 allows)."""
    low = design(robot, cal)
    for name, body in generate(robot, cal, numeric, lowered=low).items():
        (tmp_path / name).write_text(body)
    rhost = build_rates_host("gcc", tmp_path, tmp_path)
    host = build_host(tmp_path, tmp_path, libs=["-lm"])
    rd = design_of(low)
    args = random_rates(low, 5_000, 17, 1 / 3)
    status, out = rhost.call(args)
    written = (status == Status.OK) | (status == Status.OVER_LIMIT)
    assert np.array_equal(written, host.call("parr_ik", args[:3])[0] == Status.OK)
    poses = np.stack([a[written] * 2.0**-low.angle_frac for a in args[:3]], axis=-1)
    w = np.stack([a[written] * 2.0**-rd.args[0].frac for a in args[3:]], axis=-1)
    assert np.abs(out[written, 2:] * 2.0**-rd.frac - leg_speeds(robot, poses, w)).max() <= tolerance
    assert np.all(out[~written] == PRIOR)
