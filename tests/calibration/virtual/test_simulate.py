"""The synthetic robot: deterministic, stepped like the paper, and recoverable by calibrate within its noise."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from parr_codegen.calibration.fitting.calibrate import calibrate
from parr_codegen.calibration.fitting.fit import fit_candidate, standard_error
from parr_codegen.calibration.measurements import read_measurements
from parr_codegen.calibration.virtual.simulate import (
    DEFAULT_PASSES,
    ActuatorModel,
    SimulatedRobot,
    SimulationError,
    commands,
    make_robot,
    measure,
    settle,
    single_axis_pose,
    stop_deg,
    to_csv,
)
from parr_codegen.errors import InputError
from parr_codegen.inputs.calibration import MOTIONS
from parr_codegen.inputs.robot import load_robot
from parr_codegen.kinematics.reference import home_length, ik_lengths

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
    with pytest.raises(SimulationError, match="does not settle.*non-finite pose"):
        settle(sim.true, np.array([np.nan, 400.0]), (0.0, 0.0))
    with pytest.raises(SimulationError, match=r"does not settle for leg lengths \(1000\.0000, 1000\.0000\) mm "
                                              "\\(Newton did not converge in 30 steps\\)"):
        settle(sim.true, np.array([1000.0, 1000.0]), (0.0, 0.0))   # longer than any pose: Newton wanders


@pytest.mark.parametrize("noise_mm, words", [(100.0, "outside the MAW"), (float("nan"), "does not settle.*non-finite")])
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


#: how many standard errors of the fitted curve the noise may move it. The noise part of a least-squares fit,
#: fit - (the same fit to noise-free data), is Gaussian; over all angles at once, |its value| / its standard error
#: is at most sqrt(chi^2 with order + 1 degrees of freedom) (Scheffe's simultaneous band). Criterion (12) picks
#: order 2 in every fit of seeds 0..7 (3 parameters): P(chi^2_3 > 16) = 0.11 %, so with k = 4 a correct calibration
#: fails this test with odds of about 1 in 1000 per fit (2.5 % if it ever chose order 6), while a fit that is off by
#: more than its noise explains is caught. Observed over seeds 0..7: at most 2.9 standard errors.
K_STANDARD_ERRORS = 4.0
#: the injected errors off the chosen order's best polynomial, beyond the dl1 = dl2 model: order truncation and the
#: off-axis tilt (test above: under a tenth of the noise); measured: under 0.03 mm for seeds 0..7
TRUNCATION_MM = 0.04


def error_noise_mm(sim: SimulatedRobot, strokes: np.ndarray) -> float:
    """The std of the noise on a measured length error: the length noise over the actuator's slope d reached / d c.

    error = commanded - command_for(reached + noise) moves by noise / slope; the smallest slope over the commanded
    strokes bounds it (the gain is a few per cent, the bow adds less than 2 %).
    """
    slopes = [1 + a.gain + 2 * a.bow_mm * strokes[:, i] / 2500.0 for i, a in enumerate(sim.actuators)]
    return sim.noise_mm / float(np.min(slopes))


@pytest.mark.parametrize("seed", range(5))
def test_calibrate_recovers_the_injected_error_within_its_noise(tmp_path: Path, seed: int) -> None:
    """Over every domain, |fitted dl - injected dl| <= model error + K_STANDARD_ERRORS standard errors of the fit.

    The model error at each angle is how far the best polynomial of the chosen order (fitted to the noise-free
    injected errors at the measured poses) lies from the injected error: in DO/PL one polynomial serves both
    branches (the paper's dl1 = dl2), so it cannot come closer to either than half the difference of their injected
    errors. The rest is noise, whose effect is fitting.standard_error() of the fitted curve: small where there are
    many measurements, larger at the edges and across the extension to neutral, where the curve is extrapolated.
    """
    sim, path = simulated_file(tmp_path, seed)
    meas = read_measurements(path, ROBOT)
    result = calibrate(meas, ROBOT)
    sigma = error_noise_mm(sim, meas.stroke_mm)
    for fit in result.fits:
        idx = meas.indices(fit.motion)
        cols = [int(b[1]) - 1 for b in fit.branches]
        noise_free = np.concatenate([sim.true_error_at(fit.motion, c, meas.alpha_deg[idx], meas.beta_deg[idx])
                                     for c in cols])
        best = fit_candidate(fit.theta, noise_free, fit.chosen.order)
        for branch, col in zip(fit.branches, cols):
            poly = result.calibration.get(fit.motion, branch)
            grid = np.linspace(*poly.domain_deg, 401)
            injected = sim.true_error(fit.motion, col, grid)
            model = np.abs(best(grid) - injected)
            se = standard_error(fit.theta, fit.chosen.order, sigma, grid)
            off = np.abs(poly(grid) - injected)
            worst = int(np.argmax(off - model - K_STANDARD_ERRORS * se))
            assert off[worst] <= model[worst] + K_STANDARD_ERRORS * se[worst], (
                fit.motion, branch, grid[worst], off[worst], model[worst], se[worst])
            if len(fit.branches) == 2:
                half = np.abs(sim.true_error(fit.motion, 0, grid) - sim.true_error(fit.motion, 1, grid)) / 2
            else:
                half = np.zeros_like(grid)
            assert np.max(model - half) <= TRUNCATION_MM, (fit.motion, branch, np.max(model - half))


def test_runs_are_independent_experiments_on_one_robot() -> None:
    sim = make_robot(ROBOT, 0)
    a, b = measure(sim, 1, run=0), measure(sim, 1, run=1)
    assert [r[0] for r in a] == [r[0] for r in b] and [r[3:] for r in a] == [r[3:] for r in b]   # same commands
    assert [r[1:3] for r in a] != [r[1:3] for r in b]                                             # other noise


def _with_maw(alpha: tuple[float, float], beta: tuple[float, float]):
    import dataclasses
    return dataclasses.replace(ROBOT, limits_deg={**ROBOT.limits_deg, "alpha": alpha, "beta": beta})


def test_the_stop_angle_follows_the_robots_maw() -> None:
    assert [stop_deg(ROBOT, m) for m in MOTIONS] == [15.0, -15.0, 15.0, -15.0]   # the bundled MAW: as the paper
    small = _with_maw((-12.0, 12.0), (-10.0, 20.0))
    assert [stop_deg(small, m) for m in MOTIONS] == pytest.approx([9.6, -9.6, 15.0, -8.0])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_small_maw_simulates_at_zero_noise_and_every_pose_is_inside_it(seed: int) -> None:
    """A +-12 deg MAW used to fail even without noise (the 15 deg stop lay outside it)."""
    small = _with_maw((-12.0, 12.0), (-12.0, 12.0))
    for noise in (0.0, 0.16):
        rows = measure(make_robot(small, seed, noise_mm=noise), passes=1)
        assert {r[0] for r in rows} == set(MOTIONS)
        assert all(-12.0 <= r[1] <= 12.0 and -12.0 <= r[2] <= 12.0 for r in rows)
        assert max(abs(r[1]) for r in rows if r[0] == "DO") > 8.0      # it still uses most of the room


def test_a_maw_with_no_room_for_a_step_is_an_error_naming_the_limit() -> None:
    flat = _with_maw((-45.0, 30.0), (0.0, 22.0))           # EV (beta < 0) has no room at all
    with pytest.raises(InputError, match=r"field 'limits_deg.beta': the MAW of beta, \[0.0, 22.0\] deg, leaves EV "
                                         "no room for one 1.875 mm actuator step"):
        commands(make_robot(flat, 0), "EV")
