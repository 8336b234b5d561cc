"""parr_joint_torques compiled for the host (gcc and clang, the warning flags of every host build; UBSan and ASan):
bit for bit the model's result, within PARR_ERROR_BOUND_JOINT_TORQUES_UNM of J^T force + e_gamma servo_torque from
the 40-digit reference, the virtual-work identity with parr_ik_rates, parr_ik's statuses, torque untouched when
refused, for any int32 argument; the same on the asymmetric robot variants and in the float baselines."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import build_host, header_macro
from jacobian_helpers import (PRIOR, any_int32_calls, build_rates_host, build_torques_host, generate_variant,
                              mp_torques, random_efforts)
from robot_variants import ROBOTS
from tools import require_tools

from parr_codegen import api
from parr_codegen.api import Status
from parr_codegen.codegen.generate import design, generate
from parr_codegen.fixedpoint.model import run_rates
from parr_codegen.kinematics.jacobian import jacobian
from parr_codegen.kinematics.statics import joint_torques, to_si

INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
ENTRY = api.RATES[2]
N_CALLS = 100_000
N_MP = 1_000
FLOAT64_SLACK = 1e-9      # N m: what the float64 evaluator may be off by (checked against mpmath below)
SANITIZE = ("-fsanitize=undefined,address", "-fno-sanitize-recover=all", "-g")


def design_of(low):
    return low.rate_design(ENTRY.name)


def float64_torques(robot, low, args, rows):
    """kinematics.statics.joint_torques with the float64 Jacobian at the calls' quantised arguments, N m."""
    rd = design_of(low)
    deg = [a[rows] * 2.0**-low.angle_frac for a in args[:3]]
    forces = np.stack([a[rows] * 2.0**-rd.args[0].frac for a in args[3:5]], axis=-1)
    return joint_torques(to_si(jacobian(robot, *deg)), forces, args[5][rows] * 2.0**-rd.args[2].frac)


@pytest.fixture(scope="module", params=["gcc", "clang"])
def torques_host(request, generated_dir, tmp_path_factory):
    cc = require_tools(request.param)[request.param]
    return build_torques_host(cc, generated_dir, tmp_path_factory.mktemp(f"torques_{request.param}"))


@pytest.fixture(scope="module")
def torques_run(torques_host, lowered):
    args = random_efforts(lowered, N_CALLS, 7)
    return args, *torques_host.call(args)


def test_bit_exact_with_model(torques_run, lowered):
    args, status, out = torques_run
    m_status, m_out = run_rates(design_of(lowered), lowered, args, prior=np.full((len(args[0]), 3), PRIOR))
    assert np.array_equal(status, m_status)
    bad = np.flatnonzero(np.any(out != m_out, axis=1))
    assert bad.size == 0, f"C and model disagree at {bad.size} calls, first {[int(a[bad[0]]) for a in args]}"


def test_statuses_are_parr_iks_and_refusal_leaves_torque_untouched(torques_run, host):
    args, status, out = torques_run
    ik_status, _ = host.call("parr_ik", args[:3])
    assert np.array_equal(status, ik_status)   # poses of the MAW, efforts within their limits: parr_ik's statuses
    refused = status != Status.OK
    assert refused.any() and np.all(out[refused] == PRIOR) and np.all(out[~refused] != PRIOR)


def test_out_of_range_for_any_int32_leaves_torque_untouched(torques_host, lowered):
    args, inside = any_int32_calls(lowered, design_of(lowered), 20_000, 11)
    status, out = torques_host.call(args)
    assert np.all(status[~inside] == Status.OUT_OF_RANGE)
    assert np.all(out[~inside] == PRIOR)


def test_within_the_bound_of_the_references(torques_run, lowered, robot, generated_dir):
    args, status, out = torques_run
    rd = design_of(lowered)
    frac = header_macro(generated_dir, api.TORQUE_FRAC_MACRO)
    bound = header_macro(generated_dir, ENTRY.bound_macro) * 1e-6   # uN m -> N m
    assert frac == rd.frac and header_macro(generated_dir, api.FORCE_FRAC_MACRO) == rd.args[0].frac
    assert bound <= 1e-5 * 2.0 ** (32 - frac)          # at most 1e-5 of the output's full-scale range
    ok = np.flatnonzero(status == Status.OK)
    ref = float64_torques(robot, lowered, args, ok)
    err = np.abs(out[ok] * 2.0**-frac - ref).max()
    assert err <= bound - FLOAT64_SLACK, f"{err * 1e6:.3f} uN m over the float64 evaluator"
    rows = ok[:: max(1, len(ok) // N_MP)][:N_MP]
    mp_ref = mp_torques(robot, lowered, args, rows)
    worst = np.abs(out[rows] * 2.0**-frac - mp_ref).max()
    assert worst <= bound, f"{worst * 1e6:.3f} uN m over J^T force from mp_jacobian"
    float_err = np.abs(ref[np.searchsorted(ok, rows)] - mp_ref).max()
    assert float_err <= FLOAT64_SLACK, float_err


def test_virtual_work_holds_with_parr_ik_rates(lowered, generated_dir, tmp_path, robot):
    """force . l' + servo_torque gamma' = torque . omega (W), both sides from the generated C at the same poses:
    parr_ik_rates' leg speeds (mm/s) and parr_joint_torques' torques (N m), within what their bounds allow."""
    rd, sd = design_of(lowered), lowered.rate_design("parr_ik_rates")
    efforts = random_efforts(lowered, 5_000, 31, 0.5)
    rng = np.random.default_rng(32)
    w = [rng.integers(-sd.args[0].limit_q // 4, sd.args[0].limit_q // 4 + 1, len(efforts[0])) for _ in range(3)]
    t_status, torque = build_torques_host("gcc", generated_dir, tmp_path).call(efforts)
    r_status, lr = build_rates_host("gcc", generated_dir, tmp_path).call(efforts[:3] + w)
    ok = (t_status == Status.OK) & ((r_status == Status.OK) | (r_status == Status.OVER_LIMIT))
    assert ok.sum() > 1000
    omega = np.stack([x[ok] * 2.0**-sd.args[0].frac for x in w], axis=-1) * np.pi / 180      # rad/s
    speed = lr[ok, 2:] * 2.0**-sd.frac * 1e-3                                                 # m/s
    force = np.stack([x[ok] * 2.0**-rd.args[0].frac for x in efforts[3:5]], axis=-1)           # N
    servo = efforts[5][ok] * 2.0**-rd.args[2].frac                                             # N m
    lhs = (force * speed).sum(axis=1) + servo * omega[:, 2]
    rhs = (torque[ok] * 2.0**-rd.frac * omega).sum(axis=1)
    # each side's error from the proven bounds: |f| e_speed + |omega| e_torque (both rounded to float64 here)
    allow = (np.abs(force).sum(axis=1) * sd.bound * 1e-3 + np.abs(omega).sum(axis=1) * rd.bound) * (1 + 1e-9) + 1e-12
    assert np.all(np.abs(lhs - rhs) <= allow), float(np.max(np.abs(lhs - rhs) - allow))


def test_no_undefined_behaviour_under_the_sanitizers(generated_dir, lowered, tmp_path):
    cc = require_tools("gcc")["gcc"]
    san = build_torques_host(cc, generated_dir, tmp_path, SANITIZE)
    rng = np.random.default_rng(5)
    n = 5_000
    args = [np.concatenate(p) for p in zip(random_efforts(lowered, n, 9),
                                            [rng.integers(INT32_MIN, INT32_MAX, n, endpoint=True) for _ in range(6)])]
    status, out = san.call(args)
    m_status, m_out = run_rates(design_of(lowered), lowered, args, prior=np.full((len(args[0]), 3), PRIOR))
    assert np.array_equal(status, m_status) and np.array_equal(out, m_out)


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def variant(request, tmp_path_factory):
    d = tmp_path_factory.mktemp(f"torques_{request.param}")
    robot, low = generate_variant(request.param, d)
    return robot, low, build_torques_host("gcc", d, d), build_host(d, d)


def test_other_robots(variant):
    robot, low, thost, host = variant
    rd = design_of(low)
    args = random_efforts(low, 20_000, 3)
    status, out = thost.call(args)
    m_status, m_out = run_rates(rd, low, args, prior=np.full((len(args[0]), 3), PRIOR))
    assert np.array_equal(status, m_status) and np.array_equal(out, m_out)
    assert np.array_equal(status, host.call("parr_ik", args[:3])[0])
    assert rd.bound <= 1e-5 * rd.full_scale
    ok = np.flatnonzero(status == Status.OK)[:300]
    assert np.abs(out[ok] * 2.0**-rd.frac - mp_torques(robot, low, args, ok)).max() <= rd.bound


@pytest.mark.parametrize("numeric, tolerance", [("float64", 2.0**-20), ("float32", 2e-3)])
def test_float_backends_print_it_too(robot, cal, tmp_path, numeric, tolerance):
    """The float baselines: parr_ik's statuses, and values near the reference (float64 within an LSB of the torque
    format; float32 as float32 allows)."""
    low = design(robot, cal)
    for name, body in generate(robot, cal, numeric, lowered=low).items():
        (tmp_path / name).write_text(body)
    thost, host = build_torques_host("gcc", tmp_path, tmp_path), build_host(tmp_path, tmp_path, libs=["-lm"])
    args = random_efforts(low, 5_000, 17)
    status, out = thost.call(args)
    assert np.array_equal(status, host.call("parr_ik", args[:3])[0])
    ok = np.flatnonzero(status == Status.OK)
    ref = float64_torques(robot, low, args, ok)
    assert np.abs(out[ok] * 2.0**-design_of(low).frac - ref).max() <= tolerance
    assert np.all(out[status != Status.OK] == PRIOR)
