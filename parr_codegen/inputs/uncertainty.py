"""The optional `[uncertainty]` table of a calibration file: the bands of its commanded corrections.

Why a module of its own: the one place that knows the keys, for `calibrate` (which writes them) and `diff`,
`validate` and the report (which read them). A file without the table (the bundled paper calibration, or any file
written before the bands existed) is a calibration without uncertainty data, and `diff` says so. Every error
names the file, the line and the key (`uncertainty.band[2].se_mm`), as for the rest of the calibration file.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from parr_codegen.inputs.tomlio import TableReader
from parr_codegen.models.uncertainty import BAND_NAMES, BAND_UNITS, Band, Uncertainty

UNCERTAINTY_KEYS = {"confidence", "seed", "replicates", "method", "band"}
BAND_KEYS = {"model", "name", "leg", "grid", "se_mm", "max_half_width_mm", "parameters", "points", "passes", "dof",
             "residual_std_mm", "se_fit_max_mm", "se_bootstrap_max_mm"}
LEGS = ("l1", "l2")


def _band(t: TableReader, confidence: float) -> Band:
    t.reject_unknown(BAND_KEYS)
    model = t.string("model")
    if model not in BAND_UNITS:
        raise t.error("model", f"unknown model {model!r} (expected {' or '.join(BAND_UNITS)})")
    name = t.string("name")
    if name not in BAND_NAMES[model]:
        raise t.error("name", f"unknown {model} band {name!r} (expected one of {', '.join(BAND_NAMES[model])})")
    leg = t.string("leg")
    if leg not in LEGS:
        raise t.error("leg", f"unknown leg {leg!r} (expected l1 or l2)")
    grid, se = t.numbers("grid", min_length=2), t.numbers("se_mm", min_length=2)
    if len(grid) != len(se):
        raise t.error("se_mm", f"{len(se)} values for {len(grid)} grid points (must be equal)")
    if any(b <= a for a, b in zip(grid, grid[1:])):
        raise t.error("grid", "grid points must be strictly increasing")
    for i, value in enumerate(se):
        if value < 0:
            raise t.error(f"se_mm[{i}]", f"a standard error is >= 0, got {value:g}")
    counts = {k: t.integer(k, minimum=1) for k in ("parameters", "points", "passes", "dof")}
    sigma = t.number("residual_std_mm")
    if sigma < 0:
        raise t.error("residual_std_mm", "a standard deviation is >= 0")
    extra = {k: t.number(k) for k in ("se_fit_max_mm", "se_bootstrap_max_mm") if t.has(k)}
    band = Band(model, name, leg, grid, se, counts["parameters"], counts["points"], counts["passes"], counts["dof"],
                sigma, **extra)
    if t.has("max_half_width_mm"):
        stated, computed = t.number("max_half_width_mm"), max_half_width(band, confidence)
        if abs(stated - computed) > 1e-3 * computed + 1e-12:
            raise t.error("max_half_width_mm", f"{stated:g} mm does not match the band's own largest half-width, "
                          f"t x max se_mm = {computed:.4g} mm (edited by hand?)")
    return band


def max_half_width(band: Band, confidence: float) -> float:
    """The figure the file states as max_half_width_mm (4 significant digits)."""
    return float(f"{max(band.half_width_mm(confidence)):.4g}")


def parse_uncertainty(root: TableReader, key: str = "uncertainty") -> Uncertainty | None:
    """The file's [uncertainty] table, or None without one."""
    if not root.has(key):
        return None
    t = root.sub(key)
    t.reject_unknown(UNCERTAINTY_KEYS)
    confidence = t.number("confidence")
    if not 0 < confidence < 1:
        raise t.error("confidence", f"must lie strictly between 0 and 1, got {confidence:g}")
    replicates_raw = t.raw("replicates")
    if not isinstance(replicates_raw, dict):
        raise t.error("replicates", "expected a table of model = count")
    reps = t.sub("replicates")
    replicates = {m: reps.integer(m, minimum=0) for m in replicates_raw}
    items = t.raw("band")
    if not isinstance(items, list):
        raise t.error("band", "expected an array of tables")
    readers = [TableReader(root.path, item, t.key(f"band[{i}]"), root.origin) for i, item in enumerate(items)]
    bands = tuple(_band(r, confidence) for r in readers)
    seen: dict[tuple[str, str, str], int] = {}
    for i, b in enumerate(bands):
        key = (b.model, b.name, b.leg)
        if key in seen:
            raise readers[i].error("name", f"the {b.model} band {b.label} is given twice (first as "
                                           f"uncertainty.band[{seen[key] + 1}])")
        seen[key] = i
    return Uncertainty(confidence, t.integer("seed", minimum=0), replicates, t.string("method", ""), bands)


def uncertainty_to_doc(u: Uncertainty) -> dict[str, Any]:
    """The [uncertainty] table, keys in a fixed order; each band on one line (the writer inlines leaf tables)."""
    bands = []
    for b in u.bands:
        bands.append({"model": b.model, "name": b.name, "leg": b.leg,
                      "max_half_width_mm": max_half_width(b, u.confidence),
                      "parameters": b.parameters, "points": b.points, "passes": b.passes, "dof": b.dof,
                      "residual_std_mm": b.residual_std_mm, "se_fit_max_mm": b.se_fit_max_mm,
                      "se_bootstrap_max_mm": b.se_bootstrap_max_mm,
                      "grid": [float(x) for x in b.grid], "se_mm": [float(x) for x in b.se_mm]})
    return {"confidence": u.confidence, "seed": u.seed, "replicates": dict(u.replicates), "method": u.method,
            "band": bands}


def check_uncertainty(u: Uncertainty, domains: dict[str, tuple[float, float]], max_correction_mm: float,
                      error: Callable[[str, str], Exception]) -> None:
    """The bands against the calibration and the robot: a paper band's grid inside its polynomial's domain, and no
    standard error as large as the robot's largest plausible correction (a unit slip, not an uncertainty).
    `error(key, message)` locates a key below [uncertainty]."""
    for i, b in enumerate(u.bands):
        where = f"uncertainty.band[{i}]"
        if b.model == "paper":
            lo, hi = domains[b.name]
            if b.grid[0] < lo - 1e-9 or b.grid[-1] > hi + 1e-9:
                raise error(f"{where}.grid", f"{b.label}: grid [{b.grid[0]:g}, {b.grid[-1]:g}] deg leaves the "
                                             f"polynomial's domain [{lo:g}, {hi:g}] deg")
        worst = max(b.se_mm)
        if not worst < max_correction_mm:
            k = b.se_mm.index(worst)
            raise error(f"{where}.se_mm[{k}]", f"{b.label}: a standard error of {worst:g} mm is not below "
                                               f"actuator.max_correction_mm = {max_correction_mm:g} mm: not a "
                                               "plausible uncertainty of a correction (mm, not um?)")
