"""The servo's PI model, identified from the simulated ADAB and MIX passes, along the AD/AB exercise cycle."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from parr_codegen.calibration.fitting.actuator_fit import identify_servo
from parr_codegen.calibration.measurements import read_measurements
from parr_codegen.calibration.virtual.bidirectional import measure_bidirectional, to_csv_bidirectional
from parr_codegen.calibration.virtual.compare import servo_errors
from parr_codegen.calibration.virtual.simulate import make_robot
from parr_codegen.errors import InputError
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import load_robot
from parr_codegen.inputs.servo import check_servo

ROBOT = load_robot()
#: the target on the AD/AB cycle (+-20 deg at 10 deg/s): what the calibrated servo may miss gamma by
CALIBRATED_MAX_DEG = 0.02


def _measure(tmp_path: Path, seed: int):
    sim = make_robot(ROBOT, seed, 0.03)
    path = tmp_path / f"run{seed}.csv"
    path.write_text(to_csv_bidirectional(sim, measure_bidirectional(sim), 2), encoding="utf-8")
    return sim, read_measurements(path, ROBOT)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_calibrated_servo_reaches_gamma_within_0_02_deg(tmp_path: Path, seed: int) -> None:
    sim, meas = _measure(tmp_path, seed)
    fit = identify_servo(meas)
    assert fit is not None and fit.leg == "servo" and fit.actuator.fit["n_passes"] == 4     # 2 MIX, 2 ADAB
    cal = dataclasses.replace(load_calibration(), servo=fit.actuator)
    uncal, calibrated = servo_errors(sim, cal)
    assert (uncal.model, calibrated.model) == ("uncalibrated", "calibrated") and calibrated.ticks == 16001
    assert calibrated.max_abs_deg <= CALIBRATED_MAX_DEG, calibrated
    assert uncal.max_abs_deg > 20 * calibrated.max_abs_deg and uncal.rms_deg > 100 * calibrated.rms_deg
    check_servo(fit.actuator, ROBOT, lambda key, message: AssertionError(f"{key}: {message}"))   # plausible
    f = fit.actuator.fit
    assert f["lost_motion_deg"] == pytest.approx(sim_lost(seed), rel=0.05)
    assert {"cv_rms_increasing_deg", "cv_rms_decreasing_deg", "residual_std_deg", "cv_rms_pooled_deg"} <= set(f)
    assert f["cv_rms_pooled_deg"] < 0.01 and f["home_identified"]


def sim_lost(seed: int) -> float:
    from parr_codegen.calibration.virtual.servo_truth import servo_gear
    return servo_gear(seed).lost_deg


def test_no_servo_rows_no_servo_model_and_one_pass_is_refused(tmp_path: Path) -> None:
    _, meas = _measure(tmp_path, 0)
    assert identify_servo(meas.subset(~meas.servo_rows())) is None
    one = meas.subset(meas.pass_ids() == meas.pass_ids()[-1])
    with pytest.raises(InputError) as err:
        identify_servo(one)
    assert err.value.field == "servo_deg" and "the servo model (rows with servo_deg) needs at least 2 passes" in \
        err.value.message


def test_home_above_homes_the_servo_too_and_the_fit_tells(tmp_path: Path) -> None:
    sim = make_robot(ROBOT, 1, 0.03, home_from="above")
    path = tmp_path / "above.csv"
    path.write_text(to_csv_bidirectional(sim, measure_bidirectional(sim), 2), encoding="utf-8")
    fit = identify_servo(read_measurements(path, ROBOT))
    assert fit is not None and fit.actuator.operator.home_from == "above" and fit.actuator.fit["home_identified"]
