"""The exercise cycles and what each model commands along them."""

from __future__ import annotations

import numpy as np
import pytest

from parr_codegen.calibration.virtual.cycles import commanded_strokes, exercise_paths, firmware_model, models_of
from parr_codegen.models.hysteresis import ActuatorHysteresis, PIOperator
from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, Calibration, load_calibration
from parr_codegen.inputs.robot import load_robot

ROBOT = load_robot()


def test_paths_are_the_isokinetic_exercise_cycles() -> None:
    do_pl, in_ev, combined = exercise_paths()
    alpha = do_pl.poses[:, 0]
    assert alpha.max() == pytest.approx(14.0) and alpha.min() == pytest.approx(-14.0)
    assert np.max(np.abs(np.diff(alpha))) == pytest.approx(10.0 / 1000)      # 10 deg/s at 1 ms ticks
    assert np.all(do_pl.poses[:, 1:] == 0) and np.all(in_ev.poses[:, [0, 2]] == 0)
    assert np.all(np.abs(combined.poses).max(axis=0) > 4.0)                  # alpha, beta and gamma all move
    speed = np.linalg.norm(np.diff(combined.poses, axis=0), axis=1) * 1000
    assert speed.max() == pytest.approx(10.0, rel=1e-3)


def test_each_model_commands_what_the_firmware_would() -> None:
    paper = load_calibration(DEFAULT_CALIBRATION)
    do_pl, _, combined = exercise_paths()
    y = commanded_strokes(paper, ROBOT, do_pl, "uncalibrated")
    alpha = do_pl.poses[:, 0]
    expected = y[:, 0] + paper.correction("alpha", "l1", alpha)
    assert np.array_equal(commanded_strokes(paper, ROBOT, do_pl, "paper")[:, 0], expected)
    assert np.array_equal(commanded_strokes(paper, ROBOT, combined, "paper"),
                          commanded_strokes(paper, ROBOT, combined, "uncalibrated"))   # nothing off the axes
    assert firmware_model(paper) == "paper" and models_of(paper) == ("uncalibrated", "paper")
    acts = tuple(ActuatorHysteresis(leg, PIOperator(0.1, (0.3,), (0.9,)), (1.0, 0.0), (-40.0, 40.0), (-40.0, 40.0))
                 for leg in ("l1", "l2"))
    act = Calibration(paper.polynomials, actuators=acts)
    cmd = commanded_strokes(act, ROBOT, do_pl, "actuator")
    assert np.max(np.abs(acts[0].reached(cmd[:, 0]) - y[:, 0])) < 1e-9
    assert firmware_model(act) == "actuator"
    with pytest.raises(ValueError):
        commanded_strokes(paper, ROBOT, do_pl, "actuator")
