"""A narrow, sharp take-up (lost motion 0.2 mm, kappa 0.05: the play the data need is 0.1 mm wide): the widths come
from the data's lost motion, so the commands right after homing and after each reversal stay close.

With the former uniform grids (3, 5 or 8 widths up to 0.3-1 mm) the cross-validation picked a 0.2 mm play with a
gain near 0.5 here (the data barely tell the two apart), and the rods were 0.07-0.08 mm off at the first tick after
homing and up to 0.12 mm after a reversal; now 0.004-0.015 and at most 0.056 mm.
"""

from __future__ import annotations

import numpy as np
import pytest

from parr_codegen.calibration.fitting.actuator_fit import (
    MAX_PLAYS_PER_LEG,
    NARROW_LADDERS,
    OUTPUT_ORDERS,
    candidates,
    reversal_distances,
)
from parr_codegen.codegen.track import MAX_PLAYS
from parr_codegen.inputs.robot import load_robot
from narrow_helpers import narrow_fit, tick_errors

ROBOT = load_robot()


@pytest.fixture(scope="module")
def narrow(tmp_path_factory: pytest.TempPathFactory):
    sim, units, legs = narrow_fit(tmp_path_factory.mktemp("narrow"), ROBOT, seed=0, backlash_mm=0.2, kappa=0.05)
    return legs, tick_errors(sim, units, [leg.actuator for leg in legs])


def test_right_after_homing_and_reversals_the_rods_stay_close(narrow) -> None:
    _, errors = narrow
    assert len(errors) == 6
    for e in errors:
        assert e.after_homing_mm <= 0.03, e        # the former grid: 0.073 (l1), 0.082 (l2)
        assert e.after_reversal_mm <= 0.07, e      # the former grid: up to 0.124
        assert e.max_abs_mm <= 0.07 and e.rms_mm <= 0.03, e


def test_the_lost_motion_places_the_narrowest_plays(narrow) -> None:
    legs, _ = narrow
    for leg in legs:
        a = leg.actuator
        assert a.fit["lost_motion_mm"] == pytest.approx(0.2, abs=0.01), a.leg
        op = a.operator
        main = op.widths[int(np.argmax(op.weights))]
        assert main == pytest.approx(0.1, abs=0.005) and max(op.weights) > 0.8, (a.leg, op)
        assert op.gain < 0.15, (a.leg, op.gain)    # the rod barely moves right after a reversal, as the truth's


def test_candidates_end_their_ladder_at_half_the_lost_motion_and_fit_the_firmware() -> None:
    assert 2 * MAX_PLAYS_PER_LEG <= MAX_PLAYS
    u = np.array([0.0, 1.0, 2.0, 1.9, 1.5, 0.7, 0.0, 3.0])
    passes = np.zeros(u.size, dtype=int)
    d = reversal_distances(u, passes)
    assert np.isinf(d[:3]).all() and np.allclose(d[3:], [0.1, 0.5, 1.3, 2.0, 3.0])
    cands = candidates(0.3, d)
    assert len(cands) % len(OUTPUT_ORDERS) == 0
    for c in cands:
        assert 1 <= c.count <= MAX_PLAYS_PER_LEG and all(np.diff(c.widths) > 0), c
        ladder = c.widths[: c.ladder[0]]
        assert ladder[-1] == pytest.approx(0.15) and c.ladder in NARROW_LADDERS, c
        # a tail play is offered only when rows lie past the lost motion and inside its slack: here at 0.5 and
        # 1.3 mm, so no tail play narrower than 0.25 mm, and two rows (TAIL_ROWS) from 0.65 mm on
        assert all(w > 0.65 for w in c.widths[c.ladder[0]:]), c
    assert {c.ladder for c in cands} == set(NARROW_LADDERS)
    assert any(c.tail != (0, 0.0) for c in cands)
    assert min(c.widths[0] for c in cands) == pytest.approx(0.15 / 1.6 ** 4)
    assert candidates(0.0, d)[0].widths == (0.02,)     # no lost motion: the narrowest play allowed
