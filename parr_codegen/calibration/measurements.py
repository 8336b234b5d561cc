"""Reading calibration and validation measurements: one CSV row per recorded step, every defect located.

Format (a header row names the columns; lines starting with '#' and blank lines are ignored):

    motion,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm      required (or l1_pulses,l2_pulses instead of the strokes)
    gamma_deg                                                optional, default 0
    servo_deg                                                optional: the commanded AD/AB servo angle
    pass                                                     optional: which pass (run from homing) a row belongs to
    run                                                      optional: which repetition of the whole protocol

`motion` is DO, PL, IN, EV, MIX (any pose in the MAW, no sign rule) or ADAB (gamma out and back alone, driven by
the servo, alpha = beta ~ 0; no sign rule either, and no paper polynomial: like MIX, only the actuator and servo
models use it); the angles are the measured platform angles
in degrees; the strokes are the commanded actuator displacements from home (mm, or pulses converted with the robot
file's pulses per mm). The rows of one pass are consecutive, in recording order, of one motion, and each pass starts
right after homing; between two rows each motor moves monotonically. A DO/PL/IN/EV pass may come back toward
neutral (its driving angle keeps its sign). Without a `pass` column the passes are inferred (infer_passes).
Every error raises InputError naming the file, the line and the column, so a user can go straight to it.

Servo: `servo_deg` is where the AD/AB servo was commanded (deg from its home), next to the gamma it reached
(`gamma_deg`, measured). A cell may be empty: the servo was not part of that pass (it stayed homed and gamma was
not commanded through it, as in the single-axis passes). Why per pass and not per row: the servo's gear has
memory, so its model runs along a pass from homing and needs every row of it; a pass whose rows give servo_deg
only in part is an error, and so is an ADAB row without it (an ADAB pass is the servo's own). Empty cells read
as NaN (Measurements.servo_rows() says which rows have one).

Runs: a file may hold several repetitions of the same protocol on the same robot (`run` column: a whole number
>= 0 or a name, the rows of one run consecutive), which is what repeatability (checking/repeatability.py) needs.
Runs are numbered 0, 1, ... in file order (Measurements.runs). Passes stay numbered within the file, and a new run
always starts a new pass; a `pass` label names a pass within its run, so the same labels may (and in a repeated
protocol do) appear again in the next run: (run, pass label) identifies a pass. Without a `run` column the whole
file is run 0, and everything is as before.
"""

from __future__ import annotations

import csv
import io
import math
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from parr_codegen.errors import InputError
from parr_codegen.inputs.calibration import MOTION_AXIS, MOTION_SIGN, MOTIONS
from parr_codegen.inputs.robot import Robot
from parr_codegen.inputs.tomlio import sha256_hex

ANGLE_COLUMNS = ("alpha_deg", "beta_deg", "gamma_deg")
MM_COLUMNS = ("l1_stroke_mm", "l2_stroke_mm")
PULSE_COLUMNS = ("l1_pulses", "l2_pulses")
REQUIRED_COLUMNS = ("motion", "alpha_deg", "beta_deg")
SERVO_COLUMN = "servo_deg"
KNOWN_COLUMNS = REQUIRED_COLUMNS + ("gamma_deg", SERVO_COLUMN, "pass", "run") + MM_COLUMNS + PULSE_COLUMNS
#: a combined pose anywhere in the MAW (calibrates the actuator model; the paper model has no polynomial for it)
MIX = "MIX"
#: gamma alone, out and back through the servo (alpha = beta ~ 0): the servo's calibration passes
ADAB = "ADAB"
#: the motions with no paper polynomial and no sign rule: only the actuator (and servo) models use their rows
FREE_MOTIONS = (MIX, ADAB)
ROW_MOTIONS = MOTIONS + FREE_MOTIONS


@dataclass(frozen=True)
class Measurements:
    """The validated rows of one measurement file; arrays are aligned, one entry per data row."""

    path: Path
    sha256: str
    motion: tuple[str, ...]
    alpha_deg: np.ndarray
    beta_deg: np.ndarray
    gamma_deg: np.ndarray
    stroke_mm: np.ndarray           # shape (n, 2): commanded l1, l2 strokes from home, mm
    lines: tuple[int, ...]          # 1-based line number of each row in the file
    header_line: int
    stroke_columns: tuple[str, str]  # the columns the strokes came from (for error messages)
    warnings: tuple[str, ...] = ()   # what a user should know but that does not stop the run (rows given twice)
    #: 0-based pass index of each row (consecutive), from the `pass` column or inferred (infer_passes)
    passes: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    pass_column: bool = False        # whether the file had a `pass` column
    pass_labels: tuple[str, ...] = ()  # the `pass` cell of each row, as written (empty without the column)
    #: 0-based run index of each row (consecutive, non-decreasing), from the `run` column; all 0 without it
    runs: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    run_column: bool = False         # whether the file had a `run` column
    run_names: tuple[str, ...] = ()  # the `run` label of each run index, as written (empty without the column)
    #: the commanded servo angle of each row (deg), NaN where the cell was empty or the file has no such column
    servo_deg: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __len__(self) -> int:
        return len(self.motion)

    def pass_ids(self) -> np.ndarray:
        """The pass of each row; inferred when the file had no `pass` column (or when built by hand)."""
        if self.passes.size == len(self):
            return self.passes
        return infer_passes(self.motion, self.stroke_mm, self.run_ids())

    def run_ids(self) -> np.ndarray:
        """The 0-based run of each row; all 0 without a `run` column (or when built by hand without runs)."""
        if self.runs.size == len(self):
            return self.runs
        return np.zeros(len(self), dtype=int)

    def run_count(self) -> int:
        """How many runs the rows hold (1 without a `run` column)."""
        return int(np.unique(self.run_ids()).size) if len(self) else 0

    def run_name(self, run: int) -> str:
        """The label a run had in the file (its index without a `run` column)."""
        return self.run_names[run] if run < len(self.run_names) else str(run)

    def subset(self, keep: np.ndarray) -> "Measurements":
        """The same file restricted to some rows (a boolean mask), lines and passes kept."""
        idx = np.flatnonzero(keep)
        return replace(self, motion=tuple(self.motion[i] for i in idx), alpha_deg=self.alpha_deg[idx],
                       beta_deg=self.beta_deg[idx], gamma_deg=self.gamma_deg[idx], stroke_mm=self.stroke_mm[idx],
                       lines=tuple(self.lines[i] for i in idx), passes=self.pass_ids()[idx],
                       pass_labels=tuple(self.pass_labels[i] for i in idx) if self.pass_labels else (),
                       runs=self.run_ids()[idx], servo_deg=self.servo_commands()[idx])

    def servo_commands(self) -> np.ndarray:
        """The commanded servo angle of each row, NaN where none was given (all NaN without the column)."""
        return self.servo_deg if self.servo_deg.size == len(self) else np.full(len(self), np.nan)

    def servo_rows(self) -> np.ndarray:
        """Per row: was the servo part of its pass (a servo_deg given)."""
        return ~np.isnan(self.servo_commands())

    def free_rows(self) -> np.ndarray:
        """Per row: a MIX or ADAB pose (FREE_MOTIONS), which no paper polynomial covers."""
        return np.array([m in FREE_MOTIONS for m in self.motion], dtype=bool)

    def away_from_neutral(self) -> np.ndarray:
        """Per row: does this row move away from home (the paper's measurement), see moving_away()."""
        return moving_away(self.pass_ids(), self.stroke_mm) if self.pass_column else np.ones(len(self), dtype=bool)

    def leg_direction(self) -> np.ndarray:
        """(n, 2): +1 where a leg's command moved up since the previous row of its pass, -1 down (travel_direction)."""
        return travel_direction(self.pass_ids(), self.stroke_mm)

    def indices(self, motion: str) -> np.ndarray:
        """Row indices of one motion, in file order."""
        return np.array([i for i, m in enumerate(self.motion) if m == motion], dtype=int)

    def angle(self, motion: str) -> np.ndarray:
        """The angle that drives a motion (alpha for DO/PL, beta for IN/EV) for that motion's rows."""
        source = self.alpha_deg if MOTION_AXIS[motion] == "alpha" else self.beta_deg
        return source[self.indices(motion)]

    def motions_present(self) -> tuple[str, ...]:
        return tuple(m for m in MOTIONS if m in self.motion)


#: what `-` as the measurement file reads (`simulate | calibrate -`): its name in messages and in the provenance
STDIN = Path("<stdin>")


def _decode(path: Path, stdin: bool = False) -> tuple[str, bytes]:
    try:
        raw = sys.stdin.buffer.read() if stdin else path.read_bytes()
    except OSError as exc:
        raise InputError(path, f"cannot read file ({exc.strerror})") from exc
    try:
        return raw.decode("utf-8-sig"), raw
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise InputError(path, "not UTF-8 text", line=line) from exc


def _records(path: Path, text: str) -> list[tuple[int, list[str]]]:
    """(line number, stripped cells) of every non-blank, non-comment row, header included."""
    reader = csv.reader(io.StringIO(text))
    out: list[tuple[int, list[str]]] = []
    try:
        for cells in reader:
            cells = [c.strip() for c in cells]
            if not any(cells) or cells[0].startswith("#"):
                continue
            out.append((reader.line_num, cells))
    except csv.Error as exc:
        raise InputError(path, f"malformed CSV: {exc}", line=reader.line_num) from exc
    return out


def _separator_hint(cells: list[str]) -> str:
    """A hint when the cells look separated by ';' or a tab (a spreadsheet's export), not by commas."""
    text = ",".join(cells)
    for sep, name in ((";", "';'"), ("\t", "a tab")):
        if sep in text:
            return (f" (the line seems to use {name} as the separator: the measurement file is comma-separated; "
                    "export it as CSV with ',' between the cells and '.' as the decimal point)")
    return ""


def _decimal_comma_hint(cells: list[str], expected: int) -> str:
    """A hint when a row has extra cells because a number was written with a decimal comma ("14,481")."""
    if len(cells) > expected and any(a.strip().lstrip("+-").isdigit() and b.strip().isdigit()
                                     for a, b in zip(cells, cells[1:])):
        return " (a decimal comma? a number written 14,481 reads as two cells: use '.' as the decimal point)"
    return ""


def _check_header(path: Path, line: int, header: list[str]) -> tuple[str, str]:
    """Validate the column names; return the pair of stroke columns in use."""
    for name in header:
        if name not in KNOWN_COLUMNS:
            raise InputError(path, f"unknown column (known: {', '.join(KNOWN_COLUMNS)}){_separator_hint(header)}",
                             line=line, field=name or "<empty>")
        if header.count(name) > 1:
            raise InputError(path, "column given more than once", line=line, field=name)
    for name in REQUIRED_COLUMNS:
        if name not in header:
            raise InputError(path, "missing column", line=line, field=name)
    has_mm = [c in header for c in MM_COLUMNS]
    has_pulses = [c in header for c in PULSE_COLUMNS]
    if any(has_mm) and any(has_pulses):
        raise InputError(path, "give the strokes either in mm or in pulses, not both", line=line, field=PULSE_COLUMNS[0])
    pair = PULSE_COLUMNS if any(has_pulses) else MM_COLUMNS
    for name in pair:
        if name not in header:
            raise InputError(path, f"missing column (the strokes need both {pair[0]} and {pair[1]})", line=line, field=name)
    return pair[0], pair[1]


def _number(path: Path, line: int, column: str, cell: str) -> float:
    try:
        value = float(cell)
    except ValueError:
        raise InputError(path, f"expected a number, got {cell!r}", line=line, field=column) from None
    if not math.isfinite(value):
        raise InputError(path, f"expected a finite number, got {cell!r}", line=line, field=column)
    return value


def _check_angles(path: Path, line: int, motion: str, angles: dict[str, float], robot: Robot) -> None:
    """Each angle inside the MAW; the driving angle's sign matches the motion (0, the home pose, fits both)."""
    for column in ANGLE_COLUMNS:
        lo, hi = robot.limit(column.removesuffix("_deg"))
        if not lo <= angles[column] <= hi:
            raise InputError(path, f"angle {angles[column]} deg is outside the MAW [{lo}, {hi}] deg", line=line, field=column)
    if motion in FREE_MOTIONS:
        return
    column = f"{MOTION_AXIS[motion]}_deg"
    if angles[column] * MOTION_SIGN[motion] < 0:
        side = ">= 0" if MOTION_SIGN[motion] > 0 else "<= 0"
        raise InputError(path, f"{motion} needs {column} {side}, got {angles[column]}", line=line, field=column)


def read_measurements(path: str | Path, robot: Robot) -> Measurements:
    """Parse and validate a measurement file row by row; see the module docstring for the format. `-` reads
    standard input."""
    stdin = str(path) == "-"
    p = STDIN if stdin else Path(path)
    text, raw = _decode(p, stdin)
    records = _records(p, text)
    if not records:
        raise InputError(p, "empty file: expected a header row naming the columns", line=1, field="motion")
    header_line, header = records[0]
    stroke_cols = _check_header(p, header_line, header)
    if len(records) == 1:
        raise InputError(p, "no data rows after the header", line=header_line + 1, field="motion")
    scale = 1.0 / robot.actuator.pulses_per_mm if stroke_cols == PULSE_COLUMNS else 1.0
    motions: list[str] = []
    angles_all: dict[str, list[float]] = {c: [] for c in ANGLE_COLUMNS}
    strokes: list[tuple[float, float]] = []
    lines: list[int] = []
    labels: list[str] = []
    run_cells: list[str] = []
    servo: list[float] = []
    seen: dict[tuple[float | str, ...], int] = {}
    duplicates: list[tuple[int, int]] = []     # (line, the earlier line it repeats)
    for line, cells in records[1:]:
        if len(cells) != len(header):
            column = header[len(cells)] if len(cells) < len(header) else "<extra>"
            hint = _separator_hint(cells) or _decimal_comma_hint(cells, len(header))
            raise InputError(p, f"expected {len(header)} cells, got {len(cells)}{hint}", line=line, field=column)
        row = dict(zip(header, cells))
        motion = row["motion"]
        if motion not in ROW_MOTIONS:
            raise InputError(p, f"unknown motion {motion!r} (expected one of {', '.join(ROW_MOTIONS)})", line=line,
                             field="motion")
        if "pass" in row:
            labels.append(_pass_label(p, line, row["pass"]))
        if "run" in row:
            run_cells.append(_run_label(p, line, row["run"]))
        angles = {c: _number(p, line, c, row[c]) if c in row else 0.0 for c in ANGLE_COLUMNS}
        _check_angles(p, line, motion, angles, robot)
        if SERVO_COLUMN in row:
            servo.append(_servo_cell(p, line, motion, row[SERVO_COLUMN], robot))
        elif motion == ADAB:
            raise InputError(p, "an ADAB row needs the commanded servo angle: add a servo_deg column", line=line,
                             field=SERVO_COLUMN)
        pair = tuple(_number(p, line, c, row[c]) * scale for c in stroke_cols)
        for column, value in zip(stroke_cols, pair):
            if abs(value) > robot.actuator.stroke_mm:
                raise InputError(p, f"stroke {value:g} mm exceeds the actuator stroke {robot.actuator.stroke_mm:g} mm",
                                 line=line, field=column)
        row_key = tuple(_canonical(row[c]) for c in header)      # 1.0 and 1.00 are the same value
        if row_key in seen:
            duplicates.append((line, seen[row_key]))
        seen.setdefault(row_key, line)
        motions.append(motion)
        for c in ANGLE_COLUMNS:
            angles_all[c].append(angles[c])
        strokes.append((pair[0], pair[1]))
        lines.append(line)
    stroke = np.array(strokes, dtype=float).reshape(-1, 2)
    runs, run_names = _runs_from_labels(p, run_cells, lines) if "run" in header else (np.zeros(len(lines), int), ())
    passes = (_passes_from_labels(p, labels, motions, lines, runs) if "pass" in header
              else infer_passes(motions, stroke, runs))
    servo_deg = np.array(servo, dtype=float) if SERVO_COLUMN in header else np.full(len(lines), np.nan)
    _check_servo_passes(p, servo_deg, passes, lines)
    return Measurements(p, sha256_hex(raw), tuple(motions), np.array(angles_all["alpha_deg"]),
                        np.array(angles_all["beta_deg"]), np.array(angles_all["gamma_deg"]),
                        stroke, tuple(lines), header_line, stroke_cols, _duplicate_warnings(p, duplicates), passes,
                        "pass" in header, tuple(labels), runs, "run" in header, run_names, servo_deg)


def _servo_cell(path: Path, line: int, motion: str, cell: str, robot: Robot) -> float:
    """A `servo_deg` cell: empty (NaN: the servo was not part of the pass; not for an ADAB row) or a finite angle
    inside the MAW of gamma (a command outside it would drive the platform past its limits)."""
    if not cell:
        if motion == ADAB:
            raise InputError(path, "an ADAB row needs the commanded servo angle (the pass is the servo's own)",
                             line=line, field=SERVO_COLUMN)
        return math.nan
    value = _number(path, line, SERVO_COLUMN, cell)
    lo, hi = robot.limit("gamma")
    if not lo <= value <= hi:
        raise InputError(path, f"servo command {value:g} deg is outside the MAW of gamma [{lo:g}, {hi:g}] deg",
                         line=line, field=SERVO_COLUMN)
    return value


def _check_servo_passes(path: Path, servo_deg: np.ndarray, passes: np.ndarray, lines: list[int]) -> None:
    """The servo takes part in a pass or not: every row of a pass gives servo_deg, or none does (its gear's
    state runs along the pass from homing, so a row without a command leaves the model's state unknown)."""
    given = ~np.isnan(servo_deg)
    for k in range(1, len(lines)):
        if passes[k] == passes[k - 1] and given[k] != given[k - 1]:
            here, before = ("given", "empty") if given[k] else ("empty", "given")
            raise InputError(path, f"servo_deg is {here} here but {before} on the row before it in its pass (line "
                             f"{lines[k - 1]}): the servo takes part in a whole pass or not at all", line=lines[k],
                             field=SERVO_COLUMN)


def _pass_label(path: Path, line: int, cell: str) -> str:
    if not cell:
        raise InputError(path, "empty pass label (every row of a file with a pass column names its pass)",
                         line=line, field="pass")
    return cell


def _run_label(path: Path, line: int, cell: str) -> str:
    """A `run` cell: a whole number >= 0 (as simulate writes) or a name; a number of any other kind (negative,
    fractional, not finite) is refused as the typo it most likely is."""
    if not cell:
        raise InputError(path, "empty run label (every row of a file with a run column names its run)",
                         line=line, field="run")
    if _whole(cell):
        return cell
    try:
        float(cell)
    except ValueError:
        return cell                      # a name: "morning", "r2", ...
    raise InputError(path, f"run label {cell!r} is a number but not a whole number >= 0 (a run is labelled 0, 1, "
                     "2, ... or by a name)", line=line, field="run")


def _whole(cell: str) -> bool:
    return cell.isascii() and cell.isdigit()


def _runs_from_labels(path: Path, labels: list[str], lines: list[int]) -> tuple[np.ndarray, tuple[str, ...]]:
    """0-based run indices from the `run` column, in order of appearance (each run's rows consecutive), and
    each run's label. Whole-number labels compare by value ("1" and "01" are one run)."""
    keys = [str(int(label)) if _whole(label) else label for label in labels]
    out = np.empty(len(keys), dtype=int)
    names: list[str] = []
    first: dict[str, int] = {}
    for k, key in enumerate(keys):
        if k > 0 and key == keys[k - 1]:
            out[k] = out[k - 1]
            continue
        if key in first:
            raise InputError(path, f"run {labels[k]!r} appears again after other rows (line {first[key]} began it): "
                             "the rows of one run must be consecutive", line=lines[k], field="run")
        first[key] = lines[k]
        out[k] = len(names)
        names.append(labels[k])
    return out, tuple(names)


def _passes_from_labels(path: Path, labels: list[str], motions: list[str], lines: list[int],
                        runs: np.ndarray | None = None) -> np.ndarray:
    """0-based pass indices from the `pass` column: each label's rows consecutive and of one motion. A label
    names a pass within its run (runs: 0-based run of each row, default all 0): a new run starts a new pass,
    and the next run may use the same labels again."""
    runs = np.zeros(len(labels), dtype=int) if runs is None else runs
    out = np.empty(len(labels), dtype=int)
    seen: dict[str, int] = {}
    for k, label in enumerate(labels):
        if k > 0 and runs[k] != runs[k - 1]:
            seen = {}
        elif k > 0 and label == labels[k - 1]:
            if motions[k] != motions[k - 1]:
                raise InputError(path, f"pass {label!r} changes motion from {motions[k - 1]} to {motions[k]} (one "
                                 "pass is one motion)", line=lines[k], field="motion")
            out[k] = out[k - 1]
            continue
        if label in seen:
            raise InputError(path, f"pass {label!r} appears again after other rows (line {seen[label]} began it): the "
                             "rows of one pass must be consecutive", line=lines[k], field="pass")
        seen[label] = lines[k]
        out[k] = 0 if k == 0 else out[k - 1] + 1
    return out


def infer_passes(motions: tuple[str, ...] | list[str], stroke_mm: np.ndarray,
                 runs: np.ndarray | None = None) -> np.ndarray:
    """Passes of a file without a `pass` column, which keeps its old meaning: every row moves away from home.

    A new pass starts at the first row, wherever the motion changes, wherever the commands come back toward
    home (sum of |stroke| of both legs decreases): such a row can only follow an unrecorded homing, and wherever
    a new run starts (runs: 0-based run of each row; default all 0).
    """
    out = np.zeros(len(motions), dtype=int)
    reach = np.abs(np.asarray(stroke_mm, dtype=float)).sum(axis=1) if len(motions) else np.zeros(0)
    for k in range(1, len(motions)):
        new = (motions[k] != motions[k - 1] or reach[k] < reach[k - 1]
               or (runs is not None and runs[k] != runs[k - 1]))
        out[k] = out[k - 1] + int(new)
    return out


def moving_away(passes: np.ndarray, stroke_mm: np.ndarray) -> np.ndarray:
    """Per row: True when the commands moved away from home since the previous row of the pass (sum of |stroke|
    grew; from home for a pass's first row), False when they came back; a row that did not move keeps the
    previous row's answer. MIX rows get an answer too, but nothing uses it."""
    reach = np.abs(np.asarray(stroke_mm, dtype=float)).sum(axis=1)
    out = np.ones(len(reach), dtype=bool)
    for k in range(len(reach)):
        first = k == 0 or passes[k] != passes[k - 1]
        before = 0.0 if first else reach[k - 1]
        if reach[k] != before:
            out[k] = reach[k] > before
        elif not first:
            out[k] = out[k - 1]
    return out


def pass_segments(passes: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) row indices of each pass, in order (the rows of a pass are consecutive)."""
    passes = np.asarray(passes)
    starts = np.flatnonzero(np.r_[True, passes[1:] != passes[:-1]]) if passes.size else np.zeros(0, dtype=int)
    return [(int(s), int(e)) for s, e in zip(starts, np.r_[starts[1:], passes.size])]


def travel_direction(passes: np.ndarray, stroke_mm: np.ndarray) -> np.ndarray:
    """(n, m) direction of travel of each commanded channel (the two legs' strokes, or the servo's angle) into each
    row: sign of the command change since the previous row of the pass (home, 0, before its first row); a channel
    that did not move keeps its previous direction (+1 at a pass's start: homing)."""
    u = np.asarray(stroke_mm, dtype=float)
    out = np.ones(u.shape, dtype=int)
    for k in range(len(u)):
        first = k == 0 or passes[k] != passes[k - 1]
        step = u[k] - (0.0 if first else u[k - 1])
        for leg in range(u.shape[1]):
            if step[leg] != 0:
                out[k, leg] = 1 if step[leg] > 0 else -1
            elif not first:
                out[k, leg] = out[k - 1, leg]
    return out


def _canonical(cell: str) -> float | str:
    """A cell as a value, for comparing rows: a number by its value, anything else by its text."""
    try:
        return float(cell)
    except ValueError:
        return cell


def _duplicate_warnings(path: Path, duplicates: list[tuple[int, int]]) -> tuple[str, ...]:
    """One warning for rows that repeat an earlier row in every cell's value: a row pasted twice counts twice.

    (Repeated passes of a noise-free experiment also repeat rows; then the warning is expected and harmless.)"""
    if not duplicates:
        return ()
    line, first = duplicates[0]
    more = ""
    if len(duplicates) > 1:
        shown = ", ".join(str(d[0]) for d in duplicates[1:6]) + (", ..." if len(duplicates) > 6 else "")
        more = f"; {len(duplicates) - 1} more rows repeat earlier ones (lines {shown})"
    return (f"warning: {path}:{line}: field 'motion': this row repeats line {first} in every column"
            f"{more}: each copy counts as a measurement; remove rows entered twice",)


def require_fit_points(meas: Measurements, max_order: int) -> None:
    """Every motion present with enough distinct angles for the highest candidate order.

    A polynomial of order k needs k + 1 distinct angles to be determined at all; we ask for k + 2 so that the
    fit has at least one residual degree of freedom (an exact interpolation has Var = 0 and R^2 = 1 and would
    pass criterion (12) vacuously) and so that leave-one-out cross-validation can refit without that row.
    """
    last = meas.lines[-1] if meas.lines else meas.header_line
    for motion in MOTIONS:
        idx = meas.indices(motion)
        column = f"{MOTION_AXIS[motion]}_deg"
        if idx.size == 0:
            raise InputError(meas.path, f"no rows for motion {motion}: calibrate needs rows for each of "
                             f"{', '.join(MOTIONS)}", line=last, field="motion")
        theta = meas.angle(motion)
        distinct = np.unique(theta).size
        first, final = meas.lines[idx[0]], meas.lines[idx[-1]]
        if distinct == 1:
            raise InputError(meas.path, f"all {idx.size} {motion} rows have the same {column} ({theta[0]:g}): "
                             "no curve can be fitted against it", line=first, field=column)
        need = max_order + 2
        if distinct < need:
            raise InputError(meas.path, f"motion {motion} has {distinct} distinct {column} values (rows up to this "
                             f"line); order {max_order} needs at least {need} (order + 2): measure more steps or "
                             "lower --max-order", line=final, field=column)
