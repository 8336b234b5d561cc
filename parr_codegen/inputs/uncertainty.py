"""The optional `[uncertainty]` table of a calibration file: the bands of its commanded corrections.

Why a module of its own: the one place that knows the keys, for `calibrate` (which writes them) and `diff`,
`validate` and the report (which read them). A file without the table (the bundled paper calibration, or any file
written before the bands existed) is a calibration without uncertainty data, and `diff` says so. Every error
names the file, the line and the key (`uncertainty.band[2].se_mm`), as for the rest of the calibration file.
"""

from __future__ import annotations

from typing import Any

from parr_codegen.inputs.tomlio import TableReader
from parr_codegen.models.uncertainty import BAND_UNITS, Band, Uncertainty

UNCERTAINTY_KEYS = {"confidence", "seed", "replicates", "method", "band"}
BAND_KEYS = {"model", "name", "leg", "grid", "se_mm", "max_half_width_mm", "parameters", "points", "passes", "dof",
             "residual_std_mm", "se_fit_max_mm", "se_bootstrap_max_mm"}
LEGS = ("l1", "l2")


def _band(t: TableReader) -> Band:
    t.reject_unknown(BAND_KEYS)
    model = t.string("model")
    if model not in BAND_UNITS:
        raise t.error("model", f"unknown model {model!r} (expected {' or '.join(BAND_UNITS)})")
    leg = t.string("leg")
    if leg not in LEGS:
        raise t.error("leg", f"unknown leg {leg!r} (expected l1 or l2)")
    grid, se = t.numbers("grid", min_length=2), t.numbers("se_mm", min_length=2)
    if len(grid) != len(se):
        raise t.error("se_mm", f"{len(se)} values for {len(grid)} grid points (must be equal)")
    if any(b <= a for a, b in zip(grid, grid[1:])):
        raise t.error("grid", "grid points must be strictly increasing")
    if any(s < 0 for s in se):
        raise t.error("se_mm", "a standard error is >= 0")
    counts = {k: t.integer(k, minimum=1) for k in ("parameters", "points", "passes", "dof")}
    sigma = t.number("residual_std_mm")
    if sigma < 0:
        raise t.error("residual_std_mm", "a standard deviation is >= 0")
    extra = {k: t.number(k) for k in ("se_fit_max_mm", "se_bootstrap_max_mm") if t.has(k)}
    return Band(model, t.string("name"), leg, grid, se, counts["parameters"], counts["points"], counts["passes"],
                counts["dof"], sigma, **extra)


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
    bands = tuple(_band(TableReader(root.path, item, t.key(f"band[{i}]"), root.origin)) for i, item in enumerate(items))
    return Uncertainty(confidence, t.integer("seed", minimum=0), replicates, t.string("method", ""), bands)


def uncertainty_to_doc(u: Uncertainty) -> dict[str, Any]:
    """The [uncertainty] table, keys in a fixed order; each band on one line (the writer inlines leaf tables)."""
    bands = []
    for b in u.bands:
        bands.append({"model": b.model, "name": b.name, "leg": b.leg,
                      "max_half_width_mm": float(f"{max(b.half_width_mm(u.confidence)):.4g}"),
                      "parameters": b.parameters, "points": b.points, "passes": b.passes, "dof": b.dof,
                      "residual_std_mm": b.residual_std_mm, "se_fit_max_mm": b.se_fit_max_mm,
                      "se_bootstrap_max_mm": b.se_bootstrap_max_mm,
                      "grid": [float(x) for x in b.grid], "se_mm": [float(x) for x in b.se_mm]})
    return {"confidence": u.confidence, "seed": u.seed, "replicates": dict(u.replicates), "method": u.method,
            "band": bands}
