"""The reachable workspace: the fraction against an independent sample, the interval ends against the window at
40 digits, and the bundled robot's figures (docs/workspace.md)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from parr_codegen.errors import InputError
from parr_codegen.inputs.robot import AXES, load_robot
from parr_codegen.kinematics import workspace
from parr_codegen.kinematics.reference import ik_lengths, mp_ik_lengths
from robot_variants import write_robot

ROBOT = load_robot()


def with_window(robot, lo: float, hi: float):
    return replace(robot, actuator=replace(robot.actuator, leg_length_mm=(lo, hi)))


def sample_fraction(robot, n: int, seed: int) -> tuple[float, float]:
    """Independent of workspace.py: uniform poses of the MAW box through ik_lengths; (estimate, standard error)."""
    rng = np.random.default_rng(seed)
    angles = [rng.uniform(*robot.limit(axis), n) for axis in AXES]
    lo, hi = robot.actuator.leg_length_mm
    l = ik_lengths(robot, *angles)
    p = float(np.all((l >= lo) & (l <= hi), axis=-1).mean())
    return p, math.sqrt(p * (1 - p) / n)


@pytest.fixture(scope="module")
def bundled() -> workspace.Workspace:
    return workspace.analyse(ROBOT)


def test_bundled_figures(bundled) -> None:
    """About 21% of the MAW box needs a length beyond the window; each single-axis exercise is wholly reachable
    (DO/PL -76.7..+54.4 mm, IN/EV -42.3..+45.7 mm of stroke from l0 = 406.359 mm)."""
    assert bundled.window == (320.2, 470.2)
    assert bundled.l0[0] == pytest.approx(406.359, abs=5e-4)
    f = bundled.fraction
    assert 0.78 < f.fraction < 0.80
    assert f.lower <= f.fraction <= f.upper and f.upper - f.lower < 0.03
    assert abs(f.fraction - f.coarse) < 1e-3
    assert f.cells == (300, 176, 288) and f.n_cells == 300 * 176 * 288
    strokes = {a.axis: (round(a.stroke_mm[0], 1), round(a.stroke_mm[1], 1)) for a in bundled.axes}
    assert strokes["alpha"] == (-76.7, 54.4) and strokes["beta"] == (-42.3, 45.7)
    for a in bundled.axes:
        assert a.whole and a.ends == a.maw == ROBOT.limit(a.axis) and a.shown == a.maw
    # the bundled window: the single-axis exercises' lengths with 9.5 mm to spare at both ends
    lo = min(a.legs_mm[0] for a in bundled.axes)
    hi = max(a.legs_mm[1] for a in bundled.axes)
    assert (round(lo - 320.2, 1), round(470.2 - hi, 1)) == (9.5, 9.5)


def test_fraction_agrees_with_an_independent_sample(bundled) -> None:
    """A fixed-seed uniform sample through ik_lengths (not the grid's separated product) within 4 standard errors,
    and inside the guaranteed bracket."""
    p, se = sample_fraction(ROBOT, 400_000, seed=20240615)
    f = bundled.fraction
    assert abs(f.fraction - p) < 4 * se, (f.fraction, p, se)
    assert f.lower < p < f.upper


@pytest.mark.parametrize("variant", ["asymmetric", "power_of_two_ratios"])
def test_separated_grid_equals_ik_lengths_on_other_robots(tmp_path, variant) -> None:
    """The grid's l^2 = |d|^2 + |B|^2 + 2 (Rz^T d).(Ry Rx B) counts what ik_lengths counts at the same centres
    (r_M != 0 and no symmetry in 'asymmetric')."""
    robot = load_robot(write_robot(variant, tmp_path))
    l0 = float(ik_lengths(robot, 0.0).mean())
    robot = with_window(robot, l0 - 60, l0 + 40)
    n_in, sure_in, sure_out, cells, _ = workspace._counts(robot, 2.0)
    a, b, g = np.meshgrid(*workspace._cells(robot, 2.0), indexing="ij")
    ok = workspace.reachable(robot, a, b, g)
    assert ok.shape == cells and n_in == int(ok.sum()) and 0 < n_in < ok.size
    assert sure_in <= n_in <= ok.size - sure_out


def test_bracket_is_guaranteed_on_a_coarse_grid() -> None:
    """On a coarse grid the bracket is wide; a finer sample of the box must still fall inside it."""
    robot = with_window(ROBOT, 350.0, 440.0)
    f = workspace.fraction(robot, step_deg=4.0)
    p, _ = sample_fraction(robot, 200_000, seed=7)
    assert f.lower < p < f.upper and f.lower < f.fraction < f.upper


def test_interval_ends_lie_on_the_window_at_40_digits() -> None:
    """A narrower window cuts the single-axis intervals: at each bisected end one leg is at a window bound
    (40-digit reference), inside just before it and outside just after."""
    robot = with_window(ROBOT, 350.0, 440.0)
    lo, hi = robot.actuator.leg_length_mm
    cut = 0
    for axis in AXES:
        reach = workspace.axis_reach(robot, axis)
        for end, limit, why in zip(reach.ends, reach.maw, reach.limited):
            angles = [0.0, 0.0, 0.0]
            if not why:
                assert end == limit
                continue
            cut += 1
            angles[AXES.index(axis)] = end
            l = [float(x) for x in mp_ik_lengths(robot, *angles)]
            leg = int(why[1]) - 1
            bound = lo if why.endswith("min") else hi
            assert abs(l[leg] - bound) < 1e-6, (axis, end, l, why)
            assert all(lo - 1e-9 <= x <= hi + 1e-9 for x in l)
            step = 1e-4 * math.copysign(1, end)
            angles[AXES.index(axis)] = end + step
            beyond = [float(x) for x in mp_ik_lengths(robot, *angles)]
            assert not all(lo <= x <= hi for x in beyond)
        shown = reach.shown
        assert reach.ends[0] <= shown[0] <= shown[1] <= reach.ends[1]
        assert all(abs(s * 100 - round(s * 100)) < 1e-9 for s, w in zip(shown, reach.limited) if w)
        assert reach.legs_mm[0] >= lo - 1e-9 and reach.legs_mm[1] <= hi + 1e-9
        assert not reach.whole or reach.ends == reach.maw
    assert cut >= 3


def test_text_says_whole_or_cut() -> None:
    whole = workspace.axis_reach(ROBOT, "beta").text()
    assert whole.startswith("beta (IN/EV), the others 0: the whole MAW [-22.00, 22.00] deg")
    cut = workspace.axis_reach(with_window(ROBOT, 350.0, 440.0), "alpha").text()
    assert cut.startswith("alpha (DO/PL), the others 0: reachable [-31.02, 18.03] deg of the MAW [-45, 30] (min end: l")
    assert "the window's min" in cut and "stroke -56.359..+33.641 mm from home" in cut


def test_slices_and_grid() -> None:
    assert workspace.slices(ROBOT) == (-36.0, 0.0, 36.0)
    alpha, beta, l, ok = workspace.slice_grid(ROBOT, 30.0, (31, 23))
    assert ok.shape == (23, 31) and l.shape == (23, 31, 2) and 0 < ok.sum() < ok.size
    for i, j in ((11, 18), (0, 0), (22, 30), (5, 25)):
        assert ok[i, j] == bool(workspace.reachable(ROBOT, alpha[j], beta[i], 30.0))
        assert np.array_equal(l[i, j], ik_lengths(ROBOT, alpha[j], beta[i], 30.0))
    assert ok[np.argmin(abs(beta)), np.argmin(abs(alpha))]     # home


def test_deterministic_and_no_window_is_a_located_error() -> None:
    robot = with_window(ROBOT, 340.0, 460.0)
    assert workspace.analyse(robot) == workspace.analyse(robot)
    with pytest.raises(InputError, match="leg_length_mm"):
        workspace.analyse(replace(ROBOT, actuator=replace(ROBOT.actuator, leg_length_mm=None)))
