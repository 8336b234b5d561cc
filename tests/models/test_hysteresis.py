"""The PI actuator model: play operator semantics, and an inverse that is exact along any command sequence."""

import numpy as np
import pytest

from parr_codegen.models.hysteresis import ActuatorHysteresis, HysteresisError, PIOperator, play


def random_operator(rng: np.random.Generator, home_from: str) -> PIOperator:
    n = int(rng.integers(1, 8))
    widths = tuple(float(w) for w in np.sort(rng.uniform(0.02, 1.5, n)))
    weights = tuple(float(w) for w in rng.uniform(0.0, 0.5, n))
    return PIOperator(float(rng.uniform(0.5, 1.2)), widths, weights, home_from)  # type: ignore[arg-type]


def walk(rng: np.random.Generator, n: int = 400) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(rng.normal(0.0, 0.4, n))])


def test_play_lags_by_its_width_and_holds_inside_the_dead_band() -> None:
    u = np.array([0.0, 1.0, 2.0, 1.5, 1.0, 0.0])
    assert play(0.5, u, -0.5).tolist() == [-0.5, 0.5, 1.5, 1.5, 1.5, 0.5]


@pytest.mark.parametrize("home_from", ["below", "above"])
def test_inverse_is_exact_along_random_sequences(home_from: str) -> None:
    rng = np.random.default_rng(7)
    for _ in range(20):
        op = random_operator(rng, home_from)
        u = walk(rng)
        assert np.max(np.abs(op.inverse()(op(u)) - u)) < 1e-11
        assert np.max(np.abs(op(op.inverse()(op(u))) - op(u))) < 1e-11


def test_inverse_of_inverse_is_the_operator() -> None:
    op = PIOperator(0.9, (0.1, 0.4, 0.9), (0.2, 0.05, 0.3), "above")
    back = op.inverse().inverse()
    assert back.gain == pytest.approx(op.gain)
    assert np.allclose(back.widths, op.widths) and np.allclose(back.weights, op.weights)


def test_commands_make_the_rod_follow_the_target() -> None:
    op = PIOperator(0.97, (0.05, 0.2, 0.5), (0.1, 0.2, 0.3), "below")
    act = ActuatorHysteresis("l1", op, (0.002, 1.01, 0.3), (-20.0, 20.0), (-20.0, 20.0))
    y = 12.0 * np.sin(np.linspace(0, 4 * np.pi, 500))
    assert np.max(np.abs(act.reached(act.commands(y)) - y)) < 1e-9


@pytest.mark.parametrize("kwargs", [dict(gain=0.0), dict(widths=(0.3, 0.1)), dict(widths=(0.0, 0.1)),
                                    dict(weights=(0.1,)), dict(home_from="left")])
def test_invalid_operators_are_refused(kwargs: dict) -> None:
    base = dict(gain=1.0, widths=(0.1, 0.3), weights=(0.1, 0.2), home_from="below")
    with pytest.raises(HysteresisError):
        PIOperator(**{**base, **kwargs})


def test_h_inverse_refuses_a_stroke_outside_its_bracket() -> None:
    act = ActuatorHysteresis("l2", PIOperator(1.0, (), ()), (1.0, 0.0))
    with pytest.raises(HysteresisError):
        act.h_inverse(5.0, (-1.0, 1.0))
