"""What every report section shares: a number as a table shows it, and a figure as PNG bytes (a leaf, so the
sections import it and not each other)."""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from typing import Any

import matplotlib

matplotlib.use("Agg")  # no display: the report is made on build machines and in CI
import matplotlib.pyplot as plt  # noqa: E402


@dataclass(frozen=True)
class Cell:
    """One number as shown (text) and as stored (value, exact repr)."""

    text: str
    value: str


def cell(x: float, digits: int | None = None) -> Cell:
    """digits=None shows the exact value (coefficients); otherwise a fixed number of decimals (statistics)."""
    x = float(x)
    text = repr(x) if digits is None else ("nan" if math.isnan(x) else f"{x:.{digits}f}")
    return Cell(text, repr(x))


def png(fig: Any) -> bytes:
    """The figure as PNG bytes, without the software tag (the same bytes on every machine), and closed."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()
