"""Identification of the PI actuator model: recovery of a known model, the home state, the selection, the file."""

from __future__ import annotations

import numpy as np
import pytest

from parr_codegen.calibration.fitting.actuator_fit import (
    DEFAULT_HOME,
    GAIN_MIN,
    Candidate,
    choose_home,
    features,
    fit,
    identify,
    output_poly,
    predict,
)
from parr_codegen.models.hysteresis import ActuatorHysteresis, PIOperator
from parr_codegen.calibration.measurements import read_measurements
from parr_codegen.errors import InputError
from parr_codegen.inputs.robot import load_robot


def passes_of_walks(rng: np.random.Generator, n_passes: int = 6, steps: int = 50) -> tuple[np.ndarray, np.ndarray]:
    us, ids = [], []
    for p in range(n_passes):
        us.append(np.cumsum(rng.choice([-1.0, 1.0]) * rng.uniform(0.05, 2.0, steps) * rng.choice([-1, 1], steps, p=[0.3, 0.7])))
        ids.append(np.full(steps, p))
    return np.concatenate(us), np.concatenate(ids)


@pytest.mark.parametrize("home", ["below", "above"])
def test_recovers_a_model_of_its_own_class_exactly(home: str) -> None:
    rng = np.random.default_rng(3)
    u, passes = passes_of_walks(rng)
    cand = Candidate(tuple(0.8 * (j + 1) / 5 for j in range(5)), 2)
    true = ActuatorHysteresis("l1", PIOperator(0.1, cand.widths, (0.0, 0.5, 0.3, 0.0, 0.1), home),  # type: ignore[arg-type]
                              (2e-4, 1.0, 0.15))
    y = np.concatenate([true.reached(u[passes == p]) for p in np.unique(passes)])
    theta, a = fit(features(u, passes, cand.widths, home), y, cand.order)
    assert theta[0] == pytest.approx(0.1, abs=1e-6)
    assert np.allclose(theta[1:], (0.0, 0.5, 0.3, 0.0, 0.1), atol=1e-6)
    assert np.allclose(output_poly(a), true.output_poly, atol=1e-8)
    wrong = "above" if home == "below" else "below"
    ssr = {h: float(np.sum((y - predict(features(u, passes, cand.widths, h), *fit(features(u, passes, cand.widths, h),
                                                                                    y, 2))) ** 2)) for h in (home, wrong)}
    assert choose_home(ssr, u.size - cand.parameters) == home


def test_gain_never_falls_below_its_bound() -> None:
    rng = np.random.default_rng(4)
    u, passes = passes_of_walks(rng)
    cand = Candidate((0.2, 0.4, 0.6), 1)
    y = np.concatenate([PIOperator(0.0 + 1e-9, cand.widths, (0.4, 0.3, 0.3))(u[passes == p]) for p in np.unique(passes)])
    theta, _ = fit(features(u, passes, cand.widths, "below"), y, 1)
    assert theta[0] >= GAIN_MIN and np.all(theta[1:] >= 0)


def test_an_unidentifiable_home_state_falls_back_to_the_default() -> None:
    assert choose_home({"below": 1.0, "above": 1.0 + 1e-6}, 100) == DEFAULT_HOME
    assert choose_home({"below": 1.0, "above": 0.5}, 100) == "above"


def test_cross_validation_needs_two_passes(tmp_path) -> None:
    path = tmp_path / "one.csv"
    path.write_text("motion,pass,alpha_deg,beta_deg,gamma_deg,l1_stroke_mm,l2_stroke_mm\n"
                    "MIX,1,1.0,1.0,0.5,1.0,2.0\nMIX,1,2.0,-1.0,0.5,3.0,-1.0\n")
    robot = load_robot()
    with pytest.raises(InputError, match="at least 2 passes") as exc:
        identify(read_measurements(path, robot), robot)
    assert exc.value.line == 3 and exc.value.field == "pass"


def test_cross_validation_chooses_its_minimum(bidirectional_calibration) -> None:
    """Each leg's candidates are the ones candidates() builds from the data's lost motion and reversal distances,
    in that order; the chosen structure is the one with the smallest pooled CV RMS, ties going to the fewer
    parameters, then to the first in that order (narrow ladder, tail, order of h)."""
    from parr_codegen.calibration.fitting.actuator_fit import (
        candidates,
        lost_motion,
        reached_strokes,
        reversal_distances,
    )
    from parr_codegen.inputs.calibration import load_calibration
    robot = load_robot()
    meas = read_measurements(bidirectional_calibration[0], robot)
    y = reached_strokes(meas, robot)
    for leg, a in enumerate(load_calibration(bidirectional_calibration[1]).actuators):
        u, passes = meas.stroke_mm[:, leg], meas.pass_ids()
        assert a.fit["lost_motion_mm"] == lost_motion(u, y[:, leg], passes)
        cands = candidates(a.fit["lost_motion_mm"], reversal_distances(u, passes))
        table = a.fit["candidates"]
        assert [(tuple(t["widths_mm"]), t["output_order"]) for t in table] == [(c.widths, c.order) for c in cands]
        best = min(range(len(table)), key=lambda i: (table[i]["cv_rms_mm"], cands[i].parameters, i))
        assert (a.operator.widths, len(a.output_poly) - 1) == (cands[best].widths, cands[best].order), a.leg
        assert a.fit["cv_rms_pooled_mm"] == table[best]["cv_rms_mm"] == min(t["cv_rms_mm"] for t in table)
        # every structure appears once per order of h: no duplicate for the tie rule to split
        assert len({c.widths for c in cands}) * len({c.order for c in cands}) == len(cands)
