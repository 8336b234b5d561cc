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
    cand = Candidate(5, 0.8, 2)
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
    cand = Candidate(3, 0.6, 1)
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
    """Each leg's chosen structure is the candidate with the smallest pooled CV RMS; ties go to the fewer
    parameters, then to the first in the grid's order (widths count, max width, order of h)."""
    from parr_codegen.calibration.fitting.actuator_fit import MAX_WIDTHS_MM, OUTPUT_ORDERS, WIDTH_COUNTS
    from parr_codegen.inputs.calibration import load_calibration
    grid = [(c, w, o) for c in WIDTH_COUNTS for w in MAX_WIDTHS_MM for o in OUTPUT_ORDERS]
    for a in load_calibration(bidirectional_calibration[1]).actuators:
        table = a.fit["candidates"]
        assert [(t["n_widths"], t["max_width_mm"], t["output_order"]) for t in table] == grid
        best = min(range(len(table)), key=lambda i: (table[i]["cv_rms_mm"],
                                                      Candidate(*grid[i]).parameters, i))
        chosen = (a.fit["n_widths"], a.fit["max_width_mm"], a.fit["output_order"])
        assert chosen == grid[best], (a.leg, chosen, grid[best])
        assert a.fit["cv_rms_pooled_mm"] == table[best]["cv_rms_mm"] == min(t["cv_rms_mm"] for t in table)
