"""The bands of the corrections: the pass bootstrap's rules, and coverage of a known truth on simulated robots.

Coverage is measured against each band's estimand, the same model fitted to the same protocol without noise (a
confidence band is a statement about the fitted model, not about the physics outside it), and for the paper
model also against the simulator's injected correction itself."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from numpy.polynomial import Polynomial

from parr_codegen.calibration.fitting import uncertainty as unc
from parr_codegen.calibration.fitting.actuator_fit import features, reached_strokes, reversal_distances
from parr_codegen.calibration.fitting.calibrate import CalibrateOptions, all_fits
from parr_codegen.calibration.fitting.models import paper_rows
from parr_codegen.calibration.virtual.cycles import PATHS, TICK_HZ
from parr_codegen.inputs.calibration import MOTIONS
from parr_codegen.models.uncertainty import BAND_NAMES
from tests.calibration.uncertainty_helpers import ROBOT, calibrated, measurements

SEEDS = range(6)


def test_a_replicate_draws_whole_passes_and_keeps_each_motions_count() -> None:
    passes = np.repeat(np.arange(6), [3, 4, 5, 3, 4, 5])
    motions = ["DO"] * 12 + ["IN"] * 12
    strata = unc.strata_of(passes, motions)
    assert {m: list(ids) for m, ids in strata.items()} == {"DO": [0, 1, 2], "IN": [3, 4, 5]}
    rng = np.random.default_rng(1)
    sizes = np.bincount(passes)
    seen_repeat = False
    for _ in range(50):
        rows = unc.resample_passes(rng, passes, strata)
        counts = np.bincount(passes[rows], minlength=6)
        multiplicity = counts / sizes
        assert np.all(multiplicity == np.round(multiplicity))           # whole passes only, never single rows
        assert multiplicity[:3].sum() == 3 and multiplicity[3:].sum() == 3   # each motion keeps its 3 passes
        seen_repeat |= bool(multiplicity.max() > 1)
    assert seen_repeat                                                    # with replacement


def test_cluster_spread_corrects_the_bootstraps_underestimate() -> None:
    curves = np.array([[0.0, 1.0], [2.0, 3.0], [4.0, 5.0]])
    plain = np.std(curves, axis=0, ddof=1)
    assert np.allclose(unc.cluster_spread(curves, 1.5), plain * np.sqrt(1.5))
    assert unc.strata_inflation({"DO": np.arange(2), "IN": np.arange(4)}) == pytest.approx(2.0)
    assert unc.strata_inflation({"DO": np.arange(1)}) == 1.0     # a single pass tells no spread


def test_the_bands_are_deterministic() -> None:
    _, meas, res = calibrated(0, "paper")
    again = unc.estimate(meas, paper_rows(meas)[0], res.result.fits, (), ROBOT)
    assert again == res.result.calibration.uncertainty


def _paper_coverage() -> tuple[float, float]:
    estimand = truth = total = 0
    for seed in SEEDS:
        sim, meas, res = calibrated(seed, "paper")
        clean = all_fits(measurements(replace(sim, noise_mm=0.0), "paper"), ROBOT, CalibrateOptions())
        u = res.result.calibration.uncertainty
        for fit in res.result.fits:
            fit0 = next(f for f in clean if f.motion == fit.motion and f.branches == fit.branches)
            for leg in fit.branches:
                band = u.band("paper", fit.motion, leg)
                x = np.asarray(band.grid)
                hw = band.half_width_mm(u.confidence)
                model = fit.chosen(x)
                target = Polynomial.fit(fit0.theta, fit0.error, fit.chosen.order)(x)
                injected = sim.true_error(fit.motion, int(leg[1]) - 1, x)
                estimand += int(np.sum(np.abs(model - target) <= hw))
                truth += int(np.sum(np.abs(model - injected) <= hw))
                total += x.size
    return estimand / total, truth / total


def test_paper_bands_cover_their_estimand_at_90_to_99_percent_of_the_grid_points() -> None:
    estimand, truth = _paper_coverage()
    assert 0.90 <= estimand <= 0.99, estimand
    # the injected correction differs from the estimand by the paper model's own error (DO/PL rows are measured
    # off their axis, both legs share one polynomial there), which a band of the fit's uncertainty does not hold:
    # it covers less of the truth, though not much less at this noise (measured: 89.5 % against 97.2 %)
    assert 0.85 <= truth < estimand, (truth, estimand)


def test_actuator_bands_cover_their_estimand_at_90_to_99_percent_of_the_grid_points() -> None:
    inside = total = 0
    points = unc.cycle_points(ROBOT)
    for seed in SEEDS:
        sim, meas, res = calibrated(seed, "bidirectional")
        clean = measurements(replace(sim, noise_mm=0.0), "bidirectional")
        y0 = reached_strokes(clean, ROBOT)
        u = res.result.calibration.uncertainty
        for i, leg in enumerate(res.legs):
            act = leg.actuator
            leg0 = replace(leg, u=clean.stroke_mm[:, i], y=y0[:, i], passes=clean.pass_ids())
            phi0 = features(leg0.u, leg0.passes, act.operator.widths, act.operator.home_from)
            target = unc._refit(leg0, phi0, np.arange(y0.shape[0]))
            for pts in points:
                band = u.band("actuator", pts.name, leg.leg)
                hw = band.half_width_mm(u.confidence)
                at = np.searchsorted(pts.ticks, np.rint(np.asarray(band.grid) * TICK_HZ).astype(int))
                delta = act.commands(pts.needed[:, i])[at] - target.commands(pts.needed[:, i])[at]
                inside += int(np.sum(np.abs(delta) <= hw))
                total += hw.size
    assert 0.90 <= inside / total <= 0.99, inside / total


def test_a_noisier_experiment_has_wider_bands() -> None:
    quiet = calibrated(0, "paper", noise_mm=0.04)[2].result.calibration.uncertainty
    noisy = calibrated(0, "paper", noise_mm=0.16)[2].result.calibration.uncertainty
    for a, b in zip(quiet.bands, noisy.bands):
        ratio = max(b.se_mm) / max(a.se_mm)
        assert 2.5 < ratio < 6.0, (a.label, ratio)      # se scales with the noise: 4x in theory


def test_band_names_are_the_motions_and_the_exercise_paths() -> None:
    assert BAND_NAMES == {"paper": MOTIONS, "actuator": PATHS}


def test_reversal_distances_count_from_home_or_from_the_first_turn() -> None:
    y = np.array([0.5, 1.0, 2.0, 1.5, 0.5, 0.5, 1.0])
    one_pass = np.zeros(y.size, dtype=int)
    assert reversal_distances(y, one_pass, from_home=True).tolist() == [0.5, 1.0, 2.0, 0.5, 1.5, 1.5, 0.5]
    assert reversal_distances(y, one_pass).tolist() == [np.inf] * 3 + [0.5, 1.5, 1.5, 0.5]   # the fit's reading


def test_actuator_bands_leave_out_the_take_up_after_each_reversal() -> None:
    _, _, res = calibrated(0, "bidirectional")
    u = res.result.calibration.uncertainty
    points = {p.name: p for p in unc.cycle_points(ROBOT)}
    for i, leg in enumerate(res.legs):
        reach = 2 * unc.SETTLE_MARGIN * max(leg.actuator.operator.inverse().widths)
        for name, pts in points.items():
            band = u.band("actuator", name, leg.leg)
            ticks = np.rint(np.asarray(band.grid) * TICK_HZ).astype(int)
            travel = reversal_distances(pts.needed[:, i], np.zeros(len(pts.ticks), dtype=int),
                                        from_home=True)[np.searchsorted(pts.ticks, ticks)]
            assert np.all(travel >= reach)                          # only settled points carry a band
            assert 0.5 < len(band.grid) / pts.grid_ticks.size < 1.0   # and most of the path is settled, not all


def test_more_passes_narrow_the_bands_as_one_over_sqrt() -> None:
    few = calibrated(4, "paper")[2].result.calibration.uncertainty
    many = calibrated(4, "paper", passes=12)[2].result.calibration.uncertainty
    for a, b in zip(few.bands, many.bands):
        ratio = max(a.se_mm) / max(b.se_mm)
        assert 1.6 < ratio < 2.5, (a.label, ratio)       # 4x the passes: half the se in theory
