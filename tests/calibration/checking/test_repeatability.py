"""ISO 9283 repeatability per leg and angle: the formulas on known numbers, the pose grouping across runs (and
its located refusals), and RP of simulated noise where theory puts it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from parr_codegen.calibration.checking.repeatability import (
    iso9283,
    pose_groups,
    repeatability,
    repeatability_text,
)
from parr_codegen.calibration.measurements import read_measurements
from parr_codegen.calibration.virtual import bidirectional
from parr_codegen.calibration.virtual.simulate import make_robot, measure_runs, to_csv
from parr_codegen.errors import InputError
from parr_codegen.inputs.robot import load_robot
from parr_codegen.kinematics.reference import home_length, ik_lengths

ROBOT = load_robot()
HEADER = "motion,run,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm"


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "runs.csv"
    path.write_text(text, encoding="utf-8")
    return path


def test_iso9283_on_known_numbers() -> None:
    # 1, 2, 4: barycentre 7/3, l = 4/3, 1/3, 5/3, l_bar = 10/9, S_l = sqrt((4 + 49 + 25) / 81 / 2) = sqrt(39) / 9
    s = iso9283(np.array([1.0, 2.0, 4.0]))
    assert s.barycentre.tolist() == pytest.approx([7 / 3], abs=1e-15)
    assert s.l_bar == pytest.approx(10 / 9, abs=1e-15)
    assert s.s_l == pytest.approx(math.sqrt(39) / 9, abs=1e-15)
    assert s.rp == pytest.approx(10 / 9 + math.sqrt(39) / 3, abs=1e-14)
    # in 3D the distance is Euclidean: barycentre (0.5, 0.5, 0.5), one point at sqrt(0.75), three at sqrt(2.75)
    s3 = iso9283(np.array([[0.0, 0, 0], [2, 0, 0], [0, 2, 0], [0, 0, 2]]))
    near, far = math.sqrt(0.75), math.sqrt(2.75)
    l_bar = (near + 3 * far) / 4
    assert s3.barycentre.tolist() == pytest.approx([0.5, 0.5, 0.5], abs=1e-15)
    assert s3.l_bar == pytest.approx(l_bar, abs=1e-15)
    assert s3.s_l == pytest.approx(math.sqrt(((near - l_bar) ** 2 + 3 * (far - l_bar) ** 2) / 3), abs=1e-15)
    # equal points: no spread at all
    assert iso9283(np.array([3.0, 3.0])).rp == 0.0
    with pytest.raises(ValueError):
        iso9283(np.array([1.0]))


def hand_file(tmp_path: Path) -> Path:
    """Three runs of a DO pass of two steps and a PL pass of one... two steps; DO step 1's alpha spread is
    1 + 0.1 * (0, 1, 3) deg (the 1, 2, 4 shape above, scaled), every other step the same in every run."""
    rows = [HEADER]
    for run, (a1, b1) in enumerate(((1.0, 0.0), (1.1, 0.0), (1.3, 0.0))):
        rows += [f"DO,{run},{a1},{b1},1.875,1.875", f"DO,{run},2.0,0.0,3.75,3.75",
                 f"PL,{run},-1.0,0.0,-1.875,-1.875", f"PL,{run},-2.0,0.0,-3.75,-3.75"]
    return write(tmp_path, "\n".join(rows) + "\n")


def test_the_formulas_on_a_hand_made_file(tmp_path: Path) -> None:
    meas = read_measurements(hand_file(tmp_path), ROBOT)
    rep = repeatability(meas, ROBOT)
    assert rep.runs == ("0", "1", "2")
    assert [(p.motion, p.pass_number, p.step, p.lines) for p in rep.poses] == [
        ("DO", 1, 1, (2, 6, 10)), ("DO", 1, 2, (3, 7, 11)), ("PL", 1, 1, (4, 8, 12)), ("PL", 1, 2, (5, 9, 13))]
    first = rep.poses[0]
    assert first.angle_name == "alpha"
    assert first.angle.rp == pytest.approx(0.1 * (10 / 9 + math.sqrt(39) / 3), abs=1e-12)
    # the legs: y = |R B - A| - l0 at each run's pose, by the reference kinematics
    y = ik_lengths(ROBOT, np.array([1.0, 1.1, 1.3]), np.zeros(3)) - home_length(ROBOT)
    for leg in (0, 1):
        bar = y[:, leg].mean()
        dist = np.abs(y[:, leg] - bar)
        rp = dist.mean() + 3 * np.std(dist, ddof=1)
        assert first.legs[leg].rp == pytest.approx(rp, abs=1e-12)
        assert first.ap_mm[leg] == pytest.approx(abs(bar - 1.875), abs=1e-12)
    # a step every run attained alike: RP 0, AP the distance of that stroke from its command
    second = rep.poses[1]
    y2 = ik_lengths(ROBOT, 2.0, 0.0) - home_length(ROBOT)
    assert second.rp_mm.tolist() == [0.0, 0.0] and second.angle.rp == 0.0
    assert second.ap_mm.tolist() == pytest.approx(np.abs(y2 - 3.75).tolist(), abs=1e-12)
    # the summary: DO's worst RP is its first step (line 2), its mean RP half of it (the other step has none)
    do_l1, do_l2, do_alpha = rep.summary[:3]
    assert (do_l1.motion, do_l1.quantity, do_l1.unit, do_l1.poses) == ("DO", "l1", "mm", 2)
    assert do_l1.rp_max == first.legs[0].rp and do_l1.rp_line == 2
    assert do_l1.rp_mean == pytest.approx(first.legs[0].rp / 2, abs=1e-15)
    assert do_l1.ap_max == max(first.ap_mm[0], second.ap_mm[0])
    assert do_l1.ap_line == (2 if first.ap_mm[0] >= second.ap_mm[0] else 3)
    assert (do_alpha.quantity, do_alpha.unit, do_alpha.ap_mean, do_alpha.rp_line) == ("alpha", "deg", None, 2)
    pl = [r for r in rep.summary if r.motion == "PL"]
    assert [r.rp_max for r in pl] == [0.0, 0.0, 0.0]
    assert [(r.motion, r.quantity, r.poses) for r in rep.summary[-2:]] == [("all", "l1", 4), ("all", "l2", 4)]
    assert rep.summary[-2].rp_max == do_l1.rp_max and rep.summary[-1].rp_max == do_l2.rp_max
    text = repeatability_text(rep)
    assert "over 3 runs, 4 poses" in text
    assert f"DO     l1 (mm)                    2  {do_l1.ap_mean:>8.4f}" in text


def test_string_labels_and_runs_in_any_order_of_motions_group_alike(tmp_path: Path) -> None:
    rows = [HEADER, "DO,morning,1.0,0,1.875,1.875", "DO,morning,2.0,0,3.75,3.75", "PL,morning,-1.0,0,-1.875,-1.875",
            "PL,evening,-1.2,0,-1.875,-1.875", "DO,evening,1.2,0,1.875,1.875", "DO,evening,2.2,0,3.75,3.75"]
    meas = read_measurements(write(tmp_path, "\n".join(rows) + "\n"), ROBOT)
    rep = repeatability(meas, ROBOT)
    assert rep.runs == ("morning", "evening")
    assert [(p.motion, p.step, p.lines) for p in rep.poses] == [("DO", 1, (2, 6)), ("DO", 2, (3, 7)),
                                                                 ("PL", 1, (4, 5))]
    # two points 0.2 deg apart: l = 0.1, 0.1, S_l = 0, RP = 0.1
    assert [p.angle.rp for p in rep.poses] == pytest.approx([0.1, 0.1, 0.1], abs=1e-12)


def refusal(tmp_path: Path, rows: list[str]) -> InputError:
    meas = read_measurements(write(tmp_path, "\n".join([HEADER] + rows) + "\n"), ROBOT)
    with pytest.raises(InputError) as info:
        repeatability(meas, ROBOT)
    assert info.value.path == str(tmp_path / "runs.csv")
    return info.value


def test_a_command_that_differs_between_runs_is_located(tmp_path: Path) -> None:
    err = refusal(tmp_path, ["DO,0,1,0,1.875,1.875", "DO,0,2,0,3.75,3.75",
                             "DO,1,1,0,1.875,1.875", "DO,1,2,0,3.75,3.7"])
    assert (err.line, err.field) == (5, "l2_stroke_mm")
    assert "step 2 of the 1st DO pass of run '1' commands 3.7 mm" in err.message and "(line 3) 3.75 mm" in err.message


def test_a_pass_of_another_length_is_located(tmp_path: Path) -> None:
    err = refusal(tmp_path, ["DO,0,1,0,1.875,1.875", "DO,0,2,0,3.75,3.75", "DO,1,1,0,1.875,1.875"])
    assert (err.line, err.field) == (4, "run")
    assert "has 1 rows, the same pass of run '0' (line 2) has 2" in err.message


def test_a_pass_only_one_run_has_is_located(tmp_path: Path) -> None:
    extra = refusal(tmp_path, ["DO,0,1,0,1.875,1.875", "DO,1,1,0,1.875,1.875", "PL,1,-1,0,-1.875,-1.875"])
    assert (extra.line, extra.field) == (4, "run") and "1st PL pass of run '1' has no counterpart" in extra.message
    missing = refusal(tmp_path, ["DO,0,1,0,1.875,1.875", "PL,0,-1,0,-1.875,-1.875", "DO,1,1,0,1.875,1.875"])
    assert (missing.line, missing.field) == (4, "run")
    assert "run '1' (from this line) lacks the 1st PL pass that run '0' has at line 3" in missing.message


def test_one_run_is_refused(tmp_path: Path) -> None:
    err = refusal(tmp_path, ["DO,0,1,0,1.875,1.875", "DO,0,2,0,3.75,3.75"])
    assert (err.line, err.field) == (2, "run") and "at least 2 runs, found 1" in err.message


def test_pose_groups_follow_the_passes_of_each_motion(tmp_path: Path) -> None:
    # without a pass column the passes are inferred: two DO passes per run (the commands come back between them)
    rows = [HEADER]
    for run in (0, 1):
        rows += [f"DO,{run},1,0,1.875,1.875", f"DO,{run},2,0,3.75,3.75", f"DO,{run},1,0,1.875,1.875"]
    meas = read_measurements(write(tmp_path, "\n".join(rows) + "\n"), ROBOT)
    assert [(m, k, j, r) for m, k, j, r in pose_groups(meas)] == [("DO", 1, 1, [0, 3]), ("DO", 1, 2, [1, 4]),
                                                                   ("DO", 2, 1, [2, 5])]


# ------------------------------------------------------------------------------- simulated noise

NOISE_MM = 0.1
RUNS = 20


@pytest.fixture(scope="module")
def noisy(tmp_path_factory: pytest.TempPathFactory):
    sim = make_robot(ROBOT, 0, NOISE_MM)
    rows, row_runs = measure_runs(sim, 1, 0, RUNS)
    path = tmp_path_factory.mktemp("rep") / "runs.csv"
    path.write_text(to_csv(sim, rows, 1, 0, row_runs), encoding="utf-8")
    return repeatability(read_measurements(path, ROBOT), ROBOT)


def test_rp_of_gaussian_noise_is_where_theory_puts_it(noisy) -> None:
    """Per leg, y is the reached length plus Gaussian noise sigma: for n runs the distances to the barycentre are
    |N(0, sigma^2 (n - 1) / n)|, so l_bar ~ 0.80 sigma sqrt(19 / 20) = 0.78 sigma, S_l ~ 0.60 * 0.975 = 0.59 sigma
    and RP ~ 2.54 sigma. l_bar + 2 S_l (1.95), or 3 times the std of y (2.9 to 3.7), fall outside the band."""
    assert len(noisy.runs) == RUNS and len(noisy.poses) > 50
    for leg in (0, 1):
        l_bar = np.mean([p.legs[leg].l_bar for p in noisy.poses]) / NOISE_MM
        s_l = np.mean([p.legs[leg].s_l for p in noisy.poses]) / NOISE_MM
        rp = np.mean([p.rp_mm[leg] for p in noisy.poses]) / NOISE_MM
        assert 0.72 <= l_bar <= 0.84, l_bar
        assert 0.52 <= s_l <= 0.66, s_l
        assert 2.35 <= rp <= 2.75, rp
    everything = [r for r in noisy.summary if r.motion == "all"]
    assert [r.quantity for r in everything] == ["l1", "l2"]
    assert all(2.35 <= r.rp_mean / NOISE_MM <= 2.75 for r in everything)


def test_without_noise_every_run_attains_the_same_pose() -> None:
    sim = make_robot(ROBOT, 0, 0.0)
    rows, row_runs = measure_runs(sim, 1, 0, 2)
    assert rows[: len(rows) // 2] == rows[len(rows) // 2:]


def test_bidirectional_runs_give_a_3d_angle_rp_for_mix(tmp_path: Path) -> None:
    sim = make_robot(ROBOT, 0, bidirectional.DEFAULT_NOISE_MM)
    rows, row_runs = bidirectional.measure_bidirectional_runs(sim, 2, 0, 2)
    path = write(tmp_path, bidirectional.to_csv_bidirectional(sim, rows, 2, 0, row_runs))
    meas = read_measurements(path, ROBOT)
    rep = repeatability(meas, ROBOT)
    assert len(rep.poses) == len(rows) // 2
    mix = [p for p in rep.poses if p.motion == "MIX"]
    assert mix and {p.angle_name for p in mix} == {"alpha,beta,gamma"}
    p = mix[10]
    points = np.stack([meas.alpha_deg, meas.beta_deg, meas.gamma_deg], axis=1)[[meas.lines.index(x) for x in p.lines]]
    dist = np.linalg.norm(points - points.mean(axis=0), axis=1)
    assert p.angle.rp == pytest.approx(dist.mean() + 3 * np.std(dist, ddof=1), abs=1e-12)
    assert [r.motion for r in rep.summary if r.unit == "deg"] == ["DO", "PL", "IN", "EV", "MIX", "ADAB"]
    assert {p.angle_name for p in rep.poses if p.motion == "ADAB"} == {"gamma"}     # the servo's passes: gamma
