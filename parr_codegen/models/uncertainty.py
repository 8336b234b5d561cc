"""The uncertainty of a calibration's commanded corrections, as the calibration file stores it.

A layer below inputs/ (which reads it from the file), calibration/ (which estimates it, fitting/uncertainty.py)
and the diff and report (which decide and draw from it), so that none imports another to get it.

A Band holds, for one leg and one motion (paper polynomial, x = angle in deg) or one exercise path (actuator
model, x = time from home in s), the standard error se(x) of the commanded correction on a grid, and the counts a
confidence statement needs: parameters p, points n and passes G. From them:

    pointwise half-width (confidence c)   t(1/2 + c/2, n - p) se(x)
    simultaneous over K bands (level a)   sqrt(p F(1 - a/K; p, n - p)) se(x)    Working-Hotelling, Bonferroni over K
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

#: the models a band can belong to, and the unit of its grid
BAND_UNITS = {"paper": "deg", "actuator": "s"}
#: what a band of each model is named after: a paper polynomial's motion, an exercise path of cycles.py (a test
#: holds these equal to inputs.calibration.MOTIONS and cycles.PATHS)
BAND_NAMES = {"paper": ("DO", "PL", "IN", "EV"), "actuator": ("DO/PL", "IN/EV", "combined")}


@dataclass(frozen=True)
class Band:
    model: str                     # "paper" or "actuator"
    name: str                      # motion (DO, PL, IN, EV) or exercise path (DO/PL, IN/EV, combined)
    leg: str                       # l1 or l2
    grid: tuple[float, ...]        # deg (paper) or s from home (actuator)
    se_mm: tuple[float, ...]
    parameters: int
    points: int
    passes: int
    dof: int                       # degrees of freedom of se: n - p (least squares), sum of G_h - 1 (pass bootstrap)
    residual_std_mm: float         # sigma of one row about the fit: with se, the prediction band of a new row
    se_fit_max_mm: float = 0.0     # largest least-squares se (paper; 0 for the actuator model)
    se_bootstrap_max_mm: float = 0.0

    def half_width_mm(self, confidence: float) -> np.ndarray:
        return t_factor(self.dof, confidence) * np.asarray(self.se_mm, float)

    def se_at(self, x: np.ndarray) -> np.ndarray:
        """se at other grid points (linear between the stored ones, held beyond them)."""
        return np.interp(np.asarray(x, float), np.asarray(self.grid, float), np.asarray(self.se_mm, float))

    @property
    def label(self) -> str:
        return f"{self.name} {self.leg}"


@dataclass(frozen=True)
class Uncertainty:
    confidence: float
    seed: int
    replicates: dict[str, int]
    method: str
    bands: tuple[Band, ...] = field(default=())

    def band(self, model: str, name: str, leg: str) -> Band | None:
        return next((b for b in self.bands if (b.model, b.name, b.leg) == (model, name, leg)), None)


def t_factor(dof: int, confidence: float) -> float:
    """t(1/2 + c/2, dof): a pointwise half-width is this times se."""
    return float(stats.t.ppf(0.5 + confidence / 2, max(dof, 1)))


def simultaneous_factor(band: Band, bands: int, alpha: float) -> float:
    """sqrt(p F(1 - alpha / K; p, n - p)): every grid point of K bands at once at familywise level alpha."""
    return float(math.sqrt(band.parameters * stats.f.ppf(1 - alpha / max(bands, 1), band.parameters, band.dof)))
