"""The conditioning bound: the bundled figures, the bound below an independent random sample of the reach, and a
deliberately singular robot refused by generate."""

from __future__ import annotations

import numpy as np
import pytest

from parr_codegen.codegen.generate import design
from parr_codegen.errors import GenerationError
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import AXES, DEFAULT_ROBOT, load_robot
from parr_codegen.kinematics import conditioning
from parr_codegen.kinematics.jacobian import det_ab, jacobian
from parr_codegen.kinematics.reference import mp_jacobian
from parr_codegen.kinematics.workspace import reachable
from robot_variants import ROBOTS, write_robot

#: both legs' joints in the plane y = 0 that holds the alpha axis: at home dl_i/d alpha = 0 for both legs
SINGULAR = {"B1 = [120.0, 110.0, -4.5]": "B1 = [120.0, 0.0, -4.5]",
            "B2 = [-120.0, 110.0, -4.5]": "B2 = [-120.0, 0.0, -4.5]",
            "A1 = [175.0, 80.0, -406.0]": "A1 = [175.0, 0.0, -406.0]", "A2 = [-175.0, 80.0, -406.0]": "A2 = [-175.0, 0.0, -406.0]"}


def _singular(tmp_path):
    text = DEFAULT_ROBOT.read_text()
    for old, new in SINGULAR.items():
        assert text.count(old) == 1
        text = text.replace(old, new)
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


def test_bundled_figures(robot):
    """|det J_ab| stays above 46% of its home value; the least is at the MAW's corner of full PL and EV."""
    c = conditioning.analyse(robot)
    assert c.regular and not c.sign_change
    assert c.home == pytest.approx(7.834, abs=1e-3)
    assert 3.6 < c.bound <= c.sampled_min < 3.7 and c.sampled_min - c.bound < 0.02 * c.sampled_min
    assert c.worst_pose[0] < -44.9 and c.worst_pose[1] < -21.9


@pytest.mark.parametrize("name", ["bundled", *sorted(ROBOTS)])
def test_the_bound_holds_on_a_random_sample_of_the_reach(tmp_path, name):
    robot = load_robot() if name == "bundled" else load_robot(write_robot(name, tmp_path))
    c = conditioning.analyse(robot)
    rng = np.random.default_rng(31)
    poses = np.stack([rng.uniform(*robot.limit(axis), 200_000) for axis in AXES], axis=1)
    poses = poses[reachable(robot, *poses.T)]
    assert np.abs(det_ab(jacobian(robot, *poses.T))).min() >= c.bound > 0


def test_the_smallest_value_against_the_reference(robot):
    """det at the reported worst pose, from the 40-digit Jacobian (mpmath.diff of eq. 4)."""
    c = conditioning.analyse(robot)
    J = np.array([[float(x) for x in row] for row in mp_jacobian(robot, *c.worst_pose)])
    assert abs(J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]) == pytest.approx(c.sampled_min, rel=1e-10)


def test_a_singular_robot_is_refused_by_generate(tmp_path):
    path = _singular(tmp_path)
    robot = load_robot(path)
    c = conditioning.analyse(robot)
    assert not c.regular and c.home == pytest.approx(0, abs=1e-9)
    with pytest.raises(GenerationError) as exc:
        design(robot, load_calibration(robot=robot))
    msg = str(exc.value)
    assert msg.startswith("robot.toml: ") and "singular inside the reach" in msg and "alpha and beta" in msg


def test_the_analysis_is_cached(robot):
    assert conditioning.cached(robot) is conditioning.cached(robot)
