"""The simulated AD/AB servo and the bidirectional protocol's ADAB passes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from parr_codegen.calibration.virtual import bidirectional
from parr_codegen.calibration.virtual.bidirectional import (
    ADAB_AMPLITUDE_DEG,
    adab_commands,
    measure_bidirectional,
    to_csv_bidirectional,
)
from parr_codegen.calibration.virtual.servo_truth import servo_gear
from parr_codegen.calibration.virtual.simulate import make_robot
from parr_codegen.inputs.calibration import MOTIONS
from parr_codegen.inputs.robot import load_robot

ROBOT = load_robot()


@pytest.mark.parametrize("home", ["below", "above"])
def test_the_servo_is_at_zero_at_home_and_loses_motion_against_its_homing(home: str) -> None:
    gear = servo_gear(0, home)
    sign = 1.0 if home == "below" else -1.0       # the direction whose slack homing took up
    with_slack = gear.reached(np.array([0.0, sign * 0.1]))
    against = gear.reached(np.array([0.0, -sign * 0.1]))
    assert with_slack[0] == 0.0 and against[0] == 0.0
    assert abs(with_slack[1]) > 0.09 and abs(against[1]) < 0.02      # 0.1 deg into a 0.33 deg lost motion
    loop = gear.reached(sign * np.r_[np.linspace(0, 10, 50), np.linspace(10, 0, 50)])   # out and back home
    assert loop[-1] * sign > 0 and 0.8 * gear.lost_deg < abs(loop[-1]) < 1.2 * gear.lost_deg     # lags behind


def test_each_seed_has_its_own_servo_within_the_documented_ranges() -> None:
    gears = [servo_gear(s) for s in range(6)]
    assert len({g.lost_deg for g in gears}) == 6
    for g in gears:
        assert 0.01 <= abs(g.gain) <= 0.03 and abs(g.bow_deg) <= 0.05 and 0.2 <= g.lost_deg <= 0.5
    assert servo_gear(3) == servo_gear(3)


def test_adab_passes_swing_gamma_alone_through_the_servo() -> None:
    out = adab_commands(1)
    assert out[:5].tolist() == [0.05, 0.1, 0.2, 0.4, 0.8] and out.max() == ADAB_AMPLITUDE_DEG
    assert out.min() == -ADAB_AMPLITUDE_DEG and out[-1] == 0.0 and adab_commands(-1).tolist() == (-out).tolist()
    rows = measure_bidirectional(make_robot(ROBOT, 0, 0.03))
    adab = [r for r in rows if r[0] == "ADAB"]
    assert len(adab) == 2 * out.size and {r[1] for r in adab} == {11, 12}
    assert max(abs(r[2]) for r in adab) < 0.5 and max(abs(r[3]) for r in adab) < 0.5     # alpha, beta ~ 0
    servo = np.array([r[7] for r in adab])
    gamma = np.array([r[4] for r in adab])
    assert 0.1 < np.max(np.abs(gamma - servo)) < 1.0                 # gain error and lost motion show
    mix = [r for r in rows if r[0] == "MIX"]
    assert all(r[7] is not None for r in mix) and any(r[4] != r[7] for r in mix)


def test_the_single_axis_rows_do_not_depend_on_the_servo(monkeypatch: pytest.MonkeyPatch) -> None:
    sim = make_robot(ROBOT, 1, 0.03)
    before = measure_bidirectional(sim)
    other = dataclasses.replace(servo_gear(1), gain=0.05, lost_deg=0.9)
    monkeypatch.setattr(bidirectional, "servo_truth", lambda _sim: other)
    after = measure_bidirectional(sim)
    single = [r for r in before if r[0] in MOTIONS]
    assert single == [r for r in after if r[0] in MOTIONS]
    assert all(r[4] == 0.0 and r[7] is None for r in single)          # the servo stayed homed: no servo_deg
    assert [r for r in before if r[0] == "ADAB"] != [r for r in after if r[0] == "ADAB"]


def test_the_file_names_the_servo_truth_and_leaves_its_cell_empty_in_single_axis_rows() -> None:
    sim = make_robot(ROBOT, 0, 0.03, home_from="above")
    text = to_csv_bidirectional(sim, measure_bidirectional(sim), 2)
    assert "# servo (homed from above): gain" in text and "lost motion" in text
    do = next(line for line in text.splitlines() if line.startswith("DO,"))
    assert do.split(",")[5] == ""
