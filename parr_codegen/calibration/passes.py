"""The pass structure of a measurement file with a `pass` column, checked before anything is fitted.

Why: both models read the passes. The paper model keeps the rows moving away from neutral, judged from each
pass's homing; the actuator model restarts its play operators at each pass. A broken structure (a row counter in
`pass`, a shuffled or reversed pass) still parses, and then shows only as a fit that fails criterion (12) or a
cross-validated RMS ten times worse. So `calibrate` and `validate` refuse it, naming the file, the pass and its
first bad line. The rules (docs/calibration.md, *Passes*):

- a pass holds at least MIN_PASS_ROWS rows: a label that changes every row is a row counter, not a pass;
- a single-axis pass (DO/PL/IN/EV) goes out from home and may come back: its reach (sum of |stroke| of both legs,
  the quantity `moving_away` reads) rises to one turning point, then falls. A second turning point (a shuffled
  pass), or a fall right from the first row (a reversed pass, or one whose way out was not recorded), is an error.
  MIX and ADAB passes follow a loop, whose turning points are the loop's: only the row count applies to them.

Files without a `pass` column infer their passes (measurements.infer_passes), which satisfy the second rule by
construction; nothing is checked there.
"""

from __future__ import annotations

import numpy as np

from parr_codegen.calibration.measurements import FREE_MOTIONS, Measurements, pass_segments
from parr_codegen.errors import InputError

#: a pass from homing with a single recorded row tells neither model anything about the way back
MIN_PASS_ROWS = 2


def pass_spans(meas: Measurements) -> list[tuple[int, int]]:
    """[start, end) row indices of each pass, in file order."""
    return pass_segments(meas.pass_ids())


def first_bad_row(reach: np.ndarray) -> int | None:
    """Index of the first row that breaks "out from home, then at most back" in a pass's reach (home = 0 before
    the first row), or None. Rows that do not move are neutral."""
    steps = np.diff(np.r_[0.0, reach])
    turned = False
    for k, step in enumerate(steps):
        if step < 0 and k == 1 and not turned:
            return k                      # comes back from its first row: reversed, or no way out recorded
        if step < 0:
            turned = True
        elif step > 0 and turned:
            return k                      # out again after coming back: a second turning point
    return None


def check_passes(meas: Measurements) -> None:
    """Raise InputError at the first pass that breaks the module's rules; a no-op without a `pass` column."""
    if not meas.pass_column:
        return
    reach = np.abs(meas.stroke_mm).sum(axis=1)
    for s, e in pass_spans(meas):
        name = repr(meas.pass_labels[s] if meas.pass_labels else str(meas.pass_ids()[s] + 1))
        if meas.run_column:     # a label names a pass within its run
            name += f" of run {meas.run_name(int(meas.run_ids()[s]))!r}"
        if e - s < MIN_PASS_ROWS:
            raise InputError(meas.path, f"pass {name} has {e - s} row, a pass needs at least {MIN_PASS_ROWS} (it runs "
                             "from one homing to the next): is `pass` a row counter? Give every row of one run from "
                             "homing the same label", line=meas.lines[s], field="pass")
        if meas.motion[s] in FREE_MOTIONS:
            continue
        bad = first_bad_row(reach[s:e])
        if bad is not None:
            why = ("comes back toward neutral right after its first row: a pass steps out from homing first; is it "
                   "reversed?" if bad == 1 else
                   "moves away from neutral again after coming back: the commands of a pass go out from home and "
                   "at most back (one turning point); is it shuffled, or two passes under one label?")
            raise InputError(meas.path, f"pass {name} ({meas.motion[s]}) {why} (sum of |stroke| "
                             f"{reach[s + bad - 1]:g} -> {reach[s + bad]:g} mm)", line=meas.lines[s + bad],
                             field="pass")
