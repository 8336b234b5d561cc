"""parr_ik_track: the C against its bit-exact model and against the exact actuator model, along long sequences.

Along every sequence the state the C keeps is compared with the model's after each call (bit for bit), and the
commands with ActuatorHysteresis.commands (float64, all calls) and an mpmath reference (a shorter sequence)
within PARR_ERROR_BOUND_IK_TRACK_NM: the bound is claimed along any sequence, so it is checked at every tick.
"""

from __future__ import annotations

import dataclasses

import mpmath
import numpy as np
import pytest
from conftest import header_macro
from track_helpers import PRIOR, actuator_calibration, build_track_host, pose_sequence, reach_reference

from parr_codegen.codegen.generate import generate
from parr_codegen.codegen.track import MAX_PLAYS, lower_track
from parr_codegen.errors import GenerationError, InputError
from parr_codegen.api import Status
from parr_codegen.fixedpoint.model import run, run_track, track_init
from parr_codegen.kinematics.reference import home_length, ik_lengths
from parr_codegen.kinematics.track_reference import (
    mp_servo_commands,
    mp_track_commands,
    servo_commands,
    track_commands,
)

PARR_OK, PARR_OUT_OF_RANGE, PARR_OUTSIDE_CALIBRATION = Status.OK, Status.OUT_OF_RANGE, Status.OUTSIDE_CALIBRATION
PARR_OUT_OF_REACH = Status.OUT_OF_REACH
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
N_CALLS = 20_000


class Setup:
    def __init__(self, robot, cal, lowered, folder, tmp):
        self.robot, self.cal = robot, cal
        self.track = lower_track(cal, lowered)
        self.low = dataclasses.replace(lowered, track=self.track)   # the bundled design with this calibration's track
        for name, text in generate(robot, cal, lowered=self.low).items():
            (folder / name).write_text(text)
        self.folder = folder
        self.host = build_track_host(folder, tmp, self.track.state_words)


@pytest.fixture(scope="module", params=["mild", "backlash", "take-up", "backlash+servo"])
def act(request, robot, cal, lowered, tmp_path_factory):
    return Setup(robot, actuator_calibration(cal, request.param), lowered,
                 tmp_path_factory.mktemp(f"gen_{request.param}"), tmp_path_factory.mktemp(f"host_{request.param}"))


def to_mm(q, frac=20):
    return np.asarray(q, dtype=np.float64) * 2.0**-frac


def with_junk(args: list[np.ndarray], seed: int) -> list[np.ndarray]:
    """Every 97th call out of the MAW (int32 extremes and just past a limit): it must change nothing."""
    rng = np.random.default_rng(seed)
    out = [a.copy() for a in args]
    for k in range(0, len(out[0]), 97):
        out[int(rng.integers(0, 3))][k] = int(rng.choice([INT32_MIN, INT32_MAX, 40 * 2**16, -40 * 2**16]))
    return out


@pytest.fixture(scope="module")
def long_run(act):
    args = with_junk(pose_sequence(act.low.limits_q, N_CALLS, seed=11), seed=12)
    status, out, states = act.host.run(args)
    return args, status, out, states


def test_bit_exact_with_model_along_a_long_sequence(act, long_run):
    args, status, out, states = long_run
    prior = np.tile(PRIOR, (N_CALLS, 1))
    m_status, m_out, _ = run_track(act.track, act.low, args, prior=prior)
    assert np.array_equal(status, m_status)
    bad = np.flatnonzero(np.any(out != m_out, axis=1))
    assert bad.size == 0, f"{bad.size} calls differ, first at {bad[0]}: C {out[bad[0]]} model {m_out[bad[0]]}"
    # the state, call by call: run the model in chunks and compare where the chunk ends
    z = track_init(act.track)
    for start in range(0, N_CALLS, 2500):
        sl = slice(start, start + 2500)
        _, _, z = run_track(act.track, act.low, [a[sl] for a in args], state=z)
        assert list(states[sl.stop - 1][: len(z)]) == z, f"state differs after call {sl.stop - 1}"
    assert np.any(status == PARR_OUT_OF_RANGE) and np.any(status == PARR_OK)


def test_out_of_range_leaves_len_and_state_untouched(act, long_run):
    args, status, out, states = long_run
    bad = np.flatnonzero(status == PARR_OUT_OF_RANGE)
    assert bad.size >= N_CALLS // 200   # most junk calls (a +-40 deg may fall inside a wide axis)
    assert np.all(out[bad] == PRIOR)
    bad = bad[bad > 0]
    assert np.array_equal(states[bad], states[bad - 1])


def test_within_bound_of_the_exact_model_at_every_tick(act, long_run):
    args, status, out, _ = long_run
    ref_all, refused = reach_reference(act.robot, act.cal, act.low, args, status, act.track.bound)
    assert np.array_equal(refused, status == PARR_OUT_OF_REACH)
    ok = (status != PARR_OUT_OF_RANGE) & ~refused
    deg = [a[ok] * 2.0**-16 for a in args]
    ref = ref_all[ok]
    err_nm = np.abs(to_mm(out[ok, :2]) - ref) * 1e6
    bound = header_macro(act.folder, "PARR_ERROR_BOUND_IK_TRACK_NM")
    assert bound == act.track.bound_nm
    assert err_nm.max() <= bound, f"max |C - exact| = {err_nm.max():.2f} nm > {bound} nm at call {err_nm.argmax()}"
    # the sequence exercises the hysteresis: the commands differ from the plain strokes by the slack
    l0 = float(home_length(act.robot)[0])
    plain = ik_lengths(act.robot, *deg) - l0
    assert np.abs(ref - l0 - plain).max() > 0.05
    print(f"parr_ik_track ({act.cal.source_name}): {ok.sum()} calls, max |C - exact| = {err_nm.max():.2f} nm, "
          f"bound {bound} nm")


def test_servo_within_its_bound_of_the_exact_model(act, long_run):
    """*servo along the same sequence: the exact servo model's command within PARR_ERROR_BOUND_IK_TRACK_SERVO_UDEG
    (written calls only; the exact model sees the gammas of those calls, in order), or gamma itself without a
    servo model."""
    args, status, out, _ = long_run
    written = (status == PARR_OK) | (status == PARR_OUTSIDE_CALIBRATION)
    gamma_q = args[2][written]
    bound = header_macro(act.folder, "PARR_ERROR_BOUND_IK_TRACK_SERVO_UDEG")
    if act.cal.servo is None:
        assert bound == 0 and np.array_equal(out[written, 2], gamma_q)
        return
    assert bound == act.track.servo_bound_udeg > 0
    ref = servo_commands(act.cal, gamma_q * 2.0**-16)
    err_udeg = np.abs(out[written, 2] * 2.0**-16 - ref) * 1e6
    assert err_udeg.max() <= bound, f"max |servo - exact| = {err_udeg.max():.2f} udeg > {bound} udeg"
    # the sequence exercises the servo's lost motion: its commands differ from gamma by more than the slack
    assert np.abs(ref - gamma_q * 2.0**-16).max() > 0.1
    print(f"parr_ik_track servo ({act.cal.source_name}): max |C - exact| = {err_udeg.max():.2f} udeg, "
          f"bound {bound} udeg")


def test_reach_on_200k_random_poses(act):
    """PARR_OUT_OF_REACH exactly where the exact command leaves actuator.leg_length_mm (up to the bound), along
    200 000 random MAW poses on one state; a refused call leaves len and the state as they were."""
    rng = np.random.default_rng(61)
    lq = act.low.limits_q
    args = [rng.integers(lq[ax][0], lq[ax][1] + 1, 200_000) for ax in ("alpha", "beta", "gamma")]
    status, out, states = act.host.run(args)
    _, refused = reach_reference(act.robot, act.cal, act.low, args, status, act.track.bound)
    assert np.array_equal(refused, status == PARR_OUT_OF_REACH)
    assert 0.1 < refused.mean() < 0.5   # about a fifth of the MAW box is beyond the reach
    assert np.all(out[refused] == PRIOR)
    k = np.flatnonzero(refused)
    k = k[k > 0]
    assert np.array_equal(states[k], states[k - 1])   # the state as the call before left it
    written = ~refused
    assert np.all((out[written, :2] >= act.low.reach_q[0]) & (out[written, :2] <= act.low.reach_q[1]))
    print(f"parr_ik_track ({act.cal.source_name}): {refused.sum()} of 200000 random MAW poses refused")


def test_inside_the_stroke_range_the_reference_is_commands(act):
    """Where no stroke leaves the identified range, the reference is ActuatorHysteresis.commands itself."""
    args = pose_sequence(act.low.limits_q, 5000, seed=13, span=0.12)
    status, out, _ = act.host.run(args)
    assert np.all(status == PARR_OK)
    l0 = float(home_length(act.robot)[0])
    y = ik_lengths(act.robot, *[a * 2.0**-16 for a in args]) - l0
    for i, a in enumerate(act.cal.actuators):
        exact = a.commands(y[:, i])
        assert np.abs(to_mm(out[:, i]) - l0 - exact).max() * 1e6 <= act.track.bound_nm
        assert np.abs(exact - y[:, i]).max() > 0.02      # the model is not the identity along this path


def test_statuses_follow_the_identified_stroke_range(act, long_run):
    args, status, out, _ = long_run
    assert np.any(status == PARR_OUTSIDE_CALIBRATION) and np.any(status == PARR_OK)
    ok = (status != PARR_OUT_OF_RANGE) & (status != PARR_OUT_OF_REACH)
    _, lengths = run(act.low.geometry, act.low, [a[ok] for a in args])   # the lengths parr_ik_track starts from
    y = lengths - act.low.l0_q
    outside = np.zeros(ok.sum(), dtype=bool)
    for i, leg in enumerate(act.track.legs):
        outside |= (y[:, i] < leg.y_lo_q) | (y[:, i] > leg.y_hi_q)
    if act.track.servo is not None:      # the servo's identified range of gamma counts as well
        g = args[2][ok]
        outside |= (g < act.track.servo.y_lo_q) | (g > act.track.servo.y_hi_q)
    assert np.array_equal(status[ok] == PARR_OUTSIDE_CALIBRATION, outside)


def test_against_mpmath(act):
    args = pose_sequence(act.low.limits_q, 300, seed=21, span=0.4, max_step_deg=1.0)
    status, out, _ = act.host.run(args)
    assert not np.any(status == PARR_OUT_OF_REACH)   # the mpmath reference has no reach rule: stay inside it
    poses = [tuple(mpmath.mpf(int(a[k])) / 2**16 for a in args) for k in range(300)]
    exact = mp_track_commands(act.robot, act.cal, poses)
    ref64 = track_commands(act.robot, act.cal, *[a * 2.0**-16 for a in args])
    worst = 0.0
    for k, (e1, e2) in enumerate(exact):
        for leg, e in enumerate((e1, e2)):
            assert abs(float(e) - ref64[k, leg]) < 1e-9         # the float64 reference is good to < 1 pm
            worst = max(worst, abs(float(mpmath.mpf(int(out[k, leg])) / 2**20 - e)))
    assert worst * 1e6 <= act.track.bound_nm
    gammas = [mpmath.mpf(int(g)) / 2**16 for g in args[2]]
    servo = mp_servo_commands(act.cal, gammas)
    servo64 = servo_commands(act.cal, args[2] * 2.0**-16)
    assert max(abs(float(e) - x) for e, x in zip(servo, servo64)) < 1e-9
    worst = max(abs(float(mpmath.mpf(int(out[k, 2])) / 2**16 - e)) for k, e in enumerate(servo))
    assert worst * 1e6 <= act.track.servo_bound_udeg


def test_init_restarts_from_homing(act):
    args = pose_sequence(act.low.limits_q, 400, seed=31)
    init = np.zeros(400, dtype=bool)
    init[200] = True
    _, out, states = act.host.run(args, init=init)
    assert list(states[200]) == track_init(act.track)
    _, again, _ = act.host.run([a[201:] for a in args])
    assert np.array_equal(out[201:], again)


def test_sanitized_build_along_sequences(act, tmp_path):
    """-fsanitize=undefined,address: long sequences with reversals and junk from the whole MAW and beyond."""
    san = build_track_host(act.folder, tmp_path, act.track.state_words,
                           ["-fsanitize=undefined,address", "-fno-sanitize-recover=all", "-g"])
    args = with_junk(pose_sequence(act.low.limits_q, 20_000, seed=41, span=1.0, max_step_deg=3.0), seed=42)
    status, _, _ = san.run(args)
    assert np.any(status == PARR_OUTSIDE_CALIBRATION)


def test_state_and_bound_macros(act):
    assert header_macro(act.folder, "PARR_TRACK_STATE_BYTES") == 4 * act.track.state_words <= 64
    assert header_macro(act.folder, "PARR_TRACK_PLAYS") == act.track.n_plays
    assert header_macro(act.folder, "PARR_TRACK_MODEL_ACTUATOR") == 1
    # The proven bound is the worst case along any history: the inverse PI amplifies parr_ik's error by
    # |gain'| + sum |w'| (about 33 for the take-up case). It must stay far below what the actuator can resolve:
    # a tenth of one motor pulse (robot.toml: 1.875 mm per 100 pulses, so 1.875 um).
    pulse_nm = act.robot.actuator.mm_per_step / act.robot.actuator.pulses_per_step * 1e6
    assert act.track.bound_nm <= pulse_nm / 10


# ---------------------------------------------------------------- paper model

def test_paper_model_dispatches_to_the_single_axis_functions(robot, cal, lowered, generated_dir, host, tmp_path):
    track = lower_track(cal, lowered)
    assert track.model == "paper" and header_macro(generated_dir, "PARR_TRACK_MODEL_ACTUATOR") == 0
    th = build_track_host(generated_dir, tmp_path, track.state_words)
    lq = lowered.limits_q
    rng = np.random.default_rng(5)
    a = rng.integers(*lq["alpha"], 3000)
    b = rng.integers(*lq["beta"], 3000)
    g = rng.integers(*lq["gamma"], 3000)
    zero = np.zeros(3000, dtype=np.int64)
    junk = np.array([INT32_MIN, INT32_MAX, lq["alpha"][1] + 1])
    z3 = np.zeros(3, np.int64)
    cases = [(a, zero, zero), (zero, b, zero), (a, b, g), (zero, zero, zero), (junk, z3, z3)]
    for args in cases:
        status, out, _ = th.run(list(args))
        prior = np.tile(PRIOR, (len(args[0]), 1))
        m_status, m_out, _ = run_track(track, lowered, list(args), prior=prior)
        assert np.array_equal(status, m_status) and np.array_equal(out, m_out)
        w = (status == PARR_OK) | (status == PARR_OUTSIDE_CALIBRATION)
        assert np.array_equal(out[w, 2], args[2][w]) and np.all(out[~w, 2] == PRIOR[2])   # *servo = gamma
    s, o, _ = th.run([a, zero, zero])
    dopl_s, dopl_o = host.call("parr_ik_dopl", [a])
    assert np.array_equal(s, dopl_s) and np.array_equal(o[:, :2], dopl_o)
    s, o, _ = th.run([zero, b, zero])
    assert np.array_equal(o[:, :2], host.call("parr_ik_inev", [b])[1])
    s, o, _ = th.run([a, b, g])
    o = o[:, :2]
    ik_s, ik_o = host.call("parr_ik", [a, b, g])
    combined = ~(((b == 0) & (g == 0)) | ((a == 0) & (g == 0)))
    # parr_ik's status, PARR_OK said as PARR_OUTSIDE_CALIBRATION (uncalibrated); its refusals pass through
    assert np.array_equal(s[combined], np.where(ik_s == PARR_OK, PARR_OUTSIDE_CALIBRATION, ik_s)[combined])
    assert np.any(s == PARR_OUT_OF_REACH) and np.array_equal(o, ik_o)


# ---------------------------------------------------------------- refusals

def test_take_up_smoothing_is_refused(robot, cal, lowered):
    acal = actuator_calibration(cal, "mild")
    smooth = dataclasses.replace(acal, actuators=(dataclasses.replace(acal.actuators[0], take_up_smoothing_mm=0.2),
                                                  acal.actuators[1]))
    with pytest.raises(InputError, match="take_up_smoothing_mm"):
        lower_track(smooth, lowered)


def test_too_many_plays_are_refused(robot, cal, lowered):
    from parr_codegen.models.hysteresis import PIOperator
    acal = actuator_calibration(cal, "mild")
    n = MAX_PLAYS + 1
    op = PIOperator(0.9, tuple(0.05 * (k + 1) for k in range(n)), (0.01,) * n)
    many = dataclasses.replace(acal, actuators=(dataclasses.replace(acal.actuators[0], operator=op), acal.actuators[1]))
    with pytest.raises(InputError, match=f"64-byte state holds {MAX_PLAYS} beside"):
        lower_track(many, lowered)


def test_every_backend_has_the_entry_point(robot, cal, lowered, tmp_path):
    """float32/float64 builds carry parr_ik_track too (the same integer hysteresis code around their parr_ik)."""
    acal = actuator_calibration(cal, "mild")
    for numeric in ("float32", "float64"):
        folder = tmp_path / numeric
        folder.mkdir()
        low = dataclasses.replace(lowered, track=lower_track(acal, lowered))
        for name, text in generate(robot, acal, numeric=numeric, lowered=low).items():
            (folder / name).write_text(text)
        h = build_track_host(folder, folder, lower_track(acal, lowered).state_words, libs=["-lm"])
        args = pose_sequence(lowered.limits_q, 500, seed=51)
        status, out, _ = h.run(args)
        ref, refused = reach_reference(robot, acal, low, args, status, 1e-3)
        assert np.array_equal(refused, status == PARR_OUT_OF_REACH)
        assert np.abs(to_mm(out[~refused, :2]) - ref[~refused]).max() < 1e-3    # float32's parr_ik: ~0.1 um at 400 mm
