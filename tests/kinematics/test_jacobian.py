"""The SymPy Jacobian against the independent 40-digit reference (mpmath.diff of eq. 4), and the virtual-work map."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp

from parr_codegen.inputs.robot import AXES, load_robot
from parr_codegen.kinematics import jacobian, statics
from parr_codegen.kinematics.reference import ik_lengths, mp_jacobian, mp_leg_speeds
from parr_codegen.kinematics.symbolic import TRIG, derive
from robot_variants import ROBOTS, write_robot


@pytest.fixture(scope="module", params=["bundled", *sorted(ROBOTS)])
def any_robot(request, tmp_path_factory):
    if request.param == "bundled":
        return load_robot()
    return load_robot(write_robot(request.param, tmp_path_factory.mktemp(request.param)))


def _poses(robot, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.stack([rng.uniform(*robot.limit(axis), n) for axis in AXES], axis=1)


def test_symbolic_jacobian_matches_the_mpmath_reference(any_robot):
    poses = _poses(any_robot, 40, seed=11)
    J = jacobian.jacobian(any_robot, poses[:, 0], poses[:, 1], poses[:, 2])
    for p, Jp in zip(poses, J):
        ref = np.array([[float(x) for x in row] for row in mp_jacobian(any_robot, *p)])
        assert np.abs(Jp - ref).max() <= 1e-12 * np.abs(ref).max(), (p, Jp, ref)


def test_leg_speeds_match_the_reference(any_robot):
    poses = _poses(any_robot, 10, seed=12)
    rates = np.random.default_rng(13).uniform(-30, 30, poses.shape)
    speeds = jacobian.leg_speeds(any_robot, poses, rates)
    for p, w, s in zip(poses, rates, speeds):
        ref = np.array([float(x) for x in mp_leg_speeds(any_robot, p, w)])
        assert np.abs(s - ref).max() <= 1e-12 * np.abs(ref).max()


def test_the_evaluator_lengths_are_eq4(any_robot):
    poses = _poses(any_robot, 200, seed=14)
    l, _ = jacobian.evaluator(any_robot).lengths_and_jacobian(*poses.T)
    assert np.allclose(l, ik_lengths(any_robot, *poses.T), rtol=1e-13, atol=0)


def test_the_expression_is_in_the_length_kernels_symbols(robot):
    """J uses only the six sin/cos symbols and l_1, l_2: the C can share trigonometry and l with the lengths."""
    jd = jacobian.derive_jacobian(derive(robot))
    J = jd.expression()
    allowed = {s for pair in TRIG.values() for s in pair} | set(jacobian.L_SYMBOLS)
    assert J.free_symbols <= allowed and J.shape == (2, 3)
    a, b, g = np.radians([7.0, -4.0, 12.0])
    vals = {TRIG["alpha"][0]: np.sin(a), TRIG["alpha"][1]: np.cos(a), TRIG["beta"][0]: np.sin(b),
            TRIG["beta"][1]: np.cos(b), TRIG["gamma"][0]: np.sin(g), TRIG["gamma"][1]: np.cos(g)}
    l = ik_lengths(robot, 7.0, -4.0, 12.0)
    vals |= dict(zip(jacobian.L_SYMBOLS, l))
    got = np.array(J.subs(vals).evalf(), dtype=float)
    assert np.allclose(got, jacobian.jacobian(robot, 7.0, -4.0, 12.0), rtol=1e-13)


def test_the_bundled_jacobian_at_home(robot):
    """The mirror symmetry: both legs move alike in alpha, oppositely in beta and gamma."""
    J = jacobian.jacobian(robot, 0.0, 0.0, 0.0)
    assert J[0, 0] == pytest.approx(J[1, 0]) and J[0, 1] == pytest.approx(-J[1, 1])
    assert J[0, 2] == pytest.approx(-J[1, 2])
    assert float(mpmath.mpf(mp_jacobian(robot, 0, 0, 0)[0][0])) == pytest.approx(J[0, 0], rel=1e-14)


def test_virtual_work_balances_power(robot):
    """f . l' + tau_servo gamma' = tau . omega, and the inverse map recovers the actuation."""
    rng = np.random.default_rng(15)
    poses = _poses(robot, 20, seed=16)
    J = statics.to_si(jacobian.jacobian(robot, *poses.T))
    f = rng.uniform(-1000, 1000, (20, 2))
    servo = rng.uniform(-10, 10, 20)
    omega = rng.uniform(-1, 1, (20, 3))                      # rad/s
    tau = statics.joint_torques(J, f, servo)
    l_dot = np.einsum("nij,nj->ni", J, omega)                # m/s
    assert np.allclose((f * l_dot).sum(-1) + servo * omega[:, 2], (tau * omega).sum(-1), rtol=1e-12, atol=1e-9)
    f_back, servo_back = statics.actuation_for_torques(J, tau)
    assert np.allclose(f_back, f, rtol=1e-9) and np.allclose(servo_back, servo, rtol=1e-9)


def test_the_actuation_determinant_is_that_of_the_alpha_beta_block(robot):
    poses = _poses(robot, 50, seed=17)
    J = statics.to_si(jacobian.jacobian(robot, *poses.T))
    assert np.allclose(np.linalg.det(statics.actuation_matrix(J)), jacobian.det_ab(J), rtol=1e-12)


def test_si_units(robot):
    """1 mm/deg is 180/pi mm/rad = 0.0573 m/rad."""
    assert statics.to_si(np.array(1.0)) == pytest.approx(float(sp.N(180 / sp.pi / 1000)))
