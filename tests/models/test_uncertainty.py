"""The factors a band's confidence statements use."""

from __future__ import annotations

import pytest

from parr_codegen.models.uncertainty import Band, simultaneous_factor, t_factor


def _band(p: int = 3, dof: int = 57) -> Band:
    return Band("paper", "DO", "l1", (0.0, 1.0), (0.01, 0.02), p, dof + p, 3, dof, 0.05)


def test_pointwise_half_width_is_t_times_se() -> None:
    band = _band()
    assert t_factor(57, 0.95) == pytest.approx(2.0025, abs=1e-3)
    assert band.half_width_mm(0.95).tolist() == pytest.approx([0.01 * t_factor(57, 0.95), 0.02 * t_factor(57, 0.95)])


def test_simultaneous_factor_exceeds_pointwise_and_grows_with_the_bands() -> None:
    band = _band()
    one, many = simultaneous_factor(band, 1, 0.05), simultaneous_factor(band, 14, 0.05)
    assert t_factor(band.dof, 0.95) < one < many
    assert one == pytest.approx(2.881, abs=0.002)   # sqrt(3 F(0.95; 3, 57)) = sqrt(3 x 2.766)


def test_se_between_grid_points_is_interpolated() -> None:
    assert _band().se_at([0.5])[0] == pytest.approx(0.015)
