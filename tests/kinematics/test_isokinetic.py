"""The fastest isokinetic speeds: the bundled figures (docs/workspace.md), the bound never below an independent
finite-difference measurement of the legs, and the exercise cycles' own paths within it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from parr_codegen.calibration.virtual.cycles import SPEED_DEG_S, TICK_HZ, exercise_paths
from parr_codegen.inputs.robot import AXES, load_robot
from parr_codegen.kinematics import isokinetic
from parr_codegen.kinematics.reference import ik_lengths
from robot_variants import write_robot


@pytest.fixture(scope="module")
def bundled(robot):
    return {s.motion: s for s in isokinetic.speeds(robot)}


def test_bundled_figures(bundled):
    """At 10 deg/s the legs move at up to about 19 (DO/PL), 21 (IN/EV), 10 (AD/AB) and 27 mm/s (combined): the
    bundled 30 mm/s allows every exercise of the paper, the combined loop with the least to spare."""
    at_10 = {m: round(s.at_reference_mm_s, 1) for m, s in bundled.items()}
    assert at_10 == {"DO/PL": 19.0, "IN/EV": 20.9, "AD/AB": 10.2, "combined": 27.0}
    allowed = {m: round(s.allowed_deg_s, 2) for m, s in bundled.items()}
    assert allowed == {"DO/PL": 15.76, "IN/EV": 14.35, "AD/AB": 29.41, "combined": 11.10}
    assert all(s.allowed_deg_s > SPEED_DEG_S for s in bundled.values())
    assert bundled["IN/EV"].worst_leg == 1 and bundled["IN/EV"].worst_pose[1] == pytest.approx(-9.78, abs=0.01)


def test_the_bound_is_tight(bundled):
    for s in bundled.values():
        assert s.sampled_mm_per_deg <= s.bound_mm_per_deg <= s.sampled_mm_per_deg * (1 + 1e-3)


@pytest.mark.parametrize("axis, motion", [("alpha", "DO/PL"), ("beta", "IN/EV"), ("gamma", "AD/AB")])
def test_no_leg_is_faster_than_the_bound(robot, bundled, axis, motion):
    """Central differences of eq. 4 at random angles of the interval (independent of the Jacobian)."""
    lo, hi = (float(x) for x in isokinetic.axis_path(robot, axis).poses[[0, -1], AXES.index(axis)])
    theta = np.random.default_rng(21).uniform(lo + 1e-3, hi - 1e-3, 20_000)
    h = 1e-5
    plus, minus = np.zeros((3, theta.size)), np.zeros((3, theta.size))
    plus[AXES.index(axis)], minus[AXES.index(axis)] = theta + h, theta - h
    rate = np.abs(ik_lengths(robot, *plus) - ik_lengths(robot, *minus)) / (2 * h)
    assert rate.max() <= bundled[motion].bound_mm_per_deg
    assert rate.max() >= bundled[motion].sampled_mm_per_deg * (1 - 1e-3)


def test_the_exercise_cycles_stay_within_the_bound(robot, bundled):
    """The cycles' own paths at 10 deg/s, 1 ms ticks: no leg moves faster per tick than the bound allows."""
    for path in exercise_paths():
        l = ik_lengths(robot, *path.poses.T)
        per_tick = np.abs(np.diff(l, axis=0)).max() * TICK_HZ
        assert per_tick <= bundled[path.name].at_reference_mm_s * (1 + 1e-3), path.name


def test_the_allowed_speed_scales_with_the_actuator_limit(robot, bundled):
    slow = replace(robot, actuator=replace(robot.actuator, max_speed_mm_s=15.0))
    s = isokinetic.motion_speed(slow, isokinetic.axis_path(slow, "beta"))
    assert s.allowed_deg_s == pytest.approx(bundled["IN/EV"].allowed_deg_s / 2, rel=1e-12)


def test_an_asymmetric_robot(tmp_path):
    robot = load_robot(write_robot("asymmetric", tmp_path))
    got = isokinetic.speeds(robot)
    assert [s.motion for s in got] == ["DO/PL", "IN/EV", "AD/AB", "combined"]
    assert "gamma over [-30, 33.5] deg" in got[2].text()
    assert all(s.sampled_mm_per_deg <= s.bound_mm_per_deg for s in got)
