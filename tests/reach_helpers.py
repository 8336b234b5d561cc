"""Shared by the reach tests: is a status PARR_OUT_OF_REACH exactly where the exact command leaves the actuators'
reach, up to the proven bound?

The C's test is on the integers it would write, so near the window's edge (within the bound, and the window's
rounding to the length format) either status is right; anywhere else only one is.
"""

from __future__ import annotations

import numpy as np

from parr_codegen.api import WRITTEN, Status
from parr_codegen.fixedpoint.design import Lowered


def reach_classes(exact_mm: np.ndarray, low: Lowered, bound_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """(surely inside, surely outside) per row of exact commands (n, 2) in mm, given the proven bound."""
    lsb = 2.0**-low.length_frac
    lo, hi = low.reach_q[0] * lsb, low.reach_q[1] * lsb
    margin = bound_mm + lsb
    inside = np.all((exact_mm >= lo + margin) & (exact_mm <= hi - margin), axis=1)
    outside = np.any((exact_mm < lo - margin) | (exact_mm > hi + margin), axis=1)
    return inside, outside


def assert_reach_exact(status: np.ndarray, out: np.ndarray, prior: np.ndarray, exact_mm: np.ndarray,
                       low: Lowered, bound_mm: float, where: str, expect_both: bool = True) -> tuple[int, int]:
    """The status follows the exact command's reach; a refused call left len untouched; a written length lies in
    the window. Returns (inside, outside) counts; with expect_both, both must occur (the check is not vacuous)."""
    inside, outside = reach_classes(exact_mm, low, bound_mm)
    refused = status == Status.OUT_OF_REACH
    written = np.isin(status, [int(s) for s in WRITTEN])
    wrong_in = np.flatnonzero(inside & ~written)
    wrong_out = np.flatnonzero(outside & ~refused)
    assert wrong_in.size == 0, f"{where}: {wrong_in.size} commands inside the reach not written, first row {wrong_in[0]}"
    assert wrong_out.size == 0, f"{where}: {wrong_out.size} commands beyond the reach not refused, first {wrong_out[0]}"
    assert np.all(out[refused] == np.asarray(prior).reshape(-1, 2)[refused]), f"{where}: a refused call wrote len"
    assert np.all((out[written] >= low.reach_q[0]) & (out[written] <= low.reach_q[1])), \
        f"{where}: a written length lies outside the reach"
    if expect_both:
        assert inside.any() and outside.any(), f"{where}: the poses do not test both sides of the reach"
    return int(inside.sum()), int(outside.sum())
