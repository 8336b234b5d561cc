"""The synthetic robot: deterministic, stepped like the paper, and recoverable by calibrate within its noise."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from parr_codegen.calibrate import calibrate
from parr_codegen.calibration import MOTIONS
from parr_codegen.measurements import read_measurements
from parr_codegen.reference import home_length, ik_lengths
from parr_codegen.robot import load_robot
from parr_codegen.simulate import (
    DEFAULT_PASSES,
    ActuatorModel,
    SimulationError,
    commands,
    make_robot,
    measure,
    recovery,
    settle,
    single_axis_pose,
    to_csv,
)

ROBOT = load_robot()


def simulated_file(tmp_path: Path, seed: int) -> tuple[object, Path]:
    sim = make_robot(ROBOT, seed)
    path = tmp_path / f"sim{seed}.csv"
    path.write_text(to_csv(sim, measure(sim), DEFAULT_PASSES), encoding="utf-8")
    return sim, path


def test_same_seed_same_bytes_other_seed_other_robot() -> None:
    a, b, c = make_robot(ROBOT, 3), make_robot(ROBOT, 3), make_robot(ROBOT, 4)
    assert to_csv(a, measure(a), 1) == to_csv(b, measure(b), 1)
    assert a.true != c.true and measure(a, 1) != measure(c, 1)


def test_geometry_errors_are_a_few_tenths_of_a_millimetre() -> None:
    for seed in range(5):
        sim = make_robot(ROBOT, seed)
        for nominal, true in zip(ROBOT.A + ROBOT.B, sim.true.A + sim.true.B):
            d = np.abs(np.subtract(true, nominal))
            assert d.max() <= 0.4 and d.max() > 0.0


def test_leading_actuator_steps_1875_mm_and_the_other_whole_pulses() -> None:
    sim = make_robot(ROBOT, 0)
    ppm = ROBOT.actuator.pulses_per_mm
    for motion in MOTIONS:
        cmds = np.array(commands(sim, motion))
        lead = {"DO": 0, "PL": 0, "IN": 1, "EV": 0}[motion]
        k = np.arange(1, len(cmds) + 1)
        np.testing.assert_allclose(np.abs(cmds[:, lead]), 1.875 * k, rtol=0, atol=1e-12)
        pulses = cmds[:, 1 - lead] * ppm
        np.testing.assert_allclose(pulses, np.round(pulses), rtol=0, atol=1e-9)
        assert 14 <= len(cmds) <= 16         # about Table 8's 15 steps to ~14.5 deg


def test_backlash_depends_on_the_direction_of_motion() -> None:
    a = ActuatorModel(homing_mm=0.1, gain=0.03, bow_mm=0.2, backlash_mm=1.0)
    c = np.float64(5.0)
    assert float(a.reached(c, +1) - a.reached(c, -1)) == pytest.approx(-1.0)
    for d in (+1, -1):
        np.testing.assert_allclose(a.command_for(a.reached(np.array([-30.0, 0.0, 12.5]), d), d), [-30.0, 0.0, 12.5])


def test_settle_solves_the_true_forward_kinematics() -> None:
    sim = make_robot(ROBOT, 1)
    lengths = ik_lengths(sim.true, 7.25, -1.5)
    alpha, beta = settle(sim.true, lengths, (0.0, 0.0))
    assert (alpha, beta) == pytest.approx((7.25, -1.5), abs=1e-9)


def test_settle_refuses_lengths_it_cannot_reach_inside_the_maw() -> None:
    """A pose outside the MAW, or lengths that are not numbers, raise SimulationError instead of writing them."""
    sim = make_robot(ROBOT, 1)
    outside = ik_lengths(sim.true, 0.0, -26.0)               # beta beyond the MAW's -22 deg
    with pytest.raises(SimulationError, match=r"beta = -26\.000 deg, outside the MAW \[-22, 22\] deg"):
        settle(sim.true, outside, (0.0, 0.0))
    with pytest.raises(SimulationError, match="does not settle.*did not converge in 30 steps"):
        settle(sim.true, np.array([np.nan, 400.0]), (0.0, 0.0))


@pytest.mark.parametrize("noise_mm, words", [(100.0, "outside the MAW"), (float("nan"), "does not settle")])
def test_measure_names_the_step_whose_noise_breaks_the_experiment(noise_mm: float, words: str) -> None:
    with pytest.raises(SimulationError, match=rf"seed 0, DO pass 1, step 1: .*{words}.*--noise-mm"):
        measure(make_robot(ROBOT, 0, noise_mm=noise_mm), passes=1)


def test_single_axis_pose_puts_theta_on_the_motions_axis() -> None:
    assert single_axis_pose("DO", 3.5) == (3.5, 0.0) and single_axis_pose("EV", -2.0) == (0.0, -2.0)
    alpha, beta = single_axis_pose("IN", np.array([1.0, 2.0]))
    assert alpha.tolist() == [0.0, 0.0] and beta.tolist() == [1.0, 2.0]


def test_simulated_file_is_a_valid_measurement_file(tmp_path: Path) -> None:
    sim, path = simulated_file(tmp_path, 0)
    meas = read_measurements(path, ROBOT)
    assert meas.motions_present() == MOTIONS
    assert len(meas) == sum(len(commands(sim, m)) for m in MOTIONS) * DEFAULT_PASSES
    assert path.read_text().startswith("# simulated by parr-codegen simulate --seed 0 --run 0")


def test_the_simulated_error_is_what_calibration_measures() -> None:
    """Without noise, commanded - theoretical(measured angles) is the injected error at the measured pose.

    The only difference is the encoder's 0.001 deg reading: at most 0.0005 deg on each angle, times at most
    2.2 mm/deg of stroke per degree, hence 0.0025 mm.
    """
    sim = make_robot(ROBOT, 2, noise_mm=0.0)
    for motion, alpha, beta, l1, l2 in measure(sim, passes=1):
        theo = ik_lengths(ROBOT, alpha, beta) - home_length(ROBOT)
        for b, cmd in enumerate((l1, l2)):
            assert cmd - theo[b] == pytest.approx(float(sim.true_error_at(motion, b, alpha, beta)), abs=0.0025)


def test_off_axis_angles_bias_the_error_by_less_than_a_tenth_of_the_noise() -> None:
    """The true geometry tilts the platform off its axis a little (about 0.15 deg in IN/EV with the nominal
    follower command); calibration, like the paper, fits against the driving angle only, so that tilt is a bias."""
    sim = make_robot(ROBOT, 2, noise_mm=0.0)
    for motion, alpha, beta, _, _ in measure(sim, passes=1):
        theta = alpha if motion in ("DO", "PL") else beta
        for b in range(2):
            bias = float(sim.true_error_at(motion, b, alpha, beta) - sim.true_error(motion, b, theta))
            assert abs(bias) < make_robot(ROBOT, 2).noise_mm / 10


@pytest.mark.parametrize("seed", range(5))
def test_calibrate_recovers_the_injected_error_within_its_noise(tmp_path: Path, seed: int) -> None:
    """Over every domain, |fitted dl - injected dl| <= the noise of one measurement (0.16 mm).

    In DO/PL one polynomial serves both branches (the paper's dl1 = dl2), so no fit can come closer to either
    branch than half the difference between their injected errors; that model error is added to the bound.
    """
    sim, path = simulated_file(tmp_path, seed)
    result = calibrate(read_measurements(path, ROBOT), ROBOT)
    for rec in recovery(sim, result.calibration):
        grid = np.linspace(*rec.domain_deg, 401)
        both = [sim.true_error(rec.motion, b, grid) for b in range(2)]
        model = float(np.max(np.abs(both[0] - both[1]))) / 2 if rec.motion in ("DO", "PL") else 0.0
        assert rec.max_abs_mm <= sim.noise_mm + model, (rec, model)


def test_runs_are_independent_experiments_on_one_robot() -> None:
    sim = make_robot(ROBOT, 0)
    a, b = measure(sim, 1, run=0), measure(sim, 1, run=1)
    assert [r[0] for r in a] == [r[0] for r in b] and [r[3:] for r in a] == [r[3:] for r in b]   # same commands
    assert [r[1:3] for r in a] != [r[1:3] for r in b]                                             # other noise
