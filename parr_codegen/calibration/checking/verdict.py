"""Whether a recalibration changed what the robot is commanded by more than the two calibrations' uncertainty.

Why: every number of a new calibration differs from the shipped one's; the team must know whether the commands
differ by more than measurement noise and fitting allow. The rule, per band both calibrations carry (a paper
polynomial's motion and leg, an actuator model's exercise path and leg; fitting/uncertainty.py):

    delta(x) = correction_B(x) - correction_A(x)            on the band's grid (paper: the common domain)
    limit(x) = c sqrt(se_A(x)^2 + se_B(x)^2)                A and B are independent experiments
    c        = max over A, B of sqrt(p F(1 - 0.05 / K; p, dof))   Working-Hotelling over the grid, Bonferroni over
                                                             the K bands compared: 5 % false alarms in all

A band is "significant" when |delta| exceeds limit anywhere on its grid; the verdict is significant when any band
is. So two calibrations of one robot from independent runs are called different at most 5 % of the time, over
every motion and leg together, not 5 % per band.

When the firmware models differ (one calibration commands with the paper model, the other with an actuator model),
the commands differ by the model's whole correction along the cycles, which no band describes: the verdict is
significant, and says why. A calibration without bands (the bundled paper file, or one written with
--no-uncertainty) gets no verdict: the caller falls back to the tolerance gate and says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parr_codegen.calibration.checking.diff import cycle_deltas
from parr_codegen.calibration.virtual.cycles import TICK_HZ, firmware_model
from parr_codegen.inputs.calibration import BRANCHES, Calibration
from parr_codegen.inputs.robot import Robot
from parr_codegen.models.uncertainty import BAND_UNITS, Band, simultaneous_factor

FAMILY_ALPHA = 0.05


@dataclass(frozen=True)
class BandVerdict:
    model: str
    name: str
    leg: str
    x: float                  # where |delta| / limit peaks (deg or s)
    change_mm: float          # |delta| there
    limit_mm: float           # limit there
    largest_change_mm: float  # max |delta| over the grid
    factor: float             # c

    @property
    def significant(self) -> bool:
        return self.change_mm > self.limit_mm

    @property
    def label(self) -> str:
        return f"{self.name} {self.leg}"


@dataclass(frozen=True)
class Verdict:
    bands: tuple[BandVerdict, ...]
    reason: str = ""          # set when the verdict is decided without bands (models differ)
    unmatched: tuple[str, ...] = ()   # bands only one of the two files has: not judged, and said so

    @property
    def significant(self) -> bool:
        return bool(self.reason) or any(b.significant for b in self.bands)


def no_verdict_text(old: Calibration, new: Calibration, old_name: str, new_name: str) -> str:
    """Why there is no verdict: which of the two files carries no [uncertainty] bands (decide() returned None)."""
    missing = [name for name, cal in ((old_name, old), (new_name, new)) if cal.uncertainty is None]
    who = f"{missing[0]} carries no" if len(missing) == 1 else f"neither {missing[0]} nor {missing[1]} carries"
    return (f"no verdict against the uncertainty: {who} [uncertainty] bands (a schema-1 file such as the bundled "
            "paper calibration, or one written with --no-uncertainty): the tolerance gate decides")


def _paper_delta(old: Calibration, new: Calibration, a: Band, b: Band) -> tuple[np.ndarray, np.ndarray] | None:
    """(x, delta) of one polynomial on the union of both grids inside the common domain; None without one."""
    po, pn = old.get(a.name, a.leg), new.get(a.name, a.leg)
    lo, hi = max(po.domain_deg[0], pn.domain_deg[0]), min(po.domain_deg[1], pn.domain_deg[1])
    if lo > hi:
        return None
    x = np.unique(np.r_[a.grid, b.grid, lo, hi])          # the domain's ends too: changes and bands peak there
    x = x[(x >= lo) & (x <= hi)]
    return x, pn(pn.clamp(x)) - po(po.clamp(x))


def _judge(a: Band, b: Band, x: np.ndarray, delta: np.ndarray, factor: float) -> BandVerdict:
    limit = factor * np.sqrt(a.se_at(x) ** 2 + b.se_at(x) ** 2)
    ratio = np.abs(delta) / np.maximum(limit, 1e-12)
    k = int(np.argmax(ratio))
    return BandVerdict(a.model, a.name, a.leg, float(x[k]), float(abs(delta[k])), float(limit[k]),
                       float(np.max(np.abs(delta))), factor)


def decide(old: Calibration, new: Calibration, robot: Robot,
           deltas: dict[tuple[str, str], np.ndarray] | None = None) -> Verdict | None:
    """The verdict (module docstring), or None when either calibration has no bands. `deltas`: the per-tick changes
    along the cycles when the caller has them already (diff.cycle_deltas, CalibrationDiff.cycle_deltas)."""
    if old.uncertainty is None or new.uncertainty is None:
        return None
    if firmware_model(old) != firmware_model(new):
        return Verdict((), f"the firmware model changes ({firmware_model(old)} -> {firmware_model(new)}): the "
                           "commands change by a whole model's correction, which no band describes")
    pairs = [(a, new.uncertainty.band(a.model, a.name, a.leg)) for a in old.uncertainty.bands]
    unmatched = tuple(f"{a.model} {a.label}" for a, b in pairs if b is None) + tuple(
        f"{b.model} {b.label}" for b in new.uncertainty.bands if old.uncertainty.band(b.model, b.name, b.leg) is None)
    pairs = [(a, b) for a, b in pairs if b is not None]
    k = len(pairs)
    if deltas is None and any(a.model == "actuator" for a, _ in pairs):
        deltas = cycle_deltas(old, new, robot)
    out = []
    for a, b in pairs:
        factor = max(simultaneous_factor(a, k, FAMILY_ALPHA), simultaneous_factor(b, k, FAMILY_ALPHA))
        if a.model == "paper":
            found = _paper_delta(old, new, a, b)
            if found is None:
                continue
            x, delta = found
        else:
            assert deltas is not None
            full = deltas[(a.name, a.leg)]
            x = np.asarray(a.grid, float)
            delta = full[np.clip(np.rint(x * TICK_HZ).astype(int), 0, len(full) - 1)]
        out.append(_judge(a, b, x, delta, factor))
    return Verdict(tuple(out), unmatched=unmatched)


def verdict_text(v: Verdict, pulses_per_mm: float) -> str:
    lines = [f"verdict against the combined uncertainty of both calibrations (simultaneous, {FAMILY_ALPHA:.0%} false "
             "alarms over every band together; |delta| and limit where their ratio peaks on the band's grid):"]
    for b in v.bands:
        word = "significant" if b.significant else "within repeatability"
        lines.append(f"  {b.model:<8} {b.label:<12} {word:<21} |delta| {b.change_mm * 1000:8.1f} um "
                     f"({b.change_mm * pulses_per_mm:.2f} pulses) vs limit {b.limit_mm * 1000:7.1f} um at "
                     f"{b.x:.3f} {BAND_UNITS[b.model]} (largest |delta| on the grid {b.largest_change_mm * 1000:.1f} um, "
                     f"c = {b.factor:.2f})")
    if any(b.model == "actuator" for b in v.bands):
        lines.append("  (actuator bands cover the settled branches: the take-up right after each reversal, where "
                     "the per-tick figures above peak, has no band and is not judged)")
    if v.unmatched:
        lines.append(f"  not judged (a band only one file has): {', '.join(v.unmatched)}")
    if v.reason:
        lines.append(f"  significant: {v.reason}")
    lines.append("verdict: " + ("SIGNIFICANT change: regenerate the firmware" if v.significant else
                                "no significant change: the change is within repeatability"))
    return "\n".join(lines) + "\n"
