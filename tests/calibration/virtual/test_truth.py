"""The simulated actuator with memory: gradual take-up after a reversal, rate independence, and not a PI model."""

from __future__ import annotations

import numpy as np

from parr_codegen.calibration.fitting.actuator_fit import features, fit, predict
from parr_codegen.calibration.virtual.truth import TakeUpActuator

UNIT = TakeUpActuator(homing_mm=0.0, gain=0.0, bow_mm=0.0, backlash_mm=0.8, kappa=0.2, lead_mm=0.0)


def reversal(step: float) -> tuple[np.ndarray, np.ndarray]:
    up = np.arange(0.0, 10.0 + step / 2, step)
    down = np.arange(10.0 - step, 7.0 - step / 2, -step)
    u = np.concatenate([up, down])
    return u, UNIT.reached(u)


def test_after_a_reversal_the_slack_is_taken_up_gradually_over_several_tenths_of_a_mm() -> None:
    u, y = reversal(0.01)
    back = u <= 10.0
    back[: np.argmax(u)] = False
    moved = 10.0 - u[back]
    lag = (y[np.argmax(u)] - y[back])         # how far the rod came back
    slope = np.gradient(lag, moved)
    # at first the rod barely moves, then its speed rises smoothly to the command's
    assert slope[1] < 0.05 and slope[-1] > 0.99
    start, end = moved[np.argmax(slope > 0.1)], moved[np.argmax(slope > 0.9)]
    assert end - start > 0.3                # not one sharp dead-band edge: a tail of several play widths
    assert abs((moved[-1] - lag[-1]) - UNIT.backlash_mm) < 1e-3   # the whole lost motion, once taken up


def test_the_law_is_rate_independent() -> None:
    """The same path sampled every 0.5 mm or every 0.01 mm reaches the same strokes at the common points."""
    coarse = np.array([0.0, 0.5, 3.0, 10.0, 9.5, 8.0, 8.6, 7.0])
    fine = [np.array([0.0])]
    for a, b in zip(coarse, coarse[1:]):
        fine.append(np.linspace(a, b, int(round(abs(b - a) / 0.01)) + 1)[1:])
    marks = np.cumsum([0] + [len(f) for f in fine[1:]])
    fine_u = np.concatenate(fine)
    assert np.max(np.abs(UNIT.reached(fine_u)[marks] - UNIT.reached(coarse))) < 1e-9


def test_the_truth_is_not_a_prandtl_ishlinskii_operator() -> None:
    """Noise-free data from the truth: even the richest candidate grid leaves a residual, so the fit is an
    approximation of physics it does not assume, not a recovery of its own model."""
    rng = np.random.default_rng(0)
    u = np.concatenate([[0.0], np.cumsum(rng.choice([-1, 1], 300) * rng.uniform(0.05, 1.5, 300))])[1:]
    y = UNIT.reached(u)
    passes = np.zeros(u.size, dtype=int)
    phi = features(u, passes, tuple(np.linspace(0.1, 1.0, 8)), "below")
    theta, a = fit(phi, y, 1)
    resid = y - predict(phi, theta, a)
    assert 1e-3 < np.sqrt(np.mean(resid ** 2)) < 0.05
